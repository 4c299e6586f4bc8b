//! Contact detection, contact regions and their tracking over time (docs/model.md §3.1-3.2).
//!
//! # Model
//!
//! The rigid tool is an analytic probe (a sphere, or a capsule along the tool's z axis) at the
//! pose `world_T_tool`. Every surface vertex of the elastic object is tested against the probe's
//! signed distance function (SDF, negative inside the probe) \[our choice, §3.1\]:
//!
//! ```text
//! sphere:   phi(x) = |x - c| - r                         c = world_T_tool * 0
//! capsule:  phi(x) = |x - q(x)| - r,  q(x) = closest point of the segment
//!           c +- h z (z = world_T_tool * e_z) to x
//! vertex v is in contact with tool t  <=>  phi_t(x_v) < 0,  penetration p_v = -phi_t(x_v)
//! (a vertex inside several probes belongs to the deepest one)
//! ```
//!
//! The vertices are tested at their rest positions: the force law's depth is the indentation of
//! the undeformed surface (the Hertz definition), and a region's own dent must not push its
//! vertices out of the probe [our choice; the sequential geometry update of §3.8 enters through
//! the anchors' positions, see `model`].
//!
//! A contact **region** is a connected component, over mesh edges, of in-contact vertices of one
//! tool. For region R with vertex areas w_v, normals n_v, positions x_v (§3.2, \[our choice\]):
//!
//! ```text
//! A_c = sum w_v                                   contact area [m^2]
//! a_c = max( sqrt(A_c / pi), mean edge length )   equivalent radius [m]
//! P   = point of the rest surface nearest to the probe's core point (sphere centre; capsule:
//!       the core-segment point nearest the centroid x_c = sum w_v p_v x_v / sum w_v p_v),
//!       searched over the triangles incident to the region's vertices
//! n_c = vertex normals interpolated barycentrically at P      region normal (outward)
//! d   = max( max_v p_v (n_v . n_c),  reach of the probe from P along -n_c )     depth [m]
//!       (d <= 0: the region is released; the reach - the penetration of the rigid object
//!        along -n_c at P - stays right when the probe sinks deeper than its radius, where the
//!        vertex penetrations saturate)
//! ```
//!
//! P and n_c differ from docs/model.md §3.2 (P nearest to the area-weighted centroid, n_c
//! the area-weighted normal) \[our choice, measured\]: on the paper's ring a 10 mm sphere
//! pressed 2 mm touches only one row of vertices along the ring (9 mm apart), so the centroid
//! of §3.2 stays on that row while the probe slides, and P and the force direction stick to a
//! vertex and then jump. The nearest surface point to the probe's core moves continuously with
//! the probe, and so do n_c and the force direction (the rebuild test in
//! `tests/model/model.rs` slides P by 2.8 mm and checks that it moves).
//!
//! ```text
//! ```
//!
//! **Identity over time** \[our choice, §3.1\]: a component inherits the id of a region of the
//! previous update that it overlaps (shares vertices with). Previous regions are served in
//! formation order, oldest first, each taking the unclaimed component that overlaps it most, so a
//! merge keeps the older id and a split gives the larger part the old id and the rest new ids.
//! Components without a predecessor are new regions, appended in discovery order (vertex index)
//! to the ordered list, which realises the paper's "regions form one by one". A previous region
//! that no component overlaps is released and drops out; the others keep their order.
//!
//! # Units and conventions
//!
//! SI: \[m\], \[m^2\]. Normals are outward unit vectors of the elastic surface.
//!
//! # Reference
//!
//! docs/model.md §3.1-3.2; C. Ericson, *Real-Time Collision Detection* (2005), §5.1.5
//! (closest point on a triangle).

