//! The `skeleton` tier's surface field: the displacement of every surface vertex, evaluated from
//! the same load paths that move the anchors, plus the local contact's dent. This is what the
//! mesh worker draws for this tier; interpolating the anchors' motion over the surface instead
//! misses every shape that is not spanned by the anchors (a shell's dimple between two anchors,
//! the bulge of a solid under the probe).
//!
//! # Model
//!
//! For the loaded regions k of one frame (point P_k, outward normal n_k, rest depth delta_k, the
//! force F_k ON the object, all as the servo published them):
//!
//! ```text
//! u(x)      = sum_k [ G_k(x) F_k + dent_k(x) ]          x a surface vertex; u = 0 on the support
//! G_k(x)    the load-path response at x for a unit force at P_k (the anchors' G_jk, at x)
//! d_k       = max(0, delta_k - (n_k . C_k n_k) |F_k|)   the local (Hertz) share of the depth
//! a_k       = 3 |F_k| / (4 E* d_k)                       Hertz contact radius (F = 4/3 E* a d)
//! dent_k(x) = -n_k h(rho / a_k) d_k                      on the loaded side (n(x) . n_k > 0)
//! h(s)      = 1 - s^2 / 2                                s <= 1 (the probe's imprint)
//!           = ((2 - s^2) asin(1/s) + sqrt(s^2 - 1)) / pi s > 1 (Hertz, Johnson 1985 eq. 3.42)
//! rho       = |x - P_k|
//! ```
//!
//! The dent is the exact half-space profile of the local share of the depth, so the drawn surface
//! meets the probe where the probe is; its far field is Boussinesq's `(1 - nu^2) |F| / (pi E rho)`.
//! For the `solid` family the load path carries a (calibrated) half-space field too, so near P the
//! two add; cutting the dent's tail instead leaves a step at `rho = a` and changed the surface
//! error against the finite-element model by less than 0.04 (docs/tiers.md) \[our choice\].
//!
//! Cost: one response per vertex and region (the same closed forms as one anchor; the ring's beam
//! field from a table of stations along each half ring), with no allocation; O(V K).
//!
//! # Units and signs
//!
//! SI: \[m\], \[N\]. Normals point out of the object; the dent moves into it.
//!
//! # Reference
//!
//! K. L. Johnson, *Contact Mechanics*, 1985, §3.4 and §4.2 (the Hertz surface displacement).

use super::PhysicalSkeletonModel;
use crate::math::{Point3, Real, UnitVec3, Vec3};
use std::f64::consts::PI;

/// One loaded region of a frame, as the surface field needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldLoad {
    /// Contact point P on the rest surface \[m\].
    pub point: Point3,
    /// Outward normal at P.
    pub normal: UnitVec3,
    /// The probe's rest depth below P \[m\] (the depth the force law used).
    pub depth: Real,
    /// Equivalent contact radius of the region \[m\] (floors the solid's response distance).
    pub radius: Real,
    /// Force applied BY THE TOOL TO THE OBJECT at P \[N\].
    pub force: Vec3,
}

impl FieldLoad {
    fn is_usable(&self) -> bool {
        self.point.coords.iter().all(|c| c.is_finite())
            && self.normal.iter().all(|c| c.is_finite())
            && self.force.iter().all(|c| c.is_finite())
            && self.depth.is_finite()
            && self.radius.is_finite()
    }
}

/// The Hertz surface displacement over the approach, `h(rho / a)` (module docs).
#[must_use]
pub fn hertz_profile(s: Real) -> Real {
    if s <= 1.0 {
        1.0 - 0.5 * s * s
    } else {
        ((2.0 - s * s) * (1.0 / s).asin() + (s * s - 1.0).sqrt()) / PI
    }
}

impl PhysicalSkeletonModel {
    /// Writes the displacement of every vertex \[m\] for the loads of one frame into `out`
    /// (module docs). `out` shorter than the vertex count is written up to its length; loads with
    /// non-finite values are skipped; the output is finite. Allocation-free.
    pub fn surface_field(&self, loads: &[FieldLoad], out: &mut [Vec3]) {
        self.surface_field_range(loads, 0, out);
    }

