//! `deform echo TOPIC`: decoded samples, one per line (JSON objects with `--json`).
use std::time::{Duration, Instant};

use anyhow::Result;
use serde_json::json;
use shm_protocol::Topic;

use super::RuntimeError;
use super::shm::{self, TopicReader};
use crate::cli::EchoArgs;

pub fn run(args: &EchoArgs) -> Result<()> {
    let names = shm::names(&args.ns)?;
    let topic = Topic::from(args.topic);
    let node = shm::node()?;
    let timeout = Duration::from_secs_f64(args.timeout_s.max(0.0));
    // slots taken by other readers: wait for one as long as for a sample
    let reader = TopicReader::open_waiting(&node, &names, topic, "echo", timeout)?;
    let mut last = Instant::now();
    let mut printed = 0u64;
    let mut progress = shm::Progress::new("echo");
    while args.count == 0 || printed < args.count {
        match reader.receive()? {
            Some(s) => {
                last = Instant::now();
                if args.json {
                    let line = json!({
                        "topic": topic.as_str(),
                        "received_ns": shm::now_ns(),
                        "sample": s.to_json(),
                    });
                    println!("{line}");
                } else {
                    println!("{:<9} {}", topic.as_str(), s.text());
                }
                printed += 1;
            }
            None if last.elapsed() > timeout => {
                let service = names.name(topic);
                if printed == 0 {
                    return Err(RuntimeError(format!(
                        "nothing published on {service} within {:.1} s; is the server running (and calling update_connections for history topics)?",
                        timeout.as_secs_f64()
                    ))
                    .into());
                }
                eprintln!(
                    "deform echo: {service} went quiet for {:.1} s after {printed} samples; stopping",
                    timeout.as_secs_f64()
                );
                break;
            }
            None => {
                progress.tick(|| format!("{printed} samples so far, waiting"));
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    }
    if reader.rejected() > 0 {
        eprintln!(
            "deform echo: skipped {} invalid sample(s) on {}",
            reader.rejected(),
            names.name(topic)
        );
    }
    Ok(())
}
