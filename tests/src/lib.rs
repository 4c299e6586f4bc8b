//! The system tests' own support: the workspace's binaries as [`Proc`]s with the arguments
//! every system test uses, and the scene's rest shape read from the server's snapshot. The
//! generic helpers (unique names, waiting with deadlines, child processes, mesh collection,
//! pacing checks) are `test-support`'s; binaries are found, and built once if missing, by
//! [`test_support::workspace_binary`].
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::{SceneSnapshot, ServiceNames, service};
use test_support::{Proc, until, workspace_binary};

/// The rate of the servers the worker and inspector tests start \[Hz\]: a debug build keeps
/// up on a loaded 2-core machine.
pub const RATE_HZ: &str = "500";

/// The `haptic-server` binary.
pub fn server_bin() -> PathBuf {
    workspace_binary("haptic-server", "haptic-server")
}

/// The `mesh-worker` binary.
pub fn worker_bin() -> PathBuf {
    workspace_binary("mesh-worker", "mesh-worker")
}

/// The `deform` binary.
pub fn deform_bin() -> PathBuf {
    workspace_binary("deform-cli", "deform")
}

/// `haptic-server run --prefix P --rate-hz RATE_HZ --json EXTRA...`, logging at info.
pub fn spawn_server(prefix: &str, extra: &[&str]) -> Proc {
    let mut c = Command::new(server_bin());
    let _ = c
        .args(["run", "--prefix", prefix, "--rate-hz", RATE_HZ, "--json"])
        .args(extra)
        .env("RUST_LOG", "info");
    Proc::spawn("haptic-server", c)
}

/// `mesh-worker --prefix P --scene ring --json EXTRA...`, logging at info (the tests read its
/// "server stale" / "server stopped" lines).
pub fn spawn_worker(prefix: &str, extra: &[&str]) -> Proc {
    let mut c = Command::new(worker_bin());
    let _ = c
        .args(["--prefix", prefix, "--scene", "ring", "--json"])
        .args(extra)
        .env("RUST_LOG", "info");
    Proc::spawn("mesh-worker", c)
}

/// `deform ARGS...` as a running child.
pub fn spawn_deform(args: &[&str]) -> Proc {
    let mut c = Command::new(deform_bin());
    let _ = c.args(args).env("RUST_LOG", "info");
    Proc::spawn("deform", c)
}

/// The rest positions from the server's scene snapshot (waits up to 60 s for it).
pub fn rest_positions(node: &Node<ipc::Service>, names: &ServiceNames) -> Vec<[f64; 3]> {
    let deadline = Instant::now() + Duration::from_secs(60);
    let scene = until(deadline, "the scene service", || {
        service::open_scene(node, names).ok()
    });
    let sub = scene
        .subscriber_builder()
        .create()
        .expect("scene subscriber");
    until(deadline, "the scene snapshot", || {
        let s = sub.receive().expect("receive scene")?;
        let h = s.user_header().header;
        Some(
            SceneSnapshot::decode(s.payload(), h.scene_hash)
                .expect("a valid snapshot")
                .positions,
        )
    })
}

/// The `host:port` the worker's view listens on, from its log line.
pub fn view_addr(worker: &mut Proc) -> String {
    until(
        Instant::now() + Duration::from_secs(60),
        "the worker's \"live view at\" line",
        || {
            worker.assert_running();
            let log = worker.log();
            let at = log.find("live view at http://")? + "live view at http://".len();
            let rest = &log[at..];
            Some(rest[..rest.find('/')?].to_owned())
        },
    )
}
