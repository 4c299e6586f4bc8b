//! The OpenHaptics driver's real FFI path (`cfg(openhaptics_sdk)`) against the stand-in
//! libHD (`crates/hd-standin`, feature `hd-standin`): `cargo test -p haptic-server --features
//! hd-standin --test openhaptics_standin`.
//!
//! Every test takes the one stand-in device exclusively, drives the driver (alone, behind the
//! limiter, or in the whole servo on the paper's ring), and asserts on what the stand-in
//! recorded: the force of every HD frame, enable/disable in order. No sleeping-and-hoping:
//! every wait is a condition with a deadline; the assertions are counts and bounds.
#![cfg(feature = "hd-standin")]

use std::sync::Arc;
use std::time::Duration;

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use haptic_server::device::openhaptics::callback::{
    CALLBACK_PANICKED, WATCHDOG_RAMP_FRAMES, WATCHDOG_STALE_FRAMES,
};
use haptic_server::device::openhaptics::standin::{Calibration, Event, Pose, StandIn, hd};
use haptic_server::device::openhaptics::{
    CalibrationOutcome, CallbackFaultInjector, OpenHapticsDevice,
};
use haptic_server::device::{
    DeviceFault, DeviceOpenError, DeviceState, ForceCommand, ForceLimiter, HapticDevice,
    LimiterParameters, conformance,
};
use haptic_server::ipc::TickSink;
use haptic_server::math::{Iso3, Real, Vec3};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MonotonicClock, Servo, ServoConfig, run_loop};
use shm_protocol::{AnchorFrame, DeviceFrame};

const WAIT: Duration = Duration::from_secs(20);
const FRAME_NS: u64 = 1_000_000;

fn norm(f: [f64; 3]) -> f64 {
    (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt()
}

/// (frame number, motor force) of every frame event.
fn motor_frames(events: &[Event]) -> Vec<(u64, [f64; 3])> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Frame { n, .. } => Some((*n, e.motor_force().unwrap_or([0.0; 3]))),
            _ => None,
        })
        .collect()
}

fn no_ramp() -> LimiterParameters {
    LimiterParameters {
        ramp_in_s: 0.0,
        ..LimiterParameters::default()
    }
}

fn push(f: Vec3) -> ForceCommand {
    ForceCommand {
        force: f,
        torque: Vec3::zeros(),
    }
}

/// Opens the driver behind a limiter and writes `f` on `frames` HD frames.
fn press(l: &mut ForceLimiter<OpenHapticsDevice>, f: Vec3, frames: u64) {
    for _ in 0..frames {
        let t = l.wait_frame(20 * FRAME_NS).expect("HD frames keep coming");
        let mut s = DeviceState::default();
        let _ = l.read(t, &mut s);
        let _ = l.write(t, &push(f)).unwrap();
    }
}

fn opened(params: LimiterParameters) -> ForceLimiter<OpenHapticsDevice> {
    let mut l = ForceLimiter::new(OpenHapticsDevice::new(None), params);
    l.open().unwrap();
    l.set_tick_period_ns(FRAME_NS);
    l.enable().unwrap();
    l
}

#[test]
fn the_conformance_suite_passes_on_the_openhaptics_driver() {
    let _hd = StandIn::exclusive();
    conformance::conformance_all(|| OpenHapticsDevice::new(None)).unwrap();
    // the stand-in has a scheduler: the device-clocked frames are checked too
    conformance::conformance_clocking(|| OpenHapticsDevice::new(None), true).unwrap();
}

#[test]
fn open_reads_the_devices_own_numbers() {
    let hd = StandIn::exclusive();
    hd.configure(|c| {
        c.model = "Touch".into();
        c.max_force_n = 3.3;
        c.max_continuous_force_n = 0.88;
        c.update_rate_hz = 1000;
    });
    let l = opened(no_ramp());
    let i = l.device().info();
    assert_eq!(i.name, "Touch");
    assert_eq!((i.max_force_n, i.max_continuous_force_n), (3.3, 0.88));
    assert_eq!(l.max_force(), 3.3, "the limiter's peak cap is the device's");
    assert_eq!(l.continuous_limit(), Some((0.88, 2.0)));
    assert_eq!(
        l.device().hd_frame().centre_hd_mm,
        Vec3::new(0.0, 10.0, -35.0)
    );
    assert!(l.device().reports_velocity());
    assert_eq!(
        l.device().calibration_outcome(),
        CalibrationOutcome::Calibrated
    );
    assert_eq!(hd.pending_errors(), 0, "the error stack is cleared at open");
}

