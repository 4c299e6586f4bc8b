//! `deform record`: every sample of every topic of one namespace, with its receive time, into
//! a versioned bincode file (format: `shm_protocol::record`).
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde_json::json;
use shm_protocol::Topic;
use shm_protocol::record::{RecordEntry, RecordHeader, RecordWriter};

use super::InputError;
use super::shm::{self, TopicReader};
use crate::cli::RecordArgs;

pub fn run(args: &RecordArgs) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(InputError(format!("--seconds {} must be > 0", args.seconds)).into());
    }
    let names = shm::names(&args.ns)?;
    let node = shm::node()?;
    let wanted: Vec<Topic> = if args.topics.is_empty() {
        Topic::ALL.to_vec()
    } else {
        args.topics.iter().map(|t| Topic::from(*t)).collect()
    };
    let mut readers = Vec::new();
    let mut absent = Vec::new();
    for t in wanted {
        match TopicReader::open(&node, &names, t) {
            Ok(r) => readers.push((t, r)),
            Err(e)
                if e.downcast_ref::<InputError>().is_some()
                    && e.to_string().starts_with("no such topic") =>
            {
                absent.push(t.as_str())
            }
            Err(e) => return Err(e),
        }
    }
    if readers.is_empty() {
        return Err(InputError(format!(
            "none of the topics exist under {}/{}; is haptic-server running? (`deform topics` lists what exists)",
            names.prefix(),
            names.scene()
        ))
        .into());
    }
    if !absent.is_empty() {
        eprintln!(
            "deform record: not recording {} (no such topic)",
            absent.join(", ")
        );
    }
    let started = shm::now_ns();
    let mut writer = RecordWriter::create(
        &args.output,
        &RecordHeader::new(names.prefix(), names.scene(), started),
    )
    .with_context(|| format!("creating {}", args.output.display()))?;
    let end = Instant::now() + Duration::from_secs_f64(args.seconds);
    let mut counts: BTreeMap<&'static str, u64> = BTreeMap::new();
    let mut progress = shm::Progress::new("record");
    let poll = Duration::from_micros(200);
    while Instant::now() < end {
        let mut any = false;
        for (t, r) in &readers {
            while let Some(s) = r.receive()? {
                any = true;
                writer.write(&RecordEntry {
                    received_ns: shm::now_ns(),
                    sample: s.to_recorded(),
                })?;
                *counts.entry(t.as_str()).or_default() += 1;
            }
        }
        progress.tick(|| {
            format!(
                "{} samples, {:.0} s left",
                counts.values().sum::<u64>(),
                (end - Instant::now()).as_secs_f64()
            )
        });
        if !any {
            std::thread::sleep(poll);
        }
    }
    writer.flush()?;
    let total: u64 = counts.values().sum();
    if total == 0 {
        return Err(InputError(format!(
            "nothing published under {}/{} within {} s; the file {} holds only the header",
            names.prefix(),
            names.scene(),
            args.seconds,
            args.output.display()
        ))
        .into());
    }
    if args.json {
        println!(
            "{}",
            json!({ "file": args.output, "seconds": args.seconds, "samples": total, "topics": counts })
        );
    } else {
        let per: Vec<String> = counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
        println!(
            "recorded {total} samples in {:.1} s to {} ({})",
            args.seconds,
            args.output.display(),
            per.join(", ")
        );
    }
    Ok(())
}
