//! Tip compliance: classical limits, the reference tables of docs/model.md §4.3, §4.5 item 3 and the
//! FEM table, curved vs straight, reciprocity, definiteness, plane strain, singular spans.

use super::common::{ARMS, CLAMPS, curved, curved_rh, rel, rubber};
use deform_core::beam::{
    Clamp, CurvedBeam, CurvedBeamParameters, CurvedModel, EndLoad, Material, Plane, Section,
    StraightBeam, StraightBeamParameters, TangentialArm,
};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI, TAU};

use CurvedModel::{Exact, Thin};
use TangentialArm::{Centre, Mid, Outer};

/// |x − printed| within half a unit of the printed value's last digit (`digits` significant).
fn matches_printed(x: f64, printed: f64, digits: i32) -> bool {
    let unit = 10f64.powi(printed.abs().log10().floor() as i32 - (digits - 1));
    (x - printed).abs() <= 0.5 * unit * (1.0 + 1e-9)
}

/// |x − printed| within half a unit of the printed value's last decimal place.
fn matches_decimals(x: f64, printed: f64, decimals: i32) -> bool {
    (x - printed).abs() <= 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9)
}

fn couple(beam: &CurvedBeam) -> (f64, f64) {
    let m = beam.couple_compliance();
    (m.x, m.y)
}

#[test]
fn quarter_circle_exact_over_thin_matches_the_printed_ratio_table() {
    // docs/model.md §4.3: exact/EB − 1 for a quarter circle under a radial load.
    let table = [
        (0.5, 3.55e-2, 3),
        (0.2, 5.95e-3, 3),
        (0.1, 1.50e-3, 3),
        (0.05, 3.75e-4, 3),
        (0.02, 6.0e-5, 2),
        (0.01, 1.5e-5, 2),
    ];
    for (h_over_r, printed, digits) in table {
        let ex = curved_rh(1.0, h_over_r, FRAC_PI_2, Clamp::Radial, Outer, Exact);
        let th = curved_rh(1.0, h_over_r, FRAC_PI_2, Clamp::Radial, Outer, Thin);
        let dev = ex.end_compliance()[(0, 0)] / th.end_compliance()[(0, 0)] - 1.0;
        assert!(
            matches_printed(dev, printed, digits),
            "h/R {h_over_r}: {dev:e} vs {printed:e}"
        );
        // ... and it is independent of μ (exactly, for this load and span).
        let mut p = *ex.parameters();
        p.material = Material::new(3e6, -0.5, Plane::Stress).expect("material");
        let other = CurvedBeam::new(&p).expect("beam");
        assert!(rel(other.end_compliance()[(0, 0)], ex.end_compliance()[(0, 0)]) < 1e-13);
    }
}

/// Ratios exact/thin (μ = 0.47, radial clamp, F2 through O) of (F1 u, F1 v, F2 u, F2 v, M u, M v).
fn ratios(h_over_r: f64, span: f64) -> [f64; 6] {
    let ex = curved_rh(1.0, h_over_r, span, Clamp::Radial, Centre, Exact);
    let th = curved_rh(1.0, h_over_r, span, Clamp::Radial, Centre, Thin);
    let (ce, ct) = (ex.end_compliance(), th.end_compliance());
    let (me, mt) = (couple(&ex), couple(&th));
    [
        ce[(0, 0)] / ct[(0, 0)],
        ce[(1, 0)] / ct[(1, 0)],
        ce[(0, 1)] / ct[(0, 1)],
        ce[(1, 1)] / ct[(1, 1)],
        me.0 / mt.0,
        me.1 / mt.1,
    ]
}

