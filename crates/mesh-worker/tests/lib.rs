//! Integration tests of the `mesh-worker` binary against the in-process
//! [`SimulatedServer`](mesh_worker::testing::SimulatedServer) over real iceoryx2 shared
//! memory. Every test uses its own prefix (`test-mw-<pid>-<n>`); every child process is
//! killed by a guard if the test fails; waits poll a condition with a deadline.
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use mesh_worker::scene::ring_snapshot;
use mesh_worker::testing::{SimulatedServer, SimulatedServerParameters};
use shm_protocol::{MeshHeader, ServiceNames, service};

static COUNTER: AtomicU32 = AtomicU32::new(0);

fn unique_names() -> ServiceNames {
    set_log_level_from_env_or(LogLevel::Error);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    ServiceNames::new(&format!("test-mw-{}-{n}", std::process::id()), "ring").unwrap()
}

/// A child process with its stderr collected line by line; killed on drop.
struct Worker {
    child: Child,
    stderr: Arc<Mutex<Vec<String>>>,
}

impl Worker {
    fn spawn(names: &ServiceNames, extra: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mesh-worker"))
            .args([
                "--prefix",
                names.prefix(),
                "--scene",
                names.scene(),
                "--json",
            ])
            .args(extra)
            .env("RUST_LOG", "info")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn mesh-worker");
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let sink = stderr.clone();
        let pipe = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                sink.lock().unwrap().push(line);
            }
        });
        Self { child, stderr }
    }

    fn stderr_has(&self, needle: &str) -> bool {
        self.stderr
            .lock()
            .unwrap()
            .iter()
            .any(|l| l.contains(needle))
    }

    fn stderr_text(&self) -> String {
        self.stderr.lock().unwrap().join("\n")
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    }

    /// Waits for exit; returns (exit code, last stdout line parsed as JSON).
    fn finish(mut self, within: Duration) -> (i32, serde_json::Value) {
        let deadline = Instant::now() + within;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(
                Instant::now() < deadline,
                "worker did not exit; stderr:\n{}",
                self.stderr_text()
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut out = String::new();
        use std::io::Read;
        let _ = self.child.stdout.take().unwrap().read_to_string(&mut out);
        let last = out.lines().last().unwrap_or("").to_owned();
        let json = serde_json::from_str(&last).unwrap_or_else(|e| {
            panic!(
                "last stdout line {last:?} is not JSON ({e}); stderr:\n{}",
                self.stderr_text()
            )
        });
        (status.code().unwrap_or(-1), json)
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn wait_for(what: &str, within: Duration, mut cond: impl FnMut() -> bool) {
    let deadline = Instant::now() + within;
    while !cond() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Mesh samples as (publish time [ns], anchor sequence, vertex count, max |x - rest| [m]).
fn collect_mesh(
    names: &ServiceNames,
    rest: &[[f64; 3]],
    within: Duration,
    count: usize,
) -> Vec<(u64, u64, u32, f64)> {
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let deadline = Instant::now() + within;
    let svc = loop {
        match service::open_mesh(&node, names) {
            Ok(s) => break s,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => panic!("mesh topic never appeared: {e}"),
        }
    };
    let sub = svc.subscriber_builder().create().unwrap();
    let mut got = Vec::new();
    while got.len() < count {
        assert!(Instant::now() < deadline, "only {} mesh samples", got.len());
        while let Some(s) = sub.receive().unwrap() {
            let h: MeshHeader = *s.user_header();
            assert_eq!(h.header.check::<MeshHeader>(None), Ok(()));
            assert_eq!(s.payload().len(), 3 * h.vertex_count as usize);
            let mut max = 0.0f64;
            if h.vertex_count as usize == rest.len() {
                for (x, r) in s.payload().chunks_exact(3).zip(rest) {
                    let d = (0..3)
                        .map(|i| (f64::from(x[i]) - r[i]).powi(2))
                        .sum::<f64>();
                    max = max.max(d.sqrt());
                }
            }
            got.push((
                h.header.publish_time_ns,
                h.anchor_sequence,
                h.vertex_count,
                max,
            ));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    got
}

#[test]
fn worker_publishes_deformed_mesh_at_its_rate() {
    let names = unique_names();
    let snapshot = ring_snapshot(32, 12).unwrap();
    let rest = snapshot.positions.clone();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = Worker::spawn(&names, &["--fps", "50", "--duration-s", "4"]);
    // 1.5 s of frames: the press (period 1 s) passes its deepest point at least once.
    let frames = collect_mesh(&names, &rest, Duration::from_secs(30), 75);
    let (code, json) = worker.finish(Duration::from_secs(30));
    assert_eq!(code, 0);
    assert!(server.ticks() > 1000);
    // rate from the subscriber's view: publish-time spacing of the last 60 frames
    let tail = &frames[frames.len() - 61..];
    let span_s = (tail[60].0 - tail[0].0) as f64 * 1e-9;
    let rate = 60.0 / span_s;
    assert!((rate - 50.0).abs() < 2.5, "subscriber saw {rate:.2} Hz");
    let fps = json["fps"].as_f64().unwrap();
    assert!((fps - 50.0).abs() < 2.5, "worker reports {fps:.2} fps");
    // anchor sequence numbers only increase (newest frame each time, ~20 ticks apart)
    assert!(frames.windows(2).all(|w| w[1].1 > w[0].1));
    // the mesh deforms while the probe presses (3 mm peak press; dent near the contact)
    let deepest = frames.iter().map(|f| f.3).fold(0.0, f64::max);
    assert!(deepest > 1e-3, "largest vertex displacement {deepest:e} m");
    assert!(deepest < 0.01, "largest vertex displacement {deepest:e} m");
    for key in [
        "frames",
        "skipped",
        "fps",
        "latency_p50_us",
        "latency_p99_us",
        "latency_max_us",
    ] {
        assert!(json.get(key).is_some(), "summary lacks {key}: {json}");
    }
    assert!(json["frames"].as_u64().unwrap() >= 75);
    assert!(json["latency_samples"].as_u64().unwrap() > 0);
    let p50 = json["latency_p50_us"].as_u64().unwrap();
    let max = json["latency_max_us"].as_u64().unwrap();
    assert!(p50 > 0 && p50 <= max, "{json}");
    assert_eq!(json["scenes_loaded"], 1);
}

#[test]
fn worker_reports_a_stopped_server_and_resumes_with_a_new_scene() {
    let names = unique_names();
    let first = ring_snapshot(24, 8).unwrap();
    let rest = first.positions.clone();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), first)).unwrap();
    let worker = Worker::spawn(&names, &["--fps", "30", "--stale-ms", "300"]);
    let frames = collect_mesh(&names, &rest, Duration::from_secs(30), 5);
    assert_eq!(frames[0].2 as usize, rest.len());
    drop(server);
    // A server that exits cleanly leaves no publisher: the worker notices before its stale
    // time (a killed server is the stale case: tests/tests/worker_system.rs).
    wait_for("the stopped report", Duration::from_secs(10), || {
        worker.stderr_has("server stopped")
    });
    assert!(
        !worker.stderr_has("server stale"),
        "a clean stop is reported as such, not as stale"
    );
    let second = ring_snapshot(30, 10).unwrap();
    let rest2 = second.positions.clone();
    assert_ne!(rest.len(), rest2.len());
    let _server2 =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), second)).unwrap();
    let frames = collect_mesh(&names, &rest2, Duration::from_secs(30), 40);
    assert!(
        frames.iter().any(|f| f.2 as usize == rest2.len()),
        "no mesh of the new scene; stderr:\n{}",
        worker.stderr_text()
    );
    worker.signal("-TERM");
    let (code, json) = worker.finish(Duration::from_secs(10));
    assert_eq!(code, 0, "SIGTERM ends the worker cleanly");
    assert!(json["stale_events"].as_u64().unwrap() >= 1, "{json}");
    assert_eq!(json["scenes_loaded"], 2, "{json}");
    assert_eq!(json["vertices"].as_u64().unwrap() as usize, rest2.len());
}

