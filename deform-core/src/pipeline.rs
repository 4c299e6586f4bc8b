//! The effect pipeline: the servo tick assembled from the scene's effects when it loads.
//!
//! "Simulate only the effects a scene calls for": a stage that the scene does not list is not
//! in the pipeline at all - it is neither computed and thrown away nor branched over on each
//! tick. [`ServoPipeline`] is the scene's [`Physics`]: it runs the model, then the effects of one
//! `Vec<Box<dyn ForceEffect>>` that holds exactly the enabled force effects.
//!
//! ```text
//! servo tick  = model.step                 contact -> force law -> skeleton -> anchors
//!                                          (contact_force law, straight_beams, circular_beams,
//!                                           tangential_load and multi_contact; [model]
//!                                           anchor_motion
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
//! disabled effects are never invoked. The model's own optional work (straight and circular
//! beams, the tangential load, the released-end rule, multi-contact) is counted by the model
//! ([`BeamSkeletonModel::beams_built`]).
use crate::contact::ToolState;
use crate::math::{Real, Vec3};
use crate::model::BeamSkeletonModel;
use crate::physics::{Physics, TickOutput};
use crate::scene::EffectSpec;

/// Smoothing speed of the friction law \[m/s\].
const FRICTION_SMOOTHING_SPEED: Real = 1.0e-3;

/// One optional force effect of the servo tick: it reads the model's output of this tick and
/// adds to the tool forces or torques.
pub trait ForceEffect: Send {
    /// The effect's name, as the scene file spells it.
    fn name(&self) -> &'static str;
    /// Applies the effect to `out` (the model's output of this tick). Must not allocate, lock
    /// or log.
    fn apply(&mut self, tools: &[ToolState], out: &mut TickOutput);
}

/// Viscous contact damping along each region's normal.
struct ContactDamping {
    /// Damping coefficient c \[N s/m\].
    coefficient: Real,
}

impl ForceEffect for ContactDamping {
    fn name(&self) -> &'static str {
        "contact_damping"
    }
    fn apply(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        for r in &out.regions {
            let t = r.tool as usize;
            let (Some(tool), Some(f)) = (tools.get(t), out.tool_forces.get_mut(t)) else {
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

impl ForceEffect for Friction {
    fn name(&self) -> &'static str {
        "friction"
    }
    fn apply(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        for r in &out.regions {
            let t = r.tool as usize;
            let (Some(tool), Some(f)) = (tools.get(t), out.tool_forces.get_mut(t)) else {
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

impl ForceEffect for Torque {
    fn name(&self) -> &'static str {
        "torque"
    }
    fn apply(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        for tau in out.tool_torques.iter_mut() {
            *tau = Vec3::zeros();
        }
        for r in &out.regions {
            let t = r.tool as usize;
            let (Some(tool), Some(tau)) = (tools.get(t), out.tool_torques.get_mut(t)) else {
                continue;
            };
            let arm = r.point.coords - tool.world_t_tool.translation.vector;
            // r.force acts on the object; the tool feels its opposite.
            *tau += arm.cross(&(-r.force));
        }
    }
}

/// The servo tick's stages: the model, then exactly the enabled force effects. The scene's
/// [`Physics`].
pub struct ServoPipeline<M: Physics = BeamSkeletonModel> {
    model: M,
    effects: Vec<Box<dyn ForceEffect>>,
    model_calls: u64,
    effect_calls: Vec<u64>,
}

impl<M: Physics> core::fmt::Debug for ServoPipeline<M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ServoPipeline")
            .field("stages", &self.stage_names())
            .finish_non_exhaustive()
    }
}

/// Coefficients of the optional force effects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectCoefficients {
    /// Contact damping \[N s/m\].
    pub damping: Real,
    /// Coulomb friction coefficient \[-\].
    pub friction: Real,
}

impl<M: Physics> ServoPipeline<M> {
    /// Assembles the pipeline for `effects` around `model`. Only the enabled force effects get
    /// a stage.
    pub fn new(model: M, effects: &EffectSpec, k: EffectCoefficients) -> Self {
        let mut stages: Vec<Box<dyn ForceEffect>> = Vec::new(); // rt-ok: assembled once in new
        if effects.contact_damping {
            let damping = ContactDamping {
                coefficient: k.damping,
            };
            stages.push(Box::new(damping)); // rt-ok: assembled once in new
        }
        if effects.friction {
            let friction = Friction {
                coefficient: k.friction,
            };
            stages.push(Box::new(friction)); // rt-ok: assembled once in new
        }
        if effects.torque {
            stages.push(Box::new(Torque)); // rt-ok: assembled once in new
        }
        let n = stages.len();
        Self {
            model,
            effects: stages,
            model_calls: 0,
            effect_calls: vec![0; n], // rt-ok: assembled once in new
        }
    }

    /// The names of the stages in tick order (the model first).
    pub fn stage_names(&self) -> Vec<&'static str> {
        std::iter::once("beam_skeleton_model")
            .chain(self.effects.iter().map(|s| s.name()))
            .collect()
    }

    /// How often each stage ran, in tick order (the model first).
    pub fn stage_counts(&self) -> Vec<(&'static str, u64)> {
        std::iter::once(("beam_skeleton_model", self.model_calls))
            .chain(
                self.effects
                    .iter()
                    .zip(&self.effect_calls)
                    .map(|(s, c)| (s.name(), *c)),
            )
            .collect()
    }

    /// The model, to configure it before the loop starts (e.g. where its builds run).
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// The model.
    #[must_use]
    pub fn model(&self) -> &M {
        &self.model
    }
}

impl<M: Physics> Physics for ServoPipeline<M> {
    fn anchor_count(&self) -> usize {
        self.model.anchor_count()
    }

    fn max_regions(&self) -> usize {
        self.model.max_regions()
    }

    fn max_tools(&self) -> usize {
        self.model.max_tools()
    }

    /// One tick: the model, then each enabled effect. Allocation-free; non-finite results of
    /// an effect zero that tool's force and torque (the model already contains its own faults).
    fn step(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        self.model.step(tools, out);
        self.model_calls += 1;
        for (effect, calls) in self.effects.iter_mut().zip(&mut self.effect_calls) {
            effect.apply(tools, out);
            *calls += 1;
        }
        for (f, tau) in out.tool_forces.iter_mut().zip(out.tool_torques.iter_mut()) {
            if !(f.iter().all(|x| x.is_finite()) && tau.iter().all(|x| x.is_finite())) {
                *f = Vec3::zeros();
                *tau = Vec3::zeros();
                out.faults.non_finite_output = true;
            }
        }
    }
}
