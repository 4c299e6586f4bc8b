//! `haptic-server`: parse, build, run (docs/runtime.md §4: main stays thin).
use clap::Parser;
use haptic_server::cli::{Cli, Command};
use haptic_server::command;

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    // RUST_LOG wins over -v / -q (docs/cli.md)
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(cli.log_filter())),
        )
        .with_writer(std::io::stderr)
        .init();
    if let Command::Run(args) = &cli.command
        && args.check
    {
        if let Err(e) = command::check::execute(args) {
            eprintln!("error: {e}");
            std::process::exit(if e.is_bad_input() { 2 } else { 1 });
        }
        return Ok(());
    }
    let result = match cli.command {
        Command::Run(args) => command::run::execute(&args),
        Command::Baseline(args) => command::baseline::execute(&args),
        Command::Launch(args) => match command::launch::execute(&args) {
            Ok(_) => return Ok(()),
            Err(e) => {
                eprintln!("haptic-server launch: error: {e}");
                std::process::exit(e.exit_code());
            }
        },
    };
    match result {
        Ok(_) => Ok(()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(if e.is_bad_input() { 2 } else { 1 });
        }
    }
}
