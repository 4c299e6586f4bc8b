//! Recordings in MCAP (<https://mcap.dev>): written by [`McapRecordWriter`], read by
//! [`RecordReader`](super::RecordReader) (which tells the format by its magic).
//!
//! ## What the file holds
//!
//! ```text
//! Header            profile "", library "beamskel-record/2 mcap-rust/..."
//! Metadata          "beamskel.recording": record_version 2, protocol_version, layout_hashes
//!                   (5 x hex), prefix, scene, started_ns   (first record: a streaming reader
//!                   knows what it reads before the first message)
//! chunks (zstd)     per topic one raw channel  /<prefix>/<scene>/<topic>
//!                     schema = the payload's type name and layout (layout::TypeLayout::schema)
//!                     message = the sample's #[repr(C)] bytes, log_time = receive time [ns],
//!                     publish_time = header.publish_time_ns, sequence = per-channel counter
//!                   per fixed-size topic one JSON twin /<prefix>/<scene>/<topic>/json (json.rs)
//! Attachment        scene-<scene_hash>.bincode: each distinct scene snapshot blob
//! DataEnd, summary  schemas, channels, statistics (message counts, time span), chunk,
//!                   attachment and metadata indexes, footer
//! ```
//!
//! ## Interruption
//!
//! Chunks are buffered in memory and written whole (`disable_seeking`): the file on disk is
//! always a sequence of complete records, possibly followed by one record cut short. The
//! recorder finishes a chunk at every flush (at least every 100 ms), so a SIGKILL loses at
//! most the last 100 ms; a SIGINT/SIGTERM ends the recording with
//! [`McapRecordWriter::finish`], which writes the summary.
//!
//! The reader is linear (it never needs the summary): a file cut anywhere reads back as every
//! message of every complete chunk before the cut, plus a [`Truncation`](super::Truncation)
//! notice. Chunk CRCs are checked before a chunk's messages are used, so a flipped bit is
//! [`RecordReadError::Damaged`](super::RecordReadError::Damaged) instead of a wrong number;
//! any record may claim at most [`MAX_ENTRY_BYTES`](super::MAX_ENTRY_BYTES).
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::layout::{self, RAW_ENCODING, RAW_SCHEMA_ENCODING, TypeLayout};
use super::{
    Counting, EntryInvalid, MAX_ENTRY_BYTES, MAX_HEADER_BYTES, RecordEntry, RecordHeader,
    RecordReadError, RecordWriteError, RecordedSample,
};
use crate::payload::{Header, PROTOCOL_VERSION};
use crate::{AnchorFrame, DeviceFrame, TelemetryFrame, Topic};

/// The MCAP file magic (the first eight bytes of every MCAP file).
pub const MCAP_MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', 0x30, b'\r', b'\n'];
/// Version of the MCAP recording layout (channels, metadata keys) above. The bincode format
/// is version 1 ([`RECORD_VERSION`](super::RECORD_VERSION)).
pub const MCAP_RECORD_VERSION: u32 = 2;
/// Name of the metadata record that opens the file.
pub const METADATA_NAME: &str = "beamskel.recording";
/// Media type of the scene snapshot attachments.
pub const SCENE_MEDIA_TYPE: &str = "application/x-beamskel-scene-snapshot+bincode";

/// Options of [`McapRecordWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct McapWriteOptions {
    /// Write the JSON twin channels (default true: they make the file plottable by any MCAP
    /// tool without a ROS 1 decoder; they take about two thirds of the compressed file, see
    /// docs/recordings.md).
    pub json_twins: bool,
    /// Compress chunks with zstd (default true; false writes plain chunks).
    pub compress: bool,
}

impl Default for McapWriteOptions {
    fn default() -> Self {
        Self {
            json_twins: true,
            compress: true,
        }
    }
}

