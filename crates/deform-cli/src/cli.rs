//! Command-line types (clap). One struct per subcommand; the logic lives in `command/`.
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

/// The operator's tool for the beam-skeleton haptic deformation system.
///
/// Every quantity is SI: metres, newtons, pascals, radians. Results go to stdout; errors go
/// to stderr as one line, with exit code 2 for bad input (a flag, a file, a name) and 1 for a
/// runtime failure (no such topic, nothing published, shared memory).
#[derive(Debug, Parser)]
#[command(name = "deform", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// More output on stderr: the progress lines also when stderr is not a terminal, and
    /// log lines at debug (-v) or trace (-vv). RUST_LOG, when set, wins for the log lines.
    #[arg(short, long, action = clap::ArgAction::Count, global = true, conflicts_with = "quiet")]
    pub verbose: u8,
    /// Less output on stderr: no progress lines, log lines at warn (-q) or error (-qq).
    /// Errors are always printed.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub quiet: u8,
}

impl Cli {
    /// `-v` count minus `-q` count: > 0 more, < 0 less on stderr.
    #[must_use]
    pub fn verbosity(&self) -> i8 {
        let count = |n: u8| i8::try_from(n.min(64)).unwrap_or(64);
        count(self.verbose) - count(self.quiet)
    }

