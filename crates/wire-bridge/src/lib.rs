//! # wire-bridge
//!
//! The one place where the physics (`deform-core`) meets the wire (`shm-protocol`): the two
//! crates know nothing of each other, and every process (haptic-server, mesh-worker, deform)
//! converts through this crate, so a conversion is written once.
//!
//! - [`faults`]: the layout of the `faults` word of the `anchors`, `device` and `telemetry`
//!   payloads, and a decoder that names each bit.
//! - [`region`]: contact regions between `deform_core::model::RegionReport` and
//!   `shm_protocol::ContactRegion`, and the contact dent the surface interpolation draws.
//! - [`snapshot`]: the scene snapshot from the loaded object, and its typed interpolation
//!   section back to `InterpParameters` (the worker follows it).
//! - [`clock`]: `CLOCK_MONOTONIC` in nanoseconds, the time base of every header.
#![forbid(unsafe_code)]
#![deny(unused_results)]

use deform_core::scene::{MAX_SCENE_ANCHORS, MAX_SCENE_TOOLS};
use shm_protocol::{MAX_ANCHORS, MAX_CONTACTS, MAX_TOOLS};

// Every scene the parser accepts fits on the wire: the scene limits and the payload capacities
// are tied here, at compile time, not by a comment.
const _: () = assert!(MAX_SCENE_ANCHORS as usize <= MAX_ANCHORS);
const _: () = assert!(MAX_SCENE_TOOLS <= MAX_TOOLS);
// `Scene::contact_capacity` is two regions per tool with `multi_contact`.
const _: () = assert!(2 * MAX_SCENE_TOOLS <= MAX_CONTACTS);

pub mod clock;
pub mod faults;
pub mod region;
pub mod snapshot;
