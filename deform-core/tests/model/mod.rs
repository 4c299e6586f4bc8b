//! Skeleton-model tests: meshes, anchors, contact, skeleton, distribution, interpolation.
mod anchors;
mod contact;
mod force;
mod interp;
mod mesh;
mod skeleton;
// The spec names this file tests/model/model.rs (the model API's tests).
mod issue_13_builds;
mod issue_13_contact_cost;
mod issue_16_surface_contact;
mod issue_16_sweep_and_area;
#[allow(clippy::module_inception)]
mod model;
mod physical;
mod precomputed;
