//! Command-line types of the `haptic-server` binary (clap).
//!
//! Every number that becomes a `Duration` or a rate is checked here by a `value_parser`
//! (finite, in range), so a flag like `--await-worker-s 1e300` is a clap error (exit code 2)
//! naming the flag and the valid range, never a `Duration::from_secs_f64` panic.
use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::device::FaultWindow;

/// The longest time any flag accepts \[s\] (11.6 days).
pub const MAX_SECONDS: f64 = 1e6;

fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{s} is not finite"))
    }
}

/// Seconds in `[0, MAX_SECONDS]` (a wait that may be zero).
///
/// # Errors
///
/// A sentence with the valid range.
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if (0.0..=MAX_SECONDS).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{} s is out of range; use 0 to 1e6 s", s.trim()))
    }
}

/// Seconds in `(0, MAX_SECONDS]` (a run time).
///
/// # Errors
///
/// A sentence with the valid range.
pub fn parse_positive_seconds(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v > 0.0 && v <= MAX_SECONDS {
        Ok(v)
    } else {
        Err(format!(
            "{} s is out of range; use more than 0 and at most 1e6 s",
            s.trim()
        ))
    }
}

/// A servo rate in `[1, 10000]` Hz.
///
/// # Errors
///
/// A sentence with the valid range.
pub fn parse_rate_hz(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if (1.0..=10_000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{} Hz is out of range; use 1..=10000 Hz", s.trim()))
    }
}

/// A graphics rate in `[0.001, 10000]` Hz (mesh-worker's `--graphics-hz` range).
///
/// # Errors
///
/// A sentence with the valid range.
pub fn parse_fps(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if (0.001..=10_000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{} Hz is out of range; use 0.001 to 10000 Hz",
            s.trim()
        ))
    }
}

fn parse_fault(s: &str) -> Result<FaultWindow, String> {
    s.parse()
        .map_err(|e: crate::device::faulty::FaultSpecError| e.to_string())
}

/// Hard-real-time haptic server: beam-skeleton global deformation at >= 1 kHz.
#[derive(Debug, Parser)]
#[command(name = "haptic-server", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// More log lines: -v debug, -vv trace. RUST_LOG, when set, wins (iceoryx2's own log
    /// level is IOX2_LOG_LEVEL).
    #[arg(short, long, action = clap::ArgAction::Count, global = true, conflicts_with = "quiet")]
    pub verbose: u8,
    /// Fewer log lines: -q warnings and errors only, -qq errors only.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub quiet: u8,
}

impl Cli {
    /// The `tracing` filter `-v` / `-q` ask for (`info` without either); `RUST_LOG`, when
    /// set, is used instead (docs/cli.md).
    #[must_use]
    pub fn log_filter(&self) -> &'static str {
        log_filter(self.verbose, self.quiet)
    }
}

pub use cli_support::log_filter;

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the server alone (no mesh worker). Without --scene: the paper's ring, pressed by
    /// the simulated device's scripted probe (press-hold-release, repeating).
    Run(RunArgs),
    /// Run the servo loop with no physics and no publishing, to measure this machine's loop
    /// lateness on its own (the reference for `run`'s numbers).
    Baseline(BaselineArgs),
    /// Start the server (`haptic-server run`) and the mesh worker (`mesh-worker`, found next
    /// to this executable) as two child processes: the everyday use. SIGINT/SIGTERM are
    /// forwarded to both; neither is restarted: if one fails, launch says which (exit code and
    /// its last error line), stops the other cleanly and exits non-zero. With --duration-s it
    /// ends by itself and prints a summary: server ticks and lateness, worker frames, and the
    /// end-to-end latency device sample -> published mesh (the worker's measurement).
    Launch(LaunchArgs),
}

/// `haptic-server launch` arguments.
#[derive(Debug, clap::Args)]
pub struct LaunchArgs {
    /// The server's arguments (as `haptic-server run`; --json is always passed to the server
    /// so launch can read its summary).
    #[command(flatten)]
    pub run: RunArgs,
    /// The worker's graphics rate in Hz, 0.001 to 10000 (mesh-worker --graphics-hz).
    #[arg(long = "graphics-hz", alias = "fps", value_name = "HZ", default_value_t = 60.0, value_parser = parse_fps)]
    pub fps: f64,
    /// The worker declares the server stale after this many milliseconds without an anchor
    /// frame.
    #[arg(long, default_value_t = 500)]
    pub stale_ms: u64,
    /// An extra argument for mesh-worker (repeatable), e.g. --worker-arg=--export-dir=out.
    #[arg(long = "worker-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub worker_args: Vec<String>,
    /// Open the live view: the worker serves a page with the deforming object on ADDR
    /// (mesh-worker --serve ADDR; default 127.0.0.1:8088) and launch prints its URL. Loopback
    /// only unless --worker-arg=--serve-public.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = VIEW_ADDR)]
    pub view: Option<String>,
}

