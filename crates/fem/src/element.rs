//! The quadratic tetrahedron (Tet10) and its quadratic triangle faces (Tri6): shape functions,
//! derivatives, quadrature rules, the element stiffness of isotropic linear elasticity.
//!
//! Node numbering (Hughes, *The Finite Element Method*, §3.II; the common Tet10 order): vertices
//! 0..3 at barycentric `L = (1-ξ-η-ζ, ξ, η, ζ)`, then the mid-edge nodes
//! `4:(0,1) 5:(1,2) 6:(0,2) 7:(0,3) 8:(1,3) 9:(2,3)`.
//! `N_v = L_v (2 L_v - 1)`, `N_ab = 4 L_a L_b`. Faces (Tri6) list vertices `a b c` then mid
//! nodes `ab bc ca`, with `(x_b - x_a) × (x_c - x_a)` pointing out of the element.

/// Tet10 edges as (vertex, vertex) for local mid nodes 4..9.
pub const TET10_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)];

/// The four faces of a Tet10 as local Tri6 node lists, each oriented outward for a positively
/// oriented tetrahedron (face `k` is opposite vertex `k`).
pub const TET10_FACES: [[usize; 6]; 4] = [
    [1, 2, 3, 5, 9, 8],
    [0, 3, 2, 7, 9, 6],
    [0, 1, 3, 4, 8, 7],
    [0, 2, 1, 6, 5, 4],
];

/// Tet10 shape functions at reference point `p = (ξ, η, ζ)`.
pub fn tet10_shape(p: [f64; 3]) -> [f64; 10] {
    let l = [1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]];
    let mut n = [0.0; 10];
    for v in 0..4 {
        n[v] = l[v] * (2.0 * l[v] - 1.0);
    }
    for (k, &(a, b)) in TET10_EDGES.iter().enumerate() {
        n[4 + k] = 4.0 * l[a] * l[b];
    }
    n
}

/// Tet10 shape-function derivatives with respect to `(ξ, η, ζ)` at `p`.
pub fn tet10_grad_ref(p: [f64; 3]) -> [[f64; 3]; 10] {
    let l = [1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]];
    let dl: [[f64; 3]; 4] = [
        [-1.0, -1.0, -1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let mut g = [[0.0; 3]; 10];
    for v in 0..4 {
        for c in 0..3 {
            g[v][c] = (4.0 * l[v] - 1.0) * dl[v][c];
        }
    }
    for (k, &(a, b)) in TET10_EDGES.iter().enumerate() {
        for c in 0..3 {
            g[4 + k][c] = 4.0 * (l[a] * dl[b][c] + l[b] * dl[a][c]);
        }
    }
    g
}

/// Reference coordinates of the ten Tet10 nodes.
pub const TET10_REF_NODES: [[f64; 3]; 10] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.5, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.0, 0.5, 0.0],
    [0.0, 0.0, 0.5],
    [0.5, 0.0, 0.5],
    [0.0, 0.5, 0.5],
];

/// A quadrature point in a reference simplex: coordinates and weight (weights sum to the
/// reference measure: 1/6 for the tetrahedron, 1/2 for the triangle).
#[derive(Debug, Clone, Copy)]
pub struct QuadPoint<const D: usize> {
    /// Reference coordinates.
    pub p: [f64; D],
    /// Weight.
    pub w: f64,
}

/// The 4-point, degree-2 tetrahedron rule (Hughes Table 3.I.2; exact for the stiffness of a
/// straight-sided Tet10).
pub fn tet_rule_4() -> [QuadPoint<3>; 4] {
    let a = 0.585_410_196_624_968_5;
    let b = 0.138_196_601_125_010_5;
    let w = 1.0 / 24.0;
    [
        QuadPoint { p: [b, b, b], w },
        QuadPoint { p: [a, b, b], w },
        QuadPoint { p: [b, a, b], w },
        QuadPoint { p: [b, b, a], w },
    ]
}

