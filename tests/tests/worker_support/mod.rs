//! Helpers shared by `worker_system.rs` and `inspector_system.rs`: child processes with a
//! kill-on-drop guard and collected stderr, waiting with deadlines, reading the mesh topic.
#![allow(dead_code)] // each test binary uses a different subset

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::service;
use shm_protocol::{MeshHeader, SceneSnapshot, ServiceNames};
use system_tests::workspace_binary;

pub const RATE_HZ: &str = "500";

/// A child process with stderr collected line by line; killed on drop.
pub struct Proc {
    name: &'static str,
    child: Child,
    stderr: Arc<Mutex<Vec<String>>>,
}

impl Proc {
    pub fn spawn(name: &'static str, mut cmd: Command) -> Self {
        let mut child = cmd
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {name}: {e}"));
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let sink = stderr.clone();
        let pipe = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                sink.lock().unwrap().push(line);
            }
        });
        Self {
            name,
            child,
            stderr,
        }
    }

    pub fn server(prefix: &str, extra: &[&str]) -> Self {
        let mut c = Command::new(workspace_binary("haptic-server", "haptic-server"));
        let _ = c
            .args(["run", "--prefix", prefix, "--rate-hz", RATE_HZ, "--json"])
            .args(extra);
        Self::spawn("haptic-server", c)
    }

    pub fn deform(args: &[&str]) -> Self {
        let mut c = Command::new(workspace_binary("deform-cli", "deform"));
        let _ = c.args(args);
        Self::spawn("deform", c)
    }

    pub fn worker(prefix: &str, extra: &[&str]) -> Self {
        let mut c = Command::new(workspace_binary("mesh-worker", "mesh-worker"));
        let _ = c
            .args(["--prefix", prefix, "--scene", "ring", "--json"])
            .args(extra);
        Self::spawn("mesh-worker", c)
    }

    pub fn has(&self, needle: &str) -> bool {
        self.stderr
            .lock()
            .unwrap()
            .iter()
            .any(|l| l.contains(needle))
    }

    pub fn log(&self) -> String {
        self.stderr.lock().unwrap().join("\n")
    }

    pub fn assert_running(&mut self) {
        if let Some(s) = self.child.try_wait().unwrap() {
            panic!("{} exited early ({s}):\n{}", self.name, self.log());
        }
    }

    pub fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    }

    /// Waits for the exit of a killed process; returns its exit code (None: killed by a signal).
    pub fn wait_killed(mut self) -> Option<i32> {
        self.child.wait().unwrap().code()
    }

    /// Waits for the exit; returns the code and stdout.
    pub fn finish_plain(mut self, within: Duration) -> (i32, String) {
        let deadline = Instant::now() + within;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(
                Instant::now() < deadline,
                "{} did not exit:\n{}",
                self.name,
                self.log()
            );
            std::thread::sleep(Duration::from_millis(10));
        };
        let mut out = String::new();
        let _ = self.child.stdout.take().unwrap().read_to_string(&mut out);
        (status.code().unwrap_or(-1), out)
    }

    /// Waits for the exit; returns the code and the last stdout line as JSON.
    pub fn finish(mut self, within: Duration) -> (i32, serde_json::Value) {
        let deadline = Instant::now() + within;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(
                Instant::now() < deadline,
                "{} did not exit:\n{}",
                self.name,
                self.log()
            );
            std::thread::sleep(Duration::from_millis(10));
        };
        let mut out = String::new();
        let _ = self.child.stdout.take().unwrap().read_to_string(&mut out);
        let last = out.lines().last().unwrap_or("").to_owned();
        let v = serde_json::from_str(&last).unwrap_or_else(|e| {
            panic!(
                "{}: last stdout line {last:?} is not JSON ({e}):\n{}",
                self.name,
                self.log()
            )
        });
        (status.code().unwrap_or(-1), v)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn node() -> Node<ipc::Service> {
    set_log_level_from_env_or(LogLevel::Error);
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

pub fn until<T>(deadline: Instant, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The rest positions from the server's scene snapshot.
pub fn rest_positions(node: &Node<ipc::Service>, names: &ServiceNames) -> Vec<[f64; 3]> {
    let deadline = Instant::now() + Duration::from_secs(60);
    let scene = until(deadline, "the scene service", || {
        service::open_scene(node, names).ok()
    });
    let sub = scene.subscriber_builder().create().unwrap();
    until(deadline, "the scene snapshot", || {
        let s = sub.receive().unwrap()?;
        let h = s.user_header().header;
        Some(
            SceneSnapshot::decode(s.payload(), h.scene_hash)
                .unwrap()
                .positions,
        )
    })
}

/// One received mesh sample: publish time [ns], anchor sequence, max |x - rest| [m].
pub type MeshSample = (u64, u64, f64);

/// Collects `count` mesh samples (or fails after `within`).
pub fn collect_mesh(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
    rest: &[[f64; 3]],
    count: usize,
    within: Duration,
    after_ns: u64,
) -> Vec<MeshSample> {
    let deadline = Instant::now() + within;
    let svc = until(deadline, "the mesh service", || {
        service::open_mesh(node, names).ok()
    });
    let sub = svc.subscriber_builder().create().unwrap();
    let mut got = Vec::new();
    while got.len() < count {
        assert!(
            Instant::now() < deadline,
            "only {} of {count} mesh samples",
            got.len()
        );
        while let Some(s) = sub.receive().unwrap() {
            let h: MeshHeader = *s.user_header();
            h.header.check::<MeshHeader>(None).unwrap();
            if h.header.publish_time_ns <= after_ns {
                continue; // the history sample of an earlier worker
            }
            assert_eq!(h.vertex_count as usize, rest.len());
            let mut max = 0.0f64;
            for (x, r) in s.payload().chunks_exact(3).zip(rest) {
                let d: f64 = (0..3).map(|i| (f64::from(x[i]) - r[i]).powi(2)).sum();
                max = max.max(d.sqrt());
            }
            assert!(max.is_finite());
            got.push((h.header.publish_time_ns, h.anchor_sequence, max));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    got
}

pub fn now_ns() -> u64 {
    // CLOCK_MONOTONIC, as in every header (iceoryx2's POSIX layer wraps clock_gettime).
    let t = iceoryx2_bb_posix::clock::Time::now_with_clock(
        iceoryx2_bb_posix::clock::ClockType::Monotonic,
    )
    .unwrap();
    t.seconds() * 1_000_000_000 + u64::from(t.nanoseconds())
}
