//! `deform stats TOPIC`: rate, inter-arrival jitter, latency from the payload's time stamps
//! and sequence gaps, measured by a polling subscriber.
//!
//! ```text
//! rate              (n - 1) / (t_recv,last - t_recv,first)              [Hz]
//! inter-arrival     t_recv,i - t_recv,i-1; jitter = its standard deviation [us]
//! transport latency t_recv - header.publish_time_ns                     [us]
//! end-to-end        t_recv - header.device_time_ns (device read -> here) [us]
//! gaps              sequence jumps > 1; missing = sum of (jump - 1); restarts = jumps < 0
//! ```
//!
//! All times are `CLOCK_MONOTONIC`; the receive time is taken when the poll finds the sample,
//! so latencies include up to one poll interval (`--poll-us`, default 100 us).
use std::time::{Duration, Instant};

use anyhow::Result;
use hdrhistogram::Histogram;
use serde::Serialize;
use shm_protocol::Topic;

use super::shm::{self, TopicReader};
use super::{InputError, RuntimeError};
use crate::cli::StatsArgs;

/// Percentiles of one histogram \[us\].
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Percentiles {
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest.
    pub max: u64,
    /// Values in the histogram.
    pub samples: u64,
}

fn percentiles(h: &Histogram<u64>) -> Percentiles {
    Percentiles {
        p50: h.value_at_quantile(0.5),
        p99: h.value_at_quantile(0.99),
        p999: h.value_at_quantile(0.999),
        max: h.max(),
        samples: h.len(),
    }
}

/// `deform stats --json`: one topic measured.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Report {
    /// The topic (`anchors`, `device`, `telemetry`, `scene`, `mesh`).
    pub topic: &'static str,
    /// Its service name, `<prefix>/<scene>/<topic>`.
    pub service: String,
    /// How long it measured [s].
    pub seconds: f64,
    /// Samples received.
    pub samples: u64,
    /// samples / seconds [Hz].
    pub rate_hz: f64,
    /// Time between two received samples [us].
    pub interarrival_us: Percentiles,
    /// Standard deviation of the inter-arrival time [us].
    pub jitter_us: f64,
    /// Receive time - publish time [us] (includes up to one poll interval).
    pub latency_us: Percentiles,
    /// Receive time - device time [us].
    pub end_to_end_us: Percentiles,
    /// Sequence jumps > 1.
    pub sequence_gaps: u64,
    /// Samples missing in those jumps.
    pub missing: u64,
    /// Sequence going back (a publisher restarted).
    pub restarts: u64,
    /// The first sequence number received.
    pub first_sequence: Option<u64>,
    /// The last sequence number received.
    pub last_sequence: Option<u64>,
    /// Samples skipped as invalid (wrong protocol or layout, inconsistent lengths).
    pub rejected_samples: u64,
}

fn histogram() -> Result<Histogram<u64>> {
    Histogram::new_with_bounds(1, 3_600_000_000, 3).map_err(|e| anyhow::anyhow!("{e:?}"))
}

