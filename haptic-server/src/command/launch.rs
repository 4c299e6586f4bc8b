//! `haptic-server launch`: the server and the mesh worker as two child processes.
//!
//! ```text
//! launch ── spawn ──> haptic-server run --json --await-worker-s 20 <run args>  (this exe)
//!        └─ spawn ──> mesh-worker --prefix P --scene-name S --graphics-hz N --json  (next to this executable)
//!                     [--serve ADDR with --view ADDR: the live view, docs/view.md; its URL
//!                     is printed on stderr]
//! every 20 ms   SIGINT/SIGTERM to launch -> the same signal to both children
//!               the server exits 0 (its --duration-s ended) -> SIGTERM to the worker
//!               the server exits with a code (1: a fault it stopped on, a panic; 2: bad
//!                 input) -> "haptic-server exited early with exit code C: <its last error
//!                 line>", SIGTERM to the worker, exit 1 (never restarted: the server made the
//!                 force safe and stopped on purpose)
//!               the server is killed by a signal unasked (SIGKILL, a crash) with the
//!                 simulated or replay device -> restarted after the worker's back-off (0.25 s,
//!                 doubling, at most 8 s; reset once a server has run 30 s), the worker keeps
//!                 running and follows the new server; after 5 restarts in a row
//!                 ($HAPTIC_SERVER_SERVER_RESTARTS) -> "haptic-server exited early ...", exit 1.
//!                 With `--device openhaptics` never: a real device is re-opened by a person
//!                 ([`server_exit_action`])
//!               the worker exits with code 2 (bad input: a restart would fail the same way)
//!                 -> "mesh-worker exited early with exit code 2: <its last error line>",
//!                 SIGTERM to the server, exit 1
//!               the worker exits unasked otherwise (crash, SIGKILL) -> restarted after a back-off
//!                 (0.25 s, doubling, at most 8 s; reset once a worker has run 30 s); the
//!                 server and its servo are untouched; after 5 restarts in a row
//!                 ($HAPTIC_SERVER_WORKER_RESTARTS) -> "mesh-worker exited early ...", exit 1
//! at the end    summary: the server's own JSON summary, the worker's frames/skipped/fps and
//!               the end-to-end latency (text, or one JSON object on stdout's last line)
//! ```
//!
//! The server builds its model and creates the services, then waits (startup only, at most
//! [`AWAIT_WORKER_S`]) until the worker has loaded the scene and created its mesh publisher,
//! and only then starts its servo loop and its --duration-s clock: the run's ticks and the
//! worker's frames cover the same interval.
//!
//! The worker binary is `$HAPTIC_SERVER_WORKER_BIN` if set, else `mesh-worker` in the
//! directory of this executable (`cargo build` puts both in `target/<profile>/`); a missing
//! binary is an error naming the fix (`cargo build -p mesh-worker`).
//!
//! Latency: `latency_us` is the worker's own measurement, for every mesh it publishes:
//! publish time (CLOCK_MONOTONIC) minus the device timestamp (`Header::device_time_ns`, the
//! time the servo read the device) of the anchor frame the mesh was interpolated from. It
//! therefore includes the anchor frame's age when the worker picked it (up to one servo
//! period plus the hand-off) and the interpolation; it is the honest "device sample to
//! published mesh" figure, measured where the mesh is published. Launch adds nothing to it.
//!
//! Children's stderr is forwarded line by line with a `[server]` / `[worker]` prefix; their
//! stdout is kept for the summaries.
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::node::{Node, NodeBuilder, NodeWaitFailure};
use iceoryx2::prelude::ipc;

use crate::cli::{DeviceArg, LaunchArgs};
use crate::command::run::config_from;
use crate::rt::sys;

