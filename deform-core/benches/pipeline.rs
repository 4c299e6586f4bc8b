//! What each effect costs per servo tick: the paper's ring, one probe pressed 0.4 mm into the
//! top and held, with the effects added one at a time ("simulate only the effects a
//! scene calls for"). The skeleton is built once before timing (the hold does not move P), so
//! a tick is contact detection + the force law + scaling the per-anchor gains + the enabled
//! stages; `region_forms_every_tick` shows what the linearity trick saves.
//!
//! Run: `cargo bench -p deform-core --bench pipeline`.
use std::path::Path;

use deform_core::scene::{AnchorMotion, ContactForceLaw, HeadlessRun, Scene};

fn main() {
    divan::main();
}

fn ring() -> Scene {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut s = Scene::load(dir.join("ring.toml")).expect("scenes/ring.toml");
    let fx = &mut s.effects;
    fx.contact_force = ContactForceLaw::Linear;
    fx.straight_beams = false;
    fx.circular_beams = true;
    fx.tangential_load = false;
    fx.log_falloff = false;
    s
}

/// The cumulative effect sets, in the order they are added.
fn configuration(step: usize) -> Scene {
    let mut s = ring();
    let steps: [fn(&mut Scene); 8] = [
        |_| {},
        |s| s.effects.contact_force = ContactForceLaw::Duffing,
        |s| s.effects.straight_beams = true,
        |s| s.effects.tangential_load = true,
        |s| s.effects.contact_damping = true,
        |s| s.effects.friction = true,
        |s| s.effects.torque = true,
        |s| s.model.anchor_motion = AnchorMotion::ReleasedEnd,
    ];
    for f in &steps[..=step] {
        f(&mut s);
    }
    s
}

const NAMES: [&str; 8] = [
    "0 linear force + circular beams",
    "1 + duffing",
    "2 + straight_beams",
    "3 + tangential_load",
    "4 + contact_damping",
    "5 + friction",
    "6 + torque",
    "7 + anchor_motion = released_end",
];

fn pressed(scene: &Scene) -> HeadlessRun {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut run = HeadlessRun::new(scene, &dir).expect("build");
    // Press to the hold (ring.toml: contact at 0.83 s, full depth at 1.0 s).
    for i in 1..=1500 {
        run.step_to(i as f64 * 1e-3);
    }
    assert!(
        !run.output().regions.is_empty(),
        "the probe must be pressing"
    );
    run
}

#[divan::bench(args = [0, 1, 2, 3, 4, 5, 6, 7])]
fn tick_with_effects(bencher: divan::Bencher, step: usize) {
    let _ = NAMES[step];
    let mut run = pressed(&configuration(step));
    let mut t = 1.5;
    bencher.bench_local(|| {
        t += 1e-6; // inside the hold: the tool stays still, the skeleton is not rebuilt
        run.step_to(t);
    });
}

/// The probe jumps between two vertices 18 mm apart on the top of the ring (one 48-segment
/// step either side of the top), 0.4 mm deep: the contact sets do not overlap, so every tick
/// forms a new region and builds its skeleton (sections, curvatures, beams, distribution).
/// Compare with `tick_with_effects/3`, the same effects while holding: the linearity trick
/// (build once, rescale per tick) is the difference.
#[divan::bench]
fn region_forms_every_tick(bencher: divan::Bencher) {
    use deform_core::scene::MotionSpec;
    let mut s = configuration(3);
    s.device.motion = Some(MotionSpec::Sweep {
        from: [-0.0184, 0.0, 0.149],
        to: [0.0184, 0.0, 0.149],
        period_s: 2.0,
        start_s: 0.0,
    });
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut run = HeadlessRun::new(&s, &dir).expect("build");
    run.step_to(0.25);
    assert!(
        !run.output().regions.is_empty(),
        "the probe must be pressing"
    );
    let mut k = 0u64;
    bencher.bench_local(|| {
        k += 1;
        run.step_to(if k.is_multiple_of(2) { 0.25 } else { 0.75 });
    });
}

#[divan::bench]
fn two_contacts(bencher: divan::Bencher) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let s = Scene::load(dir.join("ring-two-contacts.toml")).expect("scene");
    let mut run = HeadlessRun::new(&s, &dir).expect("build");
    for i in 1..=2200 {
        run.step_to(i as f64 * 1e-3);
    }
    assert_eq!(
        run.output().regions.len(),
        2,
        "both probes must be pressing"
    );
    let mut t = 2.2;
    bencher.bench_local(|| {
        t += 1e-6;
        run.step_to(t);
    });
}

#[divan::bench(args = [false, true])]
fn worker_frame(bencher: divan::Bencher, log_falloff: bool) {
    let mut s = configuration(3);
    s.effects.log_falloff = log_falloff;
    let mut run = pressed(&s);
    bencher.bench_local(|| {
        let d = run.interpolate();
        divan::black_box(d[0]);
    });
}
