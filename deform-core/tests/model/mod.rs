//! Skeleton-model tests: meshes, anchors, contact, skeleton, distribution, interpolation.
mod mesh;
mod contact;
mod force;
mod skeleton;
mod anchors;
mod interp;
// The spec names this file tests/model/model.rs (the model API's tests).
#[allow(clippy::module_inception)]
mod model;
