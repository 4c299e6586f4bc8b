//! Force distribution over the beams of one skeleton (docs/model.md §3.6) and the anchor
//! displacement rules (§3.7).
//!
//! # Model
//!
//! Every beam `j` of a skeleton shares its loaded end P. Beam `j` contributes a symmetric,
//! positive semi-definite world-frame stiffness `K_j` (3x3, \[N/m\]) at P for a point force
//! without moment. Two splits of the force `F` \[N\] that the tool applies at P:
//!
//! ```text
//! compatible split (default) [our choice, consistent with the paper's ratio statement]:
//!   K_tot = sum_j K_j
//!   u_s   = K_tot^+ F                  (pseudo-inverse: eigenvalues below tol x lambda_max are 0)
//!   F^j   = K_j u_s                    every beam sees the same end displacement u_s
//!   r     = F - sum_j F^j              (nonzero only when F leaves range(K_tot), e.g. all
//!                                       straight beams on one line and F along it, or round-off)
//!   F^j  += (tr K_j / sum_i tr K_i) r  [our choice] so that sum_j F^j = F exactly
//!
//! paper-literal ratio [paper §III.D]:
//!   F~^j = K_j delta_P,  delta_P = -d n_c       (the known contact displacement)
//!   s    = F . sum F~ / |sum F~|^2,   F^j = s F~^j,   residual = |F - s sum F~|   (not corrected)
//! ```
//!
//! The residual `r` before the correction is reported (`SplitReport::residual`), so a caller can
//! see how much of `F` the beams could not carry by stiffness.
//!
//! Anchor displacement ΔU_j of anchor j \[m\] (§3.7, the least-sourced step):
//!
//! ```text
//! (A) depth share [our choice, default]:  dU_j = gamma d F^j/|F|,  clamped to |dU_j| <= d
//! (C) released end [our choice, the closest reading of the paper's "computed again as in
//!     III.B"]:                             dU_j = C_j^A F^j
//!     C_j^A = compliance of the beam clamped at P and loaded at its (released) anchor end.
//! ```
//!
//! Rule (A) is bounded by the depth and does not depend on the beam section; rule (C) is
//! physically dimensioned but scales with `1/(E I)` of the beams (their width is a modelling
//! knob, `w << wall thickness`, so its motion can be far larger or smaller than the depth).
//!
//! # Units
//!
//! Stiffness \[N/m\], force \[N\], displacement \[m\].
//!
//! # Reference
//!
//! docs/model.md §3.6 and §3.7; Ben-Israel & Greville, *Generalized Inverses* (pseudo-inverse).

use crate::math::{Mat3, Real, Vec3};

/// Relative eigenvalue threshold of the pseudo-inverse: eigenvalues below
/// `PINV_RELATIVE_TOLERANCE x lambda_max` count as zero (a null direction of `K_tot`).
pub const PINV_RELATIVE_TOLERANCE: Real = 1.0e-10;

/// What a split reports besides the beam forces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SplitReport {
    /// `|F - sum_j F^j|` \[N\] before any correction: the part of `F` the beam stiffnesses could
    /// not carry (compatible split: outside `range(K_tot)`; ratio split: the least-squares
    /// residual, which stays in the result).
    pub residual: Real,
    /// The shared end displacement `u_s = K_tot^+ F` \[m\] of the compatible split (zero for the
    /// ratio split).
    pub end_displacement: Vec3,
    /// Rank of `K_tot` (0..=3) as seen by the pseudo-inverse.
    pub rank: u8,
}

/// Moore-Penrose pseudo-inverse of a symmetric 3x3 matrix and its numerical rank.
///
/// Eigenvalues `lambda` with `|lambda| <= PINV_RELATIVE_TOLERANCE x max|lambda|` are treated as
/// zero. A zero or non-finite matrix gives the zero matrix and rank 0.
///
/// # Example
///
/// ```
/// use deform_core::math::Mat3;
/// use deform_core::skeleton::distribute::symmetric_pseudo_inverse;
/// let k = Mat3::from_diagonal(&nalgebra::Vector3::new(2.0, 4.0, 0.0));
/// let (pinv, rank) = symmetric_pseudo_inverse(&k);
/// assert_eq!(rank, 2);
/// assert!((pinv - Mat3::from_diagonal(&nalgebra::Vector3::new(0.5, 0.25, 0.0))).norm() < 1e-15);
/// ```
#[must_use]
pub fn symmetric_pseudo_inverse(k: &Mat3) -> (Mat3, u8) {
    if !k.iter().all(|x| x.is_finite()) {
        return (Mat3::zeros(), 0);
    }
    let sym = (k + k.transpose()) * 0.5;
    let scale = sym.amax();
    if scale == 0.0 {
        return (Mat3::zeros(), 0);
    }
    // Work on the scaled matrix so that the eigen solver sees O(1) entries.
    let eig = (sym / scale).symmetric_eigen();
    let lmax = eig.eigenvalues.amax();
    let mut out = Mat3::zeros();
    let mut rank = 0u8;
    for i in 0..3 {
        let l = eig.eigenvalues[i];
        if l.abs() > PINV_RELATIVE_TOLERANCE * lmax {
            let v = eig.eigenvectors.column(i);
            out += v * v.transpose() / l;
            rank += 1;
        }
    }
    (out / scale, rank)
}

