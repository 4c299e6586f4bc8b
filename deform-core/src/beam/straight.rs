//! Straight cantilever: Euler-Bernoulli bending, optional Timoshenko shear, optional axial term.
//!
//! # Model
//!
//! A straight prismatic beam of length L along the unit axis e, clamped at the anchor and
//! loaded at the free tip by a point force F in any direction, the tip free to rotate (no end
//! moment) \[L&X via paper: "the fixed end of the beam, i.e., at the anchor point"\]. Linear
//! elastic, small deflection. The section is circular of radius r_b by default
//! (docs/model.md §3.5 \[our choice\]) or general (A, I, shear area κA).
//!
//! ```text
//! transverse tip compliance  c_t = L³/(3 E I)  [+ L/(κ G A) with shear]      [m/N]
//! axial tip compliance       c_a = L/(E A)     (with the axial term)          [m/N]
//! end compliance             C = c_t (I − e eᵀ) + c_a e eᵀ                   [m/N]
//! end stiffness              K = (1/c_t) (I − e eᵀ) + (1/c_a) e eᵀ           [N/m]
//! without the axial term     C = c_t (I − e eᵀ),  K = (1/c_t)(I − e eᵀ)  (K = C⁺, C = K⁺)
//! circle of radius r:        A = π r², I = π r⁴/4, κ = 6(1+μ)/(7+6μ)  (Cowper 1966)
//! G = E / (2 (1 + μ))
//! ```
//!
//! Without the axial term the beam is "bending only" (docs/model.md §3.6, the papers'
//! bending beam theory): the stiffness has no axial part (the beam offers no axial
//! resistance), and the compliance returned is the Moore-Penrose pseudo-inverse of that
//! stiffness (no axial displacement), so `K C K = K` and `C K C = C` hold in both cases.
//!
//! Units: SI (m, N, Pa). Reference: Timoshenko & Gere, *Mechanics of Materials* (cantilever
//! PL³/3EI); Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33
//! (1966), for κ of the solid circle; docs/model.md §5 \[classical\]. The shear and axial
//! switches are \[our choice\]; both default off, matching the paper's bending-only beams.

use super::error::{BeamBuildError, positive};
use super::material::Material;
use crate::math::{Mat3, Real, UnitVec3, Vec3};
use std::f64::consts::PI;

/// A beam cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Section {
    /// A solid circle of radius `radius` \[m\] (`section-radius`): A = π r², I = π r⁴/4,
    /// shear area κA with Cowper's κ = 6(1+μ)/(7+6μ) (≈ 0.886 at μ = 0.3).
    Circular {
        /// Radius r_b \[m\], > 0.
        radius: Real,
    },
    /// A general section.
    General {
        /// Area A \[m²\] (`area`), > 0 (used by the axial term).
        area: Real,
        /// Second moment of area I \[m⁴\] (`second-moment`), > 0, about any transverse axis
        /// (the section is assumed to have equal principal moments).
        second_moment: Real,
        /// Shear area κA \[m²\] (`shear-area`), > 0 (used by the shear term). For the 2D
        /// elasticity cantilever with the centroid element fixed, κ = 2/3.
        shear_area: Real,
    },
}

/// The parameter bag of a [`StraightBeam`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightBeamParameters {
    /// Length L \[m\] (`length`), > 0: |A − P|.
    pub length: Real,
    /// The cross-section.
    pub section: Section,
    /// The material (E and μ; the 2D plane choice is ignored by a straight beam).
    pub material: Material,
    /// Add the Timoshenko shear compliance L/(κGA). Default off (the paper's bending beams).
    pub shear: bool,
    /// Add the axial compliance L/(EA). Default off (bending only).
    pub axial: bool,
}

impl StraightBeamParameters {
    /// A circular-section, bending-only parameter bag (shear and axial off).
    pub fn circular(length: Real, radius: Real, material: Material) -> Self {
        Self {
            length,
            section: Section::Circular { radius },
            material,
            shear: false,
            axial: false,
        }
    }
}

/// A built straight cantilever.
///
/// # Example
///
/// ```
/// use deform_core::beam::{Material, Plane, StraightBeam, StraightBeamParameters};
/// use nalgebra::{Unit, Vector3};
///
/// let mat = Material::new(2e11, 0.3, Plane::Stress)?;
/// let beam = StraightBeam::new(&StraightBeamParameters::circular(1.0, 0.01, mat))?;
/// let ei = 2e11 * std::f64::consts::PI * 1e-8 / 4.0;
/// assert!((beam.transverse_compliance() - 1.0 / (3.0 * ei)).abs() < 1e-15);
/// let axis = Unit::new_normalize(Vector3::x());
/// // A force along the axis of a bending-only beam moves nothing.
/// assert_eq!(beam.tip_deflection(&axis, &Vector3::x()), Vector3::zeros());
/// # Ok::<(), deform_core::beam::BeamBuildError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightBeam {
    params: StraightBeamParameters,
    area: Real,
    second_moment: Real,
    shear_area: Real,
    transverse: Real,
    axial: Option<Real>,
}