#[test]
fn the_device_velocity_is_used_when_it_reports_one() {
    let hd = StandIn::exclusive();
    let c = hd.usable_centre_mm();
    hd.set_pose(Pose {
        velocity_mm_s: [0.0, -100.0, 0.0],
        ..Pose::at(c)
    });
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::zeros(), 3);
    // HD -y (down) at 0.1 m/s -> the device frame's -z
    let v = l.device().measured_velocity().unwrap();
    assert!((v - Vec3::new(0.0, 0.0, -0.1)).norm() < 1e-12, "{v:?}");
    drop(l);
    hd.configure(|c| c.reports_velocity = false);
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::zeros(), 3);
    assert_eq!(l.device().measured_velocity(), None);
}

/// The servo thread stalls (holds the device, stops writing): the HD callback's watchdog
/// ramps the last force to zero and disables output within WATCHDOG_STALE_FRAMES +
/// WATCHDOG_RAMP_FRAMES frames of the last write, monotonically; the driver reports it;
/// writing zero again re-arms it.
#[test]
fn a_stalled_servo_thread_has_its_force_ramped_to_zero_and_output_disabled() {
    let hd = StandIn::exclusive();
    let (go_tx, go_rx) = std::sync::mpsc::channel::<()>();
    let (last_tx, last_rx) = std::sync::mpsc::channel::<u64>();
    let servo = std::thread::spawn(move || {
        let mut l = opened(no_ramp());
        press(&mut l, Vec3::new(0.0, 0.0, 1.0), 100);
        let _ = last_tx.send(l.device().frames());
        // the stall: the thread holds the device and writes nothing
        go_rx.recv().unwrap();
        let mut s = DeviceState::default();
        let stalled = l.read(1, &mut s);
        // the servo comes back: its own ramp-out is zero; writing zero re-arms the watchdog
        press(&mut l, Vec3::zeros(), 5);
        let rearmed = l.read(2, &mut s);
        (stalled, rearmed, l.device().watchdog_trips())
    });
    let last_write_frame = last_rx.recv_timeout(WAIT).unwrap();
    let stalled_off = hd.wait_for(WAIT, |ev, _| {
        let last_push = ev
            .iter()
            .rposition(|e| e.motor_force().is_some_and(|f| norm(f) > 0.0));
        last_push.is_some_and(|i| ev[i..].contains(&Event::Disable(hd::HD_FORCE_OUTPUT)))
    });
    assert!(stalled_off, "the watchdog never disabled the output");
    assert!(!hd.output_enabled());
    let frames = motor_frames(&hd.events());
    let first_zero = frames
        .iter()
        .find(|(n, f)| *n > last_write_frame && norm(*f) == 0.0)
        .unwrap()
        .0;
    let bound = u64::from(WATCHDOG_STALE_FRAMES + WATCHDOG_RAMP_FRAMES) + 2;
    assert!(
        first_zero - last_write_frame <= bound,
        "zero {} frames after the last write (bound {bound})",
        first_zero - last_write_frame
    );
    let ramp: Vec<f64> = frames
        .iter()
        .filter(|(n, _)| *n >= last_write_frame && *n <= first_zero)
        .map(|(_, f)| norm(*f))
        .collect();
    assert!(
        ramp.windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "the ramp falls monotonically: {ramp:?}"
    );
    assert!(
        ramp.iter().any(|f| *f > 0.0 && *f < 0.99),
        "a ramp, not a step: {ramp:?}"
    );
    go_tx.send(()).unwrap();
    let (stalled, rearmed, trips) = servo.join().unwrap();
    assert_eq!(
        stalled,
        Err(DeviceFault::Io),
        "the driver reports the stall"
    );
    assert_eq!(rearmed, Ok(()), "re-armed after the servo wrote zero");
    assert_eq!(trips, 1);
    // the servo's thread ended: Drop closed the device
    assert!(!hd.initialized());
}

