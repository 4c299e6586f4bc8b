//! SIGKILL of the server while the worker runs, and a new server started at once (issue 12,
//! "process faults"): the new server comes up (it does not exit "already served" on the
//! killed one's services), the worker notices the change and serves the new server's
//! frames. Asserted: the new server keeps running, the worker's meshes come from frames the
//! new server published, the worker counts the restart or the stale/stopped event. Measured
//! and printed (never asserted): kill -> new server's first mesh through the worker.
use std::time::{Duration, Instant};

use shm_protocol::ServiceNames;
use system_tests::{rest_positions, spawn_server, spawn_worker};
use test_support::{collect_mesh, monotonic_ns as now_ns, node, unique_prefix};

#[test]
fn a_server_restarted_at_once_after_sigkill_comes_up_and_the_worker_follows_it() {
    let prefix = unique_prefix("mw-kill-restart");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let server = spawn_server(&prefix, &[]);
    let node = node();
    let rest = rest_positions(&node, &names);
    let worker = spawn_worker(&prefix, &["--fps", "30", "--stale-ms", "400"]);
    let _ = collect_mesh(&node, &names, &rest, 5, Duration::from_secs(60), 0);
    server.signal("-KILL");
    assert_eq!(server.wait_killed(), None, "SIGKILL leaves no exit code");
    let killed = Instant::now();
    let killed_ns = now_ns();
    // at once: well inside the worker's --stale-ms, the dead server's node not yet cleaned
    let mut second = spawn_server(&prefix, &[]);
    let frames = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        collect_mesh(&node, &names, &rest, 10, Duration::from_secs(60), killed_ns)
    }))
    .unwrap_or_else(|_| {
        panic!(
            "no meshes from the new server\n--- server:\n{}\n--- worker:\n{}",
            second.log(),
            worker.log()
        )
    });
    let first_mesh = killed.elapsed();
    second.assert_running();
    // (a frame the dead server sent before the kill may still be in the worker's queue)
    assert!(
        frames[5..].iter().all(|f| f.device_ns > killed_ns),
        "the meshes come from frames the new server read after the kill"
    );
    worker.signal("-TERM");
    let (code, v) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0, "SIGTERM ends the worker cleanly: {v}");
    let noticed = v["stale_events"].as_u64().unwrap_or(0) + v["restarts"].as_u64().unwrap_or(0);
    assert!(noticed >= 1, "the worker noticed the server change: {v}");
    second.signal("-TERM");
    let (code, _) = second.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
    eprintln!(
        "RESTART|SIGKILL then an immediate restart: the new server's first mesh through the worker {:.0} ms after the kill (stale_events {}, restarts {})",
        first_mesh.as_secs_f64() * 1e3,
        v["stale_events"],
        v["restarts"]
    );
}

/// SIGKILL of both, then the worker restarted before the server (the other order is the test
/// above with the worker kept): the new pair comes up on the dead pair's names and the meshes
/// come from frames the new server read. Measured and printed: kill -> first mesh.
#[test]
fn server_and_worker_killed_together_come_back_in_either_order() {
    let prefix = unique_prefix("mw-kill-both");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let server = spawn_server(&prefix, &[]);
    let node = node();
    let rest = rest_positions(&node, &names);
    let worker = spawn_worker(&prefix, &["--fps", "30", "--stale-ms", "400"]);
    let _ = collect_mesh(&node, &names, &rest, 5, Duration::from_secs(60), 0);
    worker.signal("-KILL");
    server.signal("-KILL");
    assert_eq!(worker.wait_killed(), None);
    assert_eq!(server.wait_killed(), None);
    let killed = Instant::now();
    let killed_ns = now_ns();
    // worker first: it waits for a server on the names
    let worker = spawn_worker(&prefix, &["--fps", "30", "--stale-ms", "400"]);
    let mut second = spawn_server(&prefix, &[]);
    let frames = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        collect_mesh(&node, &names, &rest, 10, Duration::from_secs(60), killed_ns)
    }))
    .unwrap_or_else(|_| {
        panic!(
            "no meshes from the new pair\n--- server:\n{}\n--- worker:\n{}",
            second.log(),
            worker.log()
        )
    });
    let first_mesh = killed.elapsed();
    second.assert_running();
    assert!(
        frames.iter().all(|f| f.device_ns > killed_ns),
        "the meshes come from frames the new server read after the kill"
    );
    worker.signal("-TERM");
    let (code, v) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0, "{v}");
    second.signal("-TERM");
    let (code, _) = second.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
    eprintln!(
        "RESTART|SIGKILL of both, worker restarted first: the new pair's first mesh {:.0} ms after the kill",
        first_mesh.as_secs_f64() * 1e3
    );
}
