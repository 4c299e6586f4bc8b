//! The model tiers a scene picks with `[model] kind`, behind the one [`Physics`] trait.
//!
//! | tier | force the hand feels | shape the eye sees | needs |
//! |---|---|---|---|
//! | `paper` ([`BeamSkeletonModel`]) | the local Hertz-calibrated contact law at the probe's depth | beams from P to the anchors, anchor motion by the depth-share or released-end rule | the skeleton build per region |
//! | `skeleton` ([`PhysicalSkeletonModel`]) | local Hertz contact in series with the global compliance of the object's load paths to its support | the load paths' own displacement field at the anchors | a closed-form build per region |
//! | `precomputed` ([`PrecomputedModel`]) | local Hertz contact in series with the object's global compliance at P | the anchors' linear elastic response to the contact force | tables from the finite-element model, computed once per scene and cached |
//!
//! [`SceneModel`] is the tier a scene built; `ServoPipeline<SceneModel>` adds the scene's force
//! effects to either. [`crate::surface::TierSurface`] is what the mesh worker draws for it.
use crate::anchors::AnchorSet;
use crate::contact::ToolState;
use crate::math::Vec3;
use crate::mesh::ElasticObject;
use crate::model::{BeamSkeletonModel, BeamsBuilt};
use crate::physical::{FieldLoad, PhysicalParameters, PhysicalSkeletonModel};
use crate::physics::{Physics, TickOutput};
use crate::precomputed::PrecomputedModel;

/// The model tier of a scene (module docs).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // built once per scene; boxing buys nothing
pub enum SceneModel {
    /// The paper's beam-skeleton model.
    Paper(BeamSkeletonModel),
    /// The beam skeleton made physical: load paths to the support.
    Skeleton(PhysicalSkeletonModel),
    /// The precomputed linear-elastic response.
    Precomputed(PrecomputedModel),
}

impl SceneModel {
    /// The tier's name, as the scene file spells it.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Paper(_) => "paper",
            Self::Skeleton(_) => "skeleton",
            Self::Precomputed(_) => "precomputed",
        }
    }

    /// The elastic object.
    #[must_use]
    pub fn object(&self) -> &ElasticObject {
        match self {
            Self::Paper(m) => m.object(),
            Self::Skeleton(m) => m.object(),
            Self::Precomputed(m) => m.object(),
        }
    }

    /// The anchors.
    #[must_use]
    pub fn anchors(&self) -> &AnchorSet {
        match self {
            Self::Paper(m) => m.anchors(),
            Self::Skeleton(m) => m.anchors(),
            Self::Precomputed(m) => m.anchors(),
        }
    }

    /// The beam-skeleton model, for the `paper` tier.
    #[must_use]
    pub fn skeleton_model(&self) -> Option<&BeamSkeletonModel> {
        match self {
            Self::Paper(m) => Some(m),
            Self::Skeleton(_) | Self::Precomputed(_) => None,
        }
    }

    /// Forgets every contact region and the state it held (every tier).
    pub fn reset(&mut self) {
        match self {
            Self::Paper(m) => m.reset(),
            Self::Skeleton(m) => m.reset(),
            Self::Precomputed(m) => m.reset(),
        }
    }

    /// The `skeleton` tier's parameters (`None` for the other tiers).
    #[must_use]
    pub fn physical_parameters(&self) -> Option<&PhysicalParameters> {
        match self {
            Self::Skeleton(m) => Some(m.parameters()),
            Self::Paper(_) | Self::Precomputed(_) => None,
        }
    }

    /// Writes the tier's own surface field for the loads of one frame into `out` \[m\] and
    /// returns `true`, or returns `false` (leaving `out` alone) for a tier whose surface is the
    /// interpolation of its anchors' motion (`paper`, `precomputed`). See
    /// [`PhysicalSkeletonModel::surface_field`].
    pub fn surface_field(&self, loads: &[FieldLoad], out: &mut [Vec3]) -> bool {
        match self {
            Self::Skeleton(m) => {
                m.surface_field(loads, out);
                true
            }
            Self::Paper(_) | Self::Precomputed(_) => false,
        }
    }

    /// Beams built so far by kind (none in a tier without beams).
    #[must_use]
    pub fn beams_built(&self) -> BeamsBuilt {
        self.skeleton_model()
            .map(BeamSkeletonModel::beams_built)
            .unwrap_or_default()
    }
}

impl Physics for SceneModel {
    fn anchor_count(&self) -> usize {
        match self {
            Self::Paper(m) => m.anchor_count(),
            Self::Skeleton(m) => m.anchor_count(),
            Self::Precomputed(m) => m.anchor_count(),
        }
    }

    fn max_regions(&self) -> usize {
        match self {
            Self::Paper(m) => Physics::max_regions(m),
            Self::Skeleton(m) => m.max_regions(),
            Self::Precomputed(m) => m.max_regions(),
        }
    }

    fn max_tools(&self) -> usize {
        match self {
            Self::Paper(m) => Physics::max_tools(m),
            Self::Skeleton(m) => m.max_tools(),
            Self::Precomputed(m) => m.max_tools(),
        }
    }

    fn step(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        match self {
            Self::Paper(m) => m.step(tools, out),
            Self::Skeleton(m) => m.step(tools, out),
            Self::Precomputed(m) => m.step(tools, out),
        }
    }
}
