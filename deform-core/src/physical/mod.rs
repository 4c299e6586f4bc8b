//! The `skeleton` tier: the beam skeleton made physical. The felt force is the local contact in
//! series with the object's global compliance at the contact point, and the anchors move as the
//! object's load paths to its support move - from closed-form structural mechanics, with no
//! precomputation beyond a per-region build.
//!
//! # Model
//!
//! Per contact region k (point P_k, outward normal n_k, rest depth delta_k of the probe below
//! P_k), from the region's *build* (on creation, and when P_k moved more than the rebuild
//! tolerance):
//!
//! ```text
//! C_k     3x3 global compliance at P_k [m/N]        (the structure's load paths, below)
//! G_jk    3x3 displacement of anchor j per newton at P_k [m/N]
//! ```
//!
//! and per tick (as in the precomputed tier, `crate::precomputed`):
//!
//! ```text
//! delta_k = d_H(|F_k|) + (n_k . C_k n_k) |F_k|    Hertz (exact, sphere-on-surface) in series
//!                                                 with the global compliance; solved for |F_k|
//! F_k     = -|F_k| n_k                             the force ON the object
//! U_j     = sum_k G_jk F_k                         linear elasticity: the regions superpose
//! ```
//!
//! The load paths depend on the object's structure ([`Structure`]), each a textbook solution
//! with one calibration factor per family ([`Calibration`], fitted once against the project's
//! converged finite-element model; docs/tiers.md):
//!
//! * **ring** (an upright torus held at its bottom): the two halves of the ring from P to the
//!   support are curved beams along the centre line, of the tube's own circular section
//!   (bending, axial and shear energy, [`path`]), clamped where the support ends and joined
//!   rigidly at P. `C` is their parallel compliance at P; an anchor moves as the centre-line
//!   point of its beam nearest to it, plus the section's rotation times its offset from the
//!   centre line. A ring pressed at the top therefore bulges at its sides (thin-ring theory:
//!   the sides move out by 0.46 of the top's motion). Out of the ring's plane the clamp is not
//!   rigid: it turns on its support patch like a rigid patch bonded to a half-space (Gazetas'
//!   rocking and twisting stiffnesses, `SupportPatch`), a point term at the clamp of the
//!   out-of-plane integrals ([`path`]) \[our choice\].
//! * **shell** (a dome, a tube: a wall of thickness t): Reissner's shallow shell under a point
//!   load ([`shell`]) with the local mean radius of curvature of the mid-surface at P; an
//!   anchor moves along its normal by the shell's dimple profile at its distance from P. A dome
//!   also moves in P's tangent plane, radially away from P, by the same solution's membrane
//!   field `u(rho)` ([`shell`]), which carries the load to the support: it is brought to zero at
//!   the clamp by the edge's bending layer,
//!   `u (1 - e^(-beta s) (cos beta s + sin beta s))`, `beta = 1 / (sqrt 2 l)`, `s` the distance
//!   to the support along the mesh edges (zero displacement and slope at a clamped edge;
//!   Timoshenko & Woinowsky-Krieger § 114) \[our choice: the dome's flanks, where the dimple
//!   has decayed, are where most of its surface moves\].
//! * **solid**: Boussinesq's half-space below P down to the support at distance L, and the body's
//!   rigid motion on its support patch (a flat punch of radius a_s, the support's extent):
//!   `C = (1 + nu)(3 - 2 nu) / (2 pi E L) + (1 - nu^2) / (2 E a_s)` (the point load's
//!   displacement at depth L; the punch's compliance), anchors at distance rho moving along the
//!   force by `(1 - nu^2)/(pi E) (1/rho - 1/L) + (1 - nu^2) / (2 E a_s)`.
//!
//! # Several contacts
//!
//! Linear elasticity couples the contacts: a load at P_m moves the surface at P_k by
//! `c_km F_m` along n_k (`c_km = n_k . G_m(P_k) n_m`, the same load-path response evaluated at
//! the other contact point: pressing the top of a ring pushes its sides out, towards a probe
//! there). Each region's depth is shared accordingly,
//!
//! ```text
//! delta_k = d_H(|F_k|) + c_kk |F_k| + sum_{m != k} c_km |F_m|
//! ```
//!
//! solved by Newton in the local depths from last tick's forces (at most [`COUPLED_STEPS`]
//! steps; one region is the scalar series solve). The cross compliances are recomputed only when one of the two
//! regions is (re)built. The anchors superpose exactly. Solving each region alone, as the
//! precomputed tier does, underestimates the ring's two-contact forces by 20-35 % (docs/tiers.md).
//!
//! Loads out of the ring's plane (a press on the flat side of the tube) go the same way, in the
//! two half rings' out-of-plane bending and torsion ([`path`], "Out of the plane"): the
//! deflection along the axis and the section's rotation times the anchor's offset.
//!
//! Anchor forces (`TickOutput::anchor_forces`) are zero in this tier: its load paths end at the
//! support, not at the anchors.
//!
//! # Units and signs
//!
//! SI: \[m\], \[N\], \[Pa\], compliances \[m/N\]. Normals point out of the object.
//!
//! # References
//!
//! S. Timoshenko, *Strength of Materials* I, §§ 83-84 (rings); E. Reissner, J. Math. Phys. 25
//! (1946) (shells); K. L. Johnson, *Contact Mechanics*, 1985, §§ 3.2, 4.2 (Boussinesq, Hertz).

pub mod anchored;
pub mod builds;
pub mod field;
pub mod path;
pub mod reference;
pub mod shell;

use crate::anchors::AnchorSet;
use crate::contact::{ContactRegion, ContactTracker, ContactTrackerBuildError, ToolState};
use crate::force::effective_modulus;
use crate::math::{Mat3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::ElasticObject;
use crate::physics::{Physics, TickOutput};
use crate::precomputed::{hertz_radius, series_force};
pub use anchored::AnchoredField;
pub use builds::{
    BuildRequest, BuildResult, BuildService, BuildSite, InlineBuilds, MAX_BUILD_ANCHORS,
    MAX_BUILD_PARTNERS,
};
pub use field::FieldLoad;
use path::{Arc, BeamSection};
use shell::{PointLoadedShell, SampledShell};
use std::f64::consts::{PI, TAU};

/// Most Newton steps of the coupled force solve of several regions per tick (module docs,
/// "Several contacts"); it stops earlier when every depth residual is below 1e-14 m.
pub const COUPLED_STEPS: usize = 30;

/// The width of the ring that ovalizes in a tube's section, as a multiple of the tube's length,
/// fitted once to the converged finite-element model's free-rim ovalization of the shipped tube
/// (docs/tiers.md) \[our choice\].
pub const TUBE_RING_WIDTH: Real = 1.5;

/// Gaussian elimination with partial pivoting of the augmented `n x (n + 1)` row-major system in
/// `m`, in place: afterwards column `n` holds the solution. `false` when singular.
fn gauss_solve(m: &mut [Real], n: usize) -> bool {
    let w = n + 1;
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&a, &b| m[a * w + col].abs().total_cmp(&m[b * w + col].abs()))
            .unwrap_or(col);
        let magnitude = m[pivot * w + col].abs();
        if magnitude.is_nan() || magnitude <= 1e-300 {
            return false;
        }
        if pivot != col {
            for j in 0..w {
                m.swap(pivot * w + j, col * w + j);
            }
        }
        for row in 0..n {
            if row == col {
                continue;
            }
            let factor = m[row * w + col] / m[col * w + col];
            if factor != 0.0 {
                for j in col..w {
                    m[row * w + j] -= factor * m[col * w + j];
                }
            }
        }
    }
    for row in 0..n {
        m[row * w + n] /= m[row * w + row];
    }
    true
}