/// The servo thread panics: the unwinding drops the device, which sends a zero-force frame,
/// disables output, stops the scheduler and releases the device, in that order.
#[test]
fn a_panicking_servo_thread_leaves_zero_force_and_output_disabled() {
    let hd = StandIn::exclusive();
    let servo = std::thread::spawn(|| {
        let mut l = opened(no_ramp());
        press(&mut l, Vec3::new(0.0, 0.0, 1.5), 50);
        panic!("servo thread panic (test)");
    });
    assert!(servo.join().is_err());
    assert_stop_order(&hd.events());
}

/// The order at a stop: the last force, then a frame of zero force with output still on,
/// then output off, then the scheduler stopped, then the device released.
fn assert_stop_order(ev: &[Event]) {
    let last_push = ev
        .iter()
        .rposition(|e| e.motor_force().is_some_and(|f| norm(f) > 0.0))
        .expect("some force was sent");
    let disable = last_push
        + ev[last_push..]
            .iter()
            .position(|e| *e == Event::Disable(hd::HD_FORCE_OUTPUT))
            .expect("output disabled after the last force");
    assert!(
        matches!(ev[disable - 1], Event::Frame { force, output: true, .. } if norm(force) == 0.0),
        "a zero-force frame right before the disable: {:?}",
        &ev[disable.saturating_sub(3)..(disable + 1).min(ev.len())]
    );
    let stopped = ev
        .iter()
        .rposition(|e| *e == Event::SchedulerStopped)
        .expect("scheduler stopped");
    let released = ev
        .iter()
        .rposition(|e| *e == Event::DeviceDisabled)
        .expect("device released");
    assert!(disable < stopped && stopped < released, "{ev:?}");
    assert!(
        ev[disable..]
            .iter()
            .all(|e| !matches!(e, Event::Frame { output: true, .. })),
        "no frame with output on after the disable"
    );
}

#[test]
fn stop_sends_a_final_zero_force_frame_then_disables_output() {
    let hd = StandIn::exclusive();
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::new(0.0, 0.0, 2.0), 100);
    l.shutdown();
    assert_stop_order(&hd.events());
    assert_eq!(
        hd.pending_errors(),
        0,
        "the error stack is cleared at close"
    );
    assert_eq!(hd.scheduled(), 0);
    // dropping an open device does the same
    let hd2 = hd;
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::new(0.0, 0.0, 2.0), 100);
    drop(l);
    assert_stop_order(&hd2.events());
}

/// A device reporting 3.3 N peak and 0.88 N continuous: pressed with 10 N for many windows,
/// no frame ever gets more than 3.3 N (the stand-in would raise HD_EXCEEDED_MAX_FORCE), the
/// peak is used at first, and the sustained press settles at the continuous rating.
#[test]
fn a_3_3_n_device_gets_no_more_and_a_sustained_press_settles_at_its_continuous_rating() {
    let hd = StandIn::exclusive();
    hd.configure(|c| {
        c.max_force_n = 3.3;
        c.max_continuous_force_n = 0.88;
    });
    let window_s = 0.1;
    let mut l = opened(LimiterParameters {
        continuous_window_s: Some(window_s),
        ..no_ramp()
    });
    assert_eq!(l.continuous_limit(), Some((0.88, window_s)));
    press(&mut l, Vec3::new(0.0, 0.0, 10.0), 1500);
    let ms = l.mean_square_force();
    l.shutdown();
    assert!(ms <= 0.88 * 0.88 + 1e-9, "mean square {ms} N^2");
    assert_eq!(hd.over_limit_frames(), 0);
    let forces: Vec<f64> = motor_frames(&hd.events())
        .iter()
        .map(|(_, f)| norm(*f))
        .collect();
    let max = forces.iter().copied().fold(0.0, Real::max);
    assert!(max <= 3.3 + 1e-12, "max {max} N");
    assert!(max > 3.0, "a short press may use the peak: max {max} N");
    let pushing: Vec<f64> = forces.iter().copied().filter(|f| *f > 0.0).collect();
    let tail = &pushing[pushing.len() - 200..];
    assert!(
        tail.iter().all(|f| *f <= 0.88 + 1e-9 && *f > 0.85),
        "sustained: {:?}",
        &tail[..5]
    );
}

