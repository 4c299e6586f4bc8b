//! "Simulate only the effects a scene calls for": for every `[effects]` key, turning it off
//! removes the work it stands for - shown by what is built (beams by kind, force laws, the
//! interpolator's falloff, capacities) and by what runs (the force stages' counters; see
//! `pipeline.rs` beside this file for contact_damping, friction and torque).
use super::{run_ticks as run, shipped_paper as load, workspace};
use deform_core::force::ForceLaw;
use deform_core::interp::Falloff;
use deform_core::math::{Real, Vec3};
use deform_core::physics::Physics;
use deform_core::scene::{ContactForceLaw, HeadlessRun, Scene};
use deform_core::skeleton::BeamKind;

#[test]
fn straight_beams_off_builds_no_straight_beam() {
    let on = run(&load("ring"), 600);
    let mut scene = load("ring");
    scene.effects.straight_beams = false;
    let off = run(&scene, 600);
    let (b_on, b_off) = (on.model().beams_built(), off.model().beams_built());
    assert!(
        b_on.straight > 0,
        "the ring's near anchors get straight beams: {b_on:?}"
    );
    assert_eq!(b_off.straight, 0, "{b_off:?}");
    assert!(b_off.circular > 0, "the circular beams remain: {b_off:?}");
    // the anchors without a beam carry no force
    let region = off.output().regions[0];
    let sk = off
        .model()
        .skeleton_model()
        .unwrap()
        .skeleton_of(region.id)
        .unwrap();
    for (beam, g) in sk.beams().iter().zip(sk.force_gains()) {
        if beam.kind == BeamKind::None {
            assert_eq!(*g, Vec3::zeros());
        }
    }
}

#[test]
fn circular_beams_off_builds_no_circular_beam() {
    // The parser refuses this on an object with a hole; the model still honours the switch.
    let mut scene = load("ring");
    scene.effects.circular_beams = false;
    scene.effects.tangential_load = false;
    let off = run(&scene, 600);
    let built = off.model().beams_built();
    assert_eq!(built.circular, 0, "{built:?}");
    assert!(built.straight > 0, "{built:?}");
}

/// With `tangential_load` off a circular beam resists only the radial load at P: its stiffness
/// has no component along the in-plane tangent (P - C is the radius through P).
#[test]
fn tangential_load_off_leaves_circular_beams_radial_only() {
    let tangential_part = |scene: &Scene| -> Real {
        let r = run(scene, 600);
        let region = r.output().regions[0];
        let sk = r
            .model()
            .skeleton_model()
            .unwrap()
            .skeleton_of(region.id)
            .unwrap();
        let mut worst: Real = 0.0;
        let mut circular = 0;
        for b in sk.beams().iter().filter(|b| b.kind == BeamKind::Circular) {
            circular += 1;
            let radial = (region.point - b.centre).normalize();
            let k = b.stiffness;
            // the stiffness restricted to the plane orthogonal to the radius
            let kr = k * radial;
            let total = k.norm();
            let off_radial = (k - radial * kr.transpose()).norm() / total;
            worst = worst.max(off_radial);
        }
        assert!(circular > 0, "the ring's far anchors get circular beams");
        worst
    };
    let on = tangential_part(&load("ring"));
    let mut scene = load("ring");
    scene.effects.tangential_load = false;
    let off = tangential_part(&scene);
    assert!(off < 1e-9, "radial only: {off}");
    assert!(
        on > 1e-3,
        "with the tangential load the stiffness is not radial: {on}"
    );
}

#[test]
fn contact_force_picks_the_law_that_is_built() {
    let law = |kind: ContactForceLaw| {
        let mut scene = load("ring");
        scene.effects.contact_force = kind;
        let r = run(&scene, 600);
        let id = r.output().regions[0].id;
        r.model()
            .skeleton_model()
            .unwrap()
            .force_law_of(id)
            .unwrap()
    };
    assert!(matches!(
        law(ContactForceLaw::Linear),
        ForceLaw::Linear { .. }
    ));
    assert!(matches!(
        law(ContactForceLaw::Duffing),
        ForceLaw::Duffing { .. }
    ));
}

#[test]
fn multi_contact_off_sizes_everything_for_one_region() {
    let mut scene = load("ring");
    assert!(!scene.effects.multi_contact);
    let one = HeadlessRun::new(&scene, &workspace().join("scenes")).unwrap();
    assert_eq!(one.pipeline().max_regions(), 1);
    assert_eq!(scene.interp_parameters().max_contacts, 1);
    scene.effects.multi_contact = true;
    let two = HeadlessRun::new(&scene, &workspace().join("scenes")).unwrap();
    assert_eq!(two.pipeline().max_regions(), 2);
    assert_eq!(scene.interp_parameters().max_contacts, 2);
}

#[test]
fn log_falloff_off_interpolates_with_the_linear_ratio() {
    let mut scene = load("ring");
    assert!(scene.effects.log_falloff);
    assert_eq!(scene.interp_parameters().falloff, Falloff::Logarithmic);
    scene.effects.log_falloff = false;
    assert_eq!(scene.interp_parameters().falloff, Falloff::Linear);
    // and the model's own interpolator (its sequential-geometry step) follows the scene
    let r = HeadlessRun::new(&scene, &workspace().join("scenes")).unwrap();
    assert_eq!(
        r.model()
            .skeleton_model()
            .unwrap()
            .parameters()
            .interp
            .falloff,
        Falloff::Linear
    );
}
