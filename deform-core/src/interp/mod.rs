//! Surface interpolation: from anchor displacements and contact dents to every vertex
//! (docs/model.md §3.9).
//!
//! Model. Sourced [L&X via paper]: the interpolation is linear in the anchor deformations and
//! follows a logarithmic function of the distance near each contact region. Scheme [our
//! choice]:
//!
//! ```text
//! g_j(x)   graph-geodesic distance from vertex x to anchor j (Dijkstra on mesh edges, once)
//! N(x)     the k anchors nearest to x by g (all anchors if there are <= k)
//! λ_j(x)   Shepard weights, truncated continuously at the (k+1)-th distance g_*:
//!            r_j = g_j^-2 - g_*^-2  (r_j = g_j^-2 when N(x) holds every anchor)
//!            λ_j = r_j / Σ_{i ∈ N(x)} r_i;   x an anchor vertex: λ = 1 for it, 0 else
//! ū(x)     Σ_j λ_j(x) U_j                           (U_j: total anchor displacement [m])
//! ḡ(x)     Σ_j λ_j(x) g_j(x)                        (precomputed)
//! per contact k (point P_k, displacement c_k = -d_k n_k, radius a_k):
//!   s_k(x) = max(0, gP_k(x) - a_k),  gP_k = Dijkstra from the vertex nearest P_k, seeded
//!            with |x_v0 - P_k| (0 inside the contact disc: the dent is conformal there);
//!            or, with ContactDistance::Euclidean, gP_k(x) = |x - P_k| (cheaper, see there)
//!   w_k(x) = 1 - ln(1 + s_k/a_k) / ln(1 + (s_k + ḡ)/a_k)      (log falloff)
//!          = ḡ / (s_k + ḡ)                                  (linear ratio, falloff off)
//!          (w_k = 1 for s_k = 0; w_k = 0 at every anchor, where ḡ = 0)
//! combination of several contacts: W = Σ_k w_k; if W > 1 every w_k is divided by W
//!   u(x) = (1 - W) ū(x) + Σ_k w_k(x) c_k                 (= §3.9's formula for one contact)
//! support vertices: u = 0
//! ```
//!
//! The paper's per-region increments ΔU^(k) are not separable from the total anchor
//! displacements the skeleton publishes, so the contacts share one ū; for one contact, or
//! for contacts whose falloffs do not overlap, this is exactly §3.9 \[our choice\].
//!
//! Hygiene: a non-finite anchor displacement is treated as zero and a contact with a
//! non-finite field is skipped, so the output is finite for any input; `a_k` is floored at
//! the mean edge length (§3.2). A missing anchor displacement (slice too short) is zero;
//! `out` shorter than the vertex count is written up to its length; contacts beyond
//! `max_contacts` are ignored.
//!
//! Cost per frame: O(V·k) for ū, plus per contact one Dijkstra O(E log V) (or O(V) for the
//! Euclidean distance) and an O(V) nearest-vertex scan. Nothing is allocated after construction. The falloff is chosen once
//! (a generic instantiation per kind), not branched over per vertex. Units: metres.

pub(crate) mod geodesic;

use crate::anchors::AnchorSet;
use crate::math::{Point3, Real, Vec3};
use crate::mesh::ElasticObject;
use geodesic::{EdgeGraph, GeodesicWorkspace};

/// The influence of one contact region on the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInfluence {
    /// Equivalent contact point P on the rest surface \[m\].
    pub point: Point3,
    /// Displacement of the contact region, `-d n` \[m\].
    pub displacement: Vec3,
    /// Equivalent contact radius `a_c` \[m\].
    pub radius: Real,
}

impl ContactInfluence {
    /// The dent of a region pressed `depth` \[m\] at `point` along its outward unit `normal`:
    /// displacement `-depth * normal`, radius `radius` \[m\]. The one place this formula lives
    /// (the model's regions and the worker's wire regions both use it).
    #[must_use]
    pub fn dent(point: Point3, normal: Vec3, depth: Real, radius: Real) -> Self {
        Self {
            point,
            displacement: -normal * depth,
            radius,
        }
    }
}

/// Which contact falloff the interpolator uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Falloff {
    /// `w = 1 - ln(1 + s/a) / ln(1 + (s + ḡ)/a)` (the paper's logarithmic falloff).
    #[default]
    Logarithmic,
    /// `w = ḡ / (s + ḡ)` (plain linear ratio; the `log_falloff` effect off).
    Linear,
}

