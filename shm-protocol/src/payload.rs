//! The `#[repr(C)]` payloads of every topic, their common [`Header`] and their capacities.
//!
//! ## Capacities (fixed, so a sample is one flat block of shared memory)
//!
//! ```text
//! MAX_ANCHORS  = 64  the paper's objects use 5-10 anchors per surface (S1: 5 outer + 5 inner);
//!                    64 leaves room for the anchor-count sweeps of the accuracy study while
//!                    keeping an AnchorFrame at ~5 KiB (copied once per tick).
//! MAX_CONTACTS = 16  the grasp scene forms 2-5 fingertip regions one after another; regions
//!                    accumulate in formation order, so 16 covers 3 regions per finger.
//! MAX_TOOLS    = 8   5 fingertips of a hand plus margin; one PHANTOM drives one tool.
//! ```
//!
//! A model with more anchors or regions than these capacities cannot be put on the wire; the
//! server checks this when the scene loads (not per tick).
//!
//! ## Header
//!
//! ```text
//! protocol_version u32   PROTOCOL_VERSION of the writer
//! flags            u32   FLAG_* bits (FLAG_SCRUBBED: a non-finite number was replaced by 0)
//! layout_hash      u64   FNV-1a of the payload's type name, field list, size and alignment
//! scene_hash       u64   FNV-1a of the scene snapshot blob (0 before a scene is loaded)
//! sequence         u64   per-publisher counter, starts at 0, +1 per sample
//! device_time_ns   u64   CLOCK_MONOTONIC [ns] when the device state was read
//! publish_time_ns  u64   CLOCK_MONOTONIC [ns] just before the sample was sent
//! ```
use iceoryx2::prelude::ZeroCopySend;

use crate::names::Topic;
use crate::{FNV_OFFSET, fnv1a64};

/// The wire protocol version. Bump it on every change of any payload's meaning or layout.
pub const PROTOCOL_VERSION: u32 = 1;
/// Capacity of [`AnchorFrame`]'s per-anchor arrays (see the module docs for the reason).
pub const MAX_ANCHORS: usize = 64;
/// Capacity of [`AnchorFrame::contacts`] (see the module docs for the reason).
pub const MAX_CONTACTS: usize = 16;
/// Capacity of [`DeviceFrame::tool_positions`] (see the module docs for the reason).
pub const MAX_TOOLS: usize = 8;
/// Most vertices a `mesh` sample or a scene snapshot may carry: ten times the largest mesh the
/// worker is benchmarked with (200 000 vertices). Readers refuse (and count) bigger samples
/// instead of copying them.
pub const MAX_MESH_VERTICES: usize = 2_000_000;
/// Most `f32` coordinates of a `mesh` sample: `3 * MAX_MESH_VERTICES`.
pub const MAX_MESH_FLOATS: usize = 3 * MAX_MESH_VERTICES;
/// Most bytes of a `scene` snapshot blob (a snapshot of [`MAX_MESH_VERTICES`] vertices takes
/// about 100 MB). Readers refuse (and count) bigger samples instead of copying or decoding
/// them.
pub const MAX_SCENE_BLOB_BYTES: usize = 128 * 1024 * 1024;
/// Header flag: at least one non-finite number in this sample was replaced by zero.
pub const FLAG_SCRUBBED: u32 = 1;

/// The header every payload starts with (see the module docs for the field table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.Header.v1")]
pub struct Header {
    /// [`PROTOCOL_VERSION`] of the writer.
    pub protocol_version: u32,
    /// `FLAG_*` bits.
    pub flags: u32,
    /// Layout hash of the payload type ([`WireLayout::LAYOUT_HASH`]).
    pub layout_hash: u64,
    /// FNV-1a hash of the scene snapshot blob; 0 when no scene is loaded.
    pub scene_hash: u64,
    /// Per-publisher sequence number, from 0.
    pub sequence: u64,
    /// `CLOCK_MONOTONIC` time \[ns\] at which the device state behind this sample was read.
    pub device_time_ns: u64,
    /// `CLOCK_MONOTONIC` time \[ns\] just before the sample was sent.
    pub publish_time_ns: u64,
}

