//! The computation of `deform accuracy`: the model's configurations and the finite-element
//! reference on the same object, the same probe and the same loads (docs/accuracy.md).
//!
//! Per object and load case (normal, and 30 degrees oblique):
//!
//! ```text
//! felt force    model |F|(d) for a sphere of the tool's radius at d in DEPTHS and at the depth
//!               where the model reaches PHANTOM_MAX_N, against fem::Load::Sphere at the same
//!               centre (frictionless: the contact point is the surface point nearest the centre)
//! global        at GLOBAL_DEPTH the model's force on the object F, its anchor displacements U_j
//!               and its vertex field u(x) (the tier's own field where it has one, else the
//!               interpolation), against the FEM under the patch load F
//!               at the model's contact point P; linear, so the FEM solves the three unit loads
//!               e_i once and u_FEM = sum_i F_i u_i
//! same depth    the vertex field u(x) against the FEM's surface under the same sphere at the same
//!               depth (the shape the eye sees: the probe's own imprint, not a pressure patch's,
//!               and the FEM's own force)
//! cost          model tick (median of a ramp to GLOBAL_DEPTH), skeleton build (a tick that forms
//!               the region), worker frame (the interpolation of every vertex), precomputation;
//!               FEM mesh, assembly + factorisation, a new load's solve and one more re-solve
//! ```
//!
//! The FEM solves every load of a level on one factorisation, its mesh graded towards the press
//! point for the smallest sphere contact (`fem::Model::for_load`). The FEM estimate of each
//! quantity is a Richardson extrapolation over the last three levels,
//! the same rule as `fem::converge` (`fem::study` module docs): the order from the load's scalar
//! (|F| for a sphere, |u(P)| for a unit force), accepted in `fem::study::ORDER_BAND`, else the
//! finest level with the last difference as its error bar.
use std::collections::HashMap;
use std::time::Instant;

use anyhow::{Context, Result};
use deform_core::anchors::AnchorParameters;
use deform_core::beam::{CurvedBeam, CurvedBeamParameters, CurvedModel, EndLoad, Material, Plane};
use deform_core::contact::{Probe, ToolState};
use deform_core::force::ForceLawKind;
use deform_core::interp::{ContactDistance, Falloff, SurfaceInterpolator};
use deform_core::math::{Iso3, Point3, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::model::{AnchorChoice, BeamSkeletonModel, ModelParameters};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, MotionSpec, Scene, ToolShape};
use deform_core::skeleton::AnchorRule;
use deform_core::surface::TierSurface;
use deform_core::tiers::SceneModel;
use serde::{Deserialize, Serialize};

/// A string of the report: borrowed when computed, owned when read back from JSON.
pub type Text = std::borrow::Cow<'static, str>;

use super::super::InputError;

/// Probe depths of the felt-force comparison \[m\].
pub const DEPTHS: [f64; 4] = [0.2e-3, 0.5e-3, 1.0e-3, 2.0e-3];
/// The PHANTOM Premium's peak force \[N\] (docs/model.md §6).
pub const PHANTOM_MAX_N: f64 = 8.5;
/// The oblique load case's angle from the inward normal \[deg\].
pub const OBLIQUE_DEG: f64 = 30.0;
/// Probe depth of the global comparison \[m\].
pub const GLOBAL_DEPTH: f64 = 1.0e-3;
/// Anchors compared: those the FEM moves by at least this share of its largest anchor motion.
pub const ANCHOR_SHARE: f64 = 0.1;
/// Patch radius of the FEM force load \[m\].
pub const PATCH_RADIUS: f64 = fem::DEFAULT_PATCH_RADIUS;

/// How much work the study does.
#[derive(Debug, Clone)]
pub struct Options {
    /// FEM levels solved (first, first + 1, ...).
    pub levels: usize,
    /// First FEM level.
    pub first_level: usize,
    /// A couple of configurations only.
    pub quick: bool,
    /// Ticks of the timed ramp.
    pub ticks: usize,
    /// Surface vertices compared.
    pub surface_samples: usize,
    /// Timed skeleton builds.
    pub builds: usize,
    /// Timed worker frames.
    pub frames: usize,
}

/// JSON has no NaN: serde_json writes it as `null`; these read `null` back as NaN.
mod nan {
    use serde::{Deserialize, Deserializer};

    fn n(x: Option<f64>) -> f64 {
        x.unwrap_or(f64::NAN)
    }
    pub fn missing() -> f64 {
        f64::NAN
    }
    pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(n(Option::<f64>::deserialize(d)?))
    }
    pub fn v3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
        Ok(<[Option<f64>; 3]>::deserialize(d)?.map(n))
    }
    pub fn m3<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 3]; 3], D::Error> {
        Ok(<[[Option<f64>; 3]; 3]>::deserialize(d)?.map(|r| r.map(n)))
    }
}

// ---------------------------------------------------------------------------------------------
// the report

/// Everything the study measured: every row and the reference behind it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// Format tag.
    pub schema: Text,
    /// `--quick`.
    pub quick: bool,
    /// The FEM levels solved.
    pub fem_levels: Vec<usize>,
    /// Probe depths of the felt force \[m\].
    pub depths_m: Vec<f64>,
    /// The device's peak force \[N\].
    #[serde(deserialize_with = "nan::f64")]
    pub phantom_max_n: f64,
    /// Oblique case angle \[deg\].
    #[serde(deserialize_with = "nan::f64")]
    pub oblique_deg: f64,
    /// Depth of the global comparison \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub global_depth_m: f64,
    /// Share of the largest FEM anchor motion below which an anchor is not compared.
    #[serde(deserialize_with = "nan::f64")]
    pub anchor_share: f64,
    /// FEM force patch radius \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub patch_radius_m: f64,
    /// Floating-point precision of the model (not a knob).
    pub precision: Precision,
    /// The thin curved beam against the exact one (one beam, the kernel's promise).
    pub beam_check: Vec<BeamCheck>,
    /// Per object: geometry, the load cases, the FEM levels and estimate.
    pub objects: Vec<ObjectReport>,
    /// One row per object x load case x configuration.
    pub rows: Vec<Row>,
}

/// The precision knob that does not exist.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Precision {
    /// `deform_core::math::Real`.
    pub real: Text,
    /// Whether f32 can be chosen.
    pub f32_exposed: bool,
    /// Why not.
    pub note: Text,
}

/// Exact vs thin curved beam, quarter circle, radial tip load (docs/model.md §4.3).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BeamCheck {
    /// Width over mid radius.
    #[serde(deserialize_with = "nan::f64")]
    pub h_over_r: f64,
    /// Span \[rad\].
    #[serde(deserialize_with = "nan::f64")]
    pub span_rad: f64,
    /// Radial tip displacement, exact \[m\] (1 N, 1 m thickness).
    #[serde(deserialize_with = "nan::f64")]
    pub exact_u_m: f64,
    /// The same, thin.
    #[serde(deserialize_with = "nan::f64")]
    pub thin_u_m: f64,
    /// exact/thin - 1.
    #[serde(deserialize_with = "nan::f64")]
    pub exact_over_thin_minus_1: f64,
    /// The kernel's promise (3/20)(h/R)^2.
    #[serde(deserialize_with = "nan::f64")]
    pub promised: f64,
}

