//! `deform`: the operator's tool. Parse, dispatch, report errors in one line.
// The clap doc comments are the `--help` text, where units read `[m]`, `[N]`; rustdoc would
// take them for intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]
use std::process::ExitCode;

mod cli;
mod command;
mod render;

fn main() -> ExitCode {
    let cli = match cli::parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    // RUST_LOG wins over -v / -q (docs/cli.md)
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| cli.log_filter().into()),
        )
        .init();
    command::set_verbosity(cli.verbosity());
    match command::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("deform: {e:#}");
            ExitCode::from(command::exit_code(&e))
        }
    }
}
