//! The beam skeleton of one contact region: beams from the contact point P to the admissible
//! anchors, the force split over them and the anchor motion, stored as per-anchor gains
//! (beam-skeleton.md §3.4 item 7, §3.5-3.7; issue 3 items 5-7 and 10).
//!
//! # Model
//!
//! Inputs: the equivalent contact point P (on the rest surface), its outward normal `n_P`, the
//! equivalent contact radius `a_c`, the unit direction `f` of the force that the tool applies
//! to the object (frictionless contact: `f = -n_P`), and the current anchor positions `A_j`.
//!
//! **Admissible anchors** (§3.4 item 7) \[our choice\]: `|A_j - P| >= L_min`,
//! `L_min = max(3 a_c, min_length_fraction x bbox diagonal)`. A very short beam is nearly
//! rigid and would take the whole load.
//!
//! **Beam per admissible anchor** (§3.5):
//!
//! ```text
//! L = |A - P|, e = (A - P)/L
//! straight   if the segment P-A lies inside the object [L&X via paper], or circular beams are
//!            off, or the circle is nearly flat (b > flat_ratio L) [our choice]:
//!            K = (3 E I / L^3)(I3 - e e^T)                       bending only, tip free
//! circular   otherwise [paper §III.C]:
//!   plane    m = normalize(e x f)                                 the plane through P, A, F
//!            (f parallel to e [our choice]: m = normalize(e x n_P), then e x n_A, then the
//!             bounding-box axis, thinnest first, within 0.1 of perpendicular to e - the ring's
//!             own plane for a ring pressed towards its far side; beam-skeleton.md's "hole
//!             axis" plane would cut a ring's tube twice; if none fits, a straight beam)
//!   section  S = plane ∩ object; rho_P, rho_A = curvature of the section loop nearest to P
//!            (to A) at P (at A), three-point circle over +-h, h = curvature_span_edges x mean
//!            edge length
//!   radius   b = 1/min(|rho_P|, |rho_A|) + epsilon  [paper];  b < L/2 -> b = L/2 + epsilon,
//!            rho = 0 or b > flat_ratio L -> straight  [our choice]
//!   centre   C on the bisector of PA in the plane, |C - M| = sqrt(b^2 - L^2/4), on the side
//!            opposite n_P + n_A  [our choice]
//!   arc      minor span alpha = 2 asin(L/(2b)); the arc must run through material: the
//!            mid-fibre points (radius b - w/2) at k/8 of the span, k = 1..7, must be inside
//!            the object; else the major arc 2 pi - alpha, else the other centre (minor,
//!            major)  [our choice]
//!   mid-wall else (mid_wall_arc, default on) the circle through P, M and A  [our choice,
//!   circle   beam-skeleton.md §3.5 item 8 extended to every beam]:
//!              M_o = the point halfway (by arc length) along the shorter path of the section
//!                    loop through P, from P to the loop point nearest A
//!              M   = M_o - (t_min/2) n_o,  n_o = in-plane part of the outward surface normal
//!                    at M_o (normalised); M must be inside the object
//!              C, b = circumcentre and circumradius of P, M, A; arc from P through M to A,
//!                    span = the angle of A from P in that sense (may exceed pi)
//!            with the same inside test and b <= flat_ratio L (P and A stay on the outer fibre)
//!   planes   the plane through F first; else (arc_plane_search, off by default) the planes
//!            through P and A rotated about P-A by +-k pi/8, k = 1..4, nearest first, each
//!            with the paper's b (from the plane through F) and then the mid-wall circle; of
//!            a mirror pair (+k, -k) that both hold an arc the shorter arc (b x span) wins,
//!            so mirror-symmetric contacts get mirror-symmetric beams; else a straight beam
//!            across the hole  [our choice; this also builds the beams to inner anchors, for
//!            which the paper gives no construction]
//!   frame    e1 = (P - C)/b (radial at P), e2 = unit tangent at P towards A along the arc
//!   width    w = width_fraction x t_min (t_min = minimum wall thickness), a = b - w,
//!            out-of-plane depth h_z = w  [our choice, §3.5 item 6]
//!   C_P      sym. physical 2x2 end compliance [m/N] in (e1, e2), from beam::curved (the
//!            beam engineer's thin or exact model)
//!   K        chord release (default) [our choice]: n = m x e, the in-plane unit normal of
//!            the chord; the beam carries only the in-plane force along n:
//!              K = n n^T / (n_P^T C_P n_P),   n_P = [e1 e2]^T n
//!            full stiffness (chord_release off): K = [e1 e2] C_P^-1 [e1 e2]^T
//!            tangential load off: only the radial component, K = e1 e1^T / C_P,11
//! ```
//!
//! **Why the chord release** \[our choice, issue 3 item "nearer anchors carry more"\]: a
//! bending-only straight beam carries no force along its axis; the full 2x2 stiffness of a
//! circular beam is stiffest nearly along its chord (a quarter arc clamped at A: the thin-beam
//! compliance `(R^3/EI) [[pi/4, 1/2], [1/2, 3pi/4 - 2]]` has eigenvalues 1.115 and 0.027,
//! the stiff one within 12 degrees of the chord), and in the flat limit `b -> inf` it becomes
//! rigid along the chord while the straight beam it switches to at `b = flat_ratio L` is free
//! along it. In the compatible split, where all beams share P's motion, that chord stiffness
//! made the circular beams carry an arch thrust: on the ring of `scenes/ring.toml` pressed at
//! the top, `|F^j|/|F|` was 0.30 at the side anchors (99 mm from P, circular, horizontal part
//! 0.24) against 0.23 at the nearer (36 mm, straight) ones - the issue-3 measurement of
//! 2.17 N vs 1.79 N. Releasing the chord treats both beam kinds alike (no force along P-A; in
//! the flat limit `n^T C_P n -> L^3/(3EI)`, the straight beam's in-plane bending compliance):
//! the same press gives 0.40 (36 mm), 0.013 (99 mm), 0.0015 (135 mm) for the outer anchors
//! and 0.12 (51 mm), 0.004 (118 mm) for the inner ones; `deform scene run scenes/ring.toml
//! --seconds 1.5 --rows-per-s 2` (|F| = 7.44 N) now gives 3.00 N (36 mm), 0.099 N (99 mm),
//! 0.011 N (135 mm) outer and 0.90 N (51 mm), 0.031 N (118 mm) inner. Checked and ruled out as causes: the
//! section (both kinds use `w x h_z`, below), the arc's path (it runs through the tube, mid
//! fibre 69 mm from the ring centre, tube 50-70 mm) and the curved model (thin and exact give
//! the same order). Giving the straight beams their axial stiffness `EA/L` instead (the
//! other consistent choice) was measured and rejected: the two-bar thrust of the near
//! straight beams then dominates (|g| = 1.2 at 36 mm, mostly horizontal) and on the convex
//! ellipsoid the farthest anchors carry the most.
//!
//! The straight beams use the same rectangular section `w x h_z`, `I = h_z w^3/12`, so
//! straight and circular beams of one skeleton have consistent stiffnesses \[our choice\].
//!
//! **Split and anchor motion**: see [`distribute`]. The compatible split (default) or the
//! paper-literal ratio split gives `F^j` for a unit force along `f`; anchor rule (A) gives the
//! displacement gain per unit depth, rule (C) the displacement gain per newton, with the
//! released-end compliance
//!
//! ```text
//! straight:  C^A = (L^3 / 3EI)(I3 - e e^T)
//! circular:  C^A = [e1_A e2_A] C_P [e1_A e2_A]^T, e1_A = (A - C)/b, e2_A = tangent at A
//!            pointing back to P (the same arc, clamped at P, loaded at A)  [our choice]
//! ```
//!
//! **Linearity** \[paper: the elastic solution is linear\]: at a fixed P the skeleton is built
//! once; each tick scales the per-anchor gains by the current force magnitude (and depth):
//!
//! ```text
//! F^j(t)  = |F|(t) g_j                  g_j  = force gain [N/N]
//! dU_j(t) = d(t)  h_j   (rule A)        h_j  = displacement gain [m/m]
//! dU_j(t) = |F|(t) h_j  (rule C)        h_j  = displacement gain [m/N]
//! ```
//!
//! # Measured behaviour (paper objects, default parameters)
//!
//! - Anchor forces per newton of contact force, `|F^j|/|F|`, pressed along -n at the paper
//!   points (default anchors; h7 scratch run, release): half shell at the apex 0.227 (two
//!   outer anchors at 107 mm, circular), 0.209 (inner, 109 mm), 0.068 (inner, 152 mm), 0.057
//!   (outer, 160 mm, circular) - the paper's Fig. 8 order; ellipsoid at the top 0.16 (59 mm),
//!   0.08 (72 mm), 0.05 (79 mm), 0.02 (80 mm); ring at the top 0.27-0.16 for the straight
//!   beams at 44-53 mm, 0.035-0.015 for the circular ones at 91-99 mm, at most 0.013 beyond.
//!   With the full circular stiffness (`chord_release` off) the arch thrust dominated: the
//!   shell's nearest outer anchors carried 1.35 each (20.2 N at |F| = 12.3 N, horizontal
//!   parts cancelling) and the ring's circular beams at 91-99 mm 0.24-0.29, more than the
//!   straight ones at 44-53 mm (0.06-0.10). The sum is F to 1e-15 in every case.
//! - Scale of the anchor rules on the ring pressed 2 mm at the top (|F| = 40 N; measured
//!   before the mid-wall circle and the chord release):
//!   rule (A) moves the anchors at most 0.56 mm (bounded by d); rule (C) moves them up to
//!   21 m (6.3 m with the tangential load off), because the beams are `w = 4 mm` rubber bars
//!   (`E I = 6.4e-5 N m^2`) - outside linear theory, as curved-beam.md (e)9 warns. Rule (C)
//!   is only meaningful with a calibrated `E I` (a wider `width_fraction`) or as ratios.
//! - Beam kinds over every 4th vertex of the paper's objects as contact point (model default
//!   anchors: ring 18, shell 10, cylinder 24; force along -n; `SkeletonBuilder` directly), as
//!   the share of the beams whose segment P-A leaves the object that are circular
//!   (ring / shell / cylinder): the paper's plane alone 11 / 28 / 13 % (with the old 3-point
//!   inside test 9 / 35 / 19 %); the paper's rotated-plane search alone 33 / 41 / 18 %; the
//!   paper's plane with the mid-wall circle (default) 26 / 67 / 45 %; both with
//!   `arc_plane_search` 89 / 93 / 90 %. The rest are straight beams across the hole.
//! - Build cost of one skeleton with those anchors (same run, release, this shared 2-core
//!   machine, mean over the contacts): paper's plane 0.27-0.41 ms; default (mid-wall, which
//!   reuses the section of the plane through F) 0.36-0.50 ms; with `arc_plane_search`
//!   1.2-1.6 ms (a section per rotated plane). `cargo bench -p deform-core --bench model --
//!   skeleton_build` (median, anchors spread over both surfaces, 8 / 32 / 128 anchors):
//!   before (paper's plane, 3-point test) 0.10-0.25 / 0.40-0.97 / 1.5-3.7 ms; now (default)
//!   0.14-0.32 / 0.55-1.21 / 2.1-4.6 ms (ring fastest, shell slowest). A rebuild with more
//!   than ~25 anchors does not fit one 1 kHz tick.
//! - `arc_plane_search` stays off by default: besides 3-4x the build cost (beyond one 1 kHz
//!   tick at 10-24 anchors), on the half shell pressed at its apex it breaks the paper's Fig. 8 order (an inner
//!   anchor at 109 mm gets a long arc carrying 0.04 while a straight fallback across the
//!   cavity at 152 mm carries 0.11).
//!
//! # Units
//!
//! SI: \[m\], \[N\], \[Pa\], stiffness \[N/m\], compliance \[m/N\].
//!
//! # Reference
//!
//! T. Cui, J. Xiao, A. Song, "Modeling Global Deformation using Circular Beams for Haptic
//! Interaction", §III.C-D; beam-skeleton.md §3.4-3.7; curved-beam.md for the beam mathematics.