/// The geometry of a ring: an upright torus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingGeometry {
    /// Centre of the torus \[m\].
    pub centre: Point3,
    /// The torus axis (normal of the ring's plane).
    pub axis: UnitVec3,
    /// Centre-line radius \[m\].
    pub major_radius: Real,
    /// Tube radius \[m\].
    pub tube_radius: Real,
}

/// The geometry of a tube: a hollow circular cylinder standing on its base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeGeometry {
    /// Centre of the base (the supported end) \[m\].
    pub base: Point3,
    /// The tube's axis, from the base to the free end.
    pub axis: UnitVec3,
    /// Outer radius \[m\].
    pub outer_radius: Real,
    /// Inner (hole) radius \[m\].
    pub inner_radius: Real,
    /// Length along the axis \[m\].
    pub height: Real,
}

/// How the object carries a load to its support (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Structure {
    /// A ring: curved beams along the centre line.
    Ring(RingGeometry),
    /// A shell: a wall of thickness `wall` \[m\].
    Shell {
        /// Wall thickness \[m\].
        wall: Real,
    },
    /// A tube standing on its base: its wall as a shell, its section as a cantilever.
    Tube(TubeGeometry),
    /// A solid body.
    Solid,
}

impl Structure {
    /// The family's name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ring(_) => "ring",
            Self::Shell { .. } => "shell",
            Self::Tube(_) => "tube",
            Self::Solid => "solid",
        }
    }
}

/// One factor per structural family multiplying its global compliance and anchor responses,
/// fitted once against the converged finite-element felt force at 1 mm (docs/tiers.md shows the
/// fit and the errors before and after). 1 is the textbook solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Rings.
    pub ring: Real,
    /// Shells and tubes.
    pub shell: Real,
    /// Solids.
    pub solid: Real,
}

impl Calibration {
    /// The textbook solutions, uncalibrated.
    pub const TEXTBOOK: Self = Self {
        ring: 1.0,
        shell: 1.0,
        solid: 1.0,
    };

    /// The factor of `structure`'s family.
    #[must_use]
    pub fn of(&self, structure: &Structure) -> Real {
        match structure {
            Structure::Ring(_) => self.ring,
            Structure::Shell { .. } | Structure::Tube(_) => self.shell,
            Structure::Solid => self.solid,
        }
    }

    /// The factor of `structure`'s family set to `factor`.
    pub fn set(&mut self, structure: &Structure, factor: Real) {
        match structure {
            Structure::Ring(_) => self.ring = factor,
            Structure::Shell { .. } | Structure::Tube(_) => self.shell = factor,
            Structure::Solid => self.solid = factor,
        }
    }
}

impl Default for Calibration {
    /// The fitted factors (docs/tiers.md; `cargo run --release -p deform-core --example
    /// calibrate_skeleton` refits them): the worst felt-force error over 0.2-2 mm on the
    /// reference objects goes from 14 % (textbook) to 10 % (fitted).
    fn default() -> Self {
        Self {
            ring: 0.86,
            shell: 1.05,
            solid: 0.50,
        }
    }
}

/// The knobs of the `skeleton` tier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalParameters {
    /// Young's modulus \[Pa\].
    pub youngs_modulus: Real,
    /// Poisson's ratio.
    pub poisson_ratio: Real,
    /// Most simultaneous contact regions.
    pub max_contacts: usize,
    /// Most tools.
    pub max_tools: usize,
    /// Rebuild a region's responses when P moved more than this \[m\].
    pub rebuild_tolerance: Real,
    /// The object's structure.
    pub structure: Structure,
    /// The per-family factors.
    pub calibration: Calibration,
}

