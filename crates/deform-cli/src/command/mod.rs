//! One file per subcommand.
use crate::cli::{Cli, Command};

mod accuracy;
mod beam;
mod convert;
mod echo;
mod export_forces;
mod fem;
mod info;
mod record;
mod recording;
mod replay;
mod scene;
mod shm;
mod stats;
mod topics;

/// An error caused by the user's input (bad argument, value outside the model's domain, bad
/// file): exit code 2. Every other error exits with 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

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
