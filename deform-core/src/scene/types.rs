//! The scene's data types, exactly as the TOML file spells them (`deny_unknown_fields`
//! everywhere). Validation beyond types lives in `parse.rs`.
use serde::{Deserialize, Serialize};

/// A whole scene, validated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name: letters, digits, `-` and `_`; it becomes the shared-memory namespace
    /// `beamskel/<name>/`.
    pub name: String,
    /// One line for humans.
    #[serde(default)]
    pub description: String,
    /// The elastic object.
    pub object: ObjectSpec,
    /// Its material.
    pub material: MaterialSpec,
    /// Its anchors.
    #[serde(default)]
    pub anchors: AnchorSpec,
    /// Its fixed support.
    #[serde(default)]
    pub support: SupportSpec,
    /// The rigid tools that touch it (at least one).
    pub tools: Vec<ToolSpec>,
    /// The haptic device.
    pub device: DeviceSpec,
    /// Loop rates.
    #[serde(default)]
    pub rates: RateSpec,
    /// Model knobs.
    #[serde(default)]
    pub model: ModelSpec,
    /// The effects this scene calls for.
    pub effects: EffectSpec,
    /// Faults the haptic server injects while serving the scene (the scene-file twin of
    /// `haptic-server run --inject-fault`; docs/reliability.md). Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
}

/// The fault kinds a [`FaultSpec`] may name (the haptic server's fault-injecting driver; its
/// tests check that this list is its list).
pub const FAULT_KINDS: [&str; 13] = [
    "nan",
    "inf",
    "frozen",
    "jump",
    "read-error",
    "write-error",
    "deadline-miss",
    "stall",
    "panic",
    "scheduler-stop",
    "hang",
    "panic-publisher",
    "panic-supervisor",
];

/// One scheduled fault: `kind` from `start_s` to `end_s` of servo time (`[[faults]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// One of [`FAULT_KINDS`].
    pub kind: String,
    /// Servo time at which it starts \[s\], 0 ..= 1e6.
    pub start_s: f64,
    /// Servo time at which it ends \[s\], > `start_s`; absent: one tick.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
}

/// Which object, with its dimensions \[m\]. Absent dimensions take the paper's values
/// (docs/model.md §6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectSpec {
    /// Torus: the paper's rubber ring (Fig. 9).
    Ring {
        /// Distance from the torus axis to the tube centre \[m\] (default 0.060).
        #[serde(default = "d_ring_major")]
        major_radius_m: f64,
        /// Tube radius \[m\] (default 0.010: the paper's 20 mm thickness).
        #[serde(default = "d_ring_tube")]
        tube_radius_m: f64,
    },
    /// Half elliptical shell (dome) of the paper's Figs. 5, 7, 8.
    HalfEllipseShell {
        /// Outer horizontal semi-axis (x and y) \[m\] (default 0.130).
        #[serde(default = "d_shell_ax")]
        semi_axis_xy_m: f64,
        /// Outer semi-axis along z (height) \[m\] (default 0.100).
        #[serde(default = "d_shell_az")]
        semi_axis_z_m: f64,
        /// Wall thickness \[m\] (default 0.010).
        #[serde(default = "d_wall10")]
        wall_m: f64,
    },
    /// Tube: the paper's cylinder with a hole (Fig. 10).
    HoledCylinder {
        /// Outer radius \[m\] (default 0.040).
        #[serde(default = "d_cyl_outer")]
        outer_radius_m: f64,
        /// Hole radius \[m\] (default 0.030).
        #[serde(default = "d_cyl_inner")]
        inner_radius_m: f64,
        /// Height \[m\] (default 0.100).
        #[serde(default = "d_cyl_height")]
        height_m: f64,
    },
    /// Convex ellipsoid: the Luo & Xiao straight-beam base model.
    Ellipsoid {
        /// Semi-axes along x, y, z \[m\] (default 0.06, 0.06, 0.04).
        #[serde(default = "d_ellipsoid")]
        semi_axes_m: [f64; 3],
    },
    /// A triangle mesh from a file (OBJ or STL), relative paths resolved against the scene file.
    Mesh {
        /// Path of the `.obj` or `.stl` file.
        path: String,
        /// Whether the object has a hole (then hole vertices are those nearer the hole axis).
        #[serde(default)]
        has_hole: bool,
    },
}

