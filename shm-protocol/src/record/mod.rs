//! Session recordings: every sample of every topic with the time it was received. Written by
//! `deform record`, read by `deform replay`, `deform export-forces`, `deform info` and the
//! server's `replay` device driver (which needs only this module, not the CLI).
//!
//! Two formats, told apart by the first eight bytes ([`RecordReader`] reads both):
//!
//! ```text
//! MCAP (record version 2)     "\x89MCAP0\r\n"   written by `deform record` (McapRecordWriter):
//!                                               one channel per topic with each sample's raw
//!                                               #[repr(C)] bytes, its layout as the schema,
//!                                               JSON twins, the scene as an attachment,
//!                                               zstd chunks, a summary (mcap_format docs)
//! bincode (record version 1)  "BSKREC01"        the earlier format (RecordWriter, below);
//!                                               still read, `deform convert` rewrites it as MCAP
//! ```
//!
//! Both read into the same [`RecordEntry`] values, so a reader does not care which format it
//! got. docs/recordings.md describes the MCAP file for other tools (Foxglove Studio, the `mcap`
//! Python package).
//!
//! ## The bincode format (version 1)
//!
//! ```text
//! RecordHeader                 magic "BSKREC01", record_version, protocol_version,
//!                              layout hashes of the five payloads, prefix, scene,
//!                              start time [ns CLOCK_MONOTONIC]
//! RecordEntry, RecordEntry...  (received_ns, RecordedSample) in the order received,
//!                              each bincode-encoded back to back, until end of file
//! ```
//!
//! The fixed-size payloads are stored as plain mirrors of their `#[repr(C)]` fields (serde
//! cannot derive for the large fixed arrays), every array at full capacity, so
//! `RecordedAnchors::from(&frame).to_frame() == frame` bit for bit (also for NaN payloads,
//! which never occur on the wire because writers scrub them).
//!
//! ## Limits and damage
//!
//! The reader trusts nothing in the file:
//!
//! - the header is decoded with a byte limit ([`MAX_HEADER_BYTES`]), so a header string
//!   claiming a huge length is [`RecordReadError::BadHeader`], never an allocation (MCAP: the
//!   metadata record may take at most as many bytes);
//! - an entry may read at most [`MAX_ENTRY_BYTES`] ([`RecordReadError::EntryTooLarge`]; MCAP:
//!   any record or chunk, compressed or not);
//! - a decoded entry is checked against the wire's capacities ([`RecordEntry::validate`]: at
//!   most [`MAX_ANCHORS`] anchors, [`MAX_CONTACTS`] regions, [`MAX_TOOLS`] tools,
//!   [`HISTOGRAM_BUCKETS`] buckets, a scene blob of at most [`MAX_SCENE_BLOB_BYTES`], a mesh of
//!   at most [`MAX_MESH_FLOATS`] coordinates; MCAP: a raw message of the wrong length); a bad
//!   one is [`RecordReadError::Invalid`] and the reader goes on with the next entry;
//! - a file that ends inside an entry (the recorder was SIGKILLed, the disk filled up) is not
//!   an error: [`RecordReader::next_entry`] returns `Ok(None)` after the last complete entry
//!   (MCAP: the last message of the last complete chunk) and [`RecordReader::truncation`] says
//!   where the file was cut, so a reader can report it once and use everything before it;
//! - bytes that do not decode (not at the end of the file) are [`RecordReadError::Damaged`];
//!   the bincode reader cannot find the next entry after that and ends;
//! - MCAP: a chunk whose CRC does not match (or that does not decompress) is
//!   [`RecordReadError::DamagedRecord`] naming its byte offset and log-time span: its
//!   messages are skipped and the read goes on with the next chunk (the reader splits the
//!   file into top-level records by their lengths itself, so one bad chunk costs only its
//!   own messages); only a record of unknown opcode (lost framing) ends the read.
//!
//! ## Example
//!
//! ```
//! use shm_protocol::record::*;
//! use shm_protocol::AnchorFrame;
//! let mut f = AnchorFrame::default();
//! f.displacement[2] = [1e-3, -2e-3, 0.5e-3];
//! let header = RecordHeader::new("beamskel", "ring", 5);
//! let mut w = McapRecordWriter::new(std::io::Cursor::new(Vec::new()), &header, Default::default()).unwrap();
//! w.write(&RecordEntry { received_ns: 7, sample: RecordedSample::Anchors((&f).into()) }).unwrap();
//! let bytes = w.finish().unwrap().into_inner();
//! let mut r = RecordReader::new(bytes.as_slice()).unwrap();
//! assert_eq!(r.format(), RecordFormat::Mcap);
//! assert_eq!(r.header().scene, "ring");
//! let e = r.next_entry().unwrap().unwrap();
//! match e.sample {
//!     RecordedSample::Anchors(a) => assert_eq!(a.to_frame(), f),
//!     _ => unreachable!(),
//! }
//! assert!(r.next_entry().unwrap().is_none()); // clean end of file
//! assert!(r.truncation().is_none());
//! ```
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::payload::{
    AnchorFrame, ContactRegion, DeviceFrame, HISTOGRAM_BUCKETS, Header, MAX_ANCHORS, MAX_CONTACTS,
    MAX_MESH_FLOATS, MAX_SCENE_BLOB_BYTES, MAX_TOOLS, MeshHeader, PROTOCOL_VERSION, SceneHeader,
    TelemetryFrame, WireLayout,
};

pub mod json;
pub mod layout;
mod mcap_format;

pub use mcap_format::{
    AttachmentInfo, ChannelInfo, DamagedRecord, MCAP_MAGIC, MCAP_RECORD_VERSION, METADATA_NAME,
    McapRecordWriter, McapWriteOptions, SCENE_MEDIA_TYPE, channel_topic,
};

/// Most bytes the header may take after its magic (two names of at most a few hundred bytes;
/// the limit keeps a damaged length from allocating).
pub const MAX_HEADER_BYTES: usize = 64 * 1024;
/// Most bytes one entry may take: a scene snapshot of a few hundred thousand vertices fits
/// many times over; a damaged length that claims more stops the read instead of filling the
/// memory.
pub const MAX_ENTRY_BYTES: u64 = 256 * 1024 * 1024;

/// The file's first eight bytes (inside the bincode header).
pub const RECORD_MAGIC: [u8; 8] = *b"BSKREC01";
/// Version of the recording schema. Bump on every change of the types below.
pub const RECORD_VERSION: u32 = 1;

/// The header at the start of a recording.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordHeader {
    /// [`RECORD_MAGIC`].
    pub magic: [u8; 8],
    /// [`RECORD_VERSION`] of the writer.
    pub record_version: u32,
    /// [`PROTOCOL_VERSION`] of the writer.
    pub protocol_version: u32,
    /// Layout hashes of AnchorFrame, DeviceFrame, TelemetryFrame, SceneHeader, MeshHeader.
    pub layout_hashes: [u64; 5],
    /// Service-name prefix recorded.
    pub prefix: String,
    /// Scene name recorded.
    pub scene: String,
    /// `CLOCK_MONOTONIC` \[ns\] when recording started.
    pub started_ns: u64,
}

impl RecordHeader {
    /// A header of this build for `prefix`/`scene`, started at `started_ns`.
    pub fn new(prefix: &str, scene: &str, started_ns: u64) -> Self {
        Self {
            magic: RECORD_MAGIC,
            record_version: RECORD_VERSION,
            protocol_version: PROTOCOL_VERSION,
            layout_hashes: layout_hashes(),
            prefix: prefix.to_owned(),
            scene: scene.to_owned(),
            started_ns,
        }
    }
}