    /// The `tracing` filter of [`verbosity`](Self::verbosity): `info` by default, `debug` /
    /// `trace` with -v / -vv, `warn` / `error` with -q / -qq.
    #[must_use]
    pub fn log_filter(&self) -> &'static str {
        cli_support::log_filter(self.verbose, self.quiet)
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate one circular cantilever beam: free-end displacement and end compliance.
    #[command(
        allow_negative_numbers = true,
        long_about = "Evaluate one circular cantilever beam (the circular beam of Cui, Xiao & Song, with the \
    corrections listed in docs/model.md §4.4).\n\n\
    Geometry: give either --inner-radius and --outer-radius, or --mid-radius and --width (use the \
    second form for very large radii, where a and b as floating-point numbers no longer carry the width).\n\n\
    Conventions: the loaded (free) end is at theta = 0, the clamped end at theta = span. u is the radial \
    displacement (positive away from the centre of curvature), v the tangential one (positive towards the \
    clamp), both at mid radius r0 = (a+b)/2 of the free end. F1 > 0 pushes the tip towards the centre; \
    F2 > 0 acts along -e_theta (away from the clamp); the couple M is counter-clockwise on the free face.\n\n\
    Loads are in newtons (couple in N m) carried by the out-of-plane thickness (default 1 m, so by default \
    loads are per unit thickness).\n\n\
    Output: u and v [m], the 2x2 end compliance [m/N] mapping (F1, F2) to (u, v) for the chosen tangential \
    arm, and the model used. --json prints one JSON object with the keys u, v, compliance (row-major), \
    model, plane, clamp.\n\n\
    Example: deform beam --inner-radius 0.045 --outer-radius 0.055 --span-rad 1.5707963 --youngs-pa 3e6 \
    --poisson 0.47 --radial 1"
    )]
    Beam(BeamArgs),
    /// Validate a scene file and show what it will simulate, or play it headless.
    #[command(subcommand)]
    Scene(SceneCommand),
    /// List the shared-memory topics (iceoryx2 services): ours with publishers, subscribers
    /// and history, others marked.
    #[command(
        long_about = "List every iceoryx2 service on this machine. Ours (payload types \
    beamskel.*) come first with their publisher and subscriber counts and history size; services of \
    other applications are marked \"(not ours)\".\n\n\
    --json prints one JSON array of objects with the keys name, pattern, payload, publishers, \
    subscribers, history, nodes, ours (publishers/subscribers are null for services not ours).\n\n\
    Example: deform topics --prefix beamskel --json"
    )]
    Topics(TopicsArgs),
    /// Print decoded samples of one topic (not hex), one per line.
    #[command(
        long_about = "Subscribe to one topic of a running scene and print its samples \
    decoded: anchors (displacements, forces, contact regions), device (pose, commanded force), \
    telemetry (tick statistics), scene (the snapshot's counts and effects) or mesh (vertex count, \
    bounding box). A late subscriber first gets the newest sample (history 1).\n\n\
    --json prints one JSON object per line: {\"topic\", \"received_ns\", \"sample\"}.\n\n\
    Errors (exit 1): no such topic (start haptic-server, check --scene-name/--prefix), a protocol or \
    layout mismatch (run every process from the same build), nothing published within --timeout-s.\n\n\
    Example: deform echo anchors --count 3 --json --scene-name ring"
    )]
    Echo(EchoArgs),
    /// Rate, inter-arrival jitter, latency and sequence gaps of one topic.
    #[command(
        long_about = "Measure one topic for --duration-s after its first sample: rate [Hz], \
    inter-arrival time p50/p99/p99.9/max and its standard deviation (jitter) [us], latency from the \
    payload's time stamps (receive - publish time, and receive - device time = end to end) \
    p50/p99/p99.9/max [us] (hdrhistogram), and sequence gaps (jumps > 1), missing samples and \
    restarts (sequence going back). Times are CLOCK_MONOTONIC; latencies include up to one poll \
    interval (--poll-us).\n\n\
    Example: deform stats anchors --duration-s 5 --json"
    )]
    Stats(StatsArgs),
    /// Record every topic of a scene to an MCAP file (docs/recordings.md).
    #[command(
        long_about = "Subscribe to the topics of one scene and write every sample with its \
    receive time to FILE as MCAP: one channel per topic holding each sample's raw #[repr(C)] bytes \
    with the payload's layout as the schema, a JSON twin channel per fixed-size topic (Foxglove \
    Studio plots it), the scene snapshot as an attachment, zstd chunks and a summary \
    (docs/recordings.md). Topics that do not exist are skipped with a note. A progress line goes to \
    stderr every second. Without --duration-s it records until Ctrl-C (SIGINT), SIGTERM or SIGQUIT, \
    which end it between two samples and write the summary, so the file is complete; a chunk reaches \
    the file at least every 100 ms, so a SIGKILL loses at most that (readers use every complete chunk \
    of a cut file). Samples of another protocol or layout are skipped, counted and reported once.\n\n\
    Example: deform record --duration-s 2 -o session.mcap --scene-name ring"
    )]
    Record(RecordArgs),
    /// Republish a recording so the worker and any other client see the session again.
    #[command(
        long_about = "Create the recorded scene's topics (under the recorded namespace, or \
    --prefix/--scene-name) and publish the recorded samples with their recorded timing scaled by --speed. \
    Samples go out unchanged, headers included, so a replayed frame equals the recorded one bit for bit. \
    The scene snapshot goes out first; --lead-s and --wait-subscribers give a mesh worker time to attach \
    before the first anchor frame. A running server of the same scene must be stopped first (or replay \
    under another --prefix).\n\n\
    Reads MCAP recordings and the earlier bincode ones.\n\n\
    Example: deform replay session.mcap --speed 0.5"
    )]
    Replay(ReplayArgs),
    /// Per-anchor force against time from a recording, as CSV and optionally a PNG plot.
    #[command(
        long_about = "Read the anchor frames of a recording and write one CSV row per frame: \
    t_s (from the device time stamps), sequence, contact_force_n (sum of |F| over regions), then for \
    each anchor J aJ_fx, aJ_fy, aJ_fz, aJ_n [N] - the data of the paper's Fig. 8. --plot draws |F| of \
    every anchor against time.\n\n\
    Example: deform export-forces session.mcap -o forces.csv --plot forces.png"
    )]
    ExportForces(ExportForcesArgs),
    /// What a recording holds: format, channels, message counts, time span, scene.
    #[command(
        long_about = "Read a recording (MCAP or the earlier bincode format) from start to end and \
    print what it holds, like `ros2 bag info`: format, size, namespace, time span, the channels with \
    their encoding, schema and message count, the attachments, the scene snapshot (name, vertices, \
    anchors) and whether the file was finished (an MCAP file without its summary was cut: every \
    complete chunk before the cut is counted).\n\n\
    Example: deform info session.mcap --json"
    )]
    Info(InfoArgs),
    /// Rewrite a recording (e.g. an earlier bincode one) as MCAP.
    #[command(
        long_about = "Read every entry of IN (MCAP or the earlier bincode format: a cut file gives \
    its complete entries, said once) and write them to OUT as MCAP, the format `deform record` \
    writes (docs/recordings.md). The receive times, headers and payloads are kept bit for bit.\n\n\
    Example: deform convert old.bskrec new.mcap"
    )]
    Convert(ConvertArgs),
    /// What accuracy costs in time: every model configuration against a converged
    /// finite-element reference of the same object (felt force, global deformation, cost).
    #[command(
        long_about = "For each scene's object, at the point the scene's device presses (and with a 30-degree \
    oblique load), compare the beam-skeleton model in every configuration (anchors 4-64, straight vs \
    circular beams, exact vs thin curved beams, tangential load, anchor rule, rebuild tolerance, \
    interpolation k, falloff and contact distance, contact law) and the other model tiers (`tier=skeleton`, `tier=precomputed`: docs/tiers.md) with the finite-element reference \
    (crates/fem, Richardson over --levels mesh levels): the felt force of the probe sphere at 0.2, 0.5, 1, \
    2 mm and at the depth of the PHANTOM's 8.5 N (ratio model/FEM); the anchor displacement per newton \
    (magnitude ratio, direction cosine) and the whole-surface field (area-weighted relative L2, max) at \
    the 1 mm force; the cost (servo tick median, skeleton build, worker frame, FEM assembly, \
    factorisation, solve and re-solve).\n\n\
    Without FILE: the four shipped objects and scenes/study/thick-ring.toml. --json prints one object \
    with every row; --out DIR also writes DIR/accuracy.json, a log-log plot of error against time per \
    object and DIR/tables.md (scripts/accuracy.sh turns them into docs/accuracy.md). Progress goes to \
    stderr. --quick: coarse FEM levels and a couple of configurations.\n\n\
    Example: deform accuracy scenes/ring.toml --quick --json"
    )]
    Accuracy(AccuracyArgs),
    /// The finite-element reference of a scene's object under one load: per mesh level and
    /// the extrapolated estimate.
    #[command(
        allow_negative_numbers = true,
        long_about = "Solve the scene's own object (its [object], [material] and [support]: every boundary \
    node within bottom_height_m of the lowest point clamped) with the finite-element reference (crates/fem: \
    quadratic tetrahedra on meshes that follow the curved surfaces, sparse Cholesky) on --levels mesh levels \
    graded towards the load point, each dividing every size by 1.5, and extrapolate (Richardson with the \
    observed order, or the finest level with the last difference as error bar; docs/fem.md).\n\n\
    The load acts at --at (snapped to the surface; n is the outward normal there): --force FX,FY,FZ spreads \
    the total force as a uniform traction over the surface within --patch-radius; --indent D pushes that \
    patch as a rigid flat frictionless punch by D along -n; --sphere-radius R --depth D presses a rigid \
    frictionless sphere (centre at at + (R - D) n) by D. SI units, the scene's frame.\n\n\
    Output per level: dofs, elements, assembly/factorisation/solve times, the time of one more solve with \
    the factorisation kept (resolve_s), peak memory, load_point_u (displacement of the load point), \
    reaction_n (the force the load applies to the object) and the displacement at each --query point \
    (snapped to the surface). --json prints one object {\"levels\": [...], \"estimate\": {...}}. Progress \
    goes to stderr when it is a terminal. Objects of kind = \"mesh\" are refused (no tetrahedral mesher).\n\n\
    Example: deform fem scenes/ring.toml --at 0,0,0.14 --sphere-radius 0.01 --depth 0.001 --levels 3 --json"
    )]
    Fem(FemArgs),
    /// Print a shell completion script for deform on stdout.
    #[command(
        long_about = "Print a completion script for deform's subcommands and flags on stdout \
    (clap_complete). Install it where your shell looks for completions, e.g.\n\n\
    bash: deform completions bash > ~/.local/share/bash-completion/completions/deform\n\
    zsh:  deform completions zsh > ~/.zfunc/_deform (with fpath+=~/.zfunc before compinit)\n\
    fish: deform completions fish > ~/.config/fish/completions/deform.fish"
    )]
    Completions(CompletionsArgs),
    /// Print deform's man page (roff) on stdout, or write one page per command into a folder.
    #[command(
        long_about = "Print the man page of deform (section 1, roff, from the same text as \
    --help; clap_mangen) on stdout: `deform manpage | man -l -`. With --out-dir DIR, write \
    deform.1 and one page per subcommand (deform-echo.1, deform-scene-check.1, ...) into DIR, \
    e.g. ~/.local/share/man/man1."
    )]
    Manpage(ManpageArgs),
    /// Print the JSON Schema of a command's --json output (docs/schemas/).
    #[command(
        long_about = "Print the JSON Schema (draft 2020-12, schemars) of what COMMAND --json \
    prints: the same Rust types emit the output, so the schema is what the output is. The \
    schemas are committed under docs/schemas/deform/ for editors and other tools.\n\n\
    Example: deform schema stats > stats.schema.json"
    )]
    Schema(SchemaArgs),
}