impl StraightBeam {
    /// Validates `p` and precomputes the compliances.
    ///
    /// # Errors
    ///
    /// [`BeamBuildError`] naming `length`, `section-radius`, `area`, `second-moment` or
    /// `shear-area` when not finite or not > 0; [`BeamBuildError::NotRepresentable`] if a
    /// compliance overflows or underflows to zero.
    pub fn new(p: &StraightBeamParameters) -> Result<Self, BeamBuildError> {
        let length = positive("length", p.length, "> 0 m")?;
        let mu = p.material.poisson();
        let (area, second_moment, shear_area) = match p.section {
            Section::Circular { radius } => {
                let r = positive("section-radius", radius, "> 0 m")?;
                let area = PI * r * r;
                let kappa = 6.0 * (1.0 + mu) / (7.0 + 6.0 * mu);
                (area, 0.25 * PI * r * r * r * r, kappa * area)
            }
            Section::General {
                area,
                second_moment,
                shear_area,
            } => (
                positive("area", area, "> 0 m^2")?,
                positive("second-moment", second_moment, "> 0 m^4")?,
                positive("shear-area", shear_area, "> 0 m^2")?,
            ),
        };
        let e = p.material.youngs();
        let g = p.material.shear_modulus();
        let mut transverse = length * length * length / (3.0 * e * second_moment);
        if p.shear {
            transverse += length / (g * shear_area);
        }
        let axial = p.axial.then(|| length / (e * area));
        let ok = |c: Real| c.is_finite() && c > 0.0;
        if !ok(transverse) || axial.is_some_and(|c| !ok(c)) {
            return Err(BeamBuildError::NotRepresentable {
                quantity: "end compliance",
            });
        }
        Ok(Self {
            params: *p,
            area,
            second_moment,
            shear_area,
            transverse,
            axial,
        })
    }

    /// The validated parameters.
    pub fn parameters(&self) -> &StraightBeamParameters {
        &self.params
    }

    /// Length L \[m\].
    pub fn length(&self) -> Real {
        self.params.length
    }

    /// Section area A \[m²\].
    pub fn area(&self) -> Real {
        self.area
    }

    /// Second moment of area I \[m⁴\].
    pub fn second_moment(&self) -> Real {
        self.second_moment
    }

    /// Shear area κA \[m²\].
    pub fn shear_area(&self) -> Real {
        self.shear_area
    }

    /// Transverse tip compliance c_t = L³/(3EI) \[+ L/(κGA)\] \[m/N\].
    pub fn transverse_compliance(&self) -> Real {
        self.transverse
    }

    /// Axial tip compliance L/(EA) \[m/N\], `None` when the axial term is off.
    pub fn axial_compliance(&self) -> Option<Real> {
        self.axial
    }

    /// The 3x3 end compliance \[m/N\] for the beam axis `axis` (from P towards the anchor, or
    /// the reverse: the result is even in e).
    pub fn end_compliance(&self, axis: &UnitVec3) -> Mat3 {
        let eet = axis.as_ref() * axis.transpose();
        let transverse = (Mat3::identity() - eet) * self.transverse;
        match self.axial {
            Some(c_a) => transverse + eet * c_a,
            None => transverse,
        }
    }

    /// The 3x3 end stiffness \[N/m\] for the axis `axis`:
    /// (1/c_t)(I − e eᵀ) \[+ (EA/L) e eᵀ\].
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::beam::{Material, Plane, StraightBeam, StraightBeamParameters};
    /// use nalgebra::{Unit, Vector3};
    ///
    /// let mat = Material::new(1e6, 0.4, Plane::Stress)?;
    /// let beam = StraightBeam::new(&StraightBeamParameters::circular(0.1, 0.005, mat))?;
    /// let k = beam.end_stiffness(&Unit::new_normalize(Vector3::z()));
    /// assert!((k[(0, 0)] - 1.0 / beam.transverse_compliance()).abs() < 1e-9 * k[(0, 0)]);
    /// assert_eq!(k[(2, 2)], 0.0); // bending only: no axial stiffness
    /// # Ok::<(), deform_core::beam::BeamBuildError>(())
    /// ```
    pub fn end_stiffness(&self, axis: &UnitVec3) -> Mat3 {
        let eet = axis.as_ref() * axis.transpose();
        let transverse = (Mat3::identity() - eet) / self.transverse;
        match self.axial {
            Some(c_a) => transverse + eet / c_a,
            None => transverse,
        }
    }

    /// The tip deflection \[m\] under the tip force `force` \[N\] for the axis `axis`: C F.
    pub fn tip_deflection(&self, axis: &UnitVec3, force: &Vec3) -> Vec3 {
        self.end_compliance(axis) * force
    }

    /// The transverse deflection profile y(x) = F x² (3L − x)/(6EI) \[m\] per unit transverse
    /// tip force \[N\] at distance `x` \[m\] from the clamp (bending part only), for sampling
    /// along the beam.
    pub fn bending_profile(&self, x: Real) -> Real {
        let e = self.params.material.youngs();
        x * x * (3.0 * self.params.length - x) / (6.0 * e * self.second_moment)
    }
}