/// One object.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ObjectReport {
    /// Scene name.
    pub name: String,
    /// Scene file.
    pub file: String,
    /// Generator kind.
    pub kind: Text,
    /// Whether it has a hole.
    pub has_hole: bool,
    /// Model mesh vertices.
    pub vertices: usize,
    /// Model mesh triangles.
    pub triangles: usize,
    /// Probe sphere radius \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub probe_radius_m: f64,
    /// How the probe was chosen.
    pub probe_note: String,
    /// The baseline force law's working depth range D of the Hertz fit \[m\] (docs/model.md
    /// §3.3): well below D the cubic's linear term overshoots Hertz by about
    /// (45/77) sqrt(D/d).
    #[serde(deserialize_with = "nan::f64")]
    pub depth_range_m: f64,
    /// The point the scene presses (exact surface) \[m\].
    #[serde(deserialize_with = "nan::v3")]
    pub press_point: [f64; 3],
    /// Outward normal there.
    #[serde(deserialize_with = "nan::v3")]
    pub normal: [f64; 3],
    /// The load cases.
    pub cases: Vec<CaseInfo>,
    /// The FEM reference.
    pub fem: FemReport,
}

/// One load case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseInfo {
    /// `normal` or `oblique`.
    pub case: Text,
    /// Angle from the inward normal \[deg\].
    #[serde(deserialize_with = "nan::f64")]
    pub angle_deg: f64,
    /// Unit direction the probe travels.
    #[serde(deserialize_with = "nan::v3")]
    pub direction: [f64; 3],
    /// The model's contact point P at the global depth (the FEM force point) \[m\].
    #[serde(deserialize_with = "nan::v3")]
    pub model_point: [f64; 3],
    /// FEM queries (anchors of every configuration and the surface samples).
    pub queries: usize,
}

/// The FEM reference of one object.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FemReport {
    /// Per level, coarse to fine.
    pub levels: Vec<FemLevel>,
    /// The extrapolated estimate per load case.
    pub estimate: Vec<FemCaseEstimate>,
}

/// One FEM level.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FemLevel {
    /// Level.
    pub level: usize,
    /// Free dofs.
    pub dofs: usize,
    /// Elements.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
    /// Meshing \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub mesh_s: f64,
    /// Assembly \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub assemble_s: f64,
    /// Factorisation \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub factor_s: f64,
    /// Peak memory estimate \[bytes\].
    pub peak_bytes: u64,
    /// Non-zeros of the factor.
    pub factor_nnz: usize,
    /// Per load case.
    pub cases: Vec<FemCaseLevel>,
}

/// One load case on one level.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FemCaseLevel {
    /// `normal` or `oblique`.
    pub case: Text,
    /// Sphere contacts.
    pub sphere: Vec<SphereSolve>,
    /// A unit force's solve (load vector + substitution) \[s\], mean of the three.
    #[serde(deserialize_with = "nan::f64")]
    pub force_solve_s: f64,
    /// One more substitution with the kept factor \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub force_resolve_s: f64,
    /// Relative error of the felt force at the global depth against the estimate, at least the
    /// estimate's own error bar (the finest level is no better known than that).
    #[serde(deserialize_with = "nan::f64")]
    pub felt_err: f64,
    /// Relative L2 error of the surface field (baseline force) against the estimate, at least
    /// the largest error bar of the unit loads.
    #[serde(deserialize_with = "nan::f64")]
    pub surface_err: f64,
}

/// One sphere contact solve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SphereSolve {
    /// Depth \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub depth_m: f64,
    /// Contact point \[m\].
    #[serde(deserialize_with = "nan::v3")]
    pub at: [f64; 3],
    /// Force on the object \[N\].
    #[serde(deserialize_with = "nan::v3")]
    pub force_n: [f64; 3],
    /// Converged contact radius \[m\].
    pub contact_radius_m: Option<f64>,
    /// The contact solve \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub solve_s: f64,
    /// One more substitution \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub resolve_s: f64,
}

/// The estimate of one load case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FemCaseEstimate {
    /// `normal` or `oblique`.
    pub case: Text,
    /// Sphere forces.
    pub sphere: Vec<SphereEstimate>,
    /// Unit-force responses: error bar per component load.
    #[serde(deserialize_with = "nan::v3")]
    pub unit_rel_err: [f64; 3],
    /// Orders used per component load.
    pub unit_order: [Option<f64>; 3],
    /// `richardson` or `finest` per component load.
    pub unit_method: [Text; 3],
    /// Displacement of P per newton under the unit loads e_x, e_y, e_z \[m/N\].
    #[serde(deserialize_with = "nan::m3")]
    pub unit_load_point_u: [[f64; 3]; 3],
}

/// A sphere force estimate.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SphereEstimate {
    /// Depth \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub depth_m: f64,
    /// Force on the object \[N\].
    #[serde(deserialize_with = "nan::v3")]
    pub force_n: [f64; 3],
    /// |force| \[N\].
    #[serde(deserialize_with = "nan::f64")]
    pub magnitude_n: f64,
    /// Error bar.
    #[serde(deserialize_with = "nan::f64")]
    pub rel_err: f64,
    /// Order, when extrapolated.
    pub order: Option<f64>,
    /// `richardson` or `finest`.
    pub method: Text,
}

/// One object x load case x model configuration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// Scene name.
    pub object: String,
    /// `normal` or `oblique`.
    pub case: Text,
    /// Configuration name (`baseline` = the scene as shipped).
    pub config: String,
    /// The sweep it belongs to.
    pub sweep: Text,
    /// Every knob's value.
    pub knobs: Knobs,
    /// Felt force against depth.
    pub felt: Vec<FeltPoint>,
    /// At the device's peak force.
    pub max_force: MaxForce,
    /// Global deformation against the FEM under the model's own force.
    pub global: Global,
    /// Oblique case: against the FEM under the force tilted by the case angle (what a push
    /// along the probe's path applies), same magnitude.
    pub tilted: Option<Global>,
    /// Costs.
    pub time: Times,
    /// Beams of the last skeleton build: straight, circular.
    pub beams: [u64; 2],
    /// Any step fault during the row.
    pub faults: bool,
}

/// The knobs of a configuration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Knobs {
    /// Anchors asked for by a sweep (`None`: the scene's rule).
    pub anchors_requested: Option<usize>,
    /// Anchors the model has.
    pub anchors: usize,
    /// Straight beams.
    pub straight_beams: bool,
    /// Circular beams.
    pub circular_beams: bool,
    /// `exact` or `thin`.
    pub curved_model: Text,
    /// Circular beams carry the tangential component.
    pub tangential_load: bool,
    /// `depth_share` or `released_end`.
    pub anchor_rule: Text,
    /// \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub rebuild_tolerance_m: f64,
    /// Anchors per vertex.
    pub interp_k: usize,
    /// `log` or `linear`.
    pub falloff: Text,
    /// `geodesic` or `euclidean`.
    pub contact_distance: Text,
    /// `duffing` or `linear`.
    pub force_law: Text,
    /// Always `f64`.
    pub precision: Text,
    /// The model tier (`paper`, `skeleton`, `precomputed`); the knobs above are the paper
    /// tier's and do not change the others.
    #[serde(default = "paper_tier")]
    pub tier: Text,
}

fn paper_tier() -> Text {
    "paper".into()
}

/// The felt force at one depth.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FeltPoint {
    /// Probe depth \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub depth_m: f64,
    /// The model's own depth measure \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub model_depth_m: f64,
    /// The model's felt force \[N\].
    #[serde(deserialize_with = "nan::f64")]
    pub model_n: f64,
    /// The FEM's contact force \[N\].
    #[serde(deserialize_with = "nan::f64")]
    pub fem_n: f64,
    /// model/FEM.
    #[serde(deserialize_with = "nan::f64")]
    pub ratio: f64,
    /// Cosine between the two force directions.
    #[serde(deserialize_with = "nan::f64")]
    pub cos: f64,
}

