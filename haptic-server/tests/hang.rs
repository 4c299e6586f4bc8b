//! A hung servo thread (issue 12): not panicked, stuck in a loop. The whole server runs
//! (`supervisor::run_with_device`: real shared memory, real clock, every thread) with
//! `hang@1500`: the read of tick 1500 spins for `HANG_NS` (2 s) while the probe presses.
//! Nothing on the servo thread can make the force safe then; the device's amplifier lease
//! (`device::amplifier`, stepped by the server's amplifier thread at the device rate) must:
//!
//! - the force on the motors reaches zero within `LEASE_TICKS + RAMP_TICKS` device ticks of
//!   the last command, counted by the stage itself (never a wall-clock rate);
//! - the supervisor's watchdog reports the silent servo;
//! - once the servo runs again, its commands are refused until it has ramped its own command
//!   to zero (a latched write fault, named in the statistics), then the force ramps back in;
//! - the run ends normally at its duration (the hang is bounded), the device released at zero.
//!
//! The test waits on conditions with deadlines; the times it prints are measurements.
use std::time::{Duration, Instant};

use haptic_server::config::{DeviceChoice, ServerConfig};
use haptic_server::device::amplifier::{LEASE_TICKS, RAMP_TICKS};
use haptic_server::device::{HapticDevice, Script, SimulatedDevice};
use haptic_server::supervisor;

/// Polls `f` every 200 µs until it holds or `limit` passes; returns whether it held.
fn wait_for(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let until = Instant::now() + limit;
    while Instant::now() < until {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    f()
}

#[test]
fn a_hung_servo_thread_ends_in_zero_force_within_the_lease_and_recovers() {
    let mut config = ServerConfig::default_scene();
    config.prefix = format!("test-hang-{}", std::process::id());
    config.duration_s = Some(6.0);
    config.inject = vec!["hang@1500".parse().unwrap()];
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the default scene is simulated");
    };
    // hold the scene's press (its position at 1.5 s) for the whole run, so the probe presses
    // at tick 1500 however fast this machine ticks
    let mut p = p.clone();
    p.script = Script::Hold(p.script.position(1.5));
    let device = SimulatedDevice::new(p).unwrap();
    let amp = device
        .amplifier()
        .expect("the simulated motors have a lease");
    let (tx, rx) = std::sync::mpsc::channel();
    let _ = std::thread::spawn(move || {
        let _ = tx.send(supervisor::run_with_device(&config, device));
    });

    // pressing, then the lease runs out
    let mut before = 0.0f64;
    let tripped = wait_for(Duration::from_secs(15), || {
        if amp.report().trips > 0 {
            return true;
        }
        before = before.max(amp.force().norm());
        false
    });
    assert!(tripped, "the lease never ran out: {:?}", amp.report());
    let t_trip = Instant::now();
    assert!(
        before > 3.0,
        "the probe pressed before the hang: {before} N"
    );
    assert!(
        wait_for(Duration::from_secs(2), || amp.force().norm() == 0.0),
        "the motors never reached zero: {} N",
        amp.force().norm()
    );
    let r = amp.report();
    assert_eq!(r.trips, 1, "{r:?}");
    let ticks = r.zero_tick - r.last_renewal_tick;
    assert!(
        ticks <= LEASE_TICKS + RAMP_TICKS,
        "zero {ticks} device ticks after the last command (bound {})",
        LEASE_TICKS + RAMP_TICKS
    );
    assert!(
        ticks >= LEASE_TICKS,
        "no trip before the lease: {ticks} device ticks"
    );

    // the hang ends (2 s): the servo's commands are refused until its own ramp-out, then it
    // re-arms the stage with zero and ramps back in
    let back = wait_for(Duration::from_secs(15), || {
        !amp.tripped() && amp.force().norm() > 3.0
    });
    assert!(back, "the force never came back: {:?}", amp.report());
    let t_back = t_trip.elapsed();
    let refused = amp.report().refused_writes;
    assert!(
        refused >= 1,
        "the resumed servo's first commands are refused"
    );

    let summary = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("the server hung instead of ending")
        .expect("a bounded hang is no reason to fail the run");
    assert!(summary.watchdog_stalls >= 1, "{summary:?}");
    assert!(
        summary.faults > 0,
        "the refused writes latched: {summary:?}"
    );
    assert_ne!(
        summary.fault_bits & wire_bridge::faults::SERVO_WRITE_FAILED,
        0
    );
    assert_ne!(summary.fault_bits & wire_bridge::faults::SERVO_STALLED, 0);
    assert!(summary.ramped_to_zero);
    assert_eq!(amp.force().norm(), 0.0, "released at zero");
    println!(
        "hang: {before:.2} N before; zero {ticks} device ticks after the last command (bound {}); \
         {refused} commands refused after the hang; force back {:.2} s after the trip (measured)",
        LEASE_TICKS + RAMP_TICKS,
        t_back.as_secs_f64()
    );
    println!(
        "FAULT-MATRIX|`hang@1500` (whole server, the servo spins 2 s)|{ticks} device ticks (amplifier lease {LEASE_TICKS} + ramp {RAMP_TICKS})|yes: commands refused until the servo ramped to zero, then ramp-in|tests/hang.rs::a_hung_servo_thread_ends_in_zero_force_within_the_lease_and_recovers"
    );
}