/// `deform schema`.
#[derive(Debug, clap::Args)]
pub struct SchemaArgs {
    /// The command whose --json output to describe.
    #[arg(value_enum)]
    pub command: SchemaOf,
}

/// The commands with a typed --json output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemaOf {
    /// `deform beam --json`: one object.
    Beam,
    /// `deform topics --json`: an array of rows.
    Topics,
    /// `deform stats --json`: one object.
    Stats,
    /// `deform record --json`: one object.
    Record,
    /// `deform replay --json`: one object.
    Replay,
    /// `deform info --json`: one object.
    Info,
}

/// `deform completions`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `deform manpage`.
#[derive(Debug, clap::Args)]
pub struct ManpageArgs {
    /// Write deform.1 and a page per subcommand into this folder (created if missing)
    /// instead of printing deform.1.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<std::path::PathBuf>,
}

/// `deform fem`.
#[derive(Debug, clap::Args)]
pub struct FemArgs {
    /// Scene file (TOML).
    pub file: std::path::PathBuf,
    /// Load point X,Y,Z [m] (snapped to the surface).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        value_name = "X,Y,Z",
        allow_hyphen_values = true
    )]
    pub at: Vec<f64>,
    /// Total force FX,FY,FZ [N], as a uniform traction over the patch.
    #[arg(long, value_delimiter = ',', value_name = "FX,FY,FZ", allow_hyphen_values = true, conflicts_with_all = ["indent", "sphere_radius", "depth"])]
    pub force: Option<Vec<f64>>,
    /// Flat punch depth [m] along the inward normal.
    #[arg(long, value_name = "D", conflicts_with_all = ["sphere_radius", "depth"])]
    pub indent: Option<f64>,
    /// Rigid sphere radius [m] (with --depth).
    #[arg(long, value_name = "R", requires = "depth")]
    pub sphere_radius: Option<f64>,
    /// Sphere depth [m] along the inward normal (with --sphere-radius).
    #[arg(long, value_name = "D", requires = "sphere_radius")]
    pub depth: Option<f64>,
    /// Patch radius [m] of --force and --indent.
    #[arg(long, value_name = "R", default_value_t = 0.004)]
    pub patch_radius: f64,
    /// Number of mesh levels.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub levels: usize,
    /// First mesh level.
    #[arg(long, value_name = "L", default_value_t = 0)]
    pub first_level: usize,
    /// Query point X,Y,Z [m] (snapped to the surface); repeatable.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub query: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The namespace of a running scene: `<prefix>/<scene>/<topic>`.