impl Header {
    /// A header for payload type `P` with the given scene hash, sequence 0 and zero times.
    pub fn for_payload<P: WireLayout>(scene_hash: u64) -> Self {
        Self {
            protocol_version: P::PROTOCOL_VERSION,
            flags: 0,
            layout_hash: P::LAYOUT_HASH,
            scene_hash,
            sequence: 0,
            device_time_ns: 0,
            publish_time_ns: 0,
        }
    }

    /// Checks that this header was written for payload type `P` of this protocol version and,
    /// when `scene_hash` is `Some`, for that scene.
    ///
    /// # Errors
    ///
    /// See [`HeaderCheckError`]'s variants.
    ///
    /// # Example
    ///
    /// ```
    /// use shm_protocol::{AnchorFrame, Header, HeaderCheckError};
    /// let h = Header::for_payload::<AnchorFrame>(7);
    /// assert_eq!(h.check::<AnchorFrame>(Some(7)), Ok(()));
    /// assert_eq!(
    ///     h.check::<AnchorFrame>(Some(8)),
    ///     Err(HeaderCheckError::SceneMismatch { expected: 8, found: 7 })
    /// );
    /// ```
    pub fn check<P: WireLayout>(&self, scene_hash: Option<u64>) -> Result<(), HeaderCheckError> {
        if self.protocol_version != P::PROTOCOL_VERSION {
            return Err(HeaderCheckError::VersionMismatch {
                expected: P::PROTOCOL_VERSION,
                found: self.protocol_version,
            });
        }
        if self.layout_hash != P::LAYOUT_HASH {
            return Err(HeaderCheckError::LayoutMismatch {
                expected: P::LAYOUT_HASH,
                found: self.layout_hash,
            });
        }
        if let Some(expected) = scene_hash
            && expected != self.scene_hash
        {
            return Err(HeaderCheckError::SceneMismatch {
                expected,
                found: self.scene_hash,
            });
        }
        Ok(())
    }
}

/// Why a sample's [`Header`] was rejected by [`Header::check`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum HeaderCheckError {
    /// The writer speaks another protocol version. Fix: run server, worker and CLI from the
    /// same build.
    #[error(
        "protocol version mismatch: this reader speaks v{expected}, the sample is v{found}; run all processes from the same build"
    )]
    VersionMismatch {
        /// Our version.
        expected: u32,
        /// The sample's version.
        found: u32,
    },
    /// Same version but another payload layout (a build with changed capacities or fields).
    /// Fix: rebuild every process from the same source.
    #[error(
        "payload layout mismatch: expected layout {expected:#018x}, found {found:#018x}; rebuild every process from the same source"
    )]
    LayoutMismatch {
        /// Our layout hash.
        expected: u64,
        /// The sample's layout hash.
        found: u64,
    },
    /// The sample belongs to another scene than the one this reader loaded. Fix: reload the
    /// scene snapshot from the `scene` topic.
    #[error(
        "scene mismatch: this reader loaded scene {expected:#018x}, the sample is for {found:#018x}; reload the scene snapshot"
    )]
    SceneMismatch {
        /// The scene hash the reader expected.
        expected: u64,
        /// The sample's scene hash.
        found: u64,
    },
}

/// What the create/open helpers need to know about a wire type: its topic, its iceoryx2
/// type name and its layout hash.
pub trait WireLayout: core::fmt::Debug + ZeroCopySend + Copy + 'static {
    /// The topic this type is carried on.
    const TOPIC: Topic;
    /// The iceoryx2 type name (identical to the `#[type_name]` attribute of the type).
    const TYPE_NAME: &'static str;
    /// A description of the fields, part of the layout hash.
    const FIELDS: &'static str;
    /// The protocol version this type belongs to.
    const PROTOCOL_VERSION: u32 = PROTOCOL_VERSION;
    /// FNV-1a over type name, field description, size and alignment.
    const LAYOUT_HASH: u64 = layout_hash(
        Self::TYPE_NAME,
        Self::FIELDS,
        core::mem::size_of::<Self>(),
        core::mem::align_of::<Self>(),
    );
}

