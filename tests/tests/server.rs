//! The haptic server as a separate process with the simulated PHANTOM, observed from this
//! process over real iceoryx2 shared memory.
//!
//! Every test uses its own service prefix, waits on conditions with deadlines (never
//! sleep-and-hope) and asserts on counts and sequence numbers, not on the timing of a single
//! sample. The rate is 100 Hz so the debug build keeps up on a loaded 2-core machine (and a
//! scheduler stall shorter than `MAX_CATCH_UP` = 50 periods is caught up, not skipped); the
//! check is the same at any rate.
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::service::{self, ServiceOpenError};
use shm_protocol::{AnchorFrame, DeviceFrame, SceneSnapshot, ServiceNames, TelemetryFrame};
use system_tests::{unique_prefix, workspace_binary};

/// The simulated device's peak force (PHANTOM Premium 1.5) [N].
const MAX_FORCE_N: f64 = 8.5;
const RATE_HZ: f64 = 100.0;

fn spawn_server(prefix: &str, extra: &[&str]) -> Child {
    let bin = workspace_binary("haptic-server", "haptic-server");
    Command::new(bin)
        .args([
            "run",
            "--prefix",
            prefix,
            "--rate-hz",
            &RATE_HZ.to_string(),
            "--json",
        ])
        .args(extra)
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn haptic-server")
}

fn node() -> Node<ipc::Service> {
    set_log_level_from_env_or(LogLevel::Error);
    NodeBuilder::new().create::<ipc::Service>().unwrap()
}

