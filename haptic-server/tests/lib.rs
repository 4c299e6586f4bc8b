//! haptic-server integration tests: the driver conformance suite on the simulated device and
//! the assembled servo tick on the paper's ring under a mock clock (deterministic, no sleeps).
use std::sync::Arc;
use std::sync::atomic::Ordering;

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use haptic_server::config::ServerConfig;
use haptic_server::device::conformance;
use haptic_server::device::{
    DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState, ForceCommand,
    HapticDevice, ReplayDevice, SimulatedDevice, SimulatedParameters,
};
use haptic_server::ipc::TickSink;
use haptic_server::math::{Real, Vec3};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MockClock, Servo, ServoConfig, run_loop};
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

/// The paper's ring with the model's default parameters.
fn ring_stage() -> BeamSkeletonModel {
    let object = ring(&RingParameters::default()).unwrap();
    BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap()
}

/// The servo configuration that goes with `SimulatedParameters::default()`: the device origin
/// on the ring's top (z = 0.140 m) plus the 10 mm probe radius, so the default script's
/// 0.3 mm press indents the ring.
fn ring_servo_config() -> ServoConfig {
    ServoConfig {
        world_t_device: haptic_server::math::Iso3::translation(0.0, 0.0, 0.150),
        probe: deform_core::contact::Probe::Sphere { radius: 0.010 },
        ..ServoConfig::default()
    }
}

