//! Per-vertex differential geometry of a [`TriMesh`]: normals, areas, mean curvature,
//! adjacency.
//!
//! Model (discrete differential geometry, Meyer, Desbrun, Schröder & Barr, "Discrete
//! differential-geometry operators for triangulated 2-manifolds", 2003, eq. 8 with the
//! mixed Voronoi area) [our choice of estimator; docs/model.md §3.0 asks for "any standard"]:
//!
//! ```text
//! area-weighted normal   n_i = normalize( sum_{t ∋ i} (x1 - x0) x (x2 - x0) )
//! vertex area            A_i = (1/3) sum_{t ∋ i} area(t)                          [m^2]
//! mixed Voronoi area     A^M_i (Meyer et al. fig. 4; used only to normalise K_i)
//! cotangent Laplacian    K_i = 1/(2 A^M_i) sum_{j ∈ N(i)} (cot α_ij + cot β_ij)(x_j - x_i)
//!                            ≈ Δ_S x = -2 H n
//! mean curvature         H_i = -(K_i · n_i) / 2                                    [1/m]
//! ```
//!
//! Sign convention: normals point out of the solid; `H > 0` where the surface is convex
//! (a sphere of radius R has `H = 1/R`), `H < 0` where it is saddle-dominated-concave (the
//! inner wall of a tube seen from the material, `H = -1/(2r)` for a cylinder's hole of
//! radius r). Units: `H` in 1/m.
//!
//! Adjacency: the vertex one-rings in CSR form (offsets + sorted neighbour lists).

use super::trimesh::{TriMesh, triangle_cross};
use crate::math::{Real, UnitVec3, Vec3};

/// Area-weighted unit vertex normals (outward). A vertex whose weighted sum vanishes (not
/// possible on a validated closed mesh of positive-area triangles, but guarded) gets `+z`.
pub(crate) fn vertex_normals(mesh: &TriMesh) -> Vec<UnitVec3> {
    let mut acc = vec![Vec3::zeros(); mesh.vertex_count()];
    for tri in mesh.triangles() {
        let c = triangle_cross(mesh.positions(), tri);
        for &v in tri {
            acc[v as usize] += c;
        }
    }
    acc.into_iter()
        .map(|n| UnitVec3::try_new(n, 0.0).unwrap_or_else(|| UnitVec3::new_unchecked(Vec3::z())))
        .collect()
}

/// One third of the area of the incident triangles, per vertex \[m^2\].
pub(crate) fn vertex_areas(mesh: &TriMesh) -> Vec<Real> {
    let mut acc = vec![0.0; mesh.vertex_count()];
    for tri in mesh.triangles() {
        let a = triangle_cross(mesh.positions(), tri).norm() / 6.0;
        for &v in tri {
            acc[v as usize] += a;
        }
    }
    acc
}

/// Cotangent-Laplacian mean curvature per vertex \[1/m\] (see module docs for the sign),
/// normalised by the mixed Voronoi area.
pub(crate) fn mean_curvature(mesh: &TriMesh, normals: &[UnitVec3]) -> Vec<Real> {
    let p = mesh.positions();
    let mut lap = vec![Vec3::zeros(); mesh.vertex_count()];
    let mut mixed = vec![0.0; mesh.vertex_count()];
    for tri in mesh.triangles() {
        let mut cots = [0.0; 3];
        for k in 0..3 {
            // The angle at corner k is opposite the edge (i, j).
            let o = tri[k] as usize;
            let i = tri[(k + 1) % 3] as usize;
            let j = tri[(k + 2) % 3] as usize;
            let u = p[i] - p[o];
            let w = p[j] - p[o];
            let cross = u.cross(&w).norm();
            if cross <= 0.0 {
                continue;
            }
            let cot = u.dot(&w) / cross;
            cots[k] = cot;
            let d = p[j] - p[i];
            lap[i] += cot * d;
            lap[j] -= cot * d;
        }
        // Mixed area (Meyer et al. 2003, fig. 4).
        let area = triangle_cross(p, tri).norm() * 0.5;
        let obtuse = (0..3).find(|&k| cots[k] < 0.0);
        for k in 0..3 {
            let v = tri[k] as usize;
            mixed[v] += match obtuse {
                Some(o) if o == k => area / 2.0,
                Some(_) => area / 4.0,
                None => {
                    // Voronoi part of corner k: (|x_k - x_a|^2 cot b + |x_k - x_b|^2 cot a) / 8
                    let a = (k + 1) % 3;
                    let b = (k + 2) % 3;
                    let la = (p[tri[a] as usize] - p[v]).norm_squared();
                    let lb = (p[tri[b] as usize] - p[v]).norm_squared();
                    (la * cots[b] + lb * cots[a]) / 8.0
                }
            };
        }
    }
    lap.iter()
        .zip(normals)
        .zip(&mixed)
        .map(|((l, n), a)| {
            if *a > 0.0 {
                -(l.dot(n)) / (4.0 * a)
            } else {
                0.0
            }
        })
        .collect()
}

/// Vertex one-rings in CSR form: `(offsets, neighbours)`, neighbours of `v` at
/// `neighbours[offsets[v]..offsets[v + 1]]`, sorted ascending.
pub(crate) fn adjacency(mesh: &TriMesh) -> (Vec<u32>, Vec<u32>) {
    let n = mesh.vertex_count();
    let mut degree = vec![0u32; n];
    for e in mesh.edges() {
        degree[e[0] as usize] += 1;
        degree[e[1] as usize] += 1;
    }
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0u32);
    for d in &degree {
        let last = offsets[offsets.len() - 1];
        offsets.push(last + d);
    }
    let mut fill = offsets[..n].to_vec();
    let mut neighbours = vec![0u32; offsets[n] as usize];
    for e in mesh.edges() {
        let (a, b) = (e[0] as usize, e[1] as usize);
        neighbours[fill[a] as usize] = e[1];
        fill[a] += 1;
        neighbours[fill[b] as usize] = e[0];
        fill[b] += 1;
    }
    for v in 0..n {
        neighbours[offsets[v] as usize..offsets[v + 1] as usize].sort_unstable();
    }
    (offsets, neighbours)
}
