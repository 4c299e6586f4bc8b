//! The exact field: equilibrium, traction-free faces, kinematics = Hooke, clamp conditions, end
//! resultants, field-tip consistency, linearity (docs/model.md §4.1-4.2). Derivatives are
//! central finite differences with steps chosen so truncation and rounding are both < 1e-7 of
//! the scale used.

use super::common::{ARMS, CLAMPS, curved, rel};
use crate::common::simpson;
use deform_core::beam::{Clamp, CurvedBeam, CurvedModel, EndLoad, TangentialArm};
use std::f64::consts::{FRAC_PI_2, PI};

const LOADS: [EndLoad; 4] = [
    EndLoad {
        radial: 1.0,
        tangential: 0.0,
        couple: 0.0,
    },
    EndLoad {
        radial: 0.0,
        tangential: 1.0,
        couple: 0.0,
    },
    EndLoad {
        radial: 0.0,
        tangential: 0.0,
        couple: 0.05,
    },
    EndLoad {
        radial: 0.7,
        tangential: -0.4,
        couple: 0.01,
    },
];

/// A few bars: moderate, thick, thin; short, quarter, long spans.
fn bars() -> Vec<CurvedBeam> {
    let mut out = Vec::new();
    for &(a, b) in &[(0.05, 0.06), (0.05, 0.075), (0.1, 0.101)] {
        for &span in &[0.6, FRAC_PI_2, 4.0] {
            for &clamp in &CLAMPS {
                for &arm in &ARMS {
                    out.push(curved(a, b, span, clamp, arm, CurvedModel::Exact));
                }
            }
        }
    }
    out
}

fn radii(beam: &CurvedBeam) -> [f64; 3] {
    let (a, h) = (beam.inner_radius(), beam.width());
    [a + 0.13 * h, a + 0.5 * h, a + 0.91 * h]
}

fn angles(beam: &CurvedBeam) -> [f64; 3] {
    let al = beam.span();
    [0.1 * al, 0.5 * al, 0.93 * al]
}

fn stress_scale(beam: &CurvedBeam, load: &EndLoad) -> f64 {
    let mut s: f64 = 0.0;
    for r in radii(beam) {
        for t in angles(beam) {
            let st = beam.stress(r, t, load);
            s = s
                .max(st.sigma_r.abs())
                .max(st.sigma_theta.abs())
                .max(st.tau.abs());
        }
    }
    s
}

#[test]
fn stresses_satisfy_both_equilibrium_equations() {
    for beam in bars() {
        for load in &LOADS {
            let scale = stress_scale(&beam, load) / beam.width();
            let dr = 1e-4 * beam.width();
            let dt = 1e-4;
            for r in radii(&beam) {
                for t in angles(&beam) {
                    let s = beam.stress(r, t, load);
                    let sp = beam.stress(r + dr, t, load);
                    let sm = beam.stress(r - dr, t, load);
                    let tp = beam.stress(r, t + dt, load);
                    let tm = beam.stress(r, t - dt, load);
                    let dsr_dr = (sp.sigma_r - sm.sigma_r) / (2.0 * dr);
                    let dtau_dr = (sp.tau - sm.tau) / (2.0 * dr);
                    let dtau_dt = (tp.tau - tm.tau) / (2.0 * dt);
                    let dst_dt = (tp.sigma_theta - tm.sigma_theta) / (2.0 * dt);
                    let radial = dsr_dr + dtau_dt / r + (s.sigma_r - s.sigma_theta) / r;
                    let hoop = dst_dt / r + dtau_dr + 2.0 * s.tau / r;
                    assert!(
                        radial.abs() < 1e-6 * scale,
                        "radial eq {radial:e} vs {scale:e}"
                    );
                    assert!(hoop.abs() < 1e-6 * scale, "hoop eq {hoop:e} vs {scale:e}");
                }
            }
        }
    }
}

#[test]
fn inner_and_outer_faces_are_traction_free() {
    for beam in bars() {
        for load in &LOADS {
            let scale = stress_scale(&beam, load);
            for r in [beam.inner_radius(), beam.outer_radius()] {
                for t in angles(&beam) {
                    let s = beam.stress(r, t, load);
                    assert!(s.sigma_r.abs() < 1e-10 * scale, "σ_r = {:e}", s.sigma_r);
                    assert!(s.tau.abs() < 1e-10 * scale, "τ = {:e}", s.tau);
                }
            }
        }
    }
}

