//! The beam-skeleton model: contact -> force -> skeleton -> anchor displacements, for several
//! tools and several contact regions, one allocation-free [`BeamSkeletonModel::step`] per haptic
//! tick (docs/model.md §3.1-3.8, §3.10).
//!
//! # Model
//!
//! Per tick, with the tools' poses (see [`contact`](crate::contact) for detection, P, n_c, d, a_c):
//!
//! ```text
//! 1. detect and track the contact regions; they stay in formation order k = 1..K
//! 2. for k in formation order:
//!      A_j^(k) = A_j^0 + sum_{m<k} dU_j^(m)                   (§3.8, [paper])
//!      d_k = reach of the probe below P_k + s_k along -n_k,
//!          s_k = sum_j lambda_j(P_k) sum_{m<k} dU_j^(m)
//!          (sequential_geometry: the surface at P_k moved by the anchor-driven field of the
//!           regions m < k, lambda = the interpolation's Shepard weights; the local dents of
//!           earlier regions are left out [our choice]; without it d_k is the rest depth)
//!      on creation: freeze the force law of region k (Hertz-calibrated, force module)
//!          kappa_e = mean curvature at the deepest vertex, kappa_r = probe curvature
//!          D = depth_range or 0.3 t_min (object with a hole) / 0.1 bbox diagonal (solid)
//!      (re)build skeleton k at P_k with f = -n_c when the region is new, or when P_k or some
//!          A_j^(k) moved more than rebuild_tolerance since the last build   (linearity, item 10)
//!      |F_k| = law_k(d_k)
//!      F_k^j  = |F_k| g_j^(k)                               (anchor force, sums to F_k = |F_k| f_k)
//!      dU_j^(k) = d_k h_j^(k) (rule A) or |F_k| h_j^(k) (rule C)
//! 3. U_j = sum_k dU_j^(k);  anchor force_j = sum_k F_k^j
//!    force on tool t = -sum_{k of tool t} F_k = sum |F_k| n_c,k  (what the user feels)
//! ```
//!
//! A released region simply drops out of the sum (the material is elastic) \[our choice, §3.1\].
//! The force direction `f_k` is frozen with the skeleton, so the anchor forces of region k sum
//! to `F_k` exactly; the rebuild tolerance bounds how far it lags the current normal.
//!
//! # Faults
//!
//! `step` never panics and never writes a non-finite number: a non-finite tool pose, or a
//! non-finite result, gives zero tool forces, holds the last valid anchor state, and sets a
//! flag in [`StepFaults`]. Capacity overflows (more regions than `max_contacts`, more tools
//! than `max_tools`) drop the excess and set a flag.
//!
//! # Cost
//!
//! A tick with one region held (no rebuild) costs the contact queries - O(log T) per tool
//! through the triangles' bounding-volume hierarchy, independent of the vertex count (see
//! [`contact`](crate::contact), "Cost") - plus the gains, O(anchors x regions). A tick that
//! (re)builds a skeleton adds the build cost of one skeleton, O(anchors) sections and arc
//! tests. Measured costs: docs/performance-notes.md §2-3 and docs/model.md §3.10.
//!
//! # Units
//!
//! SI: \[m\], \[N\], \[Pa\].
//!
//! # Reference
//!
//! docs/model.md §3 (pipeline) and docs/runtime.md §2 (allocation-free, linearity).

use crate::anchors::{AnchorParameters, AnchorSelectError, AnchorSet};
use crate::contact::{ContactRegion, ContactTracker, ContactTrackerBuildError, ToolState};
use crate::force::{
    ForceCalibrateError, ForceLaw, ForceLawKind, HertzCalibration, effective_modulus,
};
use crate::interp::{InterpBuildError, InterpParameters, SurfaceInterpolator};
use crate::math::{Point3, Real, UnitVec3, Vec3};
use crate::mesh::ElasticObject;
use crate::physics::{Physics, TickOutput};
use crate::skeleton::{
    BeamKind, Skeleton, SkeletonBuildError, SkeletonBuilder, SkeletonInput, SkeletonParameters,
};