/// The MCAP topic of `topic`'s raw channel under `prefix`/`scene`.
pub fn channel_topic(prefix: &str, scene: &str, topic: Topic) -> String {
    format!("/{prefix}/{scene}/{}", topic.as_str())
}

/// The topic index in [`Topic::ALL`].
fn index_of(topic: Topic) -> usize {
    match topic {
        Topic::Anchors => 0,
        Topic::Device => 1,
        Topic::Telemetry => 2,
        Topic::Scene => 3,
        Topic::Mesh => 4,
    }
}

/// Writes a recording as MCAP (module docs).
pub struct McapRecordWriter<W: Write + Seek> {
    inner: Option<mcap::Writer<W>>,
    path: PathBuf,
    prefix: String,
    scene: String,
    options: McapWriteOptions,
    raw: [Option<u16>; 5],
    json: [Option<u16>; 3],
    sequence: [u32; 8],
    attached: Vec<u64>,
}

impl<W: Write + Seek> core::fmt::Debug for McapRecordWriter<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("McapRecordWriter")
            .field("path", &self.path)
            .field("options", &self.options)
            .finish()
    }
}

impl McapRecordWriter<BufWriter<std::fs::File>> {
    /// Creates (truncates) `path` and writes the MCAP header and the recording metadata.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn create(
        path: &Path,
        header: &RecordHeader,
        options: McapWriteOptions,
    ) -> Result<Self, RecordWriteError> {
        let file = std::fs::File::create(path).map_err(|source| RecordWriteError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut w = Self::new(BufWriter::new(file), header, options).map_err(|e| e.at(path))?;
        w.path = path.to_owned();
        Ok(w)
    }
}