use crate::math::{Iso3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::ElasticObject;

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

    /// How far the probe reaches from `p` along the unit direction `dir` \[m\]: the largest
    /// `s >= 0` with `p + s dir` inside the probe (0 if the line misses it). For a contact point
    /// P on the rest surface and `dir = -n_c` this is the indentation depth of the probe
    /// below P. Found by a golden-section search for the deepest point of the (convex) SDF along
    /// the line, then bisection for the far boundary; allocation-free, 64 + 64 SDF evaluations.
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
        let phi = |s: Real| self.distance(world_t_tool, &(p + dir * s)).distance;
        let c = Point3::from(world_t_tool.translation.vector);
        let extent = match *self {
            Self::Sphere { radius } => radius,
            Self::Capsule {
                radius,
                half_length,
            } => radius + half_length,
        };
        let hi = (p - c).norm() + extent;
        if !hi.is_finite() {
            return 0.0;
        }
        // Golden-section search for the minimum of the convex phi on [0, hi].
        let g = 0.5 * (5.0f64.sqrt() - 1.0);
        let (mut a, mut b) = (0.0, hi);
        for _ in 0..64 {
            let x1 = b - g * (b - a);
            let x2 = a + g * (b - a);
            if phi(x1) < phi(x2) {
                b = x2;
            } else {
                a = x1;
            }
        }
        let s_min = 0.5 * (a + b);
        if phi(s_min) >= 0.0 {
            return 0.0;
        }
        // Bisection for the far root on [s_min, hi] (phi(hi) >= 0 by the extent bound).
        let (mut lo, mut up) = (s_min, hi);
        for _ in 0..64 {
            let mid = 0.5 * (lo + up);
            if phi(mid) < 0.0 {
                lo = mid;
            } else {
                up = mid;
            }
        }
        lo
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

/// Why a contact tracker could not be built.
///
/// The surface itself needs no check here: [`ElasticObject::new`] only accepts a validated
/// [`TriMesh`](crate::mesh::TriMesh) (finite positions, indices in range, closed and manifold)
/// and computes one normal and one area per vertex from it.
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
    /// Probe mean curvature at the deepest vertex \[1/m\].
    pub probe_curvature: Real,
    /// Index of the deepest vertex.
    pub deepest_vertex: u32,
    /// The vertices of the rest-surface triangle that contains P.
    pub face_vertices: [u32; 3],
    /// Barycentric coordinates of P in that triangle (they sum to 1).
    pub face_weights: [Real; 3],
    /// True in the update that created the region.
    pub created: bool,
    first: u32,
    len: u32,
}

/// Per-update counters of the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactEvents {
    /// Regions created in this update.
    pub created: u16,
    /// Regions released in this update.
    pub released: u16,
    /// Components dropped because `max_regions` regions already existed.
    pub dropped: u16,
}

const NONE: u32 = u32::MAX;

/// Detects and tracks contact regions; every buffer is sized in [`ContactTracker::new`], so
/// [`ContactTracker::update`] allocates nothing.
#[derive(Debug, Clone)]
pub struct ContactTracker {
    // what the object does not hold: the vertex->triangle incidence (CSR)
    tri_offsets: Vec<u32>,
    tri_of: Vec<u32>,
    mean_edge: Real,
    max_regions: usize,
    // per-vertex scratch
    tool_of: Vec<u32>,
    penetration: Vec<Real>,
    probe_curv: Vec<Real>,
    label: Vec<u32>,
    prev_slot: Vec<u32>,
    stack: Vec<u32>,
    members: Vec<u32>,
    prev_members: Vec<u32>,
    // per-component scratch: (first, len, tool)
    comps: Vec<(u32, u32, u16)>,
    comp_region: Vec<u32>,
    overlap: Vec<u32>,
    regions: Vec<ContactRegion>,
    next_regions: Vec<ContactRegion>,
    slot_used: Vec<bool>,
    next_id: u32,
}

