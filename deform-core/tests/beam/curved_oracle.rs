//! The f64 cancellation-free tip formulas against the 256-bit textbook oracle, over the hard
//! range of the issue: z = h/(2R) in [1e-7, 0.9], span in [1e-4, 2π − 1e-3], μ in
//! [−0.99, 0.4999], E in [1e-3, 1e12] Pa, R in [1e-6, 1e8] m, t_z in [1e-6, 1e3] m, plane stress
//! and strain, every clamp and arm, exact and thin.
//!
//! Error measure: norm-wise, max_ij |C − C_oracle| / max_ij |C_oracle| for the 2x2 compliance,
//! and max_i |c − c_oracle| / max_i |c_oracle| for the couple column. Component-wise relative
//! error is not meaningful: single components cross zero (u_F2 at α = π, v_F1 where the
//! shear and bending terms balance), and the tangential column with an arm is the sum of the
//! F2 field and the couple −ρF2, whose leading terms cancel (a tangential force near the
//! centroid of a short bar is nearly axial); the kernel removes that cancellation with a
//! series, and the 1024-bit test below checks it on nearly flat bars.

use super::oracle::{self, Input};
use deform_core::beam::{
    Clamp, CurvedBeam, CurvedBeamParameters, CurvedModel, Material, Plane, TangentialArm,
};
use proptest::prelude::*;
use std::f64::consts::TAU;

/// The asserted bound: the issue asks for 1e-9; the measured worst over 20 000 cases is
/// 1.9e-14 (stated in `deform_core::beam`'s docs), so 1e-11 still leaves a 500x margin.
const BOUND: f64 = 1e-11;

fn build(inp: &Input, model: CurvedModel) -> CurvedBeam {
    let plane = if inp.plane_strain {
        Plane::Strain
    } else {
        Plane::Stress
    };
    let mat = Material::new(inp.youngs, inp.poisson, plane).expect("valid material");
    let mut p = CurvedBeamParameters::new(inp.mid_radius, inp.width, inp.span, inp.thickness, mat);
    p.clamp = if inp.kappa == 0.0 {
        Clamp::Radial
    } else if inp.kappa == 1.0 {
        Clamp::Axial
    } else {
        Clamp::Mean
    };
    p.arm = match inp.arm {
        0 => TangentialArm::Centre,
        1 => TangentialArm::Mid,
        _ => TangentialArm::Outer,
    };
    p.model = model;
    CurvedBeam::new(&p).expect("valid beam")
}

/// (matrix error, couple-column error) of the f64 result against the oracle.
pub fn errors(inp: &Input, model: CurvedModel) -> (f64, f64) {
    let beam = build(inp, model);
    let tip = match model {
        CurvedModel::Exact => oracle::exact(inp),
        CurvedModel::Thin => oracle::thin(inp),
    };
    let c = beam.end_compliance();
    let m = beam.couple_compliance();
    let mut scale: f64 = 0.0;
    let mut err: f64 = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            scale = scale.max(tip.c[i][j].abs());
            err = err.max((c[(i, j)] - tip.c[i][j]).abs());
        }
    }
    let m_scale = tip.m[0].abs().max(tip.m[1].abs());
    let m_err = (m[0] - tip.m[0]).abs().max((m[1] - tip.m[1]).abs());
    (err / scale, m_err / m_scale)
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.log10()..hi.log10()).prop_map(|e| 10f64.powf(e))
}

fn input() -> impl Strategy<Value = Input> {
    let span = prop_oneof![log_uniform(1e-4, 1.0), 1.0..(TAU - 1e-3)];
    (
        log_uniform(1e-6, 1e8),
        log_uniform(1e-7, 0.9),
        span,
        log_uniform(1e-3, 1e12),
        -0.99..0.4999f64,
        any::<bool>(),
        log_uniform(1e-6, 1e3),
        prop_oneof![Just(0.0), Just(1.0), Just(0.5)],
        0u8..3,
    )
        .prop_map(
            |(r, z, span, youngs, poisson, plane_strain, thickness, kappa, arm)| Input {
                mid_radius: r,
                width: 2.0 * r * z,
                span,
                youngs,
                poisson,
                plane_strain,
                thickness,
                kappa,
                arm,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 320, ..ProptestConfig::default() })]

    #[test]
    fn exact_tip_matches_256_bit_textbook_formula(inp in input()) {
        let (e, em) = errors(&inp, CurvedModel::Exact);
        prop_assert!(e < BOUND, "compliance rel. error {e:e} for {inp:?}");
        prop_assert!(em < BOUND, "couple rel. error {em:e} for {inp:?}");
    }

    #[test]
    fn thin_tip_matches_256_bit_textbook_formula(inp in input()) {
        let (e, em) = errors(&inp, CurvedModel::Thin);
        prop_assert!(e < BOUND, "compliance rel. error {e:e} for {inp:?}");
        prop_assert!(em < BOUND, "couple rel. error {em:e} for {inp:?}");
    }
}

