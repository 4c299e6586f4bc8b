//! `deform info FILE`: what a recording holds, like `ros2 bag info`: format, size, namespace,
//! time span, channels with their encodings, schemas and message counts, attachments, the
//! scene snapshot, and whether the file was finished.
//!
//! ```text
//! read every entry (the same reader as replay / export-forces: a cut file counts its
//!   complete chunks or entries, invalid entries are counted, damage ends the read)
//! per topic: samples; over all: first and last receive time; the first scene snapshot decoded
//! MCAP: the channels (JSON twins included) and attachments the reader met, finished = the
//!   data section ended and the end magic was read
//! ```
use std::collections::BTreeMap;

use anyhow::Result;
use schemars::JsonSchema;
use serde::Serialize;
use serde_json::Value;
use shm_protocol::record::{RecordFormat, RecordedSample, layout::TypeLayout};
use shm_protocol::{Header, SceneSnapshot, Topic};

use super::recording::Recording;
use crate::cli::InfoArgs;

/// `deform info --json`: what a recording holds.
#[derive(Debug, Serialize, JsonSchema)]
pub struct InfoReport {
    /// The file read.
    pub file: std::path::PathBuf,
    /// `mcap` or `bincode`.
    pub format: String,
    /// The recording format's version.
    pub record_version: u32,
    /// File size [bytes].
    pub bytes: u64,
    /// The recorded namespace's prefix.
    pub prefix: String,
    /// The recorded namespace's scene name.
    pub scene_name: String,
    /// When the recorder started (CLOCK_MONOTONIC of the recorder) [ns].
    pub started_ns: u64,
    /// The first receive time [ns]; null without samples.
    pub first_ns: Option<u64>,
    /// The last receive time [ns]; null without samples.
    pub last_ns: Option<u64>,
    /// last_ns - first_ns [s].
    pub duration_s: f64,
    /// Samples read (a cut file: its complete part).
    pub samples: u64,
    /// Samples per topic.
    pub topics: BTreeMap<String, u64>,
    /// The channels (MCAP: every channel met, JSON twins included; bincode: one per topic).
    pub channels: Vec<ChannelInfo>,
    /// The attachments (MCAP).
    pub attachments: Vec<AttachmentInfo>,
    /// The first scene snapshot, decoded; null when the recording holds none.
    pub scene: Option<SceneInfo>,
    /// Whether the file was finished (MCAP: the summary and end magic were read).
    pub finished: bool,
    /// Where a cut file ends, in words; null for a whole file.
    pub truncation: Option<String>,
    /// Entries skipped as invalid.
    pub invalid_entries: u64,
    /// Damage that ended the read, in words; null when none.
    pub damage: Option<String>,
}

/// One channel of a recording.
#[derive(Debug, Serialize, JsonSchema)]
pub struct ChannelInfo {
    /// The MCAP channel id (absent for bincode recordings).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<u16>,
    /// The channel's topic.
    pub topic: String,
    /// `ros1`, `json` or `bincode`.
    pub message_encoding: String,
    /// The schema's name.
    pub schema_name: String,
    /// The schema's encoding (`ros1msg`, `jsonschema`, or empty).
    pub schema_encoding: String,
    /// Messages on the channel.
    pub messages: u64,
    /// Whether `deform replay` / `export-forces` read this channel (the raw channels).
    pub read_by_deform: bool,
}

/// One attachment of an MCAP recording.
#[derive(Debug, Serialize, JsonSchema)]
pub struct AttachmentInfo {
    /// Its name.
    pub name: String,
    /// Its media type.
    pub media_type: String,
    /// Its size [bytes].
    pub bytes: u64,
}

/// The first scene snapshot of a recording.
#[derive(Debug, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum SceneInfo {
    /// The snapshot decoded.
    Decoded {
        /// The scene's name.
        name: String,
        /// Mesh vertices.
        vertices: usize,
        /// Mesh triangles.
        triangles: usize,
        /// Anchors.
        anchors: usize,
        /// The servo rate [Hz].
        rate_hz: f64,
        /// The scene hash, `0x` and 16 hex digits.
        scene_hash: String,
        /// The snapshot's size [bytes].
        blob_bytes: usize,
    },
    /// The snapshot did not decode.
    Undecodable {
        /// Why.
        error: String,
        /// The snapshot's size [bytes].
        blob_bytes: usize,
    },
}

