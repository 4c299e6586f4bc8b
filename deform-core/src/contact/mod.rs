//! Contact detection from the surface itself, contact regions tracked over faces, and the
//! proxy that keeps a fast or deep probe on the side it came from (docs/model.md §3.1-3.2).
//!
//! # Model
//!
//! The rigid tool is an analytic probe (a sphere, or a capsule along the tool's z axis) at the
//! pose `world_T_tool`: the points within `r` of its **core** (the sphere's centre, the
//! capsule's segment `c ± h z`). The elastic object's rest surface is its triangles; a static
//! bounding-volume hierarchy over them ([`TriangleBvh`], built with the tracker when the scene
//! loads) answers the two queries of a tick \[our choice, §3.1\]:
//!
//! ```text
//! nearest:   (P, q) = argmin |P - q| over P on the triangles, q on the core    (< r: contact)
//! crossing:  the first triangle that the probe centre's path c(t-1) -> c(t) crosses
//! ```
//!
//! A contact **region** is one patch where the probe meets the surface, represented by its
//! point P nearest to the core. A sphere gives at most one; a capsule is queried piece by
//! piece (`ceil(2h / r)` pieces of its core, at most 8) and the pieces whose patches overlap
//! (`|P_i - P_j| < a_i + a_j`, or the same face) are one region, so a capsule through the
//! ring's hole makes two regions and one that fills it makes one. For a region with P on face
//! f, barycentric weights w, probe core point q nearest to P (§3.2, \[our choice\]):
//!
//! ```text
//! n_s  = normalize( sum_k w_k n_k )       the corner normals n_k of f interpolated at P:
//!        n_k = the vertex normal, or at a crease vertex (an incident face turned > 45 deg
//!        from f) the area-weighted normal of the incident faces within 45 deg of f
//! n_c  = n_s, except with P on a crease edge or vertex and q off the surface:
//!        n_c = +-(q - P)/|q - P| (the distance gradient: it turns continuously around the
//!        crease while P stays on it; + when q is outside: (q - P) . m > 0, m the sum of the
//!        crease side's two unit face normals, or at a crease corner the vertex normal - the
//!        outer side of f alone is wrong on a ridge whose faces turn by more than 90 deg)
//! d    = reach of the probe from P along -n_c      (depth against the true surface [m];
//!        the far exit of the line P - s n_c from the probe, analytic for both shapes)
//! A_c  = the probe's cross-section by the surface near P:
//!        sphere:  pi a^2, a^2 = r^2 - x^2, x = (D^2 + r^2 - R^2) / (2 D), D = r + R - d
//!                 (the circle where a sphere of radius R = 1/H, H the mean curvature
//!                  interpolated at P, meets the probe; H -> 0: a^2 = 2 r d - d^2; H is
//!                  taken as 0 at crease corners and kept >= -1/(2r))
//!        capsule: its exact section by the tangent plane at P (the plane's points within r
//!                 of the core: the cylinder's ellipse between the lines where the ends'
//!                 normal planes cut it, and each end ball's disc beyond its line; lying
//!                 flat 4 L a + pi a^2 with a^2 = 2 r d - d^2 and L the half length, end-on
//!                 the sphere's pi a^2; the surface curvature is not used)
//! a_c  = max( sqrt(A_c / pi), min(mean side length, r) )        equivalent radius [m]
//! ```
//!
//! Depth, normal and area come from the faces, not from vertices: a probe pressed in the middle
//! of a 20 mm triangle with no vertex inside it is felt (issue 16's 0 N press). The floor of
//! `a_c` (the mean side length, as before, but at most the probe radius on a mesh coarser than
//! the probe) keeps the dent of the surface interpolation wide enough to move a vertex; on a
//! mesh coarser than the contact the worker shows the global field and a dent only at the
//! vertices within `a_c` of P - a dent between vertices cannot be drawn.
//!
//! **The proxy (god object)** \[our choice; Zilles & Salisbury 1995\]: each tool remembers its
//! centre of the previous tick. When the centre's path crosses a triangle inwards (the probe
//! moved fast, or sank deeper than its radius) the tool is **held** on that side: its only
//! region is the surface point P nearest to the centre among the faces that face the entry side
//! (`n_f . n_entry > 0`, `n_entry` following the face P is on as it slides), with `n_c` and `d`
//! as above - the device is attached to that point by the contact law, so a probe that crossed
//! a thin wall in one tick is pushed back the way it came and never feels the far side. The
//! hold ends when the centre is back in front of P's face. A probe that starts a run inside the
//! object has no side it came from and is detected as it is. The sweep follows the centre: a
//! contact that the probe would only have grazed between two ticks without its centre crossing
//! the surface is not rendered (the end pose's own contact always is).
//!
//! **Identity over time** \[our choice, §3.1\]: a region of this tick inherits the id of a
//! region of the previous tick that it overlaps: the same tool, and the discs `(P, a_c)`
//! overlap, the previous disc widened by how far the tool moved since. Previous regions are
//! served in formation order, oldest first, each taking the unclaimed region that overlaps it
//! most (lens area of the two discs), so a merge keeps the older id and a split gives the
//! larger part the old id and the rest new ids. Regions without a predecessor are new, appended
//! in discovery order (tool, then core piece), which realises the paper's "regions form one by
//! one". A previous region that nothing overlaps is released and drops out; the others keep
//! their order.
//!
//! # Cost
//!
//! Per tool and tick: one crossing query and one nearest query (a capsule: one per piece, and
//! one more for a patch that several pieces share), O(log T) each, plus O(regions^2) for the
//! identity. Nothing depends on the vertex count; [`ContactTracker::work`] counts the boxes and
//! triangles the queries visited: a 10 mm sphere pressing and sliding on the ellipsoid's flank
//! visits at most 28 triangles at 2 258 vertices and 30 at 1 001 002; a 4 mm sphere crossing
//! the half shell's 10 mm wall in one tick, held, at most 10 at 2 716 and 34 at 999 700
//! (tests/model/issue_13_contact_cost.rs). Where many slivers meet at one vertex (the pole of a
//! latitude-longitude mesh) they tie for nearest and the count follows that vertex's valence.
//! The hierarchy is built with the tracker, when the scene loads, never on the servo thread;
//! [`ContactTracker::update`] allocates nothing. The 1 000 000-vertex counts are asserted by a
//! release build only (`cargo test --release -p deform-core --test lib issue_13`); the debug
//! build asserts the same bound at about 50 000 vertices, where building the object is quick.
//!
//! Measured time (docs/performance.md, "The servo tick"; `nice cargo bench -p haptic-server
//! --bench tick`): `scene_pressed` serves each shipped scene as `haptic-server run` does with
//! the device held at its motion's deepest point, `pressed_tick` holds the paper tier's probe
//! 2 mm into the generated objects up to 1 001 002 vertices (not yet measured with these
//! groups: see there). Two changes here and in the hierarchy cut work without changing a
//! result bit: the oriented boxes' tangent frames are computed once at the build instead of
//! at every box test, and only the proxies of tools that may be in use are reset each tick
//! (all 64 were).
//!
//! Grazing (tests/model/issue_16_sweep_and_area.rs): sliding at 0.1 m/s across the diagonal
//! between two triangles of a 12-triangle cube's face, around its edge, into its corner and
//! off it, and across a sliver prism's ridge, its sliver diagonal and off its end, in the
//! `paper` and `skeleton` tiers, every tick's force step stays within the server limiter's
//! `slew / rate` (5000 N/s: 5 N at 1 kHz, 0.5 N at 10 kHz; largest measured 3.0 N and 0.35 N)
//! and shrinks tenfold with the tick's travel (no jump).
//!
//! # Units and conventions
//!
//! SI: \[m\], \[m^2\], curvature \[1/m\]. Normals are outward unit vectors of the elastic
//! surface; the region's force acts along `-n_c` on the object.
//!
//! # Reference
//!
//! docs/model.md §3.1-3.2; C. Ericson, *Real-Time Collision Detection* (2005), §5.1.5, §5.1.9,
//! ch. 6; C. B. Zilles and J. K. Salisbury, "A constraint-based god-object method for haptic
//! display", IROS 1995; H. Morgenbesser and M. Srinivasan, "Force shading for haptic shape
//! perception", ASME DSC 58 (1996) (the interpolated normal).