#[derive(Debug, Clone, clap::Args)]
pub struct NamespaceArgs {
    /// Scene name: the namespace component the server runs under (`haptic-server run
    /// --scene-name`, or the scene file's `name`).
    #[arg(
        long = "scene-name",
        alias = "scene",
        value_name = "NAME",
        default_value = "ring"
    )]
    pub scene: String,
    /// Service-name prefix.
    #[arg(long, default_value = "beamskel")]
    pub prefix: String,
}

/// A topic of a running scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TopicArg {
    /// Anchor displacements, forces, contact regions (every servo tick).
    Anchors,
    /// Device pose and commanded force (every servo tick).
    Device,
    /// Loop statistics (10 Hz).
    Telemetry,
    /// The scene snapshot (once, history 1).
    Scene,
    /// The deformed mesh (graphics rate, from mesh-worker).
    Mesh,
}

/// `deform topics`.
#[derive(Debug, clap::Args)]
pub struct TopicsArgs {
    /// Only services whose name starts with `<PREFIX>/`.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Print one JSON array.
    #[arg(long)]
    pub json: bool,
}

/// `deform echo`.
#[derive(Debug, clap::Args)]
pub struct EchoArgs {
    /// The topic.
    #[arg(value_enum)]
    pub topic: TopicArg,
    /// Stop after N samples (0 = until the topic goes quiet for --timeout-s or Ctrl-C).
    #[arg(long, default_value_t = 10)]
    pub count: u64,
    /// Give up when nothing arrives for this long [s].
    #[arg(long, default_value_t = 5.0, value_parser = seconds)]
    pub timeout_s: f64,
    /// One JSON object per line.
    #[arg(long)]
    pub json: bool,
    /// Namespace.
    #[command(flatten)]
    pub ns: NamespaceArgs,
}

