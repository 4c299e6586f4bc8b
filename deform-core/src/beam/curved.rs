//! Circular cantilever: the exact plane-elasticity solution and its thin (Castigliano) twin.
//!
//! # Model
//!
//! A circular bar a ≤ r ≤ b, 0 ≤ θ ≤ α in a polar frame centred at the centre of curvature O,
//! linear elastic, isotropic, small strain, in plane stress or plane strain ([`Plane`]). The
//! end θ = α is clamped, the end θ = 0 is loaded. Reference: docs/model.md §4 (the
//! corrected and completed derivation; Timoshenko & Goodier §31 / Golovin pure bending), which
//! completes the paper (Cui, Xiao & Song §III.A-B).
//!
//! # Sign conventions (docs/model.md §4.1)
//!
//! * θ = 0 is the loaded end, θ = α (the span, `span-rad`) the clamp. At the tip e_r = x̂,
//!   e_θ = ŷ.
//! * u is radial (positive away from O), v tangential (positive towards the clamp).
//! * F1 > 0 pushes the tip towards O: end resultant −F1 e_r.
//! * F2 > 0 acts along −e_θ (away from the bar). The paper's cos θ field has its line of
//!   action through O; a tangential force at radius ρ on the end face is that field plus an
//!   end couple M = −ρ F2 ([`TangentialArm`] picks ρ: 0, r0 or b).
//! * M is a counter-clockwise couple on the θ = 0 face.
//! * Loads are in N (couple N·m) over the out-of-plane `thickness` t_z; the 2D solution uses
//!   the per-unit-thickness loads F/t_z \[N/m\]. Stresses in Pa, displacements in m.
//! * The tip displacement of [`CurvedBeam::end_compliance`] is that of the mid-radius point
//!   (r0, 0), r0 = (a+b)/2 (docs/model.md §4.4 item 10); [`CurvedBeam::load_point_compliance`]
//!   gives the point where the tangential force acts ((b, 0), the paper's contact point, for
//!   arm Outer), whose negative is the work-conjugate [`CurvedBeam::conjugate_compliance`].
//!
//! # Equations
//!
//! ```text
//! N  = a² − b² + (a²+b²) ln(b/a) = 4R² n(z),   N' = (b²−a²)² − 4a²b² ln²(b/a) = 16R⁴ m1 m2
//! R = r0 = (a+b)/2,  h = b − a,  z = h/(2R),  ζ = (r − R)/R,  ℓ = ln(r/r0) = ln1p(ζ)
//! A = F/(2N),  B = −a²b²F/(2N),  D = −(a²+b²)F/N
//! F1: σ_r = (F1/N) g_r sinθ,  σ_θ = (F1/N) g_θ sinθ,  τ = −(F1/N) g_r cosθ
//! F2: σ_r = −(F2/N) g_r cosθ, σ_θ = −(F2/N) g_θ cosθ, τ = −(F2/N) g_r sinθ
//!     g_r = (r−a)(r+a)(r−b)(r+b)/r³
//!     g_θ = R⁴ [8ζ + 16ζ² + 12ζ³ + 3ζ⁴ − 4z²ζ − 2z²ζ² − z⁴] / r³   (= 3r − (a²+b²)/r − a²b²/r³)
//! M:  σ_r = −(4M/N') [ (a²b²/r²) ln(b/a) + b² ln(r/b) + a² ln(a/r) ],  τ = 0
//!     σ_θ = −(4M/N') [ −(a²b²/r²) ln(b/a) + b² ln(r/b) + a² ln(a/r) + b² − a² ]
//! P(r) = (1−3μ)A r² + (1+μ)B/r² + (1−μ)D ℓ,   Q(r) = (5+μ)A r² + (1+μ)B/r² − (1−μ)D ℓ
//! F1: u = [−2Dθ cosθ + P sinθ]/E + K sinθ + L cosθ
//!     v = [ 2Dθ sinθ − Q cosθ + (1+μ)D cosθ]/E + K cosθ − L sinθ + H r
//! F2: u = [−2Dθ sinθ − P cosθ]/E + K sinθ + L cosθ
//!     v = [−2Dθ cosθ − Q sinθ + (1+μ)D sinθ]/E + K cosθ − L sinθ + H r
//! M:  u = [−(1+μ)A_m/r + 2(1−μ)B_m r ℓ − (1+μ)B_m r + 2(1−μ)C_m r]/E + K sinθ + L cosθ
//!     v = 4 B_m r θ / E + K cosθ − L sinθ + H r
//! clamp 'radial': u = v = ∂v/∂r = 0 at (r0, α)   (K, L, H of docs/model.md §4.2)
//! clamp 'axial' / 'mean': plus a rigid rotation δω = κ γ_rθ(r0, α) about the clamp point,
//!     κ = 1 (∂u/∂θ = 0) or 1/2 (mean rotation 0):  Δu = δω r0 sin(α−θ),  Δv = δω (r − r0 cos(α−θ))
//! ```
//!
//! Tip (r0, 0), cancellation-free (docs/model.md §4.2, rearranged per clamp) [our derivation,
//! checked against a 256-bit textbook oracle in the tests]; with
//! X̂ = 2 − (2+4μ)z² + (1+μ)z⁴, s = (1+μ)z²(4−z²), Y = X̂ + κ s, S₂ = sin²(α/2):
//!
//! ```text
//! F1: E u = Φ [ −(2α − sin2α) Y − 2(1−κ) α s ]
//!     E v = Φ 2S₂ [ −4S₂ Y + z²(8(κ−1) + (8κ−12)μ) + (3−2κ)(1+μ) z⁴ ]
//! F2: E u = Φ 2 sin²α Y
//!     E v = Φ [ −4(α − sinα)(1+z²) + 4μz² sinα − (1+μ)z⁴ sinα + 4 sinα S₂ Y ]
//! M:  E u = M 2S₂ Û / (16 R m1 m2),   E v = M [ −(Û − 32z) sinα + 32 z (α − sinα) ] / (16 R m1 m2)
//!     Φ = F/(4 n(z)),   Û − 32z = 8[(1+μ)(w(1−z²)² − z³(2−z²)) + (1−μ)(w(1+z²) − z q)]
//!     n, m1, m2, w = atanh z − z, q = −(z² + ln(1−z²)): series for small z (see `series`)
//! tangential force at ρ = λR (λ = 0, 1, 1+z for Centre, Mid, Outer): column F2 − ρ·(M column);
//!     its u entry as E t_z u = 2S₂ [g_λ − S₂ Y/n],  g_λ = Y/n − λ Û/(16 m1 m2)
//!     (g_1: both terms ≈ 3/z³, formed as a z-series with the cancelling z⁴ term removed)
//! thin (bending only, EI = E' t_z h³/12, loads at the tip centroid, tangential at the centroid):
//!     u = (R/EI) ∫₀^α m R sinφ dφ,  v = (R/EI) ∫₀^α m R (1−cosφ) dφ,
//!     m(φ) = M − F1 R sinφ − F2 R (1−cosφ);   tangential at ρ: add the couple −(ρ − R) F2
//! ```
//!
//! # Provenance
//!
//! * Stress functions, stresses, displacement fields, N, A, B, D: \[paper\] (eqs. (1)-(5)), with
//!   the sign and kinematics corrections of docs/model.md §4.4 \[classical: T&G §31, Golovin\].
//! * Clamp constants K, L, H, the clamp variants, the tangential-arm couple and the tip
//!   formulas: \[our derivation, docs/model.md §4.2\]; their cancellation-free rearrangement per clamp
//!   and the arm gap series: \[our choice\], checked against the textbook form at 256/1024 bits.
//! * Thin model: \[classical\] Castigliano, bending energy only (docs/model.md §4.3).
//! * Defaults (radial clamp, arm Outer, exact model, plane stress, report at r0): \[our choice\],
//!   reasons on each item.
//!
//! Accuracy: see the module docs of [`crate::beam`] for the measured error bound of the tip
//! formulas and of the field, and the FEM comparison.