/// Compatible split of `force` over beams with stiffnesses `stiffness` into `out`.
///
/// Writes `out[j] = F^j` for `j < stiffness.len()` (extra entries of `out` are untouched) and
/// returns the [`SplitReport`]. After the documented correction `sum_j out[j] == force` up to the
/// rounding of the final sum. Beams with zero stiffness get zero force. With no beams (or all
/// stiffnesses zero) every `out[j]` is zero and the residual is `|force|`.
///
/// Allocation-free.
///
/// # Example
///
/// ```
/// use deform_core::math::{Mat3, Vec3};
/// use deform_core::skeleton::distribute::compatible_split;
/// // Two isotropic springs, the second twice as stiff, share 3 N as 1 N and 2 N.
/// let k = [Mat3::identity(), Mat3::identity() * 2.0];
/// let mut out = [Vec3::zeros(); 2];
/// let report = compatible_split(&k, &Vec3::new(0.0, 0.0, 3.0), &mut out);
/// assert!((out[0].z - 1.0).abs() < 1e-15 && (out[1].z - 2.0).abs() < 1e-15);
/// assert!(report.residual < 1e-15);
/// ```
pub fn compatible_split(stiffness: &[Mat3], force: &Vec3, out: &mut [Vec3]) -> SplitReport {
    let n = stiffness.len().min(out.len());
    let mut k_tot = Mat3::zeros();
    let mut trace_sum = 0.0;
    for k in &stiffness[..n] {
        k_tot += k;
        trace_sum += k.trace().max(0.0);
    }
    let (pinv, rank) = symmetric_pseudo_inverse(&k_tot);
    let u_s = pinv * force;
    let mut sum = Vec3::zeros();
    for (k, f) in stiffness[..n].iter().zip(out[..n].iter_mut()) {
        *f = k * u_s;
        sum += *f;
    }
    let residual_vec = force - sum;
    let residual = residual_vec.norm();
    if trace_sum > 0.0 && trace_sum.is_finite() {
        for (k, f) in stiffness[..n].iter().zip(out[..n].iter_mut()) {
            *f += residual_vec * (k.trace().max(0.0) / trace_sum);
        }
    }
    SplitReport {
        residual,
        end_displacement: u_s,
        rank,
    }
}

/// Paper-literal ratio split: trial forces `F~^j = K_j delta`, rescaled by the least-squares
/// factor so that their sum is as close to `force` as their fixed ratios allow.
///
/// `delta` is the known contact displacement `-d n_c` \[m\] (any nonzero multiple gives the same
/// result). The residual `|F - s sum F~|` stays in the result and is reported.
///
/// Allocation-free.
///
/// # Example
///
/// ```
/// use deform_core::math::{Mat3, Vec3};
/// use deform_core::skeleton::distribute::ratio_split;
/// let k = [Mat3::identity(), Mat3::identity() * 3.0];
/// let mut out = [Vec3::zeros(); 2];
/// let r = ratio_split(&k, &Vec3::new(0.0, 0.0, -4.0), &Vec3::new(0.0, 0.0, -1.0), &mut out);
/// assert!((out[0].z + 1.0).abs() < 1e-15 && (out[1].z + 3.0).abs() < 1e-15);
/// assert!(r.residual < 1e-15);
/// ```
pub fn ratio_split(
    stiffness: &[Mat3],
    force: &Vec3,
    delta: &Vec3,
    out: &mut [Vec3],
) -> SplitReport {
    let n = stiffness.len().min(out.len());
    let mut sum = Vec3::zeros();
    for (k, f) in stiffness[..n].iter().zip(out[..n].iter_mut()) {
        *f = k * delta;
        sum += *f;
    }
    let denom = sum.norm_squared();
    let s = if denom > 0.0 && denom.is_finite() {
        force.dot(&sum) / denom
    } else {
        0.0
    };
    for f in &mut out[..n] {
        *f *= s;
    }
    SplitReport {
        residual: (force - sum * s).norm(),
        end_displacement: Vec3::zeros(),
        rank: symmetric_pseudo_inverse(&stiffness[..n].iter().sum::<Mat3>()).1,
    }
}

/// Rule (A), depth share: the displacement of an anchor per unit depth, `gamma F^j/|F|`,
/// clamped to norm <= 1 (so that `|dU_j| <= d`).
///
/// `force_share` is `F^j/|F|` (dimensionless). Returns the gain \[m/m\]; multiply by the depth.
///
/// # Example
///
/// ```
/// use deform_core::math::Vec3;
/// use deform_core::skeleton::distribute::depth_share_gain;
/// assert_eq!(depth_share_gain(&Vec3::new(0.0, 0.0, -0.5), 1.0), Vec3::new(0.0, 0.0, -0.5));
/// // Clamped: a share above 1 (possible when beams pull against each other) moves at most d.
/// assert!((depth_share_gain(&Vec3::new(0.0, 3.0, 4.0), 1.0).norm() - 1.0).abs() < 1e-15);
/// ```
#[must_use]
pub fn depth_share_gain(force_share: &Vec3, gamma: Real) -> Vec3 {
    let g = force_share * gamma;
    let n = g.norm();
    if n > 1.0 { g / n } else { g }
}
