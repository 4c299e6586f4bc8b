//! Force distribution and anchor-rule tests (pure 3x3 algebra, docs/model.md §3.6-3.7).
//!
//! Reference values: the pseudo-inverse identities `K K+ K = K`, `K+ K K+ = K+` (Penrose
//! conditions), and hand-computed springs in parallel (forces proportional to stiffness).

use deform_core::math::{Mat3, Vec3};
use deform_core::skeleton::distribute::{
    compatible_split, depth_share_gain, ratio_split, symmetric_pseudo_inverse,
};
use proptest::prelude::*;

/// A straight bending-only beam stiffness `k (I - e e^T)`.
fn beam(k: f64, e: Vec3) -> Mat3 {
    let e = e.normalize();
    (Mat3::identity() - e * e.transpose()) * k
}

fn unit() -> impl Strategy<Value = Vec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-2)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn beam_forces_sum_to_the_contact_force(
        beams in proptest::collection::vec((1e-3f64..1e6, unit()), 1..12),
        f in unit(), mag in 1e-3f64..1e3,
    ) {
        let k: Vec<Mat3> = beams.iter().map(|(s, e)| beam(*s, *e)).collect();
        let force = f * mag;
        let mut out = vec![Vec3::zeros(); k.len()];
        let _ = compatible_split(&k, &force, &mut out);
        let sum: Vec3 = out.iter().sum();
        prop_assert!((sum - force).norm() <= 1e-12 * force.norm(), "{}", (sum - force).norm() / mag);
    }

    #[test]
    fn split_is_linear_in_the_force(
        beams in proptest::collection::vec((1e-2f64..1e4, unit()), 2..8),
        f in unit(), s in 1e-3f64..1e3,
    ) {
        let k: Vec<Mat3> = beams.iter().map(|(a, e)| beam(*a, *e)).collect();
        let mut one = vec![Vec3::zeros(); k.len()];
        let mut scaled = vec![Vec3::zeros(); k.len()];
        let _ = compatible_split(&k, &f, &mut one);
        let _ = compatible_split(&k, &(f * s), &mut scaled);
        for (a, b) in one.iter().zip(&scaled) {
            prop_assert!((a * s - b).norm() <= 1e-9 * s);
        }
    }

    #[test]
    fn pseudo_inverse_satisfies_the_penrose_conditions(
        beams in proptest::collection::vec((1e-2f64..1e2, unit()), 1..4),
    ) {
        let k: Mat3 = beams.iter().map(|(a, e)| beam(*a, *e)).sum();
        let (p, rank) = symmetric_pseudo_inverse(&k);
        prop_assert!(rank >= 2);
        prop_assert!((k * p * k - k).norm() <= 1e-9 * k.norm());
        prop_assert!((p * k * p - p).norm() <= 1e-9 * p.norm());
    }
}

#[test]
fn compatible_split_gives_every_beam_the_same_end_displacement() {
    let k = [
        beam(10.0, Vec3::x()),
        beam(3.0, Vec3::new(1.0, 1.0, 0.0)),
        beam(1.0, Vec3::new(0.2, -1.0, 0.5)),
    ];
    let force = Vec3::new(0.3, -2.0, 1.0);
    let mut out = [Vec3::zeros(); 3];
    let report = compatible_split(&k, &force, &mut out);
    assert_eq!(report.rank, 3);
    assert!(report.residual < 1e-13);
    for (kj, fj) in k.iter().zip(&out) {
        assert!((kj * report.end_displacement - fj).norm() < 1e-13);
    }
}

#[test]
fn stiffer_beam_carries_more_force() {
    // Two parallel beams along x, pressed along z: forces split 8 : 1 like their stiffness
    // (a straight beam 2x shorter is 8x stiffer, 1/L^3).
    let k = [beam(8.0, Vec3::x()), beam(1.0, Vec3::x())];
    let mut out = [Vec3::zeros(); 2];
    let report = compatible_split(&k, &Vec3::new(0.0, 0.0, -9.0), &mut out);
    assert!((out[0].z + 8.0).abs() < 1e-13 && (out[1].z + 1.0).abs() < 1e-13);
    assert_eq!(report.rank, 2);
    assert!(report.residual < 1e-13);
}

#[test]
fn force_outside_the_beams_range_is_reported_and_still_balanced() {
    // All beams along x: bending only, no stiffness along x. A force along x is carried by
    // no beam stiffness: the residual says so, and the correction still balances F.
    let k = [beam(2.0, Vec3::x()), beam(1.0, -Vec3::x())];
    let force = Vec3::new(3.0, 0.0, 1.0);
    let mut out = [Vec3::zeros(); 2];
    let report = compatible_split(&k, &force, &mut out);
    assert!((report.residual - 3.0).abs() < 1e-12);
    assert!((out[0] + out[1] - force).norm() < 1e-13);
    assert!((out[0].z - 2.0 / 3.0).abs() < 1e-12);
}

#[test]
fn zero_force_gives_zero_beam_forces() {
    let k = [beam(2.0, Vec3::x()), beam(1.0, Vec3::y())];
    let mut out = [Vec3::new(1.0, 1.0, 1.0); 2];
    let report = compatible_split(&k, &Vec3::zeros(), &mut out);
    assert_eq!(out, [Vec3::zeros(); 2]);
    assert_eq!(report.residual, 0.0);
}

#[test]
fn no_stiffness_at_all_reports_the_whole_force_as_residual() {
    let k = [Mat3::zeros(); 2];
    let mut out = [Vec3::new(1.0, 1.0, 1.0); 2];
    let report = compatible_split(&k, &Vec3::new(0.0, 0.0, 2.0), &mut out);
    assert_eq!(report.rank, 0);
    assert_eq!(report.residual, 2.0);
    assert_eq!(out, [Vec3::zeros(); 2]);
}

#[test]
fn ratio_split_keeps_the_trial_force_ratios_and_reports_its_residual() {
    // Trial forces K_j delta are not parallel to F here, so the ratio split cannot balance F.
    let k = [beam(1.0, Vec3::x()), beam(1.0, Vec3::new(1.0, 0.0, 1.0))];
    let delta = Vec3::new(0.0, 0.0, -1.0);
    let force = Vec3::new(0.0, 0.0, -1.0);
    let mut out = [Vec3::zeros(); 2];
    let report = ratio_split(&k, &force, &delta, &mut out);
    let trial = [k[0] * delta, k[1] * delta];
    let s = out[0].z / trial[0].z;
    assert!((out[1] - trial[1] * s).norm() < 1e-14);
    let sum: Vec3 = out.iter().sum();
    assert!((report.residual - (force - sum).norm()).abs() < 1e-14);
    assert!(report.residual > 0.1);
}

#[test]
fn depth_share_is_bounded_by_the_depth() {
    assert_eq!(
        depth_share_gain(&Vec3::new(0.0, 0.0, -0.25), 0.5),
        Vec3::new(0.0, 0.0, -0.125)
    );
    let g = depth_share_gain(&Vec3::new(2.0, 0.0, 0.0), 1.0);
    assert!((g - Vec3::x()).norm() < 1e-15);
    assert_eq!(depth_share_gain(&Vec3::zeros(), 1.0), Vec3::zeros());
}