/// `deform stats`.
#[derive(Debug, clap::Args)]
pub struct StatsArgs {
    /// The topic.
    #[arg(value_enum)]
    pub topic: TopicArg,
    /// Measure for this long after the first sample [s].
    #[arg(long = "duration-s", alias = "seconds", value_name = "S", default_value_t = 5.0, value_parser = positive_seconds)]
    pub seconds: f64,
    /// Give up when no first sample arrives within this long [s].
    #[arg(long, default_value_t = 5.0, value_parser = seconds)]
    pub timeout_s: f64,
    /// Poll interval of the subscriber [us], at most 1000000.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(0..=1_000_000))]
    pub poll_us: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Namespace.
    #[command(flatten)]
    pub ns: NamespaceArgs,
}

/// `deform record`.
#[derive(Debug, clap::Args)]
pub struct RecordArgs {
    /// Record for this long [s] (default: until Ctrl-C, SIGINT or SIGTERM; the file is
    /// complete either way).
    #[arg(long = "duration-s", alias = "seconds", value_name = "S", value_parser = positive_seconds)]
    pub seconds: Option<f64>,
    /// Output file.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: std::path::PathBuf,
    /// Topics to record (comma-separated; default: all five).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub topics: Vec<TopicArg>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
    /// Leave out the JSON twin channels (the raw channels alone: a smaller file that
    /// Foxglove still lists, and decodes with its ROS 1 decoder).
    #[arg(long)]
    pub no_json: bool,
    /// Write uncompressed chunks (default: zstd).
    #[arg(long)]
    pub no_compression: bool,
    /// Namespace.
    #[command(flatten)]
    pub ns: NamespaceArgs,
}

/// `deform info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The recording.
    pub file: std::path::PathBuf,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// `deform convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// The recording to read (MCAP or bincode).
    pub input: std::path::PathBuf,
    /// The MCAP file to write.
    pub output: std::path::PathBuf,
    /// Leave out the JSON twin channels.
    #[arg(long)]
    pub no_json: bool,
}

/// `deform replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The recording.
    pub file: std::path::PathBuf,
    /// Time scale: 1 = as recorded, 2 = twice as fast, 0 = as fast as possible (otherwise
    /// within [0.001, 1000000]).
    #[arg(long, default_value_t = 1.0, value_parser = speed)]
    pub speed: f64,
    /// Replay under this prefix instead of the recorded one.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Replay under this scene name instead of the recorded one.
    #[arg(long = "scene-name", alias = "scene", value_name = "NAME")]
    pub scene: Option<String>,
    /// Wait this long after publishing the scene before the first frame [s].
    #[arg(long, default_value_t = 0.5, value_parser = seconds)]
    pub lead_s: f64,
    /// Also wait until the anchors topic has this many subscribers.
    #[arg(long, default_value_t = 0)]
    pub wait_subscribers: usize,
    /// Give up waiting for subscribers after this long [s].
    #[arg(long, default_value_t = 10.0, value_parser = seconds)]
    pub timeout_s: f64,
    /// Keep the topics up this long after the last sample [s].
    #[arg(long, default_value_t = 0.5, value_parser = seconds)]
    pub linger_s: f64,
    /// Longest pause replayed between two entries [s]; a longer gap in the receive times
    /// (or a time that goes back) is shortened to this (or to 0), counted and reported once.
    #[arg(long, default_value_t = 10.0, value_parser = seconds)]
    pub max_gap_s: f64,
    /// Also republish recorded meshes (off: a running mesh-worker makes its own).
    #[arg(long)]
    pub with_mesh: bool,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

