//! `haptic-server run`.
use crate::cli::{DeviceArg, RunArgs};
use crate::config::{DeviceChoice, ServerConfig};
use crate::rt::RtRequest;
use crate::supervisor::{self, RunError, RunSummary};

/// Turns the arguments into a configuration.
///
/// # Errors
///
/// [`RunError::Scene`] for a scene file that does not load or is not supported.
pub fn config_from(args: &RunArgs) -> Result<ServerConfig, RunError> {
    let mut c = match &args.scene {
        Some(path) => ServerConfig::from_scene(path)?,
        None => ServerConfig::default_scene(),
    };
    c.prefix.clone_from(&args.prefix);
    if let Some(n) = &args.scene_name {
        c.scene_name.clone_from(n);
    }
    if let Some(r) = args.rate_hz {
        c.servo.rate_hz = r;
    }
    c.duration_s = args.duration_s;
    c.inline_builds = args.inline_builds;
    if let Some(w) = args.await_worker_s {
        if !(w.is_finite() && w >= 0.0) {
            return Err(RunError::BadConfig(
                "--await-worker-s must be a finite number of seconds >= 0".into(),
            ));
        }
        c.await_worker_s = Some(w);
    }
    if args.rt {
        c.rt = RtRequest::full();
    }
    // the scene's faults at the rate served (a --rate-hz moves their ticks), then the flags'
    c.inject = crate::device::faulty::scene_windows(&c.scene.faults, c.servo.rate_hz);
    c.inject.extend(args.inject_fault.iter().copied());
    let device = match (args.device, &args.recording) {
        (None, Some(_)) => Some(DeviceArg::Replay),
        (d, _) => d,
    };
    if args.recording.is_some() && device != Some(DeviceArg::Replay) {
        return Err(RunError::BadConfig(
            "--recording is for the replay driver; drop --device or use --device replay".into(),
        ));
    }
    match device {
        Some(DeviceArg::Replay) => {
            c.device = DeviceChoice::Replay(args.recording.clone());
            c.servo.world_t_device = crate::math::Iso3::identity();
        }
        Some(DeviceArg::Openhaptics) => c.device = DeviceChoice::OpenHaptics(None),
        Some(DeviceArg::Simulated)
            if matches!(
                c.device,
                DeviceChoice::OpenHaptics(_) | DeviceChoice::Replay(_)
            ) =>
        {
            c.device = DeviceChoice::Simulated(crate::device::SimulatedParameters::default());
        }
        _ => {}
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
