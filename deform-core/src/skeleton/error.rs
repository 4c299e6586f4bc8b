//! Errors of skeleton building: the setup error of [`SkeletonBuilder::new`](super::SkeletonBuilder::new)
//! and the per-contact error of [`SkeletonBuilder::build`](super::SkeletonBuilder::build).

use crate::math::Real;

/// Why skeleton building could not start (checked once, in [`SkeletonBuilder::new`](super::SkeletonBuilder::new)).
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

/// Why one skeleton could not be formed (returned by [`SkeletonBuilder::build`](super::SkeletonBuilder::build)).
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
    /// Every admissible anchor would need a beam kind that is switched off (straight beams off
    /// and no circular beam found). Fix: turn `straight_beams` on, or move the anchors.
    #[error("no beam: every admissible anchor needs a straight beam and straight beams are off")]
    NoBeam,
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