/// `deform export-forces`.
#[derive(Debug, clap::Args)]
pub struct ExportForcesArgs {
    /// The recording.
    pub file: std::path::PathBuf,
    /// CSV output.
    #[arg(short = 'o', long = "output", value_name = "CSV")]
    pub output: std::path::PathBuf,
    /// Also draw |F| per anchor against time into this PNG.
    #[arg(long, value_name = "PNG")]
    pub plot: Option<std::path::PathBuf>,
}

/// `deform accuracy`.
#[derive(Debug, clap::Args)]
pub struct AccuracyArgs {
    /// Scene files (default: the four shipped objects and scenes/study/thick-ring.toml).
    pub files: Vec<std::path::PathBuf>,
    /// FEM mesh levels to solve (default 4; 2 with --quick).
    #[arg(long, value_name = "N")]
    pub levels: Option<usize>,
    /// First FEM level.
    #[arg(long, value_name = "L", default_value_t = 0)]
    pub first_level: usize,
    /// Coarse FEM levels (the default grading, not refined for the contact), a couple of
    /// configurations, short timings.
    #[arg(long)]
    pub quick: bool,
    /// Ticks of the timed ramp (default 2000; 200 with --quick).
    #[arg(long, value_name = "N")]
    pub ticks: Option<usize>,
    /// Surface vertices compared with the FEM (default 400; 60 with --quick).
    #[arg(long, value_name = "N")]
    pub surface_samples: Option<usize>,
    /// Print one JSON object with every row.
    #[arg(long)]
    pub json: bool,
    /// Also write accuracy.json, the plots and tables.md into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// With --out: keep the objects that an earlier run with the same settings already wrote to
    /// DIR/accuracy.json (the report is rewritten after each object) and study only the others,
    /// so a long study that was cut short goes on where it stopped.
    #[arg(long, requires = "out", conflicts_with = "from")]
    pub resume: bool,
    /// Do not compute: read the report of an earlier `--json` or `--out` run and print or
    /// write it again (re-rendering the tables and plots).
    #[arg(long, value_name = "JSON", conflicts_with_all = ["files", "quick", "levels"])]
    pub from: Option<std::path::PathBuf>,
}