use super::error::{BeamBuildError, finite, positive};
use super::material::{Material, Plane};
use super::series::{
    arm_gap, m1_of_z, m2_of_z, n_of_z, one_minus_cos_squared_integral, q_of_z, w_of_z, x_minus_sin,
};
use crate::math::{Mat2, Real, Vec2};
use std::f64::consts::TAU;

/// The rotation condition that fixes the clamp at (r0, α) together with u = v = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clamp {
    /// ∂v/∂r = 0: the radial fibre at the centroid does not rotate (Timoshenko & Goodier's
    /// choice, to the reference's recollection). The default: it reproduces the exact straight
    /// cantilever with the cross-section element fixed (shear term 3FL/(2Gh)) and has the
    /// smallest worst-case error against a fully clamped FEM (docs/model.md §4.6).
    #[default]
    Radial,
    /// ∂u/∂θ = 0: the axis fibre does not rotate (pure Euler-Bernoulli in the straight limit).
    Axial,
    /// The mean rotation (∂v/∂r + v/r − (1/r)∂u/∂θ)/2 is zero.
    Mean,
}

impl Clamp {
    /// κ: the extra rigid rotation about the clamp point is δω = κ γ_rθ(r0, α).
    fn kappa(self) -> Real {
        match self {
            Self::Radial => 0.0,
            Self::Axial => 1.0,
            Self::Mean => 0.5,
        }
    }
}

/// Where on the loaded end face the tangential force acts (its radius ρ from O).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TangentialArm {
    /// ρ = 0: the line of action passes through O (the paper's cos θ field, no couple). The
    /// 2x2 map of this arm is singular at a small span (docs/model.md §4.5 item 6).
    Centre,
    /// ρ = r0: the force acts at the centroid of the end section (couple −r0 F2).
    Mid,
    /// ρ = b: the force acts on the outer fibre, where the skeleton's contact point P sits
    /// (couple −b F2). The default, because that is where the load is applied.
    #[default]
    Outer,
}

/// Which curved-beam theory computes the tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurvedModel {
    /// The exact plane-elasticity solution (the paper's model). The default.
    #[default]
    Exact,
    /// Thin curved beam, bending energy only (Castigliano), EI = E' t_z h³/12. Cheaper in
    /// algebra, independent of μ and of the clamp variant; within (3/20)(h/R)² of the exact
    /// one for long bars (docs/model.md §4.3).
    Thin,
}

/// A load on the free end θ = 0, in the conventions of the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EndLoad {
    /// F1 \[N\]: positive pushes the tip towards the centre O (resultant −F1 e_r).
    pub radial: Real,
    /// F2 \[N\]: positive along −e_θ, applied at the beam's configured [`TangentialArm`].
    pub tangential: Real,
    /// M \[N·m\]: counter-clockwise couple on the θ = 0 face, in addition to the arm's couple.
    pub couple: Real,
}

/// Polar stress components \[Pa\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PolarStress {
    /// σ_r, radial normal stress \[Pa\].
    pub sigma_r: Real,
    /// σ_θ, hoop (bending) normal stress \[Pa\].
    pub sigma_theta: Real,
    /// τ_rθ, shear stress \[Pa\].
    pub tau: Real,
}