/// At the device's peak force.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MaxForce {
    /// \[N\].
    #[serde(deserialize_with = "nan::f64")]
    pub force_n: f64,
    /// Depth where the model reaches it \[m\] (`None`: not before half the probe radius).
    pub model_depth_m: Option<f64>,
    /// FEM force at that depth \[N\].
    pub fem_n: Option<f64>,
    /// model/FEM.
    pub ratio: Option<f64>,
}

/// Global deformation against the FEM.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Global {
    /// Probe depth \[m\].
    #[serde(deserialize_with = "nan::f64")]
    pub depth_m: f64,
    /// The force on the object \[N\].
    #[serde(deserialize_with = "nan::v3")]
    pub force_n: [f64; 3],
    /// |F| \[N\].
    #[serde(deserialize_with = "nan::f64")]
    pub force_magnitude_n: f64,
    /// Every anchor.
    pub anchors: Vec<AnchorCompare>,
    /// Anchors compared (the FEM moves them by >= ANCHOR_SHARE of its largest).
    pub compared: usize,
    /// Median |U_model|/|U_FEM| over the compared anchors.
    #[serde(deserialize_with = "nan::f64")]
    pub ratio_median: f64,
    /// Smallest ratio.
    #[serde(deserialize_with = "nan::f64")]
    pub ratio_min: f64,
    /// Largest ratio.
    #[serde(deserialize_with = "nan::f64")]
    pub ratio_max: f64,
    /// Smallest direction cosine.
    #[serde(deserialize_with = "nan::f64")]
    pub cos_min: f64,
    /// Mean direction cosine.
    #[serde(deserialize_with = "nan::f64")]
    pub cos_mean: f64,
    /// Largest direction cosine.
    #[serde(deserialize_with = "nan::f64")]
    pub cos_max: f64,
    /// Area-weighted relative L2 error of the surface field against the FEM under the patch load
    /// of the model's force (per newton: the field's shape).
    #[serde(deserialize_with = "nan::f64")]
    pub surface_rel_l2: f64,
    /// Area-weighted relative L2 error of the surface field against the FEM's surface under the
    /// same sphere at the same depth (what the eye sees; NaN in reports from before it was
    /// measured).
    #[serde(default = "nan::missing", deserialize_with = "nan::f64")]
    pub surface_same_depth_rel_l2: f64,
    /// Largest vertex error over the largest FEM vertex displacement.
    #[serde(deserialize_with = "nan::f64")]
    pub surface_max_rel: f64,
    /// Vertices compared.
    pub surface_samples: usize,
}

/// One anchor.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnchorCompare {
    /// Anchor index.
    pub index: usize,
    /// Rest position \[m\].
    #[serde(deserialize_with = "nan::v3")]
    pub rest: [f64; 3],
    /// Model displacement per newton \[m/N\].
    #[serde(deserialize_with = "nan::v3")]
    pub model_u_per_n: [f64; 3],
    /// FEM displacement per newton \[m/N\].
    #[serde(deserialize_with = "nan::v3")]
    pub fem_u_per_n: [f64; 3],
    /// |model|/|FEM|.
    #[serde(deserialize_with = "nan::f64")]
    pub ratio: f64,
    /// Direction cosine.
    #[serde(deserialize_with = "nan::f64")]
    pub cos: f64,
    /// Whether it is compared.
    pub compared: bool,
}

/// Costs of one configuration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Times {
    /// Median servo tick of the ramp \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub tick_median_s: f64,
    /// 99th percentile \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub tick_p99_s: f64,
    /// Ticks timed.
    pub ticks: usize,
    /// Median of a tick that forms the region and builds its skeleton \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub build_median_s: f64,
    /// Builds timed.
    pub builds: usize,
    /// Median worker frame (interpolation of every vertex) \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub frame_median_s: f64,
    /// Frames timed.
    pub frames: usize,
    /// Model and interpolator construction (anchors, geodesics, weights) \[s\].
    #[serde(deserialize_with = "nan::f64")]
    pub precompute_s: f64,
    /// What that precomputation keeps: the interpolation weights (k per vertex) and the
    /// per-region skeleton gains, an estimate as `deform scene check` makes it \[bytes\].
    pub precompute_bytes: u64,
}

// ---------------------------------------------------------------------------------------------
// configurations

struct Config {
    name: String,
    sweep: &'static str,
    anchors_requested: Option<usize>,
    params: ModelParameters,
    /// The model tier: `Paper` for the knob sweeps (the paper's beam skeleton), the other tiers
    /// with the scene's own parameters.
    tier: ModelKind,
}

fn configs(scene: &Scene, object: &ElasticObject, quick: bool) -> Vec<Config> {
    let base = scene.model_parameters(object);
    let mk = |name: String, sweep, anchors_requested, f: &dyn Fn(&mut ModelParameters)| {
        let mut params = base.clone();
        f(&mut params);
        Config {
            name,
            sweep,
            anchors_requested,
            params,
            tier: ModelKind::Paper,
        }
    };
    let tier = |kind: ModelKind, name: &str| Config {
        name: format!("tier={name}"),
        sweep: "tier",
        anchors_requested: None,
        params: base.clone(),
        tier: kind,
    };
    let mut v = vec![mk("baseline".into(), "baseline", None, &|_| {})];
    v.push(tier(ModelKind::Skeleton, "skeleton"));
    let thin = |p: &mut ModelParameters| p.skeleton.curved_model = CurvedModel::Thin;
    let linear = |p: &mut ModelParameters| {
        p.force_law = match p.force_law {
            ForceLawKind::Duffing => ForceLawKind::Linear,
            ForceLawKind::Linear => ForceLawKind::Duffing,
        }
    };
    let law_name = |p: &ModelParameters| match p.force_law {
        ForceLawKind::Duffing => "linear",
        ForceLawKind::Linear => "duffing",
    };
    if quick {
        v.push(mk("curved=thin".into(), "curved_model", None, &thin));
        v.push(mk(
            format!("law={}", law_name(&base)),
            "contact_law",
            None,
            &linear,
        ));
        return v;
    }
    let hole = object.has_hole();
    for n in [4usize, 8, 16, 32, 64] {
        let (outer, inner) = if hole { (n - n / 2, n / 2) } else { (n, 0) };
        v.push(mk(
            format!("anchors={n}"),
            "anchors",
            Some(n),
            &move |p: &mut ModelParameters| {
                p.anchors = AnchorChoice::Select(AnchorParameters::spread(outer, inner, 0.02));
            },
        ));
    }
    let circ = base.skeleton.circular_beams;
    v.push(mk(
        format!("circular_beams={}", if circ { "off" } else { "on" }),
        "beams",
        None,
        &|p: &mut ModelParameters| p.skeleton.circular_beams = !circ,
    ));
    v.push(mk("curved=thin".into(), "curved_model", None, &thin));
    let tl = base.skeleton.tangential_load;
    v.push(mk(
        format!("tangential_load={}", if tl { "off" } else { "on" }),
        "tangential_load",
        None,
        &|p: &mut ModelParameters| p.skeleton.tangential_load = !tl,
    ));
    let released = matches!(base.skeleton.anchor_rule, AnchorRule::ReleasedEnd);
    v.push(mk(
        format!(
            "anchor_rule={}",
            if released {
                "depth_share"
            } else {
                "released_end"
            }
        ),
        "anchor_rule",
        None,
        &|p: &mut ModelParameters| {
            p.skeleton.anchor_rule = if released {
                AnchorRule::DepthShare { gamma: 1.0 }
            } else {
                AnchorRule::ReleasedEnd
            }
        },
    ));
    for tol in [0.0, 0.25e-3, 2.0e-3] {
        if (tol - base.rebuild_tolerance).abs() > 1e-12 {
            v.push(mk(
                format!("rebuild_tol={:.2}mm", tol * 1e3),
                "rebuild_tolerance",
                None,
                &move |p: &mut ModelParameters| p.rebuild_tolerance = tol,
            ));
        }
    }
    for k in [2usize, 4, 16] {
        if k != base.interp.anchors_per_vertex {
            v.push(mk(
                format!("k={k}"),
                "interp_k",
                None,
                &move |p: &mut ModelParameters| p.interp.anchors_per_vertex = k,
            ));
        }
    }
    let log = base.interp.falloff == Falloff::Logarithmic;
    v.push(mk(
        format!("falloff={}", if log { "linear" } else { "log" }),
        "falloff",
        None,
        &|p: &mut ModelParameters| {
            p.interp.falloff = if log {
                Falloff::Linear
            } else {
                Falloff::Logarithmic
            }
        },
    ));
    let geo = base.interp.contact_distance == ContactDistance::Geodesic;
    v.push(mk(
        format!("distance={}", if geo { "euclidean" } else { "geodesic" }),
        "contact_distance",
        None,
        &|p: &mut ModelParameters| {
            p.interp.contact_distance = if geo {
                ContactDistance::Euclidean
            } else {
                ContactDistance::Geodesic
            }
        },
    ));
    v.push(mk(
        format!("law={}", law_name(&base)),
        "contact_law",
        None,
        &linear,
    ));
    v.push(tier(ModelKind::Precomputed, "precomputed"));
    v
}