    /// [`surface_field`](Self::surface_field) for the vertices `first..first + out.len()` only
    /// (clipped to the mesh), into `out`: the same numbers, bit for bit, as the whole field
    /// there, so disjoint ranges can be evaluated in parallel (the mesh worker does, one range
    /// per chunk of vertices). Each call prepares every load once (its nearest vertex through
    /// the surface's hierarchy, its compliance), then visits only its own vertices.
    /// Allocation-free.
    pub fn surface_field_range(&self, loads: &[FieldLoad], first: usize, out: &mut [Vec3]) {
        let all = self.object.positions();
        let first = first.min(all.len());
        let n = out.len().min(all.len() - first);
        let positions = &all[first..first + n];
        let normals = &self.object.normals()[first..first + n];
        let support = &self.object.support()[first..first + n];
        out[..n].fill(Vec3::zeros());
        for load in loads.iter().filter(|l| l.is_usable()) {
            let magnitude = load.force.norm();
            if magnitude <= 0.0 {
                continue;
            }
            let curvature = self
                .nearest_vertex(&load.point)
                .and_then(|v| self.object.mean_curvature().get(v).copied())
                .unwrap_or(0.0);
            let nk = load.normal.into_inner();
            let targets = (0..n).map(|v| {
                (
                    positions[v],
                    normals[v].into_inner(),
                    self.support_distance_of(first + v),
                )
            });
            let site = super::LoadSite {
                point: load.point,
                normal: load.normal,
                radius: load.radius,
                curvature,
            };
            let compliance =
                self.responses_to(&site, targets, true, |v, g| out[v] += g * load.force);
            // the local share of the depth and its Hertz dent
            let local = (load.depth - nk.dot(&(compliance * nk)) * magnitude).max(0.0);
            if local <= 0.0 {
                continue;
            }
            let a = (0.75 * magnitude / (self.e_star * local))
                .max(self.object.mean_edge_length() * 1e-3);
            for (v, o) in out[..n].iter_mut().enumerate() {
                if normals[v].dot(&nk) <= 0.0 {
                    continue;
                }
                let s = (positions[v] - load.point).norm() / a;
                *o -= nk * (hertz_profile(s) * local);
            }
        }
        for (o, s) in out[..n].iter_mut().zip(support) {
            if *s || !o.iter().all(|c| c.is_finite()) {
                *o = Vec3::zeros();
            }
        }
    }

    /// The vertex nearest to `p`, `None` for an empty mesh: among the vertices of the nearest
    /// triangle (through the contact tracker's hierarchy, O(log T)) and their neighbours, which
    /// holds it for a point on or near the surface; a scan of every vertex when the hierarchy
    /// finds nothing.
    fn nearest_vertex(&self, p: &Point3) -> Option<usize> {
        let positions = self.object.positions();
        let triangles = self.object.mesh().triangles();
        let mut work = crate::mesh::BvhWork::default();
        let Some(hit) =
            self.tracker
                .bvh()
                .nearest(positions, triangles, p, p, Real::INFINITY, None, &mut work)
        else {
            return nearest_vertex(positions, p);
        };
        let face = triangles.get(hit.face as usize)?;
        let distance = |v: u32| {
            positions
                .get(v as usize)
                .map_or(Real::INFINITY, |x| (x - p).norm_squared())
        };
        let mut best = (Real::INFINITY, face[0]);
        for &v in face {
            for &w in std::iter::once(&v).chain(self.object.neighbours(v)) {
                let d = distance(w);
                if d < best.0 || (d == best.0 && w < best.1) {
                    best = (d, w);
                }
            }
        }
        Some(best.1 as usize)
    }
}

/// The vertex nearest to `p`, `None` for an empty mesh (a scan of every vertex).
fn nearest_vertex(positions: &[Point3], p: &Point3) -> Option<usize> {
    positions
        .iter()
        .enumerate()
        .map(|(v, x)| (v, (x - p).norm_squared()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(v, _)| v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_profile_is_continuous_and_decays_as_boussinesq() {
        // inside: the imprint; at the edge both branches give 1/2 (Johnson eq. 3.42)
        assert!((hertz_profile(1.0) - 0.5).abs() < 1e-12);
        assert!((hertz_profile(1.0 + 1e-9) - 0.5).abs() < 1e-6);
        // far: h -> 4 / (3 pi s), the point load's 1/rho (F = 4/3 E* a d)
        for s in [20.0, 50.0, 200.0] {
            let far = 4.0 / (3.0 * PI * s);
            assert!(
                (hertz_profile(s) / far - 1.0).abs() < 2.0 / (s * s),
                "s = {s}"
            );
        }
        // monotone decreasing
        let mut last = hertz_profile(0.0);
        for i in 1..400 {
            let h = hertz_profile(i as Real * 0.05);
            assert!(h < last);
            last = h;
        }
    }
}