impl<W: Write + Seek> McapRecordWriter<W> {
    /// Writes the MCAP header and the recording metadata to `out`.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn new(
        out: W,
        header: &RecordHeader,
        options: McapWriteOptions,
    ) -> Result<Self, RecordWriteError> {
        let opts = mcap::WriteOptions::new()
            .compression(options.compress.then_some(mcap::Compression::Zstd))
            .library(format!(
                "beamskel-record/{MCAP_RECORD_VERSION} {}",
                mcap::LIBRARY_IDENTIFIER
            ))
            // chunks are built in memory and written whole: a killed recorder leaves complete
            // records (module docs)
            .disable_seeking(true)
            // zstd on the calling thread: the recorder has one core's worth of work
            .compression_threads(0);
        let mut inner = opts.create(out).map_err(|e| mcap_err(e, Path::new("")))?;
        let mut m = BTreeMap::new();
        let _ = m.insert("record_version".into(), MCAP_RECORD_VERSION.to_string());
        let _ = m.insert(
            "protocol_version".into(),
            header.protocol_version.to_string(),
        );
        let hashes: Vec<String> = header
            .layout_hashes
            .iter()
            .map(|h| format!("{h:#018x}"))
            .collect();
        let _ = m.insert("layout_hashes".into(), hashes.join(","));
        let _ = m.insert("prefix".into(), header.prefix.clone());
        let _ = m.insert("scene".into(), header.scene.clone());
        let _ = m.insert("started_ns".into(), header.started_ns.to_string());
        inner
            .write_metadata(&Metadata {
                name: METADATA_NAME.into(),
                metadata: m,
            })
            .map_err(|e| mcap_err(e, Path::new("")))?;
        Ok(Self {
            inner: Some(inner),
            path: PathBuf::new(),
            prefix: header.prefix.clone(),
            scene: header.scene.clone(),
            options,
            raw: [None; 5],
            json: [None; 3],
            sequence: [0; 8],
            attached: Vec::new(),
        })
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<W>, RecordWriteError> {
        self.inner.as_mut().ok_or_else(|| RecordWriteError::Mcap {
            path: self.path.clone(),
            cause: "the recording was already finished".into(),
        })
    }

    fn raw_channel(&mut self, topic: Topic) -> Result<u16, RecordWriteError> {
        let i = index_of(topic);
        if let Some(id) = self.raw[i] {
            return Ok(id);
        }
        let l = TypeLayout::of(topic);
        let (schema_encoding, message_encoding) = if l.is_fixed() {
            ("ros1msg", "ros1")
        } else {
            (RAW_SCHEMA_ENCODING, RAW_ENCODING)
        };
        let name = channel_topic(&self.prefix, &self.scene, topic);
        let path = self.path.clone();
        let w = self.writer()?;
        let schema = w
            .add_schema(l.ros_name, schema_encoding, l.schema().as_bytes())
            .map_err(|e| mcap_err(e, &path))?;
        let mut md = BTreeMap::new();
        let _ = md.insert("beamskel.topic".into(), topic.as_str().into());
        let _ = md.insert("beamskel.type_name".into(), l.type_name.into());
        let _ = md.insert(
            "beamskel.layout_hash".into(),
            format!("{:#018x}", l.layout_hash),
        );
        let _ = md.insert("beamskel.size".into(), l.size.to_string());
        let _ = md.insert(
            "beamskel.protocol_version".into(),
            PROTOCOL_VERSION.to_string(),
        );
        let id = w
            .add_channel(schema, &name, message_encoding, &md)
            .map_err(|e| mcap_err(e, &path))?;
        self.raw[i] = Some(id);
        Ok(id)
    }

    fn json_channel(&mut self, topic: Topic) -> Result<u16, RecordWriteError> {
        let i = index_of(topic);
        if let Some(id) = self.json[i] {
            return Ok(id);
        }
        let schema = match topic {
            Topic::Anchors => super::json::anchors_schema(),
            Topic::Device => super::json::device_schema(),
            _ => super::json::telemetry_schema(),
        };
        let name = format!("{}/json", channel_topic(&self.prefix, &self.scene, topic));
        let type_name = format!("{}.json", TypeLayout::of(topic).type_name);
        let twin_of = channel_topic(&self.prefix, &self.scene, topic);
        let path = self.path.clone();
        let w = self.writer()?;
        let schema = w
            .add_schema(&type_name, "jsonschema", schema.to_string().as_bytes())
            .map_err(|e| mcap_err(e, &path))?;
        let mut md = BTreeMap::new();
        let _ = md.insert("beamskel.topic".into(), topic.as_str().into());
        let _ = md.insert("beamskel.twin_of".into(), twin_of);
        let id = w
            .add_channel(schema, &name, "json", &md)
            .map_err(|e| mcap_err(e, &path))?;
        self.json[i] = Some(id);
        Ok(id)
    }

    fn message(
        &mut self,
        channel: u16,
        slot: usize,
        entry: &RecordEntry,
        data: &[u8],
    ) -> Result<(), RecordWriteError> {
        let sequence = self.sequence[slot];
        self.sequence[slot] = sequence.wrapping_add(1);
        let publish_time = entry.sample.header().publish_time_ns;
        let path = self.path.clone();
        self.writer()?
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: channel,
                    sequence,
                    log_time: entry.received_ns,
                    publish_time,
                },
                data,
            )
            .map_err(|e| mcap_err(e, &path))
    }

    /// Appends one sample: its raw message, its JSON twin (when enabled) and, for the first
    /// snapshot of each scene, the attachment.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`] (I/O: the file holds every chunk finished before).
    pub fn write(&mut self, entry: &RecordEntry) -> Result<(), RecordWriteError> {
        let topic = entry.sample.topic();
        let twinned = self.options.json_twins
            && matches!(topic, Topic::Anchors | Topic::Device | Topic::Telemetry);
        let fresh = self.raw[index_of(topic)].is_none()
            || (twinned && self.json[index_of(topic)].is_none());
        if fresh {
            self.flush()?;
        }
        let raw = self.raw_channel(topic)?;
        let json = if twinned {
            Some(self.json_channel(topic)?)
        } else {
            None
        };
        if fresh {
            // a channel's schema and declaration get a chunk of their own: a damaged data
            // chunk then costs only its messages, never a channel the later chunks use
            self.flush()?;
        }
        let slot = index_of(topic);
        let (bytes, twin) = match &entry.sample {
            RecordedSample::Anchors(a) => {
                let f: AnchorFrame = a.to_frame();
                (layout::encode_anchors(&f), Some(super::json::anchors(&f)))
            }
            RecordedSample::Device(d) => {
                let f: DeviceFrame = d.to_frame();
                (layout::encode_device(&f), Some(super::json::device(&f)))
            }
            RecordedSample::Telemetry(t) => {
                let f: TelemetryFrame = t.to_frame();
                (
                    layout::encode_telemetry(&f),
                    Some(super::json::telemetry(&f)),
                )
            }
            RecordedSample::Scene { header, blob } => {
                let h = Header::from(header);
                if !self.attached.contains(&h.scene_hash) {
                    self.attached.push(h.scene_hash);
                    let path = self.path.clone();
                    self.writer()?
                        .attach(&mcap::Attachment {
                            log_time: entry.received_ns,
                            create_time: entry.received_ns,
                            name: format!("scene-{:016x}.bincode", h.scene_hash),
                            media_type: SCENE_MEDIA_TYPE.into(),
                            data: Cow::Borrowed(blob),
                        })
                        .map_err(|e| mcap_err(e, &path))?;
                }
                (layout::encode_scene(&h, blob), None)
            }
            RecordedSample::Mesh {
                header,
                anchor_sequence,
                positions,
            } => (
                layout::encode_mesh(&Header::from(header), *anchor_sequence, positions),
                None,
            ),
        };
        self.message(raw, slot, entry, &bytes)?;
        if let (Some(v), Some(id)) = (twin, json) {
            self.message(id, 5 + slot.min(2), entry, v.to_string().as_bytes())?;
        }
        Ok(())
    }

    /// Finishes the current chunk and flushes it to the file (a reader sees every sample
    /// written so far, even if the recorder is killed next).
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn flush(&mut self) -> Result<(), RecordWriteError> {
        let path = self.path.clone();
        self.writer()?.flush().map_err(|e| mcap_err(e, &path))
    }

    /// Writes the last chunk and the summary (channels, statistics, indexes) and returns the
    /// output. Dropping the writer without this also finishes the file, but loses the error.
    ///
    /// # Errors
    ///
    /// [`RecordWriteError`].
    pub fn finish(mut self) -> Result<W, RecordWriteError> {
        let path = self.path.clone();
        let mut w = self.inner.take().ok_or_else(|| RecordWriteError::Mcap {
            path: path.clone(),
            cause: "the recording was already finished".into(),
        })?;
        let _ = w.finish().map_err(|e| mcap_err(e, &path))?;
        let mut out = w.into_inner();
        out.flush()
            .map_err(|source| RecordWriteError::Io { path, source })?;
        Ok(out)
    }
}

