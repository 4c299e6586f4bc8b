//! The physics of one haptic tick, behind one trait.
//!
//! Everything that turns tool poses into forces and anchor displacements implements
//! [`Physics`]: the beam-skeleton model ([`BeamSkeletonModel`](crate::model::BeamSkeletonModel)),
//! a scene's assembled pipeline (the model plus exactly the force effects the scene calls for,
//! [`ServoPipeline`](crate::pipeline::ServoPipeline)) and the empty [`NoPhysics`] of the
//! loop-lateness baseline. The haptic server's servo thread, the headless runner, the figures,
//! the benchmarks and the accuracy study all call [`Physics::step`] with one [`TickOutput`], so
//! a new deformation model is one new type implementing this trait.
//!
//! ```text
//! in   tools[t]: world_T_tool, probe, velocity          (world frame, SI)
//! out  tool_forces[t]           force ON tool t [N] (what the user feels)
//!      tool_torques[t]          torque ON tool t about its centre [N m] (zero unless asked)
//!      anchor_displacements[j]  [m], anchor_forces[j] [N] (force the beams carry at anchor j)
//!      regions                  active contact regions, formation order
//!      faults                   StepFaults (all false on a clean tick)
//! ```
//!
//! Rules for implementors: `step` is allocation-free, lock-free and infallible, and writes only
//! finite numbers (a non-finite result is contained: zero force, last valid anchors, a flag).
//! `TickOutput` is sized once, by [`TickOutput::for_physics`] or [`TickOutput::new`], and
//! rewritten in place every tick.
use crate::contact::ToolState;
use crate::math::Vec3;
use crate::model::{RegionReport, StepFaults};

/// The physics of one tick (module docs).
pub trait Physics: Send {
    /// Number of anchors (the length of the anchor arrays of [`TickOutput`]).
    fn anchor_count(&self) -> usize;
    /// Most contact regions reported at once.
    fn max_regions(&self) -> usize;
    /// Most tools accepted.
    fn max_tools(&self) -> usize;
    /// One tick. Allocation-free, infallible, writes only finite numbers into `out`.
    fn step(&mut self, tools: &[ToolState], out: &mut TickOutput);
}

/// The output of one tick, allocated once and rewritten every tick.
#[derive(Debug, Clone, PartialEq)]
pub struct TickOutput {
    /// Force ON each tool \[N\] (what the user feels), one per tool.
    pub tool_forces: Vec<Vec3>,
    /// Torque ON each tool about its centre \[N m\] (zero unless the `torque` effect is on).
    pub tool_torques: Vec<Vec3>,
    /// Total displacement of each anchor \[m\].
    pub anchor_displacements: Vec<Vec3>,
    /// Beam force at each anchor, summed over regions \[N\].
    pub anchor_forces: Vec<Vec3>,
    /// Active regions in formation order (cleared and refilled within capacity).
    pub regions: Vec<RegionReport>,
    /// Fault flags of the tick.
    pub faults: StepFaults,
}

impl TickOutput {
    /// Buffers for `tools` tools, `anchors` anchors and up to `regions` regions.
    #[must_use]
    pub fn new(tools: usize, anchors: usize, regions: usize) -> Self {
        Self {
            tool_forces: vec![Vec3::zeros(); tools], // rt-ok: sized once in new
            tool_torques: vec![Vec3::zeros(); tools], // rt-ok: sized once in new
            anchor_displacements: vec![Vec3::zeros(); anchors], // rt-ok: sized once in new
            anchor_forces: vec![Vec3::zeros(); anchors], // rt-ok: sized once in new
            regions: Vec::with_capacity(regions),
            faults: StepFaults::default(),
        }
    }

    /// Starts a tick of a physics with `anchors` anchors that accepts at most `max_tools` tools:
    /// clears the faults and the regions, zeroes the tool forces and torques, and returns the
    /// tools both the physics and this output hold (the excess flagged `tools_exceeded`, a
    /// non-finite or invalid one flagged `non_finite_input`). `None` (with `output_mismatch`,
    /// nothing else written) when the anchor arrays hold another count. Allocation-free.
    pub fn begin<'t>(
        &mut self,
        tools: &'t [ToolState],
        anchors: usize,
        max_tools: usize,
    ) -> Option<&'t [ToolState]> {
        self.faults = StepFaults::default();
        self.regions.clear();
        self.tool_forces.iter_mut().for_each(|f| *f = Vec3::zeros());
        self.tool_torques
            .iter_mut()
            .for_each(|t| *t = Vec3::zeros());
        if self.anchor_displacements.len() != anchors || self.anchor_forces.len() != anchors {
            self.faults.output_mismatch = true;
            return None;
        }
        let usable = tools.len().min(max_tools).min(self.tool_forces.len());
        self.faults.tools_exceeded = usable < tools.len();
        let tools = &tools[..usable];
        self.faults.non_finite_input = tools.iter().any(|t| !t.is_valid());
        Some(tools)
    }

    /// Buffers sized for `physics` and `tools` tools.
    #[must_use]
    pub fn for_physics<P: Physics + ?Sized>(physics: &P, tools: usize) -> Self {
        Self::new(tools, physics.anchor_count(), physics.max_regions())
    }
}

/// Physics that computes nothing: zero force, anchors at rest. The loop-lateness baseline
/// (`haptic-server baseline`) and the benchmarks' empty tick; never used to serve a scene.
#[derive(Debug, Clone, Copy)]
pub struct NoPhysics {
    /// Anchors reported (all at rest).
    pub anchors: usize,
}

impl Physics for NoPhysics {
    fn anchor_count(&self) -> usize {
        self.anchors
    }
    fn max_regions(&self) -> usize {
        0
    }
    fn max_tools(&self) -> usize {
        1
    }
    fn step(&mut self, _tools: &[ToolState], out: &mut TickOutput) {
        out.faults = StepFaults::default();
        out.regions.clear();
    }
}

thread_local! {
    /// Region builds (a skeleton or a load-path build) run on this thread so far.
    static REGION_BUILDS: core::cell::Cell<u64> = const { core::cell::Cell::new(0) };
}

/// How many region builds (the `paper` tier's skeleton builds, the `skeleton` tier's
/// load-path builds) the calling thread has run since it started. The haptic server reads it
/// on its servo thread to show that no build runs there (issue 13: builds never delay a tick).
/// Allocation-free.
#[must_use]
pub fn region_builds_on_this_thread() -> u64 {
    REGION_BUILDS.with(core::cell::Cell::get)
}

/// Counts one region build on the calling thread.
pub(crate) fn count_region_build() {
    REGION_BUILDS.with(|c| c.set(c.get() + 1));
}
