//! Convergence to closed forms:
//! - Lamé's thick-walled cylinder under internal pressure (Timoshenko & Goodier §28), plane
//!   strain: `u_r = (1+ν) p a² / (E (b²-a²)) ((1-2ν) r + b²/r)`; the observed order of the nodal
//!   error is asserted in a band;
//! - a slender cantilever with an end shear load against Timoshenko beam theory,
//!   `δ = P L³/(3 E I) + P L/(κ G A)`, `κ = 10(1+ν)/(12+11ν)`;
use std::f64::consts::FRAC_PI_2;

use fem::{Geometry, Material, Model, Sizing};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn lame_cylinder_converges_at_the_expected_order() {
    let (a, b, p): (f64, f64, f64) = (1.0, 2.0, 1.0);
    let mat = Material {
        youngs_pa: 1000.0,
        poisson: 0.3,
    };
    let (e, nu) = (mat.youngs_pa, mat.poisson);
    let exact = |r: f64| {
        (1.0 + nu) * p * a * a / (e * (b * b - a * a)) * ((1.0 - 2.0 * nu) * r + b * b / r)
    };
    let g = Geometry::Cylinder {
        inner: a,
        outer: b,
        height: 0.4,
        sector: FRAC_PI_2,
    };
    let sizing = Sizing {
        h_max: 0.5,
        h_focus: 0.5,
        rate: 0.0,
        plateau: 0.0,
    };
    let mut hs = Vec::new();
    let mut errs = Vec::new();
    for level in 0..4 {
        // plane strain: u_z = 0 on both ends; symmetry planes y = 0 (u_y = 0), x = 0 (u_x = 0)
        let model = Model::from_geometry(g, &sizing, level, None, mat, &|x, on| {
            let mut c = [None; 3];
            if on && x[1].abs() < 1e-9 {
                c[1] = Some(0.0);
            }
            if on && x[0].abs() < 1e-9 {
                c[0] = Some(0.0);
            }
            if on && (close(x[2], 0.0) || close(x[2], 0.4)) {
                c[2] = Some(0.0);
            }
            c
        })
        .unwrap();
        let mesh = model.mesh();
        let inner_face = |f: usize| {
            mesh.faces[f].nodes.iter().all(|&n| {
                let q = mesh.nodes[n];
                ((q[0] * q[0] + q[1] * q[1]).sqrt() - a).abs() < 1e-9
            })
        };
        // traction -p n on the hole (n points to the axis there)
        let (f, _) = mesh.integrate_traction(&inner_face, &|_| 1, &|_, n| {
            [-p * n[0], -p * n[1], -p * n[2]]
        });
        let u = model.solve_nodal(&f);
        let mut err: f64 = 0.0;
        for (x, ui) in mesh.nodes.iter().zip(&u) {
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            let ur = (ui[0] * x[0] + ui[1] * x[1]) / r;
            let ut = (-ui[0] * x[1] + ui[1] * x[0]) / r;
            err = err
                .max((ur - exact(r)).abs())
                .max(ut.abs())
                .max(ui[2].abs());
        }
        let rel = err / exact(a);
        let h = (mesh.elements.len() as f64).powf(-1.0 / 3.0);
        eprintln!(
            "Lamé level {level}: {} dofs, max nodal error / u_r(a) = {rel:.3e}",
            model.stats().dofs
        );
        hs.push(h);
        errs.push(rel);
    }
    let k = errs.len();
    let order = (errs[k - 2] / errs[k - 1]).ln() / (hs[k - 2] / hs[k - 1]).ln();
    eprintln!("Lamé observed order {order:.2}");
    assert!(errs[k - 1] < 1e-3, "{errs:?}");
    assert!(
        (2.0..=5.0).contains(&order),
        "order {order}, errors {errs:?}"
    );
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "not converging: {errs:?}");
    }
}

#[test]
fn cantilever_tip_deflection_matches_timoshenko_beam_theory() {
    let (l, w, h, p): (f64, f64, f64, f64) = (1.0, 0.1, 0.1, 1e-3);
    let mat = Material {
        youngs_pa: 1e3,
        poisson: 0.3,
    };
    let (e, nu) = (mat.youngs_pa, mat.poisson);
    let g_mod = e / (2.0 * (1.0 + nu));
    let inertia = w * h * h * h / 12.0;
    let kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let timoshenko = p * l * l * l / (3.0 * e * inertia) + p * l / (kappa * g_mod * w * h);
    let g = Geometry::Block {
        lo: [0.0; 3],
        hi: [l, w, h],
        distortion: 0.0,
    };
    let sizing = Sizing {
        h_max: 0.05,
        h_focus: 0.05,
        rate: 0.0,
        plateau: 0.0,
    };
    let mut tips = Vec::new();
    let mut hs = Vec::new();
    for level in 0..3 {
        let model = Model::from_geometry(g, &sizing, level, None, mat, &|x, on| {
            if on && x[0].abs() < 1e-12 {
                [Some(0.0); 3]
            } else {
                [None; 3]
            }
        })
        .unwrap();
        let mesh = model.mesh();
        let end = |f: usize| {
            mesh.faces[f]
                .nodes
                .iter()
                .all(|&n| close(mesh.nodes[n][0], l))
        };
        let t = -p / (w * h);
        let (f, total) = mesh.integrate_traction(&end, &|_| 1, &|_, _| [0.0, 0.0, t]);
        assert!((total[2] + p).abs() < 1e-15);
        let u = model.solve_nodal(&f);
        // mean deflection of the end face nodes
        let ends: Vec<usize> = mesh
            .boundary_nodes
            .iter()
            .copied()
            .filter(|&i| close(mesh.nodes[i][0], l))
            .collect();
        let tip = ends.iter().map(|&i| -u[i][2]).sum::<f64>() / ends.len() as f64;
        let r = model.support_reaction(&u, &f);
        assert!((r[2] - p).abs() < 1e-12 * p.max(1.0), "equilibrium {r:?}");
        eprintln!(
            "cantilever level {level}: {} dofs, tip {tip:.6e} m, Timoshenko {timoshenko:.6e} m, ratio {:.4}",
            model.stats().dofs,
            tip / timoshenko
        );
        tips.push(tip);
        hs.push((mesh.elements.len() as f64).powf(-1.0 / 3.0));
    }
    let last = *tips.last().unwrap();
    assert!(
        (last / timoshenko - 1.0).abs() < 0.03,
        "{tips:?} vs {timoshenko}"
    );
    // the deflection grows towards the converged value (a displacement method is too stiff)
    assert!(tips.windows(2).all(|t| t[1] > t[0]), "{tips:?}");
    let order =
        fem::observed_order([hs[0], hs[1], hs[2]], [tips[0], tips[1], tips[2]]).expect("monotone");
    eprintln!("cantilever observed order {order:.2}");
    assert!((1.5..=6.0).contains(&order), "order {order}");
}