fn d_ring_major() -> f64 {
    0.060
}
fn d_ring_tube() -> f64 {
    0.010
}
fn d_shell_ax() -> f64 {
    0.130
}
fn d_shell_az() -> f64 {
    0.100
}
fn d_wall10() -> f64 {
    0.010
}
fn d_cyl_outer() -> f64 {
    0.040
}
fn d_cyl_inner() -> f64 {
    0.030
}
fn d_cyl_height() -> f64 {
    0.100
}
fn d_ellipsoid() -> [f64; 3] {
    [0.06, 0.06, 0.04]
}

impl ObjectSpec {
    /// The generator's name as the file spells it.
    pub fn kind(&self) -> &'static str {
        match self {
            ObjectSpec::Ring { .. } => "ring",
            ObjectSpec::HalfEllipseShell { .. } => "half_ellipse_shell",
            ObjectSpec::HoledCylinder { .. } => "holed_cylinder",
            ObjectSpec::Ellipsoid { .. } => "ellipsoid",
            ObjectSpec::Mesh { .. } => "mesh",
        }
    }

    /// Whether the object has a hole (and so needs circular beams).
    pub fn has_hole(&self) -> bool {
        match self {
            ObjectSpec::Ring { .. }
            | ObjectSpec::HalfEllipseShell { .. }
            | ObjectSpec::HoledCylinder { .. } => true,
            ObjectSpec::Ellipsoid { .. } => false,
            ObjectSpec::Mesh { has_hole, .. } => *has_hole,
        }
    }
}

/// Linear elastic material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus E \[Pa\], > 0 (the paper's rubber: 3e6).
    pub youngs_pa: f64,
    /// Poisson's ratio, in (-1, 0.5) (the paper's rubber: 0.47).
    pub poisson: f64,
    /// Density \[kg/m^3\], optional (only dynamic effects use it).
    #[serde(default)]
    pub density_kg_m3: Option<f64>,
}

/// Anchor choice: counts of extremal points, or explicit points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnchorSpec {
    /// Number of outer-surface anchors (extremal points). Default 6.
    #[serde(default)]
    pub outer: Option<u32>,
    /// Number of hole-surface anchors (objects with a hole only). Default 0.
    #[serde(default)]
    pub inner: Option<u32>,
    /// Explicit anchor points \[m\], snapped to the nearest surface vertex. Excludes `outer`/`inner`.
    #[serde(default)]
    pub points: Option<Vec<[f64; 3]>>,
}

impl Default for AnchorSpec {
    fn default() -> Self {
        Self {
            outer: Some(6),
            inner: None,
            points: None,
        }
    }
}

/// The fixed support: the paper fixes "the bottom centre of the elastic object". For the ring,
/// the ellipsoid and mesh files the support is the vertices near the lowest point; the half
/// shell always rests on its rim and the holed cylinder on its bottom annulus.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// Vertices within this height \[m\] of the object's lowest point are fixed (default 0.002).
    #[serde(default = "d_support")]
    pub bottom_height_m: f64,
}

fn d_support() -> f64 {
    0.002
}

impl Default for SupportSpec {
    fn default() -> Self {
        Self {
            bottom_height_m: d_support(),
        }
    }
}

/// Tool geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolShape {
    /// A sphere probe of `radius_m`.
    Sphere,
    /// A capsule finger of `radius_m` and `half_length_m` along the tool's z axis.
    Capsule,
}

/// What moves a tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DrivenBy {
    /// The haptic device's end effector (the user's hand); it feels the tool's force.
    Device,
    /// Its own scripted motion: a finger of a scripted hand.
    Script,
}

/// One rigid tool.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolSpec {
    /// Name, unique within the scene.
    pub name: String,
    /// Geometry.
    pub shape: ToolShape,
    /// Radius \[m\], > 0.
    pub radius_m: f64,
    /// Capsule half length \[m\] (capsules only).
    #[serde(default)]
    pub half_length_m: Option<f64>,
    /// What drives it.
    pub driven_by: DrivenBy,
    /// Its own motion, for `driven_by = "script"`.
    #[serde(default)]
    pub motion: Option<MotionSpec>,
}

/// Device drivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverKind {
    /// The simulated PHANTOM Premium 1.5/6DOF playing `motion` (the CI driver).
    Simulated,
    /// Plays a recorded session back tick for tick.
    Replay,
    /// A real PHANTOM through OpenHaptics (feature `openhaptics`).
    Openhaptics,
}