fn knobs(c: &Config, anchors: usize) -> Knobs {
    let p = &c.params;
    Knobs {
        anchors_requested: c.anchors_requested,
        anchors,
        straight_beams: p.skeleton.straight_beams,
        circular_beams: p.skeleton.circular_beams,
        curved_model: match p.skeleton.curved_model {
            CurvedModel::Exact => "exact".into(),
            CurvedModel::Thin => "thin".into(),
        },
        tangential_load: p.skeleton.tangential_load,
        anchor_rule: match p.skeleton.anchor_rule {
            AnchorRule::DepthShare { .. } => "depth_share".into(),
            AnchorRule::ReleasedEnd => "released_end".into(),
        },
        rebuild_tolerance_m: p.rebuild_tolerance,
        interp_k: p.interp.anchors_per_vertex,
        falloff: match p.interp.falloff {
            Falloff::Logarithmic => "log".into(),
            Falloff::Linear => "linear".into(),
        },
        contact_distance: match p.interp.contact_distance {
            ContactDistance::Geodesic => "geodesic".into(),
            ContactDistance::Euclidean => "euclidean".into(),
        },
        force_law: match p.force_law {
            ForceLawKind::Duffing => "duffing".into(),
            ForceLawKind::Linear => "linear".into(),
        },
        precision: "f64".into(),
        tier: match c.tier {
            ModelKind::Paper => "paper".into(),
            ModelKind::Skeleton => "skeleton".into(),
            ModelKind::Precomputed => "precomputed".into(),
        },
    }
}

// ---------------------------------------------------------------------------------------------
// small vector helpers

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}
fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
fn cosine(a: &Vec3, b: &Vec3) -> f64 {
    let d = a.norm() * b.norm();
    if d > 0.0 { a.dot(b) / d } else { f64::NAN }
}
fn median(v: &mut [f64]) -> f64 {
    quantile(v, 0.5)
}
fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

// ---------------------------------------------------------------------------------------------
// load cases

#[derive(Debug, Clone, Copy)]
struct Case {
    name: &'static str,
    angle_deg: f64,
    p0: Vec3,
    n: Vec3,
    t: Vec3,
}

impl Case {
    /// Unit direction of the probe's travel.
    fn direction(&self) -> Vec3 {
        let a = self.angle_deg.to_radians();
        -self.n * a.cos() + self.t * a.sin()
    }
    /// The sphere centre at normal depth `d` \[m\].
    fn centre(&self, radius: f64, d: f64) -> Vec3 {
        let a = self.angle_deg.to_radians();
        self.p0 + self.n * (radius - d) + self.t * (d * a.tan())
    }
}

/// The tangent of the oblique case: the coordinate axis least aligned with the normal, made
/// orthogonal to it (x first on ties: in the ring's plane at its top).
fn tangent(n: &Vec3) -> Vec3 {
    let axes = [Vec3::x(), Vec3::y(), Vec3::z()];
    let mut best = axes[0];
    let mut bd = f64::INFINITY;
    for a in axes {
        let d = a.dot(n).abs();
        if d < bd - 1e-9 {
            bd = d;
            best = a;
        }
    }
    (best - n * best.dot(n)).normalize()
}

/// Where the scene presses: the device motion's start point and direction, the first surface
/// point along that ray (the model mesh's signed distance, then the exact surface).
fn press_point(
    scene: &Scene,
    object: &ElasticObject,
    geom: &fem::Geometry,
) -> Result<(Vec3, Vec3)> {
    let (from, dir) = match &scene.device.motion {
        Some(MotionSpec::PressHoldRelease {
            from, direction, ..
        }) => (v3(*from), v3(*direction)),
        Some(MotionSpec::Sinusoid {
            centre, direction, ..
        }) => (v3(*centre), v3(*direction)),
        Some(MotionSpec::Sweep { from, to, .. }) => (v3(*from), v3(*to) - v3(*from)),
        Some(MotionSpec::Keyframes { keys, .. }) if keys.len() >= 2 => {
            let a = Vec3::new(keys[0][1], keys[0][2], keys[0][3]);
            let b = Vec3::new(keys[1][1], keys[1][2], keys[1][3]);
            (a, b - a)
        }
        _ => {
            return Err(InputError(format!(
                "scene `{}` has no scripted device motion: the study presses where the device moves",
                scene.name
            ))
            .into());
        }
    };
    if dir.norm().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(InputError(format!(
            "scene `{}`: the device motion has no direction",
            scene.name
        ))
        .into());
    }
    let dir = dir.normalize();
    let reach = 2.0 * object.bbox_diagonal();
    let step = 0.05 * object.mean_edge_length();
    let sd = |s: f64| {
        let p = from + dir * s;
        object.signed_distance(&Point3::from(p))
    };
    let mut s = 0.0;
    let mut hit = None;
    if sd(0.0) < 0.0 {
        hit = Some(0.0);
    }
    while hit.is_none() && s < reach {
        let s2 = s + step;
        if sd(s2) < 0.0 {
            let (mut lo, mut hi) = (s, s2);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if sd(m) < 0.0 { hi = m } else { lo = m }
            }
            hit = Some(hi);
        }
        s = s2;
    }
    let Some(s) = hit else {
        return Err(InputError(format!(
            "scene `{}`: the device motion's ray never meets the object",
            scene.name
        ))
        .into());
    };
    let p = from + dir * s;
    let sp = geom
        .snap(arr(&p))
        .ok_or_else(|| anyhow::anyhow!("the exact surface has no point near {p:?}"))?;
    Ok((v3(sp.x), v3(sp.normal).normalize()))
}

/// The probe: the device-driven tool's radius (a sphere; a capsule's radius for a capsule).
fn probe_radius(scene: &Scene) -> (f64, String) {
    use deform_core::scene::DrivenBy;
    let tool = scene
        .tools
        .iter()
        .find(|t| t.driven_by == DrivenBy::Device)
        .or_else(|| scene.tools.first());
    match tool {
        Some(t) if t.shape == ToolShape::Sphere => (
            t.radius_m,
            format!(
                "the scene's sphere `{}` (r = {} mm)",
                t.name,
                t.radius_m * 1e3
            ),
        ),
        Some(t) => (
            t.radius_m,
            format!(
                "a sphere of the radius of the scene's capsule `{}` (r = {} mm; the FEM reference has sphere contact only)",
                t.name,
                t.radius_m * 1e3
            ),
        ),
        None => (0.010, "a 10 mm sphere (the scene has no tool)".into()),
    }
}

