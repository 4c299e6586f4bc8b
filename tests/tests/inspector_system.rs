//! The `deform` inspector against the real haptic server (simulated PHANTOM): `topics`,
//! `echo` and `stats` read the running server and their JSON holds the expected fields and
//! values; a two-second recording replays bit for bit, and a mesh worker follows the replay.
//!
//! Binaries are found (and built once if missing) by `system_tests::workspace_binary`.
use std::time::{Duration, Instant};

use serde_json::Value;
use shm_protocol::record::{RecordReader, RecordedAnchors, RecordedSample};
use shm_protocol::service;
use shm_protocol::{AnchorFrame, ServiceNames};
use system_tests::{RATE_HZ, deform_bin, rest_positions, spawn_deform, spawn_server, spawn_worker};
use test_support::{node, run, stdout_ok, unique_prefix, until};

#[test]
fn topics_echo_and_stats_read_the_running_server() {
    let prefix = unique_prefix("insp");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let mut server = spawn_server(&prefix, &["--duration-s", "30"]);
    let node = node();
    let rest = rest_positions(&node, &names);
    let ns = ["--prefix", prefix.as_str(), "--scene", "ring"];
    let deform = deform_bin();

    // the server's threads create their publishers after the scene is published: list the
    // topics until the four the server publishes have one
    let (out, rows) = until(
        Instant::now() + Duration::from_secs(30),
        "a publisher on each server topic",
        || {
            let out = stdout_ok(&run(&deform, &["topics", "--prefix", &prefix, "--json"]));
            let rows: Vec<Value> = serde_json::from_str(out.trim()).unwrap();
            let published = |t: &str| {
                rows.iter().any(|r| {
                    r["name"] == format!("{prefix}/ring/{t}")
                        && r["publishers"].as_u64().unwrap_or(0) >= 1
                })
            };
            // the scene row names the tier once the snapshot is readable
            let tier_shown = rows
                .iter()
                .any(|r| r["name"] == format!("{prefix}/ring/scene") && !r["tier"].is_null());
            (["anchors", "device", "telemetry", "scene"]
                .iter()
                .all(|t| published(t))
                && tier_shown)
                .then_some((out, rows))
        },
    );
    let row = |t: &str| {
        rows.iter()
            .find(|r| r["name"] == format!("{prefix}/ring/{t}"))
            .unwrap_or_else(|| panic!("no {t} in {out}"))
            .clone()
    };
    for (t, payload) in [
        ("anchors", "beamskel.AnchorFrame.v1"),
        ("device", "beamskel.DeviceFrame.v1"),
        ("telemetry", "beamskel.TelemetryFrame.v1"),
        ("scene", "beamskel.SceneHeader.v1 + [u8]"),
        ("mesh", "beamskel.MeshHeader.v1 + [f32]"),
    ] {
        let r = row(t);
        assert_eq!(r["payload"], payload, "{r}");
        assert_eq!(r["ours"], true);
        assert_eq!(r["history"], 1);
    }
    for t in ["anchors", "device", "telemetry", "scene"] {
        assert!(
            row(t)["publishers"].as_u64().unwrap() >= 1,
            "{t} has no publisher"
        );
    }
    assert_eq!(row("mesh")["publishers"], 0, "no worker runs");
    // the scene topic names the tier the server runs (the built-in scene's default); the others
    // carry none
    assert_eq!(row("scene")["tier"], "skeleton", "{out}");
    assert!(row("anchors")["tier"].is_null(), "{out}");

    let mut args = vec!["echo", "anchors", "--count", "5", "--json"];
    args.extend(ns);
    let out = stdout_ok(&run(&deform, &args));
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 5);
    let seqs: Vec<u64> = lines
        .iter()
        .map(|l| l["sample"]["header"]["sequence"].as_u64().unwrap())
        .collect();
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{seqs:?}");
    let na = lines[0]["sample"]["anchor_count"].as_u64().unwrap() as usize;
    assert!(na > 0);
    assert_eq!(
        lines[0]["sample"]["displacement"].as_array().unwrap().len(),
        na
    );

    let mut args = vec!["echo", "scene", "--count", "1", "--json"];
    args.extend(ns);
    let scene: Value = serde_json::from_str(stdout_ok(&run(&deform, &args)).trim()).unwrap();
    assert_eq!(
        scene["sample"]["vertices"].as_u64().unwrap() as usize,
        rest.len()
    );
    assert_eq!(scene["sample"]["anchors"].as_u64().unwrap() as usize, na);
    // the snapshot names the model tier the server runs (the built-in scene's default)
    let tier = scene["sample"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p[0] == "model_tier")
        .map(|p| p[1].as_str().unwrap().to_string());
    assert_eq!(tier.as_deref(), Some("skeleton"), "{}", scene["sample"]);

    let mut args = vec!["echo", "telemetry", "--count", "1", "--json"];
    args.extend(ns);
    let tele: Value = serde_json::from_str(stdout_ok(&run(&deform, &args)).trim()).unwrap();
    assert_eq!(
        tele["sample"]["rate_hz"].as_f64().unwrap(),
        RATE_HZ.parse::<f64>().unwrap()
    );

    let mut args = vec!["stats", "anchors", "--seconds", "2", "--json"];
    args.extend(ns);
    let out = stdout_ok(&run(&deform, &args));
    let s: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    // counts: every sequence number in the window was either seen or counted missing (the
    // first may be the history sample, counted for the bookkeeping only)
    let samples = s["samples"].as_u64().unwrap();
    let (first, last) = (
        s["first_sequence"].as_u64().unwrap(),
        s["last_sequence"].as_u64().unwrap(),
    );
    let missing = s["missing"].as_u64().unwrap();
    let accounted = samples + missing;
    assert!(
        last - first + 1 == accounted || last - first == accounted,
        "sequences {first}..={last} vs {samples} samples + {missing} missing: {s}"
    );
    assert_eq!(s["restarts"], 0);
    // the rate is samples over their receive span, which is at most the 2 s window (plus a
    // poll): never below (samples - 1) / 2 s by more than a stall at the window's end
    let rate = s["rate_hz"].as_f64().unwrap();
    assert!(
        rate > 0.0 && rate * 2.0 >= 0.5 * (samples - 1) as f64,
        "rate {rate} Hz for {samples} samples in 2 s: {s}"
    );
    // a tenth of 2 s at the configured rate: only a server or a reader that stopped fails
    let nominal: f64 = RATE_HZ.parse().unwrap();
    assert!(samples as f64 > 0.2 * nominal, "{s}");
    for k in ["latency_us", "end_to_end_us", "interarrival_us"] {
        assert!(
            s[k]["p50"].as_u64().unwrap() <= s[k]["p999"].as_u64().unwrap(),
            "{s}"
        );
        assert!(
            s[k]["p999"].as_u64().unwrap() <= s[k]["max"].as_u64().unwrap(),
            "{s}"
        );
    }
    eprintln!("deform stats anchors against the server: {s}");
    server.assert_running();
    server.signal("-TERM");
    let (code, _) = server.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
}