/// Polar strain components \[-\] (engineering shear strain).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PolarStrain {
    /// ε_r = ∂u/∂r \[-\].
    pub eps_r: Real,
    /// ε_θ = (u + ∂v/∂θ)/r \[-\].
    pub eps_theta: Real,
    /// γ_rθ = (1/r)∂u/∂θ + ∂v/∂r − v/r \[-\].
    pub gamma: Real,
}

/// The parameter bag of a [`CurvedBeam`]. Parametrised by (R = r0, h), never by (a, b), so a
/// nearly flat bar (R = 1e10 m) keeps every digit of its width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvedBeamParameters {
    /// Mid radius r0 = (a+b)/2 \[m\] (`mid-radius`), > 0.
    pub mid_radius: Real,
    /// Radial width h = b − a \[m\] (`width`), in (0, 2 r0).
    pub width: Real,
    /// Span α \[rad\] (`span-rad`), the unwrapped angle from the loaded end to the clamp, in
    /// (0, 2π). Never reduce it mod 2π (docs/model.md §4.5 item 5).
    pub span: Real,
    /// Out-of-plane thickness t_z \[m\] (`thickness`), > 0. Loads are divided by it.
    pub thickness: Real,
    /// The material and its 2D reduction.
    pub material: Material,
    /// The clamp rotation condition (default [`Clamp::Radial`]).
    pub clamp: Clamp,
    /// The theory (default [`CurvedModel::Exact`]).
    pub model: CurvedModel,
    /// The tangential load's arm (default [`TangentialArm::Outer`]).
    pub arm: TangentialArm,
}

impl CurvedBeamParameters {
    /// A parameter bag with the default clamp, model and arm. Validation happens in
    /// [`CurvedBeam::new`].
    pub fn new(
        mid_radius: Real,
        width: Real,
        span: Real,
        thickness: Real,
        material: Material,
    ) -> Self {
        Self {
            mid_radius,
            width,
            span,
            thickness,
            material,
            clamp: Clamp::default(),
            model: CurvedModel::default(),
            arm: TangentialArm::default(),
        }
    }

    /// A parameter bag from the inner radius a \[m\] and outer radius b \[m\].
    ///
    /// # Errors
    ///
    /// `inner-radius` not finite or ≤ 0; `outer-radius` not finite or ≤ `inner-radius`.
    pub fn from_radii(
        inner: Real,
        outer: Real,
        span: Real,
        thickness: Real,
        material: Material,
    ) -> Result<Self, BeamBuildError> {
        let inner = positive("inner-radius", inner, "> 0 m")?;
        let outer = finite("outer-radius", outer)?;
        if outer <= inner {
            return Err(BeamBuildError::OutOfRange {
                param: "outer-radius",
                value: outer,
                valid: "greater than inner-radius",
            });
        }
        Ok(Self::new(
            0.5 * (inner + outer),
            outer - inner,
            span,
            thickness,
            material,
        ))
    }
}

/// Constants of the exact field for unit per-unit-thickness loads (F1 = F2 = 1 N/m through O,
/// M = 1 N·m/m), radial clamp, effective constants folded in.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Field {
    /// 1/n(z).
    inv_n: Real,
    /// D for a unit force \[-\]: −(1+z²)/(2n).
    d: Real,
    /// (K, L, H) of the F1 field \[m, m, -\].
    k1: Real,
    l1: Real,
    h1: Real,
    /// (K, L, H) of the F2 field.
    k2: Real,
    l2: Real,
    h2: Real,
    /// Pure-bending constants per unit M: A_m \[-\], B_m \[1/m²\], C_m \[1/m²\].
    am: Real,
    bm: Real,
    cm: Real,
    /// (K, L, H) of the M field.
    km: Real,
    lm: Real,
    hm: Real,
    /// γ_rθ(r0, α) per unit F1 and per unit F2 \[1/(N/m)\].
    gamma1: Real,
    gamma2: Real,
    /// 1/(4 R⁴ m1 m2) · R², the M-stress prefactor \[1/m²\].
    m_stress: Real,
    /// atanh z.
    atanh_z: Real,
}

/// A built circular cantilever: validated parameters, precomputed tip compliances and field
/// constants. Construction costs a few transcendental calls; every evaluation is infallible.
///
/// # Example
///
/// Quarter ring under a radial load (docs/model.md §4.2): u_tip = −π F1 (a²+b²)/(E N).
///
/// ```
/// use deform_core::beam::{CurvedBeam, CurvedBeamParameters, EndLoad, Material, Plane};
/// use std::f64::consts::FRAC_PI_2;
///
/// let mat = Material::new(3e6, 0.47, Plane::Stress)?;
/// let p = CurvedBeamParameters::from_radii(0.05, 0.06, FRAC_PI_2, 1.0, mat)?;
/// let beam = CurvedBeam::new(&p)?;
/// let d = beam.tip_displacement(&EndLoad { radial: 1.0, ..Default::default() });
/// let (a, b): (f64, f64) = (0.05, 0.06);
/// let n = a * a - b * b + (a * a + b * b) * (b / a).ln();
/// let classical = -std::f64::consts::PI * (a * a + b * b) / (3e6 * n);
/// assert!((d.x - classical).abs() < 1e-9 * classical.abs());
/// // Degenerate case: a span of a full turn is refused.
/// let mut bad = p;
/// bad.span = std::f64::consts::TAU;
/// assert!(CurvedBeam::new(&bad).is_err());
/// # Ok::<(), deform_core::beam::BeamBuildError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvedBeam {
    params: CurvedBeamParameters,
    /// z = h/(2R).
    z: Real,
    /// Effective E' \[Pa\] and μ' \[-\].
    e: Real,
    mu: Real,
    /// Tip compliance of the configured model, clamp and arm \[m/N\].
    compliance: Mat2,
    /// The same at the load point (ρ, 0) for arm Outer (= `compliance` otherwise) [m/N].
    load_point: Mat2,
    /// Tip displacement per unit couple \[m/(N·m)\] of the configured model.
    couple: Vec2,
    /// Exact-field constants.
    field: Field,
}

