//! A validated, closed, manifold, consistently outward-wound triangle mesh.
//!
//! Model: a list of vertex positions \[m\] and a list of triangles (three vertex indices each,
//! counter-clockwise seen from outside, so the right-hand normal points out of the solid).
//!
//! ```text
//! validation, in this order (the first failure is reported):
//!   1. at least one triangle                      -> Empty
//!   2. every coordinate finite                    -> NonFinitePosition
//!   3. every index < vertex count                 -> IndexOutOfRange
//!   4. three distinct indices, area > 1e-12 L^2   -> DegenerateTriangle   (L = bbox diagonal)
//!   5. no two triangles on the same vertex set    -> DuplicateTriangle
//!   6. every undirected edge in exactly 2 triangles
//!        1 triangle                               -> OpenBoundary
//!        > 2 triangles                            -> NonManifoldEdge
//!   7. the two triangles of an edge traverse it in opposite directions -> InconsistentWinding
//!   8. every vertex used by some triangle         -> UnreferencedVertex
//!   9. signed volume V = (1/6) sum_t x0 . (x1 x x2) > 0                 -> InsideOut
//! ```
//!
//! No repair is attempted: each failure is a typed error naming the offending element, so the
//! caller fixes the file or the generator. Non-manifold *vertices* (two fans meeting at one
//! vertex, "bow-ties") are not detected; they pass if every edge is manifold \[our choice\].
//!
//! Units: positions in metres; areas in m^2; volume in m^3. Reference: standard mesh
//! validation (e.g. Botsch et al., *Polygon Mesh Processing*, 2010, ch. 2) \[our choice\].

use crate::math::{Point3, Real, Vec3};

/// Why a [`TriMesh`] could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MeshBuildError {
    /// The triangle list is empty. Fix: pass at least one closed surface.
    #[error("the mesh has no triangles")]
    Empty,
    /// A vertex has a NaN or infinite coordinate. Fix: clean the input file or generator.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// Index of the offending vertex.
        vertex: u32,
    },
    /// A triangle refers to a vertex index `>=` the vertex count. Fix: the index buffer is
    /// corrupt or belongs to another vertex buffer.
    #[error(
        "triangle {triangle} refers to vertex {index}, but there are only {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// Index of the offending triangle.
        triangle: u32,
        /// The out-of-range vertex index.
        index: u32,
        /// Number of vertices supplied.
        vertex_count: u32,
    },
    /// A triangle repeats a vertex or has (numerically) zero area. Fix: remove it and
    /// re-triangulate the hole it leaves.
    #[error("triangle {triangle} is degenerate (repeated vertex or zero area)")]
    DegenerateTriangle {
        /// Index of the offending triangle.
        triangle: u32,
    },
    /// Two triangles use the same three vertices (in any order). Fix: delete one of them.
    #[error("triangles {first} and {second} use the same three vertices")]
    DuplicateTriangle {
        /// The earlier triangle.
        first: u32,
        /// The later triangle.
        second: u32,
    },
    /// An edge belongs to only one triangle: the surface has a hole and encloses no volume.
    /// Fix: close the surface (cap the hole).
    #[error("edge ({a}, {b}) belongs to only one triangle: the surface is open")]
    OpenBoundary {
        /// First vertex of the boundary edge.
        a: u32,
        /// Second vertex of the boundary edge.
        b: u32,
    },
    /// An edge is shared by more than two triangles. Fix: split the surface along that edge.
    #[error("edge ({a}, {b}) is shared by {triangle_count} triangles (non-manifold)")]
    NonManifoldEdge {
        /// First vertex of the edge.
        a: u32,
        /// Second vertex of the edge.
        b: u32,
        /// How many triangles share it (> 2).
        triangle_count: u32,
    },
    /// The two triangles of an edge traverse it in the same direction: one of them is
    /// flipped. Fix: reverse the index order of the flipped triangle.
    #[error(
        "triangles {first} and {second} traverse edge ({a}, {b}) in the same direction (one is flipped)"
    )]
    InconsistentWinding {
        /// One triangle of the edge.
        first: u32,
        /// The other triangle of the edge.
        second: u32,
        /// First vertex of the edge.
        a: u32,
        /// Second vertex of the edge.
        b: u32,
    },
    /// A vertex is used by no triangle. Fix: drop unused vertices and re-index.
    #[error("vertex {vertex} is used by no triangle")]
    UnreferencedVertex {
        /// The unused vertex.
        vertex: u32,
    },
    /// The winding is consistent but inward (signed volume `<= 0`). Fix: reverse every
    /// triangle (swap two indices of each).
    #[error(
        "the mesh is wound inward (signed volume {signed_volume} m^3 <= 0); reverse every triangle"
    )]
    InsideOut {
        /// The signed volume found \[m^3\].
        signed_volume: Real,
    },
}