// ---------------------------------------------------------------------------------------------
// the model side

struct ModelRun {
    depth_range: f64,
    felt: Vec<(f64, f64, Vec3)>, // depth, model depth, felt force
    max_depth: Option<f64>,
    force_on_object: Vec3,
    point: Vec3,
    anchors_u: Vec<Vec3>,
    anchor_rest: Vec<Vec3>,
    anchor_vertices: Vec<u32>,
    field: Vec<Vec3>,
    times: Times,
    beams: [u64; 2],
    faults: bool,
}

fn tool_at(c: Vec3, radius: f64) -> ToolState {
    ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius },
        velocity: Vec3::zeros(),
    }
}

fn run_model(
    scene: &Scene,
    object: &ElasticObject,
    cfg: &Config,
    case: &Case,
    radius: f64,
    opts: &Options,
) -> Result<ModelRun> {
    let t0 = Instant::now();
    let mut model = build_tier(scene, object, cfg)?;
    let interp = SurfaceInterpolator::new(model.object(), model.anchors(), &cfg.params.interp)
        .with_context(|| format!("configuration `{}`: interpolation", cfg.name))?;
    // what the worker draws for the tier (the precomputed tier's anchors carried by the
    // skeleton tier's load-path field of the same object)
    let mut surface = TierSurface::new(
        &model,
        interp,
        Some(scene.physical_parameters(object)),
        model.max_regions(),
    )
    .with_context(|| format!("configuration `{}`: surface", cfg.name))?;
    let precompute_s = t0.elapsed().as_secs_f64();
    let mut out = TickOutput::for_physics(&model, 1);
    let mut faults = false;
    let mut press = |model: &mut SceneModel, out: &mut TickOutput, d: f64| {
        model.reset();
        model.step(&[tool_at(case.centre(radius, d), radius)], out);
        faults |= out.faults.any();
        let md = out.regions.first().map_or(0.0, |r| r.depth);
        (md, out.tool_forces[0])
    };
    let mut felt = Vec::new();
    for &d in &DEPTHS {
        let (md, f) = press(&mut model, &mut out, d);
        felt.push((d, md, f));
    }
    // depth of the device's peak force: bisection on a fresh contact
    let mut max_depth = None;
    let (mut lo, mut hi) = (0.0, DEPTHS[DEPTHS.len() - 1]);
    while press(&mut model, &mut out, hi).1.norm() < PHANTOM_MAX_N && hi < 0.5 * radius {
        lo = hi;
        hi *= 2.0;
    }
    hi = hi.min(0.5 * radius);
    if press(&mut model, &mut out, hi).1.norm() >= PHANTOM_MAX_N {
        for _ in 0..50 {
            let m = 0.5 * (lo + hi);
            if press(&mut model, &mut out, m).1.norm() >= PHANTOM_MAX_N {
                hi = m
            } else {
                lo = m
            }
        }
        max_depth = Some(0.5 * (lo + hi));
    }
    // a tick that forms the region (contact, force law, skeleton build)
    let mut builds = Vec::with_capacity(opts.builds);
    let tool = tool_at(case.centre(radius, GLOBAL_DEPTH), radius);
    for _ in 0..opts.builds {
        model.reset();
        let t = Instant::now();
        model.step(std::slice::from_ref(&tool), &mut out);
        builds.push(t.elapsed().as_secs_f64());
    }
    // the ramp: from touching to the global depth, every tick timed
    model.reset();
    let mut ticks = Vec::with_capacity(opts.ticks);
    let n = opts.ticks.max(1);
    for i in 1..=n {
        let d = GLOBAL_DEPTH * i as f64 / n as f64;
        let tool = tool_at(case.centre(radius, d), radius);
        let t = Instant::now();
        model.step(std::slice::from_ref(&tool), &mut out);
        ticks.push(t.elapsed().as_secs_f64());
        faults |= out.faults.any();
    }
    let (force_on_object, point) = match out.regions.first() {
        Some(r) => (r.force, r.point.coords),
        None => (Vec3::zeros(), case.p0),
    };
    let anchors_u = out.anchor_displacements.clone();
    let mut field = vec![Vec3::zeros(); model.object().vertex_count()];
    let mut frames = Vec::with_capacity(opts.frames);
    for _ in 0..opts.frames.max(1) {
        let t = Instant::now();
        surface.draw(&model, &out.regions, &anchors_u, &mut field);
        frames.push(t.elapsed().as_secs_f64());
    }
    let built = model.beams_built();
    // beams of one build: rebuild once more from scratch and count the difference
    model.reset();
    model.step(std::slice::from_ref(&tool), &mut out);
    let after = model.beams_built();
    let anchors = model.anchors().as_slice();
    Ok(ModelRun {
        depth_range: model
            .skeleton_model()
            .map_or(0.0, BeamSkeletonModel::depth_range),
        felt,
        max_depth,
        force_on_object,
        point,
        anchors_u,
        anchor_rest: anchors.iter().map(|a| a.position.coords).collect(),
        anchor_vertices: anchors.iter().map(|a| a.vertex).collect(),
        field,
        times: Times {
            tick_median_s: median(&mut ticks.clone()),
            tick_p99_s: quantile(&mut ticks, 0.99),
            ticks: n,
            build_median_s: median(&mut builds),
            builds: opts.builds,
            frame_median_s: median(&mut frames),
            frames: opts.frames.max(1),
            precompute_s,
            precompute_bytes: {
                let v = object.vertex_count() as u64;
                let n = anchors.len() as u64;
                let k = (cfg.params.interp.anchors_per_vertex as u64).min(n);
                let c = cfg.params.max_contacts as u64;
                v * k * (4 + 8) + v * 8 * 3 + c * n * (2 * 3 * 8 + 9 * 8) + n * 3 * 8 * 3
            },
        },
        beams: [
            after.straight - built.straight,
            after.circular - built.circular,
        ],
        faults,
    })
}

/// The configuration's model: the paper's beam skeleton with its knobs, or another tier with the
/// scene's parameters (the precomputed tier's tables computed here, at the scene's level, and
/// counted in `precompute_s`).
fn build_tier(scene: &Scene, object: &ElasticObject, cfg: &Config) -> Result<SceneModel> {
    let context = || format!("configuration `{}`", cfg.name);
    Ok(match cfg.tier {
        ModelKind::Paper => SceneModel::Paper(
            BeamSkeletonModel::new(object.clone(), &cfg.params).with_context(context)?,
        ),
        ModelKind::Skeleton | ModelKind::Precomputed => {
            let mut scene = scene.clone();
            scene.model.kind = cfg.tier;
            let tables = if cfg.tier == ModelKind::Precomputed {
                let anchors = scene.anchor_set(object).with_context(context)?;
                let opts = fem::precompute::PrecomputeOptions {
                    level: scene.model.precompute_level as usize,
                    ..Default::default()
                };
                let (tables, _) = fem::precompute::response_tables(
                    &scene,
                    object,
                    &anchors,
                    &opts,
                    &mut |_, _| {},
                )
                .map_err(fem_error)
                .with_context(context)?;
                Some(tables)
            } else {
                None
            };
            scene
                .build_model(object.clone(), tables)
                .with_context(context)?
        }
    })
}

// ---------------------------------------------------------------------------------------------
// the FEM side

