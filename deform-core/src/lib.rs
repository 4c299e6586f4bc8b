//! # deform-core
//!
//! The physics and geometry of beam-skeleton global deformation for haptic interaction
//! (Luo & Xiao 2007 straight beams; Cui, Xiao & Song circular beams). Pure functions and
//! reusable `…Workspace` scratch: no I/O beyond parsing a file it is asked to parse, no
//! threads, no IPC, no clocks.
//!
//! Units are SI throughout: metres, newtons, pascals, radians.
//!
//! - [`beam`]: the elasticity kernel - the exact plane-elasticity circular cantilever, its
//!   thin (Castigliano) counterpart, and the straight Euler-Bernoulli / Timoshenko cantilever.
#![forbid(unsafe_code)]
#![deny(unused_results)]

pub mod anchors;
pub mod beam;
pub mod contact;
pub mod force;
pub mod interp;
pub mod io;
pub mod math;
pub mod mesh;
pub mod model;
pub mod physical;
pub mod physics;
pub mod pipeline;
pub mod precomputed;
pub mod scene;
pub mod skeleton;
pub mod surface;
pub mod tiers;