/// Environment variable overriding the worker binary's path.
pub const WORKER_BIN_ENV: &str = "HAPTIC_SERVER_WORKER_BIN";
/// How long the server waits for the worker's first mesh publisher before its loop starts
/// anyway \[s\] (`run --await-worker-s`; launch's own `--await-worker-s` overrides it): the
/// run's duration then covers the worker's frames.
pub const AWAIT_WORKER_S: f64 = 20.0;
/// Environment variable overriding [`WORKER_RESTARTS`].
pub const WORKER_RESTARTS_ENV: &str = "HAPTIC_SERVER_WORKER_RESTARTS";
/// Restarts of a worker that exits unasked, in a row (without a run of [`WORKER_STABLE`]
/// between), before launch gives up.
pub const WORKER_RESTARTS: u32 = 5;
/// The first restart's back-off; each next one doubles, up to [`WORKER_BACKOFF_MAX`].
pub const WORKER_BACKOFF_FIRST: Duration = Duration::from_millis(250);
/// The longest back-off.
pub const WORKER_BACKOFF_MAX: Duration = Duration::from_secs(8);
/// A worker that ran this long resets the back-off and the count of restarts in a row.
pub const WORKER_STABLE: Duration = Duration::from_secs(30);

/// Environment variable overriding [`SERVER_RESTARTS`].
pub const SERVER_RESTARTS_ENV: &str = "HAPTIC_SERVER_SERVER_RESTARTS";
/// Restarts of a server killed by a signal, in a row (without a run of [`WORKER_STABLE`]
/// between), before launch gives up.
pub const SERVER_RESTARTS: u32 = 5;

/// The back-off before restart number `n` in a row (0-based), of the worker and of the
/// server alike.
pub fn worker_backoff(n: u32) -> Duration {
    WORKER_BACKOFF_FIRST
        .saturating_mul(1u32 << n.min(16))
        .min(WORKER_BACKOFF_MAX)
}

/// What launch does with a server child that ended without being asked to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServerExit {
    /// Exit 0: its `--duration-s` ended; the run is over.
    Finished,
    /// Killed by a signal (SIGKILL, a crash) with a device that has no motors a person holds
    /// (simulated, replay): start a new server after the back-off.
    Restart,
    /// Anything else ends the run; the reason it is not restarted.
    Fail(&'static str),
}

/// Whether a server that ended unasked with `status` is restarted (`real_device`: the run
/// drives `--device openhaptics`).
///
/// - An exit code is the server's own decision: 0 is the end of its run; 1 is a fault it
///   stopped on (a panic, a device that failed) after it ramped the force to zero and released
///   the device, on purpose - a restart would drive the same fault again with nobody told; 2
///   is bad input, which fails the same way every time.
/// - A signal (SIGKILL, SIGSEGV, an abort) means the process died without a word. Its device
///   died with it: the simulated PHANTOM and its amplifier live in the process, the replay
///   driver has no motors. A new server opens its device afresh with the limiter's gain at
///   zero and ramps the force in over `ramp_in_s` (0.5 s), so nothing jumps; it comes up within
///   a bounded time (`tests/server_restart.rs`) and the worker follows it. Restarted.
/// - With a real device (OpenHaptics) the process's death ended the HD scheduler and the
///   force with it, but a restart would re-initialise the device and ramp a force back in on
///   a hand that may have moved anywhere, with nobody there to decide: never restarted.
pub fn server_exit_action(status: &ExitStatus, real_device: bool) -> ServerExit {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(0), _) => ServerExit::Finished,
        (Some(2), _) => ServerExit::Fail("bad input fails the same way on every restart"),
        (Some(_), _) => ServerExit::Fail(
            "the server stopped on a fault it made safe itself; a restart would meet it again",
        ),
        (None, Some(_)) if real_device => {
            ServerExit::Fail("a real device is re-opened by a person, never restarted by launch")
        }
        (None, Some(_)) => ServerExit::Restart,
        (None, None) => ServerExit::Fail("an unknown exit status"),
    }
}

/// How long a child gets to exit after SIGTERM before it is killed.
pub const STOP_GRACE: Duration = Duration::from_secs(15);