impl CurvedBeam {
    /// Validates `p` and precomputes the compliances and field constants.
    ///
    /// # Errors
    ///
    /// [`BeamBuildError`] naming `mid-radius` (must be > 0), `width` (in (0, 2·mid-radius)),
    /// `span-rad` (in (0, 2π)) or `thickness` (> 0), for a non-finite or out-of-range value;
    /// [`BeamBuildError::NotRepresentable`] if the compliance overflows f64.
    pub fn new(p: &CurvedBeamParameters) -> Result<Self, BeamBuildError> {
        let r = positive("mid-radius", p.mid_radius, "> 0 m")?;
        let h = finite("width", p.width)?;
        let z = h / (2.0 * r);
        if !(h > 0.0 && z < 1.0) {
            return Err(BeamBuildError::OutOfRange {
                param: "width",
                value: h,
                valid: "in (0, 2*mid-radius) m",
            });
        }
        let alpha = finite("span-rad", p.span)?;
        if !(alpha > 0.0 && alpha < TAU) {
            return Err(BeamBuildError::OutOfRange {
                param: "span-rad",
                value: alpha,
                valid: "in (0, 2*pi) rad",
            });
        }
        let _ = positive("thickness", p.thickness, "> 0 m")?;
        let (e, mu) = p.material.effective();
        let mut beam = Self {
            params: *p,
            z,
            e,
            mu,
            compliance: Mat2::zeros(),
            load_point: Mat2::zeros(),
            couple: Vec2::zeros(),
            field: field_constants(r, z, alpha, e, mu),
        };
        let (compliance, couple) = match p.model {
            CurvedModel::Exact => beam.exact_tip(p.clamp, p.arm),
            CurvedModel::Thin => beam.thin_tip(p.arm),
        };
        beam.compliance = compliance;
        beam.couple = couple;
        beam.load_point = compliance
            + match p.model {
                CurvedModel::Exact => beam.exact_load_point_offset(),
                CurvedModel::Thin => beam.thin_load_point_offset(),
            };
        let field_ok = [
            beam.field.k1,
            beam.field.l1,
            beam.field.h1,
            beam.field.k2,
            beam.field.l2,
            beam.field.h2,
            beam.field.km,
            beam.field.lm,
            beam.field.hm,
        ]
        .iter()
        .all(|x| x.is_finite());
        if !(compliance.iter().all(|x| x.is_finite())
            && couple.iter().all(|x| x.is_finite())
            && beam.load_point.iter().all(|x| x.is_finite()))
        {
            return Err(BeamBuildError::NotRepresentable {
                quantity: "end compliance",
            });
        }
        if !field_ok {
            return Err(BeamBuildError::NotRepresentable {
                quantity: "displacement field",
            });
        }
        Ok(beam)
    }

    /// The validated parameters.
    pub fn parameters(&self) -> &CurvedBeamParameters {
        &self.params
    }

    /// Inner radius a = r0 − h/2 \[m\].
    pub fn inner_radius(&self) -> Real {
        self.params.mid_radius - 0.5 * self.params.width
    }

    /// Outer radius b = r0 + h/2 \[m\].
    pub fn outer_radius(&self) -> Real {
        self.params.mid_radius + 0.5 * self.params.width
    }

    /// Mid radius r0 \[m\].
    pub fn mid_radius(&self) -> Real {
        self.params.mid_radius
    }

    /// Radial width h = b − a \[m\].
    pub fn width(&self) -> Real {
        self.params.width
    }

    /// Span α \[rad\].
    pub fn span(&self) -> Real {
        self.params.span
    }

    /// Out-of-plane thickness t_z \[m\].
    pub fn thickness(&self) -> Real {
        self.params.thickness
    }

    /// z = h/(2 r0) = (b−a)/(b+a) \[-\], the thinness parameter of the formulas.
    pub fn thinness(&self) -> Real {
        self.z
    }

    /// Arc length of the centre line L = r0 α \[m\].
    pub fn arc_length(&self) -> Real {
        self.params.mid_radius * self.params.span
    }

    /// Slenderness L/h \[-\]. The closed form is within about 1 % of a fully clamped FEM for
    /// L/h ≥ 4 and 3-16 % off below (docs/model.md §4.6): callers should flag short bars.
    pub fn slenderness(&self) -> Real {
        self.arc_length() / self.params.width
    }

    /// The radius ρ \[m\] of the tangential load's line of action (0, r0 or b).
    pub fn arm_radius(&self) -> Real {
        match self.params.arm {
            TangentialArm::Centre => 0.0,
            TangentialArm::Mid => self.params.mid_radius,
            TangentialArm::Outer => self.outer_radius(),
        }
    }

    /// The 2x2 end compliance \[m/N\]: (u, v) at (r0, 0) per end load (F1, F2) in N, with F2 at
    /// the configured arm, for the configured model and clamp. Column j is the displacement
    /// per unit load j.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::beam::{CurvedBeam, CurvedBeamParameters, CurvedModel, Material, Plane};
    ///
    /// let mat = Material::new(1e6, 0.3, Plane::Stress)?;
    /// let mut p = CurvedBeamParameters::new(1.0, 0.01, 1.0, 1.0, mat);
    /// p.model = CurvedModel::Thin;
    /// let c = CurvedBeam::new(&p)?.end_compliance();
    /// // Thin beam, radial load: u = −F R³ (α/2 − sin 2α/4)/EI, EI = E h³/12 (t_z = 1).
    /// let ei = 1e6 * 0.01f64.powi(3) / 12.0;
    /// let expected = -(0.5 - (2.0f64).sin() / 4.0) / ei;
    /// assert!((c[(0, 0)] - expected).abs() < 1e-12 * expected.abs());
    /// # Ok::<(), deform_core::beam::BeamBuildError>(())
    /// ```
    pub fn end_compliance(&self) -> Mat2 {
        self.compliance
    }