#[test]
fn an_uncalibrated_device_is_calibrated_at_open_when_it_can_be() {
    let hd = StandIn::exclusive();
    hd.configure(|c| {
        c.calibration = Calibration::NeedsUpdate;
        c.calibration_styles = hd::HD_CALIBRATION_AUTO;
    });
    let l = opened(no_ramp());
    assert_eq!(
        l.device().calibration_outcome(),
        CalibrationOutcome::Updated {
            style: hd::HD_CALIBRATION_AUTO
        }
    );
    assert_eq!(hd.calibration(), Calibration::Ok);
    assert!(
        hd.events()
            .contains(&Event::CalibrationUpdate(hd::HD_CALIBRATION_AUTO))
    );
}

#[test]
fn an_uncalibrated_device_that_needs_the_inkwell_is_refused_with_the_fix() {
    let hd = StandIn::exclusive();
    hd.configure(|c| {
        c.calibration = Calibration::NeedsManualInput;
        c.calibration_styles = hd::HD_CALIBRATION_INKWELL;
    });
    let mut d = OpenHapticsDevice::new(None);
    let e = d.open().unwrap_err();
    assert!(matches!(e, DeviceOpenError::NotCalibrated { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("inkwell") && msg.contains("start again"),
        "{msg}"
    );
    assert!(!hd.initialized(), "the device is released");
    assert!(!hd.scheduler_running());
    assert_eq!(hd.pending_errors(), 0);
    assert!(
        !hd.events().iter().any(|e| matches!(e, Event::Enable(_))),
        "no force output on a refused device"
    );
}

#[test]
fn a_fatal_scheduler_error_ends_the_callback_with_zero_force_and_output_off() {
    let hd = StandIn::exclusive();
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::new(0.0, 0.0, 1.0), 50);
    hd.push_error(hd::HD_TIMER_ERROR);
    assert!(hd.wait_for(WAIT, |ev, _| {
        ev.contains(&Event::Disable(hd::HD_FORCE_OUTPUT))
    }));
    let mut s = DeviceState::default();
    let mut got = Ok(());
    for _ in 0..5 {
        got = l.read(1, &mut s);
    }
    assert_eq!(
        got,
        Err(DeviceFault::Vendor {
            code: hd::HD_TIMER_ERROR
        })
    );
    assert_eq!(
        l.wait_frame(5 * FRAME_NS),
        Err(DeviceFault::SchedulerStopped)
    );
    assert_eq!(hd.scheduled(), 0, "the callback ended (HD_CALLBACK_DONE)");
    let ev = hd.events();
    let off = ev
        .iter()
        .position(|e| *e == Event::Disable(hd::HD_FORCE_OUTPUT))
        .unwrap();
    assert!(matches!(ev[off - 1], Event::Frame { force, .. } if norm(force) == 0.0));
}

#[test]
fn a_force_error_latches_the_output_off_until_forces_are_enabled_again() {
    let hd = StandIn::exclusive();
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::new(0.0, 0.0, 1.0), 50);
    hd.push_error(hd::HD_EXCEEDED_MAX_VELOCITY);
    press(&mut l, Vec3::new(0.0, 0.0, 1.0), 50);
    assert!(!hd.output_enabled(), "latched off");
    let mut s = DeviceState::default();
    assert_eq!(
        l.read(1, &mut s),
        Err(DeviceFault::Vendor {
            code: hd::HD_EXCEEDED_MAX_VELOCITY
        })
    );
    let ev = hd.events();
    let lib_off = ev
        .iter()
        .position(|e| matches!(e, Event::LibraryForceOff(_)))
        .unwrap();
    assert!(
        !ev[lib_off..].iter().any(|e| matches!(e, Event::Enable(_))),
        "the driver never re-enables on its own"
    );
    // an explicit enable clears the latch
    l.disable_output();
    l.enable().unwrap();
    press(&mut l, Vec3::new(0.0, 0.0, 1.0), 5);
    assert!(hd.output_enabled());
}

/// Records the device frames of every tick (tests only: allocates).
#[derive(Default)]
struct Frames(Vec<DeviceFrame>);

impl TickSink for Frames {
    fn publish(&mut self, _a: &AnchorFrame, d: &DeviceFrame) -> bool {
        self.0.push(*d);
        true
    }
}