/// Why the tier could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysicalBuildError {
    /// A parameter is out of range; the payload names it.
    #[error("skeleton-tier parameter `{0}` is out of range")]
    BadParameter(&'static str),
    /// A ring structure needs a support off the ring's axis to clamp its beams at. Fix: give
    /// the object a support (`[support]`) away from the torus centre.
    #[error("a ring needs a support away from its centre to clamp its beams at")]
    NoRingSupport,
    /// The contact tracker rejected the mesh or the capacity. Fix: see the inner error.
    #[error("contact: {0}")]
    Contact(#[from] ContactTrackerBuildError),
}

/// The ring's frame in its plane: `e1` from the centre towards the support, `e2 = axis x e1`,
/// and the clamp's half angle.
#[derive(Debug, Clone, Copy)]
struct RingFrame {
    ring: RingGeometry,
    e1: Vec3,
    e2: Vec3,
    clamp: Real,
    section: BeamSection,
}

impl RingFrame {
    /// The polar angle in \[0, 2 pi) of the projection of `x` on the ring's plane.
    fn angle(&self, x: &Point3) -> Real {
        let r = x - self.ring.centre;
        r.dot(&self.e2).atan2(r.dot(&self.e1)).rem_euclid(TAU)
    }

    /// The centre-line point at polar angle `psi`.
    fn point(&self, psi: Real) -> Point3 {
        self.ring.centre + (self.e1 * psi.cos() + self.e2 * psi.sin()) * self.ring.major_radius
    }

    /// The two half rings from polar angle `psi` to the clamp, or `None` inside the clamp.
    fn beams(&self, psi: Real) -> Option<[Arc; 2]> {
        if psi <= self.clamp || psi >= TAU - self.clamp {
            return None;
        }
        let arc = |to| Arc {
            radius: self.ring.major_radius,
            from: psi,
            to,
            section: self.section,
        };
        Some([arc(self.clamp), arc(TAU - self.clamp)])
    }

    /// `[e1 e2]` as a 3x2 matrix.
    fn basis(&self) -> nalgebra::Matrix3x2<Real> {
        nalgebra::Matrix3x2::from_columns(&[self.e1, self.e2])
    }
}

/// Where a unit load acts, as the load paths need it: the surface point, its outward normal,
/// the contact radius \[m\] and the surface's mean curvature there \[1/m\].
#[derive(Debug, Clone, Copy)]
struct LoadSite {
    point: Point3,
    normal: UnitVec3,
    radius: Real,
    curvature: Real,
}

/// A region's responses, rebuilt per region (sized once).
#[derive(Debug, Clone)]
struct Responses {
    id: u32,
    /// Whether a build for this region has arrived (until then the region is felt through the
    /// interim compliance and moves no anchor: [`PhysicalSkeletonModel::set_build_service`]).
    built: bool,
    /// Whether a build for this region was handed over, and at which point.
    requested: bool,
    requested_point: Point3,
    /// The first ticket of the region in this slot (older builds are another region's).
    since_ticket: u64,
    built_point: Point3,
    compliance: Mat3,
    anchors: Vec<Mat3>,
    /// The region's felt force magnitude last tick \[N\] (the coupled solve's warm start).
    last_force: Real,
}

/// The `skeleton` tier's physics (module docs).
#[derive(Debug, Clone)]
pub struct PhysicalSkeletonModel {
    object: ElasticObject,
    anchors: AnchorSet,
    params: PhysicalParameters,
    e_star: Real,
    tracker: ContactTracker,
    solver: ResponseSolver,
    /// Per vertex, the distance to the support along the mesh edges \[m\] (a dome's membrane
    /// field vanishes there; empty for the other structures).
    support_distance: Vec<Real>,
    slots: Vec<Responses>,
    builds: u64,
    /// Build tickets handed out (each request's, increasing over the model's life).
    tickets: u64,
    /// `cross[a K + b]`: the global normal compliance at slot a's point for a unit load at slot
    /// b's point \[m/N\] (module docs, "Several contacts"), written when a build of either
    /// region arrives.
    cross: Vec<Real>,
    /// Where builds run: `None` inline, in the tick (deterministic: `HeadlessRun`, the tests);
    /// else a service that builds elsewhere (the haptic server's builder thread).
    service: ServiceSlot,
    request: Box<BuildRequest>,
    result: Box<BuildResult>,
    /// The interim normal compliance at sample points (point, outward normal, `n . C n`
    /// \[m/N\]): what a new region is felt through until its build arrives (empty inline).
    interim: Vec<(Point3, Vec3, Real)>,
    // per-region scratch of one tick, in the tracker's order
    magnitude: Vec<Real>,
    self_compliance: Vec<Real>,
    hertz: Vec<Real>,
    local: Vec<Real>,
    jacobian: Vec<Real>,
}

/// What a region build needs of the model, and nothing of its mesh beyond the support: the
/// load paths' parameters, the ring's frame, the support points, the anchors as targets. Cheap
/// to clone (no mesh), so a builder thread holds its own (module `builds`).
#[derive(Debug, Clone)]
pub struct ResponseSolver {
    params: PhysicalParameters,
    ring: Option<RingFrame>,
    support: Vec<Point3>,
    support_radius: Real,
    bbox_diagonal: Real,
    /// The anchors: position, outward normal, distance to the support along the mesh edges.
    targets: Vec<(Point3, Vec3, Real)>,
}

impl ResponseSolver {
    /// Number of anchors.
    #[must_use]
    pub fn anchor_count(&self) -> usize {
        self.targets.len()
    }

    /// The global compliance `C` \[m/N\] and the anchor responses `G_j` \[m/N\] at the surface
    /// point `point` with outward normal `normal`, contact radius `radius` and surface mean
    /// curvature `curvature` \[1/m\] (module docs). Writes `anchors.len()` matrices.
    pub fn responses_at(
        &self,
        point: &Point3,
        normal: &UnitVec3,
        radius: Real,
        curvature: Real,
        anchors: &mut [Mat3],
    ) -> Mat3 {
        let targets = self.targets.iter().copied();
        anchors.iter_mut().for_each(|g| *g = Mat3::zeros());
        let site = LoadSite {
            point: *point,
            normal: *normal,
            radius,
            curvature,
        };
        self.responses_to(&site, targets, false, |j, g| {
            if let Some(slot) = anchors.get_mut(j) {
                *slot = g;
            }
        })
    }

    /// As [`responses_at`](Self::responses_at), for any surface points `targets` (position,
    /// outward normal, distance to the support along the surface, infinite when unknown)
    /// instead of the anchors: hands each target's response to `sink` with the
    /// target's index (a target the load paths do not reach, such as one on a ring's clamp, is
    /// skipped: zero). `tabulate` evaluates the ring's beam field from a table of stations along
    /// each half ring instead of integrating it per target (for the surface field's many
    /// targets; relative difference below 1e-4, see `ring_responses`).
    fn responses_to(
        &self,
        site: &LoadSite,
        targets: impl Iterator<Item = (Point3, Vec3, Real)>,
        tabulate: bool,
        mut sink: impl FnMut(usize, Mat3),
    ) -> Mat3 {
        let (point, normal, radius, curvature) =
            (&site.point, &site.normal, site.radius, site.curvature);
        let (e, nu) = (self.params.youngs_modulus, self.params.poisson_ratio);
        let cal = self.params.calibration;
        let n = normal.into_inner();
        match (self.params.structure, &self.ring) {
            (Structure::Ring(_), Some(frame)) => {
                let targets = targets.map(|(x, n, _)| (x, n));
                ring_responses(frame, targets, point, tabulate, |j, g| {
                    sink(j, g * cal.ring)
                })
                .map(|c| c * cal.ring)
                .unwrap_or_else(Mat3::zeros)
            }
            (Structure::Shell { wall }, _) => {
                let s = self.wall_shell(wall, curvature);
                let c = s.compliance * cal.shell;
                let beta = 1.0 / (2f64.sqrt() * s.decay_length);
                let sampled = tabulate.then(|| SampledShell::new(&s));
                for (j, (position, target_normal, to_support)) in targets.enumerate() {
                    let r = position - point;
                    let rho = r.norm();
                    let (profile, in_plane) = match &sampled {
                        Some(t) => (t.profile(rho), t.in_plane(rho)),
                        None => (s.profile(rho), s.in_plane(rho)),
                    };
                    let radial = (r - n * n.dot(&r))
                        .try_normalize(1e-12)
                        .unwrap_or_else(Vec3::zeros);
                    let edge = if to_support.is_finite() {
                        let b = beta * to_support;
                        1.0 - (-b).exp() * (b.cos() + b.sin())
                    } else {
                        1.0
                    };
                    // a push along -n moves the membrane away from P
                    let membrane = -in_plane * cal.shell * edge;
                    sink(
                        j,
                        dimple(c * profile, &n, &target_normal) + radial * n.transpose() * membrane,
                    );
                }
                n * n.transpose() * c
            }
            (Structure::Tube(t), _) => {
                // the wall's dimple with the hoop radius of its mid-surface: the section's
                // translation and ovalization are the beam's and the ring's below
                let wall = t.outer_radius - t.inner_radius;
                let s = PointLoadedShell::new(0.5 * (t.outer_radius + t.inner_radius), wall, e, nu);
                let c = s.compliance;
                let beam = Cantilever::of(&t, e, nu);
                let a = t.axis.into_inner();
                let lateral = Mat3::identity() - a * a.transpose();
                let h = beam.station(point);
                let p_dir = (lateral * (point - t.base))
                    .try_normalize(1e-12)
                    .unwrap_or_else(Vec3::zeros);
                let sampled = tabulate.then(|| SampledShell::new(&s));
                for (j, (position, target_normal, _)) in targets.enumerate() {
                    let z = beam.station(&position);
                    let r = lateral * (position - t.base);
                    let r_dir = r.try_normalize(1e-12).unwrap_or_else(Vec3::zeros);
                    let theta = r_dir.dot(&p_dir).clamp(-1.0, 1.0).acos();
                    // the section translates with the lateral force and tilts with its slope;
                    // it ovalizes with the force towards the axis
                    let rho = (position - point).norm();
                    let profile = sampled
                        .as_ref()
                        .map_or_else(|| s.profile(rho), |t| t.profile(rho));
                    let g = dimple(c * profile, &n, &target_normal) * cal.shell
                        + lateral * beam.deflection(z, h)
                        - a * r.transpose() * lateral * beam.slope(z, h)
                        + r_dir * p_dir.transpose() * beam.ovalization(theta, z);
                    sink(j, g);
                }
                n * n.transpose() * c * cal.shell
                    + lateral * beam.deflection(h, h)
                    + p_dir * p_dir.transpose() * beam.ovalization(0.0, h)
            }
            _ => {
                let depth = self
                    .support
                    .iter()
                    .map(|s| (s - point).norm())
                    .fold(Real::INFINITY, Real::min)
                    .min(self.bbox_diagonal)
                    .max(radius);
                let k = cal.solid / (PI * e);
                // the body's rigid motion on its support patch: a flat punch of radius a_s
                let punch = cal.solid * (1.0 - nu * nu) / (2.0 * e * self.support_radius);
                for (j, (position, _, _)) in targets.enumerate() {
                    let rho = (position - point).norm().max(radius);
                    let w = k * (1.0 - nu * nu) * (1.0 / rho - 1.0 / depth).max(0.0);
                    sink(j, Mat3::identity() * (w + punch));
                }
                let column = k * 0.5 * (1.0 + nu) * (3.0 - 2.0 * nu) / depth;
                n * n.transpose() * (column + punch)
            }
        }
    }

    /// The point-loaded shell of a wall of thickness `wall` whose outer surface has mean
    /// curvature `curvature` \[1/m\] at the load (mid-surface radius; flat beyond the body's
    /// size).
    fn wall_shell(&self, wall: Real, curvature: Real) -> PointLoadedShell {
        let (e, nu) = (self.params.youngs_modulus, self.params.poisson_ratio);
        let outer = 1.0 / curvature.abs().max(1.0 / self.bbox_diagonal);
        let mid = if curvature >= 0.0 {
            outer - 0.5 * wall
        } else {
            outer + 0.5 * wall
        };
        PointLoadedShell::new(mid.max(wall), wall, e, nu)
    }
}

impl PhysicalSkeletonModel {
    /// Builds the tier and sizes every buffer its step uses.
    ///
    /// # Errors
    ///
    /// [`PhysicalBuildError`].
    pub fn new(
        object: ElasticObject,
        anchors: AnchorSet,
        params: PhysicalParameters,
    ) -> Result<Self, PhysicalBuildError> {
        let p = params;
        if !(p.youngs_modulus.is_finite() && p.youngs_modulus > 0.0) {
            return Err(PhysicalBuildError::BadParameter("youngs_modulus"));
        }
        if !(p.poisson_ratio > -1.0 && p.poisson_ratio < 0.5) {
            return Err(PhysicalBuildError::BadParameter("poisson_ratio"));
        }
        if p.max_tools == 0 || p.max_tools > u16::MAX as usize {
            return Err(PhysicalBuildError::BadParameter("max_tools"));
        }
        if !(p.rebuild_tolerance.is_finite() && p.rebuild_tolerance >= 0.0) {
            return Err(PhysicalBuildError::BadParameter("rebuild_tolerance"));
        }
        let c = p.calibration;
        if ![c.ring, c.shell, c.solid]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
        {
            return Err(PhysicalBuildError::BadParameter("calibration"));
        }
        match p.structure {
            Structure::Shell { wall } if !(wall.is_finite() && wall > 0.0) => {
                return Err(PhysicalBuildError::BadParameter("wall"));
            }
            Structure::Tube(t)
                if !(t.inner_radius > 0.0
                    && t.outer_radius > t.inner_radius
                    && t.height > 0.0
                    && t.outer_radius.is_finite()
                    && t.height.is_finite()
                    && t.base.coords.iter().all(|c| c.is_finite())) =>
            {
                return Err(PhysicalBuildError::BadParameter("tube"));
            }
            Structure::Ring(r)
                if !(r.major_radius > 0.0
                    && r.tube_radius > 0.0
                    && r.major_radius.is_finite()
                    && r.tube_radius.is_finite()) =>
            {
                return Err(PhysicalBuildError::BadParameter("ring"));
            }
            _ => {}
        }
        let support: Vec<Point3> = object
            .positions()
            .iter()
            .zip(object.support())
            .filter(|(_, s)| **s)
            .map(|(x, _)| *x)
            .collect();
        let support_radius = patch_radius(&support).max(object.mean_edge_length());
        let ring = match p.structure {
            Structure::Ring(ring) => {
                Some(ring_frame(ring, &support, object.mean_edge_length(), &p)?)
            }
            _ => None,
        };
        if anchors.len() > MAX_BUILD_ANCHORS {
            return Err(PhysicalBuildError::BadParameter("anchors (at most 128)"));
        }
        if p.max_contacts > MAX_BUILD_PARTNERS + 1 {
            return Err(PhysicalBuildError::BadParameter(
                "max_contacts (at most 32)",
            ));
        }
        let tracker = ContactTracker::new(&object, p.max_contacts)?;
        let support_distance = match p.structure {
            Structure::Shell { .. } => distance_to_support(&object),
            _ => Vec::new(), // rt-ok: sized once in new
        };
        let to_support = |v: u32| {
            support_distance
                .get(v as usize)
                .copied()
                .unwrap_or(Real::INFINITY)
        };
        let solver = ResponseSolver {
            params: p,
            ring,
            support,
            support_radius,
            bbox_diagonal: object.bbox_diagonal(),
            targets: anchors
                .as_slice()
                .iter()
                .map(|a| (a.position, a.normal.into_inner(), to_support(a.vertex)))
                .collect(),
        };
        let slots = (0..p.max_contacts)
            .map(|_| Responses {
                id: u32::MAX,
                built: false,
                requested: false,
                requested_point: Point3::origin(),
                since_ticket: 0,
                last_force: 0.0,
                built_point: Point3::origin(),
                compliance: Mat3::zeros(),
                anchors: vec![Mat3::zeros(); anchors.len()], // rt-ok: sized once in new
            })
            .collect();
        Ok(Self {
            e_star: effective_modulus(p.youngs_modulus, p.poisson_ratio),
            object,
            anchors,
            params,
            tracker,
            solver,
            support_distance,
            slots,
            builds: 0,
            tickets: 0,
            cross: vec![0.0; p.max_contacts * p.max_contacts], // rt-ok: sized once in new
            service: ServiceSlot(None),
            request: Box::new(BuildRequest::empty()), // rt-ok: sized once in new
            result: BuildResult::boxed(),
            interim: Vec::new(), // rt-ok: filled by set_build_service, before the loop
            magnitude: vec![0.0; p.max_contacts], // rt-ok: sized once in new
            self_compliance: vec![0.0; p.max_contacts], // rt-ok: sized once in new
            hertz: vec![0.0; p.max_contacts], // rt-ok: sized once in new
            local: vec![0.0; p.max_contacts], // rt-ok: sized once in new
            jacobian: vec![0.0; p.max_contacts * (p.max_contacts + 1)], // rt-ok: sized once in new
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
    pub fn parameters(&self) -> &PhysicalParameters {
        &self.params
    }

    /// Region builds applied so far (inline, or received from the build service).
    #[must_use]
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Forgets every contact region (the next contact builds afresh).
    pub fn reset(&mut self) {
        self.tracker.clear();
        self.slots.iter_mut().for_each(|s| s.id = u32::MAX);
    }

    /// The global compliance `C` \[m/N\] and the anchor responses `G_j` \[m/N\] at the surface
    /// point `point` with outward normal `normal`, contact radius `radius` and surface mean
    /// curvature `curvature` \[1/m\] (module docs). Writes `anchors.len()` matrices.
    pub fn responses_at(
        &self,
        point: &Point3,
        normal: &UnitVec3,
        radius: Real,
        curvature: Real,
        anchors: &mut [Mat3],
    ) -> Mat3 {
        self.solver
            .responses_at(point, normal, radius, curvature, anchors)
    }

    /// The solver of the region builds (what a build service runs; module `builds`).
    #[must_use]
    pub fn solver(&self) -> &ResponseSolver {
        &self.solver
    }

    /// The distance of vertex `v` to the support along the mesh edges \[m\] (infinite when not
    /// kept: the structure does not need it).
    fn support_distance_of(&self, v: usize) -> Real {
        self.support_distance
            .get(v)
            .copied()
            .unwrap_or(Real::INFINITY)
    }

    /// [`ResponseSolver::responses_to`] (the surface field evaluates it at every vertex).
    fn responses_to(
        &self,
        site: &LoadSite,
        targets: impl Iterator<Item = (Point3, Vec3, Real)>,
        tabulate: bool,
        sink: impl FnMut(usize, Mat3),
    ) -> Mat3 {
        self.solver.responses_to(site, targets, tabulate, sink)
    }

    /// Hands the build of region `r` over when the region is new (or its slot last held another
    /// region) or its point moved more than the rebuild tolerance since the last build handed
    /// over. Inline (no service) the build runs here and is applied at once, so a tick sees its
    /// own builds; with a service it is submitted (a full service is retried next tick). A new
    /// region starts with no build: no anchor motion, no coupling, the interim compliance.
    fn request_build(&mut self, r: usize) {
        let region = self.tracker.regions()[r];
        let s = region.slot as usize;
        let k = self.params.max_contacts;
        if region.created || self.slots[s].id != region.id {
            let slot = &mut self.slots[s];
            slot.id = region.id;
            slot.last_force = 0.0;
            slot.built = false;
            slot.requested = false;
            slot.since_ticket = self.tickets + 1;
            slot.compliance = Mat3::zeros();
            slot.anchors.iter_mut().for_each(|g| *g = Mat3::zeros());
            for other in 0..k {
                self.cross[s * k + other] = 0.0;
                self.cross[other * k + s] = 0.0;
            }
        }
        let slot = &self.slots[s];
        if slot.requested
            && (slot.requested_point - region.point).norm() <= self.params.rebuild_tolerance
        {
            return;
        }
        self.tickets += 1;
        let req = &mut *self.request;
        req.slot = region.slot;
        req.region = region.id;
        req.ticket = self.tickets;
        req.site = site_of(&self.object, &self.support_distance, &region);
        req.partner_count = 0;
        for other in self.tracker.regions() {
            if other.slot == region.slot || req.partner_count >= MAX_BUILD_PARTNERS {
                continue;
            }
            req.partners[req.partner_count] = builds::BuildPartner {
                slot: other.slot,
                region: other.id,
                site: site_of(&self.object, &self.support_distance, other),
            };
            req.partner_count += 1;
        }
        let handed = match &mut self.service.0 {
            None => {
                self.solver.build(&self.request, &mut self.result);
                true
            }
            Some(service) => service.submit(&self.request),
        };
        if !handed {
            self.tickets -= 1;
            return;
        }
        let slot = &mut self.slots[s];
        slot.requested = true;
        slot.requested_point = region.point;
        if self.service.0.is_none() {
            self.apply_build();
        }
    }

    /// Applies the finished builds: inline the one in `self.result` (called by
    /// `request_build`), else every build the service has ready. A build for a region that is
    /// gone (its slot reassigned) is dropped.
    fn receive_builds(&mut self) {
        loop {
            let Some(service) = &mut self.service.0 else {
                return;
            };
            if !service.receive(&mut self.result) {
                return;
            }
            self.apply_build();
        }
    }

    /// Copies the build in `self.result` into its slot, and its cross compliances with the
    /// partners that are still the same regions.
    fn apply_build(&mut self) {
        let k = self.params.max_contacts;
        let b = &*self.result;
        let s = b.slot as usize;
        let current = |slots: &[Responses], slot: usize, region: u32| {
            slots
                .get(slot)
                .is_some_and(|x| x.id == region && b.ticket >= x.since_ticket)
        };
        if !current(&self.slots, s, b.region) {
            return;
        }
        let n = self.anchors.len().min(b.anchor_count);
        let slot = &mut self.slots[s];
        slot.compliance = b.compliance;
        slot.anchors[..n].copy_from_slice(&b.anchors[..n]);
        slot.built_point = b.point;
        slot.built = true;
        for c in &b.cross[..b.cross_count.min(MAX_BUILD_PARTNERS)] {
            let p = c.slot as usize;
            if p < k && current(&self.slots, p, c.region) {
                self.cross[s * k + p] = c.from_partner;
                self.cross[p * k + s] = c.to_partner;
            }
        }
        self.builds += 1;
    }

    /// Where builds run: `service` builds elsewhere (a builder thread; the haptic server's), and
    /// from now on a new region is felt through the interim compliance (the nearest of
    /// `samples` precomputed surface points facing its way, computed here) until its build
    /// arrives; a region that moved keeps its previous build until the new one arrives. Both
    /// keep the force bounded and continuous while a build is under way. `None` goes back to
    /// building inline (in the tick).
    pub fn set_build_service(&mut self, service: Option<Box<dyn BuildService>>, samples: usize) {
        self.service = ServiceSlot(service);
        self.interim.clear();
        if self.service.0.is_none() || samples == 0 {
            return;
        }
        let positions = self.object.positions();
        let normals = self.object.normals();
        let stride = (positions.len() / samples).max(1);
        let mut none: [Mat3; 0] = [];
        for v in (0..positions.len()).step_by(stride) {
            if self.object.support().get(v).copied().unwrap_or(true) {
                continue;
            }
            let curvature = self.object.mean_curvature().get(v).copied().unwrap_or(0.0);
            let n = normals[v];
            let c = self.solver.responses_at(
                &positions[v],
                &n,
                self.object.mean_edge_length(),
                curvature,
                &mut none,
            );
            let nn = n.into_inner();
            let c = nn.dot(&(c * nn));
            if c.is_finite() {
                self.interim.push((positions[v], nn, c.max(0.0)));
            }
        }
    }

    /// The interim normal compliance at `point` with outward `normal` \[m/N\]: the nearest
    /// sample facing the same way (0, the local contact alone, without samples).
    fn interim_compliance(&self, point: &Point3, normal: &Vec3) -> Real {
        let mut best = (Real::INFINITY, 0.0);
        for (x, n, c) in &self.interim {
            let d = (x - point).norm_squared();
            if n.dot(normal) > 0.0 && d < best.0 {
                best = (d, *c);
            }
        }
        best.1
    }

    /// The felt force magnitudes of this tick's regions into `self.magnitude`: every region's
    /// depth shared between its Hertz contact, its own global compliance and the other
    /// regions' loads (module docs, "Several contacts"). One region: the monotone scalar series
    /// solve. Several: Newton in the local depths `x_k` (`|F_k| = kappa_k x_k^(3/2)`, so the
    /// Jacobian `I + C diag(1.5 kappa x^(1/2))` is finite at zero force) from last tick's
    /// forces, at most [`COUPLED_STEPS`] steps, each a dense solve in preallocated scratch.
    fn coupled_forces(&mut self) {
        let k = self.params.max_contacts;
        let regions = self.tracker.regions();
        let n = regions.len();
        for (r, region) in regions.iter().enumerate() {
            let slot = &self.slots[region.slot as usize];
            let nr = region.normal.into_inner();
            self.self_compliance[r] = if slot.built {
                nr.dot(&(slot.compliance * nr)).max(0.0)
            } else {
                self.interim_compliance(&region.point, &nr)
            };
            let r_e = hertz_radius(&self.object, region);
            // kappa of F = kappa x^(3/2)
            self.hertz[r] = 4.0 / 3.0 * self.e_star * r_e.sqrt();
            self.magnitude[r] = if n == 1 {
                series_force(self.e_star, region.depth, self.self_compliance[r], r_e)
            } else {
                slot.last_force
            };
        }
        if n < 2 {
            return;
        }
        // x from the warm-start forces
        for r in 0..n {
            self.local[r] = (self.magnitude[r] / self.hertz[r]).max(0.0).powf(2.0 / 3.0);
        }
        let c = |a: usize, b: usize| {
            if a == b {
                self.self_compliance[a]
            } else {
                self.cross[regions[a].slot as usize * k + regions[b].slot as usize]
            }
        };
        for _ in 0..COUPLED_STEPS {
            // residual g and Jacobian J, as the augmented n x (n + 1) system J dx = g
            let w = n + 1;
            let mut worst: Real = 0.0;
            for (a, region) in regions.iter().enumerate() {
                let mut g = self.local[a] - region.depth;
                for b in 0..n {
                    let xb = self.local[b];
                    g += c(a, b) * self.hertz[b] * xb * xb.sqrt();
                    self.jacobian[a * w + b] =
                        Real::from(u8::from(a == b)) + c(a, b) * 1.5 * self.hertz[b] * xb.sqrt();
                }
                self.jacobian[a * w + n] = g;
                worst = worst.max(g.abs());
            }
            if worst.is_nan() || worst <= 1e-14 {
                break;
            }
            if !gauss_solve(&mut self.jacobian[..n * w], n) {
                break;
            }
            for a in 0..n {
                self.local[a] = (self.local[a] - self.jacobian[a * w + n]).max(0.0);
            }
        }
        for r in 0..n {
            let x = self.local[r];
            let f = self.hertz[r] * x * x.sqrt();
            self.magnitude[r] = if f.is_finite() { f } else { 0.0 };
        }
    }
}

/// Per vertex of `object`, the distance to its support along the mesh edges \[m\] (infinite
/// without a support). Built once, O(E log V).
fn distance_to_support(object: &ElasticObject) -> Vec<Real> {
    use crate::interp::geodesic::{EdgeGraph, GeodesicWorkspace};
    let graph = EdgeGraph::new(
        object.positions(),
        object.adjacency_offsets(),
        object.adjacency(),
    );
    let mut workspace = GeodesicWorkspace::new(&graph);
    let seeds = (0..object.vertex_count() as u32).filter(|&v| object.support()[v as usize]);
    workspace.run_from(&graph, seeds, 0.0);
    workspace.dist
}

/// The shell's dimple at a target (outward normal `target_normal`) for a unit force at a point
/// of outward normal `n`, where the dimple's deflection per newton is `w`: along the target's
/// normal, on the far face of the wall with the opposite sign.
fn dimple(w: Real, n: &Vec3, target_normal: &Vec3) -> Mat3 {
    let side = if target_normal.dot(n) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    target_normal * n.transpose() * (w * side)
}

/// A tube's section as a Timoshenko cantilever clamped at the base: bending stiffness
/// `EI = E pi (R_o^4 - R_i^4) / 4` and shear stiffness `kappa G A` with Cowper's `kappa` of a
/// hollow circle (module docs).
#[derive(Debug, Clone, Copy)]
struct Cantilever {
    base: Point3,
    axis: Vec3,
    height: Real,
    ei: Real,
    kga: Real,
    mid_radius: Real,
    /// `R^3 / (pi E I)` of the ovalizing ring \[m/N\].
    ring_flexibility: Real,
}

impl Cantilever {
    fn of(t: &TubeGeometry, e: Real, nu: Real) -> Self {
        let (ro, ri) = (t.outer_radius, t.inner_radius);
        let m2 = (ri / ro).powi(2);
        let q = (1.0 + m2).powi(2);
        let kappa = 6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * m2);
        let g = e / (2.0 * (1.0 + nu));
        let (mid, wall) = (0.5 * (ro + ri), ro - ri);
        let ring_ei = e * TUBE_RING_WIDTH * t.height * wall.powi(3) / 12.0;
        Self {
            mid_radius: mid,
            ring_flexibility: mid.powi(3) / (PI * ring_ei),
            base: t.base,
            axis: t.axis.into_inner(),
            height: t.height,
            ei: e * PI * (ro.powi(4) - ri.powi(4)) / 4.0,
            kga: kappa * g * PI * (ro * ro - ri * ri),
        }
    }

    /// The axial station of `x`, within the tube \[m\].
    fn station(&self, x: &Point3) -> Real {
        (x - self.base).dot(&self.axis).clamp(0.0, self.height)
    }

    /// Lateral deflection at station `z` per newton of lateral force at station `h` \[m/N\].
    fn deflection(&self, z: Real, h: Real) -> Real {
        let bending = if z <= h {
            z * z * (3.0 * h - z)
        } else {
            h * h * (3.0 * z - h)
        } / (6.0 * self.ei);
        bending + z.min(h) / self.kga
    }

    /// The bending slope at station `z` per newton of lateral force at station `h` \[1/N\].
    fn slope(&self, z: Real, h: Real) -> Real {
        let zz = z.min(h);
        zz * (2.0 * h - zz) / (2.0 * self.ei)
    }

    /// The section's inward radial displacement at angle `theta` from the load and station `z`
    /// per newton of force towards the axis \[m/N\]: a ring of the wall's section and width
    /// [`TUBE_RING_WIDTH`] x the tube's length under a point load balanced by the cantilever's
    /// shear flow, `w = R^3 / (pi E I) sum_{n=2..4} cos(n theta) / (n^2 - 1)^2` (Timoshenko's
    /// ring; n = 1 is the translation above), restrained at the clamped base over the length R.
    fn ovalization(&self, theta: Real, z: Real) -> Real {
        let series: Real = (2..=4)
            .map(|n| {
                let n = Real::from(n);
                (n * theta).cos() / (n * n - 1.0).powi(2)
            })
            .sum();
        let restraint = 1.0 - (-z / self.mid_radius).exp();
        self.ring_flexibility * series * restraint
    }
}

/// Where a region loads the object, as a build needs it.
fn site_of(object: &ElasticObject, support_distance: &[Real], region: &ContactRegion) -> BuildSite {
    BuildSite {
        point: region.point,
        normal: region.normal,
        radius: region.radius,
        curvature: mean_curvature_at(object, region),
        support_distance: support_distance
            .get(region.deepest_vertex as usize)
            .copied()
            .unwrap_or(Real::INFINITY),
    }
}

/// The model's build service (`None`: inline). A clone builds inline: a service is one
/// model's (a builder thread answers one servo).
struct ServiceSlot(Option<Box<dyn BuildService>>);

impl Clone for ServiceSlot {
    fn clone(&self) -> Self {
        Self(None)
    }
}

impl core::fmt::Debug for ServiceSlot {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(if self.0.is_some() {
            "ServiceSlot(service)"
        } else {
            "ServiceSlot(inline)"
        })
    }
}

/// The surface's mean curvature at the region's deepest vertex \[1/m\] (positive convex).
fn mean_curvature_at(object: &ElasticObject, region: &ContactRegion) -> Real {
    object
        .mean_curvature()
        .get(region.deepest_vertex as usize)
        .copied()
        .unwrap_or(0.0)
}

/// The radius of the support patch \[m\]: the largest distance of a support vertex from their
/// centroid (0 without support).
fn patch_radius(support: &[Point3]) -> Real {
    if support.is_empty() {
        return 0.0;
    }
    let centroid = support.iter().fold(Vec3::zeros(), |s, p| s + p.coords) / support.len() as Real;
    support
        .iter()
        .map(|p| (p.coords - centroid).norm())
        .fold(0.0, Real::max)
}

/// The ring's frame: `e1` towards the centroid of the support (projected on the plane), the
/// clamp's half angle the widest support vertex seen from the centre.
fn ring_frame(
    ring: RingGeometry,
    support: &[Point3],
    edge: Real,
    p: &PhysicalParameters,
) -> Result<RingFrame, PhysicalBuildError> {
    let axis = ring.axis.into_inner();
    let project = |x: &Point3| {
        let r = x - ring.centre;
        r - axis * r.dot(&axis)
    };
    let mut sum = Vec3::zeros();
    for s in support {
        sum += project(s);
    }
    let e1 = sum
        .try_normalize(1e-9 * ring.major_radius)
        .ok_or(PhysicalBuildError::NoRingSupport)?;
    let e2 = axis.cross(&e1);
    let clamp = support
        .iter()
        .filter_map(|s| project(s).try_normalize(1e-12))
        .map(|d| d.dot(&e2).atan2(d.dot(&e1)).abs())
        .fold(0.0, Real::max)
        .min(0.25 * PI);
    // the support patch: its half extents along the ring (e2, the beams' tangent at the clamp)
    // and across it (the axis), each vertex standing for half an edge around it
    let extent = |d: &Vec3| {
        let (lo, hi) = support
            .iter()
            .map(|s| (s - ring.centre).dot(d))
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        0.5 * (hi - lo).max(0.0) + 0.5 * edge
    };
    let (along, across) = (extent(&e2), extent(&axis));
    let g = p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio));
    let patch = SupportPatch {
        along,
        across,
        shear_modulus: g,
        poisson_ratio: p.poisson_ratio,
    };
    // the two half rings end on the one patch and share it (a press near the top loads both
    // ends alike): each end turns by twice the moment over the patch's stiffness
    let section = BeamSection {
        clamp_out_of_plane: [2.0 / patch.twisting(), 2.0 / patch.rocking(), 0.0],
        ..BeamSection::circle(ring.tube_radius, p.youngs_modulus, p.poisson_ratio)
    };
    Ok(RingFrame {
        ring,
        e1,
        e2,
        clamp,
        section,
    })
}

