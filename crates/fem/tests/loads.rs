//! The constrained loads keep their constraints: a flat punch moves every patch node by the
//! depth along -n (tangentially free), a sphere leaves no surface node inside it, and the
//! supports balance the force either applies.
use fem::{Geometry, Load, Material, Model, Sizing};

fn block() -> Model {
    let g = Geometry::Block {
        lo: [0.0, 0.0, 0.0],
        hi: [0.06, 0.05, 0.03],
        distortion: 0.0,
    };
    let sizing = Sizing {
        h_max: 0.012,
        h_focus: 0.003,
        rate: 0.4,
        plateau: 0.004,
    };
    let mat = Material {
        youngs_pa: 3e6,
        poisson: 0.47,
    };
    Model::from_geometry(g, &sizing, 0, Some([0.03, 0.025, 0.03]), mat, &|x, on| {
        if on && x[2] <= 1e-12 {
            [Some(0.0); 3]
        } else {
            [None; 3]
        }
    })
    .unwrap()
}

#[test]
fn a_flat_punch_moves_its_patch_by_the_depth_and_the_supports_balance_it() {
    let model = block();
    let (at, depth, radius) = ([0.03, 0.025, 0.03], 5e-4, 0.004);
    let sol = model
        .solve(&Load::Indent {
            at,
            depth,
            patch_radius: radius,
        })
        .unwrap();
    let mesh = model.mesh();
    let mut patch = 0;
    for &i in &mesh.boundary_nodes {
        let x = mesh.nodes[i];
        let d = ((x[0] - at[0]).powi(2) + (x[1] - at[1]).powi(2) + (x[2] - at[2]).powi(2)).sqrt();
        if x[2] > 0.03 - 1e-12 && d <= radius {
            assert!((sol.u[i][2] + depth).abs() < 1e-12, "{:?}", sol.u[i]);
            patch += 1;
        }
    }
    assert!(patch > 10, "{patch}");
    // the punch pushes into the block; no tangential force (frictionless)
    let f = sol.reaction_n;
    assert!(
        f[2] < 0.0 && f[0].abs() < 1e-9 && f[1].abs() < 1e-9,
        "{f:?}"
    );
    let zero = vec![0.0; 3 * mesh.nodes.len()];
    let r = model.support_reaction(&sol.u, &zero);
    for c in 0..3 {
        assert!(
            (r[c] + f[c]).abs() < 1e-9 * f[2].abs(),
            "support {r:?} vs punch {f:?}"
        );
    }
    eprintln!("punch: {patch} patch nodes, force {f:?} N, support {r:?} N");
}

#[test]
fn a_sphere_leaves_no_node_inside_and_pushes_only() {
    let model = block();
    let (at, radius, depth) = ([0.03, 0.025, 0.03], 0.01, 5e-4);
    let sol = model.solve(&Load::Sphere { at, radius, depth }).unwrap();
    let centre = [at[0], at[1], at[2] + radius - depth];
    let mesh = model.mesh();
    let mut worst: f64 = f64::INFINITY;
    for &i in &mesh.boundary_nodes {
        let y: [f64; 3] = std::array::from_fn(|k| mesh.nodes[i][k] + sol.u[i][k]);
        let g =
            ((y[0] - centre[0]).powi(2) + (y[1] - centre[1]).powi(2) + (y[2] - centre[2]).powi(2))
                .sqrt()
                - radius;
        worst = worst.min(g);
    }
    // the linearised gap is exact to second order in the displacement
    assert!(
        worst > -1e-3 * depth,
        "a node is {worst:e} m inside the sphere"
    );
    let info = sol.contact.clone().unwrap();
    assert!(
        info.active_nodes > 3 && info.active_nodes < info.candidates,
        "{info:?}"
    );
    let f = sol.reaction_n;
    assert!(f[2] < 0.0, "{f:?}");
    let zero = vec![0.0; 3 * mesh.nodes.len()];
    let r = model.support_reaction(&sol.u, &zero);
    for c in 0..3 {
        assert!(
            (r[c] + f[c]).abs() < 1e-9 * f[2].abs(),
            "support {r:?} vs sphere {f:?}"
        );
    }
    // a deeper press needs more force (and the same model answers it from the kept factor)
    let deeper = model
        .solve(&Load::Sphere {
            at,
            radius,
            depth: 2.0 * depth,
        })
        .unwrap();
    let ratio = deeper.reaction_n[2] / f[2];
    eprintln!(
        "sphere: {} active of {} candidates, F {:?} N, worst gap {worst:e} m, F(2d)/F(d) = {ratio:.3} (Hertz 2.83)",
        info.active_nodes, info.candidates, f
    );
    assert!(ratio > 2.0 && ratio < 3.5, "{ratio}");
}