/// The haptic device.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeviceSpec {
    /// Driver.
    pub driver: DriverKind,
    /// Position noise standard deviation \[m\] of the simulated encoders (default 0).
    #[serde(default)]
    pub noise_m: f64,
    /// Encoder quantisation step \[m\] of the simulated device (default 0: the driver's own).
    #[serde(default)]
    pub quantisation_m: f64,
    /// Scripted motion of the simulated device (required for `simulated` when a tool is
    /// driven by the device).
    #[serde(default)]
    pub motion: Option<MotionSpec>,
    /// A real device's axes (`openhaptics`; default: by the device's model, the HD API's
    /// y-up frame).
    #[serde(default)]
    pub axes: Option<DeviceAxes>,
    /// Where the centre of the device's workspace sits in the scene \[m\] (default: the device
    /// motion's start, else 10 mm plus the probe's reach above the object's top, centred on it).
    #[serde(default)]
    pub workspace_centre_m: Option<[f64; 3]>,
}

/// How a real device's own axes sit in the scene (z up).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeviceAxes {
    /// The OpenHaptics HD frame: y up, z towards the user, x to the user's right (mapped to the
    /// scene's z up, -y towards the user).
    YUp,
    /// Already the scene's axes (z up): no rotation.
    ZUp,
}

/// A scripted motion of a tool centre, in the object frame \[m, s\].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// Approach, press by `travel_m` along `direction`, hold, release, pause (repeating if asked).
    PressHoldRelease {
        /// Start position \[m\].
        from: [f64; 3],
        /// Direction of the press (normalised when loaded).
        direction: [f64; 3],
        /// Distance travelled during the press \[m\], > 0.
        travel_m: f64,
        /// Delay before the motion starts \[s\].
        #[serde(default)]
        start_s: f64,
        /// Press duration \[s\], > 0.
        press_s: f64,
        /// Hold duration \[s\].
        #[serde(default)]
        hold_s: f64,
        /// Release duration \[s\], > 0.
        release_s: f64,
        /// Pause at the start position after a release \[s\].
        #[serde(default)]
        pause_s: f64,
        /// Start again after the pause.
        #[serde(default)]
        repeat: bool,
    },
    /// Piecewise-linear keyframes `[t_s, x, y, z]`, times strictly increasing.
    Keyframes {
        /// The keys.
        keys: Vec<[f64; 4]>,
        /// Delay before the motion starts \[s\].
        #[serde(default)]
        start_s: f64,
        /// Loop back to the first key after the last.
        #[serde(default)]
        repeat: bool,
    },
    /// Back and forth between two points, period `period_s`.
    Sweep {
        /// One end \[m\].
        from: [f64; 3],
        /// The other end \[m\].
        to: [f64; 3],
        /// Period \[s\], > 0.
        period_s: f64,
        /// Delay before the motion starts \[s\].
        #[serde(default)]
        start_s: f64,
    },
    /// centre + amplitude sin(2 pi f t) along direction.
    Sinusoid {
        /// Centre \[m\].
        centre: [f64; 3],
        /// Direction (normalised when loaded).
        direction: [f64; 3],
        /// Amplitude \[m\].
        amplitude_m: f64,
        /// Frequency \[Hz\], > 0.
        frequency_hz: f64,
        /// Delay before the motion starts \[s\].
        #[serde(default)]
        start_s: f64,
    },
}