/// Why `launch` failed.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// The arguments do not make a server configuration. Fix: see the message.
    #[error("{0}")]
    Config(#[from] crate::supervisor::RunError),
    /// The worker binary is missing. Fix: `cargo build -p mesh-worker` (or set
    /// `HAPTIC_SERVER_WORKER_BIN`).
    #[error(
        "the mesh worker binary {path} does not exist; build it with `cargo build -p mesh-worker` (or point {WORKER_BIN_ENV} at it)"
    )]
    WorkerMissing {
        /// Where it was looked for.
        path: PathBuf,
    },
    /// A child could not be started. Fix: see the OS error.
    #[error("could not start {what} ({path}): {source}")]
    Spawn {
        /// Which child.
        what: &'static str,
        /// Its binary.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A child exited with an error or before it was asked to stop. Fix: see its last
    /// error line (and its full stderr above).
    #[error("{what} exited early with {status}: {last_line}")]
    ChildFailed {
        /// Which child.
        what: &'static str,
        /// Its exit status.
        status: String,
        /// Its last error line on stderr (or its last line).
        last_line: String,
    },
    /// A child did not print the JSON summary expected on its last stdout line. Fix: see its
    /// stderr; this is a bug if it exited 0.
    #[error("{what} printed no summary: {detail}")]
    NoSummary {
        /// Which child.
        what: &'static str,
        /// What was wrong.
        detail: String,
    },
    /// The signal watcher (an iceoryx2 node) could not be created. Fix: check that /dev/shm
    /// and /tmp/iceoryx2 are writable.
    #[error("could not set up signal handling: {0}")]
    Signals(String),
}

impl LaunchError {
    /// The process exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            LaunchError::Config(e) if e.is_bad_input() => 2,
            _ => 1,
        }
    }
}

/// The launch summary (`--json`: one object on stdout's last line).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LaunchSummary {
    /// Exactly the object `haptic-server run --json` prints.
    pub server: serde_json::Value,
    /// Times the server was restarted after a signal killed it (`server` is the last
    /// server's summary).
    pub server_restarts: u64,
    /// The worker's figures.
    pub worker: WorkerFigures,
    /// End-to-end latency device sample -> published mesh \[us\] (module docs).
    pub latency_us: LatencyFigures,
}

/// The worker's frames.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WorkerFigures {
    /// Meshes published.
    pub frames: u64,
    /// Graphics deadlines missed.
    pub skipped: u64,
    /// Achieved publish rate \[Hz\].
    pub fps: f64,
    /// Times the worker was restarted after exiting unasked (the figures above are the last
    /// worker's).
    pub restarts: u64,
}

/// Latency quantiles \[us\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LatencyFigures {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum.
    pub max: f64,
    /// Meshes that contributed.
    pub samples: u64,
}

/// The worker binary: `$HAPTIC_SERVER_WORKER_BIN`, else `mesh-worker` next to this executable.
///
/// # Errors
///
/// [`LaunchError::WorkerMissing`].
pub fn worker_binary() -> Result<PathBuf, LaunchError> {
    let path = match std::env::var_os(WORKER_BIN_ENV) {
        Some(p) => PathBuf::from(p),
        None => std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(|d| d.join("mesh-worker")))
            .unwrap_or_else(|| PathBuf::from("mesh-worker")),
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(LaunchError::WorkerMissing { path })
    }
}

/// The URL of the live view served on `addr` (mesh-worker's `--serve` forms: `PORT`,
/// `localhost:PORT`, `IP:PORT`), or None when the port is the OS's choice (0) or the address
/// is not one of those forms (the worker then says what is wrong).
pub fn view_url(addr: &str) -> Option<String> {
    let addr = addr.trim();
    let sock: std::net::SocketAddr = if let Ok(port) = addr.parse::<u16>() {
        ([127, 0, 0, 1], port).into()
    } else if let Some(port) = addr.strip_prefix("localhost:") {
        ([127, 0, 0, 1], port.parse::<u16>().ok()?).into()
    } else {
        addr.parse().ok()?
    };
    (sock.port() != 0).then(|| format!("http://{sock}/"))
}

/// A running child: its process, its stdout (collected) and stderr (forwarded) readers.
struct Running {
    child: Child,
    stdout: Option<JoinHandle<String>>,
    stderr: Option<JoinHandle<String>>,
    status: Option<ExitStatus>,
    asked_to_stop: bool,
}

