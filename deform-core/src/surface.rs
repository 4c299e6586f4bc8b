//! What the mesh worker draws for a model tier, for headless runs, the figures and the accuracy
//! study (the worker itself rebuilds the same from the scene snapshot, `mesh-worker`'s `scene`
//! module). Not servo-thread code: it runs once per frame, at graphics rate.
//!
//! | tier | surface |
//! |---|---|
//! | `skeleton` | its own load-path field plus the Hertz dent ([`crate::physical::field`]) |
//! | `precomputed` | the skeleton tier's field of the same object, corrected through the tier's anchor displacements ([`crate::physical::anchored`]) |
//! | `paper` | the anchors' motion interpolated over the surface, with the contact dents ([`crate::interp`]) |
//!
//! Units: displacements in metres, forces in newtons (as the tiers report them).
use crate::interp::{ContactInfluence, SurfaceInterpolator};
use crate::math::Vec3;
use crate::model::RegionReport;
use crate::physical::{
    AnchoredField, FieldLoad, PhysicalBuildError, PhysicalParameters, PhysicalSkeletonModel,
};
use crate::tiers::SceneModel;

/// What the mesh worker draws for a tier, for headless runs and the accuracy study (the worker
/// rebuilds the same from the scene snapshot): the `skeleton` tier's own load-path field; for
/// the `precomputed` tier, the skeleton tier's field of the same object corrected to pass
/// through the tier's anchor displacements ([`AnchoredField`]); for the `paper` tier, the
/// anchors' motion interpolated over the surface.
#[derive(Debug, Clone)]
pub struct TierSurface {
    interp: SurfaceInterpolator,
    /// The load paths and buffers of the `precomputed` tier's surface.
    anchored: Option<(Box<PhysicalSkeletonModel>, AnchoredField)>,
    contacts: Vec<ContactInfluence>,
    loads: Vec<FieldLoad>,
}

impl TierSurface {
    /// The surface of `model`, with the interpolator built for its anchors. `skeleton` gives
    /// the load paths a `precomputed` model's surface follows (the scene's
    /// `physical_parameters`); without it that tier's surface is the interpolation.
    ///
    /// # Errors
    ///
    /// [`PhysicalBuildError`] when the load paths cannot be built.
    pub fn new(
        model: &SceneModel,
        interp: SurfaceInterpolator,
        skeleton: Option<PhysicalParameters>,
        max_regions: usize,
    ) -> Result<Self, PhysicalBuildError> {
        let anchored = match (model, skeleton) {
            (SceneModel::Precomputed(m), Some(p)) => {
                let field = PhysicalSkeletonModel::new(m.object().clone(), m.anchors().clone(), p)?;
                let buffers =
                    AnchoredField::new(m.object().vertex_count(), m.anchors().len(), max_regions);
                Some((Box::new(field), buffers))
            }
            _ => None,
        };
        Ok(Self {
            interp,
            anchored,
            contacts: Vec::with_capacity(max_regions),
            loads: Vec::with_capacity(max_regions),
        })
    }

    /// Whether the surface is a load-path field (the `skeleton` tier, or the `precomputed`
    /// tier's anchored field), not the interpolation of the anchors.
    #[must_use]
    pub fn is_field(&self, model: &SceneModel) -> bool {
        matches!(model, SceneModel::Skeleton(_)) || self.anchored.is_some()
    }

    /// Writes the displacement of every vertex \[m\] for one tick's `regions` and
    /// `anchor_displacements` of `model` into `out`. Allocation-free (up to the `max_regions`
    /// given to [`new`](Self::new)).
    pub fn draw(
        &mut self,
        model: &SceneModel,
        regions: &[RegionReport],
        anchor_displacements: &[Vec3],
        out: &mut [Vec3],
    ) {
        self.loads.clear();
        let room = self.loads.capacity();
        self.loads
            .extend(regions.iter().take(room).map(RegionReport::field_load));
        if model.surface_field(&self.loads, out) {
            return;
        }
        if let Some((field, buffers)) = &mut self.anchored {
            let anchors = model.anchors().as_slice().iter().enumerate();
            buffers.apply(
                field,
                &mut self.interp,
                &self.loads,
                anchors.map(|(j, a)| {
                    (
                        j,
                        a.vertex,
                        anchor_displacements.get(j).copied().unwrap_or_default(),
                    )
                }),
                out,
            );
            return;
        }
        self.contacts.clear();
        let room = self.contacts.capacity();
        self.contacts
            .extend(regions.iter().take(room).map(RegionReport::influence));
        self.interp.apply(anchor_displacements, &self.contacts, out);
    }
}