#[test]
fn exact_over_thin_ratios_match_the_printed_table() {
    // docs/model.md §4.3, second table, every row; decimals as printed.
    let rows: [(f64, f64, [f64; 6], i32); 6] = [
        (
            0.2,
            FRAC_PI_6,
            [1.146, 1.229, 0.977, 1.014, 0.996, 1.121],
            3,
        ),
        (
            0.2,
            FRAC_PI_2,
            [1.006, 1.011, 0.977, 0.949, 0.996, 1.011],
            3,
        ),
        (0.2, PI, [1.006, 0.994, 0.977, 1.006, 0.996, 1.001], 3),
        (
            0.05,
            FRAC_PI_6,
            [1.0092, 1.0144, 0.9985, 1.0009, 0.9997, 1.0076],
            4,
        ),
        (
            0.05,
            FRAC_PI_2,
            [1.0004, 1.0007, 0.9985, 0.9968, 0.9997, 1.0007],
            4,
        ),
        (
            0.01,
            FRAC_PI_6,
            [1.00037, 1.00058, 0.99994, 1.00004, 0.99999, 1.00030],
            5,
        ),
    ];
    for (h_over_r, span, printed, digits) in rows {
        let got = ratios(h_over_r, span);
        for k in 0..6 {
            assert!(
                matches_decimals(got[k], printed[k], digits),
                "h/R {h_over_r} span {span}: entry {k} = {} vs {}",
                got[k],
                printed[k]
            );
        }
    }
}

#[test]
fn exact_minus_thin_shrinks_like_width_over_radius_squared() {
    // Halving h/R divides every deviation by ≈ 4 (docs/model.md §4.3: "tends to 1 like (h/R)²").
    for span in [FRAC_PI_6, FRAC_PI_2, 2.5] {
        let coarse = ratios(0.02, span);
        let fine = ratios(0.01, span);
        for k in 0..6 {
            let q = (coarse[k] - 1.0) / (fine[k] - 1.0);
            assert!(
                (q - 4.0).abs() < 0.05,
                "span {span} entry {k}: ratio of deviations {q}"
            );
        }
    }
}

/// docs/model.md §4.5 item 3: L = 1, h = 0.1, F1 = 1, E = 3e6, μ = 0.47, tip u at radius R.
fn straight_limit_u(r: f64, clamp: Clamp) -> f64 {
    let beam = curved_rh(r, 0.1, 1.0 / r, clamp, Outer, Exact);
    beam.tip_displacement(&EndLoad {
        radial: 1.0,
        ..Default::default()
    })
    .x
}

#[test]
fn large_radius_table_of_the_reference_is_reproduced() {
    let rows = [
        (1e1, -1.34529e-3, -1.33069e-3, 6),
        (1e3, -1.3480331e-3, -1.3333331e-3, 8),
        (1e4, -1.34803333e-3, -1.33333333e-3, 9),
        (1e5, -1.34803333e-3, -1.33333333e-3, 9),
    ];
    for (r, radial, axial, digits) in rows {
        let ur = straight_limit_u(r, Clamp::Radial);
        let ua = straight_limit_u(r, Clamp::Axial);
        assert!(
            matches_printed(ur, radial, digits),
            "R {r}: radial {ur:e} vs {radial:e}"
        );
        assert!(
            matches_printed(ua, axial, digits),
            "R {r}: axial {ua:e} vs {axial:e}"
        );
    }
}

#[test]
fn nearly_flat_bar_at_radius_1e10_reaches_the_straight_limits() {
    // u → −FL³/(3EI) − 3F(1+μ)L/(Eh) (radial clamp), −FL³/(3EI) (axial clamp), O(1/R) away.
    let (l, h, e, mu) = (1.0, 0.1, 3e6, 0.47);
    let eb = -l * l * l / (3.0 * e * h * h * h / 12.0);
    let shear = -3.0 * (1.0 + mu) * l / (e * h);
    let ur = straight_limit_u(1e10, Clamp::Radial);
    let ua = straight_limit_u(1e10, Clamp::Axial);
    assert!(ur.is_finite() && ua.is_finite());
    assert!(
        rel(ur, eb + shear) < 1e-9,
        "radial {ur:e} vs {:e}",
        eb + shear
    );
    assert!(rel(ua, eb) < 1e-9, "axial {ua:e} vs {eb:e}");
    // The couple column: u → M L²/(2EI), v → 0 relative to it.
    let beam = curved_rh(1e10, h, l / 1e10, Clamp::Radial, Outer, Exact);
    let (um, vm) = couple(&beam);
    let ei = e * h * h * h / 12.0;
    assert!(rel(um, l * l / (2.0 * ei)) < 1e-9, "{um:e}");
    assert!(vm.abs() < 1e-6 * um.abs(), "{vm:e}");
}