/// A fixed-size payload with a [`Header`] first.
pub trait WirePayload: WireLayout {
    /// The header.
    fn header(&self) -> &Header;
    /// The header, mutable.
    fn header_mut(&mut self) -> &mut Header;
    /// Replaces every non-finite number by zero; returns how many were replaced and sets
    /// [`FLAG_SCRUBBED`] in the header when any was.
    fn scrub(&mut self) -> usize;
}

/// The layout hash of a type from its name, field list, size and alignment.
pub const fn layout_hash(type_name: &str, fields: &str, size: usize, align: usize) -> u64 {
    let h = fnv1a64(FNV_OFFSET, type_name.as_bytes());
    let h = fnv1a64(h, fields.as_bytes());
    let h = fnv1a64(h, &(size as u64).to_le_bytes());
    fnv1a64(h, &(align as u64).to_le_bytes())
}

fn scrub_slice(xs: &mut [f64]) -> usize {
    let mut n = 0;
    for x in xs {
        if !x.is_finite() {
            *x = 0.0;
            n += 1;
        }
    }
    n
}

fn mark(header: &mut Header, n: usize) -> usize {
    if n > 0 {
        header.flags |= FLAG_SCRUBBED;
    }
    n
}

/// One contact region as reported by the model, in formation order.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.ContactRegion.v1")]
pub struct ContactRegion {
    /// Region id, unique while the region lives.
    pub id: u32,
    /// Index of the tool that made the region.
    pub tool: u16,
    /// 1 when the skeleton of this region was (re)built this tick, else 0.
    pub rebuilt: u8,
    /// Reserved, 0.
    pub reserved: u8,
    /// Equivalent contact point P \[m\].
    pub point: [f64; 3],
    /// Outward surface normal at P (unit).
    pub normal: [f64; 3],
    /// Penetration depth d \[m\], >= 0.
    pub depth: f64,
    /// Contact area \[m^2\].
    pub area: f64,
    /// Contact radius a_c \[m\].
    pub radius: f64,
    /// Force exerted ON the object by the tool at this region \[N\].
    pub force: [f64; 3],
}

/// The `anchors` topic: the skeleton state of one servo tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.AnchorFrame.v1")]
pub struct AnchorFrame {
    /// Common header.
    pub header: Header,
    /// Number of valid entries in `displacement` and `force`.
    pub anchor_count: u32,
    /// Number of valid entries in `contacts`.
    pub contact_count: u32,
    /// The model's fault bits of this tick (server-defined; 0 = none).
    pub faults: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// Total displacement of each anchor \[m\].
    pub displacement: [[f64; 3]; MAX_ANCHORS],
    /// Beam force at each anchor, summed over regions \[N\].
    pub force: [[f64; 3]; MAX_ANCHORS],
    /// Active contact regions in formation order.
    pub contacts: [ContactRegion; MAX_CONTACTS],
}

impl Default for AnchorFrame {
    fn default() -> Self {
        Self {
            header: Header::for_payload::<Self>(0),
            anchor_count: 0,
            contact_count: 0,
            faults: 0,
            reserved: 0,
            displacement: [[0.0; 3]; MAX_ANCHORS],
            force: [[0.0; 3]; MAX_ANCHORS],
            contacts: [ContactRegion::default(); MAX_CONTACTS],
        }
    }
}