#[test]
fn worker_exports_every_nth_frame_as_obj_and_ends_on_sigint() {
    let names = unique_names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let n = snapshot.positions.len();
    let t = snapshot.triangles.len();
    let dir: PathBuf = std::env::temp_dir().join(format!("mw-export-{}-{}", std::process::id(), 0));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = Worker::spawn(
        &names,
        &[
            "--fps",
            "40",
            "--export-dir",
            dir.to_str().unwrap(),
            "--export-every",
            "5",
        ],
    );
    let first = dir.join("ring-000010.obj");
    wait_for("two exported frames", Duration::from_secs(30), || {
        first.exists()
    });
    worker.signal("-INT");
    let (code, json) = worker.finish(Duration::from_secs(10));
    assert_eq!(code, 0);
    let frames = json["frames"].as_u64().unwrap();
    let exported = json["exported"].as_u64().unwrap();
    assert_eq!(exported, frames / 5, "{json}");
    // SIGINT left nothing behind: with the server gone too, the mesh topic no longer exists
    drop(server);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    assert!(matches!(
        service::open_mesh(&node, &names),
        Err(shm_protocol::service::ServiceOpenError::NotFound { .. })
    ));
    assert!(dir.join("ring-000005.obj").exists());
    assert!(!dir.join("ring-000004.obj").exists());
    let text = std::fs::read_to_string(&first).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), n);
    assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), t);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_exit_with_code_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_mesh-worker"))
        .args(["--scene", "my ring", "--duration-s", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scene name"), "{err}");
    let out = Command::new(env!("CARGO_BIN_EXE_mesh-worker"))
        .args(["--prefix", "test-mw-bad", "--fps", "0", "--duration-s", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--fps"));
}

/// The worker's rebuilt scene gives exactly what the interpolator built directly on the
/// generator's object gives, also when the wire lists the anchors in another order than the
/// anchor set (inner anchors first): the permutation is undone.
#[test]
fn rebuilt_scene_matches_direct_interpolation_in_any_anchor_order() {
    use deform_core::anchors::{AnchorParameters, AnchorSet};
    use deform_core::interp::{ContactInfluence, SurfaceInterpolator};
    use deform_core::math::{Point3, Vec3};
    use deform_core::mesh::generators::{self, RingParameters};
    use mesh_worker::scene::{DeformedScene, interp_parameters, snapshot_of};
    use shm_protocol::{AnchorFrame, ContactRegion};

    let ring = generators::ring(&RingParameters {
        major_segments: 24,
        tube_segments: 8,
        ..RingParameters::default()
    })
    .unwrap();
    let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
    assert!(anchors.inner_count() > 0, "the ring has hole anchors");
    let mut snapshot = snapshot_of(&ring, &anchors, &["log_falloff", "multi_contact"]);
    snapshot.anchors.reverse(); // wire order: inner anchors first
    let mut scene = DeformedScene::new(&snapshot, 7, None).unwrap();
    let mut direct =
        SurfaceInterpolator::new(&ring, &anchors, &interp_parameters(&snapshot)).unwrap();

    let na = anchors.len();
    let u: Vec<Vec3> = (0..na)
        .map(|j| Vec3::new(1e-4 * j as f64, -2e-4, 3e-5 * (j as f64 - 4.0)))
        .collect();
    let v = mesh_worker::testing::press_vertex(&snapshot);
    let p = ring.positions()[v];
    let n = ring.normals()[v];
    let contact = ContactInfluence {
        point: p,
        displacement: -0.002 * n.into_inner(),
        radius: 0.004,
    };
    let mut expected = vec![Vec3::zeros(); ring.vertex_count()];
    direct.apply(&u, &[contact], &mut expected);

    let mut frame = AnchorFrame {
        anchor_count: na as u32,
        contact_count: 1,
        ..AnchorFrame::default()
    };
    for j in 0..na {
        let d = u[na - 1 - j]; // wire anchor j is set anchor na-1-j
        frame.displacement[j] = [d.x, d.y, d.z];
    }
    frame.contacts[0] = ContactRegion {
        point: [p.x, p.y, p.z],
        normal: [n.x, n.y, n.z],
        depth: 0.002,
        radius: 0.004,
        ..ContactRegion::default()
    };
    scene.apply(&frame);
    assert_eq!(scene.displacement(), &expected[..]);
    assert!(scene.max_displacement() > 1e-3);
    // f32 positions = rest + displacement
    let mut out = vec![0.0f32; 3 * ring.vertex_count()];
    scene.write_positions(&mut out);
    let x: Point3 = ring.positions()[v] + expected[v];
    assert_eq!(out[3 * v..3 * v + 3], [x.x as f32, x.y as f32, x.z as f32]);
    assert_eq!(scene.position_coordinate(3 * v + 1), x.y as f32);
}

/// A new publisher on the anchors topic (what a restarted server looks like while the worker
/// still holds the topic) is detected by its publisher identity and its sequence reset; the
/// scene stays (same hash), no stale event, and meshes keep coming from the new frames.
#[test]
fn worker_detects_a_new_publisher_as_a_restart() {
    use shm_protocol::{AnchorFrame, Header};
    let names = unique_names();
    let snapshot = ring_snapshot(20, 8).unwrap();
    let rest = snapshot.positions.clone();
    let hash = snapshot.encode().unwrap().1;
    let anchors = snapshot.anchors.len() as u32;
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = Worker::spawn(&names, &["--fps", "30", "--stale-ms", "2000"]);
    let _ = collect_mesh(&names, &rest, Duration::from_secs(30), 3);
    // the "restarted server": another publisher on the same anchors service, from sequence 0
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let svc = service::open::<_, AnchorFrame>(&node, &names).unwrap();
    let publ = svc.publisher_builder().create().unwrap();
    drop(server); // the old publisher goes away; the topic lives on (worker and test hold it)
    let mut frame = AnchorFrame {
        header: Header::for_payload::<AnchorFrame>(hash),
        anchor_count: anchors,
        ..AnchorFrame::default()
    };
    frame.displacement[0] = [0.0, 0.0, 0.002];
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut seq = 0;
    while !worker.stderr_has("server restarted") {
        assert!(
            Instant::now() < deadline,
            "no restart detected:\n{}",
            worker.stderr_text()
        );
        frame.header.sequence = seq;
        publ.send_copy(frame).unwrap();
        seq += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    worker.signal("-TERM");
    let (code, json) = worker.finish(Duration::from_secs(10));
    assert_eq!(code, 0);
    assert!(json["restarts"].as_u64().unwrap() >= 1, "{json}");
    assert_eq!(json["stale_events"], 0, "{json}");
    assert_eq!(json["scenes_loaded"], 1, "same scene: the weights are kept");
    // the new frames (2 mm on anchor 0) shaped the last mesh
    assert!(
        json["max_displacement_m"].as_f64().unwrap() > 1e-4,
        "{json}"
    );
}

/// A server that still holds its publisher but sends nothing (hung, or killed and not yet
/// cleaned up) is declared stale after `--stale-ms`, not before, and said so once.
#[test]
fn a_silent_publisher_is_declared_stale_after_the_stale_time() {
    use shm_protocol::AnchorFrame;
    let names = unique_names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let rest = snapshot.positions.clone();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = Worker::spawn(&names, &["--fps", "30", "--stale-ms", "400"]);
    let _ = collect_mesh(&names, &rest, Duration::from_secs(30), 3);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let svc = service::open::<_, AnchorFrame>(&node, &names).unwrap();
    let silent = svc.publisher_builder().create().unwrap();
    drop(server);
    let quiet = Instant::now();
    wait_for("the stale report", Duration::from_secs(10), || {
        worker.stderr_has("server stale")
    });
    assert!(
        quiet.elapsed() >= Duration::from_millis(400),
        "stale before --stale-ms"
    );
    assert!(
        !worker.stderr_has("server stopped"),
        "a publisher is still there"
    );
    worker.signal("-TERM");
    let (code, json) = worker.finish(Duration::from_secs(10));
    assert_eq!(code, 0);
    assert_eq!(json["stale_events"], 1, "said once: {json}");
    drop(silent);
}
