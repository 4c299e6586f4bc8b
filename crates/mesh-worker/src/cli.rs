//! The `mesh-worker` command line (clap).
use std::path::PathBuf;
use std::time::Duration;

use shm_protocol::ServiceNames;
use shm_protocol::names::DEFAULT_PREFIX;

use crate::export::ExportFormat;
use crate::worker::{ExportParameters, MAX_DURATION_S, MAX_FPS, MIN_FPS, WorkerParameters};

/// The graphics-rate mesh worker of the beam-skeleton haptic deformation system.
///
/// Opens the running server's topics under `<prefix>/<scene>/`, rebuilds the scene from the
/// `scene` topic, and at `--graphics-hz` interpolates every vertex from the newest anchor frame and
/// publishes the deformed mesh on `<prefix>/<scene>/mesh`. Start it before or after the
/// server; it waits for one, notices when it stops (`--stale-ms`) and picks up a new one.
///
/// At the end it prints frames, skipped deadlines, achieved fps and the end-to-end latency
/// (device sample -> mesh publish) p50/p99/max in microseconds; with `--json` as one JSON
/// object on the last stdout line. SIGINT/SIGTERM end it cleanly.
#[derive(Debug, clap::Parser)]
#[command(name = "mesh-worker", version, about, long_about)]
pub struct WorkerArgs {
    /// Scene name: the namespace component of the service names (as `haptic-server run
    /// --scene-name` uses; by default the scene file's `name`).
    #[arg(
        long = "scene-name",
        alias = "scene",
        value_name = "NAME",
        default_value = "ring"
    )]
    pub scene: String,
    /// Service-name prefix (tests use a unique one).
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// Graphics rate, in Hz, within [0.001, 10000] (the scene's `graphics_hz` is what the
    /// scene is meant for; this is the rate the worker runs at).
    #[arg(long = "graphics-hz", alias = "fps", value_name = "HZ", default_value_t = 60.0, value_parser = fps)]
    pub fps: f64,
    /// Declare the server stale after this long without an anchor frame, in milliseconds.
    #[arg(long, default_value_t = 500)]
    pub stale_ms: u64,
    /// Write deformed meshes into this directory (must exist).
    #[arg(long, value_name = "DIR")]
    pub export_dir: Option<PathBuf>,
    /// Export every N-th published frame.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub export_every: u64,
    /// Export file format.
    #[arg(long, value_enum, default_value_t = ExportFormat::Obj)]
    pub export_format: ExportFormat,
    /// Stop after this many seconds, within [0, 1e6] (default: run until SIGINT/SIGTERM).
    #[arg(long, value_name = "S", value_parser = duration_s)]
    pub duration_s: Option<f64>,
    /// Print the summary as one JSON object on the last stdout line.
    #[arg(long)]
    pub json: bool,
    /// Serve the live view (a page with three.js and a WebSocket of the deformed mesh) on
    /// ADDR: PORT, IP:PORT or localhost:PORT; without a value 127.0.0.1:8088; port 0 = any
    /// free port (the log line "live view at http://..." names it). Loopback only unless
    /// --serve-public.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::serve::DEFAULT_ADDR, value_parser = serve_addr)]
    pub serve: Option<std::net::SocketAddr>,
    /// Allow --serve on an address other than loopback (anyone who can reach it can watch).
    #[arg(long, requires = "serve")]
    pub serve_public: bool,
    /// More log lines: -v debug, -vv trace. RUST_LOG, when set, wins (iceoryx2's own log
    /// level is IOX2_LOG_LEVEL).
    #[arg(short, long, action = clap::ArgAction::Count, conflicts_with = "quiet")]
    pub verbose: u8,
    /// Fewer log lines: -q warnings and errors only, -qq errors only.
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub quiet: u8,
}

impl WorkerArgs {
    /// The `tracing` filter `-v` / `-q` ask for: `info` by default, `debug` / `trace` with
    /// -v / -vv, `warn` / `error` with -q / -qq. `RUST_LOG`, when set, is used instead
    /// (docs/cli.md).
    #[must_use]
    pub fn log_filter(&self) -> &'static str {
        cli_support::log_filter(self.verbose, self.quiet)
    }
}

/// `--serve`: an address (`crate::serve::parse_addr`).
fn serve_addr(s: &str) -> Result<std::net::SocketAddr, String> {
    crate::serve::parse_addr(s)
}

fn number(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{s} is not a finite number"))
    }
}

/// `--graphics-hz`: a finite rate in [`MIN_FPS`, `MAX_FPS`] Hz.
fn fps(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if (MIN_FPS..=MAX_FPS).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{} Hz is outside [{MIN_FPS}, {MAX_FPS}] Hz",
            s.trim()
        ))
    }
}

/// `--duration-s`: a finite duration in [0, `MAX_DURATION_S`] s.
fn duration_s(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if (0.0..=MAX_DURATION_S).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{} s is outside [0, {MAX_DURATION_S:e}] s",
            s.trim()
        ))
    }
}

/// Parses the command line: `--help` and `--version` print and exit 0; any other error is
/// one line on stderr, `mesh-worker: <clap's message> (see mesh-worker --help)`, exit 2.
///
/// # Errors
///
/// The exit code to end with.
pub fn parse() -> Result<WorkerArgs, std::process::ExitCode> {
    use clap::Parser;
    use clap::error::ErrorKind;
    match WorkerArgs::try_parse() {
        Ok(a) => Ok(a),
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            let _ = e.print();
            Err(std::process::ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!(
                "mesh-worker: {} (see mesh-worker --help)",
                fold_clap_error(&e.render().to_string())
            );
            Err(std::process::ExitCode::from(2))
        }
    }
}

