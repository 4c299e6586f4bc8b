//! Straight cantilever: textbook tip deflections (Euler-Bernoulli PL³/3EI, Timoshenko shear
//! L/(κGA) with Cowper's circle κ), stiffness-compliance consistency, symmetry, invariance.

use deform_core::beam::{Material, Plane, Section, StraightBeam, StraightBeamParameters};
use nalgebra::{Matrix3, Unit, Vector3};
use proptest::prelude::*;
use std::f64::consts::PI;

use crate::common::rel;

fn steel() -> Material {
    Material::new(2.1e11, 0.3, Plane::Stress).expect("material")
}

#[test]
fn euler_bernoulli_tip_deflection_is_pl3_over_3ei() {
    // Hand value: L = 0.5 m, r = 5 mm, E = 210 GPa: I = π(0.005)⁴/4 = 4.9087e-10 m⁴,
    // δ/P = 0.125/(3·2.1e11·4.9087e-10) = 4.0420e-4 m/N.
    let beam =
        StraightBeam::new(&StraightBeamParameters::circular(0.5, 0.005, steel())).expect("beam");
    assert!(rel(beam.second_moment(), 4.908_738_521_234_052e-10) < 1e-12);
    assert!(rel(beam.transverse_compliance(), 4.0420e-4) < 1e-4);
    let axis = Unit::new_normalize(Vector3::new(1.0, 2.0, -0.5));
    let f = Vector3::new(0.3, -1.0, 2.0);
    let d = beam.tip_deflection(&axis, &f);
    let f_perp = f - axis.as_ref() * axis.dot(&f);
    assert!((d - f_perp * beam.transverse_compliance()).norm() < 1e-15 * f.norm());
    // The profile ends at the tip deflection: y(L) = L³/(3EI).
    assert!(rel(beam.bending_profile(0.5), beam.transverse_compliance()) < 1e-14);
}

#[test]
fn timoshenko_adds_the_shear_term_with_cowpers_circle_coefficient() {
    let (l, r) = (0.05, 0.01);
    let mat = steel();
    let mut p = StraightBeamParameters::circular(l, r, mat);
    let eb = StraightBeam::new(&p).expect("beam").transverse_compliance();
    p.shear = true;
    let tim = StraightBeam::new(&p).expect("beam");
    let kappa = 6.0 * 1.3 / (7.0 + 6.0 * 0.3); // Cowper 1966, solid circle
    let g = 2.1e11 / 2.6;
    let shear = l / (kappa * g * PI * r * r);
    assert!(rel(tim.transverse_compliance(), eb + shear) < 1e-14);
    assert!(rel(tim.shear_area(), kappa * PI * r * r) < 1e-14);
    // For this stubby beam (L/r = 5) shear is a visible fraction.
    assert!(shear / eb > 0.05);
}

#[test]
fn axial_term_is_l_over_ea_and_general_sections_are_used_as_given() {
    let section = Section::General {
        area: 2e-4,
        second_moment: 3e-9,
        shear_area: 1.5e-4,
    };
    let p = StraightBeamParameters {
        length: 0.2,
        section,
        material: steel(),
        shear: true,
        axial: true,
    };
    let beam = StraightBeam::new(&p).expect("beam");
    assert!(
        rel(
            beam.axial_compliance().expect("axial"),
            0.2 / (2.1e11 * 2e-4)
        ) < 1e-14
    );
    let expected = 0.008 / (3.0 * 2.1e11 * 3e-9) + 0.2 / (2.1e11 / 2.6 * 1.5e-4);
    assert!(rel(beam.transverse_compliance(), expected) < 1e-14);
    let axis = Unit::new_normalize(Vector3::z());
    let d = beam.tip_deflection(&axis, &Vector3::z());
    assert!(rel(d.z, 0.2 / (2.1e11 * 2e-4)) < 1e-14);
}

fn axis_strategy() -> impl Strategy<Value = Unit<Vector3<f64>>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("non-degenerate", |(x, y, z)| x * x + y * y + z * z > 1e-3)
        .prop_map(|(x, y, z)| Unit::new_normalize(Vector3::new(x, y, z)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn stiffness_is_symmetric_psd_and_the_pseudo_inverse_of_compliance(
        axis in axis_strategy(),
        length in 1e-3..10.0f64,
        radius in 1e-4..0.1f64,
        shear in any::<bool>(),
        axial in any::<bool>(),
    ) {
        let mut p = StraightBeamParameters::circular(length, radius, steel());
        p.shear = shear;
        p.axial = axial;
        let beam = StraightBeam::new(&p).expect("beam");
        let k = beam.end_stiffness(&axis);
        let c = beam.end_compliance(&axis);
        let scale = k.abs().max();
        prop_assert!((k - k.transpose()).abs().max() <= 1e-15 * scale);
        let eig = k.symmetric_eigenvalues();
        prop_assert!(eig.iter().all(|&l| l >= -1e-12 * scale));
        // K C = I (axial on) or the transverse projector I − e eᵀ (bending only).
        let projector = if axial {
            Matrix3::identity()
        } else {
            Matrix3::identity() - axis.as_ref() * axis.transpose()
        };
        // The product mixes the two blocks through eᵀe − 1 = O(ε), magnified by the ratio of
        // the transverse and axial compliances, so the tolerance carries that ratio.
        let ratio = beam
            .axial_compliance()
            .map_or(1.0, |c_a| (beam.transverse_compliance() / c_a).max(c_a / beam.transverse_compliance()));
        prop_assert!((k * c - projector).abs().max() < 1e-14 * ratio.max(1.0) + 1e-14);
        // K e = 0 without the axial term: a bending-only beam does not resist along its axis.
        if !axial {
            prop_assert!((k * axis.as_ref()).norm() <= 1e-12 * scale);
        }
    }

    #[test]
    fn compliance_is_invariant_under_flipping_and_rotating_the_axis(
        axis in axis_strategy(),
        angle in -3.0..3.0f64,
    ) {
        let mut p = StraightBeamParameters::circular(0.3, 0.01, steel());
        p.axial = true;
        let beam = StraightBeam::new(&p).expect("beam");
        let flipped = Unit::new_normalize(-axis.into_inner());
        prop_assert!((beam.end_compliance(&axis) - beam.end_compliance(&flipped)).abs().max() < 1e-18);
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), angle);
        let turned = Unit::new_normalize(rot * axis.into_inner());
        let lhs = beam.end_compliance(&turned);
        let rhs = rot.matrix() * beam.end_compliance(&axis) * rot.matrix().transpose();
        prop_assert!((lhs - rhs).abs().max() < 1e-15 * lhs.abs().max());
    }
}