/// The 11-point, degree-4 tetrahedron rule (Keast 1986, rule 5). Used for the curved elements'
/// stiffness, whose integrand is not polynomial of degree 2.
pub fn tet_rule_11() -> [QuadPoint<3>; 11] {
    let w0 = -0.013_155_555_555_555_556; // -74/5625
    let w1 = 0.007_622_222_222_222_222; // 343/45000
    let w2 = 0.024_888_888_888_888_89; // 56/2250
    let a = 0.071_428_571_428_571_43; // 1/14
    let b = 0.785_714_285_714_285_7; // 11/14
    let c = 0.399_403_576_166_799_2;
    let d = 0.100_596_423_833_200_8;
    let mut r = [QuadPoint {
        p: [0.25; 3],
        w: w0,
    }; 11];
    let bary = |l: [f64; 4]| [l[1], l[2], l[3]];
    let ones = [[b, a, a, a], [a, b, a, a], [a, a, b, a], [a, a, a, b]];
    for (k, l) in ones.iter().enumerate() {
        r[1 + k] = QuadPoint { p: bary(*l), w: w1 };
    }
    let twos = [
        [c, c, d, d],
        [c, d, c, d],
        [c, d, d, c],
        [d, c, c, d],
        [d, c, d, c],
        [d, d, c, c],
    ];
    for (k, l) in twos.iter().enumerate() {
        r[5 + k] = QuadPoint { p: bary(*l), w: w2 };
    }
    r
}

/// The 15-point, degree-5 tetrahedron rule with positive weights (Keast 1986). Used for the
/// stiffness: on a curved Tet10 the constant-stress integrand `cof(J) ∇_ξ N` is a cubic, so a
/// rule of degree >= 3 keeps the patch test exact on curved elements.
pub fn tet_rule_15() -> [QuadPoint<3>; 15] {
    let w0 = 0.030_283_678_097_089_186;
    let w1 = 0.006_026_785_714_285_716;
    let w2 = 0.011_645_249_086_028_974;
    let w3 = 0.010_949_141_561_386_453;
    let bary = |l: [f64; 4]| [l[1], l[2], l[3]];
    let mut r = [QuadPoint {
        p: [0.25; 3],
        w: w0,
    }; 15];
    let (t, z) = (1.0 / 3.0, 0.0);
    let (b8, a8) = (8.0 / 11.0, 1.0 / 11.0);
    let (c, d) = (0.066_550_153_573_664_28, 0.433_449_846_426_335_7);
    let g1 = [[z, t, t, t], [t, z, t, t], [t, t, z, t], [t, t, t, z]];
    let g2 = [
        [b8, a8, a8, a8],
        [a8, b8, a8, a8],
        [a8, a8, b8, a8],
        [a8, a8, a8, b8],
    ];
    let g3 = [
        [c, c, d, d],
        [c, d, c, d],
        [c, d, d, c],
        [d, c, c, d],
        [d, c, d, c],
        [d, d, c, c],
    ];
    for k in 0..4 {
        r[1 + k] = QuadPoint {
            p: bary(g1[k]),
            w: w1,
        };
        r[5 + k] = QuadPoint {
            p: bary(g2[k]),
            w: w2,
        };
    }
    for k in 0..6 {
        r[9 + k] = QuadPoint {
            p: bary(g3[k]),
            w: w3,
        };
    }
    r
}

/// Tri6 shape functions at `(s, t)`.
pub fn tri6_shape(p: [f64; 2]) -> [f64; 6] {
    let l = [1.0 - p[0] - p[1], p[0], p[1]];
    [
        l[0] * (2.0 * l[0] - 1.0),
        l[1] * (2.0 * l[1] - 1.0),
        l[2] * (2.0 * l[2] - 1.0),
        4.0 * l[0] * l[1],
        4.0 * l[1] * l[2],
        4.0 * l[2] * l[0],
    ]
}