impl WireLayout for AnchorFrame {
    const TOPIC: Topic = Topic::Anchors;
    const TYPE_NAME: &'static str = "beamskel.AnchorFrame.v1";
    const FIELDS: &'static str = "header:Header;anchor_count:u32;contact_count:u32;faults:u32;\
        reserved:u32;displacement:[[f64;3];MAX_ANCHORS];force:[[f64;3];MAX_ANCHORS];\
        contacts:[ContactRegion{id:u32,tool:u16,rebuilt:u8,reserved:u8,point:[f64;3],\
        normal:[f64;3],depth:f64,area:f64,radius:f64,force:[f64;3]};MAX_CONTACTS]";
}

impl WirePayload for AnchorFrame {
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn scrub(&mut self) -> usize {
        let mut n = scrub_slice(self.displacement.as_flattened_mut());
        n += scrub_slice(self.force.as_flattened_mut());
        for c in &mut self.contacts {
            n += scrub_slice(&mut c.point);
            n += scrub_slice(&mut c.normal);
            n += scrub_slice(&mut c.force);
            let mut s = [c.depth, c.area, c.radius];
            n += scrub_slice(&mut s);
            [c.depth, c.area, c.radius] = s;
        }
        mark(&mut self.header, n)
    }
}

/// The `device` topic: the device state read this tick and the command written.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.DeviceFrame.v1")]
pub struct DeviceFrame {
    /// Common header.
    pub header: Header,
    /// Number of valid entries in `tool_positions`.
    pub tool_count: u32,
    /// Button bits as reported by the device (bit i = button i pressed).
    pub buttons: u32,
    /// 1 when force output is enabled, else 0.
    pub forces_enabled: u32,
    /// The device fault bits of this tick (server-defined; 0 = none).
    pub faults: u32,
    /// Device end-effector position in the world frame \[m\].
    pub position: [f64; 3],
    /// Device end-effector orientation, unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Estimated end-effector velocity \[m/s\].
    pub velocity: [f64; 3],
    /// Force written to the device this tick, after the limiter \[N\].
    pub commanded_force: [f64; 3],
    /// Torque written to the device this tick, after the limiter \[N·m\] (0 on 3-output devices).
    pub commanded_torque: [f64; 3],
    /// Positions of the tools (fingertips) driven by the device \[m\].
    pub tool_positions: [[f64; 3]; MAX_TOOLS],
}

impl Default for DeviceFrame {
    fn default() -> Self {
        Self {
            header: Header::for_payload::<Self>(0),
            tool_count: 0,
            buttons: 0,
            forces_enabled: 0,
            faults: 0,
            position: [0.0; 3],
            orientation: [0.0, 0.0, 0.0, 1.0],
            velocity: [0.0; 3],
            commanded_force: [0.0; 3],
            commanded_torque: [0.0; 3],
            tool_positions: [[0.0; 3]; MAX_TOOLS],
        }
    }
}

impl WireLayout for DeviceFrame {
    const TOPIC: Topic = Topic::Device;
    const TYPE_NAME: &'static str = "beamskel.DeviceFrame.v1";
    const FIELDS: &'static str = "header:Header;tool_count:u32;buttons:u32;forces_enabled:u32;\
        faults:u32;position:[f64;3];orientation:[f64;4];velocity:[f64;3];\
        commanded_force:[f64;3];commanded_torque:[f64;3];tool_positions:[[f64;3];MAX_TOOLS]";
}

impl WirePayload for DeviceFrame {
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn scrub(&mut self) -> usize {
        let mut n = scrub_slice(&mut self.position);
        n += scrub_slice(&mut self.orientation);
        n += scrub_slice(&mut self.velocity);
        n += scrub_slice(&mut self.commanded_force);
        n += scrub_slice(&mut self.commanded_torque);
        n += scrub_slice(self.tool_positions.as_flattened_mut());
        mark(&mut self.header, n)
    }
}

