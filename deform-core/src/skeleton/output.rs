//! What a build produces: the per-anchor [`BeamReport`]s and the per-anchor gains of one
//! [`Skeleton`], read every tick (`F^j = |F| g_j`, `dU_j = d h_j` or `|F| h_j`, module docs
//! "Linearity").

use super::AnchorRule;
use super::distribute::SplitReport;
use crate::math::{Mat3, Point3, Real, Vec3};

/// What one anchor's beam is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BeamKind {
    /// No beam: the anchor is not admissible (closer than `L_min`), or its beam would be
    /// straight and straight beams are off.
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
    pub(super) point: Point3,
    pub(super) direction: Vec3,
    pub(super) beams: Vec<BeamReport>,
    pub(super) force_gain: Vec<Vec3>,
    pub(super) displacement_gain: Vec<Vec3>,
    pub(super) report: SplitReport,
    pub(super) rule: AnchorRule,
    pub(super) valid: bool,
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
