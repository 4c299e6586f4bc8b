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
use serde_json::{Value, json};
use shm_protocol::record::{RecordFormat, RecordedSample, layout::TypeLayout};
use shm_protocol::{Header, SceneSnapshot, Topic};

use super::recording::Recording;
use crate::cli::InfoArgs;

pub fn run(args: &InfoArgs) -> Result<()> {
    let mut r = Recording::open(&args.file)?;
    let header = r.header().clone();
    let mut topics: BTreeMap<&'static str, u64> = BTreeMap::new();
    let mut span: Option<(u64, u64)> = None;
    let mut scene: Option<Value> = None;
    let mut samples = 0u64;
    while let Some(e) = r.next()? {
        samples += 1;
        *topics.entry(e.sample.topic().as_str()).or_default() += 1;
        let t = e.received_ns;
        span = Some(span.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        if scene.is_none()
            && let RecordedSample::Scene { header, blob } = &e.sample
        {
            let h = Header::from(header);
            scene = Some(match SceneSnapshot::decode(blob, h.scene_hash) {
                Ok(s) => json!({
                    "name": s.name,
                    "vertices": s.positions.len(),
                    "triangles": s.triangles.len(),
                    "anchors": s.anchors.len(),
                    "rate_hz": s.rate_hz,
                    "scene_hash": format!("{:#018x}", h.scene_hash),
                    "blob_bytes": blob.len(),
                }),
                Err(e) => json!({ "error": e.to_string(), "blob_bytes": blob.len() }),
            });
        }
    }
    r.report("info");
    let reader = r.reader();
    let format = reader.format();
    let bytes = std::fs::metadata(&args.file).map_or(0, |m| m.len());
    let channels: Vec<Value> = if format == RecordFormat::Mcap {
        reader
            .channels()
            .iter()
            .map(|c| {
                json!({ "id": c.id, "topic": c.topic, "message_encoding": c.message_encoding,
                        "schema_name": c.schema_name, "schema_encoding": c.schema_encoding,
                        "messages": c.messages, "read_by_deform": c.raw_topic.is_some() })
            })
            .collect()
    } else {
        Topic::ALL
            .iter()
            .filter_map(|t| {
                let n = *topics.get(t.as_str())?;
                Some(json!({ "topic": t.as_str(), "message_encoding": "bincode",
                             "schema_name": TypeLayout::of(*t).type_name, "schema_encoding": "",
                             "messages": n, "read_by_deform": true }))
            })
            .collect()
    };
    let attachments: Vec<Value> = reader
        .attachments()
        .iter()
        .map(|a| json!({ "name": a.name, "media_type": a.media_type, "bytes": a.bytes }))
        .collect();
    let truncation = reader.truncation().map(|t| t.to_string());
    let finished = match reader.finalised() {
        Some(f) => f,
        None => truncation.is_none() && r.damage().is_none(),
    };
    let duration_s = span.map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9);
    let v = json!({
        "file": args.file,
        "format": format.as_str(),
        "record_version": header.record_version,
        "bytes": bytes,
        "prefix": header.prefix,
        "scene_name": header.scene,
        "started_ns": header.started_ns,
        "first_ns": span.map(|s| s.0),
        "last_ns": span.map(|s| s.1),
        "duration_s": duration_s,
        "samples": samples,
        "topics": topics,
        "channels": channels,
        "attachments": attachments,
        "scene": scene,
        "finished": finished,
        "truncation": truncation,
        "invalid_entries": r.invalid(),
        "damage": r.damage(),
    });
    if args.json {
        println!("{v}");
        return Ok(());
    }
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