/// Richardson over the last three levels as `fem::study` does: returns (c, rel_err, order,
/// method) with the estimate `f3 + (f3 - f2) c`.
fn plan(elements: &[usize], f: &[f64]) -> (f64, f64, Option<f64>, &'static str) {
    let k = f.len();
    if k == 0 {
        return (0.0, f64::NAN, None, "finest");
    }
    if k < 2 {
        return (0.0, f64::NAN, None, "finest");
    }
    let fallback = if f[k - 1] != 0.0 {
        (f[k - 1] - f[k - 2]).abs() / f[k - 1].abs()
    } else {
        f64::NAN
    };
    if k < 3 {
        return (0.0, fallback, None, "finest");
    }
    let h: [f64; 3] = std::array::from_fn(|i| (elements[k - 3 + i] as f64).powf(-1.0 / 3.0));
    let ff: [f64; 3] = std::array::from_fn(|i| f[k - 3 + i]);
    let band = fem::study::ORDER_BAND;
    match fem::observed_order(h, ff).filter(|p| (band.0..=band.1).contains(p)) {
        Some(p) => {
            let c = h[2].powf(p) / (h[1].powf(p) - h[2].powf(p));
            let fstar = ff[2] + (ff[2] - ff[1]) * c;
            let err = if fstar != 0.0 {
                (fstar - ff[2]).abs() / fstar.abs()
            } else {
                f64::NAN
            };
            (c, err, Some(p), "richardson")
        }
        None => (0.0, fallback, None, "finest"),
    }
}

fn extrap(c: f64, prev: [f64; 3], last: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| last[i] + (last[i] - prev[i]) * c)
}

struct CaseFem {
    sphere_points: Vec<(f64, [f64; 3], f64)>, // requested depth, FEM at, FEM depth
    force_point: [f64; 3],
    queries: Vec<[f64; 3]>,
    query_index: HashMap<u32, usize>,
    // per level
    sphere: Vec<Vec<[f64; 3]>>,
    /// The FEM's displacement at the queries under the sphere at GLOBAL_DEPTH.
    sphere_q: Vec<Vec<[f64; 3]>>,
    unit_p: Vec<[[f64; 3]; 3]>,
    unit_q: Vec<[Vec<[f64; 3]>; 3]>,
    // estimate
    est_sphere: Vec<[f64; 3]>,
    est_unit_q: [Vec<[f64; 3]>; 3],
    est_sphere_q: Vec<[f64; 3]>,
}

impl CaseFem {
    fn sphere_index(&self, depth: f64) -> Option<usize> {
        self.sphere_points
            .iter()
            .position(|s| (s.0 - depth).abs() <= 1e-12 * depth.max(1e-9) + 1e-15)
    }
    fn response(q: &[Vec<[f64; 3]>; 3], i: usize, f: &Vec3) -> Vec3 {
        v3(q[0][i]) * f.x + v3(q[1][i]) * f.y + v3(q[2][i]) * f.z
    }
}

fn fem_error(e: fem::FemError) -> anyhow::Error {
    match e {
        fem::FemError::UnsupportedObject { .. } | fem::FemError::InvalidGeometry { .. } => {
            InputError(e.to_string()).into()
        }
        e => anyhow::Error::new(e),
    }
}

// ---------------------------------------------------------------------------------------------
// the study of one object

/// Progress lines on stderr.
pub type Say<'a> = &'a dyn Fn(&str);