/// How the distance `s_k` from a contact is measured (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactDistance {
    /// Graph geodesic (Dijkstra over the mesh edges, per contact per frame): respects the
    /// hole and the wall; O(E log V) per contact.
    #[default]
    Geodesic,
    /// Euclidean `|x - P|`: O(V) per contact, no heap; measured 2-3x cheaper per contact than
    /// the geodesic pass (the falloff's two logarithms per vertex then dominate), but it
    /// reaches across thin walls and gaps (the inner surface under a pressed outer one
    /// follows the dent too) \[our choice, the "cheaper approximation" of §3.9\].
    Euclidean,
}

/// Interpolation settings. `Default`: 8 anchors per vertex, logarithmic falloff, geodesic
/// contact distance, up to 8 contacts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterpParameters {
    /// Anchors kept per vertex (k). Default 8: enough for the paper's 10 anchors to blend
    /// smoothly, and a frame stays O(8 V).
    pub anchors_per_vertex: usize,
    /// Contact falloff. Default [`Falloff::Logarithmic`].
    pub falloff: Falloff,
    /// How `s_k` is measured. Default [`ContactDistance::Geodesic`].
    pub contact_distance: ContactDistance,
    /// Contacts handled per frame (more are ignored). Default 8.
    pub max_contacts: usize,
}

impl Default for InterpParameters {
    fn default() -> Self {
        Self {
            anchors_per_vertex: 8,
            falloff: Falloff::Logarithmic,
            contact_distance: ContactDistance::Geodesic,
            max_contacts: 8,
        }
    }
}

/// Why a [`SurfaceInterpolator`] could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum InterpBuildError {
    /// The anchor set is empty. Fix: select anchors first.
    #[error("no anchors")]
    NoAnchors,
    /// An anchor's vertex is not a vertex of this object (anchors of another object).
    /// Fix: select the anchors on this object.
    #[error("anchor {anchor} refers to vertex {vertex}, outside the object's mesh")]
    AnchorOutOfRange {
        /// Anchor index.
        anchor: usize,
        /// Its vertex.
        vertex: u32,
    },
    /// `anchors_per_vertex` is 0. Fix: use at least 1 (default 8).
    #[error("anchors_per_vertex must be >= 1")]
    ZeroAnchorsPerVertex,
}

trait FalloffFn {
    fn weight(s: Real, gbar: Real, a: Real) -> Real;
}

struct LogFalloff;
struct LinearFalloff;

impl FalloffFn for LogFalloff {
    #[inline(always)]
    fn weight(s: Real, gbar: Real, a: Real) -> Real {
        if s <= 0.0 {
            return 1.0;
        }
        let num = (s / a).ln_1p();
        let den = ((s + gbar) / a).ln_1p();
        1.0 - num / den
    }
}

impl FalloffFn for LinearFalloff {
    #[inline(always)]
    fn weight(s: Real, gbar: Real, _a: Real) -> Real {
        if s <= 0.0 {
            return 1.0;
        }
        gbar / (s + gbar)
    }
}

/// Precomputed sparse anchor weights plus the per-frame scratch (module docs).
#[derive(Debug, Clone)]
pub struct SurfaceInterpolator {
    k: usize,
    anchor_count: usize,
    index: Vec<u32>,
    weight: Vec<Real>,
    gbar: Vec<Real>,
    support: Vec<u32>,
    positions: Vec<Point3>,
    falloff: Falloff,
    contact_distance: ContactDistance,
    max_contacts: usize,
    radius_floor: Real,
    unreachable: usize,
    graph: EdgeGraph,
    geodesic: GeodesicWorkspace,
    anchors_scratch: Vec<Vec3>,
    wsum: Vec<Real>,
    wc: Vec<Vec3>,
}