fn mcap_err(e: mcap::McapError, path: &Path) -> RecordWriteError {
    match e {
        mcap::McapError::Io(source) => RecordWriteError::Io {
            path: path.to_owned(),
            source,
        },
        e => RecordWriteError::Mcap {
            path: path.to_owned(),
            cause: e.to_string(),
        },
    }
}

/// A channel of an MCAP recording, as read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// MCAP channel id.
    pub id: u16,
    /// MCAP topic (`/beamskel/ring/anchors`, `/beamskel/ring/anchors/json`).
    pub topic: String,
    /// Message encoding (`ros1`, `json`, `beamskel.repr_c`).
    pub message_encoding: String,
    /// Schema name (`beamskel/AnchorFrame`), empty without a schema.
    pub schema_name: String,
    /// Schema encoding (`ros1msg`, `jsonschema`, `beamskel.layout`).
    pub schema_encoding: String,
    /// Our topic, for a raw channel of this build's layout; `None` for a JSON twin or a
    /// channel this build does not read.
    pub raw_topic: Option<Topic>,
    /// Messages read so far on this channel.
    pub messages: u64,
    /// First and last `log_time` read \[ns\].
    pub log_time_span: Option<(u64, u64)>,
}

/// An attachment of an MCAP recording, as read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentInfo {
    /// Name (`scene-<hash>.bincode`).
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size \[bytes\].
    pub bytes: u64,
}