/// Regression cases at the corners of the range (docs/model.md §4.5 items 1 and 3): the thinnest
/// bar, the shortest arc, a nearly closed ring, a thick bar, near-incompressible plane strain.
#[test]
fn corner_cases_match_the_oracle() {
    let base = Input {
        mid_radius: 1.0,
        width: 0.1,
        span: 1.0,
        youngs: 3e6,
        poisson: 0.47,
        plane_strain: false,
        thickness: 1.0,
        kappa: 0.0,
        arm: 2,
    };
    let cases = [
        Input {
            width: 2e-7,
            ..base
        },
        Input {
            width: 2e-5,
            span: 1e-4,
            ..base
        },
        Input {
            span: TAU - 1e-3,
            ..base
        },
        Input { width: 1.8, ..base },
        Input {
            poisson: 0.4999,
            plane_strain: true,
            kappa: 1.0,
            ..base
        },
        Input {
            mid_radius: 1e8,
            width: 0.2,
            span: 1e-4,
            kappa: 0.5,
            arm: 1,
            ..base
        },
        Input {
            poisson: -0.99,
            arm: 0,
            ..base
        },
    ];
    for inp in &cases {
        for model in [CurvedModel::Exact, CurvedModel::Thin] {
            let (e, em) = errors(inp, model);
            assert!(e < BOUND && em < BOUND, "{model:?} {inp:?}: {e:e} {em:e}");
        }
    }
}

/// A deterministic sample of the same range; `BEAM_MEASURE=20000 cargo test -p deform-core
/// --release --test lib worst_case -- --nocapture` reproduces the measured bound stated in
/// the `deform_core::beam` docs (default: 64 cases, to keep the suite quick).
#[test]
fn worst_case_error_over_a_deterministic_sample() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let n: usize = std::env::var("BEAM_MEASURE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64);
    let mut runner = TestRunner::deterministic();
    let strat = input();
    let names = ["exact C", "exact couple", "thin C", "thin couple"];
    let mut worst = [(0.0f64, None::<Input>); 4];
    for _ in 0..n {
        let inp = strat.new_tree(&mut runner).expect("strategy").current();
        for (k, model) in [CurvedModel::Exact, CurvedModel::Thin]
            .into_iter()
            .enumerate()
        {
            let (e, em) = errors(&inp, model);
            if e > worst[2 * k].0 {
                worst[2 * k] = (e, Some(inp));
            }
            if em > worst[2 * k + 1].0 {
                worst[2 * k + 1] = (em, Some(inp));
            }
        }
    }
    for (name, w) in names.iter().zip(&worst) {
        println!("{n} cases, worst {name}: {:e} at {:?}", w.0, w.1);
        assert!(w.0 < BOUND, "{name}: {:e} at {:?}", w.0, w.1);
    }
}

/// Nearly flat bars at fixed arc length L = 1 m, h = 0.1 m (docs/model.md §4.5 item 3): R up to
/// 1e10 m (α = 1e-10, z = 5e-12). The textbook form then cancels beyond 256 bits, so the
/// oracle runs at 1024 bits. Every column, including the tangential one with an arm, keeps
/// full precision (measured ≤ 4e-16 norm-wise).
#[test]
fn nearly_flat_bars_match_a_1024_bit_oracle_in_every_column() {
    for r in [1e4, 1e6, 1e8, 1e10] {
        for arm in 0..3u8 {
            for kappa in [0.0, 1.0, 0.5] {
                let inp = Input {
                    mid_radius: r,
                    width: 0.1,
                    span: 1.0 / r,
                    youngs: 3e6,
                    poisson: 0.47,
                    plane_strain: false,
                    thickness: 1.0,
                    kappa,
                    arm,
                };
                for model in [CurvedModel::Exact, CurvedModel::Thin] {
                    let (e, em) = oracle::with_precision(1024, || errors(&inp, model));
                    assert!(e < 1e-14 && em < 1e-14, "{model:?} {inp:?}: {e:e} {em:e}");
                }
            }
        }
    }
}
