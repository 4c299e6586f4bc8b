//! The haptic server as a separate process with the simulated PHANTOM, observed from this
//! process over real iceoryx2 shared memory.
//!
//! Every test uses its own service prefix, waits on conditions with deadlines (never
//! sleep-and-hope) and asserts on counts, sequence numbers and the device clock, not on the
//! wall-clock timing of the run (the achieved rate is printed). The rate is 100 Hz so the
//! debug build keeps up on a loaded 2-core machine (and a scheduler stall shorter than
//! `MAX_CATCH_UP` = 50 periods is caught up, not skipped); the checks are the same at any rate.
use std::process::Command;
use std::time::{Duration, Instant};

use shm_protocol::service::{self, ServiceOpenError};
use shm_protocol::{AnchorFrame, DeviceFrame, SceneSnapshot, ServiceNames, TelemetryFrame};
use system_tests::server_bin;
use test_support::{Proc, assert_paced, node, run, unique_prefix, until};

/// The simulated device's peak force (PHANTOM Premium 1.5) [N].
const MAX_FORCE_N: f64 = 8.5;
const RATE_HZ: f64 = 100.0;

fn spawn_server(prefix: &str, extra: &[&str]) -> Proc {
    let mut c = Command::new(server_bin());
    let _ = c
        .args(["run", "--prefix", prefix])
        .args(["--rate-hz", &RATE_HZ.to_string(), "--json"])
        .args(extra)
        .env("RUST_LOG", "warn");
    Proc::spawn("haptic-server", c)
}

