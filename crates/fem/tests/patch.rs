//! Patch test (Zienkiewicz, Taylor & Zhu §9.3): on a distorted block of curved Tet10 elements,
//! a linear displacement field prescribed on the boundary is reproduced at every interior node
//! to round-off (isoparametric elements contain the linear fields), and equilibrium: the
//! support reactions balance the applied load to round-off.
use fem::{Geometry, Load, Material, Model, Sizing};

fn linear(x: [f64; 3]) -> [f64; 3] {
    [
        1e-3 + 2e-3 * x[0] - 1e-3 * x[1] + 0.5e-3 * x[2],
        -2e-3 + 0.7e-3 * x[0] + 1.5e-3 * x[1] - 0.3e-3 * x[2],
        0.5e-3 - 0.4e-3 * x[0] + 0.9e-3 * x[1] + 1.1e-3 * x[2],
    ]
}

#[test]
fn a_linear_field_is_reproduced_exactly_on_a_distorted_curved_mesh() {
    let g = Geometry::Block {
        lo: [0.0; 3],
        hi: [1.0, 0.8, 0.6],
        distortion: 0.08,
    };
    let sizing = Sizing {
        h_max: 0.25,
        h_focus: 0.1,
        rate: 0.5,
        plateau: 0.0,
    };
    let mat = Material {
        youngs_pa: 1e6,
        poisson: 0.3,
    };
    // graded towards an off-centre point: unequal, distorted, curved elements
    let model = Model::from_geometry(g, &sizing, 0, Some([0.3, 0.2, 0.4]), mat, &|x, on| {
        if on { linear(x).map(Some) } else { [None; 3] }
    })
    .unwrap();
    let mesh = model.mesh();
    // the mesh is really curved: some mid-edge node is off its edge's chord midpoint
    let mut max_bow: f64 = 0.0;
    for el in &mesh.elements {
        for (k, &(a, b)) in fem::element::TET10_EDGES.iter().enumerate() {
            let m = mesh.nodes[el[4 + k]];
            let (pa, pb) = (mesh.nodes[el[a]], mesh.nodes[el[b]]);
            let d: f64 = (0..3)
                .map(|c| (m[c] - 0.5 * (pa[c] + pb[c])).powi(2))
                .sum::<f64>()
                .sqrt();
            max_bow = max_bow.max(d);
        }
    }
    assert!(max_bow > 1e-3, "mesh not curved: {max_bow}");
    let interior = mesh.nodes.len() - mesh.boundary_nodes.len();
    assert!(interior > 100, "{interior}");
    let u = model.solve_nodal(&vec![0.0; 3 * mesh.nodes.len()]);
    let mut err: f64 = 0.0;
    for (x, ui) in mesh.nodes.iter().zip(&u) {
        let e = linear(*x);
        for c in 0..3 {
            err = err.max((ui[c] - e[c]).abs());
        }
    }
    eprintln!(
        "patch test: {interior} interior nodes, max |u - u_exact| = {err:e} m (max edge bow {max_bow:.3e} m)"
    );
    assert!(err < 1e-14, "patch test error {err:e}");
}

#[test]
fn support_reactions_balance_the_applied_force() {
    let g = Geometry::Block {
        lo: [0.0; 3],
        hi: [0.1, 0.05, 0.04],
        distortion: 0.0,
    };
    let sizing = Sizing {
        h_max: 0.02,
        h_focus: 0.01,
        rate: 0.5,
        plateau: 0.0,
    };
    let mat = Material {
        youngs_pa: 3e6,
        poisson: 0.47,
    };
    let at = [0.07, 0.03, 0.04];
    let model = Model::from_geometry(g, &sizing, 0, Some(at), mat, &|x, on| {
        if on && x[2] <= 1e-12 {
            [Some(0.0); 3]
        } else {
            [None; 3]
        }
    })
    .unwrap();
    let force = [0.7, -0.4, -2.0];
    let f = model.patch_force(at, force, 0.008).unwrap();
    let total: [f64; 3] = std::array::from_fn(|c| f.iter().skip(c).step_by(3).sum());
    for c in 0..3 {
        assert!((total[c] - force[c]).abs() < 1e-13, "resultant {total:?}");
    }
    let u = model.solve_nodal(&f);
    let r = model.support_reaction(&u, &f);
    let mut worst: f64 = 0.0;
    for c in 0..3 {
        worst = worst.max((r[c] + force[c]).abs());
    }
    eprintln!("equilibrium: applied {force:?} N, support reaction {r:?} N, |sum| = {worst:e} N");
    assert!(worst < 1e-9 * 2.0, "reactions {r:?} vs load {force:?}");
    // the same through Model::solve
    let sol = model
        .solve(&Load::Force {
            at,
            force,
            patch_radius: 0.008,
        })
        .unwrap();
    assert_eq!(sol.reaction_n, force);
    assert!(sol.load_point_u[2] < 0.0);
}
