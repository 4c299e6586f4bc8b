//! The mesh worker against the real haptic server, both as separate processes with the
//! simulated PHANTOM, observed from this process over real iceoryx2 shared memory.
//!
//! Binaries: `system_tests::workspace_binary` finds `haptic-server` and `mesh-worker` next to
//! this test executable's `target/<profile>/` directory and builds them once with the same
//! cargo if they are missing. Every test uses its own prefix, waits on conditions with
//! deadlines, and kills every child it started when it fails (a guard with `Drop`). The
//! server runs at 500 Hz so a debug build keeps up on a loaded 2-core machine. Assertions
//! are on counts, order and the device clock; wall-clock rates are printed.
use std::time::{Duration, Instant};

use shm_protocol::service;
use shm_protocol::{ServiceNames, TelemetryFrame};
use system_tests::{RATE_HZ, rest_positions, spawn_server, spawn_worker};
use test_support::{
    MeshPacing, MeshSample, assert_mesh_follows, collect_mesh, monotonic_ns as now_ns, node,
    unique_prefix, until,
};

/// Every sample has the rest shape's vertex count.
fn assert_rest_shape(frames: &[MeshSample], rest: &[[f64; 3]]) {
    for f in frames {
        assert_eq!(f.vertices, rest.len(), "mesh {}", f.sequence);
    }
}

#[test]
fn worker_follows_the_server_frame_by_frame_and_deforms_under_the_press() {
    let prefix = unique_prefix("mw-rate");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut server = spawn_server(&prefix, &["--duration-s", "20"]);
    let node = node();
    let rest = rest_positions(&node, &names);
    // the worker lives long enough for 120 frames even when a loaded machine slows its load
    // and its debug frames (a clean-clone CI run once got 115 in an 8 s life)
    let mut worker = spawn_worker(&prefix, &["--fps", "30", "--duration-s", "14"]);
    // 4 s of frames: the server's scripted press-hold-release passes under the probe
    let frames = collect_mesh(&node, &names, &rest, 120, Duration::from_secs(60), 0);
    server.assert_running();
    worker.assert_running();
    let (code, v) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0, "{v}");
    assert_rest_shape(&frames, &rest);
    // order, the device clock and the worker's ticker. Server slack: the servo catches up a
    // stall of at most MAX_CATCH_UP = 50 periods, so a tick is never more than ~51 periods
    // early against the one before it; 60 is generous.
    let nominal: f64 = RATE_HZ.parse().unwrap();
    let MeshPacing {
        anchor_rate_hz: server_rate,
        mesh_rate_hz: rate,
    } = assert_mesh_follows(
        &frames,
        nominal,
        Duration::from_secs_f64(60.0 / nominal),
        30.0,
        90,
    );
    let deepest = frames
        .iter()
        .map(|f| f.max_displacement_m)
        .fold(0.0, f64::max);
    assert!(
        deepest > 1e-4,
        "largest vertex displacement {deepest:e} m: no deformation seen"
    );
    let fps = v["fps"].as_f64().unwrap();
    assert!(
        fps > 0.0 && fps <= 1.5 * 30.0,
        "worker reports {fps:.2} fps"
    );
    // it published at least every mesh this test received
    assert!(v["frames"].as_u64().unwrap() >= frames.len() as u64, "{v}");
    assert!(v["latency_samples"].as_u64().unwrap() > 100, "{v}");
    let p50 = v["latency_p50_us"].as_u64().unwrap();
    assert!(p50 > 0 && p50 <= v["latency_max_us"].as_u64().unwrap());
    assert_eq!(v["scenes_loaded"], 1);
    assert_eq!(v["vertices"].as_u64().unwrap() as usize, rest.len());
    eprintln!(
        "worker: {} frames, {} skipped, {fps:.2} fps (subscriber: {rate:.2} Hz over the last 90, \
         configured 30); anchors behind them at {server_rate:.1} Hz on the device clock \
         (server configured {RATE_HZ}); latency p50 {p50} us p99 {} us",
        v["frames"], v["skipped"], v["latency_p99_us"]
    );
}