/// The whole servo on the paper's ring (top at z = 0.140 m, the probe 10 mm), the device
/// origin 15 mm above the top, run device-clocked by the stand-in's frames on its own thread.
fn ring_servo(ticks: u64) -> std::thread::JoinHandle<(Vec<DeviceFrame>, Arc<ServoStats>)> {
    std::thread::spawn(move || {
        let object = ring(&RingParameters::default()).unwrap();
        let model = BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap();
        let stats = Arc::new(ServoStats::default());
        let config = ServoConfig {
            world_t_device: Iso3::translation(0.0, 0.0, 0.155),
            limiter: LimiterParameters {
                ramp_in_s: 0.05,
                ..LimiterParameters::default()
            },
            ..ServoConfig::default()
        };
        let mut servo = Servo::new(
            config,
            OpenHapticsDevice::new(None),
            model,
            Frames::default(),
            Arc::clone(&stats),
        )
        .unwrap();
        servo.start().unwrap();
        let mut clock = MonotonicClock;
        let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(ticks));
        let (_dev, sink) = servo.stop_into_parts();
        (sink.0, stats)
    })
}

/// Pushing the stylus down (HD -y) 6 mm from the workspace centre presses the ring's top
/// down: the force the stylus feels is up (HD +y), never down or sideways.
#[test]
fn pressing_the_stylus_down_presses_the_ring_down() {
    let hd = StandIn::exclusive();
    let c = hd.usable_centre_mm();
    hd.set_script(move |n| {
        let d = (n as f64 / 300.0).min(1.0) * 6.0;
        Pose::at([c[0], c[1] - d, c[2]])
    });
    let servo = ring_servo(1200);
    let (frames, _stats) = servo.join().unwrap();
    let fs = motor_frames(&hd.events());
    let up = fs
        .iter()
        .filter(|(_, f)| f[1] > 0.3 && f[0].abs() < 0.2 * f[1] && f[2].abs() < 0.2 * f[1])
        .count();
    assert!(up > 100, "frames pushing the stylus up: {up}");
    assert!(
        fs.iter().all(|(_, f)| f[1] >= -1e-9),
        "the ring never pulls the stylus down"
    );
    // and the tool went down in the scene (z-up)
    let z0 = frames.first().unwrap().position[2];
    let z1 = frames.last().unwrap().position[2];
    assert!(
        (z0 - 0.155).abs() < 1e-3 && (z0 - z1 - 0.006).abs() < 1e-3,
        "{z0} -> {z1}"
    );
}

/// An injected HD_COMM_ERROR while pressing: zero force on the motors while it lasts (output
/// stays on), the fault on the servo's frames (telemetry), the force back once cleared.
#[test]
fn a_comm_error_gives_zero_force_is_reported_and_recovers() {
    let hd = StandIn::exclusive();
    let c = hd.usable_centre_mm();
    hd.set_pose(Pose::at([c[0], c[1] - 5.5, c[2]]));
    let servo = ring_servo(2500);
    let pushing = |ev: &[Event], from: usize| {
        ev[from..]
            .iter()
            .filter(|e| e.motor_force().is_some_and(|f| f[1] > 0.2))
            .count()
    };
    assert!(
        hd.wait_for(WAIT, |ev, _| pushing(ev, 0) > 50),
        "never pressed"
    );
    let f0 = hd.frames();
    let i0 = hd.events().len();
    hd.inject_error(hd::HD_COMM_ERROR);
    assert!(hd.wait_frames(200, WAIT));
    let f1 = hd.frames();
    hd.clear_error();
    let i1 = hd.events().len();
    assert!(
        hd.wait_for(WAIT, |ev, _| pushing(ev, i1) > 20),
        "the force never came back"
    );
    let (frames, stats) = servo.join().unwrap();
    let ev = hd.events();
    let during: Vec<[f64; 3]> = motor_frames(&ev[i0..i1])
        .into_iter()
        .filter(|(n, _)| *n >= f0 + 2 && *n < f1)
        .map(|(_, f)| f)
        .collect();
    assert!(during.len() > 150);
    assert!(
        during.iter().all(|f| norm(*f) == 0.0),
        "zero force while the error lasts"
    );
    assert!(
        !ev[i0..i1].contains(&Event::Disable(hd::HD_FORCE_OUTPUT)),
        "a transient error keeps the output enabled"
    );
    let vendor = wire_bridge::faults::DEVICE_VENDOR_ERROR;
    let faulted = frames.iter().filter(|d| d.faults & vendor != 0).count();
    assert!(faulted > 100, "frames naming the vendor error: {faulted}");
    assert!(stats.fault_ticks.load(std::sync::atomic::Ordering::Relaxed) > 100);
    assert_eq!(
        frames.last().unwrap().faults & vendor,
        0,
        "no vendor fault left at the end"
    );
}