#[test]
fn curved_bar_tends_to_the_straight_beam_with_shear() {
    // Large R at fixed arc length: the exact curved bar (radial clamp) is the Timoshenko
    // cantilever with the 2D elasticity shear area κA = 2A/3 (3FL/(2Gh)); the axial clamp is
    // Euler-Bernoulli; a tangential force at the centroid stretches it by FL/(EA).
    let (l, h, tz) = (0.8, 0.05, 0.02);
    let mat = rubber();
    let r = 1e5;
    let mk = |clamp, arm, model| {
        let mut p = CurvedBeamParameters::new(r, h, l / r, tz, mat);
        p.clamp = clamp;
        p.arm = arm;
        p.model = model;
        CurvedBeam::new(&p).expect("beam")
    };
    let section = Section::General {
        area: h * tz,
        second_moment: tz * h * h * h / 12.0,
        shear_area: 2.0 / 3.0 * h * tz,
    };
    let straight = |shear, axial| {
        StraightBeam::new(&StraightBeamParameters {
            length: l,
            section,
            material: mat,
            shear,
            axial,
        })
        .expect("straight")
    };
    let timoshenko = straight(true, true);
    let euler = straight(false, true);
    let radial = mk(Clamp::Radial, Mid, Exact).end_compliance();
    let axial = mk(Clamp::Axial, Mid, Exact).end_compliance();
    let thin = mk(Clamp::Radial, Mid, Thin).end_compliance();
    // A force −F1 e_r is transverse to the tip axis e_θ: u = −c_t F1.
    assert!(rel(-radial[(0, 0)], timoshenko.transverse_compliance()) < 1e-5);
    assert!(rel(-axial[(0, 0)], euler.transverse_compliance()) < 1e-5);
    assert!(rel(-thin[(0, 0)], euler.transverse_compliance()) < 1e-5);
    // A force −F2 e_θ at the centroid is axial: v = −F2 L/(EA).
    let c_a = euler.axial_compliance().expect("axial on");
    assert!(
        rel(-radial[(1, 1)], c_a) < 1e-3,
        "{:e} vs {c_a:e}",
        -radial[(1, 1)]
    );
    // The 3D stiffness for the tip axis agrees on the transverse direction.
    let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::y());
    let k = timoshenko.end_stiffness(&axis);
    assert!(rel(k[(0, 0)], -1.0 / radial[(0, 0)]) < 1e-5);
}

/// One FEM table row: (span, t, load 1|2, u_cf, v_cf, u_fem, v_fem, Δ% radial, axial, mean).
type FemRow = (f64, f64, u8, f64, f64, f64, f64, f64, f64, f64);