fn layout_hashes() -> [u64; 5] {
    [
        AnchorFrame::LAYOUT_HASH,
        DeviceFrame::LAYOUT_HASH,
        TelemetryFrame::LAYOUT_HASH,
        SceneHeader::LAYOUT_HASH,
        MeshHeader::LAYOUT_HASH,
    ]
}

/// [`Header`] as plain serde data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[allow(missing_docs)] // the fields are Header's, documented there
pub struct RecordedHeader {
    pub protocol_version: u32,
    pub flags: u32,
    pub layout_hash: u64,
    pub scene_hash: u64,
    pub sequence: u64,
    pub device_time_ns: u64,
    pub publish_time_ns: u64,
}

impl From<&Header> for RecordedHeader {
    fn from(h: &Header) -> Self {
        Self {
            protocol_version: h.protocol_version,
            flags: h.flags,
            layout_hash: h.layout_hash,
            scene_hash: h.scene_hash,
            sequence: h.sequence,
            device_time_ns: h.device_time_ns,
            publish_time_ns: h.publish_time_ns,
        }
    }
}

impl From<&RecordedHeader> for Header {
    fn from(h: &RecordedHeader) -> Self {
        Self {
            protocol_version: h.protocol_version,
            flags: h.flags,
            layout_hash: h.layout_hash,
            scene_hash: h.scene_hash,
            sequence: h.sequence,
            device_time_ns: h.device_time_ns,
            publish_time_ns: h.publish_time_ns,
        }
    }
}

/// [`ContactRegion`] as plain serde data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the fields are ContactRegion's, documented there
pub struct RecordedRegion {
    pub id: u32,
    pub tool: u16,
    pub rebuilt: u8,
    pub reserved: u8,
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub depth: f64,
    pub area: f64,
    pub radius: f64,
    pub force: [f64; 3],
}

impl From<&ContactRegion> for RecordedRegion {
    fn from(c: &ContactRegion) -> Self {
        Self {
            id: c.id,
            tool: c.tool,
            rebuilt: c.rebuilt,
            reserved: c.reserved,
            point: c.point,
            normal: c.normal,
            depth: c.depth,
            area: c.area,
            radius: c.radius,
            force: c.force,
        }
    }
}

impl From<&RecordedRegion> for ContactRegion {
    fn from(c: &RecordedRegion) -> Self {
        Self {
            id: c.id,
            tool: c.tool,
            rebuilt: c.rebuilt,
            reserved: c.reserved,
            point: c.point,
            normal: c.normal,
            depth: c.depth,
            area: c.area,
            radius: c.radius,
            force: c.force,
        }
    }
}

fn fill<T: Copy, const N: usize>(dst: &mut [T; N], src: &[T]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
}

/// [`AnchorFrame`] as plain serde data (arrays at full capacity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the fields are AnchorFrame's, documented there
pub struct RecordedAnchors {
    pub header: RecordedHeader,
    pub anchor_count: u32,
    pub contact_count: u32,
    pub faults: u32,
    pub reserved: u32,
    pub displacement: Vec<[f64; 3]>,
    pub force: Vec<[f64; 3]>,
    pub contacts: Vec<RecordedRegion>,
}

impl From<&AnchorFrame> for RecordedAnchors {
    fn from(f: &AnchorFrame) -> Self {
        Self {
            header: (&f.header).into(),
            anchor_count: f.anchor_count,
            contact_count: f.contact_count,
            faults: f.faults,
            reserved: f.reserved,
            displacement: f.displacement.to_vec(),
            force: f.force.to_vec(),
            contacts: f.contacts.iter().map(Into::into).collect(),
        }
    }
}

impl RecordedAnchors {
    /// The wire frame (entries beyond the capacities are dropped, missing ones are zero).
    pub fn to_frame(&self) -> AnchorFrame {
        let mut f = AnchorFrame {
            header: (&self.header).into(),
            anchor_count: self.anchor_count,
            contact_count: self.contact_count,
            faults: self.faults,
            reserved: self.reserved,
            ..AnchorFrame::default()
        };
        fill::<_, MAX_ANCHORS>(&mut f.displacement, &self.displacement);
        fill::<_, MAX_ANCHORS>(&mut f.force, &self.force);
        let c: Vec<ContactRegion> = self.contacts.iter().map(Into::into).collect();
        fill::<_, MAX_CONTACTS>(&mut f.contacts, &c);
        f
    }
}

/// [`DeviceFrame`] as plain serde data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the fields are DeviceFrame's, documented there
pub struct RecordedDevice {
    pub header: RecordedHeader,
    pub tool_count: u32,
    pub buttons: u32,
    pub forces_enabled: u32,
    pub faults: u32,
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    pub velocity: [f64; 3],
    pub commanded_force: [f64; 3],
    pub commanded_torque: [f64; 3],
    pub tool_positions: Vec<[f64; 3]>,
}

impl From<&DeviceFrame> for RecordedDevice {
    fn from(f: &DeviceFrame) -> Self {
        Self {
            header: (&f.header).into(),
            tool_count: f.tool_count,
            buttons: f.buttons,
            forces_enabled: f.forces_enabled,
            faults: f.faults,
            position: f.position,
            orientation: f.orientation,
            velocity: f.velocity,
            commanded_force: f.commanded_force,
            commanded_torque: f.commanded_torque,
            tool_positions: f.tool_positions.to_vec(),
        }
    }
}

impl RecordedDevice {
    /// The wire frame.
    pub fn to_frame(&self) -> DeviceFrame {
        let mut f = DeviceFrame {
            header: (&self.header).into(),
            tool_count: self.tool_count,
            buttons: self.buttons,
            forces_enabled: self.forces_enabled,
            faults: self.faults,
            position: self.position,
            orientation: self.orientation,
            velocity: self.velocity,
            commanded_force: self.commanded_force,
            commanded_torque: self.commanded_torque,
            ..DeviceFrame::default()
        };
        fill::<_, MAX_TOOLS>(&mut f.tool_positions, &self.tool_positions);
        f
    }
}

/// [`TelemetryFrame`] as plain serde data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the fields are TelemetryFrame's, documented there
pub struct RecordedTelemetry {
    pub header: RecordedHeader,
    pub ticks: u64,
    pub overruns: u64,
    pub fault_ticks: u64,
    pub fault_bits: u32,
    pub rt_granted: u32,
    pub rate_hz: f64,
    pub achieved_rate_hz: f64,
    pub max_force_n: f64,
    pub lateness_ns: [u64; 4],
    pub period_ns: [u64; 4],
    pub lateness_buckets: Vec<u64>,
}

impl From<&TelemetryFrame> for RecordedTelemetry {
    fn from(f: &TelemetryFrame) -> Self {
        Self {
            header: (&f.header).into(),
            ticks: f.ticks,
            overruns: f.overruns,
            fault_ticks: f.fault_ticks,
            fault_bits: f.fault_bits,
            rt_granted: f.rt_granted,
            rate_hz: f.rate_hz,
            achieved_rate_hz: f.achieved_rate_hz,
            max_force_n: f.max_force_n,
            lateness_ns: f.lateness_ns,
            period_ns: f.period_ns,
            lateness_buckets: f.lateness_buckets.to_vec(),
        }
    }
}

impl RecordedTelemetry {
    /// The wire frame.
    pub fn to_frame(&self) -> TelemetryFrame {
        let mut f = TelemetryFrame {
            header: (&self.header).into(),
            ticks: self.ticks,
            overruns: self.overruns,
            fault_ticks: self.fault_ticks,
            fault_bits: self.fault_bits,
            rt_granted: self.rt_granted,
            rate_hz: self.rate_hz,
            achieved_rate_hz: self.achieved_rate_hz,
            max_force_n: self.max_force_n,
            lateness_ns: self.lateness_ns,
            period_ns: self.period_ns,
            ..TelemetryFrame::default()
        };
        fill::<_, HISTOGRAM_BUCKETS>(&mut f.lateness_buckets, &self.lateness_buckets);
        f
    }
}

