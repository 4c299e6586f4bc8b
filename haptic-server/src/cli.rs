//! Command-line types of the `haptic-server` binary (clap).
use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// Hard-real-time haptic server: beam-skeleton global deformation at >= 1 kHz.
#[derive(Debug, Parser)]
#[command(name = "haptic-server", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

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
    /// The worker's graphics rate \[Hz\].
    #[arg(long, default_value_t = 60.0)]
    pub fps: f64,
    /// The worker declares the server stale after this long without an anchor frame \[ms\].
    #[arg(long, default_value_t = 500)]
    pub stale_ms: u64,
    /// An extra argument for mesh-worker (repeatable), e.g. --worker-arg=--export-dir=out.
    #[arg(long = "worker-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub worker_args: Vec<String>,
}

/// `haptic-server baseline` arguments.
#[derive(Debug, clap::Args)]
pub struct BaselineArgs {
    /// Loop rate \[Hz\].
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// Run time \[s\].
    #[arg(long, default_value_t = 10.0)]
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
    #[arg(long)]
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
    /// Servo rate \[Hz\], 1..=10000 (default: the scene's, else 1000).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// Run for this many seconds, then stop cleanly; absent: until SIGINT/SIGTERM.
    #[arg(long)]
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
    #[arg(long)]
    pub scene_name: Option<String>,
    /// Before the servo loop starts, wait up to S seconds for a mesh worker to publish on the
    /// `mesh` topic (startup only; `launch` uses it so --duration-s covers the worker too).
    #[arg(long, value_name = "S")]
    pub await_worker_s: Option<f64>,
}
