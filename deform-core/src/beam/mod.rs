//! The elasticity kernel: circular (curved) and straight cantilevers.
//!
//! (Preliminary docs; completed with measured error bounds below.)
//!
//! - [`curved`]: the exact plane-elasticity circular cantilever and its thin counterpart.
//! - [`straight`]: the Euler-Bernoulli / Timoshenko straight cantilever.
//!
//! ```text
//! see curved and straight
//! ```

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