/// docs/model.md §4.6, every row.
const FEM: [FemRow; 24] = [
    (
        FRAC_PI_6, 0.05, 1, -1.5744e-3, -3.1352e-4, -1.5662e-3, -3.1113e-4, 0.53, 0.31, 0.11,
    ),
    (
        FRAC_PI_6, 0.05, 2, 4.3016e-3, 7.4825e-4, 4.2926e-3, 7.4556e-4, 0.21, 0.39, 0.30,
    ),
    (
        FRAC_PI_6, 0.2, 1, -3.3773e-5, -7.1065e-6, -3.2623e-5, -6.7402e-6, 3.50, 7.76, 1.83,
    ),
    (
        FRAC_PI_6, 0.2, 2, 8.1587e-5, 1.4610e-5, 8.1033e-5, 1.4374e-5, 0.73, 3.15, 1.95,
    ),
    (
        FRAC_PI_6, 0.5, 1, -4.4464e-6, -1.0642e-6, -4.0315e-6, -9.1760e-7, 9.63, 39.3, 9.69,
    ),
    (
        FRAC_PI_6, 0.5, 2, 7.0988e-6, 1.4275e-6, 7.0240e-6, 1.3652e-6, 1.34, 12.4, 7.18,
    ),
    (
        FRAC_PI_2, 0.05, 1, -2.7075e-2, -1.7241e-2, -2.7053e-2, -1.7218e-2, 0.10, 0.10, 0.10,
    ),
    (
        FRAC_PI_2, 0.05, 2, 1.7206e-2, 7.3726e-3, 1.7212e-2, 7.3779e-3, 0.04, 0.19, 0.07,
    ),
    (
        FRAC_PI_2, 0.2, 1, -5.2526e-4, -3.3567e-4, -5.2369e-4, -3.3377e-4, 0.39, 0.39, 0.39,
    ),
    (
        FRAC_PI_2, 0.2, 2, 3.2635e-4, 1.3676e-4, 3.2776e-4, 1.3819e-4, 0.57, 2.57, 1.02,
    ),
    (
        FRAC_PI_2, 0.5, 1, -5.0226e-5, -3.2535e-5, -4.9897e-5, -3.2061e-5, 0.96, 0.96, 0.96,
    ),
    (
        FRAC_PI_2, 0.5, 2, 2.8395e-5, 1.0704e-5, 2.9012e-5, 1.1342e-5, 2.92, 11.9, 5.03,
    ),
    (
        PI, 0.05, 1, -5.4150e-2, -6.8895e-2, -5.4150e-2, -6.8906e-2, 0.01, 0.06, 0.02,
    ),
    (
        PI, 0.05, 2, 0.0, -5.4150e-2, -1.2111e-6, -5.4106e-2, 0.08, 0.08, 0.08,
    ),
    (
        PI, 0.2, 1, -1.0505e-3, -1.3240e-3, -1.0505e-3, -1.3269e-3, 0.17, 0.78, 0.31,
    ),
    (
        PI, 0.2, 2, 0.0, -1.0505e-3, -3.1502e-7, -1.0474e-3, 0.30, 0.30, 0.30,
    ),
    (
        PI, 0.5, 1, -1.0045e-4, -1.2186e-4, -1.0044e-4, -1.2310e-4, 0.78, 3.62, 1.46,
    ),
    (
        PI, 0.5, 2, 0.0, -1.0045e-4, -1.2491e-7, -9.9774e-5, 0.69, 0.69, 0.69,
    ),
    (
        1.5 * PI,
        0.05,
        1,
        -8.1225e-2,
        -1.7241e-2,
        -8.1203e-2,
        -1.7262e-2,
        0.04,
        0.04,
        0.04,
    ),
    (
        1.5 * PI,
        0.05,
        2,
        1.7206e-2,
        -1.1567e-1,
        1.7212e-2,
        -1.1568e-1,
        0.01,
        0.03,
        0.01,
    ),
    (
        1.5 * PI,
        0.2,
        1,
        -1.5758e-3,
        -3.3567e-4,
        -1.5742e-3,
        -3.3694e-4,
        0.13,
        0.13,
        0.13,
    ),
    (
        1.5 * PI,
        0.2,
        2,
        3.2635e-4,
        -2.2378e-3,
        3.2776e-4,
        -2.2392e-3,
        0.09,
        0.41,
        0.16,
    ),
    (
        1.5 * PI,
        0.5,
        1,
        -1.5068e-4,
        -3.2535e-5,
        -1.5035e-4,
        -3.2759e-5,
        0.26,
        0.26,
        0.26,
    ),
    (
        1.5 * PI,
        0.5,
        2,
        2.8395e-5,
        -2.1161e-4,
        2.9012e-5,
        -2.1221e-4,
        0.40,
        1.93,
        0.77,
    ),
];