use crate::math::{Iso3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::{BvhNearest, BvhWork, ElasticObject, TriangleBvh};

pub use crate::mesh::closest_point_on_triangle;

/// The rigid probe's shape, in the tool frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Probe {
    /// A sphere centred at the tool origin.
    Sphere {
        /// Radius \[m\].
        radius: Real,
    },
    /// A capsule: the points within `radius` of the segment from `-half_length` to
    /// `+half_length` along the tool's z axis.
    Capsule {
        /// Radius \[m\].
        radius: Real,
        /// Half length of the core segment, along tool z \[m\].
        half_length: Real,
    },
}

/// One rigid tool: its pose, its probe shape and its velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolState {
    /// Pose of the tool: maps tool coordinates into world coordinates.
    pub world_t_tool: Iso3,
    /// The probe's shape in the tool frame.
    pub probe: Probe,
    /// Linear velocity of the tool origin \[m/s\] (carried for damping effects; the quasi-static
    /// model does not use it).
    pub velocity: Vec3,
}

impl ToolState {
    /// Whether the pose is finite and the probe valid (a tool that is not is ignored).
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.world_t_tool
            .translation
            .vector
            .iter()
            .chain(self.world_t_tool.rotation.coords.iter())
            .all(|x| x.is_finite())
            && self.probe.is_valid()
    }

    /// Moves the tool (translation only, orientation unchanged) to `position` \[m\] after `dt`
    /// \[s\], with the finite-difference velocity (zero when `dt <= 0`). Allocation-free: the
    /// scripted fingers of a scene move this way on the servo thread and in headless runs.
    pub fn move_to(&mut self, position: [Real; 3], dt: Real) {
        let p = Vec3::new(position[0], position[1], position[2]);
        let old = self.world_t_tool.translation.vector;
        self.velocity = if dt > 0.0 {
            (p - old) / dt
        } else {
            Vec3::zeros()
        };
        self.world_t_tool.translation.vector = p;
    }
}

/// The probe's signed distance at a point and its geometry there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeDistance {
    /// Signed distance \[m\], negative inside the probe.
    pub distance: Real,
    /// Mean curvature of the probe surface at the nearest probe point \[1/m\]: `1/r` on a sphere
    /// or a capsule cap, `1/(2r)` on the capsule's cylinder.
    pub curvature: Real,
}

impl Probe {
    /// Whether the shape parameters are finite and positive (`half_length >= 0`).
    #[must_use]
    pub fn is_valid(&self) -> bool {
        match *self {
            Self::Sphere { radius } => radius.is_finite() && radius > 0.0,
            Self::Capsule {
                radius,
                half_length,
            } => {
                radius.is_finite() && radius > 0.0 && half_length.is_finite() && half_length >= 0.0
            }
        }
    }

    /// The probe radius `r` \[m\].
    #[must_use]
    pub fn radius(&self) -> Real {
        match *self {
            Self::Sphere { radius } | Self::Capsule { radius, .. } => radius,
        }
    }

    /// The probe's core in world coordinates: the segment's two ends (the same point twice for
    /// a sphere) \[m\].
    #[must_use]
    pub fn core(&self, world_t_tool: &Iso3) -> (Point3, Point3) {
        let c = Point3::from(world_t_tool.translation.vector);
        match *self {
            Self::Sphere { .. } => (c, c),
            Self::Capsule { half_length, .. } => {
                let z = world_t_tool.rotation * Vec3::z() * half_length;
                (c - z, c + z)
            }
        }
    }

    /// How far the probe reaches from `p` along the unit direction `dir` \[m\]: the largest
    /// `s >= 0` with `p + s dir` inside the probe (0 if the line misses it). For a contact point
    /// P on the rest surface and `dir = -n_c` this is the indentation depth of the probe
    /// below P. Analytic: the far root of the line against the sphere, or the largest far root
    /// against the capsule's two end spheres and its cylinder (where the cylinder's exit lies
    /// between the ends); the capsule is their union and convex. Allocation-free.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::contact::Probe;
    /// use deform_core::math::{Iso3, Point3, Vec3};
    /// let probe = Probe::Sphere { radius: 0.01 };
    /// let pose = Iso3::translation(0.0, 0.0, 0.008); // reaches 2 mm below the plane z = 0
    /// let reach = probe.reach(&pose, &Point3::origin(), &-Vec3::z());
    /// assert!((reach - 0.002).abs() < 1e-12);
    /// assert_eq!(probe.reach(&pose, &Point3::new(1.0, 0.0, 0.0), &-Vec3::z()), 0.0);
    /// ```
    #[must_use]
    pub fn reach(&self, world_t_tool: &Iso3, p: &Point3, dir: &Vec3) -> Real {
        let r = self.radius();
        let (c0, c1) = self.core(world_t_tool);
        let mut s = sphere_far_root(p, dir, &c0, r);
        if c0 != c1 {
            s = s
                .max(sphere_far_root(p, dir, &c1, r))
                .max(cylinder_far_root(p, dir, &c0, &c1, r));
        }
        if s.is_finite() { s.max(0.0) } else { 0.0 }
    }
    /// The point of the probe's core nearest to `p`: the sphere's centre, or the point of the
    /// capsule's core segment nearest to `p` \[m\].
    #[must_use]
    pub fn core_point(&self, world_t_tool: &Iso3, p: &Point3) -> Point3 {
        let c = Point3::from(world_t_tool.translation.vector);
        match *self {
            Self::Sphere { .. } => c,
            Self::Capsule { half_length, .. } => {
                let z = world_t_tool.rotation * Vec3::z();
                c + z * (p - c).dot(&z).clamp(-half_length, half_length)
            }
        }
    }

