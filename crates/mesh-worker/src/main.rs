//! `mesh-worker`: parse, run on tokio until the duration ends or SIGINT/SIGTERM, print the summary.
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match mesh_worker::cli::parse() {
        Ok(a) => a,
        Err(code) => return code,
    };
    // RUST_LOG wins over -v / -q (docs/cli.md)
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| args.log_filter().into()),
        )
        .init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let params = match args.parameters() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("mesh-worker: {e}");
            return ExitCode::from(2);
        }
    };
    match mesh_worker::cli::run_to_end(params) {
        Ok(summary) => {
            mesh_worker::cli::print_summary(&summary, args.json);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("mesh-worker: {e:#}");
            ExitCode::from(mesh_worker::cli::exit_code(&e))
        }
    }
}
