//! Skeleton-model tests: meshes, anchors, contact, skeleton, distribution, interpolation.
mod mesh;
mod contact;
mod force;
mod skeleton;
mod anchors;
mod interp;
mod model;
