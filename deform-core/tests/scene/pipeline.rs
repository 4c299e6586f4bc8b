//! The effect pipeline contains exactly the effects a scene calls for: stage counters.
use super::{run_ticks as run, shipped as load, shipped_paper};

#[test]
fn convex_base_model_runs_no_circular_beam_and_no_optional_stage() {
    let scene = shipped_paper("ellipsoid");
    let r = run(&scene, 1000);
    assert_eq!(r.pipeline().stage_names(), ["beam_skeleton_model"]);
    assert_eq!(r.pipeline().stage_counts(), [("beam_skeleton_model", 1000)]);
    let built = r.model().beams_built();
    assert!(built.straight > 0, "{built:?}");
    assert_eq!(built.circular, 0, "{built:?}");
    assert!(r.output().tool_torques.iter().all(|t| t.norm() == 0.0));
}

#[test]
fn ring_builds_circular_beams() {
    let r = run(&shipped_paper("ring"), 1000);
    assert!(r.model().beams_built().circular > 0);
}

#[test]
fn each_enabled_force_effect_runs_once_per_tick_and_only_then() {
    let mut scene = load("ring");
    scene.effects.contact_damping = true;
    scene.effects.torque = true;
    let r = run(&scene, 500);
    assert_eq!(
        r.pipeline().stage_counts(),
        [
            ("beam_skeleton_model", 500),
            ("contact_damping", 500),
            ("torque", 500)
        ]
    );
    scene.effects.friction = true;
    scene.effects.torque = false;
    let r = run(&scene, 300);
    assert_eq!(
        r.pipeline().stage_names(),
        ["beam_skeleton_model", "contact_damping", "friction"]
    );
}

/// Damping adds to the force while the probe moves in (v . n < 0) and is absent at rest.
#[test]
fn damping_stiffens_the_approach_only() {
    let plain = load("ring");
    let mut damped = plain.clone();
    damped.effects.contact_damping = true;
    damped.model.damping_ns_per_m = 50.0;
    let (mut a, mut b) = (run(&plain, 0), run(&damped, 0));
    let mut pressed_more = false;
    for i in 1..=1500 {
        let t = i as f64 * 1e-3;
        a.step_to(t);
        b.step_to(t);
        let (fa, fb) = (a.output().tool_forces[0], b.output().tool_forces[0]);
        if t < 1.0 && fa.norm() > 0.0 {
            // pressing: the tool moves into the surface
            pressed_more |= fb.norm() > fa.norm() + 1e-9;
            assert!(fb.norm() >= fa.norm() - 1e-12, "t = {t}: {fb} vs {fa}");
        }
        if (1.05..1.95).contains(&t) {
            // holding still: no damping force
            assert!((fb - fa).norm() <= 1e-9 * fa.norm().max(1.0), "t = {t}");
        }
    }
    assert!(pressed_more);
}