    /// Signed distance from `p` (world) to the probe at `world_t_tool`, and the probe curvature.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::contact::Probe;
    /// use deform_core::math::{Iso3, Point3};
    /// let probe = Probe::Sphere { radius: 0.01 };
    /// let d = probe.distance(&Iso3::identity(), &Point3::new(0.0, 0.0, 0.004));
    /// assert!((d.distance + 0.006).abs() < 1e-15);
    /// assert!((d.curvature - 100.0).abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn distance(&self, world_t_tool: &Iso3, p: &Point3) -> ProbeDistance {
        let c = Point3::from(world_t_tool.translation.vector);
        match *self {
            Self::Sphere { radius } => ProbeDistance {
                distance: (p - c).norm() - radius,
                curvature: 1.0 / radius,
            },
            Self::Capsule {
                radius,
                half_length,
            } => {
                let z = world_t_tool.rotation * Vec3::z();
                let t = (p - c).dot(&z);
                let (tc, curvature) = if t > half_length {
                    (half_length, 1.0 / radius)
                } else if t < -half_length {
                    (-half_length, 1.0 / radius)
                } else {
                    (t, 0.5 / radius)
                };
                let q = c + z * tc;
                ProbeDistance {
                    distance: (p - q).norm() - radius,
                    curvature,
                }
            }
        }
    }
}

/// The far root `s` of `|p + s dir - c| = r` (`-inf` if the line misses the sphere).
fn sphere_far_root(p: &Point3, dir: &Vec3, c: &Point3, r: Real) -> Real {
    let m = p - c;
    let a = dir.norm_squared();
    if a.is_nan() || a <= 0.0 {
        return Real::NEG_INFINITY;
    }
    let b = m.dot(dir) / a;
    let k = (m.norm_squared() - r * r) / a;
    let disc = b * b - k;
    if disc < 0.0 {
        return Real::NEG_INFINITY;
    }
    -b + disc.sqrt()
}

/// The far root of the line `p + s dir` against the cylinder of radius `r` around the segment
/// `c0 c1`, if its exit lies between the ends (`-inf` otherwise: an end sphere covers it).
fn cylinder_far_root(p: &Point3, dir: &Vec3, c0: &Point3, c1: &Point3, r: Real) -> Real {
    let axis = c1 - c0;
    let len2 = axis.norm_squared();
    if len2.is_nan() || len2 <= 0.0 {
        return Real::NEG_INFINITY;
    }
    let m = p - c0;
    // components perpendicular to the axis
    let dp = dir - axis * (dir.dot(&axis) / len2);
    let mp = m - axis * (m.dot(&axis) / len2);
    let a = dp.norm_squared();
    if a.is_nan() || a <= 1e-300 {
        return Real::NEG_INFINITY;
    }
    let b = mp.dot(&dp) / a;
    let k = (mp.norm_squared() - r * r) / a;
    let disc = b * b - k;
    if disc < 0.0 {
        return Real::NEG_INFINITY;
    }
    let s = -b + disc.sqrt();
    let t = (m + dir * s).dot(&axis) / len2;
    if (0.0..=1.0).contains(&t) {
        s
    } else {
        Real::NEG_INFINITY
    }
}

/// Why a contact tracker could not be built.
///
/// The surface itself needs no check here: [`ElasticObject::new`] only accepts a validated
/// [`TriMesh`](crate::mesh::TriMesh) (finite positions, indices in range, closed and manifold,
/// no zero-area triangle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ContactTrackerBuildError {
    /// `max_regions` is 0 or above `u16::MAX`. Fix: pass 1..=65535.
    #[error("max_regions must be in 1..=65535")]
    BadCapacity,
}

/// One tracked contact region (see the module docs for the definitions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRegion {
    /// Identity, stable while the region lives; never reused by a tracker.
    pub id: u32,
    /// Storage slot in `0..max_regions`, stable while the region lives (index per-region state
    /// by it).
    pub slot: u16,
    /// Index of the tool that makes this contact.
    pub tool: u16,
    /// Equivalent contact point P on the rest surface \[m\].
    pub point: Point3,
    /// Region normal `n_c` (outward).
    pub normal: UnitVec3,
    /// Depth `d` \[m\], > 0.
    pub depth: Real,
    /// Contact area `A_c` \[m^2\].
    pub area: Real,
    /// Equivalent radius `a_c` \[m\].
    pub radius: Real,
    /// Probe mean curvature at the probe point nearest to P \[1/m\].
    pub probe_curvature: Real,
    /// The vertex of P's face nearest to P (the largest barycentric weight).
    pub deepest_vertex: u32,
    /// The triangle of the rest surface that contains P.
    pub face: u32,
    /// The vertices of that triangle.
    pub face_vertices: [u32; 3],
    /// Barycentric coordinates of P in that triangle (they sum to 1).
    pub face_weights: [Real; 3],
    /// Whether the region comes from the proxy: the probe's centre is behind the surface it
    /// entered (module docs).
    pub held: bool,
    /// True in the update that created the region.
    pub created: bool,
}

/// Per-update counters of the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactEvents {
    /// Regions created in this update.
    pub created: u16,
    /// Regions released in this update.
    pub released: u16,
    /// Regions dropped because `max_regions` regions already existed (and valid tools beyond
    /// the tracker's [`MAX_TRACKED_TOOLS`], which are not looked at).
    pub dropped: u16,
}

/// Most tools one tracker looks at; further tools are counted in [`ContactEvents::dropped`].
pub const MAX_TRACKED_TOOLS: usize = 64;
/// Most pieces a capsule's core is queried in.
const CAPSULE_PIECES: usize = 8;
/// Faces turned by more than this angle (cos 45 deg) meet at a crease.
const CREASE_COS: Real = std::f64::consts::FRAC_1_SQRT_2;
/// Candidates of one tick: one per capsule piece and one per tool for a shared patch.
const MAX_CANDIDATES: usize = MAX_TRACKED_TOOLS * (CAPSULE_PIECES + 1);
const NONE: u32 = u32::MAX;