impl ContactTracker {
    /// Builds a tracker over the surface of `object` (its rest positions, triangles, outward
    /// vertex normals, vertex areas and one-rings, read from the object at every update) for at
    /// most `max_regions` simultaneous regions. The tracker keeps only what the object does not
    /// hold: the vertex->triangle incidence, the mean edge length over the triangles' sides and
    /// the scratch buffers of [`update`](Self::update).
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
        let n = object.vertex_count();
        let (tri_offsets, tri_of) = triangle_incidence(n, object.mesh().triangles());
        Ok(Self {
            tri_offsets,
            tri_of,
            mean_edge: mean_side_length(object.positions(), object.mesh().triangles()),
            max_regions,
            tool_of: vec![NONE; n],
            penetration: vec![0.0; n],
            probe_curv: vec![0.0; n],
            label: vec![NONE; n],
            prev_slot: vec![NONE; n],
            stack: Vec::with_capacity(n),
            members: Vec::with_capacity(n),
            prev_members: Vec::with_capacity(n),
            comps: Vec::with_capacity(n),
            comp_region: Vec::with_capacity(n),
            overlap: vec![0; n.max(1) * max_regions],
            regions: Vec::with_capacity(max_regions),
            next_regions: Vec::with_capacity(max_regions),
            slot_used: vec![false; max_regions],
            next_id: 0,
        })
    }

    /// The tracked regions in formation order (oldest first).
    #[must_use]
    pub fn regions(&self) -> &[ContactRegion] {
        &self.regions
    }

    /// The vertices of a region of the latest update.
    #[must_use]
    pub fn region_vertices(&self, region: &ContactRegion) -> &[u32] {
        let first = region.first as usize;
        self.members
            .get(first..first + region.len as usize)
            .unwrap_or(&[])
    }

    /// Mean edge length of the mesh \[m\] (the floor of the equivalent radius), averaged over
    /// the triangles' sides.
    #[must_use]
    pub fn mean_edge_length(&self) -> Real {
        self.mean_edge
    }

    /// Forgets every region (they are released without events).
    pub fn clear(&mut self) {
        for &v in &self.members {
            self.prev_slot[v as usize] = NONE;
        }
        self.members.clear();
        self.regions.clear();
        self.slot_used.iter_mut().for_each(|s| *s = false);
    }

    /// Detects the contacts of `tools` with the surface of `object` (the object the tracker
    /// was built over) and updates the tracked regions: detect, components, match the
    /// previous regions, create the new ones, measure them all, remember the membership.
    ///
    /// Tools with an invalid probe or a non-finite pose are ignored. An object with another
    /// vertex or triangle count than the tracker's is not looked at: the tracker forgets its
    /// regions and reports no event. Allocation-free.
    pub fn update(&mut self, object: &ElasticObject, tools: &[ToolState]) -> ContactEvents {
        if !self.fits(object) {
            self.clear();
            return ContactEvents::default();
        }
        self.detect(object, tools);
        self.components(object);
        let mut events = ContactEvents {
            released: self.match_previous(),
            ..ContactEvents::default()
        };
        (events.created, events.dropped) = self.create_new();
        self.measure_all(object, tools, &mut events);
        self.remember();
        events
    }

    /// Whether `object` has the vertex and triangle counts the buffers were sized for.
    fn fits(&self, object: &ElasticObject) -> bool {
        object.vertex_count() == self.label.len()
            && 3 * object.mesh().triangle_count() == self.tri_of.len()
    }

    /// Step 1, the per-vertex contact test: `tool_of`, `penetration`, `probe_curv` of every
    /// vertex (a vertex inside several probes belongs to the deepest one); clears the labels.
    fn detect(&mut self, object: &ElasticObject, tools: &[ToolState]) {
        let positions = object.positions();
        let n = positions.len();
        for v in 0..n {
            self.tool_of[v] = NONE;
            self.label[v] = NONE;
        }
        for (t, tool) in tools.iter().enumerate().take(u16::MAX as usize) {
            if !tool.probe.is_valid() || !iso_is_finite(&tool.world_t_tool) {
                continue;
            }
            for (v, x) in positions.iter().enumerate() {
                let d = tool.probe.distance(&tool.world_t_tool, x);
                if d.distance < 0.0
                    && (self.tool_of[v] == NONE || -d.distance > self.penetration[v])
                {
                    self.tool_of[v] = t as u32;
                    self.penetration[v] = -d.distance;
                    self.probe_curv[v] = d.curvature;
                }
            }
        }
    }

    /// Step 2, the connected components per tool over the mesh edges: `comps` (first, len, tool) into
    /// `members`, `label` of every in-contact vertex; the previous update's members move to
    /// `prev_members`.
    fn components(&mut self, object: &ElasticObject) {
        let (adj_offsets, adj) = (object.adjacency_offsets(), object.adjacency());
        std::mem::swap(&mut self.members, &mut self.prev_members);
        self.members.clear();
        self.comps.clear();
        for seed in 0..self.tool_of.len() {
            if self.tool_of[seed] == NONE || self.label[seed] != NONE {
                continue;
            }
            let c = self.comps.len() as u32;
            let tool = self.tool_of[seed];
            let first = self.members.len() as u32;
            self.stack.clear();
            self.stack.push(seed as u32);
            self.label[seed] = c;
            while let Some(v) = self.stack.pop() {
                self.members.push(v);
                let (lo, hi) = (
                    adj_offsets[v as usize] as usize,
                    adj_offsets[v as usize + 1] as usize,
                );
                for &w in &adj[lo..hi] {
                    let w = w as usize;
                    if self.tool_of[w] == tool && self.label[w] == NONE {
                        self.label[w] = c;
                        self.stack.push(w as u32);
                    }
                }
            }
            let len = self.members.len() as u32 - first;
            self.comps.push((first, len, tool as u16));
        }
    }

    /// Steps 3-4: the overlap of every component with the previous regions (by slot); then the
    /// previous regions, oldest first, claim their best unclaimed component of the same tool
    /// into `next_regions`. Returns how many previous regions claimed none (released; their
    /// slots are freed).
    fn match_previous(&mut self) -> u16 {
        let m = self.max_regions;
        let nc = self.comps.len();
        self.overlap[..nc * m].iter_mut().for_each(|x| *x = 0);
        for &v in &self.prev_members {
            let s = self.prev_slot[v as usize];
            let c = self.label[v as usize];
            if s != NONE && c != NONE {
                self.overlap[c as usize * m + s as usize] += 1;
            }
        }
        self.comp_region.clear();
        self.comp_region.resize(nc, NONE);
        self.next_regions.clear();
        let mut released = 0;
        for r in 0..self.regions.len() {
            let region = self.regions[r];
            let s = region.slot as usize;
            let mut best = NONE;
            let mut best_overlap = 0;
            for c in 0..nc {
                let o = self.overlap[c * m + s];
                if o > best_overlap && self.comp_region[c] == NONE && self.comps[c].2 == region.tool
                {
                    best = c as u32;
                    best_overlap = o;
                }
            }
            if best == NONE {
                self.slot_used[s] = false;
                released += 1;
            } else {
                self.comp_region[best as usize] = self.next_regions.len() as u32;
                let mut next = region;
                next.created = false;
                next.first = self.comps[best as usize].0;
                next.len = self.comps[best as usize].1;
                self.next_regions.push(next);
            }
        }
        released
    }

    /// Step 5: every unclaimed component becomes a new region in the first free slot, appended to
    /// `next_regions` in discovery order. Returns `(created, dropped)`: dropped components
    /// found no free slot.
    fn create_new(&mut self) -> (u16, u16) {
        let (mut created, mut dropped) = (0, 0);
        for c in 0..self.comps.len() {
            if self.comp_region[c] != NONE {
                continue;
            }
            let Some(slot) = self.slot_used.iter().position(|u| !*u) else {
                dropped += 1;
                continue;
            };
            self.slot_used[slot] = true;
            let (first, len, tool) = self.comps[c];
            self.comp_region[c] = self.next_regions.len() as u32;
            self.next_regions.push(ContactRegion {
                id: self.next_id,
                slot: slot as u16,
                tool,
                point: Point3::origin(),
                normal: UnitVec3::new_unchecked(Vec3::z()),
                depth: 0.0,
                area: 0.0,
                radius: 0.0,
                probe_curvature: 0.0,
                deepest_vertex: 0,
                face_vertices: [0; 3],
                face_weights: [1.0, 0.0, 0.0],
                created: true,
                first,
                len,
            });
            self.next_id = self.next_id.wrapping_add(1);
            created += 1;
        }
        (created, dropped)
    }

    /// Step 6: the geometry of every region of `next_regions`, which become the tracked regions;
    /// regions with no positive depth are released (a region created in this update is
    /// uncounted instead).
    fn measure_all(
        &mut self,
        object: &ElasticObject,
        tools: &[ToolState],
        events: &mut ContactEvents,
    ) {
        std::mem::swap(&mut self.regions, &mut self.next_regions);
        let mut r = 0;
        while r < self.regions.len() {
            let tool = tools.get(self.regions[r].tool as usize);
            if self.measure(object, r, tool) {
                r += 1;
            } else {
                let region = self.regions.remove(r);
                self.slot_used[region.slot as usize] = false;
                if region.created {
                    events.created -= 1;
                } else {
                    events.released += 1;
                }
            }
        }
    }

    /// Step 7: remembers the slot of every member vertex for the next update's overlaps.
    fn remember(&mut self) {
        for &v in &self.prev_members {
            self.prev_slot[v as usize] = NONE;
        }
        for region in &self.regions {
            let (first, len) = (region.first as usize, region.len as usize);
            for &v in &self.members[first..first + len] {
                self.prev_slot[v as usize] = region.slot as u32;
            }
        }
    }

    /// Computes P, n_c, d, A_c, a_c of region `r`; false when the depth is not positive.
    fn measure(&mut self, object: &ElasticObject, r: usize, tool: Option<&ToolState>) -> bool {
        let (positions, normals) = (object.positions(), object.normals());
        let (areas, triangles) = (object.vertex_areas(), object.mesh().triangles());
        let region = &mut self.regions[r];
        let (first, len) = (region.first as usize, region.len as usize);
        let verts = &self.members[first..first + len];
        let mut area = 0.0;
        let mut weight = 0.0;
        let mut normal = Vec3::zeros();
        let mut centroid = Vec3::zeros();
        for &v in verts {
            let v = v as usize;
            let a = areas[v].max(0.0);
            let w = a * self.penetration[v];
            area += a;
            weight += w;
            normal += normals[v].into_inner() * w;
            centroid += positions[v].coords * w;
        }
        let Some(n_c) = UnitVec3::try_new(normal, 1e-300) else {
            return false;
        };
        if area <= 0.0 || weight <= 0.0 {
            return false;
        }
        let centroid = Point3::from(centroid / weight);
        let mut depth = 0.0;
        let mut deepest = verts[0];
        for &v in verts {
            let p = self.penetration[v as usize] * normals[v as usize].dot(&n_c);
            if p > depth {
                depth = p;
                deepest = v;
            }
        }
        // The target whose nearest rest-surface point is P: the probe's core point (sphere
        // centre; capsule: the core-segment point nearest the centroid), else the centroid.
        let target = match tool {
            Some(t) => t.probe.core_point(&t.world_t_tool, &centroid),
            None => centroid,
        };
        let mut best = positions[deepest as usize];
        let mut best_tri = None;
        let mut best_d2 = Real::INFINITY;
        for &v in verts {
            let (lo, hi) = (
                self.tri_offsets[v as usize] as usize,
                self.tri_offsets[v as usize + 1] as usize,
            );
            for &t in &self.tri_of[lo..hi] {
                let [a, b, c] = triangles[t as usize];
                let q = closest_point_on_triangle(
                    &target,
                    &positions[a as usize],
                    &positions[b as usize],
                    &positions[c as usize],
                );
                let d2 = (q - target).norm_squared();
                if d2 < best_d2 {
                    best_d2 = d2;
                    best = q;
                    best_tri = Some(t);
                }
            }
        }
        // The normal at P: the vertex normals interpolated barycentrically (continuous as P
        // slides); the weighted region normal if the triangle is degenerate.
        let mut face_vertices = [deepest; 3];
        let mut face_weights = [1.0, 0.0, 0.0];
        let n_c = best_tri
            .and_then(|t| {
                let tri = triangles[t as usize];
                let [a, b, c] = tri.map(|i| i as usize);
                let w = barycentric(&best, &positions[a], &positions[b], &positions[c])?;
                face_vertices = tri;
                face_weights = w;
                UnitVec3::try_new(
                    normals[a].into_inner() * w[0]
                        + normals[b].into_inner() * w[1]
                        + normals[c].into_inner() * w[2],
                    1e-12,
                )
            })
            .unwrap_or(n_c);
        // The probe's reach below P along -n_c (valid also deeper than the probe radius, where
        // the vertex penetrations saturate).
        if let Some(t) = tool {
            depth = depth.max(t.probe.reach(&t.world_t_tool, &best, &(-n_c.into_inner())));
        }
        if depth.is_nan() || depth <= 0.0 {
            return false;
        }
        region.point = best;
        region.normal = n_c;
        region.depth = depth;
        region.area = area;
        region.radius = (area / std::f64::consts::PI).sqrt().max(self.mean_edge);
        region.probe_curvature = self.probe_curv[deepest as usize];
        region.deepest_vertex = deepest;
        region.face_vertices = face_vertices;
        region.face_weights = face_weights;
        true
    }
}