/// Studies one scene: the configurations, the FEM reference, the rows.
///
/// # Errors
/// Input errors (no device motion, an object the FEM cannot mesh) and FEM failures.
pub fn study_object(
    file: &std::path::Path,
    scene: &Scene,
    opts: &Options,
    say: Say<'_>,
) -> Result<(ObjectReport, Vec<Row>)> {
    let geom = fem::Geometry::from_scene(&scene.object).map_err(fem_error)?;
    let dir = file.parent().unwrap_or(std::path::Path::new("."));
    let object = scene
        .build_object(dir)
        .map_err(|e| InputError(format!("{}: {e}", file.display())))?;
    let (radius, probe_note) = probe_radius(scene);
    let (p0, n) = press_point(scene, &object, &geom)?;
    let t = tangent(&n);
    let cases = [
        Case {
            name: "normal",
            angle_deg: 0.0,
            p0,
            n,
            t,
        },
        Case {
            name: "oblique",
            angle_deg: OBLIQUE_DEG,
            p0,
            n,
            t,
        },
    ];
    let cfgs = configs(scene, &object, opts.quick);
    say(&format!(
        "{}: {} configurations x {} load cases on the model",
        scene.name,
        cfgs.len(),
        cases.len()
    ));
    // the model first: every configuration's anchors become FEM queries
    let mut runs: Vec<Vec<ModelRun>> = Vec::new();
    for case in &cases {
        let mut per = Vec::new();
        for cfg in &cfgs {
            per.push(run_model(scene, &object, cfg, case, radius, opts)?);
        }
        runs.push(per);
    }
    // surface samples: every stride-th vertex off the support
    let free: Vec<u32> = (0..object.vertex_count() as u32)
        .filter(|&v| !object.support()[v as usize])
        .collect();
    let stride = (free.len() / opts.surface_samples.max(1)).max(1);
    let samples: Vec<u32> = free.iter().copied().step_by(stride).collect();
    let positions = object.mesh().positions();
    let mut cf: Vec<CaseFem> = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        let base = &runs[ci][0];
        let mut depths: Vec<f64> = DEPTHS.to_vec();
        for r in &runs[ci] {
            if let Some(d) = r.max_depth
                && !depths
                    .iter()
                    .any(|x| (x - d).abs() <= 1e-12 * d.max(1e-9) + 1e-15)
            {
                depths.push(d);
            }
        }
        let sphere_points = depths
            .iter()
            .map(|&d| {
                let c = case.centre(radius, d);
                match geom.snap(arr(&c)) {
                    Some(sp) => {
                        let depth = radius - (c - v3(sp.x)).norm();
                        (d, sp.x, depth)
                    }
                    None => (d, arr(&case.p0), d),
                }
            })
            .collect();
        let mut query_index = HashMap::new();
        let mut queries = Vec::new();
        let mut add = |v: u32| {
            query_index.entry(v).or_insert_with(|| {
                let p = positions[v as usize];
                let x = geom.snap([p.x, p.y, p.z]).map_or([p.x, p.y, p.z], |s| s.x);
                queries.push(x);
                queries.len() - 1
            });
        };
        for r in &runs[ci] {
            r.anchor_vertices.iter().for_each(|&v| add(v));
        }
        samples.iter().for_each(|&v| add(v));
        cf.push(CaseFem {
            sphere_points,
            force_point: arr(&base.point),
            queries,
            query_index,
            sphere: Vec::new(),
            sphere_q: Vec::new(),
            unit_p: Vec::new(),
            unit_q: Vec::new(),
            est_sphere: Vec::new(),
            est_unit_q: [Vec::new(), Vec::new(), Vec::new()],
            est_sphere_q: Vec::new(),
        });
    }
    // the FEM levels
    let smallest_depth = cf
        .iter()
        .flat_map(|c| c.sphere_points.iter().map(|s| s.2))
        .filter(|d| *d > 0.0)
        .fold(DEPTHS[0], f64::min);
    let mut levels = Vec::new();
    let level_ids: Vec<usize> = (opts.first_level..opts.first_level + opts.levels).collect();
    for (li, &level) in level_ids.iter().enumerate() {
        say(&format!(
            "{}: FEM level {level} ({}/{}): mesh, assemble, factorise ...",
            scene.name,
            li + 1,
            level_ids.len()
        ));
        // One factorisation per level serves every load: the mesh is graded towards the press
        // point with the cell size of the smallest sphere contact (fem::Geometry::sizing_for:
        // cells of twice its Hertz radius over a plateau around it), coarsening outwards.
        // (--quick: the default grading, much coarser at the contact.)
        let fm = if opts.quick {
            fem::Model::graded(scene, level, Some(arr(&p0)))
        } else {
            fem::Model::for_load(
                scene,
                level,
                &fem::Load::Sphere {
                    at: arr(&p0),
                    radius,
                    depth: smallest_depth,
                },
            )
        }
        .map_err(fem_error)?;
        let st = *fm.stats();
        say(&format!(
            "{}: FEM level {level}: {} dofs, {} elements, factorised in {:.2} s; solving {} loads",
            scene.name,
            st.dofs,
            st.elements,
            st.assemble_s + st.factor_s,
            cf.iter().map(|c| c.sphere_points.len() + 3).sum::<usize>()
        ));
        let mut lcases = Vec::new();
        for (ci, case) in cases.iter().enumerate() {
            let c = &mut cf[ci];
            let mut sph = Vec::new();
            let mut forces = Vec::new();
            let global = c.sphere_index(GLOBAL_DEPTH);
            let mut at_queries = vec![[f64::NAN; 3]; c.queries.len()];
            for (si, &(_, at, depth)) in c.sphere_points.iter().enumerate() {
                // A contact that does not settle loses one point, not the study.
                match fm.solve(&fem::Load::Sphere { at, radius, depth }) {
                    Ok(sol) => {
                        if Some(si) == global {
                            at_queries = c
                                .queries
                                .iter()
                                .map(|&x| sol.displacement_at(x).unwrap_or([f64::NAN; 3]))
                                .collect();
                        }
                        forces.push(sol.reaction_n);
                        sph.push(SphereSolve {
                            depth_m: depth,
                            at,
                            force_n: sol.reaction_n,
                            contact_radius_m: sol.contact.as_ref().map(|k| k.radius_m),
                            solve_s: sol.solve_s,
                            resolve_s: sol.resolve_s,
                        });
                    }
                    Err(e) => {
                        say(&format!(
                            "{}: FEM level {level}: sphere at depth {depth} m failed ({e}); that point is left out",
                            scene.name
                        ));
                        forces.push([f64::NAN; 3]);
                        sph.push(SphereSolve {
                            depth_m: depth,
                            at,
                            force_n: [f64::NAN; 3],
                            contact_radius_m: None,
                            solve_s: f64::NAN,
                            resolve_s: f64::NAN,
                        });
                    }
                }
            }
            let mut up = [[0.0; 3]; 3];
            let mut uq: [Vec<[f64; 3]>; 3] = [Vec::new(), Vec::new(), Vec::new()];
            let (mut solve_s, mut resolve_s) = (0.0, 0.0);
            for i in 0..3 {
                let mut e = [0.0; 3];
                e[i] = 1.0;
                let sol = fm
                    .solve(&fem::Load::Force {
                        at: c.force_point,
                        force: e,
                        patch_radius: PATCH_RADIUS,
                    })
                    .map_err(fem_error)?;
                solve_s += sol.solve_s / 3.0;
                resolve_s += sol.resolve_s / 3.0;
                up[i] = sol.load_point_u;
                uq[i] = c
                    .queries
                    .iter()
                    .map(|&x| sol.displacement_at(x).unwrap_or([f64::NAN; 3]))
                    .collect();
            }
            c.sphere.push(forces);
            c.sphere_q.push(at_queries);
            c.unit_p.push(up);
            c.unit_q.push(uq);
            let _ = case;
            lcases.push(FemCaseLevel {
                case: case.name.into(),
                sphere: sph,
                force_solve_s: solve_s,
                force_resolve_s: resolve_s,
                felt_err: f64::NAN,
                surface_err: f64::NAN,
            });
        }
        levels.push(FemLevel {
            level,
            dofs: st.dofs,
            elements: st.elements,
            nodes: st.nodes,
            mesh_s: st.mesh_s,
            assemble_s: st.assemble_s,
            factor_s: st.factor_s,
            peak_bytes: st.peak_bytes,
            factor_nnz: st.factor_nnz,
            cases: lcases,
        });
    }
    // the estimate
    let elements: Vec<usize> = levels.iter().map(|l| l.elements).collect();
    let k = levels.len();
    let mut estimate = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        let c = &mut cf[ci];
        let mut sph = Vec::new();
        for si in 0..c.sphere_points.len() {
            let mags: Vec<f64> = c.sphere.iter().map(|l| v3(l[si]).norm()).collect();
            let (cc, err, order, method) = plan(&elements, &mags);
            let last = c.sphere[k - 1][si];
            let prev = if k >= 2 { c.sphere[k - 2][si] } else { last };
            let f = extrap(cc, prev, last);
            c.est_sphere.push(f);
            if Some(si) == c.sphere_index(GLOBAL_DEPTH) {
                // the surface under the sphere, extrapolated as its force is
                let last = &c.sphere_q[k - 1];
                let prev = if k >= 2 { &c.sphere_q[k - 2] } else { last };
                c.est_sphere_q = last
                    .iter()
                    .zip(prev)
                    .map(|(l, p)| extrap(cc, *p, *l))
                    .collect();
            }
            sph.push(SphereEstimate {
                depth_m: c.sphere_points[si].2,
                force_n: f,
                magnitude_n: v3(f).norm(),
                rel_err: err,
                order,
                method: method.into(),
            });
        }
        let mut unit_rel_err = [f64::NAN; 3];
        let mut unit_order = [None; 3];
        let mut unit_method = ["finest"; 3];
        let mut unit_load_point_u = [[0.0; 3]; 3];
        for i in 0..3 {
            let mags: Vec<f64> = c.unit_p.iter().map(|l| v3(l[i]).norm()).collect();
            let (cc, err, order, method) = plan(&elements, &mags);
            unit_rel_err[i] = err;
            unit_order[i] = order;
            unit_method[i] = method;
            let last = &c.unit_q[k - 1][i];
            let prev = if k >= 2 { &c.unit_q[k - 2][i] } else { last };
            c.est_unit_q[i] = last
                .iter()
                .zip(prev)
                .map(|(l, p)| extrap(cc, *p, *l))
                .collect();
            let lp = c.unit_p[k - 1][i];
            let pp = if k >= 2 { c.unit_p[k - 2][i] } else { lp };
            unit_load_point_u[i] = extrap(cc, pp, lp);
        }
        estimate.push(FemCaseEstimate {
            case: case.name.into(),
            sphere: sph,
            unit_rel_err,
            unit_order,
            unit_method: unit_method.map(Text::from),
            unit_load_point_u,
        });
    }
    // each level's own error against the estimate: felt force at the global depth, surface
    // field under the baseline's force
    let area = object.vertex_areas();
    for (ci, _) in cases.iter().enumerate() {
        let c = &cf[ci];
        let base_f = runs[ci][0].force_on_object;
        let gi = c.sphere_index(GLOBAL_DEPTH);
        for (li, level) in levels.iter_mut().enumerate() {
            if let Some(gi) = gi {
                let e = v3(c.est_sphere[gi]);
                let bar = estimate[ci].sphere[gi].rel_err;
                let raw = (v3(c.sphere[li][gi]) - e).norm() / e.norm();
                level.cases[ci].felt_err = if bar.is_finite() { raw.max(bar) } else { raw };
            }
            let (mut num, mut den) = (0.0, 0.0);
            for &v in &samples {
                let q = c.query_index[&v];
                let est = CaseFem::response(&c.est_unit_q, q, &base_f);
                let lv = CaseFem::response(&c.unit_q[li], q, &base_f);
                let w = area[v as usize];
                num += w * (lv - est).norm_squared();
                den += w * est.norm_squared();
            }
            let bar = estimate[ci]
                .unit_rel_err
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(0.0, f64::max);
            level.cases[ci].surface_err = (num / den).sqrt().max(bar);
        }
    }
    // the rows
    let mut rows = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        let c = &cf[ci];
        for (cfg, run) in cfgs.iter().zip(&runs[ci]) {
            let felt = run
                .felt
                .iter()
                .map(|&(d, md, f)| {
                    let fe = c.sphere_index(d).map(|i| v3(c.est_sphere[i]));
                    let fem_n = fe.map_or(f64::NAN, |x| x.norm());
                    FeltPoint {
                        depth_m: d,
                        model_depth_m: md,
                        model_n: f.norm(),
                        fem_n,
                        ratio: f.norm() / fem_n,
                        // the tool feels -F_object; the FEM reports the force on the object
                        cos: fe.map_or(f64::NAN, |x| cosine(&f, &(-x))),
                    }
                })
                .collect();
            let max_force = match run.max_depth {
                Some(d) => {
                    let fem_n = c.sphere_index(d).map(|i| v3(c.est_sphere[i]).norm());
                    MaxForce {
                        force_n: PHANTOM_MAX_N,
                        model_depth_m: Some(d),
                        fem_n,
                        ratio: fem_n.map(|x| PHANTOM_MAX_N / x),
                    }
                }
                None => MaxForce {
                    force_n: PHANTOM_MAX_N,
                    model_depth_m: None,
                    fem_n: None,
                    ratio: None,
                },
            };
            let global = compare(run, c, &samples, area, run.force_on_object);
            let tilted = (case.angle_deg > 0.0).then(|| {
                compare(
                    run,
                    c,
                    &samples,
                    area,
                    case.direction() * run.force_on_object.norm(),
                )
            });
            rows.push(Row {
                object: scene.name.clone(),
                case: case.name.into(),
                config: cfg.name.clone(),
                sweep: cfg.sweep.into(),
                knobs: knobs(cfg, run.anchor_rest.len()),
                felt,
                max_force,
                global,
                tilted,
                time: run.times.clone(),
                beams: run.beams,
                faults: run.faults,
            });
        }
    }
    let report = ObjectReport {
        name: scene.name.clone(),
        file: file.display().to_string(),
        kind: scene.object.kind().into(),
        has_hole: object.has_hole(),
        vertices: object.vertex_count(),
        triangles: object.mesh().triangles().len(),
        probe_radius_m: radius,
        probe_note,
        depth_range_m: runs[0][0].depth_range,
        press_point: arr(&p0),
        normal: arr(&n),
        cases: cases
            .iter()
            .zip(&cf)
            .map(|(case, c)| CaseInfo {
                case: case.name.into(),
                angle_deg: case.angle_deg,
                direction: arr(&case.direction()),
                model_point: c.force_point,
                queries: c.queries.len(),
            })
            .collect(),
        fem: FemReport { levels, estimate },
    };
    Ok((report, rows))
}

