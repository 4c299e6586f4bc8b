//! Contact force law tests.
//!
//! Reference values: the Hertz law `F = (4/3) E* sqrt(R) d^(3/2)` (Johnson, Contact Mechanics,
//! §4.2), the flat punch `F = 2 a E* d` (Johnson §3.8), and an independent numerical
//! least-squares fit (composite Simpson quadrature, 2x2 normal equations solved here).

use deform_core::force::{
    ForceCalibrateError, ForceLaw, ForceLawKind, HertzCalibration, effective_modulus,
};
use proptest::prelude::*;

use crate::common::simpson;

fn cal(e_star: f64, r: f64, depth: f64) -> HertzCalibration {
    HertzCalibration {
        effective_modulus: e_star,
        object_curvature: 0.0,
        probe_curvature: 1.0 / r,
        depth_range: depth,
        contact_radius: 1e-3,
        flat_radius: 1e3,
    }
}

#[test]
fn duffing_coefficients_match_a_numerical_least_squares_fit() {
    let (e_star, r, depth): (f64, f64, f64) = (3.85e6, 4.5e-3, 3e-3);
    let c = 4.0 / 3.0 * e_star * r.sqrt();
    let hertz = |d: f64| c * d.powf(1.5);
    let n = 20_000;
    let m11 = simpson(|d| d * d, 0.0, depth, n);
    let m12 = simpson(|d| d.powi(4), 0.0, depth, n);
    let m22 = simpson(|d| d.powi(6), 0.0, depth, n);
    let b1 = simpson(|d| d * hertz(d), 0.0, depth, n);
    let b2 = simpson(|d| d.powi(3) * hertz(d), 0.0, depth, n);
    let det = m11 * m22 - m12 * m12;
    let k1_ref = (b1 * m22 - b2 * m12) / det;
    let k3_ref = (m11 * b2 - m12 * b1) / det;
    let ForceLaw::Duffing { k1, k3 } =
        ForceLaw::calibrate(ForceLawKind::Duffing, &cal(e_star, r, depth)).unwrap()
    else {
        panic!("expected a Duffing law");
    };
    assert!((k1 - k1_ref).abs() < 1e-6 * k1_ref, "{k1} vs {k1_ref}");
    assert!((k3 - k3_ref).abs() < 1e-6 * k3_ref, "{k3} vs {k3_ref}");
}

#[test]
fn duffing_fit_stays_within_four_percent_of_hertz_on_the_working_range() {
    let (e_star, r, depth) = (effective_modulus(3e6, 0.47), 5e-3, 2e-3);
    let law = ForceLaw::calibrate(ForceLawKind::Duffing, &cal(e_star, r, depth)).unwrap();
    let c = 4.0 / 3.0 * e_star * r.sqrt();
    let f_d = c * depth.powf(1.5);
    let worst = (0..=1000)
        .map(|i| depth * i as f64 / 1000.0)
        .map(|d| (law.magnitude(d) - c * d.powf(1.5)).abs() / f_d)
        .fold(0.0, f64::max);
    // docs/model.md §3.3 quotes 3.9 %.
    assert!(worst < 0.040, "worst relative error {worst}");
    assert!(
        worst > 0.030,
        "the fit is not exact; {worst} is suspiciously small"
    );
}

#[test]
fn linear_law_is_the_six_sevenths_fit() {
    let law = ForceLaw::calibrate(ForceLawKind::Linear, &cal(1e6, 1.0, 1.0)).unwrap();
    assert_eq!(
        law,
        ForceLaw::Linear {
            k1: 6.0 / 7.0 * 4.0e6 / 3.0
        }
    );
}

