//! `haptic-server launch`: the server and the mesh worker as two child processes with one
//! command, observed as a user would - exit code, the JSON summary on stdout's last line, the
//! one clear error line when the worker cannot start.
//!
//! Every test uses its own service prefix, waits on the child with a deadline and kills it
//! (and so its children, which it stops itself) if the test fails first. The summary's
//! counts are checked against each other and against the device clock; the wall-clock rates
//! (ticks per second, frames per second) are printed, not asserted.
use std::process::Command;
use std::time::{Duration, Instant};

use system_tests::{server_bin, worker_bin};
use test_support::{Exit, Proc, node, unique_prefix, until};

fn launch(args: &[&str], env: &[(&str, &str)]) -> Proc {
    // both binaries must exist side by side (launch finds the worker next to itself)
    let _worker = worker_bin();
    let mut cmd = Command::new(server_bin());
    let _ = cmd.arg("launch").args(args).env("RUST_LOG", "warn");
    for (k, v) in env {
        let _ = cmd.env(k, v);
    }
    Proc::spawn("haptic-server launch", cmd)
}

fn get<'a>(v: &'a serde_json::Value, path: &[&str]) -> &'a serde_json::Value {
    let mut v = v;
    for p in path {
        v = v
            .get(*p)
            .unwrap_or_else(|| panic!("summary has no {path:?}: {v}"));
    }
    v
}

fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    get(v, path)
        .as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number"))
}

#[test]
fn launch_runs_server_and_worker_and_prints_one_json_summary() {
    let prefix = unique_prefix("launch");
    let g = launch(&["--duration-s", "3", "--json", "--prefix", &prefix], &[]);
    let exit = g.wait(Duration::from_secs(120));
    assert_eq!(exit.code, 0, "launch failed:\n{}", exit.stderr);
    let v = exit.json();
    // the server object is `run --json`'s: its rate is ticks over its own device clock
    let ticks = num(&v, &["server", "ticks"]);
    let duration_s = num(&v, &["server", "duration_s"]);
    let rate_hz = num(&v, &["server", "rate_hz"]);
    let configured = num(&v, &["server", "configured_rate_hz"]);
    assert_eq!(configured, 1000.0, "launch's default rate");
    assert!(
        (rate_hz - (ticks - 1.0) / duration_s).abs() <= 1e-9 * rate_hz,
        "rate {rate_hz} Hz is not (ticks - 1) / duration = ({ticks} - 1) / {duration_s} s"
    );
    // no faster than configured on the device clock: a tick never starts before its deadline,
    // so the first tick's lateness is the only slack
    let lateness_max_s = num(&v, &["server", "lateness_us", "max"]) * 1e-6;
    assert!(
        (ticks - 1.0) / configured <= duration_s + lateness_max_s + 1e-9,
        "{ticks} ticks in {duration_s} s of device time: faster than {configured} Hz"
    );
    // a tenth of 3 s at 1 kHz: only a servo that stopped ticking falls below this
    assert!(ticks >= 300.0, "server ticks {ticks}");
    for k in ["p50", "p99", "max"] {
        let l = num(&v, &["server", "lateness_us", k]);
        assert!(l.is_finite() && l >= 0.0, "lateness {k} = {l}");
    }
    assert!(get(&v, &["server", "ramped_to_zero"]).as_bool().unwrap());
    let max_force = num(&v, &["server", "max_force_n"]);
    assert!(max_force > 0.1 && max_force <= 8.5, "max force {max_force}");
    // the worker (60 fps by default): every mesh comes from a newer anchor frame, so there
    // are no more meshes than server ticks; a tenth of 3 s at 60 fps at least
    let frames = num(&v, &["worker", "frames"]);
    assert!(
        (18.0..=ticks).contains(&frames),
        "worker frames {frames} (server ticks {ticks})"
    );
    let skipped = num(&v, &["worker", "skipped"]);
    let fps = num(&v, &["worker", "fps"]);
    // its ticker never runs ahead of 60 Hz; 1.5x leaves room for a late first frame
    assert!(fps > 0.0 && fps <= 1.5 * 60.0, "worker fps {fps}");
    // end-to-end latency device sample -> published mesh
    let p50 = num(&v, &["latency_us", "p50"]);
    let p99 = num(&v, &["latency_us", "p99"]);
    let max = num(&v, &["latency_us", "max"]);
    assert!(p50 > 0.0 && p50.is_finite(), "latency p50 {p50}");
    assert!(p50 <= p99 && p99 <= max && max.is_finite());
    // below a second: the mesh is interpolated from a fresh anchor frame
    assert!(p50 < 1e6, "latency p50 {p50} us");
    eprintln!(
        "launch: server {ticks} ticks at {rate_hz:.1} Hz over {duration_s:.3} s (configured \
         {configured} Hz); worker {frames} frames at {fps:.1} fps, {skipped} skipped; latency \
         p50 {p50} us p99 {p99} us"
    );
}