/// The model's anchors and field against the FEM under the force `f_fem` (the model's own force,
/// or the tilted one), per newton of the model's force.
fn compare(run: &ModelRun, c: &CaseFem, samples: &[u32], area: &[f64], f_fem: Vec3) -> Global {
    let fm = run.force_on_object.norm();
    let per = if fm > 0.0 { 1.0 / fm } else { f64::NAN };
    let fem_u: Vec<Vec3> = run
        .anchor_vertices
        .iter()
        .map(|v| CaseFem::response(&c.est_unit_q, c.query_index[v], &f_fem))
        .collect();
    let largest = fem_u.iter().map(|u| u.norm()).fold(0.0, f64::max);
    let mut anchors = Vec::new();
    let (mut ratios, mut coss) = (Vec::new(), Vec::new());
    for (j, (um, uf)) in run.anchors_u.iter().zip(&fem_u).enumerate() {
        let compared = uf.norm() >= ANCHOR_SHARE * largest && largest > 0.0;
        let ratio = um.norm() / uf.norm();
        let cos = cosine(um, uf);
        if compared {
            ratios.push(ratio);
            coss.push(if cos.is_finite() { cos } else { 0.0 });
        }
        anchors.push(AnchorCompare {
            index: j,
            rest: arr(&run.anchor_rest[j]),
            model_u_per_n: arr(&(um * per)),
            fem_u_per_n: arr(&(uf * per)),
            ratio,
            cos,
            compared,
        });
    }
    let (mut num, mut den, mut emax, mut umax) = (0.0, 0.0, 0.0f64, 0.0f64);
    for &v in samples {
        let uf = CaseFem::response(&c.est_unit_q, c.query_index[&v], &f_fem);
        let um = run.field[v as usize];
        let w = area[v as usize];
        num += w * (um - uf).norm_squared();
        den += w * uf.norm_squared();
        emax = emax.max((um - uf).norm());
        umax = umax.max(uf.norm());
    }
    // the same probe at the same depth in the FEM (NaN without that sphere's solution)
    let (mut num_s, mut den_s) = (0.0, 0.0);
    for &v in samples {
        let Some(us) = c.est_sphere_q.get(c.query_index[&v]).map(|x| v3(*x)) else {
            num_s = f64::NAN;
            break;
        };
        let w = area[v as usize];
        num_s += w * (run.field[v as usize] - us).norm_squared();
        den_s += w * us.norm_squared();
    }
    Global {
        depth_m: GLOBAL_DEPTH,
        force_n: arr(&f_fem),
        force_magnitude_n: f_fem.norm(),
        anchors,
        compared: ratios.len(),
        ratio_median: median(&mut ratios.clone()),
        ratio_min: ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratio_max: ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        cos_min: coss.iter().copied().fold(f64::INFINITY, f64::min),
        cos_mean: coss.iter().sum::<f64>() / coss.len().max(1) as f64,
        cos_max: coss.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        surface_rel_l2: (num / den).sqrt(),
        surface_same_depth_rel_l2: (num_s / den_s).sqrt(),
        surface_max_rel: emax / umax,
        surface_samples: samples.len(),
    }
}

/// The thin curved beam against the exact one: a quarter circle under a radial tip load, at the
/// widths of docs/model.md §4.3's table (E = 3 MPa, mu = 0.47, plane stress).
///
/// # Errors
/// Never for these inputs (the kernel's validation).
pub fn beam_check() -> Result<Vec<BeamCheck>> {
    let mat = Material::new(3.0e6, 0.47, Plane::Stress).map_err(|e| anyhow::anyhow!("{e}"))?;
    let span = std::f64::consts::FRAC_PI_2;
    let mut out = Vec::new();
    for hr in [0.5, 0.2, 0.1, 0.05, 0.02, 0.01] {
        let r = 0.05;
        let mut p = CurvedBeamParameters::new(r, hr * r, span, 1.0, mat);
        let load = EndLoad {
            radial: 1.0,
            tangential: 0.0,
            couple: 0.0,
        };
        p.model = CurvedModel::Exact;
        let exact = CurvedBeam::new(&p)
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .tip_displacement(&load)
            .x;
        p.model = CurvedModel::Thin;
        let thin = CurvedBeam::new(&p)
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .tip_displacement(&load)
            .x;
        out.push(BeamCheck {
            h_over_r: hr,
            span_rad: span,
            exact_u_m: exact,
            thin_u_m: thin,
            exact_over_thin_minus_1: exact / thin - 1.0,
            promised: 0.15 * hr * hr,
        });
    }
    Ok(out)
}
