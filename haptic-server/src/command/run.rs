//! `haptic-server run`.
use crate::cli::{DeviceArg, RunArgs};
use crate::config::{DeviceChoice, ServerConfig};
use crate::rt::RtRequest;
use crate::supervisor::{self, RunError, RunSummary};

/// Turns the arguments into a configuration.
///
/// # Errors
///
/// [`RunError::SceneFileUnsupported`] for `--scene`.
pub fn config_from(args: &RunArgs) -> Result<ServerConfig, RunError> {
    if let Some(path) = &args.scene {
        return Err(RunError::SceneFileUnsupported(path.display().to_string()));
    }
    let mut c = ServerConfig::default_ring();
    c.prefix.clone_from(&args.prefix);
    c.scene_name.clone_from(&args.scene_name);
    c.servo.rate_hz = args.rate_hz;
    c.duration_s = args.duration_s;
    if args.rt {
        c.rt = RtRequest::full();
    }
    if args.device == DeviceArg::Openhaptics {
        c.device = DeviceChoice::OpenHaptics(None);
    }
    Ok(c)
}

/// Runs the server and prints the summary (one line, or JSON on the last line).
///
/// # Errors
///
/// [`RunError`].
pub fn execute(args: &RunArgs) -> Result<RunSummary, RunError> {
    let config = config_from(args)?;
    let summary = supervisor::run(&config)?;
    if args.json {
        let line =
            serde_json::to_string(&summary).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
        println!("{line}");
    } else {
        println!("{}", summary.line());
    }
    Ok(summary)
}