/// Retries `f` until it succeeds or `deadline` passes.
fn until<T>(deadline: Instant, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn wait_exit(child: &mut Child, deadline: Instant) -> (i32, String, String) {
    let status = until(deadline, "the server to exit", || child.try_wait().unwrap());
    let mut out = String::new();
    let mut err = String::new();
    let _ = child.stdout.take().unwrap().read_to_string(&mut out);
    let _ = child.stderr.take().unwrap().read_to_string(&mut err);
    (status.code().unwrap_or(-1), out, err)
}

fn max_disp(f: &AnchorFrame) -> f64 {
    f.displacement[..f.anchor_count as usize]
        .iter()
        .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn server_publishes_at_rate_deforms_under_the_press_and_keeps_force_bounded() {
    let prefix = unique_prefix("run");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut child = spawn_server(&prefix, &["--duration-s", "5"]);
    let node = node();
    let start_deadline = Instant::now() + Duration::from_secs(60);
    let anchors = until(start_deadline, "the anchors service", || {
        service::open::<_, AnchorFrame>(&node, &names).ok()
    });
    let device = service::open::<_, DeviceFrame>(&node, &names).unwrap();
    let telemetry = service::open::<_, TelemetryFrame>(&node, &names).unwrap();
    let a_sub = anchors.subscriber_builder().create().unwrap();
    let d_sub = device.subscriber_builder().create().unwrap();
    let t_sub = telemetry.subscriber_builder().create().unwrap();
    // a late joiner reconstructs the scene from the scene topic's history
    let scene = service::open_scene(&node, &names).unwrap();
    let s_sub = scene.subscriber_builder().create().unwrap();

    let mut seqs = Vec::new();
    let mut dev_times = Vec::new();
    let mut device_frames = 0u64;
    let mut telemetry_frames = 0u64;
    let mut pressed_at: Option<u64> = None;
    let mut released_after_press = false;
    let mut max_force_seen = 0.0f64;
    let mut snapshot: Option<SceneSnapshot> = None;
    let mut anchor_count = 0u32;
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let exited = child.try_wait().unwrap().is_some();
        while let Some(s) = a_sub.receive().unwrap() {
            let f = s.payload();
            f.header.check::<AnchorFrame>(None).unwrap();
            seqs.push(f.header.sequence);
            dev_times.push(f.header.device_time_ns);
            anchor_count = f.anchor_count;
            let d = max_disp(f);
            assert!(d.is_finite());
            if f.contact_count > 0 && d > 1e-6 && pressed_at.is_none() {
                pressed_at = Some(f.header.sequence);
            }
            if pressed_at.is_some() && f.contact_count == 0 && d < 1e-12 {
                released_after_press = true;
            }
        }
        while let Some(s) = d_sub.receive().unwrap() {
            let f = s.payload();
            let c = f.commanded_force;
            assert!(
                c.iter().all(|x| x.is_finite()),
                "non-finite force on the wire"
            );
            let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            assert!(
                n <= MAX_FORCE_N * (1.0 + 1e-9),
                "force {n} N above the device maximum"
            );
            max_force_seen = max_force_seen.max(n);
            device_frames += 1;
        }
        while let Some(s) = t_sub.receive().unwrap() {
            assert!(s.payload().ticks <= seqs.last().map_or(u64::MAX, |l| l + 10_000));
            telemetry_frames += 1;
        }
        if snapshot.is_none()
            && let Some(s) = s_sub.receive().unwrap()
        {
            snapshot = Some(
                SceneSnapshot::decode(s.payload(), s.user_header().header.scene_hash).unwrap(),
            );
        }
        if exited {
            break;
        }
        assert!(Instant::now() < deadline, "the server did not finish");
        std::thread::sleep(Duration::from_millis(2));
    }
    let (code, out, err) = wait_exit(&mut child, deadline);
    assert_eq!(code, 0, "server failed: {err}");

    // count and sequence numbers: consecutive, nothing lost, at the configured rate
    assert!(seqs.len() > 300, "only {} frames", seqs.len());
    for w in seqs.windows(2) {
        assert_eq!(w[1], w[0] + 1, "sequence gap");
    }
    let span = (seqs.len() - 1) as f64;
    let dt = (dev_times[dev_times.len() - 1] - dev_times[0]) as f64 * 1e-9;
    let rate = span / dt;
    assert!(
        (rate - RATE_HZ).abs() <= 0.02 * RATE_HZ,
        "achieved {rate:.2} Hz over {span} frames, configured {RATE_HZ} Hz"
    );
    assert_eq!(
        device_frames,
        seqs.len() as u64,
        "one device frame per anchor frame"
    );
    assert!(
        telemetry_frames >= 10,
        "telemetry at 10 Hz: {telemetry_frames}"
    );

    // the press deforms, the release returns to rest
    assert!(
        pressed_at.is_some(),
        "anchor displacements never became non-zero"
    );
    assert!(
        released_after_press,
        "anchors did not return to zero after the release"
    );
    assert!(max_force_seen > 0.1, "the probe never pushed back");

    // the scene snapshot matches the frames
    let snap = snapshot.expect("scene snapshot");
    assert_eq!(snap.anchors.len(), anchor_count as usize);
    assert_eq!(snap.triangles.len(), 2304, "the paper's ring");

    // the summary is one JSON object on the last line of stdout
    let last = out.lines().last().expect("summary line");
    let v: serde_json::Value = serde_json::from_str(last).expect("JSON summary");
    for key in [
        "ticks",
        "rate_hz",
        "lateness_us",
        "overruns",
        "max_force_n",
        "faults",
    ] {
        assert!(v.get(key).is_some(), "summary lacks {key}: {last}");
    }
    for key in ["p50", "p99", "p999", "max"] {
        assert!(v["lateness_us"].get(key).is_some(), "lateness lacks {key}");
    }
    assert!(v["max_force_n"].as_f64().unwrap() <= MAX_FORCE_N);
    assert!(v["ticks"].as_u64().unwrap() >= seqs.len() as u64);
    assert_eq!(v["ramped_to_zero"], serde_json::Value::Bool(true));

    // clean shutdown: once this process lets go too, no service of this run is left behind
    drop((a_sub, d_sub, t_sub, s_sub));
    drop((anchors, device, telemetry, scene));
    let gone = service::open::<_, AnchorFrame>(&node, &names);
    assert!(
        matches!(gone, Err(ServiceOpenError::NotFound { .. })),
        "services left behind: {gone:?}"
    );
}

#[test]
fn sigterm_ramps_down_and_leaves_no_service_behind() {
    let prefix = unique_prefix("term");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut child = spawn_server(&prefix, &[]);
    let node = node();
    let deadline = Instant::now() + Duration::from_secs(60);
    let anchors = until(deadline, "the anchors service", || {
        service::open::<_, AnchorFrame>(&node, &names).ok()
    });
    let sub = anchors.subscriber_builder().create().unwrap();
    let _first = until(deadline, "a first frame", || {
        sub.receive().unwrap().map(|s| s.payload().header.sequence)
    });
    drop(sub);
    drop(anchors);
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let (code, out, err) = wait_exit(&mut child, deadline);
    assert_eq!(code, 0, "server did not exit cleanly on SIGTERM: {err}");
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(v["ramped_to_zero"], serde_json::Value::Bool(true));
    let gone = service::open::<_, AnchorFrame>(&node, &names);
    assert!(
        matches!(gone, Err(ServiceOpenError::NotFound { .. })),
        "{gone:?}"
    );
}

#[test]
fn bad_input_exits_with_code_2_and_a_readable_line() {
    let bin = workspace_binary("haptic-server", "haptic-server");
    let missing = Command::new(&bin)
        .args([
            "run",
            "--scene",
            "/nonexistent/scene.toml",
            "--prefix",
            &unique_prefix("bad"),
        ])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("/nonexistent/scene.toml"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one readable line: {err}");
    let rate = Command::new(&bin)
        .args([
            "run",
            "--rate-hz",
            "50000",
            "--prefix",
            &unique_prefix("bad"),
        ])
        .output()
        .unwrap();
    assert_eq!(rate.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&rate.stderr).contains("1..=10000"));
}

#[test]
fn the_shipped_ring_scene_is_served() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/ring.toml");
    let bin = workspace_binary("haptic-server", "haptic-server");
    let prefix = unique_prefix("scene");
    // the scene presses from t = 0 (1 s press), so 2 s see the probe pushing back
    let out = Command::new(&bin)
        .args([
            "run",
            "--scene",
            scene,
            "--prefix",
            &prefix,
            "--duration-s",
            "2",
        ])
        .args(["--rate-hz", &RATE_HZ.to_string(), "--json"])
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let f = v["max_force_n"].as_f64().unwrap();
    assert!(f > 0.1 && f <= MAX_FORCE_N, "max force {f} N");
    assert_eq!(v["faults"].as_u64(), Some(0));
}