#[test]
fn fem_table_closed_form_columns_and_deltas_are_reproduced() {
    // a = 0.05 m, b = a(1+t), unit loads per unit thickness, F2 = the paper's field (through O).
    let a = 0.05;
    for (span, t, load, u_cf, v_cf, u_fem, v_fem, d_r, d_a, d_m) in FEM {
        for (clamp, printed_delta) in [
            (Clamp::Radial, d_r),
            (Clamp::Axial, d_a),
            (Clamp::Mean, d_m),
        ] {
            let beam = curved(a, a * (1.0 + t), span, clamp, Centre, Exact);
            let c = beam.end_compliance();
            let j = usize::from(load - 1);
            let (u, v) = (c[(0, j)], c[(1, j)]);
            if clamp == Clamp::Radial {
                let norm = u_cf.hypot(v_cf);
                if u_cf == 0.0 {
                    assert!(u.abs() < 1e-12 * norm, "{span} {t} F{load}: u = {u:e}");
                } else {
                    assert!(
                        matches_printed(u, u_cf, 5),
                        "{span} {t} F{load}: u {u:e} vs {u_cf:e}"
                    );
                }
                assert!(
                    matches_printed(v, v_cf, 5),
                    "{span} {t} F{load}: v {v:e} vs {v_cf:e}"
                );
            }
            let delta = 100.0 * (u_fem - u).hypot(v_fem - v) / u.hypot(v);
            // Printed Δ has 2-3 significant digits and the FEM values 5: allow that rounding.
            let slack = 0.006 + 0.01 * printed_delta;
            assert!(
                (delta - printed_delta).abs() <= slack,
                "{span} {t} F{load} {clamp:?}: Δ {delta:.4}% vs printed {printed_delta}%"
            );
        }
    }
}

/// Span grid over (0, 2π), dense near both ends.
fn span_grid() -> Vec<f64> {
    let mut v: Vec<f64> = (1..=200).map(|k| TAU * k as f64 / 201.0).collect();
    v.extend([1e-4, 1e-3, 1e-2, TAU - 1e-2, TAU - 1e-3]);
    v
}

/// |C12 − C21| / sqrt|C11 C22| of the work-conjugate compliance.
fn asymmetry(c: &nalgebra::Matrix2<f64>) -> f64 {
    (c[(0, 1)] - c[(1, 0)]).abs() / (c[(0, 0)] * c[(1, 1)]).abs().sqrt()
}

#[test]
fn thin_conjugate_compliance_at_the_centroid_is_exactly_symmetric() {
    for span in span_grid() {
        for h in [1e-4, 0.05, 0.4] {
            let c = curved_rh(1.0, h, span, Clamp::Radial, Mid, Thin).conjugate_compliance();
            assert!(
                asymmetry(&c) < 1e-12,
                "span {span} h {h}: {:e}",
                asymmetry(&c)
            );
        }
    }
}

#[test]
fn exact_conjugate_compliance_at_the_centroid_is_nearly_symmetric() {
    // docs/model.md §4.5 item 6: with F2 at r0, |C12 − C21|/sqrt|C11 C22| ≤ 3.7 % for t ≤ 0.5.
    // Measured on this grid (205 spans): 3.68 % (t = 0.5), 2.03 % (0.2), 1.18 % (0.1),
    // 0.141 % (0.01): roughly linear in t.
    let a = 1.0;
    for (t, bound) in [(0.5, 0.037), (0.2, 0.021), (0.1, 0.012), (0.01, 0.0015)] {
        let mut worst: f64 = 0.0;
        for span in span_grid() {
            let c =
                curved(a, a * (1.0 + t), span, Clamp::Radial, Mid, Exact).conjugate_compliance();
            worst = worst.max(asymmetry(&c));
        }
        println!("t {t}: worst asymmetry {worst:e}");
        assert!(
            worst <= bound,
            "t {t}: worst asymmetry {worst:e} > {bound:e}"
        );
    }
}

