//! The elasticity kernel: circular (curved) and straight cantilevers.
//!
//! Each beam of the skeleton is a cantilever clamped at an anchor A and loaded at the contact
//! point P. This module gives its end compliance (displacement per end load) and stiffness;
//! the skeleton (elsewhere) rotates them into the world frame and distributes the force.
//!
//! - [`curved`]: the exact plane-elasticity circular cantilever (Cui, Xiao & Song §III, the
//!   Timoshenko & Goodier / Golovin solution, corrected and completed in
//!   docs/model.md §4) and the thin curved beam (Castigliano, bending only) with the
//!   same conventions ([`CurvedModel`]). \[paper + classical\]
//! - [`straight`]: the Euler-Bernoulli cantilever with optional Timoshenko shear and axial
//!   terms (Luo & Xiao 2007, docs/model.md §5). \[L&X via paper + classical\]
//!
//! # Model and equations
//!
//! Linear elastic, isotropic ([`Material`]: E, μ, plane stress or strain), small strain and
//! small displacement. Curved bar a ≤ r ≤ b, 0 ≤ θ ≤ α, loaded end θ = 0, clamp θ = α,
//! parametrised by R = r0 = (a+b)/2 and h = b − a (never by (a, b)), z = h/(2R):
//!
//! ```text
//! tip (r0, 0):  (u, v) = C (F1, F2) + c_M M            C [m/N], c_M [m/(N·m)]
//! exact:  N = 4R² n(z), n(z) = (1+z²) atanh z − z;  N' = 16 R⁴ m1(z) m2(z)
//!         e.g. F1: E' u t_z = F1/(4n) · [ −(2α − sin2α) Y − 2(1−κ) α s ]
//! thin:   C from the bending energy ∫ m²/(2EI) R dφ,  EI = E' t_z h³/12
//! arm:    tangential force at radius ρ = F2 field (line through O) + couple M = −ρ F2
//! straight: K = (1/c_t)(I − e eᵀ) [+ (EA/L) e eᵀ],  c_t = L³/(3EI) [+ L/(κGA)]
//! ```
//!
//! The full equation sets are in the [`curved`] and [`straight`] module docs.
//!
//! # Units and sign conventions
//!
//! SI: m, N, Pa, rad. Curved (docs/model.md §4.1): u radial, positive away from the centre O;
//! v tangential, positive towards the clamp; F1 > 0 pushes the tip towards O (end resultant
//! −F1 e_r); F2 > 0 acts along −e_θ; M counter-clockwise on the θ = 0 face. Loads are in N
//! over the out-of-plane thickness t_z (the 2D solution uses F/t_z). The tip displacement
//! reported by [`CurvedBeam::end_compliance`] is that of the mid-radius point (r0, 0), for
//! both models; [`CurvedBeam::load_point_compliance`] reports the point where the tangential
//! force acts ((b, 0) for arm Outer), and the work-conjugate compliance for forces along
//! (−e_r, −e_θ) is its negative ([`CurvedBeam::conjugate_compliance`]).
//!
//! # Typos of the paper corrected (docs/model.md §4.4)
//!
//! 1. ε_r1 carries (1−μ)D1/r, not D1/(r(1−μ)).
//! 2. The printed F2 strains need an overall minus sign to match the printed F2 stresses.
//! 3. Eqs. (3), (5) (u2, v2) are the displacements of −σ_2; used here with the sign that
//!    matches σ_2 (F2 > 0 along −e_θ).
//! 4. Full polar kinematics ε_θ = (u + ∂v/∂θ)/r, γ = (1/r)∂u/∂θ + ∂v/∂r − v/r (the paper
//!    prints ε_θ = ∂v/∂θ and no shear relation).
//! 5. The shear stresses τ_rθ1, τ_rθ2 (missing in the paper) are included.
//! 6. F2 of the paper acts through O; a tangential force at the contact point adds the couple
//!    −b F2 ([`TangentialArm::Outer`], the default). Without it the 2x2 map is singular at a
//!    small span (≈ 8.7° for t = 0.2; tested).
//! 7. K, L, H depend on the span α, r0 and the clamp, not on the running θ; given here.
//! 8. \[u_j, v_j\] is the (radial, tangential) displacement caused by F_j (mislabelled).
//! 9. (u_p, v_p) is kept as a vector, never summed to a "depth".
//! 10. The reported radius is r0 (the paper evaluates r = d = b).
//! 11. Plane stress and per-unit-thickness loads are made explicit.
//!
//! # Clamp choice
//!
//! [`Clamp::Radial`] (default): u = v = ∂v/∂r = 0 at (r0, α). It reproduces the exact
//! straight elasticity cantilever with the cross-section element fixed (shear term
//! 3FL/(2Gh); tested at R = 1e4 … 1e10) and has the smallest worst-case error against a fully
//! clamped FEM. [`Clamp::Axial`] (∂u/∂θ = 0, Euler-Bernoulli in the straight limit) and
//! [`Clamp::Mean`] differ by a rigid rotation δω = γ_rθ(r0, α) resp. γ/2 about the clamp.
//! The thin model has no shear and ignores the clamp variant.
//!
//! # Accuracy of the f64 evaluation (measured)
//!
//! Tip formulas: cancellation-free forms (series for n, m1, w, q at z < 0.5 and for α − sin α,
//! ∫(1−cos)² at arguments < 1; z-polynomials; log1p; (R, h) parametrisation). Against a 256-bit
//! evaluation of the textbook formulas over z ∈ \[1e-7, 0.9\], α ∈ \[1e-4, 2π − 1e-3\],
//! μ ∈ \[−0.99, 0.4999\], E ∈ \[1e-3, 1e12\] Pa, R ∈ \[1e-6, 1e8\] m, t_z ∈ \[1e-6, 1e3\] m, plane
//! stress and strain, every clamp and arm, 20 000 random cases
//! (`BEAM_MEASURE=20000 cargo test -p deform-core --release --test lib worst_case -- --nocapture`):
//!
//! | quantity | worst relative error (norm-wise) |
//! |---|---|
//! | exact 2x2 compliance C | 1.9e-14 (z = 0.85, α = 7e-4, μ = −0.84, axial clamp, arm Outer) |
//! | exact couple column c_M | 2.2e-14 (μ = −0.63, where v_M crosses zero) |
//! | thin C | 1.0e-15 |
//! | thin c_M | 8.2e-16 |
//!
//! The CI suite asserts < 1e-11 on 320 fresh random cases per model and run (the issue asks
//! for < 1e-9). The error is norm-wise: max_ij |ΔC_ij| / max_ij |C_ij|, because single
//! entries cross zero (u_F2 at α = π; v_F1 where bending and shear balance; v_M at μ ≈ −2/3),
//! where no relative error is defined. The tangential column with an arm is the F2 field plus
//! the couple −ρF2, whose leading terms (≈ 3/z³ each) cancel: its u entry is evaluated as
//! 2S₂[g − S₂Y/n] with the gap g = Y/n − Û/(16 m1 m2) formed from power series in z with the
//! cancelling z⁴ coefficient removed (z < 0.05), which keeps every column at full precision
//! for nearly flat bars too: at R = 1e4 … 1e10 m with L = 1 m, h = 0.1 m (α down to 1e-10)
//! all columns match a 1024-bit oracle to < 1e-14.
//!
//! Displacement field u(r, θ), v(r, θ): the textbook form with ℓ = ln(r/r0), the stable N and
//! N', and (R, z) internally. Its rigid-motion terms are O(F/(nE)) and cancel to the
//! displacement of a short arc, so its error grows like ε/α⁴, nearly independent of z.
//! Measured at (r0, 0) against the stable tip, worst over z ∈ \[1e-6, 0.5\], every clamp and
//! arm: 3.6e-4 at α = 1e-3, 3.5e-8 at 1e-2, 7.1e-12 at 0.1, 2.4e-15 at 1, 3.7e-16 at 3 and 6
//! (tested to 10x these). Use [`CurvedBeam::tip_displacement`] for the tip. Stresses use the
//! factored profiles (r−a)(r+a)(r−b)(r+b)/r³ and the ζ-polynomial of the hoop profile; the
//! pure-bending stresses lose ≈ (R/h)² ε.
//!
//! # Accuracy of the model (against a fully clamped FEM, docs/model.md §4.6)
//!
//! The closed form represents a point clamp. Against scikit-fem Q2 meshes with every dof of
//! the face θ = α fixed, the radial clamp is within 1.08 % (median 0.17 %) for L/h ≥ 4 and
//! 3.5 % median, 16 % worst for L/h < 4; the FEM table rows are reproduced by the tests to the
//! printed digits. Flag bars with [`CurvedBeam::slenderness`] below about 4. The thin model
//! deviates from the exact one by ≈ (3/20)(h/R)² for long bars, more for short arcs
//! (docs/model.md §4.3, reproduced by the tests).
//!
//! Reciprocity. The work-conjugate compliance needs the displacement of the point where the
//! force acts:
//!
//! * arm Mid, [`CurvedBeam::conjugate_compliance`] = −C (force and displacement at r0): exactly
//!   symmetric for the thin model; for the exact one (the point clamp is not a reciprocal
//!   support) the measured max over 205 spans in (0, 2π) of |C12 − C21|/√|C11 C22| is
//!   3.68 % at t = (b−a)/a = 0.5, 2.03 % at 0.2, 1.18 % at 0.1, 0.141 % at 0.01 (reference:
//!   ≤ 3.7 % for t ≤ 0.5). Symmetric part positive definite for every span, both models.
//! * arm Outer, [`CurvedBeam::conjugate_compliance`] = −C_P (force and displacement at
//!   the contact point (b, 0)): exactly symmetric and definite for the thin model; for the
//!   exact one, over spans with L/h ≥ 4, asymmetry ≤ 1.28 % (t = 0.5), 0.47 % (0.1),
//!   0.053 % (0.01); definite for L/h ≥ 0.5 (indefinite only below L/h ≈ 0.24).
//!   Its accuracy (the end-face offset from r0 to b is formed from the field on the face
//!   θ = 0): within 4.2e-13 of the full field at (b, 0) for α ≥ 0.1 and z ∈ [1e-7, 0.9]
//!   (measured; the field's own error dominates); for stubby bars (L/h ≲ 1) the face terms
//!   cancel and the error grows like ε/(zα) of max|C|.
//! * arm Outer with the displacement at r0 (−[`CurvedBeam::end_compliance`]) is not
//!   work-conjugate: asymmetric by 75-140 %, and for the thin model indefinite at short spans.
//!   Do not symmetrise and invert it; use the load-point form. Symmetrise (C+Cᵀ)/2 before
//!   inverting in every case.
//!
//! # Range of validity
//!
//! Linear, small strain, small displacement. With rubber (E = 3 MPa) and thin beams,
//! plausible haptic forces give tip displacements far beyond h (docs/model.md §4.5 item 9: a quarter
//! ring, h = 2.5 mm, 1 N on 10 mm gives u ≈ 2.7 m): use the results as stiffness ratios, and
//! flag displacements comparable to h. A point contact's local indentation is not modelled
//! (the beam gives the centroid motion of the tip section).

mod error;
mod material;
mod series;

pub mod curved;
pub mod straight;

pub use curved::{
    Clamp, CurvedBeam, CurvedBeamParameters, CurvedModel, EndLoad, PolarStrain, PolarStress,
    TangentialArm,
};
pub use error::BeamBuildError;
pub use material::{Material, Plane};
pub use straight::{Section, StraightBeam, StraightBeamParameters};