/// Which anchors the model uses.
#[derive(Debug, Clone, PartialEq)]
pub enum AnchorChoice {
    /// Select anchors with the anchor module's rule.
    Select(AnchorParameters),
    /// Use these vertices as anchors (validated by the anchor module).
    Explicit(Vec<u32>),
}

impl Default for AnchorChoice {
    /// The anchor module's default selection.
    fn default() -> Self {
        Self::Select(AnchorParameters::default())
    }
}

/// Every knob of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelParameters {
    /// The anchors. Default: the anchor module's default selection.
    pub anchors: AnchorChoice,
    /// The force law's shape. Default [`ForceLawKind::Duffing`].
    pub force_law: ForceLawKind,
    /// Working-depth range `D` of the Hertz fit \[m\]; `None` = 0.3 x minimum wall thickness for
    /// an object with a hole, 0.1 x bbox diagonal for a solid (§3.3). Default `None`.
    pub depth_range: Option<Real>,
    /// Rebuild a region's skeleton when P or an anchor moved more than this \[m\] since the last
    /// build. Default 1 mm (a knob of the accuracy study; 0 rebuilds every tick).
    pub rebuild_tolerance: Real,
    /// Everything the skeleton builder uses: material (E, Poisson), epsilon, beam width, beam
    /// kinds, the tangential load, the split, the anchor rule, the anchor exclusion, the
    /// curved-beam theory, the plane search, the mid-wall arc, the chord release. Default:
    /// [`SkeletonParameters::default`].
    pub skeleton: SkeletonParameters,
    /// Most simultaneous contact regions. Default 8.
    pub max_contacts: usize,
    /// Most tools. Default 5 (a hand).
    pub max_tools: usize,
    /// Measure each region's depth against the surface moved by the regions formed before it
    /// (§3.8 step 1). Default true (off: every depth is against the rest surface).
    pub sequential_geometry: bool,
    /// The surface interpolation (anchors per vertex, log or linear falloff): the model uses its
    /// anchor weights for the sequential geometry update; the mesh worker uses the same
    /// parameters for the whole surface. Default: the interpolation module's default.
    pub interp: InterpParameters,
}

impl Default for ModelParameters {
    fn default() -> Self {
        Self {
            anchors: AnchorChoice::default(),
            force_law: ForceLawKind::Duffing,
            depth_range: None,
            rebuild_tolerance: 1.0e-3,
            skeleton: SkeletonParameters::default(),
            max_contacts: 8,
            max_tools: 5,
            sequential_geometry: true,
            interp: InterpParameters::default(),
        }
    }
}

