//! `haptic-server launch` restarts a server child killed by a signal (issue 12, item 5): the
//! server child is SIGKILLed while the worker runs; launch starts a new server after its
//! back-off, the worker (never restarted) follows it and keeps publishing meshes from frames
//! the new server read after the kill; SIGTERM then ends the run cleanly with
//! `server_restarts` 1 in the summary. A second kill beyond `HAPTIC_SERVER_SERVER_RESTARTS`
//! makes launch give up with one line and exit 1. Every wait is on a condition with a
//! deadline; the times are printed, never asserted.
use std::process::Command;
use std::time::{Duration, Instant};

use shm_protocol::ServiceNames;
use system_tests::{RATE_HZ, rest_positions, server_bin, worker_bin};
use test_support::{Proc, collect_mesh, monotonic_ns as now_ns, node, unique_prefix, until};

/// The children of `parent` whose command name is `comm`, from `/proc/*/stat`.
fn children(parent: u32, comm: &str) -> Vec<u32> {
    let mut v = Vec::new();
    let Ok(rd) = std::fs::read_dir("/proc") else {
        return v;
    };
    for e in rd.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // "pid (comm) state ppid ..." - comm may hold spaces and parentheses
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let name = &stat[open + 1..close];
        let mut rest = stat[close + 1..].split_whitespace();
        let (state, ppid) = (rest.next(), rest.next().and_then(|p| p.parse::<u32>().ok()));
        // a zombie (state Z) is a dead child launch has not reaped yet
        if name == comm && ppid == Some(parent) && state != Some("Z") {
            v.push(pid);
        }
    }
    v
}

fn only_child(parent: u32, comm: &str) -> Option<u32> {
    match children(parent, comm).as_slice() {
        [one] => Some(*one),
        _ => None,
    }
}

fn kill9(pid: u32) {
    let s = Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status()
        .expect("kill");
    assert!(s.success(), "kill -KILL {pid}");
}

fn launch(prefix: &str, server_restarts: &str) -> Proc {
    // both binaries side by side (launch finds the worker next to itself)
    let _worker = worker_bin();
    let mut cmd = Command::new(server_bin());
    let _ = cmd
        .args(["launch", "--json", "--prefix", prefix, "--rate-hz", RATE_HZ])
        .args(["--duration-s", "600", "--fps", "30", "--stale-ms", "400"])
        .env("RUST_LOG", "warn")
        .env("HAPTIC_SERVER_SERVER_RESTARTS", server_restarts);
    Proc::spawn("haptic-server launch", cmd)
}

#[test]
fn a_sigkilled_server_child_is_restarted_and_the_worker_keeps_getting_frames() {
    let prefix = unique_prefix("launch-server-kill");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut g = launch(&prefix, "1");
    let node = node();
    let rest = rest_positions(&node, &names);
    let _ = collect_mesh(&node, &names, &rest, 5, Duration::from_secs(120), 0);
    let deadline = Instant::now() + Duration::from_secs(30);
    let first = until(deadline, "launch's server child", || {
        only_child(g.id(), "haptic-server")
    });
    let worker = until(deadline, "launch's worker child", || {
        only_child(g.id(), "mesh-worker")
    });

    kill9(first);
    let killed = Instant::now();
    let killed_ns = now_ns();
    let second = until(
        Instant::now() + Duration::from_secs(60),
        "a new server child",
        || {
            g.assert_running();
            only_child(g.id(), "haptic-server").filter(|p| *p != first)
        },
    );
    let restarted = killed.elapsed();
    until(
        Instant::now() + Duration::from_secs(30),
        "launch's restart lines",
        || {
            (g.has("haptic-server exited unasked (signal 9)") && g.has("haptic-server restarted"))
                .then_some(())
        },
    );
    let frames = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        collect_mesh(
            &node,
            &names,
            &rest,
            10,
            Duration::from_secs(120),
            killed_ns,
        )
    }))
    .unwrap_or_else(|_| panic!("no meshes after the restart\n--- launch:\n{}", g.log()));
    let first_mesh = killed.elapsed();
    // (a frame the dead server sent before the kill may still be in the worker's queue)
    assert!(
        frames[5..].iter().all(|f| f.device_ns > killed_ns),
        "the meshes come from frames the new server read after the kill"
    );
    assert_eq!(
        children(g.id(), "mesh-worker"),
        [worker],
        "the worker is the same process: it was never restarted"
    );
    assert_eq!(children(g.id(), "haptic-server"), [second]);

    g.signal("-TERM");
    let exit = g.wait(Duration::from_secs(60));
    assert_eq!(exit.code, 0, "launch after SIGTERM:\n{}", exit.stderr);
    let v = exit.json();
    assert_eq!(v["server_restarts"], 1, "{v}");
    assert_eq!(v["worker"]["restarts"], 0, "{v}");
    assert_eq!(v["server"]["ramped_to_zero"], true, "{v}");
    assert!(v["server"]["ticks"].as_u64().unwrap_or(0) > 0, "{v}");
    eprintln!(
        "RESTART|launch: server SIGKILLed -> new server child {:.0} ms, -> its first mesh through the same worker {:.0} ms",
        restarted.as_secs_f64() * 1e3,
        first_mesh.as_secs_f64() * 1e3
    );
}

#[test]
fn a_server_killed_more_often_than_allowed_makes_launch_give_up() {
    let prefix = unique_prefix("launch-server-give-up");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    // no restart allowed: the first kill is one too many
    let g = launch(&prefix, "0");
    let node = node();
    let rest = rest_positions(&node, &names);
    let _ = collect_mesh(&node, &names, &rest, 3, Duration::from_secs(120), 0);
    let server = until(
        Instant::now() + Duration::from_secs(30),
        "launch's server child",
        || only_child(g.id(), "haptic-server"),
    );
    kill9(server);
    let exit = g.wait(Duration::from_secs(60));
    assert_eq!(exit.code, 1, "launch gives up:\n{}", exit.stderr);
    assert!(
        exit.stderr
            .contains("haptic-server exited 1 times in a row; giving up")
            && exit
                .stderr
                .contains("haptic-server exited early with signal 9"),
        "{}",
        exit.stderr
    );
    assert!(
        !exit.stderr.contains("haptic-server restarted"),
        "{}",
        exit.stderr
    );
}
