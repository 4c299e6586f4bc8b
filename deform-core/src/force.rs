//! Contact force law: the Duffing-type hardening cubic, calibrated to Hertz (docs/model.md §3.3).
//!
//! # Model
//!
//! The rigid tool presses into the elastic object by the depth `d` (>= 0, \[m\]) of a contact
//! region. The magnitude of the force between them is a static hardening cubic, the restoring
//! term of the Duffing equation \[L&X via paper\]:
//!
//! ```text
//! |F|(d) = k1 d + k3 d^3          (d > 0),     |F|(d) = 0   (d <= 0)
//! F_object = -|F| n_c              pushes into the object (n_c = outward surface normal)
//! F_tool   = +|F| n_c              what the user feels (Newton's third law)
//! ```
//!
//! The coefficients are fitted \[our choice, docs/model.md §3.3\] to the Hertz law of a rigid
//! indenter on an elastic half-space, `F_H(d) = c d^(3/2)`:
//!
//! ```text
//! E*    = E / (1 - mu^2)                         [Pa]   (rigid indenter: no second modulus)
//! R_eff = 1 / (kappa_e + kappa_r)                [m]    (mean curvatures, convex > 0)
//! c     = (4/3) E* sqrt(R_eff)                   [N/m^(3/2)]
//! least squares of k1 d + k3 d^3 against c d^(3/2) over d in [0, D]:
//!   k1 = (45/77) c sqrt(D)                       [N/m]
//!   k3 = (5/11)  c D^(-3/2)                      [N/m^3]
//! linear alternative (least squares of k1 d alone):
//!   k1 = (6/7) c sqrt(D)
//! flat punch fallback (kappa_e + kappa_r <= 0, or R_eff huge):
//!   k1 = 2 E* a_c, k3 = 0                        (a_c = equivalent contact radius [m])
//! ```
//!
//! The 45/77 and 5/11 follow from the normal equations
//! `k1/3 + k3/5 = 2c/7`, `k1/5 + k3/7 = 2c/11` (with `D = 1`; the powers of `D` scale out); the
//! tests check them against a numerical least-squares fit. The cubic matches Hertz within 3.9 %
//! of `F_H(D)` on `[0, D]`.
//!
//! The coefficients are computed once, when a contact region forms, and frozen for the life of
//! the region, so the force is a smooth function of depth \[our choice\].
//!
//! # Units and signs
//!
//! SI: depth \[m\], force \[N\], moduli \[Pa\], curvature \[1/m\]. Curvatures are positive for a
//! convex surface (sphere: `1/r`), negative for a concave one (the wall of a hole).
//!
//! # Reference
//!
//! K. L. Johnson, *Contact Mechanics* (1985), §4.2 (Hertz) and §3.8 (flat punch, `P = 2 a E* d`);
//! docs/model.md §3.3 for the calibration.

use crate::math::Real;

/// The shape of the force-depth law, chosen in the model parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForceLawKind {
    /// `|F| = k1 d`: a linear spring fitted to Hertz over the working depth (simpler, softer at
    /// depth).
    Linear,
    /// `|F| = k1 d + k3 d^3`: the Duffing-type hardening cubic \[L&X via paper\]. The default,
    /// because it is the law the paper names.
    #[default]
    Duffing,
}

/// A force-depth law with frozen coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceLaw {
    /// `|F| = k1 d`.
    Linear {
        /// Linear stiffness \[N/m\].
        k1: Real,
    },
    /// `|F| = k1 d + k3 d^3`.
    Duffing {
        /// Linear stiffness \[N/m\].
        k1: Real,
        /// Cubic hardening coefficient \[N/m^3\].
        k3: Real,
    },
}

/// Why a force law could not be calibrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ForceCalibrateError {
    /// The effective modulus `E*` is not finite and positive. Fix: pass a positive Young's
    /// modulus and a Poisson's ratio in (-1, 0.5].
    #[error("effective modulus E* must be finite and > 0")]
    BadModulus,
    /// The working-depth range `D` is not finite and positive. Fix: pass `D > 0` \[m\] (the
    /// default is 0.3 x wall thickness, or 0.1 x object size for solids).
    #[error("working depth range D must be finite and > 0")]
    BadDepthRange,
    /// A curvature is not finite. Fix: pass finite curvatures \[1/m\].
    #[error("curvature must be finite")]
    BadCurvature,
    /// The flat-punch fallback was needed but the contact radius is not finite and positive.
    /// Fix: pass the equivalent contact radius `a_c > 0` \[m\].
    #[error("contact radius must be finite and > 0 for the flat-punch fallback")]
    BadContactRadius,
}

/// Inputs of the Hertz calibration of one contact region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzCalibration {
    /// Effective modulus `E* = E/(1 - mu^2)` \[Pa\].
    pub effective_modulus: Real,
    /// Mean curvature of the elastic surface at the contact point \[1/m\], convex > 0.
    pub object_curvature: Real,
    /// Mean curvature of the rigid probe at the contact \[1/m\] (sphere `1/r`, plane 0).
    pub probe_curvature: Real,
    /// Working-depth range `D` of the least-squares fit \[m\].
    pub depth_range: Real,
    /// Equivalent contact radius `a_c` \[m\], used by the flat-punch fallback.
    pub contact_radius: Real,
    /// `R_eff` above which the contact counts as flat \[m\] (the fallback threshold); a value
    /// much larger than the object, e.g. 1000 x its bounding-box diagonal.
    pub flat_radius: Real,
}