#[test]
fn conjugate_compliance_has_a_positive_definite_symmetric_part_for_every_span() {
    // Exact with the arm at r0 or b, thin with the arm at r0 (work-conjugate). Thin with the
    // arm at b is not work-conjugate (load at b, displacement at r0, no axial flexibility) and
    // is indefinite for short spans: see the next test.
    for (model, arms) in [(Exact, &[Mid, Outer][..]), (Thin, &[Mid][..])] {
        for clamp in CLAMPS {
            for &arm in arms {
                for t in [1e-3, 0.05, 0.2, 0.5] {
                    for span in span_grid() {
                        let beam = curved(1.0, 1.0 + t, span, clamp, arm, model);
                        let c = -beam.end_compliance();
                        let s = (c + c.transpose()) * 0.5;
                        let det = s.determinant();
                        assert!(
                            s[(0, 0)] > 0.0 && det > 0.0,
                            "{model:?} {clamp:?} {arm:?} t {t} span {span}: {s:?}"
                        );
                        assert!(beam.end_stiffness().is_some());
                    }
                }
            }
        }
    }
}

#[test]
fn thin_model_with_the_outer_arm_is_indefinite_for_short_thin_bars() {
    // Documented limitation (see `deform_core::beam`): bending-only, inextensible, and the
    // load at b is not conjugate to v at r0; the exact model is definite for the same bar,
    // and so is the thin model's load-point form (displacement at b).
    let thin = -curved(1.0, 1.001, 0.03, Clamp::Radial, Outer, Thin).end_compliance();
    let exact = -curved(1.0, 1.001, 0.03, Clamp::Radial, Outer, Exact).end_compliance();
    let sym = |c: nalgebra::Matrix2<f64>| (c + c.transpose()) * 0.5;
    assert!(sym(thin).determinant() < 0.0);
    assert!(sym(exact).determinant() > 0.0 && exact[(0, 0)] > 0.0);
    let thin_p = curved(1.0, 1.001, 0.03, Clamp::Radial, Outer, Thin).conjugate_compliance();
    assert!(sym(thin_p).determinant() > 0.0 && thin_p[(0, 0)] > 0.0);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, ..Default::default() })]

    #[test]
    fn exact_conjugate_compliance_is_definite_for_random_bars(
        span in 1e-3..(TAU - 1e-3),
        log_z in -6.0..-0.3f64,
        mu in -0.9..0.49f64,
        outer in proptest::bool::ANY,
        clamp in 0usize..3,
    ) {
        let z = 10f64.powf(log_z);
        let mut p = CurvedBeamParameters::new(1.0, 2.0 * z, span, 1.0,
            Material::new(1.0, mu, Plane::Stress).expect("material"));
        p.arm = if outer { Outer } else { Mid };
        p.clamp = CLAMPS[clamp];
        let c = -CurvedBeam::new(&p).expect("beam").end_compliance();
        let s = (c + c.transpose()) * 0.5;
        proptest::prop_assert!(s[(0, 0)] > 0.0 && s.determinant() > 0.0, "{:?}", s);
    }
}

#[test]
fn tip_map_with_the_force_through_the_centre_is_singular_near_the_reference_span() {
    // docs/model.md §4.5 item 6: α* = 8.67° for t = 0.2 with the paper's field (arm through O).
    let det = |deg: f64| {
        curved(1.0, 1.2, deg.to_radians(), Clamp::Radial, Centre, Exact)
            .end_compliance()
            .determinant()
    };
    assert!(det(8.6) * det(8.75) < 0.0, "{} {}", det(8.6), det(8.75));
    // With the arm at r0 or b there is no such span (checked in the definiteness test).
}