/// The `--check` routine: the device described, a zero-force loop on its frames with every
/// frame counted, nothing but zero force sent, output enabled then disabled.
#[test]
fn the_check_describes_the_device_and_runs_a_zero_force_loop() {
    use haptic_server::command::check::{check_device, describe_openhaptics};
    let hd = StandIn::exclusive();
    hd.configure(|c| c.model = "Touch".into());
    let f0 = hd.frames();
    let r = check_device(OpenHapticsDevice::new(None), describe_openhaptics, 0.3).unwrap();
    let text = r.lines().join("\n");
    for want in [
        "model: Touch",
        "peak 3.30 N",
        "continuous 0.88 N",
        "calibration: calibrated",
    ] {
        assert!(text.contains(want), "{want:?} in\n{text}");
    }
    let ev = hd.events();
    let frames = motor_frames(&ev);
    assert!(
        r.frames > 0 && r.frames <= hd.frames() - f0,
        "{} frames counted",
        r.frames
    );
    assert_eq!(r.faulted, 0, "{:?}", r.last_fault);
    assert!(frames.iter().all(|(_, f)| norm(*f) == 0.0));
    assert!(ev.contains(&Event::Enable(hd::HD_FORCE_OUTPUT)));
    assert!(!hd.output_enabled() && !hd.initialized());
}