pub fn run(args: &InfoArgs) -> Result<()> {
    let mut r = Recording::open(&args.file)?;
    let header = r.header().clone();
    let mut topics: BTreeMap<String, u64> = BTreeMap::new();
    let mut span: Option<(u64, u64)> = None;
    let mut scene: Option<SceneInfo> = None;
    let mut samples = 0u64;
    while let Some(e) = r.next()? {
        samples += 1;
        *topics
            .entry(e.sample.topic().as_str().to_string())
            .or_default() += 1;
        let t = e.received_ns;
        span = Some(span.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        if scene.is_none()
            && let RecordedSample::Scene { header, blob } = &e.sample
        {
            let h = Header::from(header);
            scene = Some(match SceneSnapshot::decode(blob, h.scene_hash) {
                Ok(s) => SceneInfo::Decoded {
                    name: s.name,
                    vertices: s.positions.len(),
                    triangles: s.triangles.len(),
                    anchors: s.anchors.len(),
                    rate_hz: s.rate_hz,
                    scene_hash: format!("{:#018x}", h.scene_hash),
                    blob_bytes: blob.len(),
                },
                Err(e) => SceneInfo::Undecodable {
                    error: e.to_string(),
                    blob_bytes: blob.len(),
                },
            });
        }
    }
    r.report("info");
    let reader = r.reader();
    let format = reader.format();
    let bytes = std::fs::metadata(&args.file).map_or(0, |m| m.len());
    let channels: Vec<ChannelInfo> = if format == RecordFormat::Mcap {
        reader
            .channels()
            .iter()
            .map(|c| ChannelInfo {
                id: Some(c.id),
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                schema_name: c.schema_name.clone(),
                schema_encoding: c.schema_encoding.clone(),
                messages: c.messages,
                read_by_deform: c.raw_topic.is_some(),
            })
            .collect()
    } else {
        Topic::ALL
            .iter()
            .filter_map(|t| {
                let n = *topics.get(t.as_str())?;
                Some(ChannelInfo {
                    id: None,
                    topic: t.as_str().to_string(),
                    message_encoding: "bincode".into(),
                    schema_name: TypeLayout::of(*t).type_name.to_string(),
                    schema_encoding: String::new(),
                    messages: n,
                    read_by_deform: true,
                })
            })
            .collect()
    };
    let attachments: Vec<AttachmentInfo> = reader
        .attachments()
        .iter()
        .map(|a| AttachmentInfo {
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            bytes: a.bytes,
        })
        .collect();
    let truncation = reader.truncation().map(|t| t.to_string());
    let finished = match reader.finalised() {
        Some(f) => f,
        None => truncation.is_none() && r.damage().is_none(),
    };
    let duration_s = span.map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9);
    let report = InfoReport {
        file: args.file.clone(),
        format: format.as_str().to_string(),
        record_version: header.record_version,
        bytes,
        prefix: header.prefix.clone(),
        scene_name: header.scene.clone(),
        started_ns: header.started_ns,
        first_ns: span.map(|s| s.0),
        last_ns: span.map(|s| s.1),
        duration_s,
        samples,
        topics,
        channels,
        attachments,
        scene,
        finished,
        truncation,
        invalid_entries: r.invalid(),
        damage: r.damage().map(str::to_string),
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    // the table reads the same values, through their JSON form
    let scene: Option<Value> = report
        .scene
        .as_ref()
        .map(serde_json::to_value)
        .transpose()?;
    let channels: Vec<Value> = report
        .channels
        .iter()
        .map(serde_json::to_value)
        .collect::<Result<_, _>>()?;
    let attachments: Vec<Value> = report
        .attachments
        .iter()
        .map(serde_json::to_value)
        .collect::<Result<_, _>>()?;
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{k:<14}{v}\n"));
    line("File:", args.file.display().to_string());
    line(
        "Format:",
        format!(
            "{} (record version {}){}",
            format.as_str(),
            header.record_version,
            if finished {
                ", finished"
            } else {
                ", NOT finished (cut or damaged; the complete part is counted)"
            }
        ),
    );
    line(
        "Size:",
        format!("{:.3} MB ({bytes} bytes)", bytes as f64 * 1e-6),
    );
    line("Namespace:", format!("{}/{}", header.prefix, header.scene));
    line("Duration:", format!("{duration_s:.3} s"));
    if let Some((a, b)) = span {
        line(
            "Start:",
            format!("{a} ns (CLOCK_MONOTONIC of the recorder)"),
        );
        line("End:", format!("{b} ns"));
    }
    line("Samples:", samples.to_string());
    if let Some(s) = &scene {
        line(
            "Scene:",
            match s.get("error") {
                Some(e) => format!("undecodable snapshot: {e}"),
                None => format!(
                    "{} ({} vertices, {} triangles, {} anchors, {} Hz, hash {})",
                    s["name"],
                    s["vertices"],
                    s["triangles"],
                    s["anchors"],
                    s["rate_hz"],
                    s["scene_hash"]
                ),
            },
        );
    }
    for (i, c) in channels.iter().enumerate() {
        let schema = match c["schema_encoding"].as_str() {
            Some("") | None => c["schema_name"].as_str().unwrap_or("").to_owned(),
            Some(enc) => format!("{} ({enc})", c["schema_name"].as_str().unwrap_or("")),
        };
        line(
            if i == 0 { "Channels:" } else { "" },
            format!(
                "Topic: {} | Type: {schema} | Encoding: {} | Count: {}",
                c["topic"].as_str().unwrap_or(""),
                c["message_encoding"].as_str().unwrap_or(""),
                c["messages"]
            ),
        );
    }
    for (i, a) in attachments.iter().enumerate() {
        line(
            if i == 0 { "Attachments:" } else { "" },
            format!(
                "{} ({}, {} bytes)",
                a["name"].as_str().unwrap_or(""),
                a["media_type"].as_str().unwrap_or(""),
                a["bytes"]
            ),
        );
    }
    print!("{out}");
    Ok(())
}