#[test]
fn plane_strain_equals_plane_stress_with_substituted_constants() {
    let (e, mu) = (2.5e6, 0.3);
    let strain = Material::new(e, mu, Plane::Strain).expect("material");
    let stress =
        Material::new(e / (1.0 - mu * mu), mu / (1.0 - mu), Plane::Stress).expect("material");
    for model in [Exact, Thin] {
        for clamp in CLAMPS {
            for arm in ARMS {
                let mk = |m: Material| {
                    let mut p = CurvedBeamParameters::new(0.3, 0.04, 2.0, 0.01, m);
                    p.clamp = clamp;
                    p.arm = arm;
                    p.model = model;
                    CurvedBeam::new(&p).expect("beam")
                };
                let (a, b) = (mk(strain), mk(stress));
                let d = (a.end_compliance() - b.end_compliance()).abs().max();
                assert!(
                    d < 1e-14 * b.end_compliance().abs().max(),
                    "{model:?} {clamp:?} {arm:?}"
                );
                let load = EndLoad {
                    radial: 0.3,
                    tangential: 0.2,
                    couple: 0.01,
                };
                let fa = a.displacement(0.31, 1.1, &load);
                let fb = b.displacement(0.31, 1.1, &load);
                assert!((fa - fb).abs().max() < 1e-12 * fb.abs().max());
            }
        }
    }
}

#[test]
fn thin_model_ignores_the_clamp_variant_and_exact_variants_differ_by_a_rigid_rotation() {
    let ex: Vec<_> = CLAMPS
        .iter()
        .map(|&c| curved(1.0, 1.1, 2.0, c, Outer, Exact))
        .collect();
    let th: Vec<_> = CLAMPS
        .iter()
        .map(|&c| curved(1.0, 1.1, 2.0, c, Outer, Thin))
        .collect();
    assert_eq!(th[0].end_compliance(), th[1].end_compliance());
    assert_eq!(th[0].end_compliance(), th[2].end_compliance());
    // Δ(u, v) = δω r0 (sin α, 1 − cos α) in every column, with δω(mean) = δω(axial)/2.
    let (r0, al) = (ex[0].mid_radius(), 2.0f64);
    for j in 0..2 {
        let d_ax = ex[1].end_compliance().column(j) - ex[0].end_compliance().column(j);
        let d_mean = ex[2].end_compliance().column(j) - ex[0].end_compliance().column(j);
        let omega = d_ax[0] / (r0 * al.sin());
        assert!(rel(d_ax[1], omega * r0 * (1.0 - al.cos())) < 1e-9);
        assert!((d_mean - d_ax * 0.5).abs().max() < 1e-9 * d_ax.abs().max());
    }
    // The couple carries no shear, so every clamp gives the same couple column.
    assert!(
        (ex[0].couple_compliance() - ex[1].couple_compliance())
            .abs()
            .max()
            < 1e-15
    );
}

#[test]
fn load_point_compliance_is_the_field_at_the_outer_fibre() {
    // Exact: (u, v)(b, 0) per unit F1 and per unit F2 at b, from the full field.
    for clamp in CLAMPS {
        for t in [0.01, 0.1, 0.5] {
            for span in [0.5, FRAC_PI_2, 3.0, 5.5] {
                let beam = curved(1.0, 1.0 + t, span, clamp, Outer, Exact);
                let cp = beam.load_point_compliance();
                let b = beam.outer_radius();
                let f1 = beam.displacement(
                    b,
                    0.0,
                    &EndLoad {
                        radial: 1.0,
                        ..Default::default()
                    },
                );
                let f2 = beam.displacement(
                    b,
                    0.0,
                    &EndLoad {
                        tangential: 1.0,
                        ..Default::default()
                    },
                );
                let field = nalgebra::Matrix2::new(f1.x, f2.x, f1.y, f2.y);
                let err = (cp - field).abs().max() / field.abs().max();
                assert!(err < 1e-10, "{clamp:?} t {t} span {span}: {err:e}");
            }
        }
    }
    // Mid and Centre: the load point is taken at r0.
    for arm in [Mid, Centre] {
        for model in [Exact, Thin] {
            let beam = curved(1.0, 1.1, 2.0, Clamp::Radial, arm, model);
            assert_eq!(beam.load_point_compliance(), beam.end_compliance());
        }
    }
}