/// Tri6 derivatives with respect to `(s, t)`.
pub fn tri6_grad_ref(p: [f64; 2]) -> [[f64; 2]; 6] {
    let l = [1.0 - p[0] - p[1], p[0], p[1]];
    let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
    let mut g = [[0.0; 2]; 6];
    for v in 0..3 {
        for c in 0..2 {
            g[v][c] = (4.0 * l[v] - 1.0) * dl[v][c];
        }
    }
    for (k, &(a, b)) in [(0usize, 1usize), (1, 2), (2, 0)].iter().enumerate() {
        for c in 0..2 {
            g[3 + k][c] = 4.0 * (l[a] * dl[b][c] + l[b] * dl[a][c]);
        }
    }
    g
}

/// The 6-point, degree-4 triangle rule (Dunavant 1985).
pub fn tri_rule_6() -> [QuadPoint<2>; 6] {
    let (a1, w1) = (0.445_948_490_915_965, 0.223_381_589_678_011 * 0.5);
    let (a2, w2) = (0.091_576_213_509_771, 0.109_951_743_655_322 * 0.5);
    let b1 = 1.0 - 2.0 * a1;
    let b2 = 1.0 - 2.0 * a2;
    [
        QuadPoint { p: [a1, a1], w: w1 },
        QuadPoint { p: [b1, a1], w: w1 },
        QuadPoint { p: [a1, b1], w: w1 },
        QuadPoint { p: [a2, a2], w: w2 },
        QuadPoint { p: [b2, a2], w: w2 },
        QuadPoint { p: [a2, b2], w: w2 },
    ]
}

/// 3x3 determinant.
pub fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// 3x3 inverse (caller guarantees a non-zero determinant `det`).
pub fn inv3(m: &[[f64; 3]; 3], det: f64) -> [[f64; 3]; 3] {
    let id = 1.0 / det;
    [
        [
            (m[1][1] * m[2][2] - m[1][2] * m[2][1]) * id,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id,
        ],
        [
            (m[1][2] * m[2][0] - m[1][0] * m[2][2]) * id,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id,
        ],
        [
            (m[1][0] * m[2][1] - m[1][1] * m[2][0]) * id,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id,
        ],
    ]
}

/// Jacobian `J[r][c] = ∂x_r/∂ξ_c` of a Tet10 with node coordinates `x` at reference point `p`,
/// with the reference gradients.
pub fn tet10_jacobian(x: &[[f64; 3]; 10], p: [f64; 3]) -> ([[f64; 3]; 3], [[f64; 3]; 10]) {
    let g = tet10_grad_ref(p);
    let mut j = [[0.0; 3]; 3];
    for (xi, gi) in x.iter().zip(&g) {
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] += xi[r] * gi[c];
            }
        }
    }
    (j, g)
}

/// Physical gradients `∂N_i/∂x` and `det J` at `p`, or `None` if `det J <= 0`.
pub fn tet10_grad_phys(x: &[[f64; 3]; 10], p: [f64; 3]) -> Option<([[f64; 3]; 10], f64)> {
    let (j, g) = tet10_jacobian(x, p);
    let det = det3(&j);
    if !(det > 0.0) {
        return None;
    }
    let ji = inv3(&j, det);
    // ∇N = J^{-T} ∇_ξ N : (∂N/∂x_r) = Σ_c ji[c][r] ∂N/∂ξ_c
    let mut out = [[0.0; 3]; 10];
    for (o, gi) in out.iter_mut().zip(&g) {
        for r in 0..3 {
            o[r] = ji[0][r] * gi[0] + ji[1][r] * gi[1] + ji[2][r] * gi[2];
        }
    }
    Some((out, det))
}

