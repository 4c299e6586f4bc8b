//! The precomputed tier: the object's linear elastic response, condensed to the surface and
//! computed once per scene from a finite-element model, read back at haptic rate.
//!
//! # Model
//!
//! Linear elastostatics: the displacement of surface point x under a force F applied at surface
//! point P is `u(x) = G(x, P) F`, with `G` the object's Green's function (its supports clamped).
//! The precomputation (crate `fem`, `fem::precompute`) tabulates, on the model's own surface
//! mesh:
//!
//! ```text
//! G(A_j, v)   3x3, for every anchor j and every vertex v   (3 solves per anchor, by reciprocity:
//!                                                            G(A_j, v) = G(v, A_j)^T, the field of a
//!                                                            unit load at A_j read at v)
//! c(v)        n_v . G(v, v) n_v - c_local(a)   [m/N]        (the normal self-compliance, with the
//!                                                            patch load's own local part removed)
//! ```
//!
//! Per tick, for each contact region k (point P_k with barycentric weights w_i in the mesh face
//! (v_0, v_1, v_2), outward normal n_k, rest depth delta_k of the probe below P_k):
//!
//! ```text
//! c_k      = sum_i w_i c(v_i)                               global normal compliance at P_k
//! G_jk     = sum_i w_i G(A_j, v_i)                          anchor response to a load at P_k
//! delta_k  = d_H(|F_k|) + c_k |F_k|                          local Hertz contact in series with the
//!                                                           global compliance; solved for |F_k|
//! d_H(F)   = (3 F / (4 E* sqrt(R_e)))^(2/3),  1/R_e = kappa_probe + kappa_surface
//! F_k      = -|F_k| n_k      (the force ON the object; the tool feels +|F_k| n_k)
//! U_j      = sum_k G_jk F_k  (superposition of every region: linear elasticity)
//! ```
//!
//! The series relation is solved in `x = d_H`: `g(x) = x + c k x^(3/2) - delta = 0` with
//! `k = (4/3) E* sqrt(R_e)` is convex and increasing, so Newton from `x = delta` converges
//! monotonically from above; at most 40 steps (it stops when a step no longer decreases x) (no allocation, no branch on the history).
//! With several regions the cross compliances between contact points are not tabulated: each
//! region's depth is solved with its own compliance, and the anchors superpose [our choice; the
//! study reports the error of this against a two-load FEM solution].
//!
//! Anchor forces (`TickOutput::anchor_forces`) are zero in this tier: it has no beams.
//!
//! # Units and signs
//!
//! SI: \[m\], \[N\], \[Pa\], compliances \[m/N\]. Normals point out of the object.
//!
//! # Reference
//!
//! D. L. James and D. K. Pai, "A unified treatment of elastostatic contact simulation for real
//! time haptics", Haptics-e 2(1), 2001; K. L. Johnson, *Contact Mechanics*, 1985 (Hertz).
use serde::{Deserialize, Serialize};

use crate::anchors::AnchorSet;
use crate::contact::{ContactRegion, ContactTracker, ContactTrackerBuildError, ToolState};
use crate::force::effective_modulus;
use crate::math::{Mat3, Real, Vec3};
use crate::mesh::ElasticObject;
use crate::model::RegionReport;
use crate::physics::{Physics, TickOutput};

/// Newton steps of the series solve (module docs).
const SERIES_STEPS: usize = 40;

/// The tabulated surface response of one object with one anchor set (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResponseTables {
    /// Vertex count of the mesh the tables belong to.
    pub vertices: usize,
    /// Anchor count.
    pub anchors: usize,
    /// `c(v)` per vertex \[m/N\], >= 0.
    pub normal_compliance: Vec<Real>,
    /// `G(A_j, v)` row-major 3x3 \[m/N\], index `j * vertices + v`.
    pub anchor_response: Vec<[Real; 9]>,
}

/// Why tables and a model do not fit together.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrecomputedBuildError {
    /// The tables were computed for another mesh or anchor set. Fix: recompute them (the cache
    /// is keyed by the scene's content; a stale file is a bug of the caller).
    #[error(
        "response tables for {vertices} vertices and {anchors} anchors do not fit a model with {model_vertices} vertices and {model_anchors} anchors; recompute them"
    )]
    Mismatch {
        /// Table vertices.
        vertices: usize,
        /// Table anchors.
        anchors: usize,
        /// Model vertices.
        model_vertices: usize,
        /// Model anchors.
        model_anchors: usize,
    },
    /// A table entry is not finite or a compliance is negative. Fix: recompute the tables.
    #[error(
        "response table entry {0} is not finite (or a compliance is negative); recompute the tables"
    )]
    BadEntry(usize),
    /// A material or capacity parameter is out of range; the payload names it.
    #[error("precomputed-model parameter `{0}` is out of range")]
    BadParameter(&'static str),
    /// The contact tracker rejected the mesh or the capacity. Fix: see the inner error.
    #[error("contact: {0}")]
    Contact(#[from] ContactTrackerBuildError),
}

/// The knobs of the precomputed tier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecomputedParameters {
    /// Young's modulus \[Pa\].
    pub youngs_modulus: Real,
    /// Poisson's ratio.
    pub poisson_ratio: Real,
    /// Most simultaneous contact regions.
    pub max_contacts: usize,
    /// Most tools.
    pub max_tools: usize,
}