pub mod distribute;

/// Interior points of an arc whose mid fibre must lie inside the object (at k/(n+1) of the
/// span, k = 1..n) for the arc to count as running through material.
const ARC_SAMPLES: u8 = 7;

use crate::beam::{CurvedModel, Material, Plane};
use crate::math::{Mat3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::{ElasticObject, Section, SectionWorkspace};
use distribute::SplitReport;

/// How the contact force is split over the beams (§3.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Distribution {
    /// Compatible parallel split `F^j = K_j K_tot^+ F` \[our choice\]: the beam forces sum to F
    /// and every beam shares the displacement of the common end. The default, because it is
    /// the only split that satisfies both of the paper's statements.
    #[default]
    Compatible,
    /// The paper-literal ratio split (trial forces `K_j delta_P`, rescaled by least squares);
    /// its residual is reported.
    PaperRatio,
}

/// How the anchors move (§3.7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnchorRule {
    /// Rule (A): `dU_j = gamma d F^j/|F|`, `|dU_j| <= d` \[our choice\]. Bounded by the depth,
    /// independent of the beam section.
    DepthShare {
        /// Share factor `gamma` in \[0, 1\].
        gamma: Real,
    },
    /// Rule (C): `dU_j = C_j^A F^j`, the released-end elastic motion [our choice, the closest
    /// reading of the paper]. Physically dimensioned; scales with `1/(E I)` of the beams.
    ReleasedEnd,
}

