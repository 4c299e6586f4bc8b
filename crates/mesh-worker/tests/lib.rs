//! Integration tests of the `mesh-worker` binary against the in-process
//! [`SimulatedServer`](mesh_worker::testing::SimulatedServer) over real iceoryx2 shared
//! memory. Every test uses its own prefix; every child process is killed by a guard if the
//! test fails; waits poll a condition with a deadline. Rates on the wall clock are printed;
//! what is asserted are counts, order and the device clock.
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use mesh_worker::scene::ring_snapshot;
use mesh_worker::testing::{SimulatedServer, SimulatedServerParameters};
use shm_protocol::{ServiceNames, service};
use test_support::{
    MeshPacing, MeshSample, Proc, assert_mesh_follows, monotonic_ns, node, unique_names, until,
    wait_for,
};

/// The simulated server's tick rate (`SimulatedServerParameters::new`) \[Hz\].
const SERVER_HZ: f64 = 1000.0;

fn names() -> ServiceNames {
    unique_names("mw", "ring")
}

fn spawn_worker(names: &ServiceNames, extra: &[&str]) -> Proc {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mesh-worker"));
    let _ = c
        .args([
            "--prefix",
            names.prefix(),
            "--scene",
            names.scene(),
            "--json",
        ])
        .args(extra)
        .env("RUST_LOG", "info");
    Proc::spawn("mesh-worker", c)
}

fn collect_mesh(
    names: &ServiceNames,
    rest: &[[f64; 3]],
    within: Duration,
    count: usize,
) -> Vec<MeshSample> {
    test_support::collect_mesh(&node(), names, rest, count, within, 0)
}

#[test]
fn worker_publishes_a_deformed_mesh_per_newer_anchor_frame() {
    let names = names();
    let snapshot = ring_snapshot(32, 12).unwrap();
    let rest = snapshot.positions.clone();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = spawn_worker(&names, &["--fps", "50", "--duration-s", "4"]);
    // 1.5 s of frames: the press (period 1 s) passes its deepest point at least once.
    let frames = collect_mesh(&names, &rest, Duration::from_secs(30), 75);
    let (code, json) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
    // order (newest frame each time), the device clock (the server sleeps to absolute
    // deadlines: at most one period of slack) and the worker's 50 fps ticker
    let MeshPacing {
        anchor_rate_hz: server_rate,
        mesh_rate_hz: rate,
    } = assert_mesh_follows(
        &frames,
        SERVER_HZ,
        Duration::from_secs_f64(1.0 / SERVER_HZ),
        50.0,
        60,
    );
    // every anchor frame behind a mesh was sent by the server
    assert!(server.ticks() > frames.last().unwrap().anchor_sequence);
    let fps = json["fps"].as_f64().unwrap();
    assert!(
        fps > 0.0 && fps <= 1.5 * 50.0,
        "worker reports {fps:.2} fps"
    );
    eprintln!(
        "worker at {fps:.2} fps (subscriber: {rate:.2} Hz over the last 60; configured 50), \
         {} skipped; anchors behind the meshes at {server_rate:.1} Hz on the device clock",
        json["skipped"]
    );
    // the mesh deforms while the probe presses (3 mm peak press; dent near the contact)
    let deepest = frames
        .iter()
        .map(|f| f.max_displacement_m)
        .fold(0.0, f64::max);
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
    let names = names();
    let first = ring_snapshot(24, 8).unwrap();
    let rest = first.positions.clone();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), first)).unwrap();
    let worker = spawn_worker(&names, &["--fps", "30", "--stale-ms", "300"]);
    let frames = collect_mesh(&names, &rest, Duration::from_secs(30), 5);
    assert_eq!(frames[0].vertices, rest.len());
    drop(server);
    // A server that exits cleanly leaves no publisher: the worker notices before its stale
    // time (a killed server is the stale case: tests/tests/worker_system.rs).
    wait_for("the stopped report", Duration::from_secs(10), || {
        worker.has("server stopped")
    });
    assert!(
        !worker.has("server stale"),
        "a clean stop is reported as such, not as stale"
    );
    let second = ring_snapshot(30, 10).unwrap();
    let rest2 = second.positions.clone();
    assert_ne!(rest.len(), rest2.len());
    let _server2 =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), second)).unwrap();
    let frames = collect_mesh(&names, &rest2, Duration::from_secs(30), 40);
    assert!(
        frames.iter().any(|f| f.vertices == rest2.len()),
        "no mesh of the new scene; stderr:\n{}",
        worker.log()
    );
    worker.signal("-TERM");
    let (code, json) = worker.finish_json(Duration::from_secs(10));
    assert_eq!(code, 0, "SIGTERM ends the worker cleanly");
    assert!(json["stale_events"].as_u64().unwrap() >= 1, "{json}");
    assert_eq!(json["scenes_loaded"], 2, "{json}");
    assert_eq!(json["vertices"].as_u64().unwrap() as usize, rest2.len());
}