#[test]
fn launch_with_a_missing_worker_binary_exits_non_zero_with_one_clear_line() {
    let prefix = unique_prefix("launch-missing");
    let g = launch(
        &["--duration-s", "2", "--prefix", &prefix],
        &[("HAPTIC_SERVER_WORKER_BIN", "/nonexistent/mesh-worker")],
    );
    let Exit {
        code, stderr: err, ..
    } = g.wait(Duration::from_secs(60));
    assert_ne!(code, 0);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("haptic-server launch"))
        .collect();
    assert_eq!(lines.len(), 1, "one line from launch:\n{err}");
    assert!(
        lines[0].contains("/nonexistent/mesh-worker")
            && lines[0].contains("cargo build -p mesh-worker"),
        "the line names the binary and the fix: {}",
        lines[0]
    );
}

#[test]
fn launch_whose_worker_fails_stops_the_server_and_reports_the_worker() {
    let prefix = unique_prefix("launch-badflag");
    let g = launch(
        &[
            "--duration-s",
            "30",
            "--prefix",
            &prefix,
            "--worker-arg=--no-such-flag",
        ],
        &[],
    );
    // well before the 30 s duration: the server is stopped as soon as the worker fails
    let Exit {
        code, stderr: err, ..
    } = g.wait(Duration::from_secs(25));
    assert_ne!(code, 0);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("haptic-server launch"))
        .collect();
    assert_eq!(lines.len(), 1, "one line from launch:\n{err}");
    assert!(
        lines[0].contains("mesh-worker exited early")
            && lines[0].contains("exit code 2")
            && lines[0].contains("--no-such-flag"),
        "names the child, its code and its error: {}",
        lines[0]
    );
}

#[test]
fn sigint_to_launch_stops_both_children_cleanly_with_a_summary() {
    use shm_protocol::service::{self, ServiceOpenError};
    use shm_protocol::{AnchorFrame, ServiceNames};
    let prefix = unique_prefix("launch-int");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut g = launch(&["--json", "--prefix", &prefix], &[]);
    let node = node();
    let deadline = Instant::now() + Duration::from_secs(120);
    // wait until the worker publishes meshes (both children are up)
    {
        let mesh = until(deadline, "the mesh service", || {
            g.assert_running();
            service::open_mesh(&node, &names).ok()
        });
        let sub = mesh.subscriber_builder().create().unwrap();
        until(deadline, "a first mesh", || {
            g.assert_running();
            sub.receive().unwrap().map(drop)
        });
    }
    g.signal("-INT");
    let exit = g.wait(Duration::from_secs(60));
    assert_eq!(exit.code, 0, "a SIGINT is a clean stop:\n{}", exit.stderr);
    let v = exit.json();
    assert!(num(&v, &["server", "ticks"]) > 0.0);
    assert_eq!(get(&v, &["server", "ramped_to_zero"]).as_bool(), Some(true));
    assert!(num(&v, &["worker", "frames"]) > 0.0);
    // both children are gone: the server removed its services on the way out
    let gone = service::open::<_, AnchorFrame>(&node, &names);
    assert!(
        matches!(gone, Err(ServiceOpenError::NotFound { .. })),
        "{gone:?}"
    );
}
