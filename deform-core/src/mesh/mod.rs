//! Elastic objects: a validated rest mesh plus everything precomputed on it once
//! (docs/model.md §3.0).
//!
//! Model: an [`ElasticObject`] is a closed, manifold, outward-wound [`TriMesh`] whose
//! vertices are tagged [`SurfaceKind::Outer`] or [`SurfaceKind::Hole`] and flagged as
//! *support* (fixed, displacement ≡ 0; the paper fixes "the bottom centre of the elastic
//! object" \[paper\], our support sets are per generator \[our choice\]). Precomputed at
//! construction, with the formulas in [`geometry`](self#geometry) and [`query`](self#queries):
//!
//! ```text
//! n_i      area-weighted outward unit normal
//! A_i      (1/3) Σ incident triangle areas                              [m^2]
//! H_i      cotangent-Laplacian mean curvature, > 0 convex               [1/m]
//! N(i)     one-ring neighbours (CSR)
//! t_min    min over Hole vertices x of the material thickness along -n(x)  [m]
//!          (object without a hole: min over all vertices - the thinnest chord along a
//!           normal, e.g. 2c for an ellipsoid with smallest semi-axis c)
//! ```
//!
//! Why "thickness along -n" rather than "distance to the outer surface": on a torus the
//! outer and hole halves meet, so the nearest outer point of a hole vertex is a few
//! millimetres away, not a tube diameter; along the inward normal the chord through the
//! material is the wall (20 mm for the paper's ring, 10 mm for the shell and the holed
//! cylinder) [our choice; docs/model.md §3.0 words it as distance to the outer surface,
//! which coincides for the shell and the cylinder].
//!
//! Units: metres. Frames: the generators put the bottom centre at the origin, z up.
//!
//! # Geometry
//! See the `geometry` submodule docs (Meyer et al. 2003 cotangent operator).
//!
//! # Queries
//! [`ElasticObject::closest_point`], [`ElasticObject::contains`],
//! [`ElasticObject::segment_inside`], [`ElasticObject::section`]: see `query` and
//! [`section`] for the models.

pub mod bvh;
mod closest;
pub mod generators;
mod geometry;
pub mod io;
mod query;
pub mod section;
mod trimesh;

pub use bvh::{BvhCrossing, BvhNearest, BvhWork, TriangleBvh};
pub use closest::closest_point_on_triangle;
pub use generators::GenerateError;
pub use io::MeshLoadError;
pub use query::SurfacePoint;
pub use section::{Section, SectionLoop, SectionWorkspace};
pub use trimesh::{MeshBuildError, TriMesh};

use crate::math::{Point3, Real, UnitVec3};
use query::MeshQuery;

/// Which surface of the object a vertex belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SurfaceKind {
    /// The outer surface (where outer anchors sit).
    Outer,
    /// The hole (inner) surface (where inner anchors sit). On a torus, which has no separate
    /// hole surface, the generator tags the half of the tube facing the torus axis.
    Hole,
}

/// Why an [`ElasticObject`] could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ObjectBuildError {
    /// `surface.len()` differs from the vertex count. Fix: tag every vertex once.
    #[error("{got} surface tags for {vertices} vertices")]
    SurfaceTagCount {
        /// Tags supplied.
        got: usize,
        /// Vertices in the mesh.
        vertices: usize,
    },
    /// `support.len()` differs from the vertex count. Fix: flag every vertex once.
    #[error("{got} support flags for {vertices} vertices")]
    SupportFlagCount {
        /// Flags supplied.
        got: usize,
        /// Vertices in the mesh.
        vertices: usize,
    },
    /// Every vertex is support: nothing can deform. Fix: support a region, not the object.
    #[error("every vertex is a support vertex: nothing can deform")]
    AllSupport,
    /// No vertex is tagged `Outer`. Fix: tag the outer surface (anchors need it).
    #[error("no vertex is tagged as outer surface")]
    NoOuterSurface,
    /// parry3d could not build its query structure for a mesh that passed validation.
    /// This is a bug in this crate; report it with the mesh.
    #[error("parry3d rejected the validated mesh (internal error)")]
    QueryStructure,
}

/// An elastic object at rest: mesh, tags, support and precomputed geometry (module docs).
#[derive(Debug, Clone)]
pub struct ElasticObject {
    name: String,
    mesh: TriMesh,
    surface: Vec<SurfaceKind>,
    support: Vec<bool>,
    normals: Vec<UnitVec3>,
    areas: Vec<Real>,
    curvature: Vec<Real>,
    adjacency_offsets: Vec<u32>,
    adjacency: Vec<u32>,
    has_hole: bool,
    bbox_min: Point3,
    bbox_max: Point3,
    min_wall_thickness: Real,
    query: MeshQuery,
}

