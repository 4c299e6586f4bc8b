//! One file per subcommand.
use crate::cli::{Cli, Command};

mod accuracy;
mod beam;
mod completions;
mod convert;
mod echo;
mod export_forces;
mod fem;
mod info;
mod record;
mod recording;
mod replay;
mod scene;
mod schema;
mod shm;
mod stats;
mod topics;

/// An error caused by the user's input (bad argument, value outside the model's domain, bad
/// file, bad namespace): exit code 2. Every other error exits with 1 (docs/cli.md).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// A runtime condition the operator can act on that is not bad input: nothing published
/// within the timeout, every subscriber slot taken, a namespace already served, too few
/// subscribers, a peer of another protocol: exit code 1, like every error that is not an
/// [`InputError`] (docs/cli.md). The message says what to do.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct RuntimeError(pub String);

/// No such topic (the server is not running under that namespace): a [`RuntimeError`]'s exit
/// code 1, typed so that `record` can skip the topics that do not exist.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NoSuchTopic(pub String);

/// `-v` count minus `-q` count (set once by `main`).
static VERBOSITY: std::sync::atomic::AtomicI8 = std::sync::atomic::AtomicI8::new(0);

/// Sets the verbosity the commands follow: > 0 more, < 0 less on stderr.
pub fn set_verbosity(v: i8) {
    VERBOSITY.store(v, std::sync::atomic::Ordering::Relaxed);
}

/// Whether progress lines go to stderr: when it is a terminal (an operator watches), or
/// with `-v`; never with `-q`.
pub fn progress_enabled() -> bool {
    use std::io::IsTerminal;
    match VERBOSITY.load(std::sync::atomic::Ordering::Relaxed) {
        v if v > 0 => true,
        0 => std::io::stderr().is_terminal(),
        _ => false,
    }
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Beam(args) => beam::run(&args),
        Command::Scene(cmd) => scene::run(&cmd),
        Command::Topics(args) => topics::run(&args),
        Command::Echo(args) => echo::run(&args),
        Command::Stats(args) => stats::run(&args),
        Command::Record(args) => record::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::ExportForces(args) => export_forces::run(&args),
        Command::Info(args) => info::run(&args),
        Command::Convert(args) => convert::run(&args),
        Command::Accuracy(args) => accuracy::run(&args),
        Command::Fem(args) => fem::run(&args),
        Command::Completions(args) => completions::completions(&args),
        Command::Manpage(args) => completions::manpage(&args),
        Command::Schema(args) => schema::run(&args),
    }
}

/// The process exit code for an error: 2 for input errors, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.chain().any(|c| c.downcast_ref::<InputError>().is_some()) {
        2
    } else {
        1
    }
}