#[test]
fn killing_the_worker_leaves_the_server_undisturbed_and_a_new_worker_resumes() {
    let prefix = unique_prefix("mw-kill");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let server = spawn_server(&prefix, &["--duration-s", "14"]);
    let node = node();
    let rest = rest_positions(&node, &names);
    let telemetry = until(
        Instant::now() + Duration::from_secs(60),
        "the telemetry service",
        || service::open::<_, TelemetryFrame>(&node, &names).ok(),
    );
    let t_sub = telemetry.subscriber_builder().create().unwrap();
    // the newest telemetry frame: (ticks, overruns, lateness p99 [ns], time of the newest tick [ns])
    let newest = |within: Duration| {
        let deadline = Instant::now() + within;
        until(deadline, "a telemetry frame", || {
            let mut last = None;
            while let Some(s) = t_sub.receive().unwrap() {
                let f = s.payload();
                last = Some((
                    f.ticks,
                    f.overruns,
                    f.lateness_ns[1],
                    f.header.device_time_ns,
                ));
            }
            last
        })
    };
    let rate = |a: (u64, u64, u64, u64), b: (u64, u64, u64, u64)| {
        (b.0 - a.0) as f64 / ((b.3 - a.3) as f64 * 1e-9)
    };
    let first = spawn_worker(&prefix, &["--fps", "30"]);
    let _ = collect_mesh(&node, &names, &rest, 10, Duration::from_secs(60), 0);
    // baseline: the server's tick rate over ~1 s with the worker running
    let base = newest(Duration::from_secs(5));
    let before = until(
        Instant::now() + Duration::from_secs(10),
        "a second of telemetry",
        || {
            let t = newest(Duration::from_secs(5));
            (t.3 >= base.3 + 1_000_000_000).then_some(t)
        },
    );
    first.signal("-KILL");
    let killed_ns = now_ns();
    assert_eq!(first.wait_killed(), None, "SIGKILL leaves no exit code");
    // one second with the worker dead
    let dead = until(
        Instant::now() + Duration::from_secs(10),
        "a second of telemetry after the kill",
        || {
            let t = newest(Duration::from_secs(5));
            (t.3 >= before.3 + 1_000_000_000).then_some(t)
        },
    );
    // The servo loop kept ticking through the kill (it never waits on a reader): its device
    // clock passed a second after the kill (above), and on that clock it ticked at no less
    // than half the rate it had before. A server that waited on its dead reader would stall
    // (no second passes) or lose most of its ticks; a slow machine slows both windows alike,
    // and the loop catches up stalls of up to 50 periods.
    let (r0, r1) = (rate(base, before), rate(before, dead));
    assert!(
        r1 >= 0.5 * r0,
        "server ticked at {r0:.0} Hz before and {r1:.0} Hz after the worker's SIGKILL"
    );
    // a restarted worker resumes on the same topics
    let _second = spawn_worker(&prefix, &["--fps", "30"]);
    let resumed = collect_mesh(&node, &names, &rest, 10, Duration::from_secs(60), killed_ns);
    assert!(resumed[0].publish_ns > killed_ns);
    let after = newest(Duration::from_secs(5));
    let r2 = rate(dead, after);
    // Reported, not asserted: the new worker's start-up (scene rebuild and weights, a debug
    // build here) competes with the server for the two cores.
    eprintln!(
        "server: {r0:.0} Hz with the worker, {r1:.0} Hz after its SIGKILL, {r2:.0} Hz while a new worker starts (nominal {RATE_HZ}); \
         overruns {} -> {} -> {} -> {}; lateness p99 {} -> {} -> {} -> {} ns",
        base.1, before.1, dead.1, after.1, base.2, before.2, dead.2, after.2
    );
    let (code, v) = server.finish_json(Duration::from_secs(60));
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["ramped_to_zero"], serde_json::Value::Bool(true));
}

