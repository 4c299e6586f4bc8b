//! Hertz (Johnson, *Contact Mechanics* §4.2): a rigid sphere pressed into a large block,
//! `F = (4/3) E* R^½ δ^{3/2}`, `a = (R δ)^½`, `E* = E/(1-ν²)`.
use fem::{Geometry, Load, Material, Model, Sizing};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn hertz_sphere_on_a_large_block() {
    // a/R = 0.01: Hertz's half-space theory neglects terms of order a/R (the tangential surface
    // displacement seen by the tilted sphere normal), the contact solver does not
    let (rad, depth): (f64, f64) = (1.0, 1e-4);
    let a = (rad * depth).sqrt();
    let side = 60.0 * a;
    let mat = Material {
        youngs_pa: 1e3,
        poisson: 0.3,
    };
    let e_star = mat.youngs_pa / (1.0 - mat.poisson * mat.poisson);
    let f_hertz = 4.0 / 3.0 * e_star * rad.sqrt() * depth.powf(1.5);
    // quarter model: symmetry planes x = 0 and y = 0, block bottom clamped
    let g = Geometry::Block {
        lo: [0.0, 0.0, -side],
        hi: [side, side, 0.0],
        distortion: 0.0,
    };
    // cells of 0.75 a (level 0), 0.5 a (level 1) over the contact zone, growing beyond it
    let sizing = Sizing {
        h_max: side / 3.0,
        h_focus: 0.75 * a,
        rate: 0.4,
        plateau: 1.2 * a,
    };
    let at = [1e-12, 1e-12, 0.0];
    let mut ratios = Vec::new();
    for level in 0..2 {
        let model = Model::from_geometry(g, &sizing, level, Some([0.0; 3]), mat, &|x, on| {
            let mut c = [None; 3];
            if on && x[0].abs() < 1e-12 {
                c[0] = Some(0.0);
            }
            if on && x[1].abs() < 1e-12 {
                c[1] = Some(0.0);
            }
            if on && close(x[2], -side) {
                c = [Some(0.0); 3];
            }
            c
        })
        .unwrap();
        let sol = model
            .solve(&Load::Sphere {
                at,
                radius: rad,
                depth,
            })
            .unwrap();
        let f = -4.0 * sol.reaction_n[2];
        let info = sol.contact.clone().unwrap();
        // equilibrium: the support (bottom and symmetry planes) balances the contact force
        let zero = vec![0.0; 3 * model.mesh().nodes.len()];
        let r = model.support_reaction(&sol.u, &zero);
        let ku = model.internal_forces(&sol.u);
        let applied_z: f64 = (0..model.mesh().nodes.len())
            .filter(|&i| model.dof(i, 2).is_some())
            .map(|i| ku[3 * i + 2])
            .sum();
        assert!(
            (applied_z - sol.reaction_n[2]).abs() < 1e-9 * f,
            "{applied_z} vs {:?}",
            sol.reaction_n
        );
        assert!(
            (r[2] + sol.reaction_n[2]).abs() < 1e-9 * f,
            "support {r:?} vs contact {:?}",
            sol.reaction_n
        );
        eprintln!(
            "Hertz level {level}: {} dofs, F = {f:.5e} N (Hertz {f_hertz:.5e}, ratio {:.4}), a = {:.4e} m (Hertz {a:.4e}), {} active of {} candidates, {} steps, solve {:.2} s",
            model.stats().dofs,
            f / f_hertz,
            info.radius_m,
            info.active_nodes,
            info.candidates,
            info.iterations,
            sol.solve_s
        );
        ratios.push(f / f_hertz);
    }
    let last = *ratios.last().unwrap();
    assert!((last - 1.0).abs() < 0.03, "F / F_Hertz = {ratios:?}");
    assert!(
        (ratios[1] - 1.0).abs() < (ratios[0] - 1.0).abs(),
        "not converging: {ratios:?}"
    );
}