/// `deform scene ...`.
#[derive(Debug, Subcommand)]
pub enum SceneCommand {
    /// Validate a scene and print the resolved pipeline: the stages of the servo tick and the
    /// worker frame (only the effects the scene calls for), the capacities, the memory it uses.
    ///
    /// A malformed scene is one line on stderr, `file:line:column: key: problem`, exit code 2.
    Check {
        /// The scene file (TOML; see scenes/ for examples).
        file: std::path::PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Play a scene headless (every tool follows its script; no device, no shared memory) and
    /// print CSV on stdout: time, each tool's force, each anchor's force magnitude [N] (the `paper` tier) or displacement magnitude [mm] (the other tiers).
    Run {
        /// The scene file.
        file: std::path::PathBuf,
        /// Scene time to play [s], at most 10000.
        #[arg(long = "duration-s", alias = "seconds", value_name = "S", default_value_t = 5.0, value_parser = scene_seconds)]
        seconds: f64,
        /// Rows per second of scene time (the model steps at the scene's servo rate).
        #[arg(long, default_value_t = 100.0, value_parser = rate_hz)]
        rows_per_s: f64,
    },
    /// Render the scene headless to PNG pictures: the deformed mesh at chosen moments
    /// (displacements magnified by --magnify, coloured by their true magnitude) and, against
    /// time, the per-anchor force (the `paper` tier: the data of the paper's Fig. 8) or the
    /// per-anchor displacement (the tiers whose load paths end at the support), plus its CSV.
    Figures {
        /// The scene file.
        file: std::path::PathBuf,
        /// Folder for the pictures (created if missing).
        #[arg(long, default_value = "docs/figures")]
        out_dir: std::path::PathBuf,
        /// Moments to picture [s], comma separated.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 1.5, 2.5], value_parser = scene_time)]
        times: Vec<f64>,
        /// Displacement magnification of the pictures (the colours show the true magnitude).
        #[arg(long, default_value_t = 40.0)]
        magnify: f64,
        /// Camera azimuth about +z [deg].
        #[arg(long, default_value_t = -60.0, allow_negative_numbers = true)]
        azimuth_deg: f64,
        /// Camera elevation above the xy plane [deg].
        #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
        elevation_deg: f64,
        /// Scene time of the force-against-time plot [s].
        #[arg(long = "forces-duration-s", alias = "forces-seconds", value_name = "S", default_value_t = 4.0, value_parser = scene_seconds)]
        forces_seconds: f64,
        /// Model tier to render instead of the scene's `[model] kind` (`paper`, `skeleton`,
        /// `precomputed`); the file names then carry it (`NAME-TIER-...`).
        #[arg(long, value_parser = ["paper", "skeleton", "precomputed"])]
        tier: Option<String>,
        /// Press travel of every scripted press (the device's and the tools') instead of the
        /// scene's `travel_m` [m] (the paper tier reaches the PHANTOM's 8.5 N within 0.5 mm).
        #[arg(long, value_parser = travel)]
        travel_m: Option<f64>,
    },
}

fn travel(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 && x <= 1.0 {
        Ok(x)
    } else {
        Err(format!("{} m is outside (0, 1] m", s.trim()))
    }
}

/// `deform beam`: one circular (curved) cantilever, clamped at theta = span, loaded at theta = 0.
#[derive(Debug, clap::Args)]
pub struct BeamArgs {
    /// Inner radius a [m] (with --outer-radius).
    #[arg(long, value_name = "A")]
    pub inner_radius: Option<f64>,
    /// Outer radius b [m] (with --inner-radius).
    #[arg(long, value_name = "B")]
    pub outer_radius: Option<f64>,
    /// Mid radius r0 = (a+b)/2 [m] (with --width).
    #[arg(long, value_name = "R")]
    pub mid_radius: Option<f64>,
    /// Radial width h = b - a [m] (with --mid-radius).
    #[arg(long, value_name = "H")]
    pub width: Option<f64>,
    /// Span angle between the loaded and the clamped end [rad], in (0, 2 pi).
    #[arg(long, value_name = "T")]
    pub span_rad: f64,
    /// Young's modulus E [Pa], > 0.
    #[arg(long = "youngs-pa", alias = "youngs", value_name = "E")]
    pub youngs: f64,
    /// Poisson's ratio, in (-1, 0.5).
    #[arg(long, value_name = "MU")]
    pub poisson: f64,
    /// Out-of-plane thickness [m] that carries the loads.
    #[arg(long, value_name = "TZ", default_value_t = 1.0)]
    pub thickness: f64,
    /// Radial end load F1 [N]; positive pushes the tip towards the centre.
    #[arg(
        long,
        value_name = "F1",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub radial: f64,
    /// Tangential end load F2 [N]; positive acts along -e_theta (away from the clamp).
    #[arg(
        long,
        value_name = "F2",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub tangential: f64,
    /// Where the tangential load acts: through the centre of curvature (the paper's field), at mid
    /// radius, or at the outer fibre where the contact point sits. The difference is an end couple.
    #[arg(long, value_enum, default_value_t = ArmArg::Outer)]
    pub tangential_arm: ArmArg,
    /// Extra end couple M [N m], counter-clockwise on the free face.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub couple: f64,
    /// Plane stress (thin plate) or plane strain (long prism).
    #[arg(long, value_enum, default_value_t = PlaneArg::Stress)]
    pub plane: PlaneArg,
    /// Clamp condition at mid radius of the fixed end: radial (u = v = dv/dr = 0, recommended),
    /// axial (du/dtheta = 0) or mean (mean rotation zero).
    #[arg(long, value_enum, default_value_t = ClampArg::Radial)]
    pub clamp: ClampArg,
    /// Exact plane-elasticity solution or the thin curved-beam (Castigliano) approximation.
    #[arg(long, value_enum, default_value_t = ModelArg::Exact)]
    pub model: ModelArg,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `--tangential-arm`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ArmArg {
    /// Line of action through the centre of curvature.
    Centre,
    /// At mid radius r0.
    Mid,
    /// At the outer fibre b.
    Outer,
}

/// `--plane`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PlaneArg {
    /// Plane stress.
    Stress,
    /// Plane strain.
    Strain,
}

/// `--clamp`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ClampArg {
    /// u = v = dv/dr = 0 at (r0, span).
    Radial,
    /// u = v = du/dtheta = 0 at (r0, span).
    Axial,
    /// u = v = 0 and zero mean rotation at (r0, span).
    Mean,
}

