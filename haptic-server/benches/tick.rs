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
//! Run: `cargo bench -p haptic-server --bench tick`
use std::sync::Arc;

use deform_core::contact::Probe;
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators::{
    EllipsoidParameters, HalfShellParameters, HoledCylinderParameters, RingParameters, ellipsoid,
    half_ellipse_shell, holed_cylinder, ring,
};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use deform_core::physics::NoPhysics;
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
#[divan::bench(args = ["ring", "shell", "cylinder", "ellipsoid", "ellipsoid-200k"], sample_count = 30, sample_size = 100)]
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