/// The proxy state of one tool (module docs).
#[derive(Debug, Clone, Copy, Default)]
struct Proxy {
    /// The centre of the previous tick, if the tool was valid then.
    last: Option<Point3>,
    /// While held: the outward normal of the face the held point is on, and the point (a
    /// point of a face facing the entry side: the next tick's search starts within its
    /// distance).
    held: Option<(Vec3, Point3)>,
    /// How far the centre moved in this tick \[m\].
    moved: Real,
    /// A lower bound of the last centre's distance to the surface \[m\] (0: unknown): a
    /// centre that moved less than this cannot have crossed the surface.
    clearance: Real,
}

/// The discs `(P, a_c)` of a region's candidates: what the next update's regions overlap.
#[derive(Debug, Clone, Copy)]
struct Footprint {
    discs: [(Point3, Real); CAPSULE_PIECES + 1],
    len: usize,
}

impl Default for Footprint {
    fn default() -> Self {
        Self {
            discs: [(Point3::origin(), 0.0); CAPSULE_PIECES + 1],
            len: 0,
        }
    }
}

/// One contact candidate of a tick, measured.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    tool: u16,
    near: BvhNearest,
    normal: UnitVec3,
    depth: Real,
    area: Real,
    radius: Real,
    probe_curvature: Real,
    held: bool,
    /// The vertices of the face.
    vertices: [u32; 3],
    /// Representative of its patch (an index into the candidates; itself for a region).
    group: u32,
    /// The region of `next_regions` it became, or NONE.
    region: u32,
}

/// Detects and tracks contact regions from the surface's triangles; every buffer is sized in
/// [`ContactTracker::new`], so [`ContactTracker::update`] allocates nothing.
#[derive(Debug, Clone)]
pub struct ContactTracker {
    bvh: TriangleBvh,
    /// Per triangle corner: the vertex index (the object's vertex normal) or `V + i`
    /// (`split_normals[i]`, a crease corner).
    corner_normal: Vec<[u32; 3]>,
    split_normals: Vec<UnitVec3>,
    /// Per triangle, bit k: the side from corner k to corner k+1 is a crease.
    crease_side: Vec<u8>,
    mean_edge: Real,
    bbox_diagonal: Real,
    vertex_count: usize,
    proxies: Vec<Proxy>,
    /// Proxies at and beyond this index are `Proxy::default()`.
    live_proxies: usize,
    candidates: Vec<Candidate>,
    regions: Vec<ContactRegion>,
    next_regions: Vec<ContactRegion>,
    slot_used: Vec<bool>,
    footprints: Vec<Footprint>,
    next_footprints: Vec<Footprint>,
    next_id: u32,
    work: BvhWork,
}

impl ContactTracker {
    /// Builds a tracker over the surface of `object` for at most `max_regions` simultaneous
    /// regions: the bounding-volume hierarchy of its triangles, the crease-aware corner
    /// normals, the mean side length (the floor of the equivalent radius) and the scratch of
    /// [`update`](Self::update). O(T log T); the positions, vertex normals and curvatures are
    /// read from the object at every update.
    ///
    /// # Errors
    ///
    /// [`ContactTrackerBuildError::BadCapacity`] for `max_regions` outside 1..=65535.
    pub fn new(
        object: &ElasticObject,
        max_regions: usize,
    ) -> Result<Self, ContactTrackerBuildError> {
        if max_regions == 0 || max_regions > u16::MAX as usize {
            return Err(ContactTrackerBuildError::BadCapacity);
        }
        let mesh = object.mesh();
        let (positions, triangles) = (mesh.positions(), mesh.triangles());
        let n = object.vertex_count();
        let face_normals: Vec<Vec3> = (0..triangles.len())
            .map(|f| face_cross(positions, triangles, f as u32))
            .collect();
        let unit: Vec<Vec3> = face_normals
            .iter()
            .map(|v| v.try_normalize(0.0).unwrap_or_else(Vec3::z))
            .collect(); // rt-ok: sized once in new
        let (offsets, incident) = triangle_incidence(n, triangles);
        let mut corner_normal = Vec::with_capacity(triangles.len());
        let mut split_normals = Vec::new(); // rt-ok: sized once in new
        for (f, tri) in triangles.iter().enumerate() {
            let nf = unit[f];
            let mut corners = *tri;
            for (k, &v) in tri.iter().enumerate() {
                let fan = &incident[offsets[v as usize] as usize..offsets[v as usize + 1] as usize];
                let crease = fan.iter().any(|&g| unit[g as usize].dot(&nf) < CREASE_COS);
                if crease {
                    let sum: Vec3 = fan
                        .iter()
                        .filter(|&&g| unit[g as usize].dot(&nf) >= CREASE_COS)
                        .map(|&g| face_normals[g as usize])
                        .sum();
                    corners[k] = (n + split_normals.len()) as u32;
                    let normal = sum.try_normalize(0.0).unwrap_or(nf);
                    split_normals.push(UnitVec3::new_unchecked(normal));
                }
            }
            corner_normal.push(corners);
        }
        let crease_side = mesh
            .triangle_edges()
            .iter()
            .enumerate()
            .map(|(f, edges)| {
                let mut bits = 0u8;
                for (k, &e) in edges.iter().enumerate() {
                    let [t0, t1] = mesh.edge_triangles()[e as usize];
                    let other = if t0 as usize == f { t1 } else { t0 };
                    if unit[other as usize].dot(&unit[f]) < CREASE_COS {
                        bits |= 1 << k;
                    }
                }
                bits
            })
            .collect();
        Ok(Self {
            bvh: TriangleBvh::new(positions, triangles),
            corner_normal,
            split_normals,
            crease_side,
            mean_edge: mean_side_length(positions, triangles),
            bbox_diagonal: object.bbox_diagonal(),
            vertex_count: n,
            proxies: vec![Proxy::default(); MAX_TRACKED_TOOLS], // rt-ok: sized once in new
            live_proxies: 0,
            candidates: Vec::with_capacity(MAX_CANDIDATES),
            regions: Vec::with_capacity(max_regions),
            next_regions: Vec::with_capacity(max_regions),
            slot_used: vec![false; max_regions], // rt-ok: sized once in new
            footprints: vec![Footprint::default(); max_regions], // rt-ok: sized once in new
            next_footprints: vec![Footprint::default(); max_regions], // rt-ok: sized once in new
            next_id: 0,
            work: BvhWork::default(),
        })
    }