fn ring_servo<D: HapticDevice>(device: D) -> Servo<D, BeamSkeletonModel, RecordingSink> {
    let mut s = Servo::new(
        ring_servo_config(),
        device,
        ring_stage(),
        RecordingSink::default(),
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    s.start().unwrap();
    s
}

fn run_ticks<D: HapticDevice>(servo: &mut Servo<D, BeamSkeletonModel, RecordingSink>, ticks: u64) {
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
    servo: Servo<D, BeamSkeletonModel, RecordingSink>,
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
    let stats = Arc::new(ServoStats::default());
    let mut servo = Servo::new(
        ring_servo_config(),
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

/// A simulated ring session's device frames (1500 ticks under the mock clock).
fn simulated_ring_session() -> Vec<(AnchorFrame, DeviceFrame)> {
    let dev = SimulatedDevice::new(SimulatedParameters {
        noise_std_m: 1e-5,
        seed: 7,
        ..Default::default()
    })
    .unwrap();
    let mut servo = ring_servo(dev);
    run_ticks(&mut servo, 1500);
    servo_frames(servo)
}

#[test]
fn conformance_replay_device() {
    let frames: Vec<DeviceFrame> = simulated_ring_session().iter().map(|f| f.1).collect();
    conformance::conformance_all(|| ReplayDevice::from_frames(&frames).unwrap()).unwrap();
}

/// Record a simulated session with the record module's writer, replay it through the same
/// servo and model: every replayed device frame carries the recorded position and velocity
/// bit for bit, and the force the server computes from them follows the recorded force.
#[test]
fn replay_plays_a_recording_back_bit_for_bit_and_the_force_follows() {
    use shm_protocol::record::{RecordEntry, RecordHeader, RecordWriter, RecordedSample};
    let recorded = simulated_ring_session();
    let path = std::env::temp_dir().join(format!(
        "haptic-server-replay-test-{}.bskrec",
        std::process::id()
    ));
    {
        let mut w = RecordWriter::create(&path, &RecordHeader::new("test", "ring", 0)).unwrap();
        for (k, (a, d)) in recorded.iter().enumerate() {
            // anchors in between, as `deform record` interleaves topics
            w.write(&RecordEntry {
                received_ns: 2 * k as u64,
                sample: RecordedSample::Anchors(a.into()),
            })
            .unwrap();
            w.write(&RecordEntry {
                received_ns: 2 * k as u64 + 1,
                sample: RecordedSample::Device(d.into()),
            })
            .unwrap();
        }
        w.flush().unwrap();
    }
    let device = ReplayDevice::load(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(device.len(), recorded.len());
    let mut cfg = ring_servo_config();
    cfg.world_t_device = haptic_server::math::Iso3::identity();
    let mut servo = Servo::new(
        cfg,
        device,
        ring_stage(),
        RecordingSink::default(),
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    servo.start().unwrap();
    run_ticks(&mut servo, recorded.len() as u64);
    let replayed = servo_frames(servo);
    assert!(replayed.len() >= recorded.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut pressed = 0;
    for (k, ((_, r), (_, p))) in recorded.iter().zip(&replayed).enumerate() {
        assert_eq!(bits(&p.position), bits(&r.position), "position, tick {k}");
        assert_eq!(bits(&p.velocity), bits(&r.velocity), "velocity, tick {k}");
        assert_eq!(
            bits(&p.orientation),
            bits(&r.orientation),
            "orientation, tick {k}"
        );
        let diff = Vec3::from(p.commanded_force) - Vec3::from(r.commanded_force);
        assert!(
            diff.norm() <= 1e-9,
            "tick {k}: replayed force {:?} vs recorded {:?}",
            p.commanded_force,
            r.commanded_force
        );
        if Vec3::from(r.commanded_force).norm() > 1.0 {
            pressed += 1;
        }
    }
    assert!(
        pressed > 300,
        "the session really pressed ({pressed} ticks > 1 N)"
    );
}

/// Two tools (`scenes/ring-two-contacts.toml`): the scripted side probe follows its script on
/// the servo's clock, both tool positions go on the wire, both regions form, and only the
/// device probe's force reaches the device.
#[test]
fn scripted_tool_follows_its_script_and_only_the_device_tool_force_is_written() {
    use haptic_server::config::DeviceChoice;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/ring-two-contacts.toml");
    let config = ServerConfig::from_scene(&path).unwrap();
    let scene = &config.scene;
    let stage = config.physics().unwrap();
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("simulated");
    };
    let device = SimulatedDevice::new(p.clone()).unwrap();
    let mut servo = Servo::new(
        config.servo.clone(),
        device,
        stage,
        RecordingSink::default(),
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    servo.start().unwrap();
    let mut clock = MockClock::new(1_000_000_000);
    let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(2500));
    let (dev, sink) = servo.stop_into_parts();
    let frames = sink.frames;
    // tick k runs at k ms of the servo's clock; the side probe follows its script exactly
    for k in [0usize, 900, 1500, 2000] {
        let d = &frames[k].1;
        assert_eq!(d.tool_count, 2);
        let want = scene.scripted_tool_position(1, k as f64 * 1e-3).unwrap();
        for i in 0..3 {
            assert!(
                (d.tool_positions[1][i] - want[i]).abs() < 1e-12,
                "tick {k}: side probe at {:?}, script {want:?}",
                d.tool_positions[1]
            );
        }
        assert_eq!(d.tool_positions[0], d.position, "tool 0 is the device's");
    }
    // at 2.0 s both probes press: two regions, one per tool
    let a = &frames[2000].0;
    assert_eq!(a.contact_count, 2, "two regions");
    let tools: Vec<u16> = a.contacts[..2].iter().map(|c| c.tool).collect();
    assert_eq!(
        tools,
        vec![0, 1],
        "formation order: device probe, then side probe"
    );
    // the device feels only its own probe's force: +z (pushed up out of the ring top),
    // nothing of the side probe's -x push
    let f = frames[2000].1.commanded_force;
    let side = a.contacts[1].force;
    assert!(f[2] > 0.5, "device probe force {f:?}");
    assert!(
        f[0].abs() < 0.05 * f[2].abs() && side[0].abs() > 0.1,
        "device force {f:?} has none of the side probe's {side:?}"
    );
    assert!(Vec3::from(dev.last_force()).norm() <= MAX_FORCE);
}