pub use cli_support::fold_clap_error;

/// Why the arguments do not make worker parameters.
#[derive(Debug, thiserror::Error)]
pub enum WorkerArgsError {
    /// Bad prefix or scene name. Fix: see the message.
    #[error(transparent)]
    Name(#[from] shm_protocol::ServiceNameError),
    /// `--duration-s` is negative, not finite or above `MAX_DURATION_S`. Fix: give a number
    /// of seconds in [0, 1e6].
    #[error("--duration-s {0} must be a finite number of seconds in [0, 1e6]")]
    Duration(f64),
    /// `--serve` names an address other than loopback without `--serve-public`. Fix: serve on
    /// 127.0.0.1, or add `--serve-public` if the network may watch.
    #[error(
        "--serve {0} is not a loopback address: anyone who can reach it could watch; use 127.0.0.1:PORT, or add --serve-public to allow it"
    )]
    NotLoopback(std::net::SocketAddr),
}

impl WorkerArgs {
    /// The worker parameters these arguments ask for.
    ///
    /// # Errors
    ///
    /// [`WorkerArgsError`].
    pub fn parameters(&self) -> Result<WorkerParameters, WorkerArgsError> {
        let mut p = WorkerParameters::new(ServiceNames::new(&self.prefix, &self.scene)?);
        p.fps = self.fps;
        p.stale = Duration::from_millis(self.stale_ms);
        p.export = self.export_dir.as_ref().map(|dir| ExportParameters {
            dir: dir.clone(),
            every: self.export_every,
            format: self.export_format,
        });
        p.duration = match self.duration_s {
            None => None,
            Some(s) if s.is_finite() && (0.0..=MAX_DURATION_S).contains(&s) => {
                Some(Duration::from_secs_f64(s))
            }
            Some(s) => return Err(WorkerArgsError::Duration(s)),
        };
        if let Some(addr) = self.serve
            && !crate::serve::is_loopback(&addr)
            && !self.serve_public
        {
            return Err(WorkerArgsError::NotLoopback(addr));
        }
        p.serve = self.serve;
        Ok(p)
    }
}

/// Runs the worker on a fresh tokio runtime until the duration ends or SIGINT/SIGTERM.
///
/// # Errors
///
/// The runtime or the signal handlers could not be set up (`std::io::Error`), or the worker
/// failed ([`WorkerRunError`](crate::WorkerRunError)).
pub fn run_to_end(p: WorkerParameters) -> anyhow::Result<crate::WorkerSummary> {
    use tokio::signal::unix::{SignalKind, signal};
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_time()
        .enable_io()
        .build()?;
    rt.block_on(async move {
        let mut int = signal(SignalKind::interrupt())?;
        let mut term = signal(SignalKind::terminate())?;
        let stop = async move {
            tokio::select! {
                _ = int.recv() => tracing::info!("SIGINT: stopping"),
                _ = term.recv() => tracing::info!("SIGTERM: stopping"),
            }
        };
        let task = tokio::spawn(crate::worker::run(p, stop));
        Ok(task.await??)
    })
}

/// The exit code of a failed run (docs/cli.md): 2 when the parameters are bad
/// ([`WorkerRunError::BadParameter`](crate::WorkerRunError::BadParameter)), 1 for every
/// runtime failure (the iceoryx2 node, the mesh topic, a port, an export write, the runtime or
/// the signal handlers).
#[must_use]
pub fn exit_code(e: &anyhow::Error) -> u8 {
    match e.downcast_ref::<crate::WorkerRunError>() {
        Some(crate::WorkerRunError::BadParameter(_)) => 2,
        _ => 1,
    }
}

/// Prints the summary: a text block on stderr and, with `json`, one JSON object on stdout.
pub fn print_summary(s: &crate::WorkerSummary, json: bool) {
    eprintln!(
        "mesh-worker: {} frames ({} skipped) at {:.1} fps, latency p50 {} us p99 {} us max {} us \
         ({} scenes loaded, {} restarts, {} stale)",
        s.frames,
        s.skipped,
        s.fps,
        s.latency_p50_us,
        s.latency_p99_us,
        s.latency_max_us,
        s.scenes_loaded,
        s.restarts,
        s.stale_events
    );
    if json {
        match serde_json::to_string(s) {
            Ok(line) => println!("{line}"),
            Err(e) => eprintln!("mesh-worker: could not encode the summary: {e}"),
        }
    } else {
        println!(
            "frames {}\nskipped {}\nfps {:.2}\nlatency_p50_us {}\nlatency_p99_us {}\nlatency_max_us {}",
            s.frames, s.skipped, s.fps, s.latency_p50_us, s.latency_p99_us, s.latency_max_us
        );
    }
}

#[cfg(test)]
mod tests {
    use super::exit_code;
    use crate::WorkerRunError;

    #[test]
    fn bad_parameters_exit_2_and_runtime_failures_exit_1() {
        let bad = anyhow::Error::from(WorkerRunError::BadParameter("--fps 0".into()));
        assert_eq!(exit_code(&bad), 2);
        assert_eq!(exit_code(&bad.context("starting the worker")), 2);
        for runtime in [
            WorkerRunError::Node("no /dev/shm".into()),
            WorkerRunError::Port {
                what: "mesh publisher",
                cause: "too many".into(),
            },
        ] {
            assert_eq!(exit_code(&anyhow::Error::from(runtime)), 1);
        }
        let io = std::io::Error::other("signal handler");
        assert_eq!(exit_code(&anyhow::Error::from(io)), 1);
    }
}