#[test]
fn killing_the_server_makes_the_worker_report_it_stale_and_resume_with_a_new_one() {
    let prefix = unique_prefix("mw-stale");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let server = spawn_server(&prefix, &[]);
    let node = node();
    let rest = rest_positions(&node, &names);
    let worker = spawn_worker(&prefix, &["--fps", "30", "--stale-ms", "400"]);
    let before = collect_mesh(&node, &names, &rest, 5, Duration::from_secs(60), 0);
    server.signal("-KILL");
    assert_eq!(server.wait_killed(), None, "SIGKILL leaves no exit code");
    let killed = Instant::now();
    // "server stale" after --stale-ms; or "server stopped" (no publisher left) when another
    // iceoryx2 process - e.g. a worker of a parallel test starting up - cleaned up the dead
    // server's node first (dead-node cleanup is machine-wide).
    let (how, seen_ns) = until(
        Instant::now() + Duration::from_secs(10),
        "the worker's stale report",
        || {
            if worker.has("server stale") {
                Some(("stale", now_ns()))
            } else if worker.has("server stopped") {
                Some(("stopped", now_ns()))
            } else {
                None
            }
        },
    );
    if how == "stale" {
        // The worker received the frame behind its last mesh here after that frame's device
        // time, so its last frame came no earlier: stale is due --stale-ms after that at the
        // soonest, whenever this test got to run (the server may have stalled before the kill).
        let last_frame_ns = before.last().unwrap().device_ns;
        assert!(
            seen_ns >= last_frame_ns + 400_000_000,
            "reported stale {:.0} ms after a frame it received, before its --stale-ms",
            (seen_ns - last_frame_ns) as f64 * 1e-6
        );
    }
    eprintln!(
        "killed server reported as {how} after {:.0} ms",
        killed.elapsed().as_secs_f64() * 1e3
    );
    // A new server starts on the same names (the worker let go of the dead one's topics).
    let mut second = spawn_server(&prefix, &[]);
    let started = now_ns();
    let frames = collect_mesh(&node, &names, &rest, 10, Duration::from_secs(60), started);
    second.assert_running();
    assert!(frames.iter().all(|f| f.publish_ns > started));
    worker.signal("-TERM");
    let (code, v) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0, "SIGTERM ends the worker cleanly: {v}");
    assert!(v["stale_events"].as_u64().unwrap() >= 1, "{v}");
    assert!(v["frames"].as_u64().unwrap() >= 15, "{v}");
    second.signal("-TERM");
    let (code, _) = second.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
}

#[test]
fn a_cleanly_restarted_server_is_picked_up_at_once() {
    let prefix = unique_prefix("mw-restart");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut first = spawn_server(&prefix, &[]);
    let node = node();
    let rest = rest_positions(&node, &names);
    // a long stale time: only the clean-stop path can explain a quick pick-up
    let worker = spawn_worker(&prefix, &["--fps", "30", "--stale-ms", "60000"]);
    let _ = collect_mesh(&node, &names, &rest, 5, Duration::from_secs(60), 0);
    first.assert_running();
    first.signal("-TERM");
    let (code, _) = first.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
    until(
        Instant::now() + Duration::from_secs(10),
        "the worker's stopped report",
        || worker.has("server stopped").then_some(()),
    );
    let mut second = spawn_server(&prefix, &[]);
    let started = now_ns();
    let frames = collect_mesh(&node, &names, &rest, 10, Duration::from_secs(60), started);
    second.assert_running();
    assert!(frames.iter().all(|f| f.publish_ns > started));
    worker.signal("-TERM");
    let (code, v) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["stale_events"], 1, "{v}");
    second.signal("-TERM");
    assert_eq!(second.finish_json(Duration::from_secs(30)).0, 0);
}