/// What one step of the MCAP reader found.
pub(super) enum Step {
    Entry(RecordEntry),
    Invalid(EntryInvalid),
    End,
    Truncated,
    Damaged(String),
    /// One top-level record (a chunk, or a record outside chunks) did not decode or failed
    /// its CRC; the framing around it is intact, so the read goes on after it.
    DamagedRecord(DamagedRecord),
    TooLarge,
}

/// A damaged top-level record of an MCAP recording that the reader skipped
/// ([`RecordReadError::DamagedRecord`](super::RecordReadError::DamagedRecord)).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamagedRecord {
    /// Byte offset of the record in the file (its opcode).
    pub offset: u64,
    /// The record's MCAP opcode (6 = a chunk).
    pub opcode: u8,
    /// A chunk's message log-time span \[ns\] from its header (`None` for other records, or a
    /// header too short to hold it).
    pub log_time_span: Option<(u64, u64)>,
    /// What the MCAP reader said (`bad chunk CRC`, a decompression error, ...).
    pub cause: String,
}

impl core::fmt::Display for DamagedRecord {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match (self.opcode, self.log_time_span) {
            (mcap::records::op::CHUNK, Some((a, b))) => write!(
                f,
                "the chunk at byte {} (messages logged {a}..{b} ns) is damaged ({}); its messages are skipped",
                self.offset, self.cause
            ),
            (mcap::records::op::CHUNK, None) => write!(
                f,
                "the chunk at byte {} is damaged ({}); its messages are skipped",
                self.offset, self.cause
            ),
            (op, _) => write!(
                f,
                "the record (opcode {op:#04x}) at byte {} is damaged ({}); it is skipped",
                self.offset, self.cause
            ),
        }
    }
}

/// The reading side (inside [`RecordReader`](super::RecordReader)).
pub(super) struct McapIn {
    reader: LinearReader,
    /// File offset of the next top-level record the splitter reads.
    offset: u64,
    /// The footer was fed: the end magic follows.
    after_footer: bool,
    /// The top-level record fed last.
    current: Option<Fed>,
    schemas: BTreeMap<u16, (String, String)>,
    pub(super) channels: BTreeMap<u16, ChannelInfo>,
    pub(super) attachments: Vec<AttachmentInfo>,
    /// The data section ended (DataEnd seen): the summary follows.
    pub(super) data_end: bool,
    /// The end magic was read: the file is complete.
    pub(super) complete: bool,
}

const READ_SIZE: usize = 1 << 20;
/// Most bytes a top-level record may claim (a chunk: its header plus at most
/// [`MAX_ENTRY_BYTES`] of data).
const MAX_RECORD_BYTES: u64 = MAX_ENTRY_BYTES + (1 << 16);

fn reader_options() -> LinearReaderOptions {
    LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_ENTRY_BYTES as usize)
}

/// A top-level record as the splitter fed it.
#[derive(Debug, Clone, Copy)]
struct Fed {
    offset: u64,
    opcode: u8,
    /// A chunk's message log-time span \[ns\] (from its header).
    times: Option<(u64, u64)>,
}

/// Why the splitter could not feed a record.
enum FeedError {
    /// A record claims more than `MAX_RECORD_BYTES`, or the input's limit was hit.
    TooLarge,
    /// The input failed.
    Io(String),
}