    /// The tracked regions in formation order (oldest first).
    #[must_use]
    pub fn regions(&self) -> &[ContactRegion] {
        &self.regions
    }

    /// Mean edge length of the mesh \[m\] (the floor of the equivalent radius), averaged over
    /// the triangles' sides.
    #[must_use]
    pub fn mean_edge_length(&self) -> Real {
        self.mean_edge
    }

    /// The boxes and triangles the latest [`update`](Self::update) visited (module docs,
    /// "Cost"): bounded independently of the mesh size.
    #[must_use]
    pub fn work(&self) -> BvhWork {
        self.work
    }

    /// The bounding-volume hierarchy of the surface.
    #[must_use]
    pub fn bvh(&self) -> &TriangleBvh {
        &self.bvh
    }

    /// Whether tool `tool` is held by its proxy (its centre is behind the surface it entered).
    #[must_use]
    pub fn is_held(&self, tool: usize) -> bool {
        self.proxies.get(tool).is_some_and(|p| p.held.is_some())
    }

    /// Forgets every region and every tool's proxy (the regions are released without events).
    pub fn clear(&mut self) {
        self.regions.clear();
        self.candidates.clear();
        self.slot_used.iter_mut().for_each(|s| *s = false);
        self.proxies.iter_mut().for_each(|p| *p = Proxy::default());
        self.live_proxies = 0;
    }

    /// Detects the contacts of `tools` with the surface of `object` (the object the tracker
    /// was built over) and updates the tracked regions: proxies and queries per tool, the
    /// patches of each tool, the identities against the previous regions, the new regions.
    ///
    /// Tools with an invalid probe or a non-finite pose are ignored (and their proxy
    /// forgotten). An object with another vertex or triangle count than the tracker's is not
    /// looked at: the tracker forgets its regions and reports no event. Allocation-free.
    pub fn update(&mut self, object: &ElasticObject, tools: &[ToolState]) -> ContactEvents {
        self.work = BvhWork::default();
        if !self.fits(object) {
            self.clear();
            return ContactEvents::default();
        }
        let mut events = ContactEvents::default();
        self.candidates.clear();
        for (t, tool) in tools.iter().enumerate() {
            if !tool.is_valid() {
                if let Some(p) = self.proxies.get_mut(t) {
                    *p = Proxy::default();
                }
                continue;
            }
            if t >= MAX_TRACKED_TOOLS {
                events.dropped = events.dropped.saturating_add(1);
                continue;
            }
            self.detect_tool(object, t, tool);
        }
        // the proxies of tools beyond this tick's are forgotten: only those that may be in use
        // (not all 64, 7 KB, every tick)
        let live = tools.len().min(MAX_TRACKED_TOOLS);
        if self.live_proxies > live {
            self.proxies[live..self.live_proxies]
                .iter_mut()
                .for_each(|p| *p = Proxy::default());
        }
        self.live_proxies = live;
        self.group_patches();
        events.released = self.match_previous();
        let (created, dropped) = self.create_new();
        events.created = created;
        events.dropped = events.dropped.saturating_add(dropped);
        std::mem::swap(&mut self.regions, &mut self.next_regions);
        std::mem::swap(&mut self.footprints, &mut self.next_footprints);
        events
    }

    /// The overlap of the previous region in `slot` (its footprint widened by `moved`) with the
    /// patch whose representative is candidate `rep`: the summed lens areas of their discs.
    fn overlap(&self, slot: usize, moved: Real, rep: usize) -> Real {
        let fp = &self.footprints[slot];
        let mut sum = 0.0;
        for c in self.candidates.iter().filter(|c| c.group as usize == rep) {
            for &(p, a) in &fp.discs[..fp.len] {
                sum += lens_area((p - c.near.point).norm(), a + moved, c.radius);
            }
        }
        sum
    }

    /// Stores the discs of the patch whose representative is `rep` as the footprint of `slot`
    /// for the next update.
    fn remember_footprint(&mut self, slot: usize, rep: usize) {
        let mut fp = Footprint::default();
        for c in self.candidates.iter().filter(|c| c.group as usize == rep) {
            if fp.len < fp.discs.len() {
                fp.discs[fp.len] = (c.near.point, c.radius);
                fp.len += 1;
            }
        }
        self.next_footprints[slot] = fp;
    }

    /// Whether `object` has the vertex and triangle counts the tracker was built for.
    fn fits(&self, object: &ElasticObject) -> bool {
        object.vertex_count() == self.vertex_count
            && object.mesh().triangle_count() == self.bvh.triangle_count()
    }

    /// The proxy and the queries of tool `t`: its candidates, measured.
    fn detect_tool(&mut self, object: &ElasticObject, t: usize, tool: &ToolState) {
        let (positions, triangles) = (object.positions(), object.mesh().triangles());
        let centre = Point3::from(tool.world_t_tool.translation.vector);
        let mut proxy = self.proxies[t];
        proxy.moved = proxy.last.map_or(0.0, |p| (centre - p).norm());
        // the sweep: did the centre's path cross the surface inwards since the last tick?
        if proxy.held.is_none()
            && let Some(last) = proxy.last
            && proxy.moved >= proxy.clearance
            && let Some(x) =
                self.bvh
                    .first_crossing(positions, triangles, &last, &centre, &mut self.work)
        {
            let nf = face_cross(positions, triangles, x.face);
            if (centre - last).dot(&nf) < 0.0 {
                proxy.held = Some((nf, x.point));
            }
        }
        if let Some((entry, point)) = proxy.held {
            proxy.held = None;
            // the held point of the last tick (or the crossing) faces the entry side: the
            // nearest such point is no farther
            let within = (centre - point).norm() * (1.0 + 1e-9) + 1e-12 * self.bbox_diagonal;
            if let Some(near) = self.bvh.nearest(
                positions,
                triangles,
                &centre,
                &centre,
                within,
                Some(&entry),
                &mut self.work,
            ) {
                let nf = face_cross(positions, triangles, near.face);
                if (centre - near.point).dot(&nf) < 0.0 {
                    proxy.held = Some((nf, near.point));
                    self.push_candidate(object, t, tool, near, true);
                }
            }
        }
        proxy.last = Some(centre);
        proxy.clearance = 0.0;
        self.proxies[t] = proxy;
        if proxy.held.is_some() {
            return;
        }
        let r = tool.probe.radius();
        let (c0, c1) = tool.probe.core(&tool.world_t_tool);
        let pieces = if c0 == c1 {
            1
        } else {
            ((c1 - c0).norm() / r)
                .ceil()
                .clamp(1.0, CAPSULE_PIECES as Real) as usize
        };
        // warm start: the face of this tool's previous region bounds the search (a sphere
        // that stays in contact finds its face again without leaving the path to it)
        let mut within = r;
        if pieces == 1
            && let Some(prev) = self.regions.iter().find(|g| g.tool as usize == t)
        {
            let [a, b, c] = triangles[prev.face as usize].map(|v| positions[v as usize]);
            let d = (closest_point_on_triangle(&c0, &a, &b, &c) - c0).norm();
            within = within.min(d * (1.0 + 1e-9) + 1e-12 * r);
        }
        let first = self.candidates.len();
        let mut clearance = within;
        for i in 0..pieces {
            let (s0, s1) = (i as Real / pieces as Real, (i + 1) as Real / pieces as Real);
            let (a0, a1) = (c0 + (c1 - c0) * s0, c0 + (c1 - c0) * s1);
            if let Some(near) =
                self.bvh
                    .nearest(positions, triangles, &a0, &a1, within, None, &mut self.work)
            {
                clearance = clearance.min(near.distance);
                self.push_candidate(object, t, tool, near, false);
            }
        }
        // the centre lies on the core: no nearer to the surface than its nearest piece
        self.proxies[t].clearance = clearance;
        if self.candidates.len() > first + 1 {
            self.centre_shared_patch(object, t, tool, first);
        }
    }

