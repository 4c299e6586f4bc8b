//! One path from a scene to a running servo: the server without `--scene` serves exactly what
//! `--scene scenes/ring.toml` serves - the same scene snapshot (bit for bit, so the same scene
//! hash on every header) and the same anchor frames, tick for tick.
use std::path::Path;
use std::sync::Arc;

use haptic_server::config::{DeviceChoice, ServerConfig};
use haptic_server::device::SimulatedDevice;
use haptic_server::ipc::TickSink;
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MockClock, Servo, run_loop};
use haptic_server::supervisor::snapshot_of;
use shm_protocol::{AnchorFrame, DeviceFrame};

/// Keeps every published frame (tests only: allocates).
#[derive(Default)]
struct Frames(Vec<(AnchorFrame, DeviceFrame)>);

impl TickSink for Frames {
    fn publish(&mut self, anchors: &AnchorFrame, device: &DeviceFrame) -> bool {
        self.0.push((*anchors, *device));
        true
    }
}

/// The scene blob and the anchor and device frames of the first `ticks` ticks of `config`.
fn serve_headless(config: &ServerConfig, ticks: u64) -> (Vec<u8>, Vec<(AnchorFrame, DeviceFrame)>) {
    let physics = config.physics().unwrap();
    let (blob, hash) = snapshot_of(physics.model(), config, &physics.stage_names())
        .encode()
        .unwrap();
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the ring scene uses the simulated device");
    };
    let device = SimulatedDevice::new(p.clone()).unwrap();
    let mut servo_config = config.servo.clone();
    servo_config.scene_hash = hash;
    let mut servo = Servo::new(
        servo_config,
        device,
        physics,
        Frames::default(),
        Arc::new(ServoStats::default()),
    )
    .unwrap();
    servo.start().unwrap();
    let mut clock = MockClock::new(1_000_000_000);
    let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(ticks));
    let (_, frames) = servo.stop_into_parts();
    (blob, frames.0)
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|x| x.map(f64::to_bits)).collect()
}

#[test]
fn the_built_in_default_publishes_exactly_what_ring_toml_publishes() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/ring.toml");
    let shipped = ServerConfig::from_scene(&file).unwrap();
    let built_in = ServerConfig::default_scene();
    // 1100 ticks: 1.1 s of the scene's 1 s press, so the probe is in contact for the last ones.
    let ticks = 1100;
    let (blob_a, frames_a) = serve_headless(&built_in, ticks);
    let (blob_b, frames_b) = serve_headless(&shipped, ticks);
    assert_eq!(blob_a, blob_b, "scene snapshots differ");
    assert!(frames_a.len() >= 100 && frames_a.len() == frames_b.len());
    let mut touching = 0;
    for (k, ((a, da), (b, db))) in frames_a.iter().zip(&frames_b).enumerate() {
        // publish times are wall-clock; everything else is bit-identical
        assert_eq!(a.header.sequence, b.header.sequence, "tick {k}");
        assert_eq!(a.header.scene_hash, b.header.scene_hash, "tick {k}");
        assert_eq!(a.anchor_count, b.anchor_count, "tick {k}");
        assert_eq!(bits(&a.displacement), bits(&b.displacement), "tick {k}");
        assert_eq!(bits(&a.force), bits(&b.force), "tick {k}");
        assert_eq!(a.contact_count, b.contact_count, "tick {k}");
        assert_eq!(a.faults, b.faults, "tick {k}");
        assert_eq!(
            bits(&[da.commanded_force, da.position]),
            bits(&[db.commanded_force, db.position]),
            "tick {k}"
        );
        touching += usize::from(a.contact_count > 0);
    }
    assert!(
        touching > 50,
        "the compared ticks include a press ({touching} ticks in contact)"
    );
}