/// One recorded sample of any topic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RecordedSample {
    /// An `anchors` frame.
    Anchors(RecordedAnchors),
    /// A `device` frame.
    Device(RecordedDevice),
    /// A `telemetry` frame.
    Telemetry(RecordedTelemetry),
    /// The `scene` snapshot: its header and the bincode blob.
    Scene {
        /// The sample's header.
        header: RecordedHeader,
        /// The snapshot blob ([`SceneSnapshot::decode`](crate::SceneSnapshot::decode) it).
        blob: Vec<u8>,
    },
    /// A `mesh` sample.
    Mesh {
        /// The sample's header.
        header: RecordedHeader,
        /// [`MeshHeader::anchor_sequence`].
        anchor_sequence: u64,
        /// Deformed positions `[x0, y0, z0, ...]` \[m\].
        positions: Vec<f32>,
    },
}

impl RecordedSample {
    /// The sample's header.
    pub fn header(&self) -> &RecordedHeader {
        match self {
            RecordedSample::Anchors(a) => &a.header,
            RecordedSample::Device(d) => &d.header,
            RecordedSample::Telemetry(t) => &t.header,
            RecordedSample::Scene { header, .. } | RecordedSample::Mesh { header, .. } => header,
        }
    }

    /// The topic's name (`anchors`, `device`, ...).
    pub fn topic(&self) -> crate::Topic {
        match self {
            RecordedSample::Anchors(_) => crate::Topic::Anchors,
            RecordedSample::Device(_) => crate::Topic::Device,
            RecordedSample::Telemetry(_) => crate::Topic::Telemetry,
            RecordedSample::Scene { .. } => crate::Topic::Scene,
            RecordedSample::Mesh { .. } => crate::Topic::Mesh,
        }
    }
}

/// One entry of a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordEntry {
    /// `CLOCK_MONOTONIC` \[ns\] when the recorder received the sample.
    pub received_ns: u64,
    /// The sample.
    pub sample: RecordedSample,
}

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordWriteError {
    /// The file could not be created or written. Fix: check the path and free space.
    #[error("could not write the recording {path}: {source}")]
    Io {
        /// The file (empty for an in-memory writer).
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// bincode failed to encode (should not happen for these types). Fix: report a bug.
    #[error("could not encode a recording entry: {0}")]
    Encode(#[from] bincode::error::EncodeError),
    /// The MCAP writer refused (not an I/O error: e.g. more than 65 535 channels, which this
    /// writer never makes). Fix: report a bug.
    #[error("could not write the MCAP recording {path}: {cause}")]
    Mcap {
        /// The file (empty for an in-memory writer).
        path: PathBuf,
        /// The mcap crate's error.
        cause: String,
    },
}

impl RecordWriteError {
    /// The same error naming `path`.
    fn at(self, path: &Path) -> Self {
        match self {
            Self::Io { source, .. } => Self::Io {
                path: path.to_owned(),
                source,
            },
            Self::Mcap { cause, .. } => Self::Mcap {
                path: path.to_owned(),
                cause,
            },
            e => e,
        }
    }
}

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordReadError {
    /// The file could not be opened or read. Fix: check the path.
    #[error("could not read the recording {path}: {source}")]
    Io {
        /// The file (empty for an in-memory reader).
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file does not start with a recording header. Fix: give a file written by
    /// `deform record`.
    #[error(
        "not a beamskel recording (bad magic or header); give a file written by `deform record`"
    )]
    NotARecording,
    /// An MCAP file that was not written by `deform record` (it does not open with the
    /// `beamskel.recording` metadata). Fix: give a file written by `deform record`; other MCAP
    /// files open in Foxglove Studio or the `mcap` CLI.
    #[error(
        "an MCAP file not written by `deform record` (no beamskel.recording metadata first); give a file written by `deform record`"
    )]
    ForeignMcap,
    /// Written by another recording schema. Fix: read it with the build that wrote it.
    #[error(
        "recording schema v{found}, this reader speaks v{expected}; read it with the build that wrote it"
    )]
    VersionMismatch {
        /// Our [`RECORD_VERSION`].
        expected: u32,
        /// The file's.
        found: u32,
    },
    /// Recorded with another wire protocol or payload layout. Fix: replay it with the build
    /// that recorded it.
    #[error(
        "recorded with protocol v{found} (layouts {layouts}); this build speaks v{expected}; replay it with the build that recorded it"
    )]
    ProtocolMismatch {
        /// Our [`PROTOCOL_VERSION`].
        expected: u32,
        /// The file's.
        found: u32,
        /// Which layouts differ.
        layouts: String,
    },
    /// The file starts with the magic but the rest of the header does not decode within
    /// [`MAX_HEADER_BYTES`] (a damaged or hostile file). Fix: give a file written by
    /// `deform record`.
    #[error("the recording's header is damaged ({cause}); give a file written by `deform record`")]
    BadHeader {
        /// bincode's error.
        cause: String,
    },
    /// An entry's bytes do not decode (not at the end of the file: a cut is a
    /// [`truncation`](RecordReader::truncation), not an error). The reader cannot find the
    /// next entry after this and ends. Fix: the entries before it are fine; re-record for a
    /// complete file.
    #[error("entry {index} of the recording is damaged: {cause}")]
    Damaged {
        /// Index of the bad entry.
        index: u64,
        /// bincode's error.
        cause: String,
    },
    /// MCAP: one chunk (or another top-level record) failed its CRC or did not decompress
    /// or decode, but the records around it are intact: its messages are skipped and the
    /// reader stays usable (the next [`next_entry`](RecordReader::next_entry) reads the
    /// first message after it). `index` is the number of entries read before it. Fix: none
    /// needed to read the rest; the skipped messages are lost (re-record for a complete file).
    #[error("entry {index} of the recording is damaged: {record}")]
    DamagedRecord {
        /// Entries read before the damaged record.
        index: u64,
        /// Where and what.
        record: DamagedRecord,
    },
    /// An entry claims more than [`MAX_ENTRY_BYTES`] (a damaged length). The reader ends.
    /// Fix: the entries before it are fine; re-record for a complete file.
    #[error("entry {index} of the recording is larger than {max} bytes; the file is damaged")]
    EntryTooLarge {
        /// Index of the bad entry.
        index: u64,
        /// [`MAX_ENTRY_BYTES`].
        max: u64,
    },
    /// An entry decodes but carries more than the wire allows ([`RecordEntry::validate`]).
    /// The reader stays usable: the next [`next_entry`](RecordReader::next_entry) reads the
    /// entry after it. Fix: none needed to read the rest; the file was not written by
    /// `deform record` of this build.
    #[error("entry {index} of the recording is invalid: {reason}")]
    Invalid {
        /// Index of the bad entry.
        index: u64,
        /// What is wrong.
        reason: EntryInvalid,
    },
}

impl RecordReadError {
    /// Whether [`RecordReader::next_entry`] may be called again after this error
    /// ([`Invalid`](Self::Invalid): the entry was read to its end, the next one follows;
    /// [`DamagedRecord`](Self::DamagedRecord): the damaged MCAP chunk was skipped whole).
    pub fn is_recoverable(&self) -> bool {
        matches!(self, Self::Invalid { .. } | Self::DamagedRecord { .. })
    }
}