/// Number of buckets of the lateness histogram carried in [`TelemetryFrame`].
///
/// ```text
/// bucket i (i = 8*o + s, o = octave 0..16, s = sub-bucket 0..7) holds values up to
///   upper(i) = (9 + s) * 2^o * 125 ns
/// i.e. 1.125 us, 1.25 us, ..., 2 us, 2.25 us, ..., 131 ms with 12.5 % resolution;
/// bucket 0 also holds everything below 1.125 us, the last bucket everything above.
/// ```
pub const HISTOGRAM_BUCKETS: usize = 136;

/// Upper edge \[ns\] of histogram bucket `i` (see [`HISTOGRAM_BUCKETS`]); `u64::MAX` past the end.
///
/// # Example
///
/// ```
/// use shm_protocol::histogram_bucket_upper_ns;
/// assert_eq!(histogram_bucket_upper_ns(0), 1125);
/// assert_eq!(histogram_bucket_upper_ns(7), 2000);
/// assert_eq!(histogram_bucket_upper_ns(8), 2250);
/// assert_eq!(histogram_bucket_upper_ns(1000), u64::MAX);
/// ```
pub const fn histogram_bucket_upper_ns(i: usize) -> u64 {
    if i >= HISTOGRAM_BUCKETS {
        return u64::MAX;
    }
    let octave = (i / 8) as u32;
    let sub = (i % 8) as u64;
    ((9 + sub) << octave) * 125
}

/// The `telemetry` topic: loop statistics since start, published at 10 Hz by a non-RT thread.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.TelemetryFrame.v1")]
pub struct TelemetryFrame {
    /// Common header (`device_time_ns` = time of the newest tick counted).
    pub header: Header,
    /// Ticks run since start.
    pub ticks: u64,
    /// Ticks that missed their deadline by more than one period.
    pub overruns: u64,
    /// Ticks with any fault bit set.
    pub fault_ticks: u64,
    /// OR of every fault bit seen since start.
    pub fault_bits: u32,
    /// Real-time setup granted: bit 0 SCHED_FIFO, bit 1 mlockall, bit 2 CPU affinity.
    pub rt_granted: u32,
    /// Configured tick rate \[Hz\].
    pub rate_hz: f64,
    /// Achieved tick rate since start \[Hz\].
    pub achieved_rate_hz: f64,
    /// Largest force magnitude written to the device \[N\].
    pub max_force_n: f64,
    /// Lateness (wake-up minus deadline) p50, p99, p99.9, max \[ns\] (bucket upper edges).
    pub lateness_ns: [u64; 4],
    /// Period (tick start minus previous tick start) p50, p99, p99.9, max \[ns\].
    pub period_ns: [u64; 4],
    /// Lateness histogram counts since start (see [`HISTOGRAM_BUCKETS`]).
    pub lateness_buckets: [u64; HISTOGRAM_BUCKETS],
}

impl Default for TelemetryFrame {
    fn default() -> Self {
        Self {
            header: Header::for_payload::<Self>(0),
            ticks: 0,
            overruns: 0,
            fault_ticks: 0,
            fault_bits: 0,
            rt_granted: 0,
            rate_hz: 0.0,
            achieved_rate_hz: 0.0,
            max_force_n: 0.0,
            lateness_ns: [0; 4],
            period_ns: [0; 4],
            lateness_buckets: [0; HISTOGRAM_BUCKETS],
        }
    }
}

impl WireLayout for TelemetryFrame {
    const TOPIC: Topic = Topic::Telemetry;
    const TYPE_NAME: &'static str = "beamskel.TelemetryFrame.v1";
    const FIELDS: &'static str = "header:Header;ticks:u64;overruns:u64;fault_ticks:u64;\
        fault_bits:u32;rt_granted:u32;rate_hz:f64;achieved_rate_hz:f64;max_force_n:f64;\
        lateness_ns:[u64;4];period_ns:[u64;4];lateness_buckets:[u64;HISTOGRAM_BUCKETS]";
}

impl WirePayload for TelemetryFrame {
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn scrub(&mut self) -> usize {
        let mut s = [self.rate_hz, self.achieved_rate_hz, self.max_force_n];
        let n = scrub_slice(&mut s);
        [self.rate_hz, self.achieved_rate_hz, self.max_force_n] = s;
        mark(&mut self.header, n)
    }
}