    /// The tip displacement per unit end couple M \[m/(N·m)\] of the configured model.
    pub fn couple_compliance(&self) -> Vec2 {
        self.couple
    }

    /// The 2x2 compliance at the load point \[m/N\]: (u, v) at (ρ, 0) per (F1, F2), ρ the arm
    /// radius, for arm [`TangentialArm::Outer`] (the contact point P on the outer fibre); for
    /// arms Mid and Centre it is [`Self::end_compliance`] (displacement at r0). With arm
    /// Outer this is the P-end compliance of the paper's construction: the displacement of
    /// the point where the force acts, so its negative ([`Self::conjugate_compliance`])
    /// is work-conjugate, nearly symmetric (exact) or exactly symmetric (thin), and definite.
    ///
    /// The difference from [`Self::end_compliance`] is the relative motion of the end face
    /// from r0 to b (its shear warping and the section rotation times h/2), evaluated from the
    /// exact field on the face θ = 0 (no span cancellation) or, for the thin model, as
    /// ψ (b − r0) with ψ the section rotation.
    pub fn load_point_compliance(&self) -> Mat2 {
        self.load_point
    }

    /// The work-conjugate compliance −C_P \[m/N\]: displacement of the load point along
    /// (−e_r, −e_θ) per force along (−e_r, −e_θ), C_P = [`Self::load_point_compliance`]
    /// (for arm Outer the contact point (b, 0); for arms Mid and Centre the centroid, where
    /// it is −[`Self::end_compliance`]). This is what a skeleton should symmetrise and invert:
    /// exactly symmetric for the thin model (arms Mid, Outer), nearly symmetric for the exact
    /// one, with a positive definite symmetric part (measured bounds in [`crate::beam`]).
    /// Note that −[`Self::end_compliance`] with arm Outer (load at b, displacement at r0) is
    /// not work-conjugate: asymmetric by 75-140 %, indefinite for short thin bars.
    pub fn conjugate_compliance(&self) -> Mat2 {
        -self.load_point
    }

    /// The end stiffness C⁻¹ \[N/m\]: (F1, F2) per unit (u, v). `None` if C is exactly
    /// singular or the inverse is not finite. Near-singular maps are returned as they are:
    /// the exact model with [`TangentialArm::Centre`] passes through det C = 0 at a small span
    /// (docs/model.md §4.5 item 6), where the entries blow up; use arm Mid or Outer for a stiffness.
    /// Legitimate maps are ill-conditioned by nature ((L/h)² between bending and stretching),
    /// so no conditioning threshold is applied here.
    pub fn end_stiffness(&self) -> Option<Mat2> {
        self.compliance
            .try_inverse()
            .filter(|k| k.iter().all(|x| x.is_finite()))
    }

    /// The tip displacement (u, v) \[m\] at (r0, 0) under `load`.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::beam::{CurvedBeam, CurvedBeamParameters, EndLoad, Material, Plane};
    ///
    /// let mat = Material::new(3e6, 0.47, Plane::Stress)?;
    /// let beam = CurvedBeam::new(&CurvedBeamParameters::new(0.1, 0.01, 1.5, 0.01, mat))?;
    /// let d = beam.tip_displacement(&EndLoad { radial: 0.1, tangential: 0.0, couple: 0.0 });
    /// assert!(d.x < 0.0); // pressed towards the centre
    /// // Degenerate case: no load, no displacement.
    /// assert_eq!(beam.tip_displacement(&EndLoad::default()), nalgebra::Vector2::zeros());
    /// # Ok::<(), deform_core::beam::BeamBuildError>(())
    /// ```
    pub fn tip_displacement(&self, load: &EndLoad) -> Vec2 {
        self.compliance * Vec2::new(load.radial, load.tangential) + self.couple * load.couple
    }