/// Element stiffness (30x30, row-major, dof `3 a + i`) of an isotropic linear-elastic Tet10:
/// `K_{ai,bj} = ∫ λ N_a,i N_b,j + μ N_a,j N_b,i + μ δ_ij N_a,k N_b,k dV`.
/// Returns `Err(det)` with the offending Jacobian determinant if one is not positive.
pub fn tet10_stiffness(
    x: &[[f64; 3]; 10],
    lambda: f64,
    mu: f64,
    rule: &[QuadPoint<3>],
) -> Result<[[f64; 30]; 30], f64> {
    let mut k = [[0.0; 30]; 30];
    for q in rule {
        let Some((g, det)) = tet10_grad_phys(x, q.p) else {
            let (j, _) = tet10_jacobian(x, q.p);
            return Err(det3(&j));
        };
        let w = q.w * det;
        for a in 0..10 {
            for b in 0..10 {
                let ga = g[a];
                let gb = g[b];
                let dot = ga[0] * gb[0] + ga[1] * gb[1] + ga[2] * gb[2];
                for i in 0..3 {
                    for j in 0..3 {
                        let mut v = lambda * ga[i] * gb[j] + mu * ga[j] * gb[i];
                        if i == j {
                            v += mu * dot;
                        }
                        k[3 * a + i][3 * b + j] += w * v;
                    }
                }
            }
        }
    }
    Ok(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_interpolate() {
        for (i, p) in TET10_REF_NODES.iter().enumerate() {
            let n = tet10_shape(*p);
            for (j, v) in n.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-14);
            }
        }
        let g = tet10_grad_ref([0.2, 0.3, 0.1]);
        for c in 0..3 {
            let s: f64 = g.iter().map(|gi| gi[c]).sum();
            assert!(s.abs() < 1e-13);
        }
        let n6 = tri6_shape([0.3, 0.2]);
        assert!((n6.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn quadrature_rules_integrate_polynomials() {
        // ∫_T ξ^2 dV = 2!/5! = 1/60 ; ∫ ξ η ζ = 1/720 ; ∫_T ξ^2 η^2 = 2!2!/7! = 4/5040
        let r4 = tet_rule_4();
        let r11 = tet_rule_11();
        let s4: f64 = r4.iter().map(|q| q.w * q.p[0] * q.p[0]).sum();
        assert!((s4 - 1.0 / 60.0).abs() < 1e-14);
        let s11: f64 = r11.iter().map(|q| q.w * (q.p[0] * q.p[1]).powi(2)).sum();
        assert!((s11 - 4.0 / 5040.0).abs() < 1e-14, "{s11}");
        let r15 = tet_rule_15();
        // degree 5: ∫ ξ^5 = 5!/8!, ∫ ξ^3 η^2 = 3!2!/8!, ∫ ξ^2 η^2 ζ = 2!2!/8!, ∫ ξ η ζ (1-ξ-η-ζ)^2 = 2/8!
        let m = |f: &dyn Fn([f64; 3]) -> f64| -> f64 { r15.iter().map(|q| q.w * f(q.p)).sum() };
        let f8 = 40320.0;
        assert!((m(&|p| p[0].powi(5)) - 120.0 / f8).abs() < 1e-15);
        assert!((m(&|p| p[0].powi(3) * p[1].powi(2)) - 12.0 / f8).abs() < 1e-15);
        assert!((m(&|p| p[0].powi(2) * p[1].powi(2) * p[2]) - 4.0 / f8).abs() < 1e-15);
        assert!(
            (m(&|p| p[0] * p[1] * p[2] * (1.0 - p[0] - p[1] - p[2]).powi(2)) - 2.0 / f8).abs()
                < 1e-15
        );
        let v11: f64 = r11.iter().map(|q| q.w).sum();
        assert!((v11 - 1.0 / 6.0).abs() < 1e-14);
        let t = tri_rule_6();
        // ∫_tri s^2 t^2 = 2!2!/6! = 4/720
        let st: f64 = t.iter().map(|q| q.w * (q.p[0] * q.p[1]).powi(2)).sum();
        assert!((st - 4.0 / 720.0).abs() < 1e-12, "{st}");
    }
}