impl Default for AnchorRule {
    /// Rule (A) with `gamma = 1`: the whole depth is shared out by load (beam-skeleton.md
    /// §3.7 recommendation).
    fn default() -> Self {
        Self::DepthShare { gamma: 1.0 }
    }
}

/// Every knob of skeleton building.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkeletonParameters {
    /// Young's modulus `E` \[Pa\]. Default 3e6 (Table I, rubber).
    pub youngs_modulus: Real,
    /// Poisson's ratio `mu`. Default 0.47 (Table I).
    pub poisson_ratio: Real,
    /// `epsilon` of `b = 1/|rho_min| + epsilon` \[m\]. Default 1 mm (Table I: 0.5-1 mm).
    pub epsilon: Real,
    /// Beam width as a fraction of the minimum wall thickness, `w = f t_min`. Default 0.2
    /// ("much smaller than the minimum thickness" \[paper\]).
    pub width_fraction: Real,
    /// Build circular beams where the segment P-A leaves the object. Default true (off: every
    /// beam is straight, the Luo & Xiao base model).
    pub circular_beams: bool,
    /// Let circular beams carry the tangential load component `F2`. Default true (off: radial
    /// only, a knob of the accuracy study).
    pub tangential_load: bool,
    /// A circle with `b > flat_ratio L` becomes a straight beam. Default 20 (§3.5).
    pub flat_ratio: Real,
    /// `L_min = max(3 a_c, min_length_fraction x bbox diagonal)`. Default 0.1 (§3.4).
    pub min_length_fraction: Real,
    /// Half span of the three-point section curvature, in mean edge lengths. Default 3.
    pub curvature_span_edges: Real,
    /// The force split. Default [`Distribution::Compatible`].
    pub distribution: Distribution,
    /// The anchor-motion rule. Default [`AnchorRule::DepthShare`] with `gamma = 1`.
    pub anchor_rule: AnchorRule,
    /// The curved-beam theory. Default [`CurvedModel::Exact`] (the paper's plane-elasticity
    /// solution; `Thin` is the Castigliano beam).
    pub curved_model: CurvedModel,
    /// When no arc in the plane through P, A and F runs through material, try the planes
    /// through P and A rotated about P-A by +-k pi/8 (the paper's radius b, then the mid-wall
    /// circle) \[our choice\]. Default false (the plane through F only). Measured over every
    /// 4th vertex as contact point (release, module docs): the share of the beams leaving the
    /// material that are circular rises from 26 / 67 / 45 % to 89 / 93 / 90 % (ring / shell /
    /// cylinder, mid-wall circle on), at 1.2-1.6 ms per build instead of 0.36-0.50 ms.
    pub arc_plane_search: bool,
    /// When the circle of the paper's radius `b` has no arc through material in a plane, try
    /// the circle through P, A and the mid-wall point M of the section path between them
    /// (beam-skeleton.md §3.5 item 8, extended to every beam) \[our choice\]. Default true.
    pub mid_wall_arc: bool,
    /// Circular beams carry no force along their chord P-A, as the bending-only straight
    /// beams carry none along their axis (module docs, "chord release") \[our choice\].
    /// Default true (off: the full 2x2 in-plane stiffness, radial and tangential, whose
    /// arch thrust lets a far circular beam outweigh a near straight one).
    pub chord_release: bool,
}

impl Default for SkeletonParameters {
    fn default() -> Self {
        Self {
            youngs_modulus: 3.0e6,
            poisson_ratio: 0.47,
            epsilon: 1.0e-3,
            width_fraction: 0.2,
            circular_beams: true,
            tangential_load: true,
            flat_ratio: 20.0,
            min_length_fraction: 0.1,
            curvature_span_edges: 3.0,
            distribution: Distribution::Compatible,
            anchor_rule: AnchorRule::default(),
            curved_model: CurvedModel::Exact,
            arc_plane_search: false,
            mid_wall_arc: true,
            chord_release: true,
        }
    }
}

/// Why skeleton building could not start (checked once, in [`SkeletonBuilder::new`]).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SkeletonBuildError {
    /// A parameter is out of range; the payload names it. Fix: `E > 0`, `mu` in (-1, 0.5),
    /// `epsilon >= 0`, `width_fraction` in (0, 1), `flat_ratio > 1`, `min_length_fraction >= 0`,
    /// `curvature_span_edges > 0`, `gamma` in \[0, 1\], all finite.
    #[error("skeleton parameter `{0}` is out of range")]
    BadParameter(&'static str),
    /// No anchors. Fix: select at least one anchor.
    #[error("no anchors: a skeleton needs at least one")]
    NoAnchors,
    /// The object's minimum wall thickness is not finite and positive, so no beam width can be
    /// derived. Fix: check the mesh (it must be a closed solid).
    #[error("the object's minimum wall thickness is not positive")]
    BadWallThickness,
}

/// Why one skeleton could not be formed (returned by [`SkeletonBuilder::build`]).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SkeletonFormError {
    /// An input (point, normal, direction, radius or an anchor position) is not finite, or the
    /// direction is zero. Fix: pass finite values and a unit direction.
    #[error("non-finite or degenerate skeleton input")]
    NonFinite,
    /// The contact point lies farther than the tolerance from the object's rest surface.
    /// Fix: pass a point of the surface (the contact module projects P onto it).
    #[error("contact point is {distance} m from the surface (tolerance {tolerance} m)")]
    ContactOffSurface {
        /// Distance from the surface \[m\] (negative inside).
        distance: Real,
        /// The accepted tolerance \[m\].
        tolerance: Real,
    },
    /// No anchor is at least `L_min` away from P. Fix: more or better spread anchors, or a
    /// smaller `min_length_fraction`.
    #[error("no admissible anchor: every anchor is closer than L_min = {l_min} m")]
    NoAdmissibleAnchor {
        /// The exclusion radius \[m\].
        l_min: Real,
    },
    /// The anchor arrays do not match the builder's anchor count. Fix: pass one position and
    /// one normal per anchor.
    #[error("expected {expected} anchors, got {got}")]
    AnchorCount {
        /// Anchor count of the builder.
        expected: usize,
        /// Count passed.
        got: usize,
    },
}

/// What one anchor's beam is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BeamKind {
    /// No beam: the anchor is not admissible (closer than `L_min`).
    #[default]
    None,
    /// A straight cantilever.
    Straight,
    /// A circular cantilever.
    Circular,
}

