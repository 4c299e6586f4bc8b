//! haptic-server integration tests: the driver conformance suite on the simulated device and
//! the assembled servo tick on the paper's ring under a mock clock (deterministic, no sleeps).
use std::sync::Arc;
use std::sync::atomic::Ordering;

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::ModelParameters;
use haptic_server::config::ServerConfig;
use haptic_server::device::conformance;
use haptic_server::device::{
    DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState, ForceCommand,
    HapticDevice, SimulatedDevice, SimulatedParameters,
};
use haptic_server::ipc::TickSink;
use haptic_server::math::{Real, Vec3};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MockClock, Servo, run_loop};
use haptic_server::skeleton::ModelStage;
use shm_protocol::{AnchorFrame, DeviceFrame};

const MAX_FORCE: Real = 8.5;

#[test]
fn conformance_simulated_device() {
    conformance::conformance_all(|| SimulatedDevice::new(SimulatedParameters::default()).unwrap())
        .unwrap();
}

#[test]
fn conformance_simulated_device_with_noise() {
    conformance::conformance_all(|| {
        SimulatedDevice::new(SimulatedParameters {
            noise_std_m: 1e-4,
            seed: 99,
            ..Default::default()
        })
        .unwrap()
    })
    .unwrap();
}

/// Records what the servo publishes (tests only: allocates).
#[derive(Default)]
struct RecordingSink {
    frames: Vec<(AnchorFrame, DeviceFrame)>,
}

impl TickSink for RecordingSink {
    fn publish(&mut self, anchors: &AnchorFrame, device: &DeviceFrame) -> bool {
        self.frames.push((*anchors, *device));
        true
    }
}

fn ring_stage() -> ModelStage {
    let object = ring(&RingParameters::default()).unwrap();
    ModelStage::new(object, &ModelParameters::default(), 1).unwrap()
}

