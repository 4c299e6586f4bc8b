//! The beam skeleton of one contact region: beams from the contact point P to the admissible
//! anchors, the force split over them and the anchor motion, stored as per-anchor gains
//! (docs/model.md §3.4 item 7, §3.5-3.7).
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
//!             own plane for a ring pressed towards its far side; a plane through the hole
//!             axis would cut a ring's tube twice; if none fits, a straight beam)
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
//!   circle   docs/model.md §3.5 item 8 extended to every beam]:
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
//!            out-of-plane depth h_z = w  [our choice, docs/model.md §3.5 item 6]
//!   C_P      sym. physical 2x2 end compliance [m/N] in (e1, e2), from beam::curved (the
//!            beam engineer's thin or exact model)
//!   K        chord release (default) [our choice]: n = m x e, the in-plane unit normal of
//!            the chord; the beam carries only the in-plane force along n:
//!              K = n n^T / (n_P^T C_P n_P),   n_P = [e1 e2]^T n
//!            full stiffness (chord_release off): K = [e1 e2] C_P^-1 [e1 e2]^T
//!            tangential load off: only the radial component, K = e1 e1^T / C_P,11
//! ```
//!
//! **Why the chord release** \[our choice\]: a bending-only straight beam carries no force
//! along its axis; the full 2x2 stiffness of a circular beam is stiffest nearly along its chord
//! (a quarter arc clamped at A: the thin-beam compliance
//! `(R^3/EI) [[pi/4, 1/2], [1/2, 3pi/4 - 2]]` has eigenvalues 1.115 and 0.027, the stiff one
//! within 12 degrees of the chord), and in the flat limit `b -> inf` it becomes rigid along the
//! chord while the straight beam it switches to at `b = flat_ratio L` is free along it. In the
//! compatible split, where all beams share P's motion, that chord stiffness lets a far circular
//! beam carry an arch thrust larger than the load of a near straight one, against the paper's
//! Fig. 8 (nearer anchors carry more). Releasing the chord treats both beam kinds alike: no
//! force along P-A, and in the flat limit `n^T C_P n -> L^3/(3EI)`, the straight beam's
//! in-plane bending compliance. Giving the straight beams their axial stiffness `EA/L` instead
//! (the other consistent choice) lets the two-bar thrust of the near straight beams dominate.
//! The measurements behind this choice are in docs/performance-notes.md §1.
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
//! The measured anchor-force shares, beam kinds and build costs on the paper's objects are in
//! docs/performance-notes.md §1-2.
//!
//! # Units
//!
//! SI: \[m\], \[N\], \[Pa\], stiffness \[N/m\], compliance \[m/N\].
//!
//! # Reference
//!
//! T. Cui, J. Xiao, A. Song, "Modeling Global Deformation using Circular Beams for Haptic
//! Interaction", §III.C-D (circular beams, the force split); Q. Luo, J. Xiao, IEEE Trans.
//! Robotics 23(3):416-430, 2007 (the straight-beam skeleton, as the paper reports it);
//! docs/model.md §3.4-3.7 (the construction and which step is whose), §4-5 (the beam
//! mathematics).
//!
//! # Layout
//!
//! `params` ([`SkeletonParameters`]) and `error`, `builder` (the per-contact sequence), `plane`
//! (beam plane and the rotated-plane search), `section` (section curvature, the paper's `b`,
//! the path midpoint), `arc` (arc geometry: the paper's circle, the mid-wall circle, the
//! through-material test), `stiffness` (beam stiffness and released-end compliance, the bridge
//! to `beam`), [`distribute`] (the split and the anchor rules), `output` ([`Skeleton`]).

mod arc;
mod builder;
pub mod distribute;
mod error;
mod output;
mod params;
mod plane;
mod section;
mod stiffness;

pub use builder::{SkeletonBuilder, SkeletonInput};
pub use error::{SkeletonBuildError, SkeletonFormError};
pub use output::{BeamKind, BeamReport, Skeleton, StraightReason};
pub use params::{AnchorRule, Distribution, SkeletonParameters};
