//! Linear elastic, isotropic material ([`Material`]) and the 2D reduction ([`Plane`]).
//!
//! Model: Hooke's law with Young's modulus E \[Pa\] and Poisson's ratio μ \[-\].
//!
//! ```text
//! plane stress (thin plate, σ_z = 0):   E' = E,           μ' = μ
//! plane strain (long prism, ε_z = 0):   E' = E / (1 − μ²), μ' = μ / (1 − μ)
//! shear modulus                          G = E / (2 (1 + μ))   ( = E' / (2 (1 + μ')) )
//! in-plane strains                       ε_r = (σ_r − μ' σ_θ)/E',  ε_θ = (σ_θ − μ' σ_r)/E',
//!                                        γ_rθ = 2 (1 + μ') τ_rθ / E'
//! ```
//!
//! The 2D substitution is the classical one (Timoshenko & Goodier, §16; docs/model.md
//! §4.1) \[classical\]. Valid domain: E > 0, −1 < μ < 0.5 (the open interval; 0.5 itself is an
//! incompressible limit that the plane-strain substitution would turn into μ' = 1) \[our choice\].
//! The 3D straight beam uses E and G only; [`Plane`] matters for the 2D curved beam.

use super::error::{BeamBuildError, finite, positive};
use crate::math::Real;

/// The 2D reduction of the curved (plane-elasticity) beam.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plane {
    /// Plane stress, σ_z = 0: a thin slab. The default, because the paper's eqs. (2)-(5) are
    /// plane stress and a beam cut out of a shell is thin out of plane.
    #[default]
    Stress,
    /// Plane strain, ε_z = 0: a long prism. Uses E' = E/(1−μ²), μ' = μ/(1−μ).
    Strain,
}

/// A validated isotropic linear-elastic material.
///
/// # Example
///
/// ```
/// use deform_core::beam::{Material, Plane};
///
/// let m = Material::new(3e6, 0.47, Plane::Strain)?;
/// let (e_eff, mu_eff) = m.effective();
/// assert!((e_eff - 3e6 / (1.0 - 0.47 * 0.47)).abs() < 1e-6);
/// assert!((mu_eff - 0.47 / 0.53).abs() < 1e-15);
/// // Degenerate case: a zero modulus is refused.
/// assert!(Material::new(0.0, 0.3, Plane::Stress).is_err());
/// # Ok::<(), deform_core::beam::BeamBuildError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    youngs: Real,
    poisson: Real,
    plane: Plane,
}

impl Material {
    /// A material with Young's modulus `youngs` \[Pa\], Poisson's ratio `poisson` \[-\] and the 2D
    /// reduction `plane` (used by the curved beam only).
    ///
    /// # Errors
    ///
    /// [`BeamBuildError::NonFinite`] or [`BeamBuildError::OutOfRange`] naming `youngs`
    /// (must be > 0) or `poisson` (must be in (−1, 0.5)).
    pub fn new(youngs: Real, poisson: Real, plane: Plane) -> Result<Self, BeamBuildError> {
        let youngs = positive("youngs", youngs, "> 0 Pa")?;
        let poisson = finite("poisson", poisson)?;
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(BeamBuildError::OutOfRange {
                param: "poisson",
                value: poisson,
                valid: "in (-1, 0.5)",
            });
        }
        Ok(Self {
            youngs,
            poisson,
            plane,
        })
    }

    /// Young's modulus E \[Pa\].
    pub fn youngs(&self) -> Real {
        self.youngs
    }

    /// Poisson's ratio μ \[-\].
    pub fn poisson(&self) -> Real {
        self.poisson
    }

    /// The 2D reduction.
    pub fn plane(&self) -> Plane {
        self.plane
    }

    /// The effective in-plane constants (E' \[Pa\], μ' \[-\]) of the 2D reduction.
    pub fn effective(&self) -> (Real, Real) {
        match self.plane {
            Plane::Stress => (self.youngs, self.poisson),
            Plane::Strain => (
                self.youngs / ((1.0 - self.poisson) * (1.0 + self.poisson)),
                self.poisson / (1.0 - self.poisson),
            ),
        }
    }

    /// The shear modulus G = E / (2(1 + μ)) \[Pa\] (the same in both 2D reductions).
    pub fn shear_modulus(&self) -> Real {
        self.youngs / (2.0 * (1.0 + self.poisson))
    }
}