impl FeedError {
    fn into_step(self) -> Step {
        match self {
            FeedError::TooLarge => Step::TooLarge,
            FeedError::Io(cause) => Step::Damaged(cause),
        }
    }
}

/// Reads until `buf` is full or the input ends; the bytes read.
fn read_full<R: Read>(input: &mut Counting<R>, buf: &mut [u8]) -> Result<usize, FeedError> {
    let mut k = 0;
    while k < buf.len() {
        match input.read(&mut buf[k..]) {
            Ok(0) => break,
            Ok(n) => k += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) if input.over_limit => return Err(FeedError::TooLarge),
            Err(e) => return Err(FeedError::Io(e.to_string())),
        }
    }
    Ok(k)
}

fn hex(s: &str) -> Option<u64> {
    u64::from_str_radix(s.trim().trim_start_matches("0x"), 16).ok()
}

impl McapIn {
    /// Reads the MCAP header and the metadata record (the magic was read into `input` by the
    /// caller and is fed here).
    pub(super) fn open<R: Read>(
        input: &mut Counting<R>,
        magic: [u8; 8],
    ) -> Result<(Self, RecordHeader), RecordReadError> {
        let reader = LinearReader::new_with_options(reader_options());
        let mut me = Self {
            reader,
            offset: 8,
            after_footer: false,
            current: None,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            attachments: Vec::new(),
            data_end: false,
            complete: false,
        };
        me.reader.insert(8).copy_from_slice(&magic);
        me.reader.notify_read(8);
        let foreign = |cause: String| RecordReadError::BadHeader { cause };
        loop {
            let Some(ev) = me.reader.next_event() else {
                return Err(foreign(
                    "the MCAP file ends before its recording metadata".into(),
                ));
            };
            match ev {
                Err(e) => return Err(foreign(format!("the MCAP file's start: {e}"))),
                Ok(LinearReadEvent::ReadRequest(_)) => {
                    if let Err(e) = me.feed(input) {
                        let cause = match e {
                            FeedError::Io(c) => c,
                            FeedError::TooLarge => "the first record is too large".to_owned(),
                        };
                        return Err(foreign(cause));
                    }
                }
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    if opcode == mcap::records::op::HEADER {
                        continue;
                    }
                    if opcode != mcap::records::op::METADATA || data.len() > MAX_HEADER_BYTES {
                        return Err(RecordReadError::ForeignMcap);
                    }
                    let Ok(Record::Metadata(m)) = mcap::parse_record(opcode, data) else {
                        return Err(RecordReadError::ForeignMcap);
                    };
                    if m.name != METADATA_NAME {
                        return Err(RecordReadError::ForeignMcap);
                    }
                    let header = header_of(&m.metadata).map_err(foreign)?;
                    return Ok((me, header));
                }
            }
        }
    }

    /// Feeds the linear reader the next whole top-level record (opcode, length, body), or the
    /// end magic after the footer, read in steps of at most `READ_SIZE` (a claimed length is
    /// never allocated before the bytes are there). At the end of the input it tells the
    /// reader so (a record cut short is then its truncation).
    fn feed<R: Read>(&mut self, input: &mut Counting<R>) -> Result<(), FeedError> {
        if self.after_footer {
            let buf = self.reader.insert(8);
            let k = read_full(input, buf)?;
            self.reader.notify_read(k);
            if k < 8 {
                self.reader.notify_read(0);
            }
            return Ok(());
        }
        let buf = self.reader.insert(9);
        let k = read_full(input, buf)?;
        if k < 9 {
            self.reader.notify_read(k);
            self.reader.notify_read(0);
            return Ok(());
        }
        let opcode = buf[0];
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&buf[1..9]);
        let len = u64::from_le_bytes(len_bytes);
        self.reader.notify_read(9);
        if len > MAX_RECORD_BYTES {
            return Err(FeedError::TooLarge);
        }
        let start = self.offset;
        self.offset = start.saturating_add(9).saturating_add(len);
        let mut times = None;
        let mut left = len;
        let mut first = true;
        while left > 0 {
            let n = left.min(READ_SIZE as u64) as usize;
            let buf = self.reader.insert(n);
            let k = read_full(input, buf)?;
            if first && opcode == mcap::records::op::CHUNK && k >= 16 {
                let mut a = [0u8; 8];
                let mut b = [0u8; 8];
                a.copy_from_slice(&buf[0..8]);
                b.copy_from_slice(&buf[8..16]);
                times = Some((u64::from_le_bytes(a), u64::from_le_bytes(b)));
            }
            first = false;
            self.reader.notify_read(k);
            if k < n {
                self.reader.notify_read(0);
                break;
            }
            left -= n as u64;
        }
        self.current = Some(Fed {
            offset: start,
            opcode,
            times,
        });
        if opcode == mcap::records::op::FOOTER {
            self.after_footer = true;
        }
        Ok(())
    }

    /// A record that did not decode. Inside a known record whose framing is intact (the
    /// splitter read it whole by its length) the read goes on after it: `reset` starts a new
    /// linear reader at the next record (the old one is stuck in the bad chunk). Else (an
    /// unknown opcode: the framing is lost; the footer) the read ends.
    fn damaged(&mut self, cause: String, reset: bool) -> Step {
        use mcap::records::op;
        match self.current {
            Some(Fed {
                offset,
                opcode,
                times,
            }) if (op::HEADER..=op::DATA_END).contains(&opcode) && opcode != op::FOOTER => {
                if reset {
                    self.reader = LinearReader::new_with_options(
                        reader_options().with_skip_start_magic(true),
                    );
                }
                Step::DamagedRecord(DamagedRecord {
                    offset,
                    opcode,
                    log_time_span: times,
                    cause,
                })
            }
            _ => Step::Damaged(cause),
        }
    }

    /// The next sample (or what stopped the read).
    pub(super) fn next<R: Read>(&mut self, input: &mut Counting<R>) -> Step {
        loop {
            let Some(ev) = self.reader.next_event() else {
                self.complete = true;
                return Step::End;
            };
            let (opcode, data) = match ev {
                Err(mcap::McapError::UnexpectedEof) => return Step::Truncated,
                Err(mcap::McapError::RecordTooLarge { .. } | mcap::McapError::ChunkTooLarge(_)) => {
                    return Step::TooLarge;
                }
                Err(e) => {
                    let cause = e.to_string();
                    return self.damaged(cause, true);
                }
                Ok(LinearReadEvent::ReadRequest(_)) => {
                    if let Err(e) = self.feed(input) {
                        return e.into_step();
                    }
                    continue;
                }
                Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            };
            // only the records read here are parsed; indexes and statistics are redundant
            use mcap::records::op;
            if !matches!(
                opcode,
                op::SCHEMA | op::CHANNEL | op::MESSAGE | op::ATTACHMENT | op::DATA_END
            ) {
                continue;
            }
            let record = match mcap::parse_record(opcode, data) {
                Ok(r) => r,
                Err(e) => {
                    let cause = e.to_string();
                    return self.damaged(cause, false);
                }
            };
            match record {
                Record::Schema { header, .. } => {
                    let _ = self
                        .schemas
                        .insert(header.id, (header.name, header.encoding));
                }
                Record::Channel(c) => {
                    let (schema_name, schema_encoding) =
                        self.schemas.get(&c.schema_id).cloned().unwrap_or_default();
                    let raw_topic = raw_topic_of(&c.metadata, &c.message_encoding);
                    let _ = self.channels.entry(c.id).or_insert(ChannelInfo {
                        id: c.id,
                        topic: c.topic,
                        message_encoding: c.message_encoding,
                        schema_name,
                        schema_encoding,
                        raw_topic,
                        messages: 0,
                        log_time_span: None,
                    });
                }
                Record::Attachment { header, data, .. } => {
                    self.attachments.push(AttachmentInfo {
                        name: header.name,
                        media_type: header.media_type,
                        bytes: data.len() as u64,
                    });
                }
                Record::DataEnd(_) => self.data_end = true,
                Record::Message { header, data } => {
                    let Some(ch) = self.channels.get_mut(&header.channel_id) else {
                        return Step::Invalid(EntryInvalid::UnknownChannel(header.channel_id));
                    };
                    ch.messages += 1;
                    let t = header.log_time;
                    ch.log_time_span = Some(match ch.log_time_span {
                        None => (t, t),
                        Some((a, b)) => (a.min(t), b.max(t)),
                    });
                    let Some(topic) = ch.raw_topic else {
                        continue; // a JSON twin or a foreign channel
                    };
                    return match sample_of(topic, &data) {
                        Ok(sample) => Step::Entry(RecordEntry {
                            received_ns: t,
                            sample,
                        }),
                        Err(e) => Step::Invalid(EntryInvalid::Raw(e)),
                    };
                }
                _ => {}
            }
        }
    }
}