impl MotionSpec {
    /// Position of the tool centre at time `t` \[s\] since the motion's clock started.
    ///
    /// Before `start_s` the tool rests at the motion's first point.
    ///
    /// # Example
    /// ```
    /// use deform_core::scene::MotionSpec;
    /// let m = MotionSpec::PressHoldRelease {
    ///     from: [0.0, 0.0, 0.1], direction: [0.0, 0.0, -1.0], travel_m: 0.01,
    ///     start_s: 0.0, press_s: 1.0, hold_s: 1.0, release_s: 1.0, pause_s: 0.0, repeat: false,
    /// };
    /// assert!((m.position(0.5)[2] - 0.095).abs() < 1e-12); // half-way down
    /// assert!((m.position(1.5)[2] - 0.090).abs() < 1e-12); // holding
    /// assert!((m.position(9.0)[2] - 0.100).abs() < 1e-12); // released, stays up
    /// ```
    pub fn position(&self, t: f64) -> [f64; 3] {
        match self {
            MotionSpec::PressHoldRelease {
                from,
                direction,
                travel_m,
                start_s,
                press_s,
                hold_s,
                release_s,
                pause_s,
                repeat,
            } => {
                let cycle = press_s + hold_s + release_s + pause_s;
                let mut tau = (t - start_s).max(0.0);
                if *repeat && cycle > 0.0 {
                    tau %= cycle;
                }
                let s = if tau < *press_s {
                    tau / press_s
                } else if tau < press_s + hold_s {
                    1.0
                } else if tau < press_s + hold_s + release_s {
                    1.0 - (tau - press_s - hold_s) / release_s
                } else {
                    0.0
                };
                let d = unit(*direction);
                add(*from, scale(d, s * travel_m))
            }
            MotionSpec::Keyframes {
                keys,
                start_s,
                repeat,
            } => {
                let Some(first) = keys.first() else {
                    return [0.0; 3];
                };
                let last = keys[keys.len() - 1];
                let mut tau = (t - start_s).max(0.0) + first[0];
                let span = last[0] - first[0];
                if *repeat && span > 0.0 {
                    tau = first[0] + (tau - first[0]) % span;
                }
                if tau <= first[0] {
                    return [first[1], first[2], first[3]];
                }
                for w in keys.windows(2) {
                    let (k0, k1) = (w[0], w[1]);
                    if tau <= k1[0] {
                        let s = (tau - k0[0]) / (k1[0] - k0[0]);
                        return [
                            k0[1] + s * (k1[1] - k0[1]),
                            k0[2] + s * (k1[2] - k0[2]),
                            k0[3] + s * (k1[3] - k0[3]),
                        ];
                    }
                }
                [last[1], last[2], last[3]]
            }
            MotionSpec::Sweep {
                from,
                to,
                period_s,
                start_s,
            } => {
                let tau = (t - start_s).max(0.0);
                let phase = (tau / period_s).fract();
                let s = if phase < 0.5 {
                    2.0 * phase
                } else {
                    2.0 - 2.0 * phase
                };
                add(*from, scale(sub(*to, *from), s))
            }
            MotionSpec::Sinusoid {
                centre,
                direction,
                amplitude_m,
                frequency_hz,
                start_s,
            } => {
                let tau = (t - start_s).max(0.0);
                let s = amplitude_m * (std::f64::consts::TAU * frequency_hz * tau).sin();
                add(*centre, scale(unit(*direction), s))
            }
        }
    }

    /// The motion's delay before it starts \[s\].
    pub fn start_s(&self) -> f64 {
        match self {
            MotionSpec::PressHoldRelease { start_s, .. }
            | MotionSpec::Keyframes { start_s, .. }
            | MotionSpec::Sweep { start_s, .. }
            | MotionSpec::Sinusoid { start_s, .. } => *start_s,
        }
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 { scale(a, 1.0 / n) } else { a }
}

/// Loop rates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateSpec {
    /// Servo (haptic) rate \[Hz\], 100 ..= 10000 (default 1000).
    #[serde(default = "d_servo")]
    pub servo_hz: f64,
    /// Graphics (mesh worker) rate \[Hz\], 1 ..= 240 (default 60).
    #[serde(default = "d_graphics")]
    pub graphics_hz: f64,
}

fn d_servo() -> f64 {
    1000.0
}
fn d_graphics() -> f64 {
    60.0
}

impl Default for RateSpec {
    fn default() -> Self {
        Self {
            servo_hz: d_servo(),
            graphics_hz: d_graphics(),
        }
    }
}

/// How an anchor moves once its beam force is known (docs/model.md §3.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AnchorMotion {
    /// (A) the contact depth shared out in proportion to the beam forces (default).
    #[default]
    DepthShare,
    /// (C) the released anchor end moves elastically.
    ReleasedEnd,
}