    /// The exact displacement field (u, v) \[m\] at (r, θ), a ≤ r ≤ b, 0 ≤ θ ≤ α (θ unwrapped,
    /// never reduced mod 2π), under `load` with the configured clamp and arm. This is always
    /// the plane-elasticity field, whatever the configured [`CurvedModel`]; at (r0, 0) it equals
    /// the exact [`Self::tip_displacement`] to the accuracy stated in [`crate::beam`].
    pub fn displacement(&self, r: Real, theta: Real, load: &EndLoad) -> Vec2 {
        let (f1, f2, m) = self.per_unit_thickness(load);
        let fl = &self.field;
        let (e, mu) = (self.e, self.mu);
        let big_r = self.params.mid_radius;
        let alpha = self.params.span;
        let zeta = (r - big_r) / big_r;
        let rho = 1.0 + zeta;
        let ell = zeta.ln_1p();
        let z2 = self.z * self.z;
        let one_m_z2_sq = (1.0 - z2) * (1.0 - z2);
        // A r², B/r² for a unit force.
        let ar2 = rho * rho * fl.inv_n / 8.0;
        let br2 = -one_m_z2_sq * fl.inv_n / (8.0 * rho * rho);
        let d = fl.d;
        let pp = (1.0 - 3.0 * mu) * ar2 + (1.0 + mu) * br2 + (1.0 - mu) * d * ell;
        let qq = (5.0 + mu) * ar2 + (1.0 + mu) * br2 - (1.0 - mu) * d * ell;
        let (s, c) = theta.sin_cos();
        let u1 = (-2.0 * d * theta * c + pp * s) / e + fl.k1 * s + fl.l1 * c;
        let v1 = (2.0 * d * theta * s - qq * c + (1.0 + mu) * d * c) / e + fl.k1 * c - fl.l1 * s
            + fl.h1 * r;
        let u2 = (-2.0 * d * theta * s - pp * c) / e + fl.k2 * s + fl.l2 * c;
        let v2 = (-2.0 * d * theta * c - qq * s + (1.0 + mu) * d * s) / e + fl.k2 * c - fl.l2 * s
            + fl.h2 * r;
        let u_m = (-(1.0 + mu) * fl.am / r + 2.0 * (1.0 - mu) * fl.bm * r * ell
            - (1.0 + mu) * fl.bm * r
            + 2.0 * (1.0 - mu) * fl.cm * r)
            / e
            + fl.km * s
            + fl.lm * c;
        let v_m = 4.0 * fl.bm * r * theta / e + fl.km * c - fl.lm * s + fl.hm * r;
        let mut u = f1 * u1 + f2 * u2 + m * u_m;
        let mut v = f1 * v1 + f2 * v2 + m * v_m;
        let kappa = self.params.clamp.kappa();
        if kappa != 0.0 {
            let omega = kappa * (f1 * fl.gamma1 + f2 * fl.gamma2);
            let (sa, ca) = (alpha - theta).sin_cos();
            u += omega * big_r * sa;
            v += omega * (r - big_r * ca);
        }
        Vec2::new(u, v)
    }

    /// The exact stress field \[Pa\] at (r, θ) under `load` (independent of E, μ and of the
    /// clamp: the domain is simply connected with traction boundary conditions).
    pub fn stress(&self, r: Real, theta: Real, load: &EndLoad) -> PolarStress {
        let (f1, f2, m) = self.per_unit_thickness(load);
        let big_r = self.params.mid_radius;
        let z = self.z;
        let z2 = z * z;
        let zeta = (r - big_r) / big_r;
        let rho = 1.0 + zeta;
        let rho3 = rho * rho * rho;
        // g/N for a unit force: g = R·ĝ/ρ̂³, N = 4R²n.
        let pre = self.field.inv_n / (4.0 * big_r * rho3);
        let g_r = (zeta + z) * (2.0 + zeta - z) * (zeta - z) * (2.0 + zeta + z) * pre;
        let g_t = (8.0 * zeta + 16.0 * zeta * zeta + 12.0 * zeta.powi(3) + 3.0 * zeta.powi(4)
            - 4.0 * z2 * zeta
            - 2.0 * z2 * zeta * zeta
            - z2 * z2)
            * pre;
        let (s, c) = theta.sin_cos();
        // Pure bending, in units of R² (see the module docs).
        let l_rb = zeta.ln_1p() - z.ln_1p();
        let l_ar = (-z).ln_1p() - zeta.ln_1p();
        let common = (1.0 + z) * (1.0 + z) * l_rb + (1.0 - z) * (1.0 - z) * l_ar;
        let ab = (1.0 - z2) * (1.0 - z2) * 2.0 * self.field.atanh_z / (rho * rho);
        let ms = self.field.m_stress;
        PolarStress {
            sigma_r: f1 * g_r * s - f2 * g_r * c - m * ms * (ab + common),
            sigma_theta: f1 * g_t * s - f2 * g_t * c - m * ms * (-ab + common + 4.0 * z),
            tau: -f1 * g_r * c - f2 * g_r * s,
        }
    }

    /// The strains \[-\] at (r, θ) under `load`, from [`Self::stress`] by Hooke's law with the
    /// effective constants of the configured [`Plane`].
    pub fn strain(&self, r: Real, theta: Real, load: &EndLoad) -> PolarStrain {
        let st = self.stress(r, theta, load);
        let (e, mu) = (self.e, self.mu);
        PolarStrain {
            eps_r: (st.sigma_r - mu * st.sigma_theta) / e,
            eps_theta: (st.sigma_theta - mu * st.sigma_r) / e,
            gamma: 2.0 * (1.0 + mu) * st.tau / e,
        }
    }

    /// The 2D plane of the material (a convenience accessor).
    pub fn plane(&self) -> Plane {
        self.params.material.plane()
    }

    /// Per-unit-thickness loads (F1, F2 through O, M including the arm couple).
    fn per_unit_thickness(&self, load: &EndLoad) -> (Real, Real, Real) {
        let tz = self.params.thickness;
        let f2 = load.tangential / tz;
        (
            load.radial / tz,
            f2,
            load.couple / tz - self.arm_radius() * f2,
        )
    }