#[test]
fn worker_exports_every_nth_frame_as_obj_and_ends_on_sigint() {
    let names = names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let n = snapshot.positions.len();
    let t = snapshot.triangles.len();
    let dir: PathBuf = std::env::temp_dir().join(format!("mw-export-{}-{}", std::process::id(), 0));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = spawn_worker(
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
    let (code, json) = worker.finish_json(Duration::from_secs(10));
    assert_eq!(code, 0);
    let frames = json["frames"].as_u64().unwrap();
    let exported = json["exported"].as_u64().unwrap();
    assert_eq!(exported, frames / 5, "{json}");
    // SIGINT left nothing behind: with the server gone too, the mesh topic no longer exists
    drop(server);
    let node = node();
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
    assert!(String::from_utf8_lossy(&out.stderr).contains("--graphics-hz"));
}

/// The worker's rebuilt scene gives exactly what the interpolator built directly on the
/// generator's object gives, also when the wire lists the anchors in another order than the
/// anchor set (inner anchors first): the permutation is undone.
#[test]
fn rebuilt_scene_matches_direct_interpolation_in_any_anchor_order() {
    use deform_core::anchors::{AnchorParameters, AnchorSet};
    use deform_core::interp::InterpParameters;
    use deform_core::interp::{ContactInfluence, SurfaceInterpolator};
    use deform_core::math::{Point3, Vec3};
    use deform_core::mesh::generators::{self, RingParameters};
    use mesh_worker::scene::DeformedScene;
    use shm_protocol::{AnchorFrame, ContactRegion};
    use wire_bridge::snapshot::{SnapshotRecord, interp_of};

    let ring = generators::ring(&RingParameters {
        major_segments: 24,
        tube_segments: 8,
        ..RingParameters::default()
    })
    .unwrap();
    let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
    assert!(anchors.inner_count() > 0, "the ring has hole anchors");
    let mut snapshot = wire_bridge::snapshot::of(
        &ring,
        &anchors,
        &InterpParameters::default(),
        SnapshotRecord::default(),
    );
    snapshot.anchors.reverse(); // wire order: inner anchors first
    let mut scene = DeformedScene::new(&snapshot, 7, None).unwrap();
    let mut direct = SurfaceInterpolator::new(&ring, &anchors, &interp_of(&snapshot)).unwrap();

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
    let names = names();
    let snapshot = ring_snapshot(20, 8).unwrap();
    let rest = snapshot.positions.clone();
    let hash = snapshot.encode().unwrap().1;
    let anchors = snapshot.anchors.len() as u32;
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = spawn_worker(&names, &["--fps", "30", "--stale-ms", "2000"]);
    let _ = collect_mesh(&names, &rest, Duration::from_secs(30), 3);
    // the "restarted server": another publisher on the same anchors service, from sequence 0
    let node = node();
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
    while !worker.has("server restarted") {
        assert!(
            Instant::now() < deadline,
            "no restart detected:\n{}",
            worker.log()
        );
        frame.header.sequence = seq;
        publ.send_copy(frame).unwrap();
        seq += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    worker.signal("-TERM");
    let (code, json) = worker.finish_json(Duration::from_secs(10));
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
    let names = names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let rest = snapshot.positions.clone();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = spawn_worker(&names, &["--fps", "30", "--stale-ms", "400"]);
    let frames = collect_mesh(&names, &rest, Duration::from_secs(30), 3);
    let node = node();
    let svc = service::open::<_, AnchorFrame>(&node, &names).unwrap();
    let silent = svc.publisher_builder().create().unwrap();
    drop(server);
    let seen_ns = until(
        Instant::now() + Duration::from_secs(10),
        "the stale report",
        || worker.has("server stale").then(monotonic_ns),
    );
    // the worker received the frame behind its last mesh here after that frame's device
    // time, so its last frame came no earlier: stale is due --stale-ms after that at the
    // soonest, however late this test gets to look
    let last_frame_ns = frames.last().unwrap().device_ns;
    assert!(
        seen_ns >= last_frame_ns + 400_000_000,
        "stale {:.0} ms after a frame it received, before --stale-ms",
        (seen_ns - last_frame_ns) as f64 * 1e-6
    );
    assert!(!worker.has("server stopped"), "a publisher is still there");
    worker.signal("-TERM");
    let (code, json) = worker.finish_json(Duration::from_secs(10));
    assert_eq!(code, 0);
    assert_eq!(json["stale_events"], 1, "said once: {json}");
    drop(silent);
}

/// Every f64 flag of the binary: absurd, non-finite or out-of-range values are one line on
/// stderr naming the flag, exit code 2 (they used to panic: `--duration-s 1e300`,
/// `--fps 1e-300`).
#[test]
fn absurd_rate_and_duration_flags_exit_2_with_one_line() {
    let cases: &[(&[&str], &str)] = &[
        (&["--duration-s", "1e300"], "--duration-s"),
        (&["--duration-s=-1"], "--duration-s"),
        (&["--duration-s", "inf"], "--duration-s"),
        // --fps is the old spelling of --graphics-hz (a hidden alias): clap names the flag
        (&["--fps", "1e-300"], "--graphics-hz"),
        (&["--fps", "nan"], "--graphics-hz"),
        (&["--graphics-hz", "20000"], "--graphics-hz"),
        (&["--graphics-hz", "0"], "--graphics-hz"),
    ];
    for (args, flag) in cases {
        let out = Command::new(env!("CARGO_BIN_EXE_mesh-worker"))
            .args(["--prefix", "test-mw-flags"])
            .args(*args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(err.starts_with("mesh-worker: "), "{args:?}: {err}");
    }
}

/// A blob whose name's length claims 2^40 bytes, with a matching hash.
fn hostile_blob() -> Vec<u8> {
    let (blob, _) = ring_snapshot(8, 4).unwrap().encode().unwrap();
    let mut bad = blob[..1].to_vec();
    bad.extend(bincode::encode_to_vec(1u64 << 40, bincode::config::standard()).unwrap());
    bad.extend(&blob[2..]);
    bad
}

/// Hostile scene samples (a huge inner length, a `blob_len` that lies) are skipped and
/// counted; the good scene after them loads; a frame of 1e300 m displacements (finite in
/// f64, infinite in f32) is out of range (`shm_protocol::range`): rejected, counted and said
/// once, never used (the mesh keeps the last valid frame's shape), never published as
/// infinities.
#[test]
fn hostile_scene_samples_and_non_finite_frames_are_counted_and_survived() {
    use iceoryx2::port::update_connections::UpdateConnections;
    use iceoryx2::prelude::AllocationStrategy;
    use shm_protocol::{AnchorFrame, Header, SceneHeader, scene::blob_hash};
    let names = names();
    let node = node();
    let scene_svc = service::create_scene(&node, &names).unwrap();
    let anchors_svc = service::create::<_, AnchorFrame>(&node, &names).unwrap();
    let scene_pub = scene_svc
        .publisher_builder()
        .initial_max_slice_len(4096)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .unwrap();
    let anchors_pub = anchors_svc.publisher_builder().create().unwrap();
    let send_scene = |blob: &[u8], hash: u64, blob_len: u64| {
        let mut s = scene_pub.loan_slice_uninit(blob.len()).unwrap();
        *s.user_header_mut() = SceneHeader {
            header: Header::for_payload::<SceneHeader>(hash),
            blob_len,
        };
        s.write_from_slice(blob).send().unwrap();
    };
    let bad = hostile_blob();
    send_scene(&bad, blob_hash(&bad), bad.len() as u64);
    let worker = spawn_worker(&names, &["--fps", "50", "--stale-ms", "5000"]);
    wait_for("the first rejection", Duration::from_secs(30), || {
        let _ = scene_pub.update_connections();
        worker.has("scene sample rejected")
    });
    let good = ring_snapshot(16, 6).unwrap();
    let (blob, hash) = good.encode().unwrap();
    send_scene(&blob, hash, blob.len() as u64 + 1); // blob_len lies: rejected too
    send_scene(&blob, hash, blob.len() as u64);
    let mesh = until(
        Instant::now() + Duration::from_secs(30),
        "the mesh service",
        || service::open_mesh(&node, &names).ok(),
    );
    let mesh_sub = mesh.subscriber_builder().create().unwrap();
    let mut frame = AnchorFrame {
        header: Header::for_payload::<AnchorFrame>(hash),
        anchor_count: good.anchors.len() as u32,
        ..AnchorFrame::default()
    };
    frame.displacement[0] = [0.0, 0.0, 0.001];
    let mut seq = 0;
    let mut meshes = 0;
    let check_meshes = |meshes: &mut u64| {
        while let Some(s) = mesh_sub.receive().unwrap() {
            assert!(
                s.payload().iter().all(|x| x.is_finite()),
                "a non-finite mesh was published"
            );
            *meshes += 1;
        }
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    while meshes < 3 {
        assert!(Instant::now() < deadline, "no mesh:\n{}", worker.log());
        frame.header.sequence = seq;
        seq += 1;
        anchors_pub.send_copy(frame).unwrap();
        check_meshes(&mut meshes);
        std::thread::sleep(Duration::from_millis(2)); // the publisher's pace
    }
    frame.displacement[0] = [1e300, -1e300, 1e300];
    while !worker.has("out_of_range_frames") {
        assert!(Instant::now() < deadline, "no drop:\n{}", worker.log());
        frame.header.sequence = seq;
        seq += 1;
        anchors_pub.send_copy(frame).unwrap();
        check_meshes(&mut meshes);
        std::thread::sleep(Duration::from_millis(2));
    }
    check_meshes(&mut meshes);
    let said = worker_log_count(&worker, "scene sample rejected");
    let said_range = worker_log_count(&worker, "out_of_range_frames");
    worker.signal("-TERM");
    let (code, json) = worker.finish_json(Duration::from_secs(10));
    // a good frame drained with the first bad one is published after the log line
    check_meshes(&mut meshes);
    assert_eq!(code, 0);
    assert_eq!(said, 1, "said once");
    assert_eq!(json["rejected_scenes"], 2, "{json}");
    assert_eq!(json["scenes_loaded"], 1, "{json}");
    assert!(json["out_of_range_frames"].as_u64().unwrap() >= 1, "{json}");
    assert_eq!(said_range, 1, "said once");
    assert_eq!(json["frames"].as_u64().unwrap(), meshes, "{json}");
    let kept = json["max_displacement_m"].as_f64().unwrap();
    assert!(
        kept > 0.0 && kept < 0.01,
        "the rejected frame was never used: the shape is the last valid one's 1 mm press ({kept} m)"
    );
}

fn worker_log_count(worker: &Proc, needle: &str) -> usize {
    worker.log().matches(needle).count()
}

/// A second scene published mid-stream (a stray publisher; the server keeps sending frames of
/// its own scene) is rebuilt beside the current one and never makes the worker reject the
/// real frames: the meshes keep coming, of the first scene.
#[test]
fn a_second_scene_mid_stream_does_not_stop_the_real_frames() {
    use iceoryx2::prelude::AllocationStrategy;
    use shm_protocol::{Header, SceneHeader};
    let names = names();
    let first = ring_snapshot(20, 8).unwrap();
    let rest = first.positions.clone();
    let _server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), first)).unwrap();
    let worker = spawn_worker(&names, &["--fps", "40", "--stale-ms", "2000"]);
    let _ = collect_mesh(&names, &rest, Duration::from_secs(30), 3);
    let node = node();
    let svc = service::open_scene(&node, &names).unwrap();
    let stray = svc
        .publisher_builder()
        .initial_max_slice_len(1 << 16)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .unwrap();
    let send = |snapshot: &shm_protocol::SceneSnapshot| {
        let (blob, hash) = snapshot.encode().unwrap();
        let mut s = stray.loan_slice_uninit(blob.len()).unwrap();
        *s.user_header_mut() = SceneHeader {
            header: Header::for_payload::<SceneHeader>(hash),
            blob_len: blob.len() as u64,
        };
        s.write_from_slice(&blob).send().unwrap();
    };
    let second = ring_snapshot(24, 8).unwrap();
    assert_ne!(second.positions.len(), rest.len());
    send(&second);
    wait_for("the second scene", Duration::from_secs(30), || {
        worker.has("a second scene")
    });
    // a publisher that keeps sending new scenes: rebuilt one at a time in the background
    for major in 10..20 {
        send(&ring_snapshot(major, 6).unwrap());
    }
    let after = monotonic_ns();
    let frames =
        test_support::collect_mesh(&node, &names, &rest, 20, Duration::from_secs(30), after);
    assert!(
        frames.iter().all(|f| f.vertices == rest.len()),
        "meshes of the first scene"
    );
    worker.signal("-TERM");
    let (code, json) = worker.finish_json(Duration::from_secs(10));
    assert_eq!(code, 0);
    assert_eq!(json["rejected_frames"], 0, "{json}");
    let loaded = json["scenes_loaded"].as_u64().unwrap();
    assert!((2..=12).contains(&loaded), "{json}");
    assert_eq!(json["restarts"], 0, "{json}");
    assert_eq!(json["vertices"].as_u64().unwrap() as usize, rest.len());
}

/// The snapshot's name is the export file's name; a name that is a path (absolute, with
/// `..`) stays a plain file name inside --export-dir.
#[test]
fn a_scene_name_that_is_a_path_is_exported_inside_the_export_dir() {
    let names = names();
    let mut snapshot = ring_snapshot(16, 6).unwrap();
    snapshot.name = "/../../escaped/../x".to_owned();
    let base = std::env::temp_dir().join(format!(
        "mw-hostile-{}-{}",
        std::process::id(),
        monotonic_ns()
    ));
    let dir = base.join("out");
    std::fs::create_dir_all(&dir).unwrap();
    let _server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let worker = spawn_worker(
        &names,
        &[
            "--fps",
            "40",
            "--export-dir",
            dir.to_str().unwrap(),
            "--export-every",
            "2",
        ],
    );
    let stem = mesh_worker::export::file_stem("/../../escaped/../x");
    assert_eq!(stem, "_.._.._escaped_.._x");
    let expected = dir.join(format!("{stem}-000002.obj"));
    wait_for("an exported frame", Duration::from_secs(30), || {
        expected.exists()
    });
    worker.signal("-INT");
    let (code, _) = worker.finish_json(Duration::from_secs(10));
    assert_eq!(code, 0);
    let outside: Vec<_> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(outside, vec![std::ffi::OsString::from("out")]);
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(name.starts_with(&stem), "{name}");
    }
    assert!(!std::path::Path::new("/escaped").exists());
    let _ = std::fs::remove_dir_all(&base);
}