/// A rigid rectangular patch bonded to an elastic body, of half extents `along` and `across` a
/// line in its plane: the static rotational stiffnesses of a rigid foundation on a half-space
/// (Gazetas 1991, fitted to boundary-element solutions within a few per cent), for the ring's
/// clamp out of its plane: rocking about the line (the half rings' torque) and twisting about
/// the patch's normal (their bending moment there) \[our choice: the finite-element model holds
/// the ring by its support patch, not by a rigid section. The tube above the patch is narrower
/// than a half-space, so the real clamp is somewhat softer than this; and the stiffness goes with
/// the patch's width cubed, which a mesh resolves to about one edge (docs/tiers.md)\].
#[derive(Debug, Clone, Copy)]
struct SupportPatch {
    along: Real,
    across: Real,
    shear_modulus: Real,
    poisson_ratio: Real,
}

impl SupportPatch {
    /// Moment per rotation about the line along the patch \[N m/rad\]: about the long axis
    /// `G/(1 - nu) I^0.75 (L/B)^0.25 (2.4 + 0.5 B/L)`, about the short axis
    /// `3 G/(1 - nu) I^0.75 (L/B)^0.15`, with `I` the patch's second moment about that axis.
    fn rocking(&self) -> Real {
        let k = self.shear_modulus / (1.0 - self.poisson_ratio);
        let (a, b) = (self.along, self.across);
        if a >= b {
            let i = 4.0 / 3.0 * a * b.powi(3);
            k * i.powf(0.75) * (a / b).powf(0.25) * (2.4 + 0.5 * b / a)
        } else {
            let i = 4.0 / 3.0 * a * b.powi(3);
            3.0 * k * i.powf(0.75) * (b / a).powf(0.15)
        }
    }

