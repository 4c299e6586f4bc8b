//! The single integration-test binary of `deform-core`: one module per area.
mod beam;
mod common;
mod model;
mod scene;
