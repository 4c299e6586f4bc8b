//! The physics stage of the tick: contact -> force -> skeleton -> anchor displacements.
//!
//! The servo loop talks to the physics through the small [`ForceStage`] trait, so the loop,
//! its tests and its benches do not depend on how the model is assembled. The production
//! stage is [`ModelStage`], a thin adapter over `deform_core::model::BeamSkeletonModel`
//! (its `step` is allocation-free; this adapter copies its output into the server's
//! [`StageOutput`], also allocation-free).
//!
//! ```text
//! in   tools[t]: world_T_tool, probe, velocity        (world frame, SI)
//! out  tool_forces[t]   force ON tool t [N] (what the user feels)
//!      anchor_displacements[j] [m], anchor_forces[j] [N]
//!      regions          active contact regions in formation order (wire type)
//!      faults           STAGE_* bits
//! ```
use deform_core::contact::ToolState;
use deform_core::mesh::ElasticObject;
use deform_core::model::{BeamSkeletonModel, ModelBuildError, ModelParameters, StepOutput};
use deform_core::pipeline::ServoPipeline;
use shm_protocol::ContactRegion;

use crate::math::Vec3;

/// Stage fault bit: a tool pose or probe was not finite (that tool was ignored).
pub const STAGE_NON_FINITE_INPUT: u32 = 1 << 8;
/// Stage fault bit: a computed value was not finite (zero force, last valid anchors held).
pub const STAGE_NON_FINITE_OUTPUT: u32 = 1 << 9;
/// Stage fault bit: more contact regions than the capacity; the excess was dropped.
pub const STAGE_CONTACTS_EXCEEDED: u32 = 1 << 10;
/// Stage fault bit: more tools than the capacity; the excess was ignored.
pub const STAGE_TOOLS_EXCEEDED: u32 = 1 << 11;
/// Stage fault bit: a region's skeleton could not be built (force rendered, no deformation).
pub const STAGE_SKELETON_FAILED: u32 = 1 << 12;
/// Stage fault bit: output buffers sized for another model.
pub const STAGE_OUTPUT_MISMATCH: u32 = 1 << 13;

/// Fault bits after which the force must ramp to zero (the others are degradations the
/// model contains itself).
pub const STAGE_FATAL: u32 = STAGE_NON_FINITE_OUTPUT | STAGE_OUTPUT_MISMATCH;

/// The output buffers of a stage, sized once by [`StageOutput::new`].
#[derive(Debug, Clone)]
pub struct StageOutput {
    /// Force ON each tool \[N\].
    pub tool_forces: Vec<Vec3>,
    /// Torque ON each tool \[N·m\] (zero unless the scene's `torque` effect is on).
    pub tool_torques: Vec<Vec3>,
    /// Total displacement of each anchor \[m\].
    pub anchor_displacements: Vec<Vec3>,
    /// Beam force at each anchor \[N\].
    pub anchor_forces: Vec<Vec3>,
    /// Active regions, formation order; cleared and refilled within capacity.
    pub regions: Vec<ContactRegion>,
    /// `STAGE_*` fault bits of this step.
    pub faults: u32,
}

impl StageOutput {
    /// Buffers for `tools` tools, `anchors` anchors and up to `regions` regions.
    pub fn new(tools: usize, anchors: usize, regions: usize) -> Self {
        Self {
            tool_forces: vec![Vec3::zeros(); tools], // rt-ok: sized once in new
            tool_torques: vec![Vec3::zeros(); tools], // rt-ok: sized once in new
            anchor_displacements: vec![Vec3::zeros(); anchors], // rt-ok: sized once in new
            anchor_forces: vec![Vec3::zeros(); anchors], // rt-ok: sized once in new
            regions: Vec::with_capacity(regions),
            faults: 0,
        }
    }
}

/// The physics of one tick.
pub trait ForceStage: Send {
    /// Number of anchors (length of the anchor arrays).
    fn anchor_count(&self) -> usize;
    /// Most regions reported at once.
    fn max_regions(&self) -> usize;
    /// Most tools accepted.
    fn max_tools(&self) -> usize;
    /// One step. Must be allocation-free, infallible and write only finite numbers.
    fn step(&mut self, tools: &[ToolState], out: &mut StageOutput);
}

/// The production stage: `deform_core`'s beam-skeleton model.
#[derive(Debug)]
pub struct ModelStage {
    model: BeamSkeletonModel,
    out: StepOutput,
    tools: usize,
}

impl ModelStage {
    /// Builds the model for `object` and sizes its output for `tools` tools.
    ///
    /// # Errors
    ///
    /// The model's [`ModelBuildError`].
    pub fn new(
        object: ElasticObject,
        params: &ModelParameters,
        tools: usize,
    ) -> Result<Self, ModelBuildError> {
        let model = BeamSkeletonModel::new(object, params)?;
        let out = StepOutput::new(&model, tools);
        Ok(Self { model, out, tools })
    }

