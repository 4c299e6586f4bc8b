//! The meshes follow the exact geometry: volumes converge to the analytic ones, every boundary
//! node lies on the exact surface, Jacobians are positive (checked by the mesher).
use std::f64::consts::PI;

use fem::Geometry;

fn objects() -> Vec<(Geometry, f64)> {
    let (rr, r) = (0.06, 0.01);
    let (a, c, t) = (0.13, 0.1, 0.01);
    let (ro, ri, h) = (0.04, 0.03, 0.1);
    let e = [0.06, 0.06, 0.04];
    vec![
        (
            Geometry::Ring { major: rr, tube: r },
            2.0 * PI * PI * rr * r * r,
        ),
        (
            Geometry::Shell { a, c, wall: t },
            2.0 / 3.0 * PI * (a * a * c - (a - t) * (a - t) * (c - t)),
        ),
        (
            Geometry::Cylinder {
                inner: ri,
                outer: ro,
                height: h,
                sector: 2.0 * PI,
            },
            PI * (ro * ro - ri * ri) * h,
        ),
        (
            Geometry::Ellipsoid { semi: e },
            4.0 / 3.0 * PI * e[0] * e[1] * e[2],
        ),
    ]
}

#[test]
fn volumes_match_the_analytic_ones_and_boundary_nodes_lie_on_the_surface() {
    for (g, v) in objects() {
        let s = g.default_sizing();
        let mut errs = Vec::new();
        for level in 0..2 {
            let m = g.mesh(&s, level, None).unwrap();
            let vol = m.volume();
            errs.push((vol - v).abs() / v);
            for &i in &m.boundary_nodes {
                let p = m.nodes[i];
                let sp = g.snap(p).unwrap();
                let d = ((sp.x[0] - p[0]).powi(2)
                    + (sp.x[1] - p[1]).powi(2)
                    + (sp.x[2] - p[2]).powi(2))
                .sqrt();
                assert!(
                    d < 1e-9,
                    "{g:?}: boundary node {p:?} is {d} m off the surface"
                );
            }
            eprintln!(
                "{g:?} level {level}: {} elements, {} nodes, volume error {:.2e}",
                m.elements.len(),
                m.nodes.len(),
                errs[level]
            );
        }
        assert!(errs[1] < 2e-3, "{g:?}: {errs:?}");
    }
}

#[test]
fn graded_meshes_are_valid_for_scene_focus_points() {
    let focus = [
        [0.0, 0.0, 0.14],
        [0.0, 0.0, 0.1],
        [0.04, 0.0, 0.05],
        [0.0, 0.0, 0.08],
    ];
    for ((g, _), f) in objects().into_iter().zip(focus) {
        let m = g.mesh(&g.default_sizing(), 1, Some(f)).unwrap();
        eprintln!("{g:?} graded level 1: {} elements", m.elements.len());
    }
}