#[test]
fn load_point_conjugate_compliance_is_symmetric_and_definite_with_the_outer_arm() {
    // Thin: exactly symmetric (Castigliano) and definite for every span. Exact: nearly
    // symmetric; measured worst |C12 − C21|/sqrt|C11 C22| over the 205-span grid with
    // L/h ≥ 4: 1.28 % (t = 0.5), 0.74 % (0.2), 0.47 % (0.1), 0.053 % (0.01), 0.0067 % (1e-4)
    // (bounds ≈ 1.2x). Definite for L/h ≥ 0.5 (measured: indefinite only below L/h ≈ 0.24,
    // far outside the validity of any beam model).
    for (t, bound) in [
        (0.5, 0.0154),
        (0.2, 0.0089),
        (0.1, 0.0057),
        (0.01, 6.5e-4),
        (1e-4, 8.1e-5),
    ] {
        let mut worst: f64 = 0.0;
        for span in span_grid() {
            let thin = curved(1.0, 1.0 + t, span, Clamp::Radial, Outer, Thin);
            let c = thin.conjugate_compliance();
            assert!(
                asymmetry(&c) < 1e-12,
                "thin t {t} span {span}: {:e}",
                asymmetry(&c)
            );
            let s = (c + c.transpose()) * 0.5;
            assert!(
                s[(0, 0)] > 0.0 && s.determinant() > 0.0,
                "thin t {t} span {span}"
            );
            for clamp in CLAMPS {
                let beam = curved(1.0, 1.0 + t, span, clamp, Outer, Exact);
                let c = beam.conjugate_compliance();
                if beam.slenderness() >= 0.5 {
                    let s = (c + c.transpose()) * 0.5;
                    assert!(
                        s[(0, 0)] > 0.0 && s.determinant() > 0.0,
                        "{clamp:?} t {t} span {span}"
                    );
                }
                if clamp == Clamp::Radial && beam.slenderness() >= 4.0 {
                    worst = worst.max(asymmetry(&c));
                }
            }
        }
        assert!(
            worst <= bound,
            "t {t}: worst asymmetry {worst:e} > {bound:e}"
        );
    }
}

/// The load-point compliance against the exact field at (b, 0) over z ∈ [1e-7, 0.9]; the
/// measured worst per span (α = 0.1, 0.3, 1, 3, 6): 4.2e-13, 3.3e-14, 1.4e-15, 3.6e-16,
/// 2.3e-16, dominated by the field's own ε/α⁴ error. Bounds ≈ 10x.
#[test]
fn load_point_compliance_matches_the_field_for_thin_and_thick_bars() {
    use super::common::curved_rh;
    let bounds = [
        (0.1, 5e-12),
        (0.3, 4e-13),
        (1.0, 2e-14),
        (3.0, 4e-15),
        (6.0, 4e-15),
    ];
    for z in [1e-7, 1e-5, 1e-3, 1e-2, 0.1, 0.5, 0.9] {
        for (al, bound) in bounds {
            for clamp in CLAMPS {
                let beam = curved_rh(1.0, 2.0 * z, al, clamp, Outer, Exact);
                let cp = beam.load_point_compliance();
                let b = beam.outer_radius();
                let f1 = beam.displacement(
                    b,
                    0.0,
                    &EndLoad {
                        radial: 1.0,
                        ..Default::default()
                    },
                );
                let f2 = beam.displacement(
                    b,
                    0.0,
                    &EndLoad {
                        tangential: 1.0,
                        ..Default::default()
                    },
                );
                let field = nalgebra::Matrix2::new(f1.x, f2.x, f1.y, f2.y);
                let err = (cp - field).abs().max() / field.abs().max();
                assert!(err < bound, "z {z:e} α {al} {clamp:?}: {err:e}");
            }
        }
    }
}
