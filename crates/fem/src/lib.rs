//! A converged finite-element reference for the scene's own elastic object.
//!
//! # Model
//!
//! Linear elasticity, small strain, isotropic, static, no body force, SI units throughout
//! (m, N, Pa). Find the displacement `u` with
//!
//! ```text
//! div σ = 0 in Ω,   σ = λ tr(ε) I + 2 μ ε,   ε = ½ (∇u + ∇u^T),
//! λ = E ν / ((1 + ν)(1 - 2ν)),   μ = E / (2 (1 + ν)),
//! u = 0 on the support Γ_D,   σ n = t on the loaded patch,   σ n = 0 elsewhere,
//! ```
//!
//! whose weak form `∫ ε(v) : σ(u) dV = ∫ v · t dA` is discretised with quadratic tetrahedra
//! (Tet10) on meshes that follow the curved surfaces: every node, vertex or mid-edge, is placed
//! by the object's exact parametric map, so the isoparametric elements reproduce the walls,
//! holes and support edges to third order (Hughes, *The Finite Element Method*, ch. 3;
//! Zienkiewicz, Taylor & Zhu, *The Finite Element Method: Its Basis and Fundamentals*, ch. 6).
//! Stiffness: the 4-point degree-2 rule; tractions: the 6-point degree-4 triangle rule on the
//! curved Tri6 faces. The stiffness is solved by `faer`'s sparse Cholesky (AMD ordering),
//! kept, so every further load costs one forward/back substitution.
//!
//! # Frame and sign conventions
//!
//! The scene's frame (`deform_core::mesh::generators`: z up, object bottom at `z = 0`). The
//! support: every boundary node within `support.bottom_height_m` of the lowest point is clamped
//! (all three components zero). `n` is the outward unit normal of the exact surface at the load
//! point; depths are along `-n` (into the object). `reaction_n` is the force the load applies
//! *to the object* (a press from above has `reaction_n[2] < 0`); `load_point_u` the displacement
//! of the load point.
//!
//! # Loads
//!
//! - [`Load::Force`]: the total force as a uniform traction over the surface within the patch
//!   radius (integrated on sub-divided faces, normalised so the resultant is exact).
//! - [`Load::Indent`]: a rigid flat frictionless punch: `n · u_j = -depth` at every boundary node
//!   of the patch, tangential motion free (Lagrange multipliers on the kept factorisation).
//! - [`Load::Sphere`]: frictionless contact of a rigid sphere (node-to-rigid-sphere gaps
//!   `|x_j + u_j - c| - R >= 0`, linearised along `(x_j - c)/|x_j - c|`), the contact
//!   conditions solved exactly by the Lawson-Hanson active-set method on the Schur complement.
//!   Hertz (Johnson, *Contact Mechanics*, §4.2): `F = (4/3) E* R^½ δ^{3/2}`,
//!   `a = (R δ)^½`, `1/E* = (1 - ν²)/E` for a rigid sphere.
//!
//! # Verification (`tests/`)
//!
//! A patch test (a linear field reproduced to round-off on a distorted curved Tet10 mesh);
//! Lamé's thick-walled cylinder under internal pressure (Timoshenko & Goodier, *Theory of
//! Elasticity*, §28) with the observed order of convergence asserted in a band; a cantilever
//! against Timoshenko beam theory; Hertz contact of a sphere on a large block; equilibrium
//! (support reactions balance the load to round-off). `docs/fem.md` has the measured numbers.
//!
//! # Example
//!
//! ```no_run
//! use deform_core::scene::Scene;
//! use fem::{Load, Model};
//! let scene = Scene::load("scenes/ring.toml").unwrap();
//! let model = Model::graded(&scene, 1, Some([0.0, 0.0, 0.14])).unwrap();
//! let sol = model
//!     .solve(&Load::Sphere { at: [0.0, 0.0, 0.14], radius: 0.01, depth: 0.001 })
//!     .unwrap();
//! println!("force on the ring {:?} N", sol.reaction_n);
//! ```

// Index loops mirror the formulas (K_{ai,bj}, Tet10 node tables); negated comparisons reject
// NaN on purpose (`!(x > 0.0)` is true for NaN).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod element;
pub mod error;
pub mod geometry;
pub mod grid;
pub mod mesh;
pub mod model;
pub mod precompute;
pub mod solver;
pub mod study;

pub use error::FemError;
pub use geometry::{Geometry, LEVEL_RATIO, Sizing, SurfacePoint};
pub use mesh::Mesh;
pub use model::{BuildStats, ContactInfo, DEFAULT_PATCH_RADIUS, Load, Material, Model, Solution};
pub use study::{
    Convergence, Estimate, LevelResult, Progress, ProgressFn, QueryResult, StudyOptions, converge,
    observed_order, run_level,
};