/// The precomputed tier's physics (module docs).
#[derive(Debug, Clone)]
pub struct PrecomputedModel {
    object: ElasticObject,
    anchors: AnchorSet,
    tables: ResponseTables,
    params: PrecomputedParameters,
    e_star: Real,
    tracker: ContactTracker,
}

impl PrecomputedModel {
    /// Builds the model from its object, anchors and tables.
    ///
    /// # Errors
    ///
    /// [`PrecomputedBuildError`].
    pub fn new(
        object: ElasticObject,
        anchors: AnchorSet,
        tables: ResponseTables,
        params: PrecomputedParameters,
    ) -> Result<Self, PrecomputedBuildError> {
        let (nv, na) = (object.vertex_count(), anchors.len());
        if tables.vertices != nv
            || tables.anchors != na
            || tables.normal_compliance.len() != nv
            || tables.anchor_response.len() != nv * na
        {
            return Err(PrecomputedBuildError::Mismatch {
                vertices: tables.vertices,
                anchors: tables.anchors,
                model_vertices: nv,
                model_anchors: na,
            });
        }
        if let Some(i) = tables
            .normal_compliance
            .iter()
            .position(|c| !(c.is_finite() && *c >= 0.0))
        {
            return Err(PrecomputedBuildError::BadEntry(i));
        }
        if let Some(i) = tables
            .anchor_response
            .iter()
            .position(|g| !g.iter().all(|x| x.is_finite()))
        {
            return Err(PrecomputedBuildError::BadEntry(nv + i));
        }
        let p = params;
        if !(p.youngs_modulus.is_finite() && p.youngs_modulus > 0.0) {
            return Err(PrecomputedBuildError::BadParameter("youngs_modulus"));
        }
        if !(p.poisson_ratio > -1.0 && p.poisson_ratio < 0.5) {
            return Err(PrecomputedBuildError::BadParameter("poisson_ratio"));
        }
        if p.max_tools == 0 || p.max_tools > u16::MAX as usize {
            return Err(PrecomputedBuildError::BadParameter("max_tools"));
        }
        let tracker = ContactTracker::new(&object, p.max_contacts)?;
        Ok(Self {
            e_star: effective_modulus(p.youngs_modulus, p.poisson_ratio),
            object,
            anchors,
            tables,
            params,
            tracker,
        })
    }

    /// The elastic object.
    #[must_use]
    pub fn object(&self) -> &ElasticObject {
        &self.object
    }

    /// The anchors.
    #[must_use]
    pub fn anchors(&self) -> &AnchorSet {
        &self.anchors
    }

    /// The tables.
    #[must_use]
    pub fn tables(&self) -> &ResponseTables {
        &self.tables
    }

    /// Forgets every contact region.
    pub fn reset(&mut self) {
        self.tracker.clear();
    }

    /// `G(A_j, v)` \[m/N\].
    fn response(&self, j: usize, v: usize) -> Mat3 {
        Mat3::from_row_slice(&self.tables.anchor_response[j * self.tables.vertices + v])
    }

    /// The felt force magnitude \[N\] for rest depth `depth` \[m\] with global normal compliance
    /// `c` \[m/N\] and effective radius `r_e` \[m\] (module docs: the series solve).
    #[must_use]
    pub fn series_force(&self, depth: Real, c: Real, r_e: Real) -> Real {
        series_force(self.e_star, depth, c, r_e)
    }
}

/// `|F|` solving `depth = d_H(|F|) + c |F|` (module docs), 0 for `depth <= 0`.
#[must_use]
pub fn series_force(e_star: Real, depth: Real, c: Real, r_e: Real) -> Real {
    if !(depth > 0.0 && r_e > 0.0 && c >= 0.0) {
        return 0.0;
    }
    let k = 4.0 / 3.0 * e_star * r_e.sqrt();
    let ck = c * k;
    let mut x = depth;
    for _ in 0..SERIES_STEPS {
        let s = x.sqrt();
        let g = x + ck * x * s - depth;
        let dg = 1.0 + 1.5 * ck * s;
        let next = x - g / dg;
        if next.is_nan() || next >= x {
            break;
        }
        x = next.max(0.0);
    }
    k * x * x.sqrt()
}

impl Physics for PrecomputedModel {
    fn anchor_count(&self) -> usize {
        self.anchors.len()
    }

    fn max_regions(&self) -> usize {
        self.params.max_contacts
    }

    fn max_tools(&self) -> usize {
        self.params.max_tools
    }

