//! The knobs of skeleton building: the force split, the anchor rule and [`SkeletonParameters`]
//! (their defaults and the reason for each are in the fields' docs and docs/model.md §3.4-3.7).

use crate::beam::CurvedModel;
use crate::math::Real;

/// How the contact force is split over the beams (docs/model.md §3.6).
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

/// How the anchors move (docs/model.md §3.7).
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
    /// Rule (A) with `gamma = 1`: the whole depth is shared out by load (docs/model.md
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
    /// Build straight beams where the segment P-A lies inside the object (and as the fallback
    /// of a circular beam that finds no arc). Default true (off: those anchors get no beam and
    /// carry no force; the scene's `straight_beams` effect).
    pub straight_beams: bool,
    /// Build circular beams where the segment P-A leaves the object. Default true (off: every
    /// beam is straight, the Luo & Xiao base model).
    pub circular_beams: bool,
    /// Let circular beams carry the tangential load component `F2`. Default true (off: radial
    /// only, a knob of the accuracy study).
    pub tangential_load: bool,
    /// A circle with `b > flat_ratio L` becomes a straight beam. Default 20 (docs/model.md §3.5).
    pub flat_ratio: Real,
    /// `L_min = max(3 a_c, min_length_fraction x bbox diagonal)`. Default 0.1 (docs/model.md §3.4).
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
    /// circle) \[our choice\]. Default false (the plane through F only). It makes many more of the
    /// beams that leave the material circular, at 3-4x the build cost (one section per rotated
    /// plane; measurements in docs/performance-notes.md).
    pub arc_plane_search: bool,
    /// When the circle of the paper's radius `b` has no arc through material in a plane, try
    /// the circle through P, A and the mid-wall point M of the section path between them
    /// (docs/model.md §3.5 item 8, extended to every beam) \[our choice\]. Default true.
    pub mid_wall_arc: bool,
    /// Circular beams carry no force along their chord P-A, as the bending-only straight
    /// beams carry none along their axis (module docs, "Why the chord release") \[our choice\].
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
            straight_beams: true,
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
