//! Typed errors of the reference.

/// Why a finite-element model or study could not be built or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FemError {
    /// The scene's object has no exact parametric geometry (`kind = "mesh"`). Fix: use one of
    /// the parametric objects.
    #[error("object kind `{kind}` is not supported by the finite-element reference: {detail}")]
    UnsupportedObject {
        /// The object kind as the scene spells it.
        kind: &'static str,
        /// What is and is not supported.
        detail: String,
    },
    /// The object's dimensions are out of range.
    #[error("invalid geometry: {detail}")]
    InvalidGeometry {
        /// What is wrong.
        detail: String,
    },
    /// The material is out of range (E > 0, -1 < nu < 0.5).
    #[error("invalid material: {detail}")]
    InvalidMaterial {
        /// What is wrong.
        detail: String,
    },
    /// An element's Jacobian determinant is not positive at a quadrature point (a mesher bug or
    /// a map that folds).
    #[error("element {element} is inverted or degenerate (Jacobian determinant {det:e})")]
    InvertedElement {
        /// Element index.
        element: usize,
        /// The determinant found.
        det: f64,
    },
    /// A load parameter is out of range.
    #[error("invalid load: {detail}")]
    InvalidLoad {
        /// What is wrong.
        detail: String,
    },
    /// Nothing holds the object (no node within the support height), so the stiffness is
    /// singular.
    #[error("no support: {detail}")]
    NoSupport {
        /// What was looked for.
        detail: String,
    },
    /// The sparse Cholesky factorisation failed (matrix not positive definite: usually an
    /// unsupported object).
    #[error("sparse Cholesky factorisation failed: {detail}")]
    Factorisation {
        /// faer's message.
        detail: String,
    },
    /// The contact active set did not settle.
    #[error("contact did not converge: {detail}")]
    Contact {
        /// What happened.
        detail: String,
    },
    /// A study option is out of range.
    #[error("invalid study options: {detail}")]
    InvalidOptions {
        /// What is wrong.
        detail: String,
    },
}