    /// Moment per rotation about the patch's normal \[N m/rad\]:
    /// `G J^0.75 (4 + 11 (1 - B/L)^10)`, `J` the patch's polar moment.
    fn twisting(&self) -> Real {
        let (l, b) = (self.along.max(self.across), self.along.min(self.across));
        let j = 4.0 / 3.0 * l * b * (l * l + b * b);
        self.shear_modulus * j.powf(0.75) * (4.0 + 11.0 * (1.0 - b / l).powi(10))
    }
}

/// Stations along each half ring of the tabulated beam field (`ring_responses`).
const RING_STATIONS: usize = 64;

/// The ring's world compliance at `point` and the responses at `targets`, handed to `sink`
/// (module docs), `None` when P lies on the clamp. `tabulate`: the beam field of each half ring
/// at `RING_STATIONS + 1` stations from one sweep ([`Arc::station_fields`]), interpolated
/// linearly in the arc parameter (the field is smooth along the arc: within 1e-3 of the integral
/// per target on the shipped ring, which the tests check), for the surface field's thousands of
/// targets.
fn ring_responses(
    frame: &RingFrame,
    targets: impl Iterator<Item = (Point3, Vec3)>,
    point: &Point3,
    tabulate: bool,
    mut sink: impl FnMut(usize, Mat3),
) -> Option<Mat3> {
    let psi = frame.angle(point);
    let beams = frame.beams(psi)?;
    let inverse = |a: &Arc| a.flexibility(0.0, 0.0).try_inverse();
    let k = [inverse(&beams[0])?, inverse(&beams[1])?];
    let c = (k[0] + k[1]).try_inverse()?;
    // out of the plane: the same two half rings in bending and torsion
    let inverse_o = |a: &Arc| a.out_of_plane_flexibility(0.0, 0.0).try_inverse();
    let ko = [inverse_o(&beams[0])?, inverse_o(&beams[1])?];
    let co = (ko[0] + ko[1]).try_inverse()?;
    let basis = frame.basis();
    // (u1, u2, theta) at P per in-plane world force: C [e1 e2]^T
    let force_in: Mat3 =
        nalgebra::Matrix3x2::from_columns(&[c.column(0), c.column(1)]) * basis.transpose();
    // (w, theta_1, theta_2) at P per newton along the axis
    let force_out: Vec3 = co.column(0).into();
    let field = |b: usize, t: Real| -> (Mat3, Vec3) {
        (
            beams[b].flexibility(t, 0.0) * k[b] * force_in,
            beams[b].out_of_plane_flexibility(t, 0.0) * ko[b] * force_out,
        )
    };
    // the stations only for the surface field: the anchors' builds on the servo thread
    // integrate per anchor and skip them
    let table = tabulate.then(|| {
        let mut table = [[(Mat3::zeros(), Vec3::zeros()); RING_STATIONS + 1]; 2];
        let mut w = [Mat3::zeros(); RING_STATIONS + 1];
        let mut w_o = [Mat3::zeros(); RING_STATIONS + 1];
        for (b, stations) in table.iter_mut().enumerate() {
            beams[b].station_fields(&mut w, &mut w_o);
            for (i, f) in stations.iter_mut().enumerate() {
                *f = (w[i] * k[b] * force_in, w_o[i] * ko[b] * force_out);
            }
        }
        table
    });
    let axis = frame.ring.axis.into_inner();
    for (j, (position, _)) in targets.enumerate() {
        let psi_j = frame.angle(&position);
        let offset = position - frame.point(psi_j);
        let Some((b, t)) = beams
            .iter()
            .enumerate()
            .map(|(b, arc)| (b, arc.parameter(psi_j)))
            .find(|(_, t)| (0.0..1.0).contains(t))
        else {
            continue;
        };
        // the load beam b carries, its field at the target's centre-line point, to world
        let (w, o) = if let Some(table) = &table {
            let x = t * RING_STATIONS as Real;
            let i = (x.floor() as usize).min(RING_STATIONS - 1);
            let f = x - i as Real;
            let (lo, hi) = (table[b][i], table[b][i + 1]);
            (lo.0 * (1.0 - f) + hi.0 * f, lo.1 * (1.0 - f) + hi.1 * f)
        } else {
            field(b, t)
        };
        let to_world = nalgebra::Matrix3::from_columns(&[frame.e1, frame.e2, axis.cross(&offset)]);
        // out of the plane: the deflection along the axis and the section's rotation times the
        // target's offset from the centre line
        let rotation = frame.e1 * o.y + frame.e2 * o.z;
        let out_of_plane = (axis * o.x + rotation.cross(&offset)) * axis.transpose();
        sink(j, to_world * w + out_of_plane);
    }
    let block = nalgebra::Matrix2::new(c[(0, 0)], c[(0, 1)], c[(1, 0)], c[(1, 1)]);
    Some(basis * block * basis.transpose() + axis * axis.transpose() * co[(0, 0)])
}

impl Physics for PhysicalSkeletonModel {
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
        let (anchors, max_tools) = (self.anchors.len(), self.params.max_tools);
        if !crate::precomputed::begin_beamless(
            out,
            &mut self.tracker,
            &self.object,
            tools,
            anchors,
            max_tools,
        ) {
            return;
        }
        for r in 0..self.tracker.regions().len() {
            self.request_build(r);
        }
        self.receive_builds();
        self.coupled_forces();
        for (r, region) in self.tracker.regions().iter().enumerate() {
            let slot = &mut self.slots[region.slot as usize];
            slot.last_force = self.magnitude[r];
            let force = -region.normal.into_inner() * self.magnitude[r];
            for (u, g) in out.anchor_displacements.iter_mut().zip(&slot.anchors) {
                *u += g * force;
            }
            crate::precomputed::report_region(out, region, force);
        }
        crate::precomputed::contain_non_finite(out);
    }
}
