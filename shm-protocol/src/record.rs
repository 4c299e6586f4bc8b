//! Session recordings: every sample of every topic with the time it was received, in one
//! bincode file (bincode 2, standard config, serde). Written by `deform record`, read by
//! `deform replay`, `deform export-forces` and the server's `replay` device driver (which
//! needs only this module, not the CLI).
//!
//! ## File layout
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
//! ## Example
//!
//! ```
//! use shm_protocol::record::*;
//! use shm_protocol::AnchorFrame;
//! let mut f = AnchorFrame::default();
//! f.displacement[2] = [1e-3, -2e-3, 0.5e-3];
//! let mut bytes = Vec::new();
//! let mut w = RecordWriter::new(&mut bytes, &RecordHeader::new("beamskel", "ring", 5)).unwrap();
//! w.write(&RecordEntry { received_ns: 7, sample: RecordedSample::Anchors((&f).into()) }).unwrap();
//! drop(w);
//! let mut r = RecordReader::new(bytes.as_slice()).unwrap();
//! assert_eq!(r.header().scene, "ring");
//! let e = r.next_entry().unwrap().unwrap();
//! match e.sample {
//!     RecordedSample::Anchors(a) => assert_eq!(a.to_frame(), f),
//!     _ => unreachable!(),
//! }
//! assert!(r.next_entry().unwrap().is_none()); // clean end of file
//! ```
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::payload::{
    AnchorFrame, ContactRegion, DeviceFrame, HISTOGRAM_BUCKETS, Header, MAX_ANCHORS, MAX_CONTACTS,
    MAX_TOOLS, MeshHeader, PROTOCOL_VERSION, SceneHeader, TelemetryFrame, WireLayout,
};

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
    /// An entry is damaged or cut short (e.g. the recorder was killed mid-write). Fix: the
    /// entries before it are fine; re-record for a complete file.
    #[error("entry {index} of the recording is damaged: {cause}")]
    Damaged {
        /// Index of the bad entry.
        index: u64,
        /// bincode's error.
        cause: String,
    },
}

/// Writes a recording: the header at creation, then one entry per [`write`](Self::write).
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

/// Reads a recording: the header at open, then one entry per [`next_entry`](Self::next_entry).
pub struct RecordReader<R: Read> {
    input: Counting<R>,
    header: RecordHeader,
    index: u64,
}

impl<R: Read> core::fmt::Debug for RecordReader<R> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("RecordReader")
            .field("header", &self.header)
            .field("index", &self.index)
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
    /// Reads and checks the header from `input`.
    ///
    /// # Errors
    ///
    /// [`RecordReadError::NotARecording`], [`VersionMismatch`](RecordReadError::VersionMismatch),
    /// [`ProtocolMismatch`](RecordReadError::ProtocolMismatch).
    pub fn new(input: R) -> Result<Self, RecordReadError> {
        let mut input = Counting {
            inner: input,
            count: 0,
        };
        let mut magic = [0u8; 8];
        // The magic is the first field: bincode writes a fixed array as its raw bytes.
        input
            .read_exact(&mut magic)
            .map_err(|_| RecordReadError::NotARecording)?;
        if magic != RECORD_MAGIC {
            return Err(RecordReadError::NotARecording);
        }
        let rest: RecordHeaderRest =
            bincode::serde::decode_from_std_read(&mut input, bincode::config::standard())
                .map_err(|_| RecordReadError::NotARecording)?;
        if rest.record_version != RECORD_VERSION {
            return Err(RecordReadError::VersionMismatch {
                expected: RECORD_VERSION,
                found: rest.record_version,
            });
        }
        let ours = layout_hashes();
        if rest.protocol_version != PROTOCOL_VERSION || rest.layout_hashes != ours {
            let names = ["anchors", "device", "telemetry", "scene", "mesh"];
            let layouts: Vec<&str> = (0..5)
                .filter(|&i| rest.layout_hashes[i] != ours[i])
                .map(|i| names[i])
                .collect();
            return Err(RecordReadError::ProtocolMismatch {
                expected: PROTOCOL_VERSION,
                found: rest.protocol_version,
                layouts: if layouts.is_empty() {
                    "all equal".to_owned()
                } else {
                    format!("{} differ", layouts.join(", "))
                },
            });
        }
        Ok(Self {
            input,
            header: RecordHeader {
                magic,
                record_version: rest.record_version,
                protocol_version: rest.protocol_version,
                layout_hashes: rest.layout_hashes,
                prefix: rest.prefix,
                scene: rest.scene,
                started_ns: rest.started_ns,
            },
            index: 0,
        })
    }

    /// The recording's header.
    pub fn header(&self) -> &RecordHeader {
        &self.header
    }

    /// The next entry; `Ok(None)` at a clean end of file.
    ///
    /// # Errors
    ///
    /// [`RecordReadError::Damaged`] for a damaged or truncated entry.
    pub fn next_entry(&mut self) -> Result<Option<RecordEntry>, RecordReadError> {
        let before = self.input.count;
        match bincode::serde::decode_from_std_read::<RecordEntry, _, _>(
            &mut self.input,
            bincode::config::standard(),
        ) {
            Ok(e) => {
                self.index += 1;
                Ok(Some(e))
            }
            Err(bincode::error::DecodeError::UnexpectedEnd { .. })
                if self.input.count == before =>
            {
                Ok(None)
            }
            Err(bincode::error::DecodeError::Io { inner, .. })
                if inner.kind() == std::io::ErrorKind::UnexpectedEof
                    && self.input.count == before =>
            {
                Ok(None)
            }
            Err(e) => Err(RecordReadError::Damaged {
                index: self.index,
                cause: e.to_string(),
            }),
        }
    }
}

/// Counts the bytes read, so a clean end of file (between entries) can be told from a cut
/// inside an entry.
struct Counting<R> {
    inner: R,
    count: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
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

    #[test]
    fn a_cut_entry_is_damaged_not_the_end() {
        let bytes = recording(&[anchors(0), anchors(1)]);
        let cut = &bytes[..bytes.len() - 5];
        let mut r = RecordReader::new(cut).unwrap();
        assert!(r.next_entry().unwrap().is_some());
        assert!(matches!(
            r.next_entry(),
            Err(RecordReadError::Damaged { index: 1, .. })
        ));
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