impl SurfaceInterpolator {
    /// Precomputes the weights: one Dijkstra per anchor, O(N_a · E log V), and sizes every
    /// per-frame buffer.
    ///
    /// # Errors
    /// [`InterpBuildError`]: empty anchor set, anchors of another mesh, `k = 0`.
    ///
    /// # Example
    /// ```
    /// use deform_core::anchors::{AnchorParameters, AnchorSet};
    /// use deform_core::interp::{InterpParameters, SurfaceInterpolator};
    /// use deform_core::math::Vec3;
    /// use deform_core::mesh::generators;
    /// let ring = generators::ring(&Default::default()).unwrap();
    /// let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
    /// let mut interp = SurfaceInterpolator::new(&ring, &anchors, &InterpParameters::default()).unwrap();
    /// // Every anchor moved by the same 1 mm: every free vertex moves 1 mm (partition of unity).
    /// let u = vec![Vec3::new(0.0, 0.0, 0.001); anchors.len()];
    /// let mut out = vec![Vec3::zeros(); interp.vertex_count()];
    /// interp.apply(&u, &[], &mut out);
    /// let free = (0..out.len()).find(|&v| !ring.support()[v]).unwrap();
    /// assert!((out[free].z - 0.001).abs() < 1e-15);
    /// ```
    pub fn new(
        object: &ElasticObject,
        anchors: &AnchorSet,
        p: &InterpParameters,
    ) -> Result<Self, InterpBuildError> {
        if anchors.is_empty() {
            return Err(InterpBuildError::NoAnchors);
        }
        if p.anchors_per_vertex == 0 {
            return Err(InterpBuildError::ZeroAnchorsPerVertex);
        }
        let nv = object.vertex_count();
        for (anchor, a) in anchors.as_slice().iter().enumerate() {
            if a.vertex as usize >= nv {
                return Err(InterpBuildError::AnchorOutOfRange {
                    anchor,
                    vertex: a.vertex,
                });
            }
        }
        let na = anchors.len();
        let k = p.anchors_per_vertex.min(na);
        let truncated = na > k;
        let slots = k + usize::from(truncated);
        let graph = EdgeGraph::new(
            object.positions(),
            object.adjacency_offsets(),
            object.adjacency(),
        );
        let mut geodesic = GeodesicWorkspace::new(&graph);
        // Per vertex, the `slots` nearest anchors, sorted by distance (insertion sort).
        let mut best_d = vec![Real::INFINITY; nv * slots];
        let mut best_j = vec![u32::MAX; nv * slots];
        for (j, a) in anchors.as_slice().iter().enumerate() {
            geodesic.run(&graph, a.vertex, 0.0);
            for v in 0..nv {
                let d = geodesic.dist[v];
                let bd = &mut best_d[v * slots..(v + 1) * slots];
                let bj = &mut best_j[v * slots..(v + 1) * slots];
                if d.is_nan() || d >= bd[slots - 1] {
                    continue;
                }
                let mut i = slots - 1;
                while i > 0 && bd[i - 1] > d {
                    bd[i] = bd[i - 1];
                    bj[i] = bj[i - 1];
                    i -= 1;
                }
                bd[i] = d;
                bj[i] = j as u32;
            }
        }
        let mut index = vec![0u32; nv * k];
        let mut weight = vec![0.0; nv * k];
        let mut gbar = vec![0.0; nv];
        let mut unreachable = 0;
        for v in 0..nv {
            let bd = &best_d[v * slots..(v + 1) * slots];
            let bj = &best_j[v * slots..(v + 1) * slots];
            let wi = &mut index[v * k..(v + 1) * k];
            let ww = &mut weight[v * k..(v + 1) * k];
            for m in 0..k {
                wi[m] = if bj[m] == u32::MAX { 0 } else { bj[m] };
            }
            if !bd[0].is_finite() {
                unreachable += 1;
                continue; // no anchor in this component: weights stay 0
            }
            if bd[0] <= 0.0 {
                ww[0] = 1.0; // the anchor's own vertex
                continue;
            }
            let tail = if truncated && bd[k].is_finite() {
                bd[k].powi(-2)
            } else {
                0.0
            };
            let mut sum = 0.0;
            for m in 0..k {
                let r = if bd[m].is_finite() {
                    (bd[m].powi(-2) - tail).max(0.0)
                } else {
                    0.0
                };
                ww[m] = r;
                sum += r;
            }
            if sum.is_nan() || sum <= 0.0 {
                // All k + 1 distances tie: plain Shepard over the k kept.
                sum = 0.0;
                for m in 0..k {
                    ww[m] = if bd[m].is_finite() {
                        bd[m].powi(-2)
                    } else {
                        0.0
                    };
                    sum += ww[m];
                }
            }
            let mut g = 0.0;
            for m in 0..k {
                ww[m] /= sum;
                if bd[m].is_finite() {
                    g += ww[m] * bd[m];
                }
            }
            gbar[v] = g;
        }
        let support = (0..nv as u32)
            .filter(|&v| object.support()[v as usize])
            .collect();
        Ok(Self {
            k,
            anchor_count: na,
            index,
            weight,
            gbar,
            support,
            positions: object.positions().to_vec(),
            falloff: p.falloff,
            contact_distance: p.contact_distance,
            max_contacts: p.max_contacts,
            radius_floor: object.mean_edge_length(),
            unreachable,
            graph,
            geodesic,
            anchors_scratch: vec![Vec3::zeros(); na],
            wsum: vec![0.0; nv],
            wc: vec![Vec3::zeros(); nv],
        })
    }

    /// Number of vertices written by [`apply`](Self::apply).
    pub fn vertex_count(&self) -> usize {
        self.gbar.len()
    }

