//! `deform record`: every sample of every topic of one namespace, with its receive time, into
//! an MCAP file (format: `shm_protocol::record`, docs/recordings.md).
//!
//! ```text
//! install the SIGINT/SIGTERM/SIGQUIT latch (iceoryx2-bb-posix's handler), say "recording ..."
//! until --duration-s has passed (or, without it, forever):
//!   drain every topic (invalid samples are skipped and counted, TopicReader)
//!   write each sample as one message (and its JSON twin); finish the chunk and flush at
//!   least every 100 ms
//!   SIGINT/SIGTERM/SIGQUIT? stop
//! finish: the last chunk, the summary (channels, statistics, indexes); print the summary
//! ```
//!
//! A signal ends the recording between two samples and the summary is written, so the file is
//! complete. A SIGKILL or a full disk can cut the last chunk; readers then use every complete
//! chunk before it (`RecordReader::truncation`). The flush interval bounds what a SIGKILL loses
//! to 100 ms.
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use anyhow::Result;
use iceoryx2_bb_posix::signal::{NonFatalFetchableSignal, SignalHandler};
use shm_protocol::Topic;
use shm_protocol::record::{McapRecordWriter, McapWriteOptions, RecordEntry, RecordHeader};

use super::shm::{self, TopicReader};
use super::{NoSuchTopic, RuntimeError};
use crate::cli::RecordArgs;

/// `deform record --json`: what was written.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct RecordSummary {
    /// The file written.
    pub file: std::path::PathBuf,
    /// Always `mcap`.
    pub format: String,
    /// File size [bytes].
    pub bytes: u64,
    /// How long it recorded [s].
    pub seconds: f64,
    /// Samples written.
    pub samples: u64,
    /// Samples written per topic.
    pub topics: BTreeMap<String, u64>,
    /// Samples skipped as invalid (another protocol or layout, inconsistent lengths).
    pub rejected: u64,
    /// `duration` (--duration-s ended) or `signal` (SIGINT, SIGTERM or SIGQUIT).
    pub stopped: String,
}

/// Whether SIGINT, SIGTERM or SIGQUIT arrived since the last call (other captured signals,
/// e.g. SIGTSTP, are ignored).
fn stop_requested() -> bool {
    matches!(
        SignalHandler::last_signal(),
        Some(
            NonFatalFetchableSignal::Interrupt
                | NonFatalFetchableSignal::Terminate
                | NonFatalFetchableSignal::TerminalQuit
        )
    )
}

/// How long `record` waits for a free subscriber slot of each topic when other readers hold
/// them all (then one line naming the fix, exit 1).
const SLOT_WAIT: Duration = Duration::from_secs(5);

/// Buffered entries reach the file at least this often.
const FLUSH_EVERY: Duration = Duration::from_millis(100);

pub fn run(args: &RecordArgs) -> Result<()> {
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
        match TopicReader::open_waiting(&node, &names, t, "record", SLOT_WAIT) {
            Ok(r) => readers.push((t, r)),
            Err(e) if e.downcast_ref::<NoSuchTopic>().is_some() => absent.push(t.as_str()),
            Err(e) => return Err(e),
        }
    }
    if readers.is_empty() {
        return Err(NoSuchTopic(format!(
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
    let mut writer = McapRecordWriter::create(
        &args.output,
        &RecordHeader::new(names.prefix(), names.scene(), started),
        McapWriteOptions {
            json_twins: !args.no_json,
            compress: !args.no_compression,
        },
    )
    // the error names the file and the cause; a chain would repeat the cause
    .map_err(|e| anyhow::anyhow!("{e}; check the path and the free space"))?;
    // From here on SIGINT, SIGTERM and SIGQUIT (with iceoryx2's other fetchable signals) only
    // set a flag that the loop polls (`stop_requested`).
    let _ = SignalHandler::last_signal();
    let recording: Vec<&str> = readers.iter().map(|(t, _)| t.as_str()).collect();
    let begin = Instant::now();
    let end = args.seconds.map(|s| begin + Duration::from_secs_f64(s));
    eprintln!(
        "deform record: recording {} to {} {}",
        recording.join(", "),
        args.output.display(),
        match args.seconds {
            Some(s) => format!("for {s} s (Ctrl-C stops early)"),
            None => "until Ctrl-C".to_owned(),
        }
    );
    let mut counts: BTreeMap<&'static str, u64> = BTreeMap::new();
    let mut progress = shm::Progress::new("record");
    let poll = Duration::from_micros(200);
    let mut last_flush = Instant::now();
    let mut signalled = false;
    let write_err = |e: shm_protocol::record::RecordWriteError| {
        // `{e}` names the file and the cause (a chain would repeat the cause)
        anyhow::anyhow!(
            "{e}; the file holds every chunk written before (readers use them and report the cut)"
        )
    };
    while end.is_none_or(|e| Instant::now() < e) {
        if stop_requested() {
            signalled = true;
            break;
        }
        let mut any = false;
        for (t, r) in &readers {
            while let Some(s) = r.receive()? {
                any = true;
                writer
                    .write(&RecordEntry {
                        received_ns: shm::now_ns(),
                        sample: s.to_recorded(),
                    })
                    .map_err(write_err)?;
                *counts.entry(t.as_str()).or_default() += 1;
            }
        }
        if last_flush.elapsed() >= FLUSH_EVERY {
            writer.flush().map_err(write_err)?;
            last_flush = Instant::now();
        }
        progress.tick(|| {
            let n = counts.values().sum::<u64>();
            match end {
                Some(e) => format!(
                    "{n} samples, {:.0} s left",
                    e.saturating_duration_since(Instant::now()).as_secs_f64()
                ),
                None => format!("{n} samples, Ctrl-C stops"),
            }
        });
        if !any {
            std::thread::sleep(poll);
        }
    }
    drop(writer.finish().map_err(write_err)?);
    let seconds = begin.elapsed().as_secs_f64();
    let total: u64 = counts.values().sum();
    let rejected: u64 = readers.iter().map(|(_, r)| r.rejected()).sum();
    if total == 0 {
        return Err(RuntimeError(format!(
            "nothing published under {}/{} within {seconds:.1} s; the file {} holds no sample",
            names.prefix(),
            names.scene(),
            args.output.display()
        ))
        .into());
    }
    let stopped = if signalled { "signal" } else { "duration" };
    let bytes = std::fs::metadata(&args.output).map_or(0, |m| m.len());
    if args.json {
        let summary = RecordSummary {
            file: args.output.clone(),
            format: "mcap".into(),
            bytes,
            seconds,
            samples: total,
            topics: counts.iter().map(|(k, v)| ((*k).to_string(), *v)).collect(),
            rejected,
            stopped: stopped.into(),
        };
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        let per: Vec<String> = counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
        println!(
            "recorded {total} samples in {seconds:.1} s to {} ({:.2} MB MCAP; {}){}{}",
            args.output.display(),
            bytes as f64 * 1e-6,
            per.join(", "),
            if rejected > 0 {
                format!(", {rejected} invalid samples skipped")
            } else {
                String::new()
            },
            if signalled {
                ", stopped by a signal"
            } else {
                ""
            }
        );
    }
    Ok(())
}
