//! One full servo tick (read simulated device -> contact -> force -> skeleton -> anchors ->
//! limit -> write -> hand-off of the frames) for the paper's three objects, the ellipsoid at
//! its shipped 2 258 vertices and refined to 200 258 (the contact detection goes through the
//! triangles' bounding-volume hierarchy: its cost should not follow the vertex count), and the
//! same loop body without physics ("empty tick", `NoPhysics`) for comparison.
//!
//! Inputs are deterministic: the mock clock advances 1 ms per iteration, so the simulated
//! PHANTOM plays its press-hold-release (1.5 s cycle) and iterations cycle through free
//! motion, region formation, holding and release.
//!
//! `scene_cycle` and `scene_pressed` serve each shipped scene (`scenes/*.toml`) exactly as
//! `haptic-server run` does (`ServerConfig::from_scene`, `ServerConfig::physics`: the scene's
//! own tier - the default `skeleton` - its effects, its scripted fingers): `scene_cycle` plays
//! the scene's own device motion (its median is a tick of whatever the cycle spends most time
//! in), `scene_pressed` holds the device at the motion's deepest point (every tick a contact
//! tick). `pressed_tick` also runs the ellipsoid refined to about one million vertices
//! (issue 13's "<= 3 us at 1M vertices"; building that object takes about a minute).
//!
//! Run: `cargo bench -p haptic-server --bench tick` (one group: `-- scene_pressed`)
use std::path::{Path, PathBuf};
use std::sync::Arc;

use deform_core::contact::Probe;
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators::{
    EllipsoidParameters, HalfShellParameters, HoledCylinderParameters, RingParameters, ellipsoid,
    half_ellipse_shell, holed_cylinder, ring,
};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use deform_core::physics::NoPhysics;
use deform_core::scene::MotionSpec;
use haptic_server::config::{DeviceChoice, ServerConfig};
use haptic_server::device::{Script, SimulatedDevice, SimulatedParameters};
use haptic_server::ipc::{HandoffSink, frame_queue};
use haptic_server::math::{Iso3, Point3, Vec3};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{MockClock, Servo, ServoConfig};

fn main() {
    divan::main();
}

/// The object and where the device origin sits (probe touching the press point).
fn scene(name: &str) -> (ElasticObject, Iso3) {
    match name {
        // S2 ring: top at z = 0.14 m, pressed straight down
        "ring" => (
            ring(&RingParameters::default()).unwrap(),
            Iso3::translation(0.0, 0.0, 0.150),
        ),
        // S1 dome: apex at z = 0.10 m, pressed straight down
        "shell" => (
            half_ellipse_shell(&HalfShellParameters::default()).unwrap(),
            Iso3::translation(0.0, 0.0, 0.110),
        ),
        // the ellipsoid (120 x 120 x 80 mm): its equator at x = 0.06 m, pressed along -x
        // (the flank: the poles of a latitude-longitude mesh are fans of 48 or 448 slivers)
        "ellipsoid" => (
            ellipsoid(&EllipsoidParameters::default()).unwrap(),
            Iso3::new(
                Vec3::new(0.070, 0.0, 0.040),
                Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            ),
        ),
        // the same refined to 448 x 448 segments (200 258 vertices, issue 13's size)
        "ellipsoid-200k" => (
            ellipsoid(&EllipsoidParameters {
                longitude_segments: 448,
                latitude_segments: 448,
                ..EllipsoidParameters::default()
            })
            .unwrap(),
            Iso3::new(
                Vec3::new(0.070, 0.0, 0.040),
                Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            ),
        ),
        // the same refined to 1001 x 1001 segments (1 001 002 vertices)
        "ellipsoid-1m" => (
            ellipsoid(&EllipsoidParameters {
                longitude_segments: 1001,
                latitude_segments: 1001,
                ..EllipsoidParameters::default()
            })
            .unwrap(),
            Iso3::new(
                Vec3::new(0.070, 0.0, 0.040),
                Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            ),
        ),
        // S3 tube: outer wall at x = 0.04 m, mid-height, pressed along -x
        // (device z rotated onto world x)
        _ => (
            holed_cylinder(&HoledCylinderParameters::default()).unwrap(),
            Iso3::new(
                Vec3::new(0.050, 0.0, 0.050),
                Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            ),
        ),
    }
}

#[divan::bench(args = ["ring", "shell", "cylinder", "ellipsoid", "ellipsoid-200k"], sample_count = 30, sample_size = 100)]
fn full_tick(bencher: divan::Bencher, name: &str) {
    let (object, world_t_device) = scene(name);
    let model = BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap();
    let device = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
    let queue = frame_queue();
    let mut consumer = queue.acquire_consumer().unwrap();
    let sink = HandoffSink::new(&queue).unwrap();
    let config = ServoConfig {
        world_t_device,
        probe: Probe::Sphere { radius: 0.010 },
        ..ServoConfig::default()
    };
    let mut servo =
        Servo::new(config, device, model, sink, Arc::new(ServoStats::default())).unwrap();
    servo.start().unwrap();
    let clock = MockClock::new(1_000_000_000);
    bencher.bench_local(|| {
        clock.advance(1_000_000);
        let r = servo.tick(&clock, 0, false);
        let _ = consumer.pop();
        divan::black_box(r)
    });
}

