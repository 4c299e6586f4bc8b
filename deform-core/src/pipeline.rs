//! The effect pipeline: the servo tick assembled from the scene's effects when it loads.
//!
//! "Simulate only the effects a scene calls for": a stage that the scene does not list is not
//! in the pipeline at all - it is neither computed and thrown away nor branched over on each
//! tick. The tick runs the stages of one `Vec<Box<dyn ForceStage>>` that holds exactly the
//! enabled force effects, after the beam-skeleton model itself.
//!
//! ```text
//! servo tick  = model.step                 contact -> force law -> skeleton -> anchors
//!                                          (contact_force law, straight_beams, circular_beams,
//!                                           tangential_load, anchor_release and multi_contact
//!                                           are fixed in the model's parameters at load: they
//!                                           decide what is BUILT, not a per-tick branch)
//!             + [contact_damping]          F_t += -c (v_t . n_k) n_k    per touching region k
//!             + [friction]                 F_t += -mu |F_n| v_s/|v_s|  (v_s: sliding velocity)
//!             + [torque]                   tau_t = sum_k (P_k - c_t) x F_k
//! worker frame = interpolation with the falloff chosen at load ([log_falloff] or linear ratio)
//! ```
//!
//! Signs: `F_t` is the force ON tool t (what the user feels) \[N\]; `v_t` the tool velocity
//! \[m/s\]; `n_k` the outward surface normal of region k; `P_k` its contact point; `c_t` the
//! tool centre. Damping opposes approach only while the tool moves into the surface
//! (v . n < 0) - the elastic object does not pull [our choice]. Friction uses a smoothed
//! Coulomb law, `|F_f| = mu |F_n| min(1, |v_s|/v_eps)`, v_eps = 1 mm/s, so a resting tool feels
//! no chatter [our choice; friction is not in the paper (docs/model.md §7 Q10)].
//!
//! Every stage counts its invocations ([`ServoPipeline::stage_counts`]); a test proves that
//! disabled effects are never invoked.
use crate::contact::ToolState;
use crate::math::{Real, Vec3};
use crate::model::{BeamSkeletonModel, StepOutput};
use crate::scene::EffectSpec;
use crate::skeleton::BeamKind;

/// Smoothing speed of the friction law \[m/s\].
const FRICTION_SMOOTHING_SPEED: Real = 1.0e-3;

/// What a force stage sees and may change.
pub struct ForceContext<'a> {
    /// The tools of this tick.
    pub tools: &'a [ToolState],
    /// The model's output of this tick (regions, forces); stages add to `tool_forces`.
    pub out: &'a mut StepOutput,
    /// Torque ON each tool about its centre \[N m\] (zero unless the torque effect is on).
    pub tool_torques: &'a mut [Vec3],
}

/// One optional effect of the servo tick.
pub trait ForceStage: Send {
    /// The effect's name, as the scene file spells it.
    fn name(&self) -> &'static str;
    /// Applies the effect. Must not allocate, lock or log.
    fn apply(&mut self, cx: &mut ForceContext<'_>);
}

/// Viscous contact damping along each region's normal.
struct ContactDamping {
    /// Damping coefficient c \[N s/m\].
    coefficient: Real,
}

impl ForceStage for ContactDamping {
    fn name(&self) -> &'static str {
        "contact_damping"
    }
    fn apply(&mut self, cx: &mut ForceContext<'_>) {
        for r in &cx.out.regions {
            let t = r.tool as usize;
            let (Some(tool), Some(f)) = (cx.tools.get(t), cx.out.tool_forces.get_mut(t)) else {
                continue;
            };
            let vn = tool.velocity.dot(&r.normal);
            if vn < 0.0 {
                *f -= self.coefficient * vn * r.normal.into_inner();
            }
        }
    }
}

/// Smoothed Coulomb friction against the tool's sliding velocity.
struct Friction {
    /// Coefficient mu \[-\].
    coefficient: Real,
}

impl ForceStage for Friction {
    fn name(&self) -> &'static str {
        "friction"
    }
    fn apply(&mut self, cx: &mut ForceContext<'_>) {
        for r in &cx.out.regions {
            let t = r.tool as usize;
            let (Some(tool), Some(f)) = (cx.tools.get(t), cx.out.tool_forces.get_mut(t)) else {
                continue;
            };
            let n = r.normal.into_inner();
            let slide = tool.velocity - tool.velocity.dot(&n) * n;
            let speed = slide.norm();
            let normal_force = r.force.dot(&n).abs();
            if speed > 0.0 && speed.is_finite() {
                let scale = (speed / FRICTION_SMOOTHING_SPEED).min(1.0);
                *f -= self.coefficient * normal_force * scale * slide / speed;
            }
        }
    }
}