/// A closed, manifold, consistently outward-wound triangle mesh (see the module docs for the
/// checks), with its undirected edge table.
#[derive(Debug, Clone)]
pub struct TriMesh {
    positions: Vec<Point3>,
    triangles: Vec<[u32; 3]>,
    edges: Vec<[u32; 2]>,
    edge_triangles: Vec<[u32; 2]>,
    triangle_edges: Vec<[u32; 3]>,
    volume: Real,
}

impl TriMesh {
    /// Validates and builds a mesh.
    ///
    /// # Errors
    /// The first failed check of the module-level list, as a [`MeshBuildError`].
    ///
    /// # Example
    /// ```
    /// use deform_core::mesh::{MeshBuildError, TriMesh};
    /// use deform_core::math::Point3;
    /// // A unit right tetrahedron, outward wound: volume 1/6.
    /// let p = vec![
    ///     Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0),
    ///     Point3::new(0.0, 1.0, 0.0), Point3::new(0.0, 0.0, 1.0),
    /// ];
    /// let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    /// let mesh = TriMesh::new(p.clone(), t).unwrap();
    /// assert!((mesh.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
    /// // Degenerate case: one face missing leaves an open boundary.
    /// let open = TriMesh::new(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2]]);
    /// assert!(matches!(open, Err(MeshBuildError::OpenBoundary { .. })));
    /// ```
    pub fn new(positions: Vec<Point3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshBuildError> {
        if triangles.is_empty() {
            return Err(MeshBuildError::Empty);
        }
        let vertex_count = u32::try_from(positions.len()).unwrap_or(u32::MAX);
        for (v, p) in positions.iter().enumerate() {
            if !p.coords.iter().all(|c| c.is_finite()) {
                return Err(MeshBuildError::NonFinitePosition { vertex: v as u32 });
            }
        }
        for (t, tri) in triangles.iter().enumerate() {
            for &i in tri {
                if i >= vertex_count {
                    return Err(MeshBuildError::IndexOutOfRange {
                        triangle: t as u32,
                        index: i,
                        vertex_count,
                    });
                }
            }
        }
        let diag = bbox_diagonal(&positions);
        let area_floor = 1e-12 * diag * diag;
        for (t, tri) in triangles.iter().enumerate() {
            let [a, b, c] = *tri;
            let degenerate = a == b
                || b == c
                || a == c
                || triangle_cross(&positions, tri).norm() * 0.5 <= area_floor;
            if degenerate {
                return Err(MeshBuildError::DegenerateTriangle { triangle: t as u32 });
            }
        }
        // Duplicates: sort each vertex triple, then sort the list.
        let mut keyed: Vec<([u32; 3], u32)> = triangles
            .iter()
            .enumerate()
            .map(|(t, tri)| {
                let mut k = *tri;
                k.sort_unstable();
                (k, t as u32)
            })
            .collect();
        keyed.sort_unstable();
        for w in keyed.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(MeshBuildError::DuplicateTriangle {
                    first: w[0].1.min(w[1].1),
                    second: w[0].1.max(w[1].1),
                });
            }
        }
        drop(keyed);
        // Edge table: (min, max, triangle, side, forward).
        let mut half: Vec<(u32, u32, u32, u8, bool)> = Vec::with_capacity(triangles.len() * 3);
        for (t, tri) in triangles.iter().enumerate() {
            for side in 0..3u8 {
                let a = tri[side as usize];
                let b = tri[(side as usize + 1) % 3];
                half.push((a.min(b), a.max(b), t as u32, side, a < b));
            }
        }
        half.sort_unstable_by_key(|h| (h.0, h.1, h.2));
        let mut edges = Vec::with_capacity(half.len() / 2);
        let mut edge_triangles = Vec::with_capacity(half.len() / 2);
        let mut triangle_edges = vec![[0u32; 3]; triangles.len()];
        let mut i = 0;
        while i < half.len() {
            let (a, b) = (half[i].0, half[i].1);
            let mut j = i + 1;
            while j < half.len() && half[j].0 == a && half[j].1 == b {
                j += 1;
            }
            let count = j - i;
            if count == 1 {
                return Err(MeshBuildError::OpenBoundary { a, b });
            }
            if count > 2 {
                return Err(MeshBuildError::NonManifoldEdge {
                    a,
                    b,
                    triangle_count: count as u32,
                });
            }
            let (h0, h1) = (half[i], half[i + 1]);
            if h0.4 == h1.4 {
                return Err(MeshBuildError::InconsistentWinding {
                    first: h0.2,
                    second: h1.2,
                    a,
                    b,
                });
            }
            let e = edges.len() as u32;
            edges.push([a, b]);
            edge_triangles.push([h0.2, h1.2]);
            triangle_edges[h0.2 as usize][h0.3 as usize] = e;
            triangle_edges[h1.2 as usize][h1.3 as usize] = e;
            i = j;
        }
        let mut used = vec![false; positions.len()];
        for tri in &triangles {
            for &v in tri {
                used[v as usize] = true;
            }
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return Err(MeshBuildError::UnreferencedVertex { vertex: v as u32 });
        }
        let volume = signed_volume(&positions, &triangles);
        if volume.is_nan() || volume <= 0.0 {
            return Err(MeshBuildError::InsideOut {
                signed_volume: volume,
            });
        }
        Ok(Self {
            positions,
            triangles,
            edges,
            edge_triangles,
            triangle_edges,
            volume,
        })
    }

    /// Vertex positions \[m\].
    pub fn positions(&self) -> &[Point3] {
        &self.positions
    }

    /// Triangles, counter-clockwise seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Undirected edges `[a, b]` with `a < b`, sorted.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// The two triangles sharing each edge (same order as [`edges`](Self::edges)).
    pub fn edge_triangles(&self) -> &[[u32; 2]] {
        &self.edge_triangles
    }

    /// For each triangle, the edge index of its sides `(t0,t1)`, `(t1,t2)`, `(t2,t0)`.
    pub fn triangle_edges(&self) -> &[[u32; 3]] {
        &self.triangle_edges
    }

    /// Enclosed (signed, here always positive) volume \[m^3\].
    pub fn signed_volume(&self) -> Real {
        self.volume
    }

    /// Total surface area \[m^2\].
    pub fn surface_area(&self) -> Real {
        self.triangles
            .iter()
            .map(|t| 0.5 * triangle_cross(&self.positions, t).norm())
            .sum()
    }

    /// Euler characteristic `V - E + F` (2 for a sphere-like surface, 0 for a torus-like one).
    pub fn euler_characteristic(&self) -> i64 {
        self.positions.len() as i64 - self.edges.len() as i64 + self.triangles.len() as i64
    }
}

