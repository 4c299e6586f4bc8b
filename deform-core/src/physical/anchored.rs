//! The surface of a tier that knows its anchors exactly but not the field between them (the
//! `precomputed` tier): the `skeleton` tier's load-path field, corrected so that it passes
//! through the tier's own anchor displacements.
//!
//! # Model
//!
//! The precomputed tier's tables hold the finite-element response at the anchors, not between
//! every pair of surface points, so the field between the anchors has to come from somewhere.
//! Interpolating the anchors alone misses every shape the anchors do not span (the dimple of a
//! shell between two anchors, the bulge of a solid under the probe: a relative L2 error of
//! 2.3 on the half shell, docs/tiers.md). Here the shape comes from the load paths, and the
//! anchors pin it to the precomputed values:
//!
//! ```text
//! u_s(x)  = sum_k [ G_k(x) F_k + dent_k(x) ]        the skeleton tier's field (crate::physical::field)
//!                                                   for the tier's own forces F_k
//! r_j     = U_j - u_s(A_j)                          residual at anchor j (U_j: the tier's anchor motion)
//! u(x)    = u_s(x) + I[r](x)                        I: the surface interpolation of the anchors
//!                                                   (crate::interp), with every contact region
//!                                                   as a zero-displacement contact
//! ```
//!
//! `I[r]` is exact at the anchors (`u(A_j) = U_j`), zero on the support, and fades to zero
//! towards each contact point P_k with the interpolation's own falloff, so the drawn surface
//! still meets the probe where the skeleton field puts it; an anchor inside a contact region
//! (within its radius of P_k) takes the field's value, not the tier's \[our choice: the tier's
//! anchor motion is its global response, without the local dent under the probe\]. The correction is as
//! smooth as the interpolation; it is small where the load paths are right (on the ring the
//! skeleton anchors are within 20-30 % of the finite-element motion).
//!
//! Cost: the skeleton field, O(V K), plus one interpolation pass, O(V k) and one distance pass
//! per contact. Allocation-free after [`AnchoredField::new`].
//!
//! # Units and signs
//!
//! SI: \[m\], \[N\]; `F_k` is the force ON the object (as in [`FieldLoad`]).
use super::PhysicalSkeletonModel;
use super::field::FieldLoad;
use crate::interp::{ContactInfluence, SurfaceInterpolator};
use crate::math::Vec3;

/// Buffers of the corrected field (module docs), sized once.
#[derive(Debug, Clone)]
pub struct AnchoredField {
    residual: Vec<Vec3>,
    correction: Vec<Vec3>,
    contacts: Vec<ContactInfluence>,
}

impl AnchoredField {
    /// Buffers for `vertices` vertices, `anchors` anchors and up to `max_contacts` regions.
    #[must_use]
    pub fn new(vertices: usize, anchors: usize, max_contacts: usize) -> Self {
        Self {
            residual: vec![Vec3::zeros(); anchors],
            correction: vec![Vec3::zeros(); vertices],
            contacts: Vec::with_capacity(max_contacts),
        }
    }

    /// Writes the corrected field of one frame into `out` \[m\] (module docs): the load-path
    /// field of `field` for `loads`, plus the interpolation by `interp` of the residuals at the
    /// anchors. `anchors` yields, per anchor, its index in `interp`, its vertex and the tier's
    /// displacement of it \[m\]; anchors out of range and non-finite values count as zero
    /// residual. Allocation-free (at most the `max_contacts` given to [`new`](Self::new) regions
    /// fade the correction).
    pub fn apply(
        &mut self,
        field: &PhysicalSkeletonModel,
        interp: &mut SurfaceInterpolator,
        loads: &[FieldLoad],
        anchors: impl IntoIterator<Item = (usize, u32, Vec3)>,
        out: &mut [Vec3],
    ) {
        field.surface_field(loads, out);
        self.correct(interp, loads, anchors, out);
    }

    /// The correction step of [`apply`](Self::apply) alone, for a caller that evaluated the
    /// load-path field into `out` itself (the mesh worker does, in chunks on every core): adds
    /// the interpolated anchor residuals to `out`. Allocation-free.
    pub fn correct(
        &mut self,
        interp: &mut SurfaceInterpolator,
        loads: &[FieldLoad],
        anchors: impl IntoIterator<Item = (usize, u32, Vec3)>,
        out: &mut [Vec3],
    ) {
        self.residual.fill(Vec3::zeros());
        for (j, vertex, target) in anchors {
            let (Some(r), Some(at)) = (self.residual.get_mut(j), out.get(vertex as usize)) else {
                continue;
            };
            let d = target - at;
            if d.iter().all(|c| c.is_finite()) {
                *r = d;
            }
        }
        self.contacts.clear();
        let room = self.contacts.capacity();
        self.contacts
            .extend(loads.iter().take(room).map(|l| ContactInfluence {
                point: l.point,
                displacement: Vec3::zeros(),
                radius: l.radius,
            }));
        let n = out.len().min(self.correction.len());
        interp.apply(&self.residual, &self.contacts, &mut self.correction[..n]);
        for (o, c) in out[..n].iter_mut().zip(&self.correction) {
            *o += c;
        }
    }
}