#[test]
fn paper_example_gives_about_twenty_newtons_at_one_and_a_half_millimetres() {
    // docs/model.md §3.3: E* = 3.85 MPa, 5 mm sphere on a 50 mm radius surface.
    let hc = HertzCalibration {
        effective_modulus: 3.85e6,
        object_curvature: 1.0 / 0.05,
        probe_curvature: 1.0 / 0.005,
        depth_range: 1.5e-3,
        contact_radius: 1e-3,
        flat_radius: 1e3,
    };
    let c = 4.0 / 3.0 * 3.85e6 * (1.0f64 / 220.0).sqrt();
    let hertz = c * 1.5e-3f64.powf(1.5);
    assert!((hertz - 20.0).abs() < 1.0, "Hertz {hertz}");
    let law = ForceLaw::calibrate(ForceLawKind::Duffing, &hc).unwrap();
    assert!((law.magnitude(1.5e-3) - hertz).abs() < 0.04 * hertz);
}

#[test]
fn concave_contact_falls_back_to_the_flat_punch() {
    let hc = HertzCalibration {
        effective_modulus: 2e6,
        object_curvature: -50.0,
        probe_curvature: 20.0,
        depth_range: 1e-3,
        contact_radius: 4e-3,
        flat_radius: 1e3,
    };
    let law = ForceLaw::calibrate(ForceLawKind::Duffing, &hc).unwrap();
    assert_eq!(
        law,
        ForceLaw::Duffing {
            k1: 2.0 * 2e6 * 4e-3,
            k3: 0.0
        }
    );
    let no_radius = HertzCalibration {
        contact_radius: 0.0,
        ..hc
    };
    assert_eq!(
        ForceLaw::calibrate(ForceLawKind::Linear, &no_radius),
        Err(ForceCalibrateError::BadContactRadius)
    );
}

#[test]
fn bad_calibration_inputs_are_typed_errors() {
    let good = cal(1e6, 0.01, 1e-3);
    let k = ForceLawKind::Duffing;
    let e = |c: HertzCalibration| ForceLaw::calibrate(k, &c).unwrap_err();
    assert_eq!(
        e(HertzCalibration {
            effective_modulus: -1.0,
            ..good
        }),
        ForceCalibrateError::BadModulus
    );
    assert_eq!(
        e(HertzCalibration {
            effective_modulus: f64::NAN,
            ..good
        }),
        ForceCalibrateError::BadModulus
    );
    assert_eq!(
        e(HertzCalibration {
            depth_range: 0.0,
            ..good
        }),
        ForceCalibrateError::BadDepthRange
    );
    assert_eq!(
        e(HertzCalibration {
            object_curvature: f64::INFINITY,
            ..good
        }),
        ForceCalibrateError::BadCurvature
    );
}

#[test]
fn force_is_zero_without_penetration_and_for_non_finite_depth() {
    let law = ForceLaw::Duffing { k1: 10.0, k3: 1e5 };
    assert_eq!(law.magnitude(0.0), 0.0);
    assert_eq!(law.magnitude(-1.0), 0.0);
    assert_eq!(law.magnitude(f64::NAN), 0.0);
    assert_eq!(law.magnitude(f64::INFINITY), 0.0);
    assert_eq!(law.stiffness(0.0), 10.0);
    assert!((law.stiffness(0.01) - (10.0 + 3.0 * 1e5 * 1e-4)).abs() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn calibrated_laws_harden_and_grow_monotonically(
        e in 1e4f64..1e9, r in 1e-4f64..1.0, depth in 1e-5f64..1e-1, d1 in 0.0f64..1.0, d2 in 0.0f64..1.0,
    ) {
        let law = ForceLaw::calibrate(ForceLawKind::Duffing, &cal(e, r, depth)).unwrap();
        let (lo, hi) = if d1 < d2 { (d1, d2) } else { (d2, d1) };
        let (lo, hi) = (lo * 2.0 * depth, hi * 2.0 * depth);
        prop_assert!(law.magnitude(lo) <= law.magnitude(hi));
        prop_assert!(law.stiffness(lo) <= law.stiffness(hi) * (1.0 + 1e-12));
        prop_assert!(law.magnitude(hi).is_finite());
    }
}