impl ElasticObject {
    /// Builds an object from a validated mesh, one [`SurfaceKind`] and one support flag per
    /// vertex. Costs O(V log T) (one BVH ray cast per candidate vertex for the wall thickness).
    ///
    /// # Errors
    /// [`ObjectBuildError`]: tag/flag counts that do not match the vertex count, all vertices
    /// support, no outer vertex.
    ///
    /// # Example
    /// ```
    /// use deform_core::mesh::{generators, ElasticObject, SurfaceKind};
    /// let cyl = generators::holed_cylinder(&Default::default()).unwrap();
    /// assert!(cyl.has_hole());
    /// assert!((cyl.min_wall_thickness() - 0.010).abs() < 5e-4);
    /// // Degenerate case: tags of the wrong length.
    /// let err = ElasticObject::new("x", cyl.mesh().clone(), vec![SurfaceKind::Outer], vec![]);
    /// assert!(err.is_err());
    /// ```
    pub fn new(
        name: impl Into<String>,
        mesh: TriMesh,
        surface: Vec<SurfaceKind>,
        support: Vec<bool>,
    ) -> Result<Self, ObjectBuildError> {
        let vertices = mesh.vertex_count();
        if surface.len() != vertices {
            return Err(ObjectBuildError::SurfaceTagCount {
                got: surface.len(),
                vertices,
            });
        }
        if support.len() != vertices {
            return Err(ObjectBuildError::SupportFlagCount {
                got: support.len(),
                vertices,
            });
        }
        if support.iter().all(|s| *s) {
            return Err(ObjectBuildError::AllSupport);
        }
        if !surface.contains(&SurfaceKind::Outer) {
            return Err(ObjectBuildError::NoOuterSurface);
        }
        let has_hole = surface.contains(&SurfaceKind::Hole);
        let normals = geometry::vertex_normals(&mesh);
        let areas = geometry::vertex_areas(&mesh);
        let curvature = geometry::mean_curvature(&mesh, &normals);
        let (adjacency_offsets, adjacency) = geometry::adjacency(&mesh);
        let (bbox_min, bbox_max) = trimesh::bbox(mesh.positions());
        let diag = (bbox_max - bbox_min).norm();
        let query = MeshQuery::new(&mesh, diag).map_err(|_| ObjectBuildError::QueryStructure)?;
        let mut min_wall_thickness = Real::INFINITY;
        for (v, p) in mesh.positions().iter().enumerate() {
            if has_hole && surface[v] != SurfaceKind::Hole {
                continue;
            }
            if let Some(t) = query.thickness_along_inward_normal(p, &normals[v]) {
                min_wall_thickness = min_wall_thickness.min(t);
            }
        }
        if !min_wall_thickness.is_finite() {
            // No ray found material (cannot happen on a closed outward mesh): fall back to
            // the bounding-box diagonal so downstream scales stay finite.
            min_wall_thickness = diag;
        }
        Ok(Self {
            name: name.into(),
            mesh,
            surface,
            support,
            normals,
            areas,
            curvature,
            adjacency_offsets,
            adjacency,
            has_hole,
            bbox_min,
            bbox_max,
            min_wall_thickness,
            query,
        })
    }

    /// The object's name (from the generator or the scene).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The rest mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// Rest vertex positions \[m\] (same as `mesh().positions()`).
    pub fn positions(&self) -> &[Point3] {
        self.mesh.positions()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.mesh.vertex_count()
    }

    /// Area-weighted outward unit normals, per vertex.
    pub fn normals(&self) -> &[UnitVec3] {
        &self.normals
    }

    /// Vertex areas (1/3 of the incident triangle areas) \[m^2\].
    pub fn vertex_areas(&self) -> &[Real] {
        &self.areas
    }

    /// Mean curvature per vertex \[1/m\], positive where convex (module `geometry`).
    pub fn mean_curvature(&self) -> &[Real] {
        &self.curvature
    }

    /// Surface tag per vertex.
    pub fn surface(&self) -> &[SurfaceKind] {
        &self.surface
    }

    /// Support flag per vertex (`true`: fixed, displacement ≡ 0).
    pub fn support(&self) -> &[bool] {
        &self.support
    }

    /// Minimum wall thickness \[m\] (module docs for the definition, with and without a hole).
    pub fn min_wall_thickness(&self) -> Real {
        self.min_wall_thickness
    }

    /// Whether any vertex is tagged [`SurfaceKind::Hole`].
    pub fn has_hole(&self) -> bool {
        self.has_hole
    }