pub fn run(args: &StatsArgs) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(InputError(format!("--duration-s {} must be > 0", args.seconds)).into());
    }
    let names = shm::names(&args.ns)?;
    let topic = Topic::from(args.topic);
    let node = shm::node()?;
    // slots taken by other readers: wait for one as long as for the first sample
    let slot_wait = Duration::from_secs_f64(args.timeout_s.max(0.0));
    let reader = TopicReader::open_waiting(&node, &names, topic, "stats", slot_wait)?;
    let poll = Duration::from_micros(args.poll_us);
    let mut inter = histogram()?;
    let mut latency = histogram()?;
    let mut e2e = histogram()?;
    let (mut n, mut sum, mut sum2) = (0u64, 0.0f64, 0.0f64);
    let (mut first_t, mut last_t) = (None::<u64>, None::<u64>);
    let (mut first_seq, mut last_seq) = (None::<u64>, None::<u64>);
    let (mut gaps, mut missing, mut restarts) = (0u64, 0u64, 0u64);
    let mut progress = shm::Progress::new("stats");
    // Wait for the first sample (up to --timeout-s), then measure for --duration-s.
    let wait_until = Instant::now() + Duration::from_secs_f64(args.timeout_s.max(0.0));
    let mut end: Option<Instant> = None;
    // The history sample (if any) was published before we subscribed: not a latency sample.
    let mut skip_history = true;
    loop {
        let now = Instant::now();
        match end {
            None if now > wait_until => {
                return Err(RuntimeError(format!(
                    "nothing published on {} within {:.1} s; is the server running?",
                    names.name(topic),
                    args.timeout_s
                ))
                .into());
            }
            Some(e) if now >= e => break,
            _ => {}
        }
        let Some(s) = reader.receive()? else {
            if let Some(e) = end {
                progress.tick(|| {
                    format!(
                        "{n} samples, {:.0} s left",
                        (e - Instant::now()).as_secs_f64()
                    )
                });
            }
            std::thread::sleep(poll);
            continue;
        };
        let t = shm::now_ns();
        let h = *s.header();
        if skip_history {
            skip_history = false;
            end = Some(Instant::now() + Duration::from_secs_f64(args.seconds));
            if t.saturating_sub(h.publish_time_ns) > 50_000_000 {
                // older than 50 ms: the history sample of a quiet topic; count it only for
                // the sequence bookkeeping.
                first_seq = Some(h.sequence);
                last_seq = Some(h.sequence);
                continue;
            }
        }
        n += 1;
        if let Some(prev) = last_t {
            let dt = t.saturating_sub(prev) as f64 / 1e3;
            inter.saturating_record((dt as u64).max(1));
            sum += dt;
            sum2 += dt * dt;
        }
        first_t.get_or_insert(t);
        last_t = Some(t);
        if h.publish_time_ns > 0 && t >= h.publish_time_ns {
            latency.saturating_record(((t - h.publish_time_ns) / 1000).max(1));
        }
        if h.device_time_ns > 0 && t >= h.device_time_ns {
            e2e.saturating_record(((t - h.device_time_ns) / 1000).max(1));
        }
        if let Some(prev) = last_seq {
            if h.sequence < prev {
                restarts += 1;
            } else if h.sequence > prev + 1 {
                gaps += 1;
                missing += h.sequence - prev - 1;
            }
        }
        first_seq.get_or_insert(h.sequence);
        last_seq = Some(h.sequence);
    }
    let span = match (first_t, last_t) {
        (Some(a), Some(b)) if b > a => (b - a) as f64 * 1e-9,
        _ => 0.0,
    };
    let intervals = n.saturating_sub(1) as f64;
    let mean = if intervals > 0.0 {
        sum / intervals
    } else {
        0.0
    };
    let report = Report {
        topic: topic.as_str(),
        service: names.name(topic),
        seconds: args.seconds,
        samples: n,
        rate_hz: if span > 0.0 { intervals / span } else { 0.0 },
        interarrival_us: percentiles(&inter),
        jitter_us: if intervals > 0.0 {
            (sum2 / intervals - mean * mean).max(0.0).sqrt()
        } else {
            0.0
        },
        latency_us: percentiles(&latency),
        end_to_end_us: percentiles(&e2e),
        sequence_gaps: gaps,
        missing,
        restarts,
        first_sequence: first_seq,
        last_sequence: last_seq,
        rejected_samples: reader.rejected(),
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    let p = |x: &Percentiles| {
        format!(
            "p50 {} / p99 {} / p99.9 {} / max {} us ({} samples)",
            x.p50, x.p99, x.p999, x.max, x.samples
        )
    };
    println!("{} over {:.1} s", report.service, report.seconds);
    println!("  samples        {}", report.samples);
    println!("  rate           {:.2} Hz", report.rate_hz);
    println!(
        "  inter-arrival  {}  jitter (std) {:.1} us",
        p(&report.interarrival_us),
        report.jitter_us
    );
    println!(
        "  latency        {}  (publish -> here)",
        p(&report.latency_us)
    );
    println!(
        "  end-to-end     {}  (device read -> here)",
        p(&report.end_to_end_us)
    );
    println!(
        "  sequence       gaps {}  missing {}  restarts {}",
        report.sequence_gaps, report.missing, report.restarts
    );
    if report.rejected_samples > 0 {
        println!(
            "  rejected       {} invalid samples skipped",
            report.rejected_samples
        );
    }
    Ok(())
}