/// Model knobs (each is a parameter of the accuracy-versus-time study).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// The model tier (default `skeleton`): `paper` is the beam-skeleton model as the paper
    /// prints it; `skeleton` the beam skeleton made physical (load paths to the support in
    /// series with the local contact, no precomputation); `precomputed` the object's linear
    /// elastic response from the project's finite-element model, precomputed once per scene
    /// and cached.
    #[serde(default)]
    pub kind: ModelKind,
    /// Finite-element level of the `precomputed` tier's precomputation, 0 ..= 4 (default 1).
    #[serde(default = "d_precompute_level")]
    pub precompute_level: u32,
    /// Anchor-motion rule (default `depth_share`).
    #[serde(default)]
    pub anchor_motion: AnchorMotion,
    /// gamma_A of the depth-share rule, in [0, 1] (default 1).
    #[serde(default = "d_gamma")]
    pub depth_share_gamma: f64,
    /// Rebuild the skeleton when P moves more than this \[m\], >= 0 (default 0.5 mm).
    #[serde(default = "d_rebuild")]
    pub rebuild_tolerance_m: f64,
    /// Circular-beam width as a fraction of the minimum wall thickness, in (0, 1) (default 0.2).
    #[serde(default = "d_width")]
    pub beam_width_fraction: f64,
    /// epsilon of b = 1/|rho_min| + epsilon \[m\], >= 0 (Table I: 0.5, 1, 0.5 mm; default 0.5 mm).
    #[serde(default = "d_eps")]
    pub epsilon_m: f64,
    /// Contact damping \[N s/m\], >= 0, used by the `contact_damping` effect (default 2).
    #[serde(default = "d_damping")]
    pub damping_ns_per_m: f64,
    /// Coulomb friction coefficient, >= 0, used by the `friction` effect (default 0.3).
    #[serde(default = "d_friction")]
    pub friction_coefficient: f64,
}

fn d_precompute_level() -> u32 {
    1
}

/// The model tiers a scene can pick (`[model] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The beam-skeleton model as the paper prints it (local contact law, beams to anchors).
    Paper,
    /// The beam skeleton made physical: the local contact in series with the global
    /// compliance of the object's load paths to its support (`deform_core::physical`). The
    /// default.
    #[default]
    Skeleton,
    /// The precomputed linear-elastic surface response (`deform_core::precomputed`).
    Precomputed,
}

fn d_gamma() -> f64 {
    1.0
}
fn d_rebuild() -> f64 {
    5e-4
}
fn d_width() -> f64 {
    0.2
}
fn d_eps() -> f64 {
    5e-4
}
fn d_damping() -> f64 {
    2.0
}
fn d_friction() -> f64 {
    0.3
}

impl Default for ModelSpec {
    fn default() -> Self {
        Self {
            kind: ModelKind::default(),
            precompute_level: d_precompute_level(),
            anchor_motion: AnchorMotion::DepthShare,
            depth_share_gamma: d_gamma(),
            rebuild_tolerance_m: d_rebuild(),
            beam_width_fraction: d_width(),
            epsilon_m: d_eps(),
            damping_ns_per_m: d_damping(),
            friction_coefficient: d_friction(),
        }
    }
}

/// The contact-force law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactForceLaw {
    /// |F| = k1 d.
    Linear,
    /// |F| = k1 d + k3 d^3 (Duffing-type hardening, Hertz-calibrated).
    Duffing,
}

/// The effects a scene calls for. An absent boolean is `false`: not simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectSpec {
    /// The contact-force law (required: every scene renders a force).
    pub contact_force: ContactForceLaw,
    /// Viscous damping of the contact force along the normal.
    #[serde(default)]
    pub contact_damping: bool,
    /// Coulomb friction at the contact (a tangential force on the tool).
    #[serde(default)]
    pub friction: bool,
    /// Straight beams where the segment P-A lies inside the object (Luo & Xiao).
    #[serde(default)]
    pub straight_beams: bool,
    /// Circular beams where it does not (Cui, Xiao & Song).
    #[serde(default)]
    pub circular_beams: bool,
    /// The tangential component of the beam load (with its end couple); off = radial only.
    #[serde(default)]
    pub tangential_load: bool,
    /// Several contact regions at once, accumulated in formation order (§3.8).
    #[serde(default)]
    pub multi_contact: bool,
    /// Logarithmic falloff of the interpolation near each contact (§3.9); off = linear ratio.
    #[serde(default)]
    pub log_falloff: bool,
    /// Torque on the tool (6-output devices).
    #[serde(default)]
    pub torque: bool,
}

impl EffectSpec {
    /// The effects that are on, in a fixed order, as the file spells them.
    pub fn enabled(&self) -> Vec<&'static str> {
        let mut v = vec![match self.contact_force {
            ContactForceLaw::Linear => "contact_force=linear",
            ContactForceLaw::Duffing => "contact_force=duffing",
        }];
        for (on, name) in [
            (self.contact_damping, "contact_damping"),
            (self.friction, "friction"),
            (self.straight_beams, "straight_beams"),
            (self.circular_beams, "circular_beams"),
            (self.tangential_load, "tangential_load"),
            (self.multi_contact, "multi_contact"),
            (self.log_falloff, "log_falloff"),
            (self.torque, "torque"),
        ] {
            if on {
                v.push(name);
            }
        }
        v
    }
}
