//! The single integration-test binary of `deform-core`: one module per area.
mod beam;
mod model;
mod scene;