/// What makes a decoded entry invalid ([`RecordEntry::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EntryInvalid {
    /// A list is longer than the wire's capacity for it.
    #[error("{what} holds {len} items, at most {max} allowed")]
    TooLong {
        /// Which list (`anchors`, `contacts`, ...).
        what: &'static str,
        /// Its length (or count field).
        len: u64,
        /// The capacity.
        max: u64,
    },
    /// A mesh's coordinate count is not a multiple of 3.
    #[error("a mesh of {0} coordinates (not a multiple of 3)")]
    MeshShape(u64),
    /// MCAP: a raw message whose length is not its payload's.
    #[error("{0}")]
    Raw(#[from] layout::RawDecodeError),
    /// MCAP: a message on a channel id the file never declared.
    #[error("a message on channel {0}, which the file never declared")]
    UnknownChannel(u16),
}

/// The format of a recording ([`RecordReader::format`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordFormat {
    /// Record version 1: bincode entries back to back (`BSKREC01`).
    Bincode,
    /// Record version 2: MCAP.
    Mcap,
}

impl RecordFormat {
    /// `"bincode"` or `"mcap"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Bincode => "bincode",
            Self::Mcap => "mcap",
        }
    }
}

/// Where a recording was cut ([`RecordReader::truncation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Truncation {
    /// Complete entries before the cut (= the index of the cut entry).
    pub complete_entries: u64,
    /// Bincode: byte offset where the cut entry starts (everything before it is complete).
    /// MCAP: the file's length (the cut record or chunk is somewhere after the last complete
    /// one; the linear reader does not report offsets).
    pub complete_bytes: u64,
    /// Bincode: bytes of the cut entry that are present. MCAP: 0.
    pub partial_bytes: u64,
    /// The file's format.
    pub format: RecordFormat,
}

impl core::fmt::Display for Truncation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.format == RecordFormat::Mcap {
            return write!(
                f,
                "the MCAP recording ends without its summary, after {} complete messages ({} bytes; the recorder was killed or the disk filled up); the {} complete messages are used",
                self.complete_entries, self.complete_bytes, self.complete_entries
            );
        }
        write!(
            f,
            "the recording ends inside entry {} ({} of its bytes present after byte {}; the recorder was killed or the disk filled up); the {} complete entries before it are used",
            self.complete_entries, self.partial_bytes, self.complete_bytes, self.complete_entries
        )
    }
}

fn too_long(what: &'static str, len: usize, max: usize) -> Result<(), EntryInvalid> {
    if len > max {
        Err(EntryInvalid::TooLong {
            what,
            len: len as u64,
            max: max as u64,
        })
    } else {
        Ok(())
    }
}

impl RecordEntry {
    /// Checks the entry against the wire's capacities: what a recorder of this build can have
    /// written. `to_frame` would drop the excess; readers that use the lists directly
    /// (`export-forces`) would otherwise take a damaged file's 200 000 anchors at face value.
    ///
    /// # Errors
    ///
    /// [`EntryInvalid`] naming the first list that is too long.
    pub fn validate(&self) -> Result<(), EntryInvalid> {
        match &self.sample {
            RecordedSample::Anchors(a) => {
                too_long("anchor_count", a.anchor_count as usize, MAX_ANCHORS)?;
                too_long("contact_count", a.contact_count as usize, MAX_CONTACTS)?;
                too_long("displacement", a.displacement.len(), MAX_ANCHORS)?;
                too_long("force", a.force.len(), MAX_ANCHORS)?;
                too_long("contacts", a.contacts.len(), MAX_CONTACTS)
            }
            RecordedSample::Device(d) => {
                too_long("tool_count", d.tool_count as usize, MAX_TOOLS)?;
                too_long("tool_positions", d.tool_positions.len(), MAX_TOOLS)
            }
            RecordedSample::Telemetry(t) => too_long(
                "lateness_buckets",
                t.lateness_buckets.len(),
                HISTOGRAM_BUCKETS,
            ),
            RecordedSample::Scene { blob, .. } => {
                too_long("scene blob bytes", blob.len(), MAX_SCENE_BLOB_BYTES)
            }
            RecordedSample::Mesh { positions, .. } => {
                too_long("mesh coordinates", positions.len(), MAX_MESH_FLOATS)?;
                if positions.len() % 3 != 0 {
                    return Err(EntryInvalid::MeshShape(positions.len() as u64));
                }
                Ok(())
            }
        }
    }
}

/// Writes a recording in the bincode format (version 1): the header at creation, then one
/// entry per [`write`](Self::write). `deform record` writes MCAP ([`McapRecordWriter`]); this
/// writer stays for tests and tools that make version-1 files (the reader reads both).
pub struct RecordWriter<W: Write> {
    out: W,
    path: PathBuf,
}

impl<W: Write> core::fmt::Debug for RecordWriter<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("RecordWriter")
            .field("path", &self.path)
            .finish()
    }
}

impl RecordWriter<BufWriter<std::fs::File>> {
    /// Creates (truncates) `path` and writes the header.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn create(path: &Path, header: &RecordHeader) -> Result<Self, RecordWriteError> {
        let file = std::fs::File::create(path).map_err(|source| RecordWriteError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut w = Self::new(BufWriter::new(file), header)?;
        w.path = path.to_owned();
        Ok(w)
    }
}

impl<W: Write> RecordWriter<W> {
    /// Writes the header to `out`.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn new(mut out: W, header: &RecordHeader) -> Result<Self, RecordWriteError> {
        let _ =
            bincode::serde::encode_into_std_write(header, &mut out, bincode::config::standard())?;
        Ok(Self {
            out,
            path: PathBuf::new(),
        })
    }

    /// Appends one entry.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn write(&mut self, entry: &RecordEntry) -> Result<(), RecordWriteError> {
        let _ = bincode::serde::encode_into_std_write(
            entry,
            &mut self.out,
            bincode::config::standard(),
        )?;
        Ok(())
    }

    /// Flushes buffered entries.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError::Io`].
    pub fn flush(&mut self) -> Result<(), RecordWriteError> {
        self.out.flush().map_err(|source| RecordWriteError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

/// Reads a recording of either format: the header at open, then one entry per
/// [`next_entry`](Self::next_entry).
pub struct RecordReader<R: Read> {
    input: Counting<R>,
    mcap: Option<Box<mcap_format::McapIn>>,
    header: RecordHeader,
    index: u64,
    truncation: Option<Truncation>,
    ended: bool,
}

impl<R: Read> core::fmt::Debug for RecordReader<R> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("RecordReader")
            .field("format", &self.format())
            .field("header", &self.header)
            .field("index", &self.index)
            .field("truncation", &self.truncation)
            .finish()
    }
}

impl RecordReader<BufReader<std::fs::File>> {
    /// Opens `path` and checks its header.
    ///
    /// # Errors
    ///
    /// [`RecordReadError`].
    pub fn open(path: &Path) -> Result<Self, RecordReadError> {
        let file = std::fs::File::open(path).map_err(|source| RecordReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::new(BufReader::new(file))
    }
}

impl<R: Read> RecordReader<R> {
    /// Reads and checks the header from `input` (bincode header or MCAP header and metadata).
    ///
    /// # Errors
    ///
    /// [`RecordReadError::NotARecording`], [`ForeignMcap`](RecordReadError::ForeignMcap),
    /// [`BadHeader`](RecordReadError::BadHeader),
    /// [`VersionMismatch`](RecordReadError::VersionMismatch),
    /// [`ProtocolMismatch`](RecordReadError::ProtocolMismatch).
    pub fn new(input: R) -> Result<Self, RecordReadError> {
        let mut input = Counting {
            inner: input,
            count: 0,
            limit: u64::MAX,
            over_limit: false,
            eof: false,
        };
        let mut magic = [0u8; 8];
        // The magic is the first field: bincode writes a fixed array as its raw bytes.
        input
            .read_exact(&mut magic)
            .map_err(|_| RecordReadError::NotARecording)?;
        let (mcap, header) = if magic == RECORD_MAGIC {
            (None, Self::bincode_header(&mut input, magic)?)
        } else if magic == MCAP_MAGIC {
            input.limit = u64::MAX;
            let (m, h) = mcap_format::McapIn::open(&mut input, magic)?;
            (Some(Box::new(m)), h)
        } else {
            return Err(RecordReadError::NotARecording);
        };
        let expected_version = if mcap.is_some() {
            MCAP_RECORD_VERSION
        } else {
            RECORD_VERSION
        };
        if header.record_version != expected_version {
            return Err(RecordReadError::VersionMismatch {
                expected: expected_version,
                found: header.record_version,
            });
        }
        let ours = layout_hashes();
        if header.protocol_version != PROTOCOL_VERSION || header.layout_hashes != ours {
            let names = ["anchors", "device", "telemetry", "scene", "mesh"];
            let layouts: Vec<&str> = (0..5)
                .filter(|&i| header.layout_hashes[i] != ours[i])
                .map(|i| names[i])
                .collect();
            return Err(RecordReadError::ProtocolMismatch {
                expected: PROTOCOL_VERSION,
                found: header.protocol_version,
                layouts: if layouts.is_empty() {
                    "all equal".to_owned()
                } else {
                    format!("{} differ", layouts.join(", "))
                },
            });
        }
        Ok(Self {
            input,
            mcap,
            header,
            index: 0,
            truncation: None,
            ended: false,
        })
    }