    /// A capsule whose pieces tie for the nearest distance (lying along the surface): the
    /// patch's point is the surface point nearest to the middle of the tied core stretch, not
    /// the end that a tie would pick. Replaces the nearest of the candidates `first..`.
    fn centre_shared_patch(
        &mut self,
        object: &ElasticObject,
        t: usize,
        tool: &ToolState,
        first: usize,
    ) {
        let (positions, triangles) = (object.positions(), object.mesh().triangles());
        let r = tool.probe.radius();
        let (c0, c1) = tool.probe.core(&tool.world_t_tool);
        let axis = c1 - c0;
        let len2 = axis.norm_squared();
        let nearest = self.candidates[first..]
            .iter()
            .map(|c| c.near.distance)
            .fold(Real::INFINITY, Real::min);
        let tol = 0.05 * (r - nearest).max(0.0) + 1e-9 * r;
        let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
        let mut best = first;
        for (i, c) in self.candidates.iter().enumerate().skip(first) {
            if c.near.distance <= nearest + tol {
                let s = (c.near.core - c0).dot(&axis) / len2;
                lo = lo.min(s);
                hi = hi.max(s);
            }
            if c.near.distance < self.candidates[best].near.distance {
                best = i;
            }
        }
        if hi.is_nan() || hi <= lo {
            return;
        }
        let mid = c0 + axis * (0.5 * (lo + hi));
        if let Some(near) =
            self.bvh
                .nearest(positions, triangles, &mid, &mid, r, None, &mut self.work)
            && let Some(c) = self.measure(object, tool, near, false)
        {
            self.candidates[best] = Candidate {
                tool: t as u16,
                ..c
            };
        }
    }

    /// Measures a nearest point of tool `t` and keeps it if it has a positive depth.
    fn push_candidate(
        &mut self,
        object: &ElasticObject,
        t: usize,
        tool: &ToolState,
        near: BvhNearest,
        held: bool,
    ) {
        if self.candidates.len() >= MAX_CANDIDATES {
            return;
        }
        if let Some(c) = self.measure(object, tool, near, held) {
            self.candidates.push(Candidate {
                tool: t as u16,
                ..c
            });
        }
    }

    /// n_c, d, A_c, a_c and the probe curvature at a nearest point (module docs); `None` when
    /// the depth is not positive or a value is not finite.
    fn measure(
        &self,
        object: &ElasticObject,
        tool: &ToolState,
        near: BvhNearest,
        held: bool,
    ) -> Option<Candidate> {
        let (positions, triangles) = (object.positions(), object.mesh().triangles());
        let f = near.face as usize;
        let w = near.weights;
        let corners = self.corner_normal[f];
        let mut ns = Vec3::zeros();
        for k in 0..3 {
            ns += self.corner(object, corners[k]).into_inner() * w[k];
        }
        let nf = face_cross(positions, triangles, near.face);
        let ns = ns.try_normalize(1e-12).or_else(|| nf.try_normalize(0.0))?;
        let r = tool.probe.radius();
        let gap = near.core - near.point;
        let normal = match self.crease_outside(object, near.face, &w) {
            Some(outside) if gap.norm() > 1e-9 * r => {
                let sign = if gap.dot(&outside) >= 0.0 { 1.0 } else { -1.0 };
                gap.normalize() * sign
            }
            _ => ns,
        };
        let depth = tool
            .probe
            .reach(&tool.world_t_tool, &near.point, &(-normal));
        if !(depth > 0.0 && depth.is_finite()) {
            return None;
        }
        // mean curvature at P: the vertices' interpolated, 0 at crease corners
        let tri = triangles[f];
        let mut h = 0.0;
        for k in 0..3 {
            if (corners[k] as usize) < self.vertex_count {
                h += w[k] * object.mean_curvature()[tri[k] as usize];
            }
        }
        let area = probe_section_area(tool, &near.point, &normal, depth, h);
        let radius = (area / std::f64::consts::PI)
            .sqrt()
            .max(self.mean_edge.min(r));
        let probe_curvature = tool
            .probe
            .distance(&tool.world_t_tool, &near.point)
            .curvature;
        let finite = near
            .point
            .iter()
            .chain(normal.iter())
            .all(|x| x.is_finite())
            && area.is_finite()
            && radius.is_finite();
        finite.then_some(Candidate {
            tool: 0,
            near,
            normal: UnitVec3::new_unchecked(normal),
            depth,
            area,
            radius,
            probe_curvature,
            held,
            vertices: tri,
            group: NONE,
            region: NONE,
        })
    }

    /// The corner normal with pool index `i` (module docs).
    fn corner(&self, object: &ElasticObject, i: u32) -> UnitVec3 {
        let i = i as usize;
        if i < self.vertex_count {
            object.normals()[i]
        } else {
            self.split_normals[i - self.vertex_count]
        }
    }

