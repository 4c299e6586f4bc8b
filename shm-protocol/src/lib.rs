//! # shm-protocol
//!
//! The wire between the haptic server, the mesh worker and the `deform` inspector:
//! `#[repr(C)]` zero-copy payloads over iceoryx2, service names, QoS settings and typed
//! create/open helpers. Knows nothing of the physics. (Filled by issue 4.)