    fn bincode_header(
        input: &mut Counting<R>,
        magic: [u8; 8],
    ) -> Result<RecordHeader, RecordReadError> {
        input.limit = input.count + MAX_HEADER_BYTES as u64;
        let rest: RecordHeaderRest = bincode::serde::decode_from_std_read(
            input,
            bincode::config::standard().with_limit::<MAX_HEADER_BYTES>(),
        )
        .map_err(|e| RecordReadError::BadHeader {
            cause: e.to_string(),
        })?;
        Ok(RecordHeader {
            magic,
            record_version: rest.record_version,
            protocol_version: rest.protocol_version,
            layout_hashes: rest.layout_hashes,
            prefix: rest.prefix,
            scene: rest.scene,
            started_ns: rest.started_ns,
        })
    }

    /// The recording's header (for MCAP: from its `beamskel.recording` metadata).
    pub fn header(&self) -> &RecordHeader {
        &self.header
    }

    /// The file's format.
    pub fn format(&self) -> RecordFormat {
        if self.mcap.is_some() {
            RecordFormat::Mcap
        } else {
            RecordFormat::Bincode
        }
    }

    /// MCAP: the channels declared so far, with the messages read on each (JSON twins
    /// included). Empty for the bincode format.
    pub fn channels(&self) -> Vec<ChannelInfo> {
        self.mcap
            .as_ref()
            .map(|m| m.channels.values().cloned().collect())
            .unwrap_or_default()
    }

    /// MCAP: the attachments read so far. Empty for the bincode format.
    pub fn attachments(&self) -> &[AttachmentInfo] {
        self.mcap.as_ref().map_or(&[], |m| m.attachments.as_slice())
    }

    /// MCAP: whether the read reached the end of the data section and the file's end magic
    /// (the recorder finished the file). `None` for the bincode format, which has no end.
    pub fn finalised(&self) -> Option<bool> {
        self.mcap.as_ref().map(|m| m.data_end && m.complete)
    }

    /// Where the file was cut, once [`next_entry`](Self::next_entry) has met the cut (it then
    /// returned `Ok(None)` after the last complete entry). `None` for a file that ends
    /// between two entries (bincode) or with its summary (MCAP).
    pub fn truncation(&self) -> Option<Truncation> {
        self.truncation
    }

    /// Complete entries read so far (valid or [`Invalid`](RecordReadError::Invalid)).
    pub fn entries_read(&self) -> u64 {
        self.index
    }

    /// The next entry; `Ok(None)` at the end of the file, clean or cut inside an entry (then
    /// [`truncation`](Self::truncation) says where).
    ///
    /// # Errors
    ///
    /// [`RecordReadError::Invalid`] for an entry beyond the wire's capacities (the next call
    /// reads the entry after it); [`RecordReadError::Damaged`] or
    /// [`EntryTooLarge`](RecordReadError::EntryTooLarge) for bytes that do not make an entry
    /// (every later call returns `Ok(None)`).
    pub fn next_entry(&mut self) -> Result<Option<RecordEntry>, RecordReadError> {
        if self.ended {
            return Ok(None);
        }
        if let Some(m) = self.mcap.as_mut() {
            let step = m.next(&mut self.input);
            return self.mcap_step(step);
        }
        let before = self.input.count;
        self.input.limit = before.saturating_add(MAX_ENTRY_BYTES);
        self.input.over_limit = false;
        self.input.eof = false;
        match bincode::serde::decode_from_std_read::<RecordEntry, _, _>(
            &mut self.input,
            bincode::config::standard().with_limit::<{ MAX_ENTRY_BYTES as usize }>(),
        ) {
            Ok(e) => {
                let index = self.index;
                self.index += 1;
                match e.validate() {
                    Ok(()) => Ok(Some(e)),
                    Err(reason) => Err(RecordReadError::Invalid { index, reason }),
                }
            }
            Err(e) => {
                self.ended = true;
                if self.input.over_limit {
                    return Err(RecordReadError::EntryTooLarge {
                        index: self.index,
                        max: MAX_ENTRY_BYTES,
                    });
                }
                let eof = self.input.eof
                    || matches!(e, bincode::error::DecodeError::UnexpectedEnd { .. })
                    || matches!(&e, bincode::error::DecodeError::Io { inner, .. }
                        if inner.kind() == std::io::ErrorKind::UnexpectedEof);
                if eof {
                    if self.input.count > before {
                        self.truncation = Some(Truncation {
                            complete_entries: self.index,
                            complete_bytes: before,
                            partial_bytes: self.input.count - before,
                            format: RecordFormat::Bincode,
                        });
                    }
                    return Ok(None);
                }
                Err(RecordReadError::Damaged {
                    index: self.index,
                    cause: e.to_string(),
                })
            }
        }
    }

    fn mcap_step(
        &mut self,
        step: mcap_format::Step,
    ) -> Result<Option<RecordEntry>, RecordReadError> {
        use mcap_format::Step;
        let index = self.index;
        match step {
            Step::Entry(e) => {
                self.index += 1;
                match e.validate() {
                    Ok(()) => Ok(Some(e)),
                    Err(reason) => Err(RecordReadError::Invalid { index, reason }),
                }
            }
            Step::Invalid(reason) => {
                self.index += 1;
                Err(RecordReadError::Invalid { index, reason })
            }
            Step::End => {
                self.ended = true;
                Ok(None)
            }
            Step::Truncated => {
                self.ended = true;
                self.truncation = Some(Truncation {
                    complete_entries: index,
                    complete_bytes: self.input.count,
                    partial_bytes: 0,
                    format: RecordFormat::Mcap,
                });
                Ok(None)
            }
            Step::TooLarge => {
                self.ended = true;
                Err(RecordReadError::EntryTooLarge {
                    index,
                    max: MAX_ENTRY_BYTES,
                })
            }
            Step::Damaged(cause) => {
                self.ended = true;
                Err(RecordReadError::Damaged { index, cause })
            }
            Step::DamagedRecord(record) => Err(RecordReadError::DamagedRecord { index, record }),
        }
    }
}

/// Counts the bytes read, so a clean end of file (between entries) can be told from a cut
/// inside an entry, and refuses to read past `limit` (an entry's byte budget).
struct Counting<R> {
    inner: R,
    count: u64,
    limit: u64,
    over_limit: bool,
    eof: bool,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        let room = self.limit.saturating_sub(self.count);
        if room == 0 {
            self.over_limit = true;
            return Err(std::io::Error::other("entry larger than the byte limit"));
        }
        let take = buf.len().min(usize::try_from(room).unwrap_or(usize::MAX));
        let n = self.inner.read(&mut buf[..take])?;
        if n == 0 {
            self.eof = true;
        }
        self.count += n as u64;
        Ok(n)
    }
}

