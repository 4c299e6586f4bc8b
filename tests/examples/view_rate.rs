//! Measures the live view's stream (docs/view.md) as a browser would receive it: connects to
//! `ws://ADDR/ws`, reads for SECONDS and prints one JSON line: frames received and per second,
//! the frames the stream skipped for this client (sequence gaps), status messages, the rest
//! mesh's vertex count and the bytes per frame. Used by scripts/view-rate.sh.
//!
//! ```text
//! cargo run --release -p system-tests --example view_rate -- 127.0.0.1:8088 10
//! ```
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::Message;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(addr), Some(seconds)) =
        (args.get(1), args.get(2).and_then(|s| s.parse::<f64>().ok()))
    else {
        eprintln!("usage: view_rate ADDR SECONDS (e.g. view_rate 127.0.0.1:8088 10)");
        std::process::exit(2);
    };
    let rt = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("view_rate: no tokio runtime: {e}");
            std::process::exit(1);
        }
    };
    let url = format!("ws://{addr}/ws");
    let result = rt.block_on(async {
        let (mut ws, _) = tokio_tungstenite::connect_async(url.as_str())
            .await
            .map_err(|e| format!("could not connect to {url}: {e}"))?;
        let mut started: Option<Instant> = None;
        let (mut frames, mut statuses, mut gaps, mut bytes, mut vertices) = (0u64, 0u64, 0u64, 0u64, 0u64);
        let mut last: Option<u64> = None;
        let end = Instant::now() + Duration::from_secs_f64(seconds + 30.0);
        loop {
            let deadline = started.map_or(end, |s| s + Duration::from_secs_f64(seconds));
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            let m = match tokio::time::timeout(left, ws.next()).await {
                Err(_) => break,
                // the worker's --duration-s ended first: report what came
                Ok(None) => break,
                Ok(Some(Err(e))) => return Err(format!("the stream failed: {e}")),
                Ok(Some(Ok(m))) => m,
            };
            let Message::Binary(b) = m else { continue };
            if b.len() < 8 || &b[..4] != b"BSKV" {
                return Err("not a view message".to_owned());
            }
            match u16::from_le_bytes([b[6], b[7]]) {
                1 => vertices = u64::from(u32::from_le_bytes([b[16], b[17], b[18], b[19]])),
                2 => {
                    let seq = u64::from_le_bytes(b[16..24].try_into().unwrap_or_default());
                    if let Some(l) = last {
                        gaps += seq.saturating_sub(l + 1);
                    }
                    last = Some(seq);
                    if started.is_none() {
                        started = Some(Instant::now());
                    } else {
                        frames += 1;
                        bytes += b.len() as u64;
                    }
                }
                _ => statuses += 1,
            }
        }
        let dt = started.map_or(0.0, |s| s.elapsed().as_secs_f64());
        Ok(format!(
            "{{\"frames\":{frames},\"seconds\":{dt:.3},\"frames_per_s\":{:.2},\"skipped\":{gaps},\"statuses\":{statuses},\"vertices\":{vertices},\"bytes_per_frame\":{}}}",
            if dt > 0.0 { frames as f64 / dt } else { 0.0 },
            bytes.checked_div(frames).unwrap_or(0)
        ))
    });
    match result {
        Ok(line) => println!("{line}"),
        Err(e) => {
            eprintln!("view_rate: {e}");
            std::process::exit(1);
        }
    }
}