    /// One-ring neighbours of vertex `v`, sorted; empty for an out-of-range `v`.
    pub fn neighbours(&self, v: u32) -> &[u32] {
        let v = v as usize;
        if v + 1 >= self.adjacency_offsets.len() {
            return &[];
        }
        &self.adjacency[self.adjacency_offsets[v] as usize..self.adjacency_offsets[v + 1] as usize]
    }

    /// CSR offsets of the one-rings (`vertex_count() + 1` entries).
    pub fn adjacency_offsets(&self) -> &[u32] {
        &self.adjacency_offsets
    }

    /// All one-rings concatenated (index with [`adjacency_offsets`](Self::adjacency_offsets)).
    pub fn adjacency(&self) -> &[u32] {
        &self.adjacency
    }

    /// Axis-aligned bounding box `(min, max)` \[m\].
    pub fn bbox(&self) -> (Point3, Point3) {
        (self.bbox_min, self.bbox_max)
    }

    /// Diagonal of the axis-aligned bounding box \[m\].
    pub fn bbox_diagonal(&self) -> Real {
        (self.bbox_max - self.bbox_min).norm()
    }

    /// Mean edge length \[m\].
    pub fn mean_edge_length(&self) -> Real {
        let p = self.mesh.positions();
        let e = self.mesh.edges();
        e.iter()
            .map(|[a, b]| (p[*a as usize] - p[*b as usize]).norm())
            .sum::<Real>()
            / e.len().max(1) as Real
    }

    /// The nearest rest-surface point to `p`, with its face, nearest vertex, face normal and
    /// signed distance (negative inside). O(log T), no heap allocation. A non-finite `p`
    /// gets face 0, its first vertex and a signed distance of `+∞` (far outside).
    ///
    /// # Example
    /// ```
    /// use deform_core::mesh::generators;
    /// use deform_core::math::Point3;
    /// let cyl = generators::holed_cylinder(&Default::default()).unwrap();
    /// // 5 mm outside the outer wall (r = 40 mm) at mid height.
    /// let sp = cyl.closest_point(&Point3::new(0.045, 0.0, 0.05));
    /// assert!((sp.signed_distance - 0.005).abs() < 1e-4);
    /// ```
    pub fn closest_point(&self, p: &Point3) -> SurfacePoint {
        self.query.closest_point(self.mesh.positions(), p)
    }

    /// Signed distance of `p` to the rest surface \[m\], negative inside.
    pub fn signed_distance(&self, p: &Point3) -> Real {
        self.closest_point(p).signed_distance
    }

    /// Whether `p` lies strictly inside the solid.
    pub fn contains(&self, p: &Point3) -> bool {
        self.query.contains(p)
    }

    /// Whether the segment from `a` to `b` (typically two surface points: a contact point and
    /// an anchor) runs inside the solid, its ends excepted: the test that decides a straight
    /// beam (inside) versus a circular one. See the `query` model in the module docs.
    ///
    /// # Example
    /// ```
    /// use deform_core::mesh::generators;
    /// use deform_core::math::Point3;
    /// let cyl = generators::holed_cylinder(&Default::default()).unwrap();
    /// // Through the wall: inside. Across the hole: not.
    /// let a = Point3::new(0.031, 0.0, 0.05);
    /// assert!(cyl.segment_inside(&a, &Point3::new(0.039, 0.0, 0.05)));
    /// assert!(!cyl.segment_inside(&a, &Point3::new(-0.031, 0.0, 0.05)));
    /// ```
    pub fn segment_inside(&self, a: &Point3, b: &Point3) -> bool {
        self.query.segment_inside(a, b)
    }

    /// A workspace sized for [`section`](Self::section) on this object (allocates once).
    pub fn section_workspace(&self) -> SectionWorkspace {
        SectionWorkspace::new(&self.mesh)
    }

    /// Cross-section of the rest mesh by the plane through `plane_point` with normal
    /// `plane_normal`, written into `ws` (no allocation). See [`section`] for the model.
    pub fn section<'w>(
        &self,
        plane_point: &Point3,
        plane_normal: &UnitVec3,
        ws: &'w mut SectionWorkspace,
    ) -> Section<'w> {
        section::slice(&self.mesh, &self.surface, plane_point, plane_normal, ws)
    }

    /// Curvature \[1/m\] of a section loop at the loop point nearest to `p`, from the circle
    /// through the points an arc length of about `half_span` before and after it; `None` if
    /// the loop is too short or the three points are collinear (a straight section).
    pub fn section_curvature_at(
        &self,
        loop_points: &[Point3],
        p: &Point3,
        half_span: Real,
    ) -> Option<Real> {
        section::curvature_at(loop_points, p, half_span)
    }
}
