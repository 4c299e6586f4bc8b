//! The precomputed tier's tables: what the cache key covers, that a cached table is reused, and
//! the tier on the paper's ring against the physics it must show (the felt force of a soft ring,
//! its sides bulging out under a top press).
use std::path::Path;

use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Vec3};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, ObjectSpec, Scene};
use fem::precompute::{PrecomputeOptions, cache_key, tables_cached};

fn ring_scene() -> Scene {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/tiers/ring-precomputed.toml");
    Scene::load(path).unwrap()
}

#[test]
fn the_cache_key_follows_object_material_support_and_level_only() {
    let scene = ring_scene();
    let object = scene.build_object(Path::new(".")).unwrap();
    let anchors = scene.anchor_set(&object).unwrap();
    let opts = PrecomputeOptions {
        level: 0,
        ..PrecomputeOptions::default()
    };
    let key = cache_key(&scene, &anchors, &opts);
    let mut s = scene.clone();
    s.material.youngs_pa *= 1.01;
    assert_ne!(cache_key(&s, &anchors, &opts), key, "material");
    let mut s = scene.clone();
    s.support.bottom_height_m *= 1.5;
    assert_ne!(cache_key(&s, &anchors, &opts), key, "support");
    let mut s = scene.clone();
    if let ObjectSpec::Ring { tube_radius_m, .. } = &mut s.object {
        *tube_radius_m *= 1.1;
    }
    assert_ne!(cache_key(&s, &anchors, &opts), key, "object");
    let finer = PrecomputeOptions { level: 1, ..opts };
    assert_ne!(cache_key(&scene, &anchors, &finer), key, "level");
    // what the tables do not depend on leaves the key alone
    let mut s = scene.clone();
    s.rates.servo_hz = 4000.0;
    s.effects.contact_damping = true;
    s.tools[0].radius_m = 0.005;
    s.name = "other".into();
    assert_eq!(cache_key(&s, &anchors, &opts), key);
}

/// Level 0 (~13 000 dofs): computed once (about 10 s in a debug build), then read back from
/// the cache; the tier it builds feels the ring's global compliance and moves the anchors the
/// way the elastic ring moves.
#[test]
fn the_precomputed_ring_is_soft_bulges_at_its_sides_and_is_cached() {
    let scene = ring_scene();
    assert_eq!(scene.model.kind, ModelKind::Precomputed);
    let object = scene.build_object(Path::new(".")).unwrap();
    let anchors = scene.anchor_set(&object).unwrap();
    let opts = PrecomputeOptions {
        level: scene.model.precompute_level as usize,
        ..PrecomputeOptions::default()
    };
    let dir = std::env::temp_dir().join(format!("beamskel-test-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut calls = 0;
    let (tables, first) = tables_cached(&scene, &object, &anchors, &opts, &dir, &mut |_, _| {
        calls += 1
    })
    .unwrap();
    assert!(!first.cached);
    assert_eq!(calls, first.solves, "one progress call per solve");
    let (again, second) = tables_cached(&scene, &object, &anchors, &opts, &dir, &mut |_, _| {
        panic!("solved")
    })
    .unwrap();
    assert!(second.cached, "the second start reads the cache");
    assert_eq!(again, tables);
    let _ = std::fs::remove_dir_all(&dir);

    let mut model = scene.build_model(object, Some(tables)).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    let press = |depth: f64| ToolState {
        world_t_tool: Iso3::translation(0.0, 0.0, 0.140 + 0.010 - depth),
        probe: Probe::Sphere { radius: 0.010 },
        velocity: Vec3::zeros(),
    };
    model.step(&[press(1.0e-3)], &mut out);
    let f = out.tool_forces[0];
    // The FEM rigid-sphere contact at 1 mm on the ring's top gives 0.707 N (level 2, graded
    // towards the contact: `cargo run --release -p fem --example tier_check -- scenes/ring.toml
    // 0,0,0.14 1`); the paper tier gives ~19 N.
    let reference = 0.707;
    assert!(
        (f.norm() - reference).abs() < 0.05 * reference,
        "felt force at 1 mm: {} N vs the FEM's {reference} N",
        f.norm()
    );
    assert!(f.z > 0.0);
    // The sides bulge out: the equator anchors (x = +-70 mm, z = 70 mm) move away from the axis.
    let mut sides = 0;
    for (a, u) in model
        .anchors()
        .as_slice()
        .iter()
        .zip(&out.anchor_displacements)
    {
        if (a.position.z - 0.070).abs() < 0.005 && a.position.x.abs() > 0.065 {
            sides += 1;
            assert!(
                u.x * a.position.x.signum() > 0.0,
                "side anchor at {:?} moved {u} (inwards)",
                a.position
            );
        }
        if a.position.z > 0.12 {
            assert!(u.z < 0.0, "a top anchor moves down: {u}");
        }
    }
    assert_eq!(sides, 2, "both equator anchors checked");
}
