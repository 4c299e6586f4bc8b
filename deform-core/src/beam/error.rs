//! The one error type of beam construction ([`BeamBuildError`]).
//!
//! Every beam and material constructor validates its inputs and returns this error; the
//! evaluation methods of a built beam are infallible. The `param` field of each variant is the
//! command-line flag name of the offending input (`inner-radius`, `outer-radius`, `mid-radius`,
//! `width`, `span-rad`, `youngs`, `poisson`, `thickness`, `length`, `section-radius`, `area`,
//! `second-moment`, `shear-area`), so a CLI can print it as is.

use crate::math::Real;

/// Why a beam (or its material) could not be built.
///
/// # Example
///
/// ```
/// use deform_core::beam::{BeamBuildError, Material, Plane};
///
/// let err = Material::new(3e6, 0.7, Plane::Stress).unwrap_err();
/// assert_eq!(
///     err,
///     BeamBuildError::OutOfRange { param: "poisson", value: 0.7, valid: "in (-1, 0.5)" }
/// );
/// assert_eq!(err.to_string(), "poisson = 0.7 is out of range: must be in (-1, 0.5)");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BeamBuildError {
    /// An input is NaN or infinite.
    ///
    /// Occurs when any parameter (a length, an angle, a modulus, Poisson's ratio) is not a
    /// finite number. Fix: pass a finite value in SI units; check the upstream computation that
    /// produced it.
    #[error("{param} = {value} is not finite: pass a finite number")]
    NonFinite {
        /// The offending parameter, by its CLI flag name.
        param: &'static str,
        /// The value received.
        value: Real,
    },
    /// An input is finite but outside the domain of the model.
    ///
    /// Occurs for a non-positive length, modulus or thickness, an inner radius not below the
    /// outer one, a width not below twice the mid radius, a span outside (0, 2π), or Poisson's
    /// ratio outside (−1, 0.5). Fix: bring the value into the range that `valid` states.
    #[error("{param} = {value} is out of range: must be {valid}")]
    OutOfRange {
        /// The offending parameter, by its CLI flag name.
        param: &'static str,
        /// The value received.
        value: Real,
        /// The valid range, in words, with its unit.
        valid: &'static str,
    },
    /// Every input is valid on its own, but the result overflows `f64`.
    ///
    /// Occurs only for extreme unit choices (e.g. a modulus of 1e-300 Pa with a thickness of
    /// 1e-300 m), where the compliance is not representable. Fix: rescale the units.
    #[error("the {quantity} of this beam is not representable in f64: rescale the units")]
    NotRepresentable {
        /// Which derived quantity overflowed (e.g. `"end compliance"`).
        quantity: &'static str,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(
    param: &'static str,
    value: Real,
    valid: &'static str,
) -> Result<Real, BeamBuildError> {
    let _ = finite(param, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(BeamBuildError::OutOfRange {
            param,
            value,
            valid,
        })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(param: &'static str, value: Real) -> Result<Real, BeamBuildError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(BeamBuildError::NonFinite { param, value })
    }
}