/// The header without its magic (read after checking the magic by hand).
#[derive(Deserialize)]
struct RecordHeaderRest {
    record_version: u32,
    protocol_version: u32,
    layout_hashes: [u64; 5],
    prefix: String,
    scene: String,
    started_ns: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording(entries: &[RecordEntry]) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut w = RecordWriter::new(&mut bytes, &RecordHeader::new("p", "ring", 1)).unwrap();
        for e in entries {
            w.write(e).unwrap();
        }
        drop(w);
        bytes
    }

    fn anchors(seq: u64) -> RecordEntry {
        let mut f = AnchorFrame::default();
        f.header.sequence = seq;
        f.displacement[63] = [f64::MIN_POSITIVE, -0.0, 1e300];
        f.contacts[15].depth = 0.1 + seq as f64;
        RecordEntry {
            received_ns: 1000 + seq,
            sample: RecordedSample::Anchors((&f).into()),
        }
    }

    #[test]
    fn every_payload_round_trips_bit_for_bit() {
        let mut a = AnchorFrame::default();
        a.displacement[5] = [1.0 / 3.0, -1e-17, 7.5];
        a.force[63] = [2.0, 3.0, -4.0];
        a.contacts[3].normal = [0.0, 0.6, 0.8];
        assert_eq!(RecordedAnchors::from(&a).to_frame(), a);
        let mut d = DeviceFrame::default();
        d.tool_positions[7] = [0.1, 0.2, 0.3];
        d.orientation = [0.0, 0.0, 0.6, 0.8];
        assert_eq!(RecordedDevice::from(&d).to_frame(), d);
        let mut t = TelemetryFrame::default();
        t.lateness_buckets[135] = 9;
        t.period_ns = [1, 2, 3, 4];
        assert_eq!(RecordedTelemetry::from(&t).to_frame(), t);
    }

    #[test]
    fn entries_read_back_in_order_and_end_cleanly() {
        let entries: Vec<RecordEntry> = (0..3).map(anchors).collect();
        let bytes = recording(&entries);
        let mut r = RecordReader::new(bytes.as_slice()).unwrap();
        assert_eq!(r.header().prefix, "p");
        for e in &entries {
            assert_eq!(r.next_entry().unwrap().as_ref(), Some(e));
        }
        assert!(r.next_entry().unwrap().is_none());
    }

    fn device(seq: u64) -> RecordEntry {
        let mut f = DeviceFrame::default();
        f.header.sequence = seq;
        f.tool_count = 1;
        f.position = [0.1, -0.2, 0.3];
        RecordEntry {
            received_ns: 2000 + seq,
            sample: RecordedSample::Device((&f).into()),
        }
    }

    fn mesh(seq: u64) -> RecordEntry {
        RecordEntry {
            received_ns: 3000 + seq,
            sample: RecordedSample::Mesh {
                header: (&Header::default()).into(),
                anchor_sequence: seq,
                positions: vec![0.5; 9],
            },
        }
    }

    /// Reads to the end: the entries, the error that ended it (if any), the truncation.
    fn read_all(bytes: &[u8]) -> (Vec<RecordEntry>, Option<String>, Option<Truncation>) {
        let mut r = match RecordReader::new(bytes) {
            Ok(r) => r,
            Err(e) => return (Vec::new(), Some(e.to_string()), None),
        };
        let mut out = Vec::new();
        let mut err = None;
        // each call consumes at least one byte or ends the read: the loop is bounded
        for _ in 0..bytes.len() + 2 {
            match r.next_entry() {
                Ok(Some(e)) => out.push(e),
                Ok(None) => break,
                Err(e) if e.is_recoverable() => err = Some(e.to_string()),
                Err(e) => {
                    err = Some(e.to_string());
                    assert!(r.next_entry().unwrap().is_none(), "ends after {e}");
                    return (out, err, r.truncation());
                }
            }
        }
        assert_eq!(r.next_entry().unwrap(), None, "the read ends");
        (out, err, r.truncation())
    }

    #[test]
    fn a_cut_entry_is_a_truncation_after_the_complete_ones() {
        let bytes = recording(&[anchors(0), anchors(1)]);
        let cut = &bytes[..bytes.len() - 5];
        let mut r = RecordReader::new(cut).unwrap();
        assert_eq!(r.next_entry().unwrap(), Some(anchors(0)));
        assert_eq!(r.next_entry().unwrap(), None);
        let t = r.truncation().expect("a truncation notice");
        assert_eq!(t.complete_entries, 1);
        assert_eq!(t.complete_bytes + t.partial_bytes, cut.len() as u64);
        assert!(t.to_string().contains("ends inside entry 1"), "{t}");
        assert_eq!(r.next_entry().unwrap(), None);
        // a complete file has no truncation
        let mut r = RecordReader::new(bytes.as_slice()).unwrap();
        while r.next_entry().unwrap().is_some() {}
        assert_eq!(r.truncation(), None);
    }

    /// A file cut at every byte offset (header included) reads back as exactly the entries
    /// that end before the cut, with a truncation notice iff the cut is inside an entry, and
    /// never panics.
    #[test]
    fn a_file_cut_at_every_offset_yields_the_complete_prefix() {
        let entries = vec![anchors(0), device(1), mesh(2), anchors(3)];
        let header_len = recording(&[]).len();
        let mut ends = Vec::new();
        for k in 0..=entries.len() {
            ends.push(recording(&entries[..k]).len());
        }
        let bytes = recording(&entries);
        assert_eq!(*ends.last().unwrap(), bytes.len());
        for cut in 0..=bytes.len() {
            let (got, err, trunc) = read_all(&bytes[..cut]);
            if cut < header_len {
                assert!(got.is_empty(), "cut {cut}");
                let err = err.unwrap_or_else(|| panic!("cut {cut} inside the header reads"));
                assert!(err.contains("recording"), "cut {cut}: {err}");
                continue;
            }
            assert_eq!(err, None, "cut {cut}");
            let complete = ends.iter().filter(|&&e| e <= cut).count() - 1;
            assert_eq!(got, entries[..complete], "cut {cut}");
            if ends.contains(&cut) {
                assert_eq!(trunc, None, "cut {cut} between entries");
            } else {
                let t = trunc.unwrap_or_else(|| panic!("no truncation notice at cut {cut}"));
                assert_eq!(t.complete_entries as usize, complete, "cut {cut}");
                assert_eq!(t.complete_bytes as usize, ends[complete], "cut {cut}");
            }
        }
        eprintln!(
            "cut at every one of {} offsets (header {header_len} bytes, entries end at {ends:?})",
            bytes.len() + 1
        );
    }

    #[test]
    fn a_header_string_claiming_a_huge_length_is_refused_without_allocating() {
        // magic, record_version 1, protocol_version, layout hashes, then a prefix whose
        // varint length claims 2^60 bytes
        let mut bytes = recording(&[]);
        let h = RecordHeader::new("p", "ring", 1);
        let mut head = Vec::new();
        for v in [h.record_version, h.protocol_version] {
            head.extend(bincode::encode_to_vec(v, bincode::config::standard()).unwrap());
        }
        for v in h.layout_hashes {
            head.extend(bincode::encode_to_vec(v, bincode::config::standard()).unwrap());
        }
        bytes.truncate(8 + head.len());
        assert_eq!(&bytes[8..], &head[..]);
        bytes.extend(bincode::encode_to_vec(1u64 << 60, bincode::config::standard()).unwrap());
        bytes.extend(b"ring");
        match RecordReader::new(bytes.as_slice()) {
            Err(RecordReadError::BadHeader { cause }) => {
                assert!(cause.contains("LimitExceeded"), "{cause}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_entry_beyond_the_wire_capacities_is_invalid_and_the_next_one_reads() {
        let mut big = RecordedAnchors::from(&AnchorFrame::default());
        big.anchor_count = 200_000;
        big.force = vec![[1.0, 2.0, 3.0]; 200_000];
        let bad = RecordEntry {
            received_ns: 5,
            sample: RecordedSample::Anchors(big),
        };
        let bytes = recording(&[anchors(0), bad, anchors(2)]);
        let mut r = RecordReader::new(bytes.as_slice()).unwrap();
        assert_eq!(r.next_entry().unwrap(), Some(anchors(0)));
        let e = r.next_entry().unwrap_err();
        assert!(e.is_recoverable());
        assert_eq!(
            e.to_string(),
            "entry 1 of the recording is invalid: anchor_count holds 200000 items, at most 64 allowed"
        );
        assert_eq!(r.next_entry().unwrap(), Some(anchors(2)));
        assert_eq!(r.next_entry().unwrap(), None);
        // a mesh that is not made of points
        let mut m = mesh(0);
        if let RecordedSample::Mesh { positions, .. } = &mut m.sample {
            positions.push(1.0);
        }
        assert_eq!(m.validate(), Err(EntryInvalid::MeshShape(10)));
    }

    #[test]
    fn bytes_that_do_not_decode_mid_file_are_damage_and_end_the_read() {
        let mut bytes = recording(&[anchors(0)]);
        bytes.extend([9u8, 0x42, 0, 0, 0, 0, 0, 0, 0]); // received_ns 9, variant 0x42
        bytes.extend(recording(&[anchors(1)]));
        let (got, err, trunc) = read_all(&bytes);
        assert_eq!(got, vec![anchors(0)]);
        assert!(err.unwrap().contains("entry 1 of the recording is damaged"));
        assert_eq!(trunc, None);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

        /// Any bytes: the reader returns errors or entries, never panics, never hangs.
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..4096)) {
            let _ = read_all(&bytes);
        }

        /// A valid header followed by any bytes (exercises the entry decoder).
        #[test]
        fn random_entries_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..4096)) {
            let mut all = recording(&[]);
            all.extend(bytes);
            let _ = read_all(&all);
        }

        /// A valid recording with bytes overwritten: a prefix of the entries, never a panic.
        #[test]
        fn corrupted_recordings_never_panic(
            edits in proptest::collection::vec((proptest::prelude::any::<usize>(), proptest::prelude::any::<u8>()), 1..8),
            cut in proptest::prelude::any::<usize>(),
        ) {
            let mut bytes = recording(&[anchors(0), device(1), mesh(2)]);
            for (at, v) in edits {
                let n = bytes.len();
                bytes[at % n] = v;
            }
            let n = bytes.len();
            bytes.truncate(cut % (n + 1));
            let (got, _, _) = read_all(&bytes);
            // every entry consumes bytes: a damaged length can split the rest into more
            // entries, never into more entries than bytes
            proptest::prop_assert!(got.len() <= bytes.len());
        }
    }

    fn mcap_entries() -> Vec<RecordEntry> {
        let mut t = TelemetryFrame::default();
        t.lateness_buckets[3] = 11;
        let blob = vec![7u8; 300];
        let scene = Header {
            scene_hash: crate::fnv1a64(crate::FNV_OFFSET, &blob),
            ..Header::default()
        };
        vec![
            RecordEntry {
                received_ns: 10,
                sample: RecordedSample::Scene {
                    header: (&scene).into(),
                    blob,
                },
            },
            anchors(0),
            device(1),
            mesh(2),
            RecordEntry {
                received_ns: 4000,
                sample: RecordedSample::Telemetry((&t).into()),
            },
            anchors(3),
        ]
    }

    /// An MCAP recording of `entries`, a chunk finished after each; returns the bytes and
    /// the file length after each entry's chunk (then the length with the summary).
    fn mcap_recording(entries: &[RecordEntry]) -> (Vec<u8>, Vec<usize>) {
        /// An append-only file in memory that the test can look at while it is written.
        #[derive(Clone, Default)]
        struct Shared(std::rc::Rc<std::cell::RefCell<Vec<u8>>>);
        impl Write for Shared {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                self.0.borrow_mut().extend_from_slice(b);
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        impl std::io::Seek for Shared {
            fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
                let len = self.0.borrow().len() as u64;
                match to {
                    std::io::SeekFrom::Current(0) | std::io::SeekFrom::End(0) => Ok(len),
                    _ => Err(std::io::Error::other("append-only")),
                }
            }
        }
        let file = Shared::default();
        let h = RecordHeader::new("p", "ring", 1);
        let mut w = McapRecordWriter::new(file.clone(), &h, McapWriteOptions::default()).unwrap();
        let mut ends = Vec::new();
        for e in entries {
            w.write(e).unwrap();
            w.flush().unwrap();
            ends.push(file.0.borrow().len());
        }
        drop(w.finish().unwrap());
        let bytes = file.0.borrow().clone();
        (bytes, ends)
    }

    #[test]
    fn mcap_recordings_read_back_every_sample_bit_for_bit() {
        let entries = mcap_entries();
        let (bytes, _) = mcap_recording(&entries);
        let mut r = RecordReader::new(bytes.as_slice()).unwrap();
        assert_eq!(r.format(), RecordFormat::Mcap);
        assert_eq!(r.header().prefix, "p");
        assert_eq!(r.header().record_version, MCAP_RECORD_VERSION);
        for e in &entries {
            assert_eq!(r.next_entry().unwrap().as_ref(), Some(e));
        }
        assert_eq!(r.next_entry().unwrap(), None);
        assert_eq!(r.truncation(), None);
        assert_eq!(r.finalised(), Some(true));
        let mut topics: Vec<(String, u64)> = r
            .channels()
            .into_iter()
            .map(|c| (c.topic, c.messages))
            .collect();
        topics.sort();
        assert_eq!(
            topics,
            [
                ("/p/ring/anchors".to_owned(), 2),
                ("/p/ring/anchors/json".to_owned(), 2),
                ("/p/ring/device".to_owned(), 1),
                ("/p/ring/device/json".to_owned(), 1),
                ("/p/ring/mesh".to_owned(), 1),
                ("/p/ring/scene".to_owned(), 1),
                ("/p/ring/telemetry".to_owned(), 1),
                ("/p/ring/telemetry/json".to_owned(), 1),
            ]
        );
        assert_eq!(r.attachments().len(), 1);
        assert_eq!(r.attachments()[0].bytes, 300);
        assert_eq!(r.attachments()[0].media_type, SCENE_MEDIA_TYPE);
    }

    /// An MCAP file cut at every byte offset reads back as a prefix of the entries: every
    /// entry whose chunk (and the message index after it) ends before the cut, at most one
    /// more (its chunk is complete, the index after it is cut), growing with the cut, with a
    /// truncation notice unless the file is whole, and never a panic.
    #[test]
    fn an_mcap_file_cut_at_every_offset_yields_the_complete_chunks() {
        let entries = mcap_entries();
        let (bytes, ends) = mcap_recording(&entries);
        let first_chunk = ends[0];
        let mut last = 0;
        for cut in 0..=bytes.len() {
            let (got, err, trunc) = read_all(&bytes[..cut]);
            let complete = ends.iter().filter(|&&e| e <= cut).count();
            if cut == bytes.len() {
                assert_eq!((got.len(), &err, trunc), (entries.len(), &None, None));
                continue;
            }
            if err.is_some() {
                // only a cut inside the MCAP header or the metadata record fails to open
                assert!(got.is_empty() && cut < first_chunk, "cut {cut}: {err:?}");
                continue;
            }
            assert!(
                got.len() == complete || got.len() == complete + 1,
                "cut {cut}: {} entries, {complete} complete chunks",
                got.len()
            );
            assert_eq!(got, entries[..got.len()], "cut {cut}");
            assert!(
                got.len() >= last,
                "cut {cut}: fewer entries than a shorter cut"
            );
            last = got.len();
            let t = trunc.unwrap_or_else(|| panic!("no truncation notice at cut {cut}"));
            assert_eq!(t.complete_entries as usize, got.len(), "cut {cut}");
            assert!(t.to_string().contains("ends without its summary"), "{t}");
        }
        assert_eq!(
            last,
            entries.len(),
            "a file cut in its summary keeps every entry"
        );
        eprintln!(
            "cut at every one of {} offsets (chunks end at {ends:?})",
            bytes.len() + 1
        );
    }

    /// The top-level records of an MCAP file: (offset, opcode, body length).
    fn top_level_records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
        let mut out = Vec::new();
        let mut at = 8;
        while at + 9 <= bytes.len() {
            let op = bytes[at];
            let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
            out.push((at, op, len));
            if op == mcap::records::op::FOOTER {
                break;
            }
            at += 9 + len;
        }
        out
    }

    /// The data chunks (those holding a message of `entries`, not declarations) in order.
    fn data_chunks(bytes: &[u8], ends: &[usize]) -> Vec<(usize, usize)> {
        let chunks: Vec<(usize, usize)> = top_level_records(bytes)
            .into_iter()
            .filter(|(_, op, _)| *op == mcap::records::op::CHUNK)
            .map(|(at, _, len)| (at, len))
            .collect();
        // the last chunk before each entry's end is the one holding its messages
        ends.iter()
            .map(|&end| *chunks.iter().rev().find(|(at, _)| *at < end).unwrap())
            .collect()
    }

    /// A flipped byte inside one entry's chunk: that chunk fails its CRC, the reader names
    /// the entry, the chunk's byte offset and its log-time span, skips it, and reads every
    /// other entry bit for bit; nothing wrong is ever returned as a number.
    #[test]
    fn a_flipped_byte_in_an_mcap_chunk_is_reported_with_its_entry_and_the_rest_is_read() {
        let entries = mcap_entries();
        let (clean, ends) = mcap_recording(&entries);
        let chunks = data_chunks(&clean, &ends);
        for (k, &(at, len)) in chunks.iter().enumerate() {
            // the chunk header (times, sizes, CRC, compression) is 40 bytes and more; flip a
            // byte of the compressed data, and one of the CRC field itself
            for flip in [at + 9 + len - len / 3, at + 9 + 24] {
                let mut bytes = clean.clone();
                bytes[flip] ^= 0x10;
                let mut r = RecordReader::new(bytes.as_slice()).unwrap();
                let mut got = Vec::new();
                let mut damage = Vec::new();
                for _ in 0..100 {
                    match r.next_entry() {
                        Ok(Some(e)) => got.push(e),
                        Ok(None) => break,
                        Err(RecordReadError::DamagedRecord { index, record }) => {
                            damage.push((index, record));
                        }
                        Err(e) => panic!("chunk {k}, byte {flip}: {e}"),
                    }
                }
                let mut want = entries.clone();
                let _ = want.remove(k);
                assert_eq!(got, want, "chunk {k}, byte {flip}: every other entry");
                assert_eq!(damage.len(), 1, "chunk {k}, byte {flip}: {damage:?}");
                let (index, rec) = &damage[0];
                assert_eq!(*index as usize, k, "the entries before it");
                assert_eq!(rec.offset as usize, at);
                assert_eq!(rec.opcode, mcap::records::op::CHUNK);
                let t = entries[k].received_ns;
                assert_eq!(rec.log_time_span, Some((t, t)));
                let msg = RecordReadError::DamagedRecord {
                    index: *index,
                    record: rec.clone(),
                }
                .to_string();
                assert!(
                    msg.contains(&format!("entry {k} "))
                        && msg.contains(&format!("byte {at}"))
                        && msg.contains("skipped"),
                    "{msg}"
                );
                assert_eq!(r.truncation(), None);
                assert_eq!(r.finalised(), Some(true), "read to the end");
            }
        }
    }

    /// A byte flipped in a declaration chunk (a channel's schema and channel record) loses
    /// that channel: its later messages are invalid (unknown channel), the others are read.
    #[test]
    fn a_damaged_declaration_chunk_costs_only_its_channels() {
        let entries = mcap_entries();
        let (clean, ends) = mcap_recording(&entries);
        let data: Vec<usize> = data_chunks(&clean, &ends).iter().map(|c| c.0).collect();
        let decl = top_level_records(&clean)
            .into_iter()
            .find(|(at, op, _)| *op == mcap::records::op::CHUNK && !data.contains(at))
            .expect("a declaration chunk");
        let mut bytes = clean.clone();
        bytes[decl.0 + 9 + decl.2 / 2] ^= 0x01;
        let (got, err, _) = read_all(&bytes);
        assert!(
            !got.is_empty() && got.len() < entries.len(),
            "{}",
            got.len()
        );
        assert!(got.iter().all(|e| entries.contains(e)));
        assert!(err.is_some());
    }

    #[test]
    fn an_mcap_file_of_another_writer_is_refused() {
        let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
        let _ = w.finish().unwrap();
        let bytes = w.into_inner().into_inner();
        assert!(matches!(
            RecordReader::new(bytes.as_slice()),
            Err(RecordReadError::ForeignMcap)
        ));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

        /// The MCAP magic followed by any bytes: errors or entries, never a panic or a hang.
        #[test]
        fn random_bytes_after_the_mcap_magic_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..4096)) {
            let mut all = MCAP_MAGIC.to_vec();
            all.extend(bytes);
            let _ = read_all(&all);
        }

        /// A valid MCAP recording with bytes overwritten and a random cut: never a panic.
        #[test]
        fn corrupted_mcap_recordings_never_panic(
            edits in proptest::collection::vec((proptest::prelude::any::<usize>(), proptest::prelude::any::<u8>()), 1..8),
            cut in proptest::prelude::any::<usize>(),
        ) {
            let (mut bytes, _) = mcap_recording(&mcap_entries()[1..4]);
            for (at, v) in edits {
                let n = bytes.len();
                bytes[at % n] = v;
            }
            let n = bytes.len();
            bytes.truncate(cut % (n + 1));
            let (got, _, _) = read_all(&bytes);
            proptest::prop_assert!(got.len() <= 3);
        }
    }

    #[test]
    fn foreign_files_and_versions_are_refused() {
        assert!(matches!(
            RecordReader::new(&b"hello world, not a recording"[..]),
            Err(RecordReadError::NotARecording)
        ));
        let mut h = RecordHeader::new("p", "s", 0);
        h.record_version = RECORD_VERSION + 1;
        let mut bytes = Vec::new();
        drop(RecordWriter::new(&mut bytes, &h).unwrap());
        assert!(matches!(
            RecordReader::new(bytes.as_slice()),
            Err(RecordReadError::VersionMismatch { .. })
        ));
        let mut h = RecordHeader::new("p", "s", 0);
        h.layout_hashes[1] ^= 1;
        let mut bytes = Vec::new();
        drop(RecordWriter::new(&mut bytes, &h).unwrap());
        match RecordReader::new(bytes.as_slice()) {
            Err(RecordReadError::ProtocolMismatch { layouts, .. }) => {
                assert_eq!(layouts, "device differ")
            }
            other => panic!("{other:?}"),
        }
    }
}