/// Why a beam is straight although circular beams are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StraightReason {
    /// Not straight, or the segment P-A lies inside the object (the regular case).
    #[default]
    Regular,
    /// Circular beams are off.
    CircularOff,
    /// The force is parallel to P-A and no fallback plane was found.
    NoPlane,
    /// The section curvature is zero or `b > flat_ratio L`, and the mid-wall circle is off
    /// (with it on, such a beam tries the mid-wall circle and ends as `NoArc`).
    Flat,
    /// No arc runs through material: neither of the paper's circle nor of the mid-wall circle,
    /// in any plane tried.
    NoArc,
    /// The curved-beam model rejected the geometry or gave a non-definite compliance.
    BadBeam,
}

/// One anchor's beam in a built skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BeamReport {
    /// The beam kind.
    pub kind: BeamKind,
    /// Why a beam is straight (diagnostics of the degenerate cases).
    pub straight_reason: StraightReason,
    /// Chord length `|A - P|` \[m\].
    pub chord: Real,
    /// Outer radius `b` \[m\] (circular), 0 otherwise.
    pub radius: Real,
    /// Arc span `alpha` \[rad\] (circular), 0 otherwise.
    pub span: Real,
    /// Centre `C` \[m\] (circular), origin otherwise.
    pub centre: Point3,
    /// World-frame stiffness at P \[N/m\].
    pub stiffness: Mat3,
    /// World-frame released-end compliance at the anchor \[m/N\] (rule C).
    pub release_compliance: Mat3,
}

/// One built skeleton: beams and per-anchor gains (allocated once by [`Skeleton::new`]).
#[derive(Debug, Clone)]
pub struct Skeleton {
    point: Point3,
    direction: Vec3,
    beams: Vec<BeamReport>,
    force_gain: Vec<Vec3>,
    displacement_gain: Vec<Vec3>,
    report: SplitReport,
    rule: AnchorRule,
    valid: bool,
}

impl Skeleton {
    /// A skeleton for `anchor_count` anchors, empty (all gains zero) until built.
    #[must_use]
    pub fn new(anchor_count: usize) -> Self {
        Self {
            point: Point3::origin(),
            direction: Vec3::zeros(),
            beams: vec![BeamReport::default(); anchor_count],
            force_gain: vec![Vec3::zeros(); anchor_count],
            displacement_gain: vec![Vec3::zeros(); anchor_count],
            report: SplitReport::default(),
            rule: AnchorRule::default(),
            valid: false,
        }
    }

    /// Resets to the empty skeleton (zero gains).
    pub fn clear(&mut self) {
        self.beams
            .iter_mut()
            .for_each(|b| *b = BeamReport::default());
        self.force_gain.iter_mut().for_each(|g| *g = Vec3::zeros());
        self.displacement_gain
            .iter_mut()
            .for_each(|g| *g = Vec3::zeros());
        self.report = SplitReport::default();
        self.valid = false;
    }

    /// Whether the last build succeeded.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// The contact point P it was built at \[m\].
    #[must_use]
    pub fn point(&self) -> Point3 {
        self.point
    }

    /// The unit force direction `f` it was built for.
    #[must_use]
    pub fn direction(&self) -> Vec3 {
        self.direction
    }

    /// The beams, one per anchor (kind `None` for an inadmissible anchor).
    #[must_use]
    pub fn beams(&self) -> &[BeamReport] {
        &self.beams
    }

    /// Anchor force per newton of contact force, `g_j = F^j/|F|` \[N/N\], one per anchor.
    #[must_use]
    pub fn force_gains(&self) -> &[Vec3] {
        &self.force_gain
    }

    /// Anchor displacement gain, one per anchor: per metre of depth \[m/m\] under rule (A), per
    /// newton \[m/N\] under rule (C) (see [`Skeleton::anchor_rule`]).
    #[must_use]
    pub fn displacement_gains(&self) -> &[Vec3] {
        &self.displacement_gain
    }

    /// The rule the displacement gains follow.
    #[must_use]
    pub fn anchor_rule(&self) -> AnchorRule {
        self.rule
    }

    /// The split's report for a unit force (residual \[N/N\], shared end displacement \[m/N\]).
    #[must_use]
    pub fn split_report(&self) -> SplitReport {
        self.report
    }

    /// Anchor `j`'s displacement \[m\] for force magnitude `force` \[N\] and depth `depth` \[m\].
    #[must_use]
    pub fn anchor_displacement(&self, j: usize, force: Real, depth: Real) -> Vec3 {
        let g = self.displacement_gain.get(j).copied().unwrap_or_default();
        match self.rule {
            AnchorRule::DepthShare { .. } => g * depth,
            AnchorRule::ReleasedEnd => g * force,
        }
    }
}

/// The contact geometry a skeleton is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkeletonInput {
    /// Contact point P on the rest surface \[m\].
    pub point: Point3,
    /// Outward normal at P.
    pub normal: UnitVec3,
    /// Unit direction of the force the tool applies to the object (`-normal` without friction).
    pub direction: UnitVec3,
    /// Equivalent contact radius `a_c` \[m\].
    pub radius: Real,
}

/// Builds skeletons for one object and one anchor count; owns every scratch buffer, so
/// [`SkeletonBuilder::build`] allocates nothing.
///
/// # Example
///
/// The convex ellipsoid (60 x 60 x 40 mm, top at z = 0.080 m) pressed at its top: straight
/// beams only, the beam forces sum to the unit force.
///
/// ```
/// use deform_core::anchors::{AnchorParameters, AnchorSet};
/// use deform_core::math::{Point3, UnitVec3, Vec3};
/// use deform_core::mesh::generators;
/// use deform_core::skeleton::{BeamKind, Skeleton, SkeletonBuilder, SkeletonInput, SkeletonParameters};
///
/// let solid = generators::ellipsoid(&Default::default()).unwrap();
/// let anchors = AnchorSet::select(&solid, &AnchorParameters::default()).unwrap();
/// let pos: Vec<Point3> = anchors.as_slice().iter().map(|a| a.position).collect();
/// let nor: Vec<UnitVec3> = anchors.as_slice().iter().map(|a| a.normal).collect();
/// let mut builder = SkeletonBuilder::new(&solid, pos.len(), &SkeletonParameters::default()).unwrap();
/// let mut skeleton = Skeleton::new(pos.len());
/// let input = SkeletonInput {
///     point: Point3::new(0.0, 0.0, 0.080),
///     normal: UnitVec3::new_normalize(Vec3::z()),
///     direction: UnitVec3::new_normalize(-Vec3::z()),
///     radius: 0.003,
/// };
/// builder.build(&solid, &pos, &nor, &input, &mut skeleton).unwrap();
/// assert!(skeleton.beams().iter().all(|b| b.kind != BeamKind::Circular));
/// let sum: Vec3 = skeleton.force_gains().iter().sum();
/// assert!((sum + Vec3::z()).norm() < 1e-12);
/// // Degenerate case: a contact point off the surface is refused.
/// let off = SkeletonInput { point: Point3::new(0.0, 0.0, 0.1), ..input };
/// assert!(builder.build(&solid, &pos, &nor, &off, &mut skeleton).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct SkeletonBuilder {
    params: SkeletonParameters,
    material: Material,
    thin_axes: [usize; 3],
    anchor_count: usize,
    width: Real,
    depth: Real,
    inertia: Real,
    wall: Real,
    paper_mid: Option<Point3>,
    l_min_fixed: Real,
    half_span: Real,
    surface_tolerance: Real,
    section: SectionWorkspace,
    stiffness: Vec<Mat3>,
    forces: Vec<Vec3>,
    index: Vec<usize>,
}