    /// For a point with barycentric weights `w` in face `f` on a crease side or at a crease
    /// corner: a direction that points out of the object there (the sum of the side's two unit
    /// face normals; at a corner, the vertex normal). `None` elsewhere. A core point `q` off the
    /// surface is outside when `(q - P)` has a positive component along it: the outer Voronoi
    /// region of a convex crease is the wedge (cone) of its faces' normals, all of them within
    /// 90 degrees of their sum, while `q` can lie behind the plane of one face (a ridge whose
    /// faces turn by more than 90 degrees), so one face's normal cannot decide.
    fn crease_outside(&self, object: &ElasticObject, f: u32, w: &[Real; 3]) -> Option<Vec3> {
        let fu = f as usize;
        let zeros = w.iter().filter(|x| **x <= 0.0).count();
        match zeros {
            1 => {
                // on the side opposite the corner k with w_k = 0: from corner k+1 to k+2
                let k = w.iter().position(|x| *x <= 0.0).unwrap_or(0);
                let side = (k + 1) % 3;
                if self.crease_side[fu] & (1 << side) == 0 {
                    return None;
                }
                let mesh = object.mesh();
                let e = mesh.triangle_edges()[fu][side] as usize;
                let [t0, t1] = mesh.edge_triangles()[e];
                let (positions, triangles) = (mesh.positions(), mesh.triangles());
                let unit = |t: u32| {
                    face_cross(positions, triangles, t)
                        .try_normalize(0.0)
                        .unwrap_or_else(Vec3::zeros)
                };
                Some(unit(t0) + unit(t1))
            }
            2 => {
                let m = w.iter().position(|x| *x > 0.0).unwrap_or(0);
                (self.corner_normal[fu][m] as usize >= self.vertex_count).then(|| {
                    let v = object.mesh().triangles()[fu][m] as usize;
                    object.normals()[v].into_inner()
                })
            }
            _ => None,
        }
    }

    /// Groups the candidates of each tool into patches: the same face or overlapping discs
    /// `(P, a_c)`; each patch's representative is its nearest candidate.
    fn group_patches(&mut self) {
        let n = self.candidates.len();
        for i in 0..n {
            self.candidates[i].group = i as u32;
        }
        for i in 0..n {
            for j in 0..i {
                let (a, b) = (&self.candidates[i], &self.candidates[j]);
                let overlap = a.tool == b.tool
                    && (a.near.face == b.near.face
                        || (a.near.point - b.near.point).norm() < a.radius + b.radius);
                if overlap {
                    let (gi, gj) = (self.root(i), self.root(j));
                    if gi != gj {
                        // the nearer representative wins (ties: the earlier)
                        let (keep, drop) = if self.candidates[gi].near.distance
                            < self.candidates[gj].near.distance
                        {
                            (gi, gj)
                        } else {
                            (gj, gi)
                        };
                        self.candidates[drop].group = keep as u32;
                    }
                }
            }
        }
        for i in 0..n {
            let g = self.root(i);
            self.candidates[i].group = g as u32;
        }
    }

    /// The representative of candidate `i`'s group.
    fn root(&self, mut i: usize) -> usize {
        while self.candidates[i].group as usize != i {
            i = self.candidates[i].group as usize;
        }
        i
    }

    /// The previous regions, oldest first, claim the representative of the same tool whose
    /// disc overlaps theirs most (module docs) into `next_regions`. Returns how many previous
    /// regions claimed none (released; their slots are freed).
    fn match_previous(&mut self) -> u16 {
        self.next_regions.clear();
        let mut released = 0;
        for r in 0..self.regions.len() {
            let prev = self.regions[r];
            let moved = self
                .proxies
                .get(prev.tool as usize)
                .map_or(0.0, |p| p.moved);
            let mut best = NONE;
            let mut best_overlap = 0.0;
            for (c, cand) in self.candidates.iter().enumerate() {
                if cand.group as usize != c || cand.region != NONE || cand.tool != prev.tool {
                    continue;
                }
                let o = self.overlap(prev.slot as usize, moved, c);
                if o > best_overlap {
                    best = c as u32;
                    best_overlap = o;
                }
            }
            if best == NONE {
                self.slot_used[prev.slot as usize] = false;
                released += 1;
            } else {
                self.candidates[best as usize].region = self.next_regions.len() as u32;
                let region = region_from(&self.candidates[best as usize], inherited(prev));
                self.remember_footprint(prev.slot as usize, best as usize);
                self.next_regions.push(region);
            }
        }
        released
    }

    /// Every unclaimed representative becomes a new region in the first free slot, appended
    /// in discovery order. Returns `(created, dropped)`: dropped ones found no free slot.
    fn create_new(&mut self) -> (u16, u16) {
        let (mut created, mut dropped) = (0u16, 0u16);
        for c in 0..self.candidates.len() {
            let cand = self.candidates[c];
            if cand.group as usize != c || cand.region != NONE {
                continue;
            }
            let Some(slot) = self.slot_used.iter().position(|u| !*u) else {
                dropped = dropped.saturating_add(1);
                continue;
            };
            self.slot_used[slot] = true;
            self.candidates[c].region = self.next_regions.len() as u32;
            let identity = Identity {
                id: self.next_id,
                slot: slot as u16,
                created: true,
            };
            self.next_regions.push(region_from(&cand, identity));
            self.remember_footprint(slot, c);
            self.next_id = self.next_id.wrapping_add(1);
            created = created.saturating_add(1);
        }
        (created, dropped)
    }
}

/// What a region keeps from its predecessor.
#[derive(Debug, Clone, Copy)]
struct Identity {
    id: u32,
    slot: u16,
    created: bool,
}

/// The identity a previous region hands on.
fn inherited(prev: ContactRegion) -> Identity {
    Identity {
        id: prev.id,
        slot: prev.slot,
        created: false,
    }
}

/// The region of a measured representative with the given identity.
fn region_from(c: &Candidate, identity: Identity) -> ContactRegion {
    let w = c.near.weights;
    let mut k = 0;
    for i in 1..3 {
        if w[i] > w[k] {
            k = i;
        }
    }
    ContactRegion {
        id: identity.id,
        slot: identity.slot,
        tool: c.tool,
        point: c.near.point,
        normal: c.normal,
        depth: c.depth,
        area: c.area,
        radius: c.radius,
        probe_curvature: c.probe_curvature,
        deepest_vertex: c.vertices[k],
        face: c.near.face,
        face_vertices: c.vertices,
        face_weights: w,
        held: c.held,
        created: identity.created,
    }
}

/// Area of the intersection of two discs of radii `r1`, `r2` whose centres are `d` apart
/// \[m^2\] (0 when they do not overlap).
fn lens_area(d: Real, r1: Real, r2: Real) -> Real {
    use std::f64::consts::PI;
    if !(d.is_finite() && r1 > 0.0 && r2 > 0.0) || d >= r1 + r2 {
        return 0.0;
    }
    let (small, large) = (r1.min(r2), r1.max(r2));
    if d <= large - small {
        return PI * small * small;
    }
    let a1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))
        .clamp(-1.0, 1.0)
        .acos();
    let a2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))
        .clamp(-1.0, 1.0)
        .acos();
    let k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2);
    r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * k.max(0.0).sqrt()
}