fn max_disp(f: &AnchorFrame) -> f64 {
    f.displacement[..f.anchor_count as usize]
        .iter()
        .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn server_publishes_every_tick_deforms_under_the_press_and_keeps_force_bounded() {
    let prefix = unique_prefix("run");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut server = spawn_server(&prefix, &["--duration-s", "5"]);
    let node = node();
    let start_deadline = Instant::now() + Duration::from_secs(60);
    let anchors = until(start_deadline, "the anchors service", || {
        service::open::<_, AnchorFrame>(&node, &names).ok()
    });
    // the server creates its services one after the other: wait for each
    let device = until(start_deadline, "the device service", || {
        service::open::<_, DeviceFrame>(&node, &names).ok()
    });
    let telemetry = until(start_deadline, "the telemetry service", || {
        service::open::<_, TelemetryFrame>(&node, &names).ok()
    });
    let a_sub = anchors.subscriber_builder().create().unwrap();
    let d_sub = device.subscriber_builder().create().unwrap();
    let t_sub = telemetry.subscriber_builder().create().unwrap();
    // a late joiner reconstructs the scene from the scene topic's history
    let scene = until(start_deadline, "the scene service", || {
        service::open_scene(&node, &names).ok()
    });
    let s_sub = scene.subscriber_builder().create().unwrap();

    let mut seqs = Vec::new();
    let mut dev_times = Vec::new();
    let mut device_frames = 0u64;
    // (ticks, device time of the newest tick counted) of each telemetry frame
    let mut telemetry_frames: Vec<(u64, u64)> = Vec::new();
    let mut pressed_at: Option<u64> = None;
    let mut released_after_press = false;
    let mut max_force_seen = 0.0f64;
    let mut snapshot: Option<SceneSnapshot> = None;
    let mut anchor_count = 0u32;
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let exited = !server.is_running();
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
            let f = s.payload();
            telemetry_frames.push((f.ticks, f.header.device_time_ns));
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
    let exit = server.wait(Duration::from_secs(60));
    assert_eq!(exit.code, 0, "server failed: {}", exit.stderr);
    let v = exit.json();

    // count and sequence numbers: consecutive, nothing lost
    assert!(seqs.len() > 300, "only {} frames", seqs.len());
    for w in seqs.windows(2) {
        assert_eq!(w[1], w[0] + 1, "sequence gap");
    }
    assert_eq!(
        device_frames,
        seqs.len() as u64,
        "one device frame per anchor frame"
    );
    // the device clock: no stretch of ticks came faster than the configured rate (a tick is
    // never earlier than its deadline, so only the first one's lateness is slack)
    let lateness_max = Duration::from_secs_f64(v["lateness_us"]["max"].as_f64().unwrap() * 1e-6);
    let paced: Vec<(u64, u64)> = seqs
        .iter()
        .copied()
        .zip(dev_times.iter().copied())
        .collect();
    let device_rate = assert_paced("anchor frames", &paced, RATE_HZ, lateness_max);
    // telemetry counts the ticks of the frames on the wire: its time stamp is one of their
    // device times, and its count includes that tick (tick k has sequence k)
    let mut telemetry_ticks = 0;
    for &(ticks, t) in &telemetry_frames {
        assert!(ticks >= telemetry_ticks, "telemetry ticks fell to {ticks}");
        telemetry_ticks = ticks;
        if t < dev_times[0] {
            continue; // a tick before this test subscribed
        }
        let k = dev_times
            .binary_search(&t)
            .unwrap_or_else(|_| panic!("telemetry time {t} is no anchor frame's device time"));
        assert!(
            seqs[k] + 1 >= ticks,
            "telemetry counts {ticks} ticks at the time of tick {}",
            seqs[k]
        );
    }
    // 10 Hz over a 5 s run: a lower bound that only a supervisor that stopped fails
    assert!(
        telemetry_frames.len() >= 10,
        "telemetry frames: {}",
        telemetry_frames.len()
    );
    // reported, not asserted: the wall-clock-paced rate on this machine
    eprintln!(
        "server: {} frames at {device_rate:.2} Hz on the device clock (configured {RATE_HZ} Hz), \
         lateness max {lateness_max:?}, summary rate {} Hz, overruns {}",
        seqs.len(),
        v["rate_hz"],
        v["overruns"]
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
    for key in [
        "ticks",
        "rate_hz",
        "lateness_us",
        "overruns",
        "max_force_n",
        "faults",
    ] {
        assert!(v.get(key).is_some(), "summary lacks {key}: {v}");
    }
    for key in ["p50", "p99", "p999", "max"] {
        assert!(v["lateness_us"].get(key).is_some(), "lateness lacks {key}");
    }
    assert!(v["max_force_n"].as_f64().unwrap() <= MAX_FORCE_N);
    // every tick on the wire was counted (tick k has sequence k)
    assert!(v["ticks"].as_u64().unwrap() > *seqs.last().unwrap());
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
    let server = spawn_server(&prefix, &[]);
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
    server.signal("-TERM");
    let exit = server.wait(Duration::from_secs(60));
    assert_eq!(
        exit.code, 0,
        "server did not exit cleanly on SIGTERM: {}",
        exit.stderr
    );
    let v = exit.json();
    assert_eq!(v["ramped_to_zero"], serde_json::Value::Bool(true));
    let gone = service::open::<_, AnchorFrame>(&node, &names);
    assert!(
        matches!(gone, Err(ServiceOpenError::NotFound { .. })),
        "{gone:?}"
    );
}

#[test]
fn bad_input_exits_with_code_2_and_a_readable_line() {
    let bin = server_bin();
    let missing = run(
        &bin,
        &[
            "run",
            "--scene",
            "/nonexistent/scene.toml",
            "--prefix",
            &unique_prefix("bad"),
        ],
    );
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("/nonexistent/scene.toml"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one readable line: {err}");
    let rate = run(
        &bin,
        &[
            "run",
            "--rate-hz",
            "50000",
            "--prefix",
            &unique_prefix("bad"),
        ],
    );
    assert_eq!(rate.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&rate.stderr).contains("1..=10000"));
}

#[test]
fn the_shipped_ring_scene_is_served() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/ring.toml");
    let prefix = unique_prefix("scene");
    // the scene presses from t = 0 (1 s press), so 2 s see the probe pushing back
    let out = Command::new(server_bin())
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
