//! Issue 13 (builds part): a region's build never runs on the servo thread.
//!
//! The bug: the `skeleton` tier built a region's load paths (its global compliance, 64 anchor
//! responses, the cross compliances) inside the tick that needed it, on the servo thread:
//! hundreds of microseconds with 64 anchors on the ring, several periods at 4-10 kHz. Now the
//! server hands every build to its builder thread (`haptic_server::rt::builds`) and the tick
//! carries on with the previous build or the interim compliance until the new one arrives.
//!
//! Counted, not timed: the whole server (`supervisor::run_with_device`, real shared memory and
//! clock) serves `scenes/study/scale-slide.toml` (64 anchors, a sphere sliding along the ring
//! with a 0.1 mm rebuild tolerance: a build asked for about every millisecond) and reports how
//! many region builds ran on each thread; with `inline_builds` the same run builds on the servo
//! thread (the control: the counter does count).
use std::path::Path;
use std::time::Duration;

use haptic_server::config::{DeviceChoice, ServerConfig};
use haptic_server::device::SimulatedDevice;
use haptic_server::supervisor::{self, RunSummary};

/// Serves the sliding scene for `duration_s` in its own namespace, on a thread, with a deadline.
fn serve(name: &str, inline_builds: bool, duration_s: f64) -> RunSummary {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/study/scale-slide.toml");
    let mut config = ServerConfig::from_scene(&file).unwrap();
    config.prefix = format!("test-{name}-{}", std::process::id());
    config.duration_s = Some(duration_s);
    config.inline_builds = inline_builds;
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the scene uses the simulated device");
    };
    let device = SimulatedDevice::new(p.clone()).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let _ = std::thread::spawn(move || {
        let _ = tx.send(supervisor::run_with_device(&config, device));
    });
    rx.recv_timeout(Duration::from_secs(60))
        .expect("the server hung instead of ending")
        .expect("the server ran")
}

#[test]
fn the_servo_thread_runs_no_region_build_the_builder_thread_runs_them() {
    let threaded = serve("builds-threaded", false, 1.5);
    assert_eq!(
        threaded.servo_builds, 0,
        "region builds on the servo thread: {threaded:?}"
    );
    assert!(
        threaded.builder_builds > 0,
        "the sliding contact asked for builds: {threaded:?}"
    );
    // the sliding probe was felt, within the device's limits, with finite forces only
    assert!(threaded.max_force_n > 0.01, "{threaded:?}");
    assert!(threaded.max_force_n.is_finite() && threaded.max_force_n <= 8.5 + 1e-9);

    // the control: built in the tick, the same run counts its builds on the servo thread
    let inline = serve("builds-inline", true, 1.0);
    assert!(inline.servo_builds > 0, "{inline:?}");
    assert_eq!(inline.builder_builds, 0, "{inline:?}");
}