    /// Number of anchors the weights refer to.
    pub fn anchor_count(&self) -> usize {
        self.anchor_count
    }

    /// Anchors kept per vertex (k, at most the anchor count).
    pub fn anchors_per_vertex(&self) -> usize {
        self.k
    }

    /// The falloff in use.
    pub fn falloff(&self) -> Falloff {
        self.falloff
    }

    /// The contact-distance measure in use.
    pub fn contact_distance(&self) -> ContactDistance {
        self.contact_distance
    }

    /// Vertices with no anchor in their connected component (their weights are all 0).
    pub fn unreachable_vertices(&self) -> usize {
        self.unreachable
    }

    /// The anchor indices and weights of vertex `v` (`k` each; unused slots have weight 0);
    /// empty slices for an out-of-range `v`.
    pub fn weights(&self, v: usize) -> (&[u32], &[Real]) {
        let r = v * self.k..(v + 1) * self.k;
        match (self.index.get(r.clone()), self.weight.get(r)) {
            (Some(i), Some(w)) => (i, w),
            _ => (&[], &[]),
        }
    }

    /// `ḡ(x) = Σ λ_j g_j(x)` per vertex \[m\] (module docs).
    pub fn mean_anchor_distance(&self) -> &[Real] {
        &self.gbar
    }

    /// Writes the displacement of every vertex \[m\] into `out` (module docs for the model and
    /// for mismatched lengths). Allocation-free; output always finite.
    pub fn apply(
        &mut self,
        anchor_displacements: &[Vec3],
        contacts: &[ContactInfluence],
        out: &mut [Vec3],
    ) {
        for (j, u) in self.anchors_scratch.iter_mut().enumerate() {
            *u = match anchor_displacements.get(j) {
                Some(d) if d.iter().all(|c| c.is_finite()) => *d,
                _ => Vec3::zeros(),
            };
        }
        let n = out.len().min(self.gbar.len());
        let k = self.k;
        for (v, o) in out[..n].iter_mut().enumerate() {
            let idx = &self.index[v * k..(v + 1) * k];
            let w = &self.weight[v * k..(v + 1) * k];
            let mut acc = Vec3::zeros();
            for (j, wj) in idx.iter().zip(w) {
                acc += self.anchors_scratch[*j as usize] * *wj;
            }
            *o = acc;
        }
        let used = contacts
            .iter()
            .filter(|c| contact_is_finite(c))
            .take(self.max_contacts)
            .count();
        if used > 0 {
            match self.falloff {
                Falloff::Logarithmic => self.contact_pass::<LogFalloff>(contacts, &mut out[..n]),
                Falloff::Linear => self.contact_pass::<LinearFalloff>(contacts, &mut out[..n]),
            }
        }
        for &v in &self.support {
            if let Some(o) = out.get_mut(v as usize) {
                *o = Vec3::zeros();
            }
        }
    }

    fn contact_pass<F: FalloffFn>(&mut self, contacts: &[ContactInfluence], out: &mut [Vec3]) {
        self.wsum.fill(0.0);
        self.wc.fill(Vec3::zeros());
        for c in contacts
            .iter()
            .filter(|c| contact_is_finite(c))
            .take(self.max_contacts)
        {
            let (seed, d2) = self
                .positions
                .iter()
                .enumerate()
                .map(|(v, x)| (v, (x - c.point).norm_squared()))
                .fold(
                    (0usize, Real::INFINITY),
                    |b, x| if x.1 < b.1 { x } else { b },
                );
            match self.contact_distance {
                ContactDistance::Geodesic => {
                    self.geodesic.run(&self.graph, seed as u32, d2.sqrt());
                }
                ContactDistance::Euclidean => {
                    for (d, x) in self.geodesic.dist.iter_mut().zip(&self.positions) {
                        *d = (x - c.point).norm();
                    }
                }
            }
            let a = c.radius.max(self.radius_floor);
            for v in 0..out.len() {
                let g = self.geodesic.dist[v];
                if !g.is_finite() {
                    continue; // another component
                }
                let s = (g - a).max(0.0);
                let w = F::weight(s, self.gbar[v], a);
                self.wsum[v] += w;
                self.wc[v] += c.displacement * w;
            }
        }
        for (v, o) in out.iter_mut().enumerate() {
            let total = self.wsum[v];
            if total > 1.0 {
                *o = self.wc[v] / total;
            } else {
                *o = *o * (1.0 - total) + self.wc[v];
            }
        }
    }
}

fn contact_is_finite(c: &ContactInfluence) -> bool {
    c.point.coords.iter().all(|x| x.is_finite())
        && c.displacement.iter().all(|x| x.is_finite())
        && c.radius.is_finite()
}