fn ring_servo<D: HapticDevice>(device: D) -> Servo<D, ModelStage, RecordingSink> {
    let cfg = ServerConfig::default_ring();
    let mut s = Servo::new(
        cfg.servo,
        device,
        ring_stage(),
        RecordingSink::default(),
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    s.start().unwrap();
    s
}

fn run_ticks<D: HapticDevice>(servo: &mut Servo<D, ModelStage, RecordingSink>, ticks: u64) {
    let mut clock = MockClock::new(1_000_000_000);
    let control = LoopControl::new(ticks);
    let _ = run_loop(servo, &mut clock, &control);
}

fn max_anchor_displacement(f: &AnchorFrame) -> Real {
    f.displacement[..f.anchor_count as usize]
        .iter()
        .map(|d| Vec3::new(d[0], d[1], d[2]).norm())
        .fold(0.0, Real::max)
}

#[test]
fn servo_presses_the_ring_and_anchors_return_after_release() {
    let dev = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
    let mut servo = ring_servo(dev);
    run_ticks(&mut servo, 1500);
    let frames = servo_frames(servo);
    // the default press: rest 0-0 s, press 0-0.4 s, hold 0.4-0.8 s, release 0.8-1.2 s, rest
    // 1.2-1.5 s (1 kHz ticks, tick k at about k ms)
    let hold = &frames[600].0;
    let rest = &frames[1400].0;
    assert!(hold.contact_count >= 1, "a region forms while pressing");
    assert!(
        max_anchor_displacement(hold) > 1e-6,
        "anchors move while pressing"
    );
    assert_eq!(rest.contact_count, 0, "the region is released");
    assert!(
        max_anchor_displacement(rest) < 1e-12,
        "anchors return to rest"
    );
    // the user is pushed back up (+z) while pressing down, never above the device maximum
    let f_hold = frames[600].1.commanded_force;
    let f_norm = Vec3::new(f_hold[0], f_hold[1], f_hold[2]).norm();
    // 0.3 mm into the ring: 5.6 N from the default model's force law (well inside the clamp,
    // so the test sees the physics, not the limiter)
    assert!(f_norm > 3.0 && f_norm < MAX_FORCE, "hold force {f_norm} N");
    assert!(
        f_hold[2] > 0.0,
        "force on the tool points out of the ring: {f_hold:?}"
    );
    for (_, d) in &frames {
        let f = Vec3::new(
            d.commanded_force[0],
            d.commanded_force[1],
            d.commanded_force[2],
        );
        assert!(f.iter().all(|x| x.is_finite()));
        assert!(f.norm() <= MAX_FORCE * (1.0 + 1e-12));
    }
    // sequence numbers count up by one from 0
    for (k, (a, d)) in frames.iter().enumerate() {
        assert_eq!(a.header.sequence, k as u64);
        assert_eq!(d.header.sequence, k as u64);
    }
}

fn servo_frames<D: HapticDevice>(
    servo: Servo<D, ModelStage, RecordingSink>,
) -> Vec<(AnchorFrame, DeviceFrame)> {
    let (_dev, sink) = servo.stop_into_parts();
    sink.frames
}

#[test]
fn servo_is_deterministic_under_the_mock_clock() {
    let run = || {
        let dev = SimulatedDevice::new(SimulatedParameters {
            noise_std_m: 2e-5,
            seed: 42,
            ..Default::default()
        })
        .unwrap();
        let mut servo = ring_servo(dev);
        run_ticks(&mut servo, 800);
        servo_frames(servo)
            .iter()
            .map(|(a, d)| (a.displacement, d.commanded_force))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

/// A device that reads NaN after `good` reads.
struct NanAfter {
    inner: SimulatedDevice,
    good: u64,
    reads: u64,
}

impl HapticDevice for NanAfter {
    fn info(&self) -> &DeviceInfo {
        self.inner.info()
    }
    fn open(&mut self) -> Result<(), DeviceOpenError> {
        self.inner.open()
    }
    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        self.inner.calibrate()
    }
    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault> {
        self.inner.enable_forces(on)
    }
    fn forces_enabled(&self) -> bool {
        self.inner.forces_enabled()
    }
    fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault> {
        self.reads += 1;
        self.inner.read(t_ns, state)?;
        if self.reads > self.good {
            state.device_t_tool.translation.vector.x = Real::NAN;
        }
        Ok(())
    }
    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        self.inner.write(command)
    }
    fn close(&mut self) {
        self.inner.close();
    }
}

#[test]
fn nan_reading_ramps_the_force_to_zero_and_is_counted() {
    // NaN from the middle of the hold (t = 0.6 s) on
    let dev = NanAfter {
        inner: SimulatedDevice::new(SimulatedParameters::default()).unwrap(),
        good: 600,
        reads: 0,
    };
    let mut servo = ring_servo(dev);
    run_ticks(&mut servo, 800);
    let stats = Arc::clone(servo.stats());
    let frames = servo_frames(servo);
    let fz = |k: usize| frames[k].1.commanded_force[2];
    assert!(fz(595) > 0.0, "pressing before the fault");
    // default ramp-out is 50 ms: zero by 60 ticks after the fault, and never rising
    for k in 601..700 {
        assert!(
            fz(k) <= fz(k - 1) + 1e-12,
            "tick {k}: ramp-out must not rise"
        );
    }
    assert_eq!(fz(700), 0.0);
    assert!(
        frames.iter().all(
            |(a, d)| a.displacement.as_flattened().iter().all(|x| x.is_finite())
                && d.position.iter().all(|x| x.is_finite())
        ),
        "nothing non-finite on the wire"
    );
    assert!(stats.fault_ticks.load(Ordering::Relaxed) >= 200);
    assert_ne!(
        stats.fault_bits.load(Ordering::Relaxed) & DeviceFault::NonFiniteReading.bit(),
        0
    );
}

#[test]
fn overruns_are_counted_from_lateness() {
    let dev = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
    let cfg = ServerConfig::default_ring();
    let stats = Arc::new(ServoStats::default());
    let mut servo = Servo::new(
        cfg.servo,
        dev,
        ring_stage(),
        haptic_server::ipc::DiscardSink,
        Arc::clone(&stats),
    )
    .unwrap();
    servo.start().unwrap();
    // every third wake-up is 1.5 periods late -> one overrun per three ticks
    let mut clock = MockClock::with_lateness(0, vec![0, 0, 1_500_000]);
    let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(300));
    let overruns = stats.overruns.load(Ordering::Relaxed);
    let ticks = stats.ticks.load(Ordering::Relaxed);
    assert!(ticks >= 300);
    // wake-ups k = 2, 5, 8, ... are late by 1.5 periods; the others by 0 or 0.5 periods
    let l = stats.lateness.snapshot();
    assert_eq!(l.max, 1_500_000);
    let late: u64 = (0..shm_protocol::HISTOGRAM_BUCKETS)
        .filter(|&i| shm_protocol::histogram_bucket_upper_ns(i) > 1_000_000)
        .map(|i| l.buckets[i])
        .sum();
    assert_eq!(
        overruns, late,
        "every tick late by more than a period is an overrun"
    );
    assert!(overruns.abs_diff(ticks / 3) <= 1, "{overruns} of {ticks}");
}