/// `haptic-server run --device openhaptics --check`, the binary built with the stand-in: exit
/// 0, the model and the measured rate printed.
#[test]
fn the_check_command_prints_model_limits_calibration_and_rate() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_haptic-server"))
        .args(["run", "--device", "openhaptics", "--check"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("--check did not end within 60 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for want in [
        "model: HD stand-in",
        "limits: peak",
        "calibration: calibrated",
        "Hz measured",
    ] {
        assert!(stdout.contains(want), "{want:?} in\n{stdout}");
    }
}

/// A panic inside the HD scheduler callback (injected after `hdBeginFrame`, before the force
/// is set) is caught at the FFI boundary: the process goes on (no abort), the open frame
/// ends with zero force, output goes off, the callback ends (unscheduled), and the driver
/// latches the fault: every read is `Vendor { CALLBACK_PANICKED }` and `wait_frame`
/// `SchedulerStopped`. Closing then stops the scheduler and releases the device in the usual
/// order.
#[test]
fn a_panic_in_the_hd_callback_ends_it_with_zero_force_output_off_and_a_latched_fault() {
    let hd = StandIn::exclusive();
    let mut l = opened(no_ramp());
    press(&mut l, Vec3::new(0.0, 0.0, 1.5), 50);
    let before = hd.frames();
    l.device().inject_callback_panic(1);
    assert!(
        hd.wait_for(WAIT, |ev, _| {
            ev.contains(&Event::Disable(hd::HD_FORCE_OUTPUT))
        }),
        "the output was never disabled after the panic"
    );
    assert!(
        hd.wait_for(WAIT, |_, _| hd.scheduled() == 0),
        "the callback was not unscheduled"
    );
    assert_eq!(l.device().callback_panics(), 1);
    let ev = hd.events();
    let off = ev
        .iter()
        .position(|e| *e == Event::Disable(hd::HD_FORCE_OUTPUT))
        .unwrap();
    assert!(
        matches!(ev[off - 1], Event::Frame { force, output: true, n } if norm(force) == 0.0 && n > before),
        "the frame the panic was in ends with zero force: {:?}",
        &ev[off.saturating_sub(3)..off + 1]
    );
    let pushed = motor_frames(&ev[..off - 1])
        .iter()
        .filter(|(_, f)| norm(*f) > 1.0)
        .count();
    assert!(
        pushed > 10,
        "it was pushing before the panic: {pushed} frames"
    );
    let Event::Frame { n: zero_at, .. } = ev[off - 1] else {
        unreachable!()
    };
    // the HD frames from the injection to the one that panicked (and went out with zero force)
    println!(
        "FAULT-MATRIX|panic in the HD scheduler callback (OpenHaptics on the stand-in libHD, 1.5 N pressed)|{} HD frame(s): the frame it panicked in goes out with zero force, then output off|no: the callback ends (`CALLBACK_PANICKED` on every read, `SchedulerStopped`), clean close|tests/openhaptics_standin.rs::a_panic_in_the_hd_callback_ends_it_with_zero_force_output_off_and_a_latched_fault",
        zero_at - before
    );
    let mut s = DeviceState::default();
    for _ in 0..3 {
        assert_eq!(
            l.read(1, &mut s),
            Err(DeviceFault::Vendor {
                code: CALLBACK_PANICKED
            }),
            "the fault is latched on every read"
        );
    }
    assert_eq!(
        l.wait_frame(5 * FRAME_NS),
        Err(DeviceFault::SchedulerStopped)
    );
    // the servo goes on writing: nothing reaches the motors
    let _ = l.write(2, &push(Vec3::new(0.0, 0.0, 1.5)));
    assert!(!hd.output_enabled());
    assert!(hd.initialized(), "the device is still ours until close");
    l.shutdown();
    assert_stop_order(&hd.events());
    assert!(!hd.initialized() && !hd.scheduler_running());
    assert_eq!(hd.pending_errors(), 0);
}

/// What the servo on the stand-in's frames hands out while it runs.
struct Running {
    join: std::thread::JoinHandle<Vec<DeviceFrame>>,
    stats: Arc<ServoStats>,
    injector: CallbackFaultInjector,
    control: Arc<LoopControl>,
}

/// [`ring_servo`] until told to stop, handing out its statistics and the callback's fault
/// injector once the device is open.
fn ring_servo_running() -> Running {
    let (tx, rx) = std::sync::mpsc::channel();
    let control = Arc::new(LoopControl::new(0));
    let ctl = Arc::clone(&control);
    let join = std::thread::spawn(move || {
        let object = ring(&RingParameters::default()).unwrap();
        let model = BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap();
        let stats = Arc::new(ServoStats::default());
        let config = ServoConfig {
            world_t_device: Iso3::translation(0.0, 0.0, 0.155),
            limiter: LimiterParameters {
                ramp_in_s: 0.05,
                ..LimiterParameters::default()
            },
            ..ServoConfig::default()
        };
        let mut servo = Servo::new(
            config,
            OpenHapticsDevice::new(None),
            model,
            Frames::default(),
            Arc::clone(&stats),
        )
        .unwrap();
        servo.start().unwrap();
        tx.send((
            Arc::clone(&stats),
            servo.limiter().device().fault_injector(),
        ))
        .unwrap();
        let mut clock = MonotonicClock;
        let _ = run_loop(&mut servo, &mut clock, &ctl);
        let (_dev, sink) = servo.stop_into_parts();
        sink.0
    });
    let (stats, injector) = rx.recv_timeout(WAIT).expect("the servo started");
    Running {
        join,
        stats,
        injector,
        control,
    }
}

fn wait_until(mut pred: impl FnMut() -> bool) -> bool {
    let deadline = std::time::Instant::now() + WAIT;
    while std::time::Instant::now() < deadline {
        if pred() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

fn pushing_frames(ev: &[Event]) -> usize {
    ev.iter()
        .filter(|e| e.motor_force().is_some_and(|f| f[1] > 0.2))
        .count()
}

/// The whole servo pressing the ring when the HD callback panics: the process lives, the
/// motors get zero force and output off at once, the servo names the fault on its frames
/// (`device_vendor_error`, then `device_scheduler_stopped`), latches it and stops cleanly
/// when asked.
#[test]
fn a_panic_in_the_hd_callback_under_the_servo_is_named_and_leaves_zero_force() {
    let hd = StandIn::exclusive();
    let c = hd.usable_centre_mm();
    hd.set_pose(Pose::at([c[0], c[1] - 5.5, c[2]]));
    let run = ring_servo_running();
    assert!(
        hd.wait_for(WAIT, |ev, _| pushing_frames(ev) > 50),
        "never pressed"
    );
    let i0 = hd.events().len();
    run.injector.panic_in(1);
    assert!(wait_until(|| run.injector.panics_caught() == 1));
    assert!(hd.wait_for(WAIT, |ev, _| {
        ev[i0..].contains(&Event::Disable(hd::HD_FORCE_OUTPUT))
    }));
    let stopped = wire_bridge::faults::DEVICE_SCHEDULER_STOPPED;
    let vendor = wire_bridge::faults::DEVICE_VENDOR_ERROR;
    assert!(
        wait_until(|| {
            let bits = run
                .stats
                .fault_bits
                .load(std::sync::atomic::Ordering::Relaxed);
            bits & stopped != 0 && bits & vendor != 0
        }),
        "the servo never named the fault"
    );
    let ev = hd.events();
    let off = i0
        + ev[i0..]
            .iter()
            .position(|e| *e == Event::Disable(hd::HD_FORCE_OUTPUT))
            .unwrap();
    assert!(
        matches!(ev[off - 1], Event::Frame { force, .. } if norm(force) == 0.0),
        "zero force in the panic's frame"
    );
    assert!(
        !ev[off..]
            .iter()
            .any(|e| matches!(e, Event::Frame { .. } | Event::Enable(_))),
        "no frame after the callback ended"
    );
    run.control.request_stop();
    let frames = run.join.join().expect("the servo thread ends cleanly");
    let named = frames.iter().filter(|d| d.faults & vendor != 0).count();
    assert!(named > 0, "frames naming the vendor error: {named}");
    assert!(
        frames.iter().all(|d| d
            .commanded_force
            .iter()
            .chain(&d.position)
            .all(|x| x.is_finite())),
        "nothing non-finite on the wire"
    );
    assert!(!hd.initialized() && !hd.scheduler_running());
}

/// The HD scheduler stops delivering frames for a while (paused: a hung HD thread) while the
/// servo presses: the reading is not renewed, so it keeps its timestamp and the tick names a
/// frozen reading (and the stopped scheduler) and latches; when frames come again the servo
/// recovers and presses again, with no fault left.
#[test]
fn a_paused_hd_scheduler_is_a_frozen_reading_and_the_servo_recovers() {
    let hd = StandIn::exclusive();
    let c = hd.usable_centre_mm();
    hd.set_pose(Pose::at([c[0], c[1] - 5.5, c[2]]));
    let run = ring_servo_running();
    assert!(
        hd.wait_for(WAIT, |ev, _| pushing_frames(ev) > 50),
        "never pressed"
    );
    let frozen = wire_bridge::faults::SERVO_FROZEN_READING;
    let stopped = wire_bridge::faults::DEVICE_SCHEDULER_STOPPED;
    hd.pause_scheduler(true);
    let named = wait_until(|| {
        let bits = run
            .stats
            .fault_bits
            .load(std::sync::atomic::Ordering::Relaxed);
        bits & frozen != 0 && bits & stopped != 0
    });
    hd.pause_scheduler(false);
    assert!(named, "the servo never named the frozen reading");
    let i1 = hd.events().len();
    assert!(
        hd.wait_for(WAIT, |ev, _| pushing_frames(&ev[i1..]) > 50),
        "the force never came back"
    );
    run.control.request_stop();
    let frames = run.join.join().unwrap();
    let frozen_frames = frames.iter().filter(|d| d.faults & frozen != 0).count();
    assert!(
        frozen_frames > 0,
        "frames naming the frozen reading: {frozen_frames}"
    );
    let first_frozen = frames.iter().position(|d| d.faults & frozen != 0).unwrap();
    let recovered = frames[first_frozen..]
        .iter()
        .position(|d| d.faults == 0)
        .expect("a fault-free frame after the pause");
    assert!(recovered > 0);
    assert_eq!(frames.last().unwrap().faults & (frozen | stopped), 0);
    let first_stopped = frames.iter().position(|d| d.faults & stopped != 0).unwrap();
    println!(
        "FAULT-MATRIX|HD scheduler paused (OpenHaptics on the stand-in: no frames, the reading not renewed)|no HD frames while paused; the servo names `device_scheduler_stopped` at once and `frozen_reading` {} ticks later (each tick waits 50 ms for a frame), latched|yes: no fault bit from the first tick with frames again; the force ramps back in after `RECOVERY_TICKS` healthy ticks (the stand-in sees it pressing again)|tests/openhaptics_standin.rs::a_paused_hd_scheduler_is_a_frozen_reading_and_the_servo_recovers",
        first_frozen - first_stopped
    );
}