/// Barycentric coordinates of `p` (a point of the triangle's plane) in `(a, b, c)`; `None` for
/// a degenerate triangle.
fn barycentric(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> Option<[Real; 3]> {
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (v0.dot(&v0), v0.dot(&v1), v1.dot(&v1));
    let (d20, d21) = (v2.dot(&v0), v2.dot(&v1));
    let den = d00 * d11 - d01 * d01;
    if den.is_nan() || den <= 0.0 {
        return None;
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    Some([1.0 - v - w, v, w])
}

fn iso_is_finite(iso: &Iso3) -> bool {
    iso.translation.vector.iter().all(|x| x.is_finite())
        && iso.rotation.coords.iter().all(|x| x.is_finite())
}

/// The triangles incident to every vertex (CSR: `offsets` with `n + 1` entries, the triangle
/// indices of vertex `v` ascending in `of[offsets[v]..offsets[v + 1]]`).
fn triangle_incidence(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; n + 1];
    for t in triangles {
        for &v in t {
            offsets[v as usize + 1] += 1;
        }
    }
    for v in 0..n {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut of = vec![0u32; offsets[n] as usize];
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

/// Closest point to `p` on the triangle `(a, b, c)` (Ericson §5.1.5; degenerate triangles give a
/// point of the triangle's edges or vertices).
///
/// # Example
///
/// ```
/// use deform_core::contact::closest_point_on_triangle;
/// use deform_core::math::Point3;
/// let (a, b, c) = (Point3::origin(), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0));
/// let q = closest_point_on_triangle(&Point3::new(0.25, 0.25, 3.0), &a, &b, &c);
/// assert_eq!(q, Point3::new(0.25, 0.25, 0.0));
/// assert_eq!(closest_point_on_triangle(&Point3::new(-1.0, -1.0, 0.0), &a, &b, &c), a);
/// ```
#[must_use]
pub fn closest_point_on_triangle(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> Point3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let den = d1 - d3;
        let v = if den > 0.0 { d1 / den } else { 0.0 };
        return a + ab * v;
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let den = d2 - d6;
        let w = if den > 0.0 { d2 / den } else { 0.0 };
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let den = (d4 - d3) + (d5 - d6);
        let w = if den > 0.0 { (d4 - d3) / den } else { 0.0 };
        return b + (c - b) * w;
    }
    let sum = va + vb + vc;
    if sum.is_nan() || sum <= 0.0 {
        return *a;
    }
    let v = vb / sum;
    let w = vc / sum;
    a + ab * v + ac * w
}
