//! `haptic-server launch`: the server and the mesh worker as two child processes with one
//! command, observed as a user would - exit code, the JSON summary on stdout's last line, the
//! one clear error line when the worker cannot start.
//!
//! Every test uses its own service prefix, waits on the child with a deadline and kills it
//! (and so its children, which it stops itself) if the test fails first.
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use system_tests::{unique_prefix, workspace_binary};

/// Kills the child when the test fails before it exits.
struct Guard(Option<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn launch(args: &[&str], env: &[(&str, &str)]) -> Guard {
    // both binaries must exist side by side (launch finds the worker next to itself)
    let _worker = workspace_binary("mesh-worker", "mesh-worker");
    let bin = workspace_binary("haptic-server", "haptic-server");
    let mut cmd = Command::new(bin);
    let _ = cmd
        .arg("launch")
        .args(args)
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        let _ = cmd.env(k, v);
    }
    Guard(Some(cmd.spawn().expect("spawn haptic-server launch")))
}

/// Waits for the child (deadline), returns (exit code, stdout, stderr).
fn finish(mut g: Guard, within: Duration) -> (i32, String, String) {
    let child = g.0.as_mut().unwrap();
    let mut out = String::new();
    let mut err = String::new();
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let _ = so.read_to_string(&mut out);
        out
    });
    let t_err = std::thread::spawn(move || {
        let _ = se.read_to_string(&mut err);
        err
    });
    let deadline = Instant::now() + within;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            Instant::now() < deadline,
            "launch did not exit within {within:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = g.0.take();
    (
        status.code().unwrap_or(-1),
        t_out.join().unwrap(),
        t_err.join().unwrap(),
    )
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
    let (code, out, err) = finish(g, Duration::from_secs(120));
    assert_eq!(code, 0, "launch failed:\n{err}");
    let last = out.lines().last().expect("stdout has a summary line");
    let v: serde_json::Value = serde_json::from_str(last).expect("the last line is JSON");
    // the server object is `run --json`'s: ticks at 1 kHz for 3 s (plus the ramp-down)
    let ticks = num(&v, &["server", "ticks"]);
    assert!(
        (ticks - 3000.0).abs() <= 0.04 * 3000.0,
        "server ticks {ticks}, expected ~3000"
    );
    for k in ["p50", "p99", "max"] {
        let l = num(&v, &["server", "lateness_us", k]);
        assert!(l.is_finite() && l >= 0.0, "lateness {k} = {l}");
    }
    assert!(get(&v, &["server", "ramped_to_zero"]).as_bool().unwrap());
    let max_force = num(&v, &["server", "max_force_n"]);
    assert!(max_force > 0.1 && max_force <= 8.5, "max force {max_force}");
    // the worker at its default 60 fps over the same 3 s (the server waits for it to load
    // the scene before its loop and duration start)
    let frames = num(&v, &["worker", "frames"]);
    assert!(
        (frames - 180.0).abs() <= 0.10 * 180.0,
        "worker frames {frames}, expected ~180"
    );
    let _ = num(&v, &["worker", "skipped"]);
    let fps = num(&v, &["worker", "fps"]);
    assert!((fps - 60.0).abs() <= 6.0, "worker fps {fps}");
    // end-to-end latency device sample -> published mesh
    let p50 = num(&v, &["latency_us", "p50"]);
    let p99 = num(&v, &["latency_us", "p99"]);
    let max = num(&v, &["latency_us", "max"]);
    assert!(p50 > 0.0 && p50.is_finite(), "latency p50 {p50}");
    assert!(p50 <= p99 && p99 <= max && max.is_finite());
    // below a second: the mesh is interpolated from a fresh anchor frame
    assert!(p50 < 1e6, "latency p50 {p50} us");
}

#[test]
fn launch_with_a_missing_worker_binary_exits_non_zero_with_one_clear_line() {
    let prefix = unique_prefix("launch-missing");
    let g = launch(
        &["--duration-s", "2", "--prefix", &prefix],
        &[("HAPTIC_SERVER_WORKER_BIN", "/nonexistent/mesh-worker")],
    );
    let (code, _out, err) = finish(g, Duration::from_secs(60));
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
    let (code, _out, err) = finish(g, Duration::from_secs(25));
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
    use iceoryx2::prelude::*;
    use shm_protocol::service::{self, ServiceOpenError};
    use shm_protocol::{AnchorFrame, ServiceNames};
    set_log_level_from_env_or(LogLevel::Error);
    let prefix = unique_prefix("launch-int");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut g = launch(&["--json", "--prefix", &prefix], &[]);
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    // wait until the worker publishes meshes (both children are up)
    {
        let mesh = loop {
            if let Ok(m) = service::open_mesh::<ipc::Service>(&node, &names) {
                break m;
            }
            assert!(Instant::now() < deadline, "no mesh service");
            assert!(g.0.as_mut().unwrap().try_wait().unwrap().is_none());
            std::thread::sleep(Duration::from_millis(10));
        };
        let sub = mesh.subscriber_builder().create().unwrap();
        loop {
            if sub.receive().unwrap().is_some() {
                break;
            }
            assert!(Instant::now() < deadline, "the worker published no mesh");
            assert!(g.0.as_mut().unwrap().try_wait().unwrap().is_none());
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    let pid = g.0.as_ref().unwrap().id();
    let status = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let (code, out, err) = finish(g, Duration::from_secs(60));
    assert_eq!(code, 0, "a SIGINT is a clean stop:\n{err}");
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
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
