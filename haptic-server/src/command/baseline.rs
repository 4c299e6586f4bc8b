//! `haptic-server baseline`: the servo loop with the simulated device and no physics (no
//! model, no publishing), to measure this machine's loop lateness on its own - the
//! reference next to which `run`'s lateness is read (`scripts/lateness.sh`).
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::cli::BaselineArgs;
use crate::device::{SimulatedDevice, SimulatedParameters};
use crate::ipc::DiscardSink;
use crate::rt::setup;
use crate::rt::stats::ServoStats;
use crate::rt::{LoopControl, MonotonicClock, RtRequest, Servo, ServoConfig, run_loop};
use crate::supervisor::{LatencySummary, RunError, RunSummary};
use deform_core::physics::NoPhysics;

/// Runs the baseline loop and prints its summary.
///
/// # Errors
///
/// [`RunError::BadConfig`] for a bad rate or duration.
pub fn execute(args: &BaselineArgs) -> Result<RunSummary, RunError> {
    if !(args.duration_s.is_finite() && args.duration_s > 0.0) {
        return Err(RunError::BadConfig("--duration-s must be > 0".into()));
    }
    let config = ServoConfig {
        rate_hz: args.rate_hz,
        ..ServoConfig::default()
    };
    let device = SimulatedDevice::new(SimulatedParameters::default())
        .map_err(|e| RunError::BadConfig(e.to_string()))?;
    let stats = Arc::new(ServoStats::default());
    let mut servo = Servo::new(
        config,
        device,
        NoPhysics { anchors: 18 },
        DiscardSink,
        Arc::clone(&stats),
    )
    .map_err(|e| RunError::BadConfig(e.to_string()))?;
    let request = if args.rt {
        RtRequest::full()
    } else {
        RtRequest::NONE
    };
    let control = LoopControl::new(0);
    let started = Instant::now();
    let (granted, end) = std::thread::scope(|s| {
        let h = s.spawn(|| {
            let g = setup::apply(&request);
            servo
                .start()
                .map_err(|e| RunError::ServoStart(e.to_string()))?;
            let mut clock = MonotonicClock;
            let end = run_loop(&mut servo, &mut clock, &control);
            if g.locked {
                crate::rt::sys::unlock_memory();
            }
            Ok::<_, RunError>((g, end))
        });
        while started.elapsed() < Duration::from_secs_f64(args.duration_s) && !h.is_finished() {
            std::thread::sleep(Duration::from_millis(20));
        }
        control.request_stop();
        h.join().map_err(|_| RunError::ServoPanicked)?
    })?;
    let refusals = granted.refusals(&request);
    for r in &refusals {
        tracing::warn!("{r}");
    }
    let summary = RunSummary {
        ticks: stats.ticks.load(std::sync::atomic::Ordering::Relaxed),
        rate_hz: stats.achieved_rate_hz(),
        configured_rate_hz: args.rate_hz,
        lateness_us: LatencySummary::from_ns(stats.lateness.snapshot().summary()),
        period_us: LatencySummary::from_ns(stats.period.snapshot().summary()),
        overruns: stats.overruns.load(std::sync::atomic::Ordering::Relaxed),
        max_force_n: stats.max_force(),
        faults: stats.fault_ticks.load(std::sync::atomic::Ordering::Relaxed),
        fault_bits: stats.fault_bits.load(std::sync::atomic::Ordering::Relaxed),
        ramped_to_zero: end.ramped_to_zero,
        max_force_step_n: stats.max_force_step(),
        stalls: stats.stalls.load(std::sync::atomic::Ordering::Relaxed),
        watchdog_stalls: 0,
        rt_refusals: refusals,
        duration_s: stats.achieved_duration_s(),
        servo_builds: 0,
        builder_builds: 0,
    };
    if args.json {
        println!("{}", serde_json::to_string(&summary).unwrap_or_default());
    } else {
        println!("{}", summary.line());
    }
    Ok(summary)
}