/// The address `launch --view` serves on without a value (mesh-worker's `--serve` default).
pub const VIEW_ADDR: &str = "127.0.0.1:8088";

/// `haptic-server baseline` arguments.
#[derive(Debug, clap::Args)]
pub struct BaselineArgs {
    /// Loop rate in Hz, 1..=10000.
    #[arg(long = "servo-hz", alias = "rate-hz", value_name = "HZ", default_value_t = 1000.0, value_parser = parse_rate_hz)]
    pub rate_hz: f64,
    /// Run time in seconds, more than 0 and at most 1e6.
    #[arg(long, default_value_t = 10.0, value_parser = parse_positive_seconds)]
    pub duration_s: f64,
    /// Ask for SCHED_FIFO 80, mlockall and pinning to the last CPU.
    #[arg(long)]
    pub rt: bool,
    /// Print the summary as one JSON object on the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Device drivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DeviceArg {
    /// The simulated PHANTOM Premium 1.5/6DOF with a scripted motion.
    Simulated,
    /// A real PHANTOM through OpenHaptics (needs the `openhaptics` feature and the SDK).
    Openhaptics,
    /// Plays the device motion of a recording (`deform record`) back, tick for tick; needs
    /// --recording FILE.
    Replay,
}

/// `haptic-server run` arguments.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML, e.g. scenes/ring.toml); absent: the built-in paper's ring.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Device driver (default: the scene's, else simulated; --recording implies replay).
    #[arg(long, value_enum)]
    pub device: Option<DeviceArg>,
    /// The recording the replay driver plays (a file written by `deform record`): each tick
    /// reads the next recorded device sample (position, orientation, velocity, buttons), in
    /// the world frame (world_T_device = identity). When the recording ends: with
    /// --duration-s the last pose is held (reported once) until the duration ends; without
    /// --duration-s the run stops there (reported once).
    #[arg(long, value_name = "FILE")]
    pub recording: Option<PathBuf>,
    /// Servo rate in Hz, 1..=10000 (default: the scene's `servo_hz`, else 1000).
    #[arg(long = "servo-hz", alias = "rate-hz", value_name = "HZ", value_parser = parse_rate_hz)]
    pub rate_hz: Option<f64>,
    /// Run for this many seconds (more than 0, at most 1e6), then stop cleanly; absent: until
    /// SIGINT/SIGTERM.
    #[arg(long, value_parser = parse_positive_seconds)]
    pub duration_s: Option<f64>,
    /// Ask for SCHED_FIFO 80, mlockall and pinning to the last CPU (refusals are reported).
    #[arg(long)]
    pub rt: bool,
    /// Print the summary as one JSON object on the last line of stdout.
    #[arg(long)]
    pub json: bool,
    /// Service-name prefix (namespace override, e.g. for tests).
    #[arg(long, default_value = shm_protocol::names::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Scene name, the namespace component after the prefix (default: the scene's, else "ring").
    #[arg(long, value_name = "NAME")]
    pub scene_name: Option<String>,
    /// Before the servo loop starts, wait up to S seconds for a mesh worker to publish on the
    /// `mesh` topic (startup only; `launch` uses it so --duration-s covers the worker too);
    /// 0..=1e6.
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    pub await_worker_s: Option<f64>,
    /// Inject a fault (repeatable; docs/reliability.md): KIND@START..END on ticks START <=
    /// k < END counted from the first tick, or KIND@START for one tick. Kinds: nan, inf,
    /// frozen, jump, read-error, write-error, deadline-miss, stall, scheduler-stop (the device,
    /// through the fault-injecting driver that wraps every driver; scheduler-stop only acts on
    /// device-clocked drivers), panic (the servo thread), hang (the servo thread spins up
    /// to 2 s; the device's amplifier lease ramps the force out), panic-publisher (after START frames), panic-supervisor (once START ticks ran).
    #[arg(long = "inject-fault", value_name = "KIND@START..END", value_parser = parse_fault)]
    pub inject_fault: Vec<FaultWindow>,
    /// Run the skeleton tier's region builds on the servo thread, in the tick that needs them
    /// (as `deform scene run` does), instead of on the builder thread: for measuring what the
    /// builder thread saves (scripts/scale.sh).
    #[arg(long)]
    pub inline_builds: bool,
    /// With --device openhaptics: open the device (calibration included), print its model,
    /// limits, workspace and calibration, run a 5 s zero-force loop on its frames and print
    /// the measured rate, then release it (docs/real-device.md). Nothing is served.
    #[arg(long)]
    pub check: bool,
}