/// `(x1 - x0) x (x2 - x0)`: twice the area times the outward unit normal.
pub(crate) fn triangle_cross(positions: &[Point3], tri: &[u32; 3]) -> Vec3 {
    let p0 = positions[tri[0] as usize];
    let p1 = positions[tri[1] as usize];
    let p2 = positions[tri[2] as usize];
    (p1 - p0).cross(&(p2 - p0))
}

fn signed_volume(positions: &[Point3], triangles: &[[u32; 3]]) -> Real {
    // Translate to the first vertex to reduce cancellation.
    let o = positions[triangles[0][0] as usize].coords;
    triangles
        .iter()
        .map(|t| {
            let a = positions[t[0] as usize].coords - o;
            let b = positions[t[1] as usize].coords - o;
            let c = positions[t[2] as usize].coords - o;
            a.dot(&b.cross(&c))
        })
        .sum::<Real>()
        / 6.0
}

/// Diagonal of the axis-aligned bounding box of `positions` \[m\] (0 for an empty slice).
pub(crate) fn bbox_diagonal(positions: &[Point3]) -> Real {
    let (lo, hi) = bbox(positions);
    (hi - lo).norm()
}

/// Axis-aligned bounding box `(min, max)`; the origin twice for an empty slice.
pub(crate) fn bbox(positions: &[Point3]) -> (Point3, Point3) {
    let Some(first) = positions.first() else {
        return (Point3::origin(), Point3::origin());
    };
    let mut lo = *first;
    let mut hi = *first;
    for p in positions {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}
