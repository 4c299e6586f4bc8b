//! `deform`: the operator's tool. Parse, dispatch, report errors in one line.
use std::process::ExitCode;

mod cli;
mod command;
mod render;

fn main() -> ExitCode {
    let cli = match cli::parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    match command::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("deform: {e:#}");
            ExitCode::from(command::exit_code(&e))
        }
    }
}