/// The same tick with the probe held 2 mm into the surface all along (the device scripted to
/// hold 2 mm below its origin): every tick has a contact region, one skeleton build at the
/// first. The median of `full_tick` is a tick of the free part of the press cycle when the
/// contact test costs little; this one is the contact tick.
#[divan::bench(args = ["ring", "shell", "cylinder", "ellipsoid", "ellipsoid-200k", "ellipsoid-1m"], sample_count = 30, sample_size = 100)]
fn pressed_tick(bencher: divan::Bencher, name: &str) {
    let (object, world_t_device) = scene(name);
    let model = BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap();
    let held = SimulatedParameters {
        script: Script::Hold(Point3::new(0.0, 0.0, -0.002)),
        ..SimulatedParameters::default()
    };
    let device = SimulatedDevice::new(held).unwrap();
    let queue = frame_queue();
    let mut consumer = queue.acquire_consumer().unwrap();
    let sink = HandoffSink::new(&queue).unwrap();
    let config = ServoConfig {
        world_t_device,
        probe: Probe::Sphere { radius: 0.010 },
        ..ServoConfig::default()
    };
    let mut servo =
        Servo::new(config, device, model, sink, Arc::new(ServoStats::default())).unwrap();
    servo.start().unwrap();
    let clock = MockClock::new(1_000_000_000);
    bencher.bench_local(|| {
        clock.advance(1_000_000);
        let r = servo.tick(&clock, 0, false);
        let _ = consumer.pop();
        divan::black_box(r)
    });
}

#[divan::bench(sample_count = 30, sample_size = 100)]
fn empty_tick(bencher: divan::Bencher) {
    let device = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
    let queue = frame_queue();
    let mut consumer = queue.acquire_consumer().unwrap();
    let sink = HandoffSink::new(&queue).unwrap();
    let mut servo = Servo::new(
        ServoConfig::default(),
        device,
        NoPhysics { anchors: 18 },
        sink,
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    servo.start().unwrap();
    let clock = MockClock::new(1_000_000_000);
    bencher.bench_local(|| {
        clock.advance(1_000_000);
        let r = servo.tick(&clock, 0, false);
        let _ = consumer.pop();
        divan::black_box(r)
    });
}

/// The shipped scenes' files (`scenes/*.toml`, not the `study/` and `tiers/` variants).
const SCENES: [&str; 6] = [
    "ring",
    "ring-two-contacts",
    "half-ellipse-shell",
    "holed-cylinder-grasp",
    "ellipsoid",
    "rubber-block",
];

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes")
        .join(format!("{name}.toml"))
}

/// The deepest point of a scene's device motion, relative to its start (the device's origin)
/// [m]: sampled every millisecond over the first 10 s.
fn deepest_offset(motion: &MotionSpec) -> Point3 {
    let p0 = motion.position(0.0);
    let mut best = Point3::origin();
    for i in 0..10_000 {
        let p = motion.position(f64::from(i) * 1e-3);
        let d = Point3::new(p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]);
        if d.coords.norm() > best.coords.norm() {
            best = d;
        }
    }
    best
}

/// A shipped scene served as `haptic-server run` serves it, its device playing its own motion
/// (`held = false`) or held at the motion's deepest point.
fn scene_bench(bencher: divan::Bencher, name: &str, held: bool) {
    let config = ServerConfig::from_scene(&scene_path(name)).unwrap();
    let physics = config.physics().unwrap();
    let DeviceChoice::Simulated(mut params) = config.device.clone() else {
        panic!("{name}: the shipped scenes use the simulated device");
    };
    if held {
        let motion = config.scene.device.motion.as_ref().unwrap();
        params.script = Script::Hold(deepest_offset(motion));
    }
    let device = SimulatedDevice::new(params).unwrap();
    let queue = frame_queue();
    let mut consumer = queue.acquire_consumer().unwrap();
    let sink = HandoffSink::new(&queue).unwrap();
    let mut servo = Servo::new(
        config.servo.clone(),
        device,
        physics,
        sink,
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    servo.start().unwrap();
    let clock = MockClock::new(1_000_000_000);
    let period_ns = (1e9 / config.servo.rate_hz).round() as u64;
    bencher.bench_local(|| {
        clock.advance(period_ns);
        let r = servo.tick(&clock, 0, false);
        let _ = consumer.pop();
        divan::black_box(r)
    });
}

/// A shipped scene's own press cycle (scene tier, effects and fingers).
#[divan::bench(args = SCENES, sample_count = 30, sample_size = 100)]
fn scene_cycle(bencher: divan::Bencher, name: &str) {
    scene_bench(bencher, name, false);
}

/// A shipped scene with the device held at its motion's deepest point: every tick a contact
/// tick.
#[divan::bench(args = SCENES, sample_count = 30, sample_size = 100)]
fn scene_pressed(bencher: divan::Bencher, name: &str) {
    scene_bench(bencher, name, true);
}