/// Torque on each tool about its centre from the region forces.
struct Torque;

impl ForceStage for Torque {
    fn name(&self) -> &'static str {
        "torque"
    }
    fn apply(&mut self, cx: &mut ForceContext<'_>) {
        for tau in cx.tool_torques.iter_mut() {
            *tau = Vec3::zeros();
        }
        for r in &cx.out.regions {
            let t = r.tool as usize;
            let (Some(tool), Some(tau)) = (cx.tools.get(t), cx.tool_torques.get_mut(t)) else {
                continue;
            };
            let arm = r.point.coords - tool.world_t_tool.translation.vector;
            // r.force acts on the object; the tool feels its opposite.
            *tau += arm.cross(&(-r.force));
        }
    }
}

/// The servo tick's stages: the model, then exactly the enabled force effects.
pub struct ServoPipeline {
    model: BeamSkeletonModel,
    stages: Vec<Box<dyn ForceStage>>,
    model_calls: u64,
    stage_calls: Vec<u64>,
    beams_built: BeamsBuilt,
}

/// How many beams of each kind the model has built (counted at each skeleton (re)build).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BeamsBuilt {
    /// Straight beams.
    pub straight: u64,
    /// Circular beams.
    pub circular: u64,
}

/// Coefficients of the optional force effects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectCoefficients {
    /// Contact damping \[N s/m\].
    pub damping: Real,
    /// Coulomb friction coefficient \[-\].
    pub friction: Real,
}

impl ServoPipeline {
    /// Assembles the pipeline for `effects` around `model`. Only the enabled effects get a
    /// stage.
    pub fn new(model: BeamSkeletonModel, effects: &EffectSpec, k: EffectCoefficients) -> Self {
        let mut stages: Vec<Box<dyn ForceStage>> = Vec::new();
        if effects.contact_damping {
            stages.push(Box::new(ContactDamping {
                coefficient: k.damping,
            }));
        }
        if effects.friction {
            stages.push(Box::new(Friction {
                coefficient: k.friction,
            }));
        }
        if effects.torque {
            stages.push(Box::new(Torque));
        }
        let n = stages.len();
        Self {
            model,
            stages,
            model_calls: 0,
            stage_calls: vec![0; n],
            beams_built: BeamsBuilt::default(),
        }
    }

    /// One tick: the model, then each enabled stage. Allocation-free; non-finite results of a
    /// stage zero that tool's force and torque (the model already contains its own faults).
    pub fn tick(&mut self, tools: &[ToolState], out: &mut StepOutput, tool_torques: &mut [Vec3]) {
        self.model.step(tools, out);
        self.model_calls += 1;
        for r in out.regions.iter().filter(|r| r.rebuilt) {
            if let Some(sk) = self.model.skeleton_of(r.id) {
                for b in sk.beams() {
                    match b.kind {
                        BeamKind::Straight => self.beams_built.straight += 1,
                        BeamKind::Circular => self.beams_built.circular += 1,
                        BeamKind::None => {}
                    }
                }
            }
        }
        let mut cx = ForceContext {
            tools,
            out,
            tool_torques,
        };
        for (stage, calls) in self.stages.iter_mut().zip(&mut self.stage_calls) {
            stage.apply(&mut cx);
            *calls += 1;
        }
        for (f, tau) in cx
            .out
            .tool_forces
            .iter_mut()
            .zip(cx.tool_torques.iter_mut())
        {
            if !(f.iter().all(|x| x.is_finite()) && tau.iter().all(|x| x.is_finite())) {
                *f = Vec3::zeros();
                *tau = Vec3::zeros();
                cx.out.faults.non_finite_output = true;
            }
        }
    }

    /// The names of the stages in tick order (the model first).
    pub fn stage_names(&self) -> Vec<&'static str> {
        std::iter::once("beam_skeleton_model")
            .chain(self.stages.iter().map(|s| s.name()))
            .collect()
    }

    /// How often each stage ran, in tick order (the model first).
    pub fn stage_counts(&self) -> Vec<(&'static str, u64)> {
        std::iter::once(("beam_skeleton_model", self.model_calls))
            .chain(
                self.stages
                    .iter()
                    .zip(&self.stage_calls)
                    .map(|(s, c)| (s.name(), *c)),
            )
            .collect()
    }

    /// Beams built so far, by kind.
    pub fn beams_built(&self) -> BeamsBuilt {
        self.beams_built
    }

    /// The model.
    pub fn model(&self) -> &BeamSkeletonModel {
        &self.model
    }
}