impl Running {
    fn spawn(
        what: &'static str,
        tag: &'static str,
        mut cmd: Command,
        path: PathBuf,
    ) -> Result<Self, LaunchError> {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| LaunchError::Spawn { what, path, source })?;
        let stdout = child.stdout.take().map(|mut out| {
            std::thread::spawn(move || {
                let mut s = String::new();
                let _ = out.read_to_string(&mut s);
                s
            })
        });
        let stderr = child.stderr.take().map(|err| {
            std::thread::spawn(move || {
                let mut last = String::new();
                let mut last_error = String::new();
                for line in BufReader::new(err).lines() {
                    let Ok(line) = line else { break };
                    eprintln!("[{tag}] {line}");
                    let t = line.trim();
                    if t.is_empty() {
                        continue;
                    }
                    if t.to_ascii_lowercase().contains("error") {
                        last_error = t.to_owned();
                    }
                    last = t.to_owned();
                }
                if last_error.is_empty() {
                    last
                } else {
                    last_error
                }
            })
        });
        Ok(Self {
            child,
            stdout,
            stderr,
            status: None,
            asked_to_stop: false,
        })
    }

    fn poll(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().ok().flatten();
        }
        self.status
    }

    fn signal(&mut self, sig: i32) {
        if self.poll().is_none() {
            let _ = sys::send_signal(self.child.id(), sig);
        }
    }

    fn stop(&mut self) {
        self.asked_to_stop = true;
        self.signal(libc::SIGTERM);
    }

    /// Waits (SIGKILL after [`STOP_GRACE`]) and returns the status, stdout and last line.
    fn finish(mut self) -> (ExitStatus, String, String) {
        let deadline = Instant::now() + STOP_GRACE;
        let status = loop {
            if let Some(s) = self.poll() {
                break s;
            }
            if Instant::now() >= deadline {
                let _ = self.child.kill();
                if let Ok(s) = self.child.wait() {
                    break s;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let out = self
            .stdout
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        let last = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        (status, out, last)
    }
}

fn describe(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("signal {s}"),
        _ => "an unknown status".to_owned(),
    }
}

fn last_json(what: &'static str, stdout: &str) -> Result<serde_json::Value, LaunchError> {
    let line = stdout
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .ok_or_else(|| LaunchError::NoSummary {
            what,
            detail: "stdout was empty".into(),
        })?;
    serde_json::from_str(line).map_err(|e| LaunchError::NoSummary {
        what,
        detail: format!("{e} in {line:?}"),
    })
}

/// Runs the launch (blocking) and prints its summary.
///
/// # Errors
///
/// [`LaunchError`].
pub fn execute(args: &LaunchArgs) -> Result<LaunchSummary, LaunchError> {
    let run = &args.run;
    let config = config_from(run)?;
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(
            crate::supervisor::RunError::BadConfig("--graphics-hz must be > 0".into()).into(),
        );
    }
    let worker_bin = worker_binary()?;
    let server_bin = std::env::current_exe().map_err(|source| LaunchError::Spawn {
        what: "haptic-server",
        path: PathBuf::from("haptic-server"),
        source,
    })?;

    let server_cmd = || {
        let mut server_cmd = Command::new(&server_bin);
        let _ = server_cmd
            .arg("run")
            .arg("--json")
            .args([
                "--await-worker-s",
                &run.await_worker_s.unwrap_or(AWAIT_WORKER_S).to_string(),
            ])
            .args(["--prefix", &run.prefix])
            .args(["--scene-name", &config.scene_name]);
        if let Some(s) = &run.scene {
            let _ = server_cmd.arg("--scene").arg(s);
        }
        if let Some(d) = run.device {
            let _ = server_cmd.args([
                "--device",
                match d {
                    DeviceArg::Simulated => "simulated",
                    DeviceArg::Openhaptics => "openhaptics",
                    DeviceArg::Replay => "replay",
                },
            ]);
        }
        if let Some(r) = &run.recording {
            let _ = server_cmd.arg("--recording").arg(r);
        }
        if let Some(r) = run.rate_hz {
            let _ = server_cmd.args(["--servo-hz", &r.to_string()]);
        }
        if let Some(d) = run.duration_s {
            let _ = server_cmd.args(["--duration-s", &d.to_string()]);
        }
        if run.rt {
            let _ = server_cmd.arg("--rt");
        }
        server_cmd
    };
    let real_device = matches!(config.device, crate::config::DeviceChoice::OpenHaptics(_));

    let worker_cmd = || {
        let mut worker_cmd = Command::new(&worker_bin);
        let _ = worker_cmd
            .args(["--prefix", &run.prefix])
            .args(["--scene-name", &config.scene_name])
            .args(["--graphics-hz", &args.fps.to_string()])
            .args(["--stale-ms", &args.stale_ms.to_string()])
            .arg("--json")
            .args(&args.worker_args);
        if let Some(addr) = &args.view {
            let _ = worker_cmd.args(["--serve", addr]);
        }
        worker_cmd
    };
    let max_restarts = std::env::var(WORKER_RESTARTS_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or(WORKER_RESTARTS);
    let max_server_restarts = std::env::var(SERVER_RESTARTS_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or(SERVER_RESTARTS);

    // The signal watcher: iceoryx2's handler catches SIGINT/SIGTERM from the first wait on.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let node: Node<ipc::Service> = NodeBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| LaunchError::Signals(format!("{e:?}")))?;
    let _ = node.wait(Duration::ZERO);

    let mut server = Running::spawn("haptic-server", "server", server_cmd(), server_bin.clone())?;
    let mut worker = match Running::spawn("mesh-worker", "worker", worker_cmd(), worker_bin.clone())
    {
        Ok(w) => w,
        Err(e) => {
            server.stop();
            let _ = server.finish();
            return Err(e);
        }
    };
    if let Some(addr) = &args.view {
        match view_url(addr) {
            Some(url) => eprintln!(
                "haptic-server launch: live view: {url} (open it in a browser once the worker is up)"
            ),
            None => eprintln!(
                "haptic-server launch: live view on {addr}: the worker's \"live view at\" line names the address"
            ),
        }
    }
    tracing::info!(
        server = server.child.id(),
        worker = worker.child.id(),
        prefix = %run.prefix,
        scene = %config.scene_name,
        "launched"
    );

    let mut failure: Option<&'static str> = None;
    let mut worker_started = Instant::now();
    let mut in_a_row = 0u32;
    let mut restarts = 0u64;
    let mut restart_at: Option<Instant> = None;
    let mut server_started = Instant::now();
    let mut server_in_a_row = 0u32;
    let mut server_restarts = 0u64;
    let mut server_restart_at: Option<Instant> = None;
    loop {
        match node.wait(Duration::from_millis(20)) {
            Ok(()) => {}
            // an interrupted sleep with no SIGINT/SIGTERM recorded behind it (kill -STOP /
            // -CONT) is no request to stop (supervisor::wait_for_signals)
            Err(NodeWaitFailure::Interrupt) if node.wait(Duration::ZERO).is_ok() => {}
            Err(NodeWaitFailure::Interrupt) => {
                tracing::info!("SIGINT: forwarding to both");
                server.asked_to_stop = true;
                worker.asked_to_stop = true;
                server.signal(libc::SIGINT);
                worker.signal(libc::SIGINT);
            }
            Err(NodeWaitFailure::TerminationRequest) => {
                tracing::info!("SIGTERM: forwarding to both");
                server.asked_to_stop = true;
                worker.asked_to_stop = true;
                server.signal(libc::SIGTERM);
                worker.signal(libc::SIGTERM);
            }
        }
        if let Some(at) = server_restart_at {
            if server.asked_to_stop {
                // asked to stop while it was down: the run ends with the server's last exit
                failure = Some("haptic-server");
                break;
            }
            if Instant::now() >= at {
                match Running::spawn("haptic-server", "server", server_cmd(), server_bin.clone()) {
                    Ok(s) => {
                        eprintln!(
                            "haptic-server launch: haptic-server restarted (pid {}, restart {server_restarts})",
                            s.child.id()
                        );
                        let _ = std::mem::replace(&mut server, s).finish();
                        server_started = Instant::now();
                        server_restart_at = None;
                    }
                    Err(e) => {
                        eprintln!("haptic-server launch: {e}");
                        failure = Some("haptic-server");
                        break;
                    }
                }
            }
        } else if let Some(s) = server.poll() {
            if server.asked_to_stop {
                if !s.success() {
                    failure = Some("haptic-server");
                }
                break;
            }
            match server_exit_action(&s, real_device) {
                ServerExit::Finished => break,
                ServerExit::Fail(why) => {
                    if !s.success() && s.code().is_none() {
                        eprintln!("haptic-server launch: haptic-server not restarted: {why}");
                    }
                    failure = Some("haptic-server");
                    break;
                }
                ServerExit::Restart => {
                    let ran = server_started.elapsed();
                    if ran >= WORKER_STABLE {
                        server_in_a_row = 0;
                    }
                    if server_in_a_row >= max_server_restarts {
                        eprintln!(
                            "haptic-server launch: haptic-server exited {} times in a row; giving up",
                            server_in_a_row + 1
                        );
                        failure = Some("haptic-server");
                        break;
                    }
                    let wait = worker_backoff(server_in_a_row);
                    server_in_a_row += 1;
                    server_restarts += 1;
                    eprintln!(
                        "haptic-server launch: haptic-server exited unasked ({}) after {:.2} s; restarting it in {:.2} s ({server_in_a_row} of at most {max_server_restarts} in a row; the worker waits for it)",
                        describe(&s),
                        ran.as_secs_f64(),
                        wait.as_secs_f64()
                    );
                    server_restart_at = Some(Instant::now() + wait);
                }
            }
        }
        if let Some(at) = restart_at {
            if worker.asked_to_stop {
                // asked to stop while it was down: nothing to restart, wait for the server
                continue;
            }
            if Instant::now() >= at {
                match Running::spawn("mesh-worker", "worker", worker_cmd(), worker_bin.clone()) {
                    Ok(w) => {
                        eprintln!(
                            "haptic-server launch: mesh-worker restarted (pid {}, restart {restarts})",
                            w.child.id()
                        );
                        let _ = std::mem::replace(&mut worker, w).finish();
                        worker_started = Instant::now();
                        restart_at = None;
                    }
                    Err(e) => {
                        eprintln!("haptic-server launch: {e}");
                        failure = Some("mesh-worker");
                        break;
                    }
                }
            }
            continue;
        }
        if let Some(status) = worker.poll() {
            if worker.asked_to_stop {
                if !status.success() {
                    failure = Some("mesh-worker");
                }
                break;
            }
            // a usage or input error (exit 2, docs/cli.md: a bad flag, a scene it cannot use)
            // fails the same way on every restart: report it at once
            if status.code() == Some(2) {
                failure = Some("mesh-worker");
                break;
            }
            // the worker runs until it is asked to stop: an exit before that (a crash, a
            // SIGKILL) is restarted after a back-off; the server and its servo go on
            let ran = worker_started.elapsed();
            if ran >= WORKER_STABLE {
                in_a_row = 0;
            }
            if in_a_row >= max_restarts {
                eprintln!(
                    "haptic-server launch: mesh-worker exited {} times in a row; giving up",
                    in_a_row + 1
                );
                failure = Some("mesh-worker");
                break;
            }
            let wait = worker_backoff(in_a_row);
            in_a_row += 1;
            restarts += 1;
            eprintln!(
                "haptic-server launch: mesh-worker exited unasked ({}) after {:.2} s; restarting it in {:.2} s ({in_a_row} of at most {max_restarts} in a row)",
                describe(&status),
                ran.as_secs_f64(),
                wait.as_secs_f64()
            );
            restart_at = Some(Instant::now() + wait);
        }
    }
    // Stop the other cleanly, then collect both.
    if server.poll().is_none() {
        server.stop();
    }
    if worker.poll().is_none() {
        worker.stop();
    }
    let (s_status, s_out, s_last) = server.finish();
    let (w_status, w_out, w_last) = worker.finish();
    match failure {
        Some("haptic-server") => {
            return Err(LaunchError::ChildFailed {
                what: "haptic-server",
                status: describe(&s_status),
                last_line: s_last,
            });
        }
        Some(_) => {
            return Err(LaunchError::ChildFailed {
                what: "mesh-worker",
                status: describe(&w_status),
                last_line: w_last,
            });
        }
        None => {}
    }
    if !w_status.success() {
        return Err(LaunchError::ChildFailed {
            what: "mesh-worker",
            status: describe(&w_status),
            last_line: w_last,
        });
    }
    let server_json = last_json("haptic-server", &s_out)?;
    let w = last_json("mesh-worker", &w_out)?;
    let u = |k: &str| w.get(k).and_then(serde_json::Value::as_u64).unwrap_or(0);
    let summary = LaunchSummary {
        server: server_json,
        server_restarts,
        worker: WorkerFigures {
            frames: u("frames"),
            skipped: u("skipped"),
            fps: w
                .get("fps")
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(0.0),
            restarts,
        },
        latency_us: LatencyFigures {
            p50: u("latency_p50_us") as f64,
            p99: u("latency_p99_us") as f64,
            max: u("latency_max_us") as f64,
            samples: u("latency_samples"),
        },
    };
    if run.json {
        println!(
            "{}",
            serde_json::to_string(&summary).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
        );
    } else {
        println!("{}", summary.lines());
    }
    Ok(summary)
}

impl LaunchSummary {
    /// The human-readable summary.
    pub fn lines(&self) -> String {
        let f = |path: &[&str]| {
            let mut v = &self.server;
            for p in path {
                v = v.get(*p).unwrap_or(&serde_json::Value::Null);
            }
            v.as_f64().unwrap_or(f64::NAN)
        };
        format!(
            "server: ticks {} | rate {:.1} Hz | lateness p50 {:.1} us, p99 {:.1} us, max {:.1} us | overruns {} | max force {:.3} N | restarts {}\n\
             worker: frames {} | skipped {} | {:.1} fps | restarts {}\n\
             end-to-end latency (device sample -> published mesh, {} meshes): p50 {} us, p99 {} us, max {} us",
            f(&["ticks"]),
            f(&["rate_hz"]),
            f(&["lateness_us", "p50"]),
            f(&["lateness_us", "p99"]),
            f(&["lateness_us", "max"]),
            f(&["overruns"]),
            f(&["max_force_n"]),
            self.server_restarts,
            self.worker.frames,
            self.worker.skipped,
            self.worker.fps,
            self.worker.restarts,
            self.latency_us.samples,
            self.latency_us.p50,
            self.latency_us.p99,
            self.latency_us.max
        )
    }
}

#[cfg(test)]
mod tests {
    use super::{ServerExit, WORKER_BACKOFF_MAX, server_exit_action, view_url, worker_backoff};
    use std::os::unix::process::ExitStatusExt;
    use std::process::ExitStatus;
    use std::time::Duration;

    #[test]
    fn only_a_server_killed_by_a_signal_without_a_real_device_is_restarted() {
        let code = |c: i32| ExitStatus::from_raw(c << 8);
        let signal = ExitStatus::from_raw;
        for real in [false, true] {
            assert_eq!(server_exit_action(&code(0), real), ServerExit::Finished);
            for c in [1, 2, 3, 101] {
                assert!(matches!(
                    server_exit_action(&code(c), real),
                    ServerExit::Fail(_)
                ));
            }
        }
        for sig in [libc::SIGKILL, libc::SIGSEGV, libc::SIGABRT, libc::SIGBUS] {
            assert_eq!(server_exit_action(&signal(sig), false), ServerExit::Restart);
            assert!(matches!(
                server_exit_action(&signal(sig), true),
                ServerExit::Fail(_)
            ));
        }
    }

    #[test]
    fn the_worker_backoff_doubles_from_a_quarter_second_up_to_eight() {
        let ms: Vec<u128> = (0..8).map(|n| worker_backoff(n).as_millis()).collect();
        assert_eq!(ms, [250, 500, 1000, 2000, 4000, 8000, 8000, 8000]);
        assert_eq!(worker_backoff(u32::MAX), WORKER_BACKOFF_MAX);
        assert!(worker_backoff(0) > Duration::ZERO);
    }

    #[test]
    fn view_urls_follow_the_worker_s_address_forms() {
        assert_eq!(
            view_url("127.0.0.1:8088").as_deref(),
            Some("http://127.0.0.1:8088/")
        );
        assert_eq!(view_url("9000").as_deref(), Some("http://127.0.0.1:9000/"));
        assert_eq!(
            view_url("localhost:9001").as_deref(),
            Some("http://127.0.0.1:9001/")
        );
        assert_eq!(
            view_url("[::1]:9002").as_deref(),
            Some("http://[::1]:9002/")
        );
        assert_eq!(view_url("127.0.0.1:0"), None);
        assert_eq!(view_url("0"), None);
        assert_eq!(view_url("not an address"), None);
    }
}