    /// The model.
    pub fn model(&self) -> &BeamSkeletonModel {
        &self.model
    }
}

impl ForceStage for ModelStage {
    fn anchor_count(&self) -> usize {
        self.model.anchors().len()
    }

    fn max_regions(&self) -> usize {
        self.model.parameters().max_contacts
    }

    fn max_tools(&self) -> usize {
        self.tools
    }

    fn step(&mut self, tools: &[ToolState], out: &mut StageOutput) {
        self.model.step(tools, &mut self.out);
        export(&self.out, out);
    }
}

/// A scene's stage: the beam-skeleton model plus exactly the force effects the scene calls
/// for (`deform_core::pipeline::ServoPipeline`: contact damping, friction, torque).
pub struct PipelineStage {
    pipeline: ServoPipeline,
    out: StepOutput,
    torques: Vec<Vec3>,
    tools: usize,
}

impl core::fmt::Debug for PipelineStage {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PipelineStage")
            .field("stages", &self.pipeline.stage_names())
            .finish_non_exhaustive()
    }
}

impl PipelineStage {
    /// Wraps `pipeline`, sizing its output for `tools` tools.
    pub fn new(pipeline: ServoPipeline, tools: usize) -> Self {
        let out = StepOutput::new(pipeline.model(), tools);
        Self {
            pipeline,
            out,
            torques: vec![Vec3::zeros(); tools], // rt-ok: sized once in new
            tools,
        }
    }

    /// The model.
    pub fn model(&self) -> &BeamSkeletonModel {
        self.pipeline.model()
    }

    /// The names of the effect stages assembled (in order).
    pub fn stage_names(&self) -> Vec<&'static str> {
        self.pipeline.stage_names()
    }
}

impl ForceStage for PipelineStage {
    fn anchor_count(&self) -> usize {
        self.pipeline.model().anchors().len()
    }

    fn max_regions(&self) -> usize {
        self.pipeline.model().parameters().max_contacts
    }

    fn max_tools(&self) -> usize {
        self.tools
    }

    fn step(&mut self, tools: &[ToolState], out: &mut StageOutput) {
        self.pipeline.tick(tools, &mut self.out, &mut self.torques);
        export(&self.out, out);
        copy_into(&mut out.tool_torques, &self.torques);
    }
}

/// Copies a model step's output into the server's buffers (allocation-free).
fn export(o: &StepOutput, out: &mut StageOutput) {
    let f = o.faults;
    out.faults = (if f.non_finite_input {
        STAGE_NON_FINITE_INPUT
    } else {
        0
    }) | (if f.non_finite_output {
        STAGE_NON_FINITE_OUTPUT
    } else {
        0
    }) | (if f.contacts_exceeded {
        STAGE_CONTACTS_EXCEEDED
    } else {
        0
    }) | (if f.tools_exceeded {
        STAGE_TOOLS_EXCEEDED
    } else {
        0
    }) | (if f.skeleton_failed {
        STAGE_SKELETON_FAILED
    } else {
        0
    }) | (if f.output_mismatch {
        STAGE_OUTPUT_MISMATCH
    } else {
        0
    });
    copy_into(&mut out.tool_forces, &o.tool_forces);
    copy_into(&mut out.anchor_displacements, &o.anchor_displacements);
    copy_into(&mut out.anchor_forces, &o.anchor_forces);
    out.regions.clear();
    let cap = out.regions.capacity();
    for r in o.regions.iter().take(cap) {
        out.regions.push(ContactRegion {
            id: r.id,
            tool: r.tool,
            rebuilt: u8::from(r.rebuilt),
            reserved: 0,
            point: [r.point.x, r.point.y, r.point.z],
            normal: [r.normal.x, r.normal.y, r.normal.z],
            depth: r.depth,
            area: r.area,
            radius: r.radius,
            force: [r.force.x, r.force.y, r.force.z],
        });
    }
}

fn copy_into(dst: &mut [Vec3], src: &[Vec3]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
}

/// A stage that computes nothing (zero force, anchors at rest): the loop-lateness baseline
/// of `haptic-server baseline` and the benches' "empty tick". Never used to serve a scene.
#[derive(Debug, Clone, Copy)]
pub struct NoPhysics {
    /// Anchors reported (all at rest).
    pub anchors: usize,
}

impl ForceStage for NoPhysics {
    fn anchor_count(&self) -> usize {
        self.anchors
    }
    fn max_regions(&self) -> usize {
        0
    }
    fn max_tools(&self) -> usize {
        1
    }
    fn step(&mut self, _tools: &[ToolState], out: &mut StageOutput) {
        out.faults = 0;
        out.regions.clear();
    }
}