    fn step(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        let (anchors, max_tools) = (self.anchors.len(), self.params.max_tools);
        if !begin_beamless(
            out,
            &mut self.tracker,
            &self.object,
            tools,
            anchors,
            max_tools,
        ) {
            return;
        }
        for region in self.tracker.regions() {
            let w = region.face_weights;
            let vs = region.face_vertices.map(|v| v as usize);
            let c: Real = vs
                .iter()
                .zip(w)
                .map(|(&v, wi)| wi * self.tables.normal_compliance[v])
                .sum();
            let r_e = hertz_radius(&self.object, region);
            let magnitude = series_force(self.e_star, region.depth, c.max(0.0), r_e);
            let force = -region.normal.into_inner() * magnitude;
            for (j, u) in out.anchor_displacements.iter_mut().enumerate() {
                let mut g = Mat3::zeros();
                for (&v, wi) in vs.iter().zip(w) {
                    g += self.response(j, v) * wi;
                }
                *u += g * force;
            }
            report_region(out, region, force);
        }
        contain_non_finite(out);
    }
}

/// Starts a tick of a tier without beams: [`TickOutput::begin`], the anchor arrays zeroed, the
/// contact regions of `tools` tracked (`contacts_exceeded` set when some were dropped). `false`
/// when the output does not fit this physics (nothing else written).
pub(crate) fn begin_beamless(
    out: &mut TickOutput,
    tracker: &mut ContactTracker,
    object: &ElasticObject,
    tools: &[ToolState],
    anchors: usize,
    max_tools: usize,
) -> bool {
    let Some(tools) = out.begin(tools, anchors, max_tools) else {
        return false;
    };
    out.anchor_displacements
        .iter_mut()
        .for_each(|u| *u = Vec3::zeros());
    out.anchor_forces
        .iter_mut()
        .for_each(|f| *f = Vec3::zeros());
    let events = tracker.update(object, tools);
    out.faults.contacts_exceeded = events.dropped > 0;
    true
}

/// The effective radius `R_e` of the Hertz contact of `region` \[m\]: `1/R_e = kappa_probe +
/// max(0, H)`, H the surface's mean curvature at the deepest vertex (infinite when flat).
pub(crate) fn hertz_radius(object: &ElasticObject, region: &ContactRegion) -> Real {
    let kappa = region.probe_curvature
        + object
            .mean_curvature()
            .get(region.deepest_vertex as usize)
            .copied()
            .unwrap_or(0.0)
            .max(0.0);
    if kappa > 0.0 {
        1.0 / kappa
    } else {
        Real::INFINITY
    }
}

/// Adds `force` (ON the object) of `region` to its tool (which feels `-force`) and reports the
/// region within the output's capacity; used by the tiers without beams.
pub(crate) fn report_region(out: &mut TickOutput, region: &ContactRegion, force: Vec3) {
    if let Some(f) = out.tool_forces.get_mut(region.tool as usize) {
        *f -= force;
    }
    if out.regions.len() < out.regions.capacity() {
        out.regions.push(RegionReport {
            id: region.id,
            tool: region.tool,
            point: region.point,
            normal: region.normal,
            depth: region.depth,
            area: region.area,
            radius: region.radius,
            force,
            rebuilt: region.created,
        });
    }
}

/// A non-finite anchor displacement or tool force zeroes both, drops the regions and flags
/// `non_finite_output`.
pub(crate) fn contain_non_finite(out: &mut TickOutput) {
    let finite = out
        .anchor_displacements
        .iter()
        .chain(out.tool_forces.iter())
        .all(|v| v.iter().all(|x| x.is_finite()));
    if !finite {
        out.faults.non_finite_output = true;
        out.tool_forces.iter_mut().for_each(|f| *f = Vec3::zeros());
        out.anchor_displacements
            .iter_mut()
            .for_each(|u| *u = Vec3::zeros());
        out.regions.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_solve_meets_both_limits() {
        let e_star = 3.0e6 / (1.0 - 0.47 * 0.47);
        let (d, r): (Real, Real) = (1.0e-3, 5.0e-3);
        // no global compliance: Hertz
        let hertz = 4.0 / 3.0 * e_star * r.sqrt() * d * d.sqrt();
        assert!((series_force(e_star, d, 0.0, r) - hertz).abs() < 1e-12 * hertz);
        // a very compliant object: F -> depth / c
        let c = 1.0e-1;
        let f = series_force(e_star, d, c, r);
        // (the local Hertz part still takes ~1 % of the depth here)
        assert!(f < d / c && (f - d / c).abs() < 2e-2 * (d / c), "{f}");
        // in between: the relation holds
        let c = 2.0e-4;
        let f = series_force(e_star, d, c, r);
        let d_h = (3.0 * f / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
        assert!((d_h + c * f - d).abs() < 1e-12, "{}", d_h + c * f - d);
        // monotone in depth, zero without contact
        assert!(series_force(e_star, 2.0 * d, c, r) > f);
        assert_eq!(series_force(e_star, 0.0, c, r), 0.0);
        assert_eq!(series_force(e_star, -1.0, c, r), 0.0);
    }
}