#[test]
fn a_recorded_session_replays_bit_for_bit_and_the_worker_follows_the_replay() {
    let prefix = unique_prefix("rec");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let server = spawn_server(&prefix, &["--duration-s", "30"]);
    let node = node();
    let rest = rest_positions(&node, &names);
    let deform = deform_bin();
    let dir = std::env::temp_dir().join(format!("systest-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{prefix}.bskrec"));
    let out = stdout_ok(&run(
        &deform,
        &[
            "record",
            "--seconds",
            "2",
            "-o",
            file.to_str().unwrap(),
            "--prefix",
            &prefix,
            "--json",
        ],
    ));
    let summary: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    // a tenth of 2 s at the configured rate: only a server or a recorder that stopped fails
    assert!(
        summary["topics"]["anchors"].as_u64().unwrap() > 100,
        "{summary}"
    );
    server.signal("-TERM");
    let (code, _) = server.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);

    let mut reader = RecordReader::open(&file).unwrap();
    let mut recorded = Vec::new();
    let mut pressed = false;
    while let Some(e) = reader.next_entry().unwrap() {
        if let RecordedSample::Anchors(a) = e.sample {
            pressed |= a.contact_count > 0;
            recorded.push(bincode::serde::encode_to_vec(&a, bincode::config::standard()).unwrap());
        }
    }
    assert_eq!(
        recorded.len() as u64,
        summary["topics"]["anchors"].as_u64().unwrap()
    );

    // Replay under a fresh prefix to this test's subscriber and a mesh worker.
    let replay_prefix = unique_prefix("replay");
    let replay_names = ServiceNames::new(&replay_prefix, "ring").unwrap();
    let worker = spawn_worker(&replay_prefix, &["--fps", "30"]);
    let replay = spawn_deform(&[
        "replay",
        file.to_str().unwrap(),
        "--prefix",
        &replay_prefix,
        "--wait-subscribers",
        "2",
        "--timeout-s",
        "60",
        "--linger-s",
        "1",
    ]);
    let deadline = Instant::now() + Duration::from_secs(60);
    let svc = until(deadline, "the replayed anchors topic", || {
        service::open::<_, AnchorFrame>(&node, &replay_names).ok()
    });
    let sub = svc.subscriber_builder().create().unwrap();
    let mut replayed = Vec::new();
    // the worker creates the mesh topic when it goes live (during the replay's lead-in)
    let mut mesh = None;
    let mut meshes = 0usize;
    while replayed.len() < recorded.len() {
        if mesh.is_none() {
            mesh = service::open_mesh(&node, &replay_names)
                .ok()
                .map(|m| (m.subscriber_builder().create().unwrap(), m));
        }
        if let Some((m, _)) = &mesh {
            while let Some(x) = m.receive().unwrap() {
                assert_eq!(x.user_header().vertex_count as usize, rest.len());
                meshes += 1;
            }
        }
        assert!(
            Instant::now() < deadline,
            "{} of {} frames replayed:\n{}",
            replayed.len(),
            recorded.len(),
            replay.log()
        );
        while let Some(s) = sub.receive().unwrap() {
            let a = RecordedAnchors::from(s.payload());
            replayed.push(bincode::serde::encode_to_vec(&a, bincode::config::standard()).unwrap());
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    assert_eq!(replayed.len(), recorded.len());
    let first_diff = replayed.iter().zip(&recorded).position(|(a, b)| a != b);
    assert_eq!(
        first_diff, None,
        "a replayed frame differs from the recorded one"
    );
    // the worker rebuilt the scene from the replayed snapshot and followed the replay
    // (2 s at 30 fps: about 60 meshes)
    assert!(
        meshes >= 10,
        "only {meshes} meshes during the replay:\n{}",
        worker.log()
    );
    eprintln!("{meshes} meshes during the replay (the recording holds a press: {pressed})");
    let code = replay.wait(Duration::from_secs(60)).code;
    assert_eq!(code, 0);
    worker.signal("-TERM");
    let (code, v) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
    assert!(v["frames"].as_u64().unwrap() >= 5, "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}
