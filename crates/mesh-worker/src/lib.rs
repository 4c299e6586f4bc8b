//! # mesh-worker
//!
//! The graphics-rate process that turns the newest anchor frame into a deformed mesh.
//! (Filled by issue 5; nothing here runs yet.)
#![forbid(unsafe_code)]