    /// Exact tip compliance (cancellation-free forms) and couple column.
    fn exact_tip(&self, clamp: Clamp, arm: TangentialArm) -> (Mat2, Vec2) {
        let (z, e, mu) = (self.z, self.e, self.mu);
        let alpha = self.params.span;
        let big_r = self.params.mid_radius;
        let tz = self.params.thickness;
        let kappa = clamp.kappa();
        let z2 = z * z;
        let z4 = z2 * z2;
        let s2 = {
            let s = (0.5 * alpha).sin();
            s * s
        };
        let sin_a = alpha.sin();
        let shear = (1.0 + mu) * z2 * (4.0 - z2);
        let y = 2.0
            + z2 * (4.0 * kappa * (1.0 + mu) - 2.0 - 4.0 * mu)
            + (1.0 - kappa) * (1.0 + mu) * z4;
        let f_a = x_minus_sin(alpha);
        let f_2a = x_minus_sin(2.0 * alpha);
        let n = n_of_z(z);
        let scale_f = 1.0 / (4.0 * n * e * tz);
        let u1 = -f_2a * y - 2.0 * (1.0 - kappa) * alpha * shear;
        let c_kappa = z2 * (8.0 * (kappa - 1.0) + (8.0 * kappa - 12.0) * mu)
            + (3.0 - 2.0 * kappa) * (1.0 + mu) * z4;
        let v1 = 2.0 * s2 * (-4.0 * s2 * y + c_kappa);
        let u2 = 2.0 * sin_a * sin_a * y;
        let v2 = -4.0 * f_a * (1.0 + z2) + 4.0 * mu * z2 * sin_a - (1.0 + mu) * z4 * sin_a
            + 4.0 * sin_a * s2 * y;
        // Pure bending.
        let w = w_of_z(z);
        let q = q_of_z(z);
        let u_hat_m32z = 8.0
            * ((1.0 + mu) * (w * (1.0 - z2) * (1.0 - z2) - z * z2 * (2.0 - z2))
                + (1.0 - mu) * (w * (1.0 + z2) - z * q));
        let u_hat = 32.0 * z + u_hat_m32z;
        let m12 = m1_of_z(z) * m2_of_z(z);
        let scale_m = 1.0 / (16.0 * e * big_r * m12 * tz);
        let um = 2.0 * s2 * u_hat * scale_m;
        let vm = (-u_hat_m32z * sin_a + 32.0 * z * f_a) * scale_m;
        let rho_over_r = match arm {
            TangentialArm::Centre => 0.0,
            TangentialArm::Mid => 1.0,
            TangentialArm::Outer => 1.0 + z,
        };
        // Tangential force at ρ: F2 field plus the couple −ρ F2 (per unit thickness; the
        // M column already carries 1/t_z, so ρ multiplies it directly).
        let rho = rho_over_r * big_r;
        // u per tangential force at ρ = λR: 2S₂ [g_λ − S₂ Y/n] / (E t_z) with
        // g_λ = Y/n − λ Û/(16 m1 m2). For λ = 1 both terms of g are ≈ 3/z³ and g = O(1/z),
        // so g_1 comes from `arm_gap` (series with the cancelling z⁴ term removed).
        let u12 = match arm {
            TangentialArm::Centre => u2 * scale_f,
            TangentialArm::Mid | TangentialArm::Outer => {
                let y2 = 4.0 * kappa * (1.0 + mu) - 2.0 - 4.0 * mu;
                let y4 = (1.0 - kappa) * (1.0 + mu);
                let mut g = arm_gap(z, mu, y2, y4, u_hat, n, m12);
                if arm == TangentialArm::Outer {
                    g -= z * u_hat / (16.0 * m12);
                }
                2.0 * s2 * (g - s2 * y / n) / (e * tz)
            }
        };
        let c = Mat2::new(u1 * scale_f, u12, v1 * scale_f, v2 * scale_f - rho * vm);
        (c, Vec2::new(um, vm))
    }

    /// Exact: (u, v)(ρ, 0) − (u, v)(r0, 0) per (F1, F2 at ρ) for arm Outer, zero otherwise.
    fn exact_load_point_offset(&self) -> Mat2 {
        if self.params.arm != TangentialArm::Outer {
            return Mat2::zeros();
        }
        let (z, e, mu) = (self.z, self.e, self.mu);
        let big_r = self.params.mid_radius;
        let tz = self.params.thickness;
        let fl = &self.field;
        let kappa = self.params.clamp.kappa();
        let z2 = z * z;
        let dr = z * big_r;
        let rho = big_r + dr;
        let ell = z.ln_1p();
        // ρ̂² − 1 and 1/ρ̂² − 1 at ρ̂ = 1 + z.
        let sq_m1 = z * (2.0 + z);
        let inv_sq_m1 = -sq_m1 / ((1.0 + z) * (1.0 + z));
        let br2 = -(1.0 - z2) * (1.0 - z2) * fl.inv_n / 8.0;
        let ar2 = fl.inv_n / 8.0;
        let d = fl.d;
        let dq = (5.0 + mu) * ar2 * sq_m1 + (1.0 + mu) * br2 * inv_sq_m1 - (1.0 - mu) * d * ell;
        let dp =
            (1.0 - 3.0 * mu) * ar2 * sq_m1 + (1.0 + mu) * br2 * inv_sq_m1 + (1.0 - mu) * d * ell;
        let dv1 = -dq / e + (fl.h1 + kappa * fl.gamma1) * dr;
        let du2 = -dp / e;
        let dv2 = (fl.h2 + kappa * fl.gamma2) * dr;
        let du_m = (-(1.0 + mu) * fl.am * (-z / (big_r * (1.0 + z)))
            + 2.0 * (1.0 - mu) * fl.bm * rho * ell
            - (1.0 + mu) * fl.bm * dr
            + 2.0 * (1.0 - mu) * fl.cm * dr)
            / e;
        let dv_m = fl.hm * dr;
        Mat2::new(0.0, du2 - rho * du_m, dv1, dv2 - rho * dv_m) / tz
    }