#[test]
fn strains_of_the_displacement_field_equal_hookes_strains() {
    for beam in bars() {
        for load in &LOADS {
            // dθ = 1e-5: the field carries rigid motions of order F/(nE) that cancel in γ,
            // so the θ-difference must be fine enough for its truncation error (~dθ²).
            let dr = 1e-4 * beam.width();
            let dt = 1e-5;
            let mut scale: f64 = 0.0;
            for r in radii(&beam) {
                for t in angles(&beam) {
                    let e = beam.strain(r, t, load);
                    scale = scale
                        .max(e.eps_r.abs())
                        .max(e.eps_theta.abs())
                        .max(e.gamma.abs());
                }
            }
            for r in radii(&beam) {
                for t in angles(&beam) {
                    let d = beam.displacement(r, t, load);
                    let rp = beam.displacement(r + dr, t, load);
                    let rm = beam.displacement(r - dr, t, load);
                    let tp = beam.displacement(r, t + dt, load);
                    let tm = beam.displacement(r, t - dt, load);
                    let eps_r = (rp.x - rm.x) / (2.0 * dr);
                    let eps_t = (d.x + (tp.y - tm.y) / (2.0 * dt)) / r;
                    let gamma =
                        (tp.x - tm.x) / (2.0 * dt) / r + (rp.y - rm.y) / (2.0 * dr) - d.y / r;
                    let e = beam.strain(r, t, load);
                    for (k, (fd, hooke)) in
                        [(eps_r, e.eps_r), (eps_t, e.eps_theta), (gamma, e.gamma)]
                            .iter()
                            .enumerate()
                    {
                        assert!(
                            (fd - hooke).abs() < 1e-6 * scale,
                            "strain {k}: fd {fd:e} hooke {hooke:e} scale {scale:e}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn each_clamp_condition_holds_at_the_clamp_point() {
    for beam in bars() {
        let (r0, al) = (beam.mid_radius(), beam.span());
        let dr = 1e-4 * beam.width();
        let dt = 1e-4;
        for load in &LOADS {
            let tip = beam.displacement(r0, 0.0, load);
            let scale = tip.abs().max();
            let d = beam.displacement(r0, al, load);
            assert!(
                d.x.abs() < 1e-10 * scale && d.y.abs() < 1e-10 * scale,
                "u, v = {d:?} vs {scale:e}"
            );
            let dv_dr = (beam.displacement(r0 + dr, al, load).y
                - beam.displacement(r0 - dr, al, load).y)
                / (2.0 * dr);
            let du_dt = (beam.displacement(r0, al + dt, load).x
                - beam.displacement(r0, al - dt, load).x)
                / (2.0 * dt);
            let rotation = match beam.parameters().clamp {
                Clamp::Radial => dv_dr,
                Clamp::Axial => du_dt / r0,
                Clamp::Mean => 0.5 * (dv_dr + d.y / r0 - du_dt / r0),
            };
            // Rotations scale like tip displacement over the arc length or the width.
            let rot_scale = scale / beam.width().min(beam.arc_length());
            assert!(
                rotation.abs() < 1e-7 * rot_scale,
                "{:?}: {rotation:e} vs {rot_scale:e}",
                beam.parameters().clamp
            );
        }
    }
}

#[test]
fn end_face_tractions_integrate_to_the_applied_loads() {
    for beam in bars() {
        let (a, b) = (beam.inner_radius(), beam.outer_radius());
        let rho = beam.arm_radius();
        let tz = beam.thickness();
        for load in &LOADS {
            // Face θ = 0, outward normal −e_θ: traction −(τ e_r + σ_θ e_θ), e_r = x̂, e_θ = ŷ.
            let fx = -tz * simpson(|r| beam.stress(r, 0.0, load).tau, a, b, 400);
            let fy = -tz * simpson(|r| beam.stress(r, 0.0, load).sigma_theta, a, b, 400);
            let mo = -tz * simpson(|r| r * beam.stress(r, 0.0, load).sigma_theta, a, b, 400);
            let scale = 1.0 + (load.couple / b).abs();
            assert!(
                (fx + load.radial).abs() < 1e-9 * scale,
                "Fx {fx} for {load:?}"
            );
            assert!(
                (fy + load.tangential).abs() < 1e-9 * scale,
                "Fy {fy} for {load:?}"
            );
            // Moment about O of a force −F2 ŷ at (ρ, 0) is −ρ F2, plus the couple.
            let expected = load.couple - rho * load.tangential;
            assert!(
                (mo - expected).abs() < 1e-9 * scale * b,
                "M_O {mo} vs {expected} for {load:?}"
            );
        }
    }
}

#[test]
fn field_at_the_tip_equals_the_cancellation_free_tip() {
    for beam in bars() {
        for load in &LOADS {
            let field = beam.displacement(beam.mid_radius(), 0.0, load);
            let tip = beam.tip_displacement(load);
            let err = (field - tip).abs().max() / tip.abs().max();
            assert!(err < 1e-10, "{err:e}: field {field:?} tip {tip:?}");
        }
    }
}

#[test]
fn loads_superpose_linearly_in_tip_field_and_stress() {
    for beam in bars() {
        let [l1, l2, l3, _] = LOADS;
        let (a1, a2, a3) = (2.5, -1.5, 0.75);
        let sum = EndLoad {
            radial: a1 * l1.radial + a2 * l2.radial + a3 * l3.radial,
            tangential: a1 * l1.tangential + a2 * l2.tangential + a3 * l3.tangential,
            couple: a1 * l1.couple + a2 * l2.couple + a3 * l3.couple,
        };
        let tip = beam.tip_displacement(&sum);
        let parts = beam.tip_displacement(&l1) * a1
            + beam.tip_displacement(&l2) * a2
            + beam.tip_displacement(&l3) * a3;
        let scale = (beam.tip_displacement(&l1) * a1).abs().max()
            + (beam.tip_displacement(&l2) * a2).abs().max()
            + (beam.tip_displacement(&l3) * a3).abs().max();
        assert!((tip - parts).abs().max() < 1e-13 * scale);
        let (r, t) = (beam.mid_radius() + 0.2 * beam.width(), 0.3 * beam.span());
        let f = beam.displacement(r, t, &sum);
        let fp = beam.displacement(r, t, &l1) * a1
            + beam.displacement(r, t, &l2) * a2
            + beam.displacement(r, t, &l3) * a3;
        assert!((f - fp).abs().max() < 1e-11 * scale);
        let s = beam.stress(r, t, &sum).sigma_theta;
        let sp = a1 * beam.stress(r, t, &l1).sigma_theta
            + a2 * beam.stress(r, t, &l2).sigma_theta
            + a3 * beam.stress(r, t, &l3).sigma_theta;
        assert!((s - sp).abs() < 1e-12 * (s.abs() + sp.abs() + 1.0));
    }
}

#[test]
fn quarter_ring_radial_load_matches_the_classical_result_for_every_clamp() {
    // docs/model.md §4.2: at α = π/2, u = −π F1 (a²+b²)/(E N), independent of μ and clamp.
    let (a, b): (f64, f64) = (0.05, 0.06);
    let n = a * a - b * b + (a * a + b * b) * (b / a).ln();
    let classical = -PI * (a * a + b * b) / (3e6 * n);
    for clamp in CLAMPS {
        let beam = curved(
            a,
            b,
            FRAC_PI_2,
            clamp,
            TangentialArm::Outer,
            CurvedModel::Exact,
        );
        let u = beam
            .tip_displacement(&EndLoad {
                radial: 1.0,
                ..Default::default()
            })
            .x;
        assert!(rel(u, classical) < 1e-12, "{clamp:?}: {u} vs {classical}");
        let field = beam
            .displacement(
                beam.mid_radius(),
                0.0,
                &EndLoad {
                    radial: 1.0,
                    ..Default::default()
                },
            )
            .x;
        assert!(
            rel(field, classical) < 1e-12,
            "{clamp:?}: field {field} vs {classical}"
        );
    }
}

/// The textbook-form field loses ≈ ε/α⁴ relative at the tip through its rigid-motion terms
/// (documented in `deform_core::beam`). Measured worst over z ∈ {1e-6, 1e-4, 1e-2, 0.1, 0.5},
/// every clamp and arm, unit F1, F2, M: α = 1e-3: 3.6e-4; 1e-2: 3.5e-8; 0.1: 7.1e-12;
/// 1: 2.4e-15; 3 and 6: 3.7e-16. The bounds below are about 10x those.
#[test]
fn field_at_the_tip_accuracy_follows_the_documented_span_law() {
    use super::common::curved_rh;
    let bounds = [
        (1e-3, 4e-3),
        (1e-2, 4e-7),
        (0.1, 1e-10),
        (1.0, 3e-14),
        (3.0, 4e-15),
        (6.0, 4e-15),
    ];
    for &z in &[1e-6, 1e-4, 1e-2, 0.1, 0.5] {
        for &(al, bound) in &bounds {
            let mut worst: f64 = 0.0;
            for clamp in CLAMPS {
                for arm in ARMS {
                    let b = curved_rh(1.0, 2.0 * z, al, clamp, arm, CurvedModel::Exact);
                    for load in &LOADS[..3] {
                        let f = b.displacement(1.0, 0.0, load);
                        let t = b.tip_displacement(load);
                        worst = worst.max((f - t).abs().max() / t.abs().max());
                    }
                }
            }
            assert!(worst < bound, "z {z:e} α {al:e}: {worst:e} ≥ {bound:e}");
        }
    }
}