impl SkeletonBuilder {
    /// Validates the parameters and sizes every buffer for `anchor_count` anchors on `object`.
    ///
    /// # Errors
    ///
    /// [`SkeletonBuildError`] for a parameter out of range, no anchors, or an object without a
    /// positive wall thickness.
    pub fn new(
        object: &ElasticObject,
        anchor_count: usize,
        params: &SkeletonParameters,
    ) -> Result<Self, SkeletonBuildError> {
        let p = params;
        let bad = SkeletonBuildError::BadParameter;
        if !(p.youngs_modulus.is_finite() && p.youngs_modulus > 0.0) {
            return Err(bad("youngs_modulus"));
        }
        let material = Material::new(p.youngs_modulus, p.poisson_ratio, Plane::Stress)
            .map_err(|_| bad("poisson_ratio"))?;
        if !(p.epsilon.is_finite() && p.epsilon >= 0.0) {
            return Err(bad("epsilon"));
        }
        if !(p.width_fraction > 0.0 && p.width_fraction < 1.0) {
            return Err(bad("width_fraction"));
        }
        if !(p.flat_ratio.is_finite() && p.flat_ratio > 1.0) {
            return Err(bad("flat_ratio"));
        }
        if !(p.min_length_fraction.is_finite() && p.min_length_fraction >= 0.0) {
            return Err(bad("min_length_fraction"));
        }
        if !(p.curvature_span_edges.is_finite() && p.curvature_span_edges > 0.0) {
            return Err(bad("curvature_span_edges"));
        }
        if let AnchorRule::DepthShare { gamma } = p.anchor_rule
            && !(0.0..=1.0).contains(&gamma)
        {
            return Err(bad("gamma"));
        }
        if anchor_count == 0 {
            return Err(SkeletonBuildError::NoAnchors);
        }
        let t_min = object.min_wall_thickness();
        if !(t_min.is_finite() && t_min > 0.0) {
            return Err(SkeletonBuildError::BadWallThickness);
        }
        let width = p.width_fraction * t_min;
        let depth = width;
        let edge = object.mean_edge_length();
        let (lo, hi) = object.bbox();
        let extent = hi - lo;
        let mut thin_axes = [0, 1, 2];
        thin_axes.sort_by(|&a, &b| extent[a].total_cmp(&extent[b]));
        Ok(Self {
            params: *p,
            material,
            thin_axes,
            anchor_count,
            width,
            depth,
            inertia: depth * width * width * width / 12.0,
            wall: t_min,
            paper_mid: None,
            l_min_fixed: p.min_length_fraction * object.bbox_diagonal(),
            half_span: p.curvature_span_edges * edge,
            surface_tolerance: 0.5 * edge.max(1e-9),
            section: object.section_workspace(),
            stiffness: vec![Mat3::zeros(); anchor_count],
            forces: vec![Vec3::zeros(); anchor_count],
            index: Vec::with_capacity(anchor_count),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn parameters(&self) -> &SkeletonParameters {
        &self.params
    }

    /// Beam width `w` \[m\] (also the out-of-plane depth `h_z`).
    #[must_use]
    pub fn beam_width(&self) -> Real {
        self.width
    }

    /// `L_min` for a contact of equivalent radius `radius` \[m\].
    #[must_use]
    pub fn min_length(&self, radius: Real) -> Real {
        (3.0 * radius).max(self.l_min_fixed)
    }

    /// Builds the skeleton of one contact into `out` (see the module docs). Allocation-free.
    ///
    /// `anchor_positions` are the anchors' current positions (rest plus the displacement of
    /// earlier regions, §3.8), `anchor_normals` their rest outward normals.
    ///
    /// # Errors
    ///
    /// [`SkeletonFormError`]; `out` is cleared (zero gains) on error.
    pub fn build(
        &mut self,
        object: &ElasticObject,
        anchor_positions: &[Point3],
        anchor_normals: &[UnitVec3],
        input: &SkeletonInput,
        out: &mut Skeleton,
    ) -> Result<(), SkeletonFormError> {
        out.clear();
        let n = self.anchor_count;
        if anchor_positions.len() != n || anchor_normals.len() != n || out.beams.len() != n {
            return Err(SkeletonFormError::AnchorCount {
                expected: n,
                got: anchor_positions.len(),
            });
        }
        let finite = input.point.coords.iter().all(|x| x.is_finite())
            && input.normal.iter().all(|x| x.is_finite())
            && input.direction.iter().all(|x| x.is_finite())
            && input.radius.is_finite()
            && input.radius >= 0.0
            && anchor_positions
                .iter()
                .all(|a| a.coords.iter().all(|x| x.is_finite()));
        if !finite || (input.direction.norm() - 1.0).abs() > 1e-6 {
            return Err(SkeletonFormError::NonFinite);
        }
        let distance = object.signed_distance(&input.point);
        if distance.is_nan() || distance.abs() > self.surface_tolerance {
            return Err(SkeletonFormError::ContactOffSurface {
                distance,
                tolerance: self.surface_tolerance,
            });
        }
        let l_min = self.min_length(input.radius);
        self.index.clear();
        for (j, a) in anchor_positions.iter().enumerate() {
            if (a - input.point).norm() >= l_min {
                self.index.push(j);
            }
        }
        if self.index.is_empty() {
            return Err(SkeletonFormError::NoAdmissibleAnchor { l_min });
        }
        for k in 0..self.index.len() {
            let j = self.index[k];
            let beam = self.beam(object, &anchor_positions[j], &anchor_normals[j], input);
            self.stiffness[k] = beam.stiffness;
            out.beams[j] = beam;
        }
        let m = self.index.len();
        let f = input.direction.into_inner();
        let report = match self.params.distribution {
            Distribution::Compatible => {
                distribute::compatible_split(&self.stiffness[..m], &f, &mut self.forces[..m])
            }
            Distribution::PaperRatio => {
                distribute::ratio_split(&self.stiffness[..m], &f, &f, &mut self.forces[..m])
            }
        };
        for k in 0..m {
            let j = self.index[k];
            let g = self.forces[k];
            out.force_gain[j] = g;
            out.displacement_gain[j] = match self.params.anchor_rule {
                AnchorRule::DepthShare { gamma } => distribute::depth_share_gain(&g, gamma),
                AnchorRule::ReleasedEnd => out.beams[j].release_compliance * g,
            };
        }
        let all_finite = out
            .force_gain
            .iter()
            .chain(out.displacement_gain.iter())
            .all(|g| g.iter().all(|x| x.is_finite()));
        if !all_finite {
            out.clear();
            return Err(SkeletonFormError::NonFinite);
        }
        out.point = input.point;
        out.direction = f;
        out.report = report;
        out.rule = self.params.anchor_rule;
        out.valid = true;
        Ok(())
    }

    fn straight(&self, chord: Real, axis: &Vec3, reason: StraightReason) -> BeamReport {
        let stiffness = beam_models::straight_stiffness(
            &self.material,
            self.width,
            self.depth,
            chord,
            &UnitVec3::new_unchecked(*axis),
        )
        .unwrap_or_else(Mat3::zeros);
        let bend = Mat3::identity() - axis * axis.transpose();
        let ei = self.params.youngs_modulus * self.inertia;
        BeamReport {
            kind: BeamKind::Straight,
            straight_reason: reason,
            chord,
            stiffness,
            release_compliance: bend * (chord * chord * chord / (3.0 * ei)),
            ..BeamReport::default()
        }
    }

    /// The unit normal of the beam plane: `e x f`, else `e x n_P`, else `e x n_A`, else the
    /// bounding-box axis (thinnest first) most nearly perpendicular to `e` (for a ring pressed
    /// towards its opposite side this is the ring's own plane) \[our choice\].
    fn beam_plane(
        &self,
        e: &Vec3,
        input: &SkeletonInput,
        anchor_normal: &UnitVec3,
    ) -> Option<UnitVec3> {
        let sin_min = 1e-3;
        for c in [input.direction, input.normal, *anchor_normal] {
            let m = e.cross(&c);
            if m.norm() > sin_min {
                return Some(UnitVec3::new_normalize(m));
            }
        }
        for k in self.thin_axes {
            let a = Vec3::ith(k, 1.0);
            if a.dot(e).abs() < 0.1 {
                return UnitVec3::try_new(a - e * a.dot(e), 1e-12);
            }
        }
        None
    }

    fn beam(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        anchor_normal: &UnitVec3,
        input: &SkeletonInput,
    ) -> BeamReport {
        let p = input.point;
        let chord_vec = anchor - p;
        let chord = chord_vec.norm();
        let e = chord_vec / chord;
        if object.segment_inside(&p, anchor) {
            return self.straight(chord, &e, StraightReason::Regular);
        }
        if !self.params.circular_beams {
            return self.straight(chord, &e, StraightReason::CircularOff);
        }
        // The beam plane through P, A and F (fallbacks: n_P, n_A, the bbox axes).
        let Some(m) = self.beam_plane(&e, input, anchor_normal) else {
            return self.straight(chord, &e, StraightReason::NoPlane);
        };
        // The radius b comes from the section by the plane through F [paper]; the rotated
        // planes keep it (they only search for a path through material) [our choice].
        let paper_b = self.radius_in_plane(object, anchor, &p, &m, chord);
        let mut reason = match paper_b {
            Err(r) if !self.params.mid_wall_arc => r,
            _ => StraightReason::NoArc,
        };
        // The plane through F first; then (arc_plane_search) the planes rotated about P-A by
        // +-k pi/8, k = 1..4, nearest first; of a mirror pair that both hold an arc the
        // shorter arc wins, so that mirror-symmetric contacts get mirror-symmetric beams.
        let rotations = if self.params.arc_plane_search { 4 } else { 0 };
        for k in 0..=rotations {
            let mut best: Option<BeamReport> = None;
            let turns: &[u8] = match k {
                0 => &[0],
                4 => &[4],
                _ => &[k, 8 - k],
            };
            for &turn in turns {
                let theta = Real::from(turn) * std::f64::consts::PI / 8.0;
                let mk = UnitVec3::new_normalize(
                    m.into_inner() * theta.cos() + e.cross(&m) * theta.sin(),
                );
                match self.arc_or_mid_wall(
                    object,
                    anchor,
                    anchor_normal,
                    input,
                    &mk,
                    chord,
                    &e,
                    paper_b,
                    turn == 0,
                ) {
                    Ok(beam) => {
                        if best.is_none_or(|b| beam.radius * beam.span < b.radius * b.span) {
                            best = Some(beam);
                        }
                    }
                    Err(StraightReason::BadBeam) => reason = StraightReason::BadBeam,
                    Err(_) => {}
                }
            }
            if let Some(beam) = best {
                return beam;
            }
        }
        self.straight(chord, &e, reason)
    }

    /// In the plane with unit normal `m`: the circle of the paper's radius (if `paper_b` is
    /// one), else (mid_wall_arc) the mid-wall circle; or why neither fits. `paper_plane`:
    /// `m` is the plane through F.
    #[allow(clippy::too_many_arguments)]
    fn arc_or_mid_wall(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        anchor_normal: &UnitVec3,
        input: &SkeletonInput,
        m: &UnitVec3,
        chord: Real,
        e: &Vec3,
        paper_b: Result<Real, StraightReason>,
        paper_plane: bool,
    ) -> Result<BeamReport, StraightReason> {
        let mut reason = StraightReason::NoArc;
        if let Ok(b) = paper_b {
            match self.arc_in_plane(object, anchor, anchor_normal, input, m, chord, e, b) {
                Ok(beam) => return Ok(beam),
                Err(StraightReason::NoArc) => {}
                Err(r) => reason = r,
            }
        }
        if self.params.mid_wall_arc {
            return self.mid_wall_arc(object, anchor, &input.point, m, chord, paper_plane);
        }
        Err(reason)
    }

    /// The outer radius `b = 1/|rho_min| + epsilon` from the section by the plane with unit
    /// normal `m` (module docs), or why the beam is straight.
    fn radius_in_plane(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        p: &Point3,
        m: &UnitVec3,
        chord: Real,
    ) -> Result<Real, StraightReason> {
        let p = *p;
        // Section curvature at P and at A.
        let (rho_p, rho_a) = {
            let section = object.section(&p, m, &mut self.section);
            let mut near_p: Option<&[Point3]> = None;
            let mut near_a: Option<&[Point3]> = None;
            let (mut dp, mut da) = (Real::INFINITY, Real::INFINITY);
            for l in section.loops() {
                let pts = section.points(l);
                for q in pts {
                    let x = (q - p).norm_squared();
                    if x < dp {
                        dp = x;
                        near_p = Some(pts);
                    }
                    let y = (q - anchor).norm_squared();
                    if y < da {
                        da = y;
                        near_a = Some(pts);
                    }
                }
            }
            self.paper_mid = if self.params.mid_wall_arc {
                loop_midpoint(&section, &p, anchor)
            } else {
                None
            };
            let rp = near_p.and_then(|pts| object.section_curvature_at(pts, &p, self.half_span));
            let ra =
                near_a.and_then(|pts| object.section_curvature_at(pts, anchor, self.half_span));
            (rp, ra)
        };
        let rho_min = match (rho_p, rho_a) {
            (Some(a), Some(b)) => a.abs().min(b.abs()),
            (Some(a), None) | (None, Some(a)) => a.abs(),
            (None, None) => 0.0,
        };
        if rho_min.is_nan() || rho_min <= 0.0 || !rho_min.is_finite() {
            return Err(StraightReason::Flat);
        }
        let eps = self.params.epsilon;
        let mut b = 1.0 / rho_min + eps;
        if b > self.params.flat_ratio * chord {
            return Err(StraightReason::Flat);
        }
        if b < 0.5 * chord + eps.max(1e-12) {
            b = 0.5 * chord + eps.max(1e-9 * chord);
        }
        Ok(b)
    }

    /// Whether the mid fibre (radius `b - w/2`) of the arc with centre `c`, frame (`e1`, `e2`)
    /// and `span` is inside the object at `ARC_SAMPLES` interior points.
    fn arc_inside(
        &self,
        object: &ElasticObject,
        c: &Point3,
        e1: &Vec3,
        e2: &Vec3,
        b: Real,
        span: Real,
    ) -> bool {
        let r_mid = b - 0.5 * self.width;
        (1..=ARC_SAMPLES).all(|k| {
            let th = span * Real::from(k) / Real::from(ARC_SAMPLES + 1);
            object.contains(&(c + (e1 * th.cos() + e2 * th.sin()) * r_mid))
        })
    }

    /// A circular beam of outer radius `b` from P to `anchor` in the plane with unit normal `m`
    /// (module docs), or why none fits.
    #[allow(clippy::too_many_arguments)]
    fn arc_in_plane(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        anchor_normal: &UnitVec3,
        input: &SkeletonInput,
        m: &UnitVec3,
        chord: Real,
        e: &Vec3,
        b: Real,
    ) -> Result<BeamReport, StraightReason> {
        let p = input.point;
        let chord_vec = e * chord;
        if self.width >= b {
            return Err(StraightReason::BadBeam);
        }
        // Centre candidates: opposite the mean outward normal first.
        let q = m.cross(e).normalize();
        let mean_n = input.normal.into_inner() + anchor_normal.into_inner();
        let h = (b * b - 0.25 * chord * chord).max(0.0).sqrt();
        let mid = p + chord_vec * 0.5;
        let first_sign = if q.dot(&mean_n) > 0.0 { -1.0 } else { 1.0 };
        let minor = 2.0 * (0.5 * chord / b).min(1.0).asin();
        for sign in [first_sign, -first_sign] {
            let c = mid + q * (sign * h);
            let e1 = (p - c) / b;
            // e2: in-plane unit tangent at P with A at +minor.
            let mut t = m.cross(&e1);
            if (anchor - c).dot(&t) < 0.0 {
                t = -t;
            }
            for (span, e2) in [(minor, t), (std::f64::consts::TAU - minor, -t)] {
                if self.arc_inside(object, &c, &e1, &e2, b, span) {
                    return self.circular(chord, b, &c, &e1, &e2, span);
                }
            }
        }
        Err(StraightReason::NoArc)
    }

    /// The circular beam through P, `anchor` and the mid-wall point M of the section by the
    /// plane with unit normal `m` (module docs, "mid-wall circle"), or why none fits.
    /// `paper_plane`: `m` is the plane through F, whose section midpoint `radius_in_plane`
    /// left in `paper_mid`.
    fn mid_wall_arc(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        p: &Point3,
        m: &UnitVec3,
        chord: Real,
        paper_plane: bool,
    ) -> Result<BeamReport, StraightReason> {
        let mid = if paper_plane {
            self.paper_mid
        } else {
            loop_midpoint(&object.section(p, m, &mut self.section), p, anchor)
        };
        let Some(mid_outer) = mid else {
            return Err(StraightReason::NoArc);
        };
        // Inward in-plane direction at the path midpoint: towards the material.
        let sp = object.closest_point(&mid_outer);
        let n = sp.normal.into_inner() - m.into_inner() * sp.normal.dot(m);
        let Some(n) = n.try_normalize(1e-9) else {
            return Err(StraightReason::NoArc);
        };
        let mw = mid_outer - n * (0.5 * self.wall);
        if !object.contains(&mw) {
            return Err(StraightReason::NoArc);
        }
        // Circumcircle of P, M, A (all in the plane).
        let (u, v) = (mw - p, anchor - p);
        let uxv = u.cross(&v);
        let denom = 2.0 * uxv.norm_squared();
        if denom.is_nan() || denom <= 0.0 {
            return Err(StraightReason::NoArc);
        }
        let c = p + (uxv.cross(&u) * v.norm_squared() + v.cross(&uxv) * u.norm_squared()) / denom;
        let b = (p - c).norm();
        if !(b.is_finite() && b > self.width) || b > self.params.flat_ratio * chord {
            return Err(StraightReason::NoArc);
        }
        let e1 = (p - c) / b;
        let mut t = m.cross(&e1);
        let angle = |x: &Point3, t: &Vec3| {
            let d = x - c;
            let a = d.dot(t).atan2(d.dot(&e1));
            if a < 0.0 {
                a + std::f64::consts::TAU
            } else {
                a
            }
        };
        let (mut th_m, mut th_a) = (angle(&mw, &t), angle(anchor, &t));
        if th_m > th_a {
            t = -t;
            th_m = angle(&mw, &t);
            th_a = angle(anchor, &t);
        }
        if !(th_m < th_a && th_a > 0.0) {
            return Err(StraightReason::NoArc);
        }
        if !self.arc_inside(object, &c, &e1, &t, b, th_a) {
            return Err(StraightReason::NoArc);
        }
        self.circular(chord, b, &c, &e1, &t, th_a)
    }

    /// The circular beam report for an arc of outer radius `b`, centre `c`, frame at P
    /// (`e1` radial, `e2` tangent towards A) and `span`, or `BadBeam` if the beam kernel rejects
    /// it.
    fn circular(
        &self,
        chord: Real,
        b: Real,
        c: &Point3,
        e1: &Vec3,
        e2: &Vec3,
        span: Real,
    ) -> Result<BeamReport, StraightReason> {
        let Some(comp) = beam_models::curved_compliance(
            &self.material,
            self.params.curved_model,
            b,
            self.width,
            self.depth,
            span,
        ) else {
            return Err(StraightReason::BadBeam);
        };
        let sym = (comp + comp.transpose()) * 0.5;
        let frame = nalgebra::Matrix3x2::from_columns(&[*e1, *e2]);
        let e1_a = e1 * span.cos() + e2 * span.sin();
        let e2_a = e1 * span.sin() - e2 * span.cos();
        let frame_a = nalgebra::Matrix3x2::from_columns(&[e1_a, e2_a]);
        let (stiffness, release) = if !self.params.tangential_load {
            // Radial load only.
            if sym[(0, 0)].is_nan() || sym[(0, 0)] <= 0.0 {
                return Err(StraightReason::BadBeam);
            }
            (
                e1 * e1.transpose() / sym[(0, 0)],
                e1_a * e1_a.transpose() * sym[(0, 0)],
            )
        } else if self.params.chord_release {
            // Only the in-plane load perpendicular to the chord: K = n n^T / (n^T C_P n).
            let chord_dir = (c + (e1_a * b)) - (c + (e1 * b));
            let Some(e) = chord_dir.try_normalize(1e-12 * b) else {
                return Err(StraightReason::BadBeam);
            };
            let m = e1.cross(e2);
            let n = m.cross(&e);
            let (n_p, n_a) = (frame.transpose() * n, frame_a.transpose() * n);
            let (c_p, c_a) = (
                (n_p.transpose() * sym * n_p)[0],
                (n_a.transpose() * sym * n_a)[0],
            );
            if !(c_p > 0.0 && c_a > 0.0 && c_p.is_finite() && c_a.is_finite()) {
                return Err(StraightReason::BadBeam);
            }
            (n * n.transpose() / c_p, n * n.transpose() * c_a)
        } else {
            let Some(k2) = sym
                .try_inverse()
                .filter(|k| k[(0, 0)] > 0.0 && k.determinant() >= 0.0)
            else {
                return Err(StraightReason::BadBeam);
            };
            (
                frame * k2 * frame.transpose(),
                frame_a * sym * frame_a.transpose(),
            )
        };
        Ok(BeamReport {
            kind: BeamKind::Circular,
            straight_reason: StraightReason::Regular,
            chord,
            radius: b,
            span,
            centre: *c,
            stiffness,
            release_compliance: release,
        })
    }
}

/// The point halfway (by arc length) along the shorter path of the section loop through
/// P from P to the loop point nearest `anchor` (in `section`), or `None` if there is none.
fn loop_midpoint(section: &Section<'_>, p: &Point3, anchor: &Point3) -> Option<Point3> {
    let mut best: Option<(&[Point3], usize)> = None;
    let mut dp = Real::INFINITY;
    for l in section.loops() {
        let pts = section.points(l);
        for (i, q) in pts.iter().enumerate() {
            let x = (q - p).norm_squared();
            if x < dp {
                dp = x;
                best = Some((pts, i));
            }
        }
    }
    let (pts, ip) = best?;
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let ia = (0..n).min_by(|&i, &j| {
        (pts[i] - anchor)
            .norm_squared()
            .total_cmp(&(pts[j] - anchor).norm_squared())
    })?;
    if ia == ip {
        return None;
    }
    // Forward path length ip -> ia and the loop perimeter.
    let seg = |i: usize| (pts[(i + 1) % n] - pts[i]).norm();
    let (mut forward, mut total) = (0.0, 0.0);
    for i in 0..n {
        let s = seg(i);
        total += s;
        if (i + n - ip) % n < (ia + n - ip) % n {
            forward += s;
        }
    }
    let backward = total - forward;
    let (step_forward, half) = if forward <= backward {
        (true, 0.5 * forward)
    } else {
        (false, 0.5 * backward)
    };
    let mut walked = 0.0;
    let mut i = ip;
    for _ in 0..n {
        let j = if step_forward {
            (i + 1) % n
        } else {
            (i + n - 1) % n
        };
        let s = (pts[j] - pts[i]).norm();
        if walked + s >= half {
            let t = if s > 0.0 { (half - walked) / s } else { 0.0 };
            return Some(pts[i] + (pts[j] - pts[i]) * t);
        }
        walked += s;
        i = j;
    }
    None
}

/// The bridge to `beam::{straight, curved}`: the only place the beam kernel is called.
mod beam_models {
    use crate::beam::{
        CurvedBeam, CurvedBeamParameters, CurvedModel, Material, Section, StraightBeam,
        StraightBeamParameters,
    };
    use crate::math::{Mat2, Mat3, Real, UnitVec3};

    /// World-frame stiffness at P \[N/m\] of a straight bending-only cantilever clamped at the
    /// anchor, rectangular section `width x depth` (`I = depth width^3 / 12`), along `axis`;
    /// `None` if the beam kernel rejects the geometry.
    pub(super) fn straight_stiffness(
        material: &Material,
        width: Real,
        depth: Real,
        length: Real,
        axis: &UnitVec3,
    ) -> Option<Mat3> {
        let area = width * depth;
        let params = StraightBeamParameters {
            length,
            section: Section::General {
                area,
                second_moment: depth * width * width * width / 12.0,
                shear_area: 2.0 / 3.0 * area,
            },
            material: *material,
            shear: false,
            axial: false,
        };
        StraightBeam::new(&params)
            .ok()
            .map(|b| b.end_stiffness(axis))
    }

    /// Physical P-end compliance \[m/N\] in (e1 = e_r, e2 = e_theta towards the clamp), i.e. the
    /// displacement per force along +e1, +e2 (the beam kernel's work-conjugate compliance,
    /// whose basis (-e_r, -e_theta) gives the same matrix), of a circular cantilever of outer
    /// radius `b`, width `width`, out-of-plane depth `depth` and span `span`, the tangential
    /// load on the outer fibre; `None` if the kernel rejects the geometry.
    pub(super) fn curved_compliance(
        material: &Material,
        model: CurvedModel,
        b: Real,
        width: Real,
        depth: Real,
        span: Real,
    ) -> Option<Mat2> {
        let mut params = CurvedBeamParameters::new(b - 0.5 * width, width, span, depth, *material);
        params.model = model;
        CurvedBeam::new(&params)
            .ok()
            .map(|beam| beam.conjugate_compliance())
            .filter(|c| c.iter().all(|x| x.is_finite()))
    }
}