/// Why a model could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelBuildError {
    /// The anchors could not be selected or validated. Fix: see the inner error.
    #[error("anchors: {0}")]
    Anchors(#[from] AnchorSelectError),
    /// A skeleton parameter is out of range. Fix: see the inner error.
    #[error("skeleton: {0}")]
    Skeleton(#[from] SkeletonBuildError),
    /// The contact tracker rejected the capacity (`max_contacts`). Fix: see the inner error.
    #[error("contact: {0}")]
    Contact(#[from] ContactTrackerBuildError),
    /// The force law cannot be calibrated with these parameters. Fix: see the inner error.
    #[error("force law: {0}")]
    Force(#[from] ForceCalibrateError),
    /// The interpolation weights (used by the sequential geometry update) could not be built.
    /// Fix: see the inner error.
    #[error("interpolation: {0}")]
    Interp(#[from] InterpBuildError),
    /// A model parameter is out of range; the payload names it. Fix: `rebuild_tolerance >= 0`
    /// and finite, `max_tools` in 1..=65535, `depth_range > 0`.
    #[error("model parameter `{0}` is out of range")]
    BadParameter(&'static str),
}

/// Fault flags of one step (all false on a clean tick).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepFaults {
    /// A tool pose or probe was not finite; that tool was ignored.
    pub non_finite_input: bool,
    /// A computed value was not finite: the tick output zero tool force and held the last
    /// valid anchor state.
    pub non_finite_output: bool,
    /// More contact regions than `max_contacts`: the excess was dropped.
    pub contacts_exceeded: bool,
    /// More tools than `max_tools` (or than the `TickOutput` holds): the excess was ignored.
    pub tools_exceeded: bool,
    /// A region's skeleton could not be built (no admissible anchor, contact off the surface):
    /// its force is rendered but it moves no anchor.
    pub skeleton_failed: bool,
    /// A `TickOutput` sized for another model was passed: nothing was written.
    pub output_mismatch: bool,
}

impl StepFaults {
    /// Whether any flag is set.
    #[must_use]
    pub fn any(&self) -> bool {
        self.non_finite_input
            || self.non_finite_output
            || self.contacts_exceeded
            || self.tools_exceeded
            || self.skeleton_failed
            || self.output_mismatch
    }
}

/// One active contact region as reported by a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionReport {
    /// Region identity (stable while the region lives).
    pub id: u32,
    /// Index of the tool making the contact.
    pub tool: u16,
    /// Equivalent contact point P \[m\] (rest surface).
    pub point: Point3,
    /// Outward region normal `n_c`.
    pub normal: UnitVec3,
    /// Depth `d` \[m\] that the force law used: against the surface moved by the earlier
    /// regions when `sequential_geometry` is on.
    pub depth: Real,
    /// Contact area \[m^2\].
    pub area: Real,
    /// Equivalent contact radius `a_c` \[m\].
    pub radius: Real,
    /// Force applied BY THE TOOL TO THE OBJECT at P \[N\] (the tool feels `-force`).
    pub force: Vec3,
    /// Whether this step (re)built the region's skeleton.
    pub rebuilt: bool,
}

impl RegionReport {
    /// The region as a load of the `skeleton` tier's surface field.
    #[must_use]
    pub fn field_load(&self) -> crate::physical::FieldLoad {
        crate::physical::FieldLoad {
            point: self.point,
            normal: self.normal,
            depth: self.depth,
            radius: self.radius,
            force: self.force,
        }
    }

    /// The region as a contact influence for the surface interpolation: the dent
    /// `-d n_c` \[m\] at P with radius `a_c`.
    #[must_use]
    pub fn influence(&self) -> crate::interp::ContactInfluence {
        crate::interp::ContactInfluence::dent(
            self.point,
            self.normal.into_inner(),
            self.depth,
            self.radius,
        )
    }
}

/// How many beams of each kind the model has built (counted at each skeleton (re)build).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BeamsBuilt {
    /// Straight beams.
    pub straight: u64,
    /// Circular beams.
    pub circular: u64,
}

#[derive(Debug, Clone)]
struct RegionState {
    id: u32,
    law: ForceLaw,
    skeleton: Skeleton,
    built_point: Point3,
    built_offsets: Vec<Vec3>,
}

/// The beam-skeleton deformation model of one elastic object.
///
/// # Example
///
/// Press the paper's ring 2 mm at its top with a 10 mm sphere:
///
/// ```
/// use deform_core::contact::{Probe, ToolState};
/// use deform_core::math::{Iso3, Vec3};
/// use deform_core::mesh::generators;
/// use deform_core::model::{BeamSkeletonModel, ModelParameters};
/// use deform_core::physics::TickOutput;
///
/// let ring = generators::ring(&Default::default()).unwrap(); // top at z = 0.140 m
/// let mut model = BeamSkeletonModel::new(ring, &ModelParameters::default()).unwrap();
/// let mut out = TickOutput::for_physics(&model, 1);
/// let tool = ToolState {
///     world_t_tool: Iso3::translation(0.0, 0.0, 0.140 + 0.010 - 0.002),
///     probe: Probe::Sphere { radius: 0.010 },
///     velocity: Vec3::zeros(),
/// };
/// model.step(&[tool], &mut out);
/// let region = out.regions[0];
/// assert!((region.depth - 0.002).abs() < 1e-6);
/// assert!(out.tool_forces[0].z > 0.0); // the user is pushed back up
/// let sum: Vec3 = out.anchor_forces.iter().sum();
/// assert!((sum - region.force).norm() < 1e-12 * region.force.norm());
/// // Degenerate case: no contact, no force, no displacement.
/// let away = ToolState { world_t_tool: Iso3::translation(0.0, 0.0, 1.0), ..tool };
/// model.step(&[away], &mut out);
/// assert_eq!(out.tool_forces[0], Vec3::zeros());
/// assert!(out.anchor_displacements.iter().all(|u| *u == Vec3::zeros()));
/// ```
#[derive(Debug, Clone)]
pub struct BeamSkeletonModel {
    object: ElasticObject,
    anchors: AnchorSet,
    params: ModelParameters,
    rest_anchors: Vec<Point3>,
    anchor_normals: Vec<UnitVec3>,
    tracker: ContactTracker,
    builder: SkeletonBuilder,
    interp: Option<SurfaceInterpolator>,
    slots: Vec<RegionState>,
    e_star: Real,
    depth_range: Real,
    flat_radius: Real,
    // scratch
    anchor_pos: Vec<Point3>,
    cumulative: Vec<Vec3>,
    forces: Vec<Vec3>,
    last_valid: Vec<Vec3>,
    last_valid_forces: Vec<Vec3>,
    beams_built: BeamsBuilt,
}

impl BeamSkeletonModel {
    /// Builds the model and sizes every buffer that [`step`](Self::step) uses.
    ///
    /// # Errors
    ///
    /// [`ModelBuildError`] for bad anchors, out-of-range parameters or an unusable mesh.
    pub fn new(object: ElasticObject, params: &ModelParameters) -> Result<Self, ModelBuildError> {
        let anchors = match &params.anchors {
            AnchorChoice::Select(p) => AnchorSet::select(&object, p)?,
            AnchorChoice::Explicit(v) => AnchorSet::from_vertices(&object, v)?,
        };
        Self::with_anchors(object, anchors, params)
    }

    /// Builds the model with a given anchor set (`params.anchors` is ignored).
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    pub fn with_anchors(
        object: ElasticObject,
        anchors: AnchorSet,
        params: &ModelParameters,
    ) -> Result<Self, ModelBuildError> {
        if !(params.rebuild_tolerance.is_finite() && params.rebuild_tolerance >= 0.0) {
            return Err(ModelBuildError::BadParameter("rebuild_tolerance"));
        }
        if params.max_tools == 0 || params.max_tools > u16::MAX as usize {
            return Err(ModelBuildError::BadParameter("max_tools"));
        }
        let builder = SkeletonBuilder::new(&object, anchors.len(), &params.skeleton)?;
        let tracker = ContactTracker::new(&object, params.max_contacts)?;
        let depth_range = match params.depth_range {
            Some(d) if d.is_finite() && d > 0.0 => d,
            Some(_) => return Err(ModelBuildError::BadParameter("depth_range")),
            None if object.has_hole() => 0.3 * object.min_wall_thickness(),
            None => 0.1 * object.bbox_diagonal(),
        };
        let e_star = effective_modulus(
            params.skeleton.youngs_modulus,
            params.skeleton.poisson_ratio,
        );
        let flat_radius = 1.0e3 * object.bbox_diagonal();
        // Check that a calibration succeeds at all (catches a bad modulus or depth range).
        let _probe = ForceLaw::calibrate(
            params.force_law,
            &HertzCalibration {
                effective_modulus: e_star,
                object_curvature: 0.0,
                probe_curvature: 1.0 / object.bbox_diagonal(),
                depth_range,
                contact_radius: object.mean_edge_length(),
                flat_radius,
            },
        )?;
        let interp = if params.sequential_geometry {
            Some(SurfaceInterpolator::new(&object, &anchors, &params.interp)?)
        } else {
            None
        };
        let n = anchors.len();
        let rest_anchors: Vec<Point3> = anchors.as_slice().iter().map(|a| a.position).collect();
        let anchor_normals: Vec<UnitVec3> = anchors.as_slice().iter().map(|a| a.normal).collect();
        let slots = (0..params.max_contacts)
            .map(|_| RegionState {
                id: u32::MAX,
                law: ForceLaw::Linear { k1: 0.0 },
                skeleton: Skeleton::new(n),
                built_point: Point3::origin(),
                built_offsets: vec![Vec3::zeros(); n],
            })
            .collect();
        Ok(Self {
            object,
            anchors,
            params: params.clone(),
            rest_anchors,
            anchor_normals,
            tracker,
            builder,
            interp,
            slots,
            e_star,
            depth_range,
            flat_radius,
            anchor_pos: vec![Point3::origin(); n],
            cumulative: vec![Vec3::zeros(); n],
            forces: vec![Vec3::zeros(); n],
            last_valid: vec![Vec3::zeros(); n],
            last_valid_forces: vec![Vec3::zeros(); n],
            beams_built: BeamsBuilt::default(),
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

    /// The parameters.
    #[must_use]
    pub fn parameters(&self) -> &ModelParameters {
        &self.params
    }

    /// The working-depth range `D` of the force calibration \[m\].
    #[must_use]
    pub fn depth_range(&self) -> Real {
        self.depth_range
    }

    /// The skeleton of the active region with identity `id`, if any.
    #[must_use]
    pub fn skeleton_of(&self, id: u32) -> Option<&Skeleton> {
        self.tracker
            .regions()
            .iter()
            .find(|r| r.id == id)
            .map(|r| &self.slots[r.slot as usize].skeleton)
    }

    /// The frozen force law of the active region with identity `id`, if any.
    #[must_use]
    pub fn force_law_of(&self, id: u32) -> Option<ForceLaw> {
        self.tracker
            .regions()
            .iter()
            .find(|r| r.id == id)
            .map(|r| self.slots[r.slot as usize].law)
    }

    /// Beams built so far, by kind (counted at each skeleton (re)build).
    #[must_use]
    pub fn beams_built(&self) -> BeamsBuilt {
        self.beams_built
    }

    /// Forgets every contact region and zeroes the held state.
    pub fn reset(&mut self) {
        self.tracker.clear();
        self.last_valid.iter_mut().for_each(|u| *u = Vec3::zeros());
        self.last_valid_forces
            .iter_mut()
            .for_each(|u| *u = Vec3::zeros());
    }

    /// One haptic tick (module docs). Allocation-free, infallible, never writes a non-finite
    /// number into `out`.
    ///
    /// ```text
    /// begin (TickOutput::begin) -> track -> for each region in formation order:
    ///   form_or_rebuild -> depth -> force -> accumulate
    /// -> contain_faults
    /// ```
    pub fn step(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        let Some(tools) = out.begin(tools, self.anchors.len(), self.params.max_tools) else {
            return;
        };
        self.track(tools, out);
        for r in 0..self.tracker.regions().len() {
            let region = self.tracker.regions()[r];
            let rebuilt = self.form_or_rebuild(&region);
            let depth = self.depth(r, &region, tools);
            let (magnitude, force) = self.force(&region, depth);
            self.accumulate(&region, depth, magnitude, force, rebuilt, out);
        }
        self.contain_faults(out);
    }

    /// Clears this tick's anchor sums, then detects and tracks the contact regions of `tools`.
    fn track(&mut self, tools: &[ToolState], out: &mut TickOutput) {
        self.cumulative.iter_mut().for_each(|u| *u = Vec3::zeros());
        self.forces.iter_mut().for_each(|u| *u = Vec3::zeros());
        let events = self.tracker.update(&self.object, tools);
        out.faults.contacts_exceeded = events.dropped > 0;
    }

    /// A new region (or a slot last used by another id) freezes its force law and clears its
    /// skeleton; the skeleton is then (re)built at P with the anchors moved by the earlier
    /// regions when the region is new or P or an anchor moved more than the rebuild tolerance
    /// since the last build (a failed build is retried only then, not every tick). Returns
    /// whether it was (re)built.
    fn form_or_rebuild(&mut self, region: &ContactRegion) -> bool {
        let formed = self.form(region);
        let slot = &self.slots[region.slot as usize];
        let tol = self.params.rebuild_tolerance;
        let moved = (slot.built_point - region.point).norm() > tol
            || slot
                .built_offsets
                .iter()
                .zip(self.cumulative.iter())
                .any(|(a, b)| (a - b).norm() > tol);
        if formed || moved {
            self.rebuild(region);
        }
        formed || moved
    }

    /// On creation: the region's Hertz-calibrated force law, frozen in its slot, and a cleared
    /// skeleton. Returns whether the region was formed in this tick.
    fn form(&mut self, region: &ContactRegion) -> bool {
        let slot = &mut self.slots[region.slot as usize];
        if !(region.created || slot.id != region.id) {
            return false;
        }
        slot.id = region.id;
        let cal = HertzCalibration {
            effective_modulus: self.e_star,
            object_curvature: self
                .object
                .mean_curvature()
                .get(region.deepest_vertex as usize)
                .copied()
                .unwrap_or(0.0),
            probe_curvature: region.probe_curvature,
            depth_range: self.depth_range,
            contact_radius: region.radius,
            flat_radius: self.flat_radius,
        };
        slot.law = ForceLaw::calibrate(self.params.force_law, &cal)
            .unwrap_or(ForceLaw::Linear { k1: 0.0 });
        slot.skeleton.clear();
        true
    }

    /// Builds the region's skeleton at P with f = -n_c against the anchors moved by the
    /// regions before it, remembers where it was built and counts its beams. On failure the
    /// skeleton is left cleared (zero gains; `accumulate` flags it).
    fn rebuild(&mut self, region: &ContactRegion) {
        let slot = &mut self.slots[region.slot as usize];
        for j in 0..self.anchors.len() {
            self.anchor_pos[j] = self.rest_anchors[j] + self.cumulative[j];
            slot.built_offsets[j] = self.cumulative[j];
        }
        slot.built_point = region.point;
        let input = SkeletonInput {
            point: region.point,
            normal: region.normal,
            direction: UnitVec3::new_unchecked(-region.normal.into_inner()),
            radius: region.radius,
        };
        let _ = self.builder.build(
            &self.object,
            &self.anchor_pos,
            &self.anchor_normals,
            &input,
            &mut slot.skeleton,
        );
        for b in slot.skeleton.beams() {
            match b.kind {
                BeamKind::Straight => self.beams_built.straight += 1,
                BeamKind::Circular => self.beams_built.circular += 1,
                BeamKind::None => {}
            }
        }
    }

    /// The depth `d_k` of the `r`-th region: with the sequential geometry, the probe's reach
    /// below P moved by the regions formed before it (§3.8); else the tracker's rest depth.
    fn depth(&self, r: usize, region: &ContactRegion, tools: &[ToolState]) -> Real {
        match (&self.interp, tools.get(region.tool as usize)) {
            (Some(interp), Some(tool)) if r > 0 => {
                let shift = surface_shift(
                    interp,
                    self.object.support(),
                    &region.face_vertices,
                    &region.face_weights,
                    &self.cumulative,
                );
                if shift == Vec3::zeros() {
                    region.depth
                } else {
                    let moved = region.point + shift;
                    tool.probe
                        .reach(&tool.world_t_tool, &moved, &(-region.normal.into_inner()))
                }
            }
            _ => region.depth,
        }
    }

    /// `|F_k| = law_k(d_k)` and the force on the object `F_k = |F_k| f_k` (f_k frozen with the
    /// skeleton; `-n_c` without a valid skeleton).
    fn force(&self, region: &ContactRegion, depth: Real) -> (Real, Vec3) {
        let slot = &self.slots[region.slot as usize];
        let magnitude = slot.law.magnitude(depth);
        let direction = if slot.skeleton.is_valid() {
            slot.skeleton.direction()
        } else {
            -region.normal.into_inner()
        };
        (magnitude, direction * magnitude)
    }

    /// Adds the region to this tick's sums: its anchor forces and displacements, the force on
    /// its tool, its report in `out` (and `skeleton_failed` without a valid skeleton).
    fn accumulate(
        &mut self,
        region: &ContactRegion,
        depth: Real,
        magnitude: Real,
        force: Vec3,
        rebuilt: bool,
        out: &mut TickOutput,
    ) {
        let skeleton = &self.slots[region.slot as usize].skeleton;
        if !skeleton.is_valid() {
            out.faults.skeleton_failed = true;
        }
        for j in 0..self.anchors.len() {
            self.forces[j] += skeleton.force_gains()[j] * magnitude;
            self.cumulative[j] += skeleton.anchor_displacement(j, magnitude, depth);
        }
        if let Some(f) = out.tool_forces.get_mut(region.tool as usize) {
            *f -= force;
        }
        if out.regions.len() < out.regions.capacity() {
            out.regions.push(RegionReport {
                id: region.id,
                tool: region.tool,
                point: region.point,
                normal: region.normal,
                depth,
                area: region.area,
                radius: region.radius,
                force,
                rebuilt,
            });
        }
    }

    /// Holds the last valid anchor state: a non-finite sum zeroes the tool forces, drops the
    /// regions and flags `non_finite_output`; the anchor displacements and forces written are
    /// the last finite ones.
    fn contain_faults(&mut self, out: &mut TickOutput) {
        let finite = self
            .cumulative
            .iter()
            .chain(self.forces.iter())
            .chain(out.tool_forces.iter())
            .all(|v| v.iter().all(|x| x.is_finite()));
        if finite {
            self.last_valid.copy_from_slice(&self.cumulative);
            self.last_valid_forces.copy_from_slice(&self.forces);
        } else {
            out.faults.non_finite_output = true;
            out.tool_forces.iter_mut().for_each(|f| *f = Vec3::zeros());
            out.regions.clear();
        }
        out.anchor_displacements.copy_from_slice(&self.last_valid);
        out.anchor_forces.copy_from_slice(&self.last_valid_forces);
    }
}

impl Physics for BeamSkeletonModel {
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
        BeamSkeletonModel::step(self, tools, out);
    }
}

/// The global (anchor-driven) displacement `sum_j lambda_j(x) U_j` of the rest-surface point
/// with barycentric `weights` in the triangle `face` [m]; zero at support vertices.
fn surface_shift(
    interp: &SurfaceInterpolator,
    support: &[bool],
    face: &[u32; 3],
    weights: &[Real; 3],
    anchor_displacements: &[Vec3],
) -> Vec3 {
    let mut shift = Vec3::zeros();
    for (&v, &b) in face.iter().zip(weights) {
        if support.get(v as usize).copied().unwrap_or(true) {
            continue;
        }
        let (index, lambda) = interp.weights(v as usize);
        for (&j, &l) in index.iter().zip(lambda) {
            if let Some(u) = anchor_displacements.get(j as usize) {
                shift += u * (l * b);
            }
        }
    }
    shift
}
