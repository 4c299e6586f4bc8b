//! Geometry queries against the rest mesh, through parry3d-f64 (the only module that names
//! parry).
//!
//! Model: the mesh is a closed, outward-wound surface, so parry's pseudo-normal test
//! (Bærentzen & Aanæs, "Signed distance computation using the angle weighted pseudonormal",
//! 2005) decides inside/outside robustly, and a BVH answers projections and ray casts.
//!
//! ```text
//! signed distance  s(p) = ±|p - proj(p)|,  negative inside the solid             [m]
//! contains(p)      s(p) < 0   (a point exactly on the surface is "outside")
//! segment_inside(a, b):  the open segment (a, b) shrunk by δ at both ends lies in the
//!                  solid: its shrunk start is inside and a ray from it towards b meets
//!                  no triangle before the shrunk end.  δ = 1e-6 · bbox diagonal.
//! thickness(x, n)  distance from x along -n (into the material) to the next surface hit,
//!                  started δ inside the surface                                    [m]
//! ```
//!
//! The queries traverse parry's BVH with a fixed-size on-stack traversal stack (no heap
//! allocation for meshes of any size we use); each costs O(log T) on average.
//! [our choice: parry3d-f64 0.25 with `TriMeshFlags::ORIENTED`].

use parry3d_f64::query::{PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::{TriMesh as ParryTriMesh, TriMeshFlags};

use super::trimesh::TriMesh;
use crate::math::{Point3, Real, UnitVec3, Vec3};

/// The nearest point of the rest surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The nearest surface point \[m\].
    pub point: Point3,
    /// Outward unit normal of the triangle hit (the face normal, also on edges and vertices).
    pub normal: UnitVec3,
    /// The triangle containing [`point`](Self::point).
    pub face: u32,
    /// The vertex of [`face`](Self::face) nearest to [`point`](Self::point).
    pub vertex: u32,
    /// Signed distance of the query point to the surface \[m\]: negative inside the solid.
    pub signed_distance: Real,
}

/// parry's view of the rest mesh.
#[derive(Clone)]
pub(crate) struct MeshQuery {
    mesh: ParryTriMesh,
    delta: Real,
}

impl std::fmt::Debug for MeshQuery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshQuery")
            .field("triangles", &self.mesh.num_triangles())
            .finish()
    }
}

/// parry rejected a mesh that passed our validation (a bug: report it with the mesh).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct QueryBuildFailure;

impl MeshQuery {
    pub(crate) fn new(mesh: &TriMesh, bbox_diagonal: Real) -> Result<Self, QueryBuildFailure> {
        let flags = TriMeshFlags::HALF_EDGE_TOPOLOGY | TriMeshFlags::ORIENTED;
        let mesh =
            ParryTriMesh::with_flags(mesh.positions().to_vec(), mesh.triangles().to_vec(), flags)
                .map_err(|_| QueryBuildFailure)?;
        Ok(Self {
            mesh,
            delta: 1e-6 * bbox_diagonal.max(Real::MIN_POSITIVE),
        })
    }

    /// Nearest surface point, with face, nearest vertex of that face and signed distance.
    pub(crate) fn closest_point(&self, positions: &[Point3], p: &Point3) -> SurfacePoint {
        if !p.coords.iter().all(|c| c.is_finite()) {
            // parry's traversal cannot order NaN distances; answer "far outside" instead.
            let tri = self.mesh.indices()[0];
            return SurfacePoint {
                point: positions[tri[0] as usize],
                normal: self.face_normal(0),
                face: 0,
                vertex: tri[0],
                signed_distance: Real::INFINITY,
            };
        }
        let (proj, (face, _location)) = self.mesh.project_local_point_and_get_location(p, false);
        let tri = self.mesh.indices()[face as usize];
        let mut vertex = tri[0];
        let mut best = Real::INFINITY;
        for &v in &tri {
            let d = (positions[v as usize] - proj.point).norm_squared();
            if d < best {
                best = d;
                vertex = v;
            }
        }
        let normal = self.face_normal(face);
        let dist = (p - proj.point).norm();
        SurfacePoint {
            point: proj.point,
            normal,
            face,
            vertex,
            signed_distance: if proj.is_inside { -dist } else { dist },
        }
    }

    fn face_normal(&self, face: u32) -> UnitVec3 {
        self.mesh
            .triangle(face)
            .normal()
            .unwrap_or_else(|| UnitVec3::new_unchecked(Vec3::z()))
    }

    /// Whether `p` lies strictly inside the solid (`false` for a non-finite `p`).
    pub(crate) fn contains(&self, p: &Point3) -> bool {
        p.coords.iter().all(|c| c.is_finite()) && self.mesh.contains_local_point(p)
    }

    /// Whether the open segment `(a, b)` lies inside the solid (see module docs).
    pub(crate) fn segment_inside(&self, a: &Point3, b: &Point3) -> bool {
        let ab = b - a;
        let len = ab.norm();
        if !len.is_finite() || !a.coords.iter().all(|c| c.is_finite()) {
            return false;
        }
        if len <= 2.0 * self.delta {
            // Too short to tell apart from a point: inside iff its midpoint is.
            return self.contains(&Point3::from((a.coords + b.coords) * 0.5));
        }
        let dir = ab / len;
        let start = a + dir * self.delta;
        if !self.contains(&start) {
            return false;
        }
        let ray = Ray::new(start, dir);
        let max_toi = len - 2.0 * self.delta;
        self.mesh.cast_local_ray(&ray, max_toi, false).is_none()
    }

    /// Material thickness from surface point `x` along `-n` \[m\]; `None` if the ray escapes
    /// (the normal does not point out of the solid there).
    pub(crate) fn thickness_along_inward_normal(&self, x: &Point3, n: &UnitVec3) -> Option<Real> {
        if !x.coords.iter().chain(n.iter()).all(|c| c.is_finite()) {
            return None;
        }
        let dir = -n.into_inner();
        let start = x + dir * self.delta;
        let ray = Ray::new(start, dir);
        self.mesh
            .cast_local_ray(&ray, Real::MAX, false)
            .map(|t| t + self.delta)
    }
}