/// User header of the `scene` topic; the payload is the bincode [`SceneSnapshot`](crate::SceneSnapshot) blob.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.SceneHeader.v1")]
pub struct SceneHeader {
    /// Common header; `scene_hash` = FNV-1a of the blob.
    pub header: Header,
    /// Length of the blob \[bytes\].
    pub blob_len: u64,
}

impl WireLayout for SceneHeader {
    const TOPIC: Topic = Topic::Scene;
    const TYPE_NAME: &'static str = "beamskel.SceneHeader.v1";
    const FIELDS: &'static str = "header:Header;blob_len:u64;payload:[u8]";
}

/// User header of the `mesh` topic; the payload is `3 * vertex_count` `f32` coordinates \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.MeshHeader.v1")]
pub struct MeshHeader {
    /// Common header; `device_time_ns` = device time of the anchor frame the mesh came from.
    pub header: Header,
    /// Number of vertices (the payload holds 3 x this many `f32`).
    pub vertex_count: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// Sequence number of the anchor frame this mesh was interpolated from.
    pub anchor_sequence: u64,
}

impl WireLayout for MeshHeader {
    const TOPIC: Topic = Topic::Mesh;
    const TYPE_NAME: &'static str = "beamskel.MeshHeader.v1";
    const FIELDS: &'static str =
        "header:Header;vertex_count:u32;reserved:u32;anchor_sequence:u64;payload:[f32]";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scrub_replaces_non_finite_and_flags_header() {
        let mut f = AnchorFrame::default();
        f.displacement[3][1] = f64::NAN;
        f.force[0][0] = f64::INFINITY;
        f.contacts[2].depth = f64::NEG_INFINITY;
        f.displacement[1][2] = 0.25;
        assert_eq!(f.scrub(), 3);
        assert_eq!(f.displacement[3][1], 0.0);
        assert_eq!(f.force[0][0], 0.0);
        assert_eq!(f.contacts[2].depth, 0.0);
        assert_eq!(f.displacement[1][2], 0.25);
        assert_eq!(f.header.flags & FLAG_SCRUBBED, FLAG_SCRUBBED);
        let mut clean = AnchorFrame::default();
        assert_eq!(clean.scrub(), 0);
        assert_eq!(clean.header.flags, 0);
    }

    #[test]
    fn layout_hashes_differ_between_types() {
        let hs = [
            AnchorFrame::LAYOUT_HASH,
            DeviceFrame::LAYOUT_HASH,
            TelemetryFrame::LAYOUT_HASH,
            SceneHeader::LAYOUT_HASH,
            MeshHeader::LAYOUT_HASH,
        ];
        for i in 0..hs.len() {
            for j in i + 1..hs.len() {
                assert_ne!(hs[i], hs[j]);
            }
        }
    }

    #[test]
    fn histogram_edges_increase_strictly() {
        for i in 1..HISTOGRAM_BUCKETS {
            assert!(histogram_bucket_upper_ns(i) > histogram_bucket_upper_ns(i - 1));
        }
        // last edge: (9 + 7) << 16 * 125 ns = 131.072 ms
        assert_eq!(
            histogram_bucket_upper_ns(HISTOGRAM_BUCKETS - 1),
            131_072_000
        );
    }

    #[test]
    fn header_check_rejects_other_version() {
        let mut h = Header::for_payload::<DeviceFrame>(0);
        h.protocol_version = PROTOCOL_VERSION + 1;
        assert!(matches!(
            h.check::<DeviceFrame>(None),
            Err(HeaderCheckError::VersionMismatch { .. })
        ));
        let h = Header::for_payload::<AnchorFrame>(0);
        assert!(matches!(
            h.check::<DeviceFrame>(None),
            Err(HeaderCheckError::LayoutMismatch { .. })
        ));
    }
}
