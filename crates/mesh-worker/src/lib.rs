//! # mesh-worker
//!
//! The graphics-rate process that turns the newest anchor frame into a deformed mesh
//! (docs/runtime.md §1). It reconstructs the scene from the `scene` topic's snapshot,
//! precomputes the interpolation weights once ([`scene::DeformedScene`]), and at graphics
//! rate interpolates every vertex from the newest `anchors` frame and publishes the result on
//! the `mesh` topic ([`worker::run`]). It survives a restarting or dead server and never
//! slows the server down (it only reads; every topic overwrites on overflow).
//!
//! ```text
//! scene topic  --(once, history 1)--> DeformedScene::new (weights: O(N_a E log V))
//! anchors topic --(1 kHz, newest)---> DeformedScene::apply (O(V k) + contacts)
//!                                      -> mesh topic: [f32; 3V] + MeshHeader
//!                                         (anchor sequence, device + publish time \[ns\])
//! ```
//!
//! Units: metres on the wire (f32 positions), nanoseconds `CLOCK_MONOTONIC` for times.
#![forbid(unsafe_code)]

pub mod cli;
/// `CLOCK_MONOTONIC` in nanoseconds: the workspace's one clock (`wire_bridge::clock`).
pub use wire_bridge::clock;
pub mod export;
pub mod scene;
pub mod serve;
#[cfg(feature = "testing")]
pub mod testing;
pub mod worker;

pub use scene::{DeformedScene, SceneRebuildError};
pub use worker::{ExportParameters, WorkerParameters, WorkerRunError, WorkerSummary, run};