/// Readers that subscribe and never read hold every subscriber slot of `anchors`: the worker
/// does not exit; it says so once, retries, and goes live when a slot frees up.
#[test]
fn taken_subscriber_slots_make_the_worker_wait_not_exit() {
    use shm_protocol::AnchorFrame;
    let names = names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let rest = snapshot.positions.clone();
    let _server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let node = node();
    let svc = until(
        Instant::now() + Duration::from_secs(30),
        "the anchors service",
        || service::open::<_, AnchorFrame>(&node, &names).ok(),
    );
    let mut idle = Vec::new();
    while let Ok(s) = svc.subscriber_builder().create() {
        idle.push(s);
        assert!(idle.len() <= 64, "no subscriber limit");
    }
    assert!(!idle.is_empty());
    let mut worker = spawn_worker(&names, &["--fps", "40", "--stale-ms", "2000"]);
    wait_for("the refusal", Duration::from_secs(30), || {
        worker.has("subscriber slots are taken")
    });
    worker.assert_running();
    drop(idle.pop());
    let frames = collect_mesh(&names, &rest, Duration::from_secs(30), 3);
    assert_eq!(frames[0].vertices, rest.len());
    let said = worker.log().matches("subscriber slots are taken").count();
    worker.signal("-TERM");
    let (code, json) = worker.finish_json(Duration::from_secs(10));
    assert_eq!(code, 0);
    assert_eq!(said, 1, "said once");
    assert!(json["port_refusals"].as_u64().unwrap() >= 1, "{json}");
}
