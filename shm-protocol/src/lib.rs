//! # shm-protocol
//!
//! The wire between the haptic server, the mesh worker and the `deform` inspector:
//! `#[repr(C)]` zero-copy payloads over iceoryx2, service names, QoS settings and typed
//! create/open helpers. Knows nothing of the physics: it carries plain `f64` arrays and the
//! scene as bytes, and each process converts at its own boundary.
//!
//! ## Topics
//!
//! ```text
//! topic      payload                         rate           history  writer
//! anchors    AnchorFrame (fixed, 5.0 KiB)    every tick     1        servo thread
//! device     DeviceFrame (fixed)             every tick     1        servo thread
//! telemetry  TelemetryFrame (fixed)          10 Hz          1        supervisor (non-RT)
//! scene      [u8] + SceneHeader (bincode)    once at start  1        supervisor (non-RT)
//! mesh       [f32] + MeshHeader              graphics rate  1        mesh-worker
//! ```
//!
//! Every payload starts with a [`Header`]: protocol version, layout hash, scene hash,
//! sequence number and two `CLOCK_MONOTONIC` timestamps in nanoseconds.
//!
//! ## Versioning
//!
//! Three independent guards make a mismatched peer fail loudly instead of decoding garbage:
//!
//! 1. the iceoryx2 type name of every payload carries the protocol version
//!    (`beamskel.AnchorFrame.v1`), and iceoryx2 compares name, size and alignment on open;
//! 2. every service carries the attributes `beamskel.protocol` and `beamskel.layout`,
//!    which [`open`](service) requires;
//! 3. every sample's [`Header`] repeats version and layout hash ([`Header::check`]).
//!
//! ## Units and conventions
//!
//! SI throughout: metres, newtons, seconds; time stamps are `CLOCK_MONOTONIC` nanoseconds.
//! Vectors are `[x, y, z]` in the world frame, quaternions `[x, y, z, w]`. Non-finite
//! numbers never go on the wire: [`WirePayload::scrub`] replaces them by zero and the
//! header's `flags` records [`FLAG_SCRUBBED`].
#![forbid(unsafe_code)]

pub mod names;
pub mod payload;
pub mod qos;
pub mod range;
pub mod record;
pub mod scene;
pub mod service;

pub use names::{ServiceNameError, ServiceNames, Topic};
pub use payload::{
    AnchorFrame, ContactRegion, DeviceFrame, FLAG_SCRUBBED, HISTOGRAM_BUCKETS, Header,
    HeaderCheckError, MAX_ANCHORS, MAX_CONTACTS, MAX_MESH_FLOATS, MAX_MESH_VERTICES,
    MAX_SCENE_BLOB_BYTES, MAX_TOOLS, MeshHeader, PROTOCOL_VERSION, SceneHeader, TelemetryFrame,
    WirePayload, histogram_bucket_upper_ns,
};
pub use qos::Qos;
pub use scene::{
    SceneAnchor, SceneDecodeError, SceneEncodeError, SceneSnapshot, SnapshotField, SnapshotInterp,
};
pub use service::{ServiceCreateError, ServiceOpenError};

/// 64-bit FNV-1a over `bytes`, continuing from `state` (start with [`FNV_OFFSET`]).
///
/// Used for layout hashes (at compile time) and scene hashes (over the snapshot blob).
/// Not cryptographic: it detects accidental mismatches, not adversaries.
///
/// # Example
///
/// ```
/// use shm_protocol::{fnv1a64, FNV_OFFSET};
/// // Reference value of FNV-1a 64 for "a" (from the FNV specification's test vectors).
/// assert_eq!(fnv1a64(FNV_OFFSET, b"a"), 0xaf63dc4c8601ec8c);
/// // The empty input leaves the offset basis unchanged.
/// assert_eq!(fnv1a64(FNV_OFFSET, b""), FNV_OFFSET);
/// ```
pub const fn fnv1a64(state: u64, bytes: &[u8]) -> u64 {
    let mut h = state;
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}

/// The FNV-1a 64-bit offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