/// Effective modulus of an elastic body against a rigid one, `E* = E/(1 - mu^2)` \[Pa\].
///
/// # Example
///
/// ```
/// let e_star = deform_core::force::effective_modulus(3.0e6, 0.47);
/// assert!((e_star - 3.0e6 / (1.0 - 0.47 * 0.47)).abs() < 1e-6);
/// ```
#[must_use]
pub fn effective_modulus(youngs_modulus: Real, poisson_ratio: Real) -> Real {
    youngs_modulus / (1.0 - poisson_ratio * poisson_ratio)
}

impl ForceLaw {
    /// Calibrates a law of the given kind to Hertz (see the module docs for the equations).
    ///
    /// Falls back to the flat-punch law `k1 = 2 E* a_c` (both kinds) when the summed curvature is
    /// not positive or `R_eff` exceeds `flat_radius`.
    ///
    /// # Errors
    ///
    /// [`ForceCalibrateError`] when an input is not finite or not positive.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::force::{ForceLaw, ForceLawKind, HertzCalibration};
    /// let cal = HertzCalibration {
    ///     effective_modulus: 1.0e6, object_curvature: 0.0, probe_curvature: 1.0,
    ///     depth_range: 1.0, contact_radius: 0.01, flat_radius: 1.0e3,
    /// };
    /// // R_eff = 1, c = 4/3 MPa, D = 1: k1 = (45/77)(4/3) MPa, k3 = (5/11)(4/3) MPa.
    /// let ForceLaw::Duffing { k1, k3 } = ForceLaw::calibrate(ForceLawKind::Duffing, &cal)? else {
    ///     unreachable!()
    /// };
    /// assert!((k1 - 45.0 / 77.0 * 4.0e6 / 3.0).abs() < 1e-6);
    /// assert!((k3 - 5.0 / 11.0 * 4.0e6 / 3.0).abs() < 1e-6);
    /// // Degenerate: flat on flat gives the flat punch 2 E* a_c.
    /// let flat = HertzCalibration { probe_curvature: 0.0, ..cal };
    /// assert_eq!(
    ///     ForceLaw::calibrate(ForceLawKind::Duffing, &flat)?,
    ///     ForceLaw::Duffing { k1: 2.0e4, k3: 0.0 }
    /// );
    /// # Ok::<(), deform_core::force::ForceCalibrateError>(())
    /// ```
    pub fn calibrate(
        kind: ForceLawKind,
        cal: &HertzCalibration,
    ) -> Result<Self, ForceCalibrateError> {
        let e_star = cal.effective_modulus;
        if !(e_star.is_finite() && e_star > 0.0) {
            return Err(ForceCalibrateError::BadModulus);
        }
        let depth = cal.depth_range;
        if !(depth.is_finite() && depth > 0.0) {
            return Err(ForceCalibrateError::BadDepthRange);
        }
        let kappa = cal.object_curvature + cal.probe_curvature;
        if !kappa.is_finite() || !cal.flat_radius.is_finite() {
            return Err(ForceCalibrateError::BadCurvature);
        }
        let flat = kappa <= 0.0 || 1.0 / kappa > cal.flat_radius;
        if flat {
            let a = cal.contact_radius;
            if !(a.is_finite() && a > 0.0) {
                return Err(ForceCalibrateError::BadContactRadius);
            }
            let k1 = 2.0 * e_star * a;
            return Ok(match kind {
                ForceLawKind::Linear => Self::Linear { k1 },
                ForceLawKind::Duffing => Self::Duffing { k1, k3: 0.0 },
            });
        }
        let c = 4.0 / 3.0 * e_star * (1.0 / kappa).sqrt();
        Ok(match kind {
            ForceLawKind::Linear => Self::Linear {
                k1: 6.0 / 7.0 * c * depth.sqrt(),
            },
            ForceLawKind::Duffing => Self::Duffing {
                k1: 45.0 / 77.0 * c * depth.sqrt(),
                k3: 5.0 / 11.0 * c / (depth * depth.sqrt()),
            },
        })
    }

    /// Force magnitude `|F|(d)` \[N\] at depth `d` \[m\]; 0 for `d <= 0` or a non-finite `d`.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::force::ForceLaw;
    /// let law = ForceLaw::Duffing { k1: 100.0, k3: 1.0e6 };
    /// assert_eq!(law.magnitude(0.01), 100.0 * 0.01 + 1.0e6 * 1e-6);
    /// assert_eq!(law.magnitude(-0.01), 0.0);
    /// ```
    #[must_use]
    pub fn magnitude(&self, depth: Real) -> Real {
        if depth.is_nan() || depth <= 0.0 || !depth.is_finite() {
            return 0.0;
        }
        match *self {
            Self::Linear { k1 } => k1 * depth,
            Self::Duffing { k1, k3 } => k1 * depth + k3 * depth * depth * depth,
        }
    }

    /// Tangent stiffness `d|F|/dd` \[N/m\] at depth `d` \[m\]; `k1` at and below 0.
    #[must_use]
    pub fn stiffness(&self, depth: Real) -> Real {
        let d = if depth > 0.0 && depth.is_finite() {
            depth
        } else {
            0.0
        };
        match *self {
            Self::Linear { k1 } => k1,
            Self::Duffing { k1, k3 } => k1 + 3.0 * k3 * d * d,
        }
    }
}