    /// Thin: ψ (ρ − r0) added to v for arm Outer (the section is rigid), zero otherwise.
    fn thin_load_point_offset(&self) -> Mat2 {
        if self.params.arm != TangentialArm::Outer {
            return Mat2::zeros();
        }
        let (z, e) = (self.z, self.e);
        let alpha = self.params.span;
        let big_r = self.params.mid_radius;
        let tz = self.params.thickness;
        let k = 3.0 / (2.0 * e * tz * z * z * z);
        let s = (0.5 * alpha).sin();
        // ψ = (R/EI) ∫ m dφ: per F1 −2S₂ k/R, per centroid F2 −(α − sin α) k/R, per M α k/R².
        let psi_f1 = -2.0 * s * s * k / big_r;
        // Force at b = centroid force + couple −z R F2.
        let psi_f2 = (-x_minus_sin(alpha) - z * alpha) * k / big_r;
        let dr = z * big_r;
        Mat2::new(0.0, 0.0, psi_f1 * dr, psi_f2 * dr)
    }

    /// Thin-beam (Castigliano, bending only) tip compliance and couple column.
    fn thin_tip(&self, arm: TangentialArm) -> (Mat2, Vec2) {
        let (z, e) = (self.z, self.e);
        let alpha = self.params.span;
        let big_r = self.params.mid_radius;
        let tz = self.params.thickness;
        // R³/EI with EI = E' t_z h³/12, h = 2Rz.
        let k = 3.0 / (2.0 * e * tz * z * z * z);
        let (sh, ch) = (0.5 * alpha).sin_cos();
        let s2 = sh * sh;
        let f_a = x_minus_sin(alpha);
        let i_ss = 0.25 * x_minus_sin(2.0 * alpha);
        let i_cc = one_minus_cos_squared_integral(alpha);
        let um = 2.0 * s2 * k / big_r;
        let vm = f_a * k / big_r;
        // (R − ρ)/R for the couple that moves the force from the centroid to ρ.
        let arm_factor = match arm {
            TangentialArm::Centre => 1.0,
            TangentialArm::Mid => 0.0,
            TangentialArm::Outer => -z,
        };
        // u per F2 = (R³/EI) 2 S₂ (arm_factor − S₂); for the centre arm arm_factor − S₂ is
        // cos²(α/2), taken directly so that u_F2 keeps its relative accuracy near α = π.
        let arm_minus_s2 = match arm {
            TangentialArm::Centre => ch * ch,
            _ => arm_factor - s2,
        };
        let c = Mat2::new(
            -k * i_ss,
            2.0 * k * s2 * arm_minus_s2,
            -2.0 * k * s2 * s2,
            -k * i_cc + arm_factor * big_r * vm,
        );
        (c, Vec2::new(um, vm))
    }
}

/// The clamp constants of the exact field for unit per-unit-thickness loads.
fn field_constants(big_r: Real, z: Real, alpha: Real, e: Real, mu: Real) -> Field {
    let z2 = z * z;
    let one_m_z2_sq = (1.0 - z2) * (1.0 - z2);
    let n = n_of_z(z);
    let inv_n = 1.0 / n;
    // At r0 (ℓ = 0): A r0² = 1/(8n), B/r0² = −(1−z²)²/(8n), D = −(1+z²)/(2n).
    let ar2 = inv_n / 8.0;
    let br2 = -one_m_z2_sq * inv_n / 8.0;
    let d = -(1.0 + z2) * inv_n / 2.0;
    let p0 = (1.0 - 3.0 * mu) * ar2 + (1.0 + mu) * br2;
    let q0 = (5.0 + mu) * ar2 + (1.0 + mu) * br2;
    // Q0' = 2(5+μ)A r0 − 2(1+μ)B/r0³ − (1−μ)D/r0.
    let q0p = (2.0 * (5.0 + mu) * ar2 - 2.0 * (1.0 + mu) * br2 - (1.0 - mu) * d) / big_r;
    let s_big = p0 + q0 - (1.0 + mu) * d;
    let (sa, ca) = alpha.sin_cos();
    let h1 = ca * q0p / e;
    let k1 = -(p0 * sa * sa - q0 * ca * ca + (1.0 + mu) * d * ca * ca) / e - h1 * big_r * ca;
    let l1 = (2.0 * d * alpha - s_big * sa * ca) / e + h1 * big_r * sa;
    let h2 = sa * q0p / e;
    let k2 = (2.0 * d * alpha + s_big * sa * ca) / e - h2 * big_r * ca;
    let l2 = (p0 * ca * ca - q0 * sa * sa + (1.0 + mu) * d * sa * sa) / e + h2 * big_r * sa;
    // Pure bending per unit M: N' = 16 R⁴ m1 m2.
    let m12 = m1_of_z(z) * m2_of_z(z);
    let atanh_z = z.atanh();
    let am = -one_m_z2_sq * atanh_z / (2.0 * m12);
    let bm = -z / (2.0 * big_r * big_r * m12);
    let cm = (4.0 * z + 2.0 * (1.0 + z) * (1.0 + z) * z.ln_1p()
        - 2.0 * (1.0 - z) * (1.0 - z) * (-z).ln_1p())
        / (16.0 * big_r * big_r * m12);
    let u_p0 =
        (-(1.0 + mu) * am / big_r - (1.0 + mu) * bm * big_r + 2.0 * (1.0 - mu) * cm * big_r) / e;
    let hm = -4.0 * bm * alpha / e;
    let km = -u_p0 * sa;
    let lm = -u_p0 * ca;
    // γ(r0, α) = 2(1+μ)/E · (F1 cosα + F2 sinα) z²(4−z²)/(4 n R).
    let g = 2.0 * (1.0 + mu) / e * z2 * (4.0 - z2) * inv_n / (4.0 * big_r);
    Field {
        inv_n,
        d,
        k1,
        l1,
        h1,
        k2,
        l2,
        h2,
        am,
        bm,
        cm,
        km,
        lm,
        hm,
        gamma1: g * ca,
        gamma2: g * sa,
        m_stress: 1.0 / (4.0 * big_r * big_r * m12),
        atanh_z,
    }
}