/// The topic of a raw channel of this build's layout.
fn raw_topic_of(md: &BTreeMap<String, String>, encoding: &str) -> Option<Topic> {
    let topic = Topic::ALL
        .into_iter()
        .find(|t| md.get("beamskel.topic").map(String::as_str) == Some(t.as_str()))?;
    let l = TypeLayout::of(topic);
    let ours = md.get("beamskel.type_name").map(String::as_str) == Some(l.type_name)
        && md.get("beamskel.layout_hash").and_then(|h| hex(h)) == Some(l.layout_hash);
    let enc = if l.is_fixed() { "ros1" } else { RAW_ENCODING };
    (ours && encoding == enc).then_some(topic)
}

fn sample_of(topic: Topic, data: &[u8]) -> Result<RecordedSample, layout::RawDecodeError> {
    Ok(match topic {
        Topic::Anchors => RecordedSample::Anchors((&layout::decode_anchors(data)?).into()),
        Topic::Device => RecordedSample::Device((&layout::decode_device(data)?).into()),
        Topic::Telemetry => RecordedSample::Telemetry((&layout::decode_telemetry(data)?).into()),
        Topic::Scene => {
            let (h, blob) = layout::decode_scene(data)?;
            RecordedSample::Scene {
                header: (&h).into(),
                blob: blob.to_vec(),
            }
        }
        Topic::Mesh => {
            let (h, anchor_sequence, positions) = layout::decode_mesh(data)?;
            RecordedSample::Mesh {
                header: (&h).into(),
                anchor_sequence,
                positions,
            }
        }
    })
}

fn header_of(m: &BTreeMap<String, String>) -> Result<RecordHeader, String> {
    let get = |k: &str| m.get(k).ok_or_else(|| format!("the metadata has no {k:?}"));
    let num = |k: &str| -> Result<u64, String> {
        get(k)?
            .parse::<u64>()
            .map_err(|_| format!("the metadata's {k:?} is not a number"))
    };
    let hashes: Vec<u64> = get("layout_hashes")?
        .split(',')
        .map(|h| hex(h).ok_or_else(|| "the metadata's layout_hashes are not hex".to_owned()))
        .collect::<Result<_, _>>()?;
    let layout_hashes: [u64; 5] = hashes
        .try_into()
        .map_err(|_| "the metadata's layout_hashes are not five".to_owned())?;
    Ok(RecordHeader {
        magic: MCAP_MAGIC,
        record_version: u32::try_from(num("record_version")?).unwrap_or(u32::MAX),
        protocol_version: u32::try_from(num("protocol_version")?).unwrap_or(u32::MAX),
        layout_hashes,
        prefix: get("prefix")?.clone(),
        scene: get("scene")?.clone(),
        started_ns: num("started_ns")?,
    })
}
