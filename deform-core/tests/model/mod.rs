//! Skeleton-model tests: meshes, anchors, contact, skeleton, distribution, interpolation.
mod anchors;
mod contact;
mod force;
mod interp;
mod mesh;
mod skeleton;
// The spec names this file tests/model/model.rs (the model API's tests).
#[allow(clippy::module_inception)]
mod model;
mod physical;
mod precomputed;