/// `--model`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ModelArg {
    /// Exact plane elasticity.
    Exact,
    /// Thin curved beam (Castigliano, bending energy only).
    Thin,
}

/// Longest duration any seconds flag takes [s] (11.6 days): more is a typo, and
/// `Duration::from_secs_f64` / `Instant + Duration` must never see an absurd value.
pub const MAX_SECONDS: f64 = 1e6;
/// Longest scene time `deform scene run|figures` plays [s] (10^7 servo ticks at 1 kHz).
pub const MAX_SCENE_SECONDS: f64 = 1e4;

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

/// A duration in [0, MAX_SECONDS] s.
fn seconds(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if (0.0..=MAX_SECONDS).contains(&x) {
        Ok(x)
    } else {
        Err(format!("{} s is outside [0, {MAX_SECONDS:e}] s", s.trim()))
    }
}

/// A duration in (0, MAX_SECONDS] s.
fn positive_seconds(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 && x <= MAX_SECONDS {
        Ok(x)
    } else {
        Err(format!("{} s is outside (0, {MAX_SECONDS:e}] s", s.trim()))
    }
}

/// A scene time in (0, MAX_SCENE_SECONDS] s.
fn scene_seconds(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 && x <= MAX_SCENE_SECONDS {
        Ok(x)
    } else {
        Err(format!(
            "{} s is outside (0, {MAX_SCENE_SECONDS:e}] s",
            s.trim()
        ))
    }
}

/// A moment of scene time in [0, MAX_SCENE_SECONDS] s.
fn scene_time(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if (0.0..=MAX_SCENE_SECONDS).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{} s is outside [0, {MAX_SCENE_SECONDS:e}] s",
            s.trim()
        ))
    }
}

/// A rate in (0, 1e6] Hz.
fn rate_hz(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 && x <= 1e6 {
        Ok(x)
    } else {
        Err(format!("{} Hz is outside (0, 1e6] Hz", s.trim()))
    }
}

/// A replay speed: 0 (as fast as possible) or within [1e-3, 1e6].
fn speed(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x == 0.0 || (1e-3..=1e6).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{} is neither 0 (as fast as possible) nor within [0.001, 1e6]",
            s.trim()
        ))
    }
}

/// Parses the command line. `--help` and `--version` print and exit 0; any other parse error
/// prints one line on stderr and exits 2.
pub fn parse() -> Result<Cli, ExitCode> {
    match Cli::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) => {
            use clap::error::ErrorKind;
            match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    let _ = e.print();
                    Err(ExitCode::SUCCESS)
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = e.print();
                    Err(ExitCode::from(2))
                }
                _ => {
                    let args: Vec<String> = std::env::args().collect();
                    let help = help_command(&args);
                    eprintln!(
                        "deform: {} (see `{help} --help`)",
                        fold_clap_error(&e.render().to_string())
                    );
                    Err(ExitCode::from(2))
                }
            }
        }
    }
}

pub use cli_support::fold_clap_error;

/// The command whose help fits the arguments: `deform`, `deform echo`, `deform scene check`
/// (the subcommands named in `args`, which start with the program name).
fn help_command(args: &[String]) -> String {
    use clap::CommandFactory;
    let mut cmd = Cli::command();
    let mut path = vec!["deform".to_string()];
    for arg in args.iter().skip(1) {
        if arg == "--" || !cmd.has_subcommands() {
            break;
        }
        if arg.starts_with('-') {
            continue;
        }
        match cmd.find_subcommand(arg) {
            Some(sub) => {
                path.push(sub.get_name().to_string());
                let sub = sub.clone();
                cmd = sub;
            }
            None => break,
        }
    }
    path.join(" ")
}

#[cfg(test)]
mod tests {
    use super::help_command;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn the_help_named_is_the_subcommand_given() {
        assert_eq!(help_command(&args("deform ech")), "deform");
        assert_eq!(help_command(&args("deform echo --coun 3")), "deform echo");
        assert_eq!(
            help_command(&args("deform scene check a.toml --x")),
            "deform scene check"
        );
        assert_eq!(
            help_command(&args("deform --bogus scene run")),
            "deform scene run"
        );
        assert_eq!(help_command(&args("deform")), "deform");
    }
}
