//! A stalled servo thread (`kill -STOP`/`-CONT`, a preempted VM, a debugger) must not bypass the
//! slew limit: the first tick after the stall changes the force by at most `slew * period`
//! (issue 12: 5.57 N in one tick at 5 kHz before the limits were measured per tick).
use std::sync::Arc;
use std::sync::atomic::Ordering;

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use haptic_server::device::{LimiterParameters, SimulatedDevice, SimulatedParameters};
use haptic_server::ipc::TickSink;
use haptic_server::math::{Iso3, Vec3};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{Clock, LoopControl, MockClock, Servo, ServoConfig, run_loop};
use shm_protocol::{AnchorFrame, DeviceFrame};

/// Records the commanded force of every tick (tests only: allocates).
#[derive(Default)]
struct Forces(Vec<Vec3>);

impl TickSink for Forces {
    fn publish(&mut self, _a: &AnchorFrame, d: &DeviceFrame) -> bool {
        self.0.push(Vec3::from(d.commanded_force));
        true
    }
}

/// A mock clock whose `stall_at`-th sleep oversleeps by `stall_ns` (the process was stopped).
struct StallClock {
    inner: MockClock,
    sleeps: u64,
    stall_at: u64,
    stall_ns: u64,
}

impl Clock for StallClock {
    fn now_ns(&self) -> u64 {
        self.inner.now_ns()
    }
    fn sleep_until(&mut self, deadline_ns: u64) {
        self.inner.sleep_until(deadline_ns);
        self.sleeps += 1;
        if self.sleeps == self.stall_at {
            self.inner.advance(self.stall_ns);
        }
    }
}

fn ring_servo(rate_hz: f64) -> Servo<SimulatedDevice, BeamSkeletonModel, Forces> {
    let object = ring(&RingParameters::default()).unwrap();
    let model = BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap();
    let config = ServoConfig {
        rate_hz,
        world_t_device: Iso3::translation(0.0, 0.0, 0.150),
        limiter: LimiterParameters {
            // no ramp-in, so the pressing force is at full gain when the stall happens
            ramp_in_s: 0.0,
            ..LimiterParameters::default()
        },
        ..ServoConfig::default()
    };
    let device = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
    let mut s = Servo::new(
        config,
        device,
        model,
        Forces::default(),
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    s.start().unwrap();
    s
}

/// 5 kHz on the default ring: the probe is pressing (0.12 s into the 0.4 s press) when the
/// servo thread stops for 0.3 s; meanwhile the hand reaches the hold (0.3 mm deep, 5.6 N).
#[test]
fn a_stall_of_0_3_s_changes_the_force_by_at_most_slew_times_period_per_tick() {
    let rate = 5000.0;
    let mut servo = ring_servo(rate);
    let stats = Arc::clone(servo.stats());
    let mut clock = StallClock {
        inner: MockClock::new(1_000_000_000),
        sleeps: 0,
        stall_at: 600,
        stall_ns: 300_000_000,
    };
    let end = run_loop(&mut servo, &mut clock, &LoopControl::new(2000));
    assert!(end.ramped_to_zero);
    let (_dev, sink) = servo.stop_into_parts();
    let forces = sink.0;
    let slew = LimiterParameters::default().slew_n_per_s;
    let bound = slew / rate; // 1 N per tick
    let (k, jump) = forces
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .enumerate()
        .fold(
            (0, 0.0),
            |acc, (k, d)| if d > acc.1 { (k + 1, d) } else { acc },
        );
    assert!(
        jump <= bound * (1.0 + 1e-9),
        "tick {k}: the force changed by {jump:.3} N in one tick (bound {bound} N)"
    );
    // the stall really happened (and was seen) and the force really had somewhere to go
    let before = forces[598].norm();
    let after = forces[700].norm();
    assert!(
        after - before > 2.0 * bound,
        "before {before:.3} N, after {after:.3} N"
    );
    assert!(stats.period.snapshot().max >= 300_000_000);
    // the servo's own record of the largest step (on the summary and telemetry) agrees
    let step = stats.max_force_step();
    assert!(
        (step - jump).abs() < 1e-9,
        "stats {step} N, frames {jump} N"
    );
    // the tick after the stall names it (a timing bit: no fault tick, no ramp-out)
    assert_eq!(stats.stalls.load(Ordering::Relaxed), 1);
    let bits = stats.fault_bits.load(Ordering::Relaxed);
    assert_ne!(bits & wire_bridge::faults::SERVO_STALLED, 0, "{bits:#x}");
    assert_eq!(stats.fault_ticks.load(Ordering::Relaxed), 0);
    println!(
        "FAULT-MATRIX|0.3 s stall at 5 kHz (mock clock oversleeps)|not ramped (timing): at most {jump:.3} N per tick (was 5.569 N)|yes|tests/stall.rs::a_stall_of_0_3_s_changes_the_force_by_at_most_slew_times_period_per_tick"
    );
}