/// The probe's cross-section by the surface near P \[m^2\] (module docs, `A_c`): `n` the
/// region normal, `d` the depth, `h` the mean curvature at P \[1/m\].
fn probe_section_area(tool: &ToolState, p: &Point3, n: &Vec3, d: Real, h: Real) -> Real {
    use std::f64::consts::PI;
    let r = tool.probe.radius();
    let (c0, c1) = tool.probe.core(&tool.world_t_tool);
    if c0 == c1 {
        // the circle where the probe meets the osculating sphere of radius 1/h
        let kappa = h.max(-0.5 / r);
        let flat = (2.0 * r * d - d * d).max(0.0);
        if kappa.abs() * r < 1e-9 {
            return PI * flat;
        }
        let big = 1.0 / kappa;
        let dist = r + big - d;
        if dist.is_nan() || dist.abs() <= 1e-12 * r {
            return PI * flat;
        }
        let x = (dist * dist + r * r - big * big) / (2.0 * dist);
        return PI * (r * r - x * x).max(0.0);
    }
    capsule_plane_section(&c0, &c1, r, p, n)
}

/// The exact area of the section of the capsule (core `c0 c1`, radius `r`) by the plane
/// through `p` with unit normal `n` \[m^2\]: the plane's points within `r` of the core. They
/// split into those whose nearest core point is inside the segment (the infinite cylinder's
/// section, an ellipse, between the two lines where the ends' planes normal to the axis cut
/// the plane) and those nearest an end (that end ball's disc, beyond its line):
///
/// ```text
/// u = (c1 - c0)/|c1 - c0|, k = u.n, c = |u - (u.n) n| = sqrt(1 - k^2), h(s) = (c0 - p).n + k s
/// cylinder:  int_0^{2L} 2 sqrt(r^2 - h(s)^2/c^2) ds / c   = (F(g1) - F(g0)) / k,
///            g = h/c clipped to [-r, r], F(g) = g sqrt(r^2 - g^2) + r^2 asin(g/r)
///            (k -> 0: 2L 2 sqrt(r^2 - g^2) / c; c -> 0: pi r^2 if the plane crosses the core)
/// end i:     the disc rho_i^2 = r^2 - h_i^2 minus its segment beyond the line at the in-plane
///            distance delta_i = h_i (n.u_i)/c from its centre, u_i the axis pointing into the
///            core (u_0 = u, u_1 = -u)
/// ```
///
/// Flat on the plane (`k = 0`) this is the stadium `4 L rho + pi rho^2`; end-on (`c = 0`) the
/// nearer end's disc. Allocation-free; 0 when the plane misses the capsule.
fn capsule_plane_section(c0: &Point3, c1: &Point3, r: Real, p: &Point3, n: &Vec3) -> Real {
    use std::f64::consts::PI;
    let axis = c1 - c0;
    let len = axis.norm();
    let (h0, h1) = ((c0 - p).dot(n), (c1 - p).dot(n));
    let disc = |h: Real| (r * r - h * h).max(0.0);
    if len.is_nan() || len <= 1e-12 * r {
        return PI * disc(h0.abs().min(h1.abs()));
    }
    let u = axis / len;
    let k = u.dot(n);
    let c = (1.0 - k * k).max(0.0).sqrt();
    if c < 1e-9 {
        // end-on: the plane normal to the axis crosses the cylinder or only an end ball
        return if h0 * h1 <= 0.0 {
            PI * r * r
        } else {
            PI * disc(h0.abs().min(h1.abs()))
        };
    }
    // the cylinder's section between the ends' lines
    let f = |g: Real| {
        let g = g.clamp(-r, r);
        g * (r * r - g * g).max(0.0).sqrt() + r * r * (g / r).asin()
    };
    let (g0, g1) = (h0 / c, h1 / c);
    let cylinder = if (g1 - g0).abs() < 1e-6 * r {
        let g = 0.5 * (g0 + g1);
        len * 2.0 * (r * r - g * g).max(0.0).sqrt() / c
    } else {
        (f(g1) - f(g0)) / k
    };
    // each end ball's disc beyond its end's line: the disc of radius rho less the segment of
    // it on the core's side of the line at distance delta (the segment beyond delta)
    let cap = |h: Real, towards: Real| {
        let rho2 = disc(h);
        if rho2 <= 0.0 {
            return 0.0;
        }
        let rho = rho2.sqrt();
        let delta = (h * towards / c).clamp(-rho, rho);
        let segment = rho2 * (delta / rho).acos() - delta * (rho2 - delta * delta).max(0.0).sqrt();
        (PI * rho2 - segment).max(0.0)
    };
    cylinder.max(0.0) + cap(h0, k) + cap(h1, -k)
}

/// The (unnormalised, outward) cross product of face `f`'s sides: twice its area along its
/// normal.
fn face_cross(positions: &[Point3], triangles: &[[u32; 3]], f: u32) -> Vec3 {
    let [a, b, c] = triangles[f as usize].map(|v| positions[v as usize]);
    (b - a).cross(&(c - a))
}
/// The triangles incident to every vertex (CSR: `offsets` with `n + 1` entries, the triangle
/// indices of vertex `v` ascending in `of[offsets[v]..offsets[v + 1]]`).
fn triangle_incidence(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; n + 1]; // rt-ok: sized once in new
    for t in triangles {
        for &v in t {
            offsets[v as usize + 1] += 1;
        }
    }
    for v in 0..n {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut of = vec![0u32; offsets[n] as usize]; // rt-ok: sized once in new
    for (i, t) in triangles.iter().enumerate() {
        for &v in t {
            of[fill[v as usize] as usize] = i as u32;
            fill[v as usize] += 1;
        }
    }
    (offsets, of)
}

/// The mean length of the triangles' sides \[m\] (each edge of a closed mesh counted twice,
/// summed in triangle order: the floor of the equivalent radius). Mathematically
/// [`ElasticObject::mean_edge_length`]; kept in this summation order so that the radii, and
/// every force calibrated from them, keep their bits.
fn mean_side_length(positions: &[Point3], triangles: &[[u32; 3]]) -> Real {
    if triangles.is_empty() {
        return 0.0;
    }
    let mut sum = 0.0;
    for t in triangles {
        for k in 0..3 {
            sum += (positions[t[k] as usize] - positions[t[(k + 1) % 3] as usize]).norm();
        }
    }
    sum / (3 * triangles.len()) as Real
}
