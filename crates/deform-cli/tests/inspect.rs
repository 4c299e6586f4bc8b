//! The inspector subcommands (`topics`, `echo`, `stats`, `record`, `replay`,
//! `export-forces`) against the simulated publisher of the server's topics
//! (`mesh_worker::testing::SimulatedServer`) over real iceoryx2 shared memory. Each test uses
//! its own prefix; waits poll with deadlines; child processes are killed by a guard.
use std::process::Command;
use std::time::{Duration, Instant};

use mesh_worker::scene::ring_snapshot;
use mesh_worker::testing::{SimulatedServer, SimulatedServerParameters};
use serde_json::Value;
use shm_protocol::record::{RecordReader, RecordedAnchors, RecordedSample};
use shm_protocol::{AnchorFrame, ServiceNames, service};
use test_support::{Proc, node, run, stdout_ok, until};

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

fn unique_names() -> ServiceNames {
    test_support::unique_names("inspect", "ring")
}

fn server(names: &ServiceNames) -> (SimulatedServer, usize, usize) {
    let snapshot = ring_snapshot(24, 8).unwrap();
    let (v, a) = (snapshot.positions.len(), snapshot.anchors.len());
    let s =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    (s, v, a)
}

fn ns(names: &ServiceNames) -> [&str; 4] {
    ["--prefix", names.prefix(), "--scene", names.scene()]
}

#[test]
fn topics_json_lists_our_services_with_their_ports() {
    let names = unique_names();
    let (_server, _, _) = server(&names);
    let out = stdout_ok(&run(
        DEFORM,
        &["topics", "--prefix", names.prefix(), "--json"],
    ));
    let rows: Vec<Value> = serde_json::from_str(out.trim()).unwrap();
    let find = |topic: &str| {
        rows.iter()
            .find(|r| r["name"] == format!("{}/ring/{topic}", names.prefix()))
            .unwrap_or_else(|| panic!("{topic} missing from {out}"))
    };
    let anchors = find("anchors");
    assert_eq!(anchors["payload"], "beamskel.AnchorFrame.v1");
    assert_eq!(anchors["publishers"], 1);
    assert_eq!(anchors["subscribers"], 0);
    assert_eq!(anchors["ours"], true);
    assert_eq!(anchors["history"], 1);
    let scene = find("scene");
    assert_eq!(scene["payload"], "beamskel.SceneHeader.v1 + [u8]");
    for t in ["device", "telemetry"] {
        assert_eq!(find(t)["publishers"], 1);
    }
    // every row has the documented keys
    for r in &rows {
        for k in ["name", "payload", "publishers", "subscribers", "ours"] {
            assert!(r.get(k).is_some(), "{r}");
        }
    }
    // no mesh topic without a worker
    assert!(
        !rows
            .iter()
            .any(|r| r["name"] == format!("{}/ring/mesh", names.prefix()))
    );
}

#[test]
fn echo_json_prints_decoded_samples_one_per_line() {
    let names = unique_names();
    let (_server, vertices, anchors) = server(&names);
    let mut args = vec!["echo", "anchors", "--count", "3", "--json"];
    args.extend(ns(&names));
    let out = stdout_ok(&run(DEFORM, &args));
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    let seqs: Vec<u64> = lines
        .iter()
        .map(|l| l["sample"]["header"]["sequence"].as_u64().unwrap())
        .collect();
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{seqs:?}");
    for l in &lines {
        assert_eq!(l["topic"], "anchors");
        let s = &l["sample"];
        assert_eq!(s["anchor_count"].as_u64().unwrap() as usize, anchors);
        assert_eq!(s["displacement"].as_array().unwrap().len(), anchors);
        assert_eq!(s["contacts"].as_array().unwrap().len(), 1);
        assert_eq!(s["contacts"][0]["radius"], 0.004);
        assert!(s["header"]["device_time_ns"].as_u64().unwrap() > 0);
    }
    let mut args = vec!["echo", "scene", "--count", "1", "--json"];
    args.extend(ns(&names));
    let out = stdout_ok(&run(DEFORM, &args));
    let scene: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(
        scene["sample"]["vertices"].as_u64().unwrap() as usize,
        vertices
    );
    assert_eq!(
        scene["sample"]["anchors"].as_u64().unwrap() as usize,
        anchors
    );
    assert_eq!(scene["sample"]["name"], "ring");
    // text mode: one line per sample
    let mut args = vec!["echo", "device", "--count", "2"];
    args.extend(ns(&names));
    let out = stdout_ok(&run(DEFORM, &args));
    assert_eq!(out.lines().count(), 2);
    assert!(out.starts_with("device"), "{out}");
}

#[test]
fn stats_json_measures_rate_latency_and_gaps() {
    let names = unique_names();
    let (server, _, _) = server(&names);
    let mut args = vec!["stats", "anchors", "--seconds", "1", "--json"];
    args.extend(ns(&names));
    let ticks_before = server.ticks();
    let out = stdout_ok(&run(DEFORM, &args));
    let ticks_after = server.ticks();
    let r: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(r["topic"], "anchors");
    let samples = r["samples"].as_u64().unwrap();
    // no more samples than the server sent while stats ran (+ the newest one before it)
    assert!(
        samples <= ticks_after - ticks_before + 1,
        "{samples} samples, {} ticks sent meanwhile: {r}",
        ticks_after - ticks_before
    );
    // a twentieth of 1 s at 1 kHz: only a server or a reader that stopped fails this
    assert!(samples > 50, "{r}");
    // the rate is samples over their receive span, at most the 1 s window (plus a poll):
    // never below (samples - 1) / 1 s by more than a stall at the window's end
    let rate = r["rate_hz"].as_f64().unwrap();
    assert!(
        rate > 0.0 && rate >= 0.5 * (samples - 1) as f64,
        "rate {rate} Hz for {samples} samples in 1 s: {r}"
    );
    for k in ["latency_us", "end_to_end_us", "interarrival_us"] {
        for q in ["p50", "p99", "p999", "max"] {
            assert!(r[k][q].as_u64().is_some(), "{k}.{q} in {r}");
        }
        assert!(r[k]["p50"].as_u64() <= r[k]["max"].as_u64());
    }
    assert!(r["latency_us"]["samples"].as_u64().unwrap() >= samples - 1);
    assert_eq!(r["restarts"], 0);
    // every sequence number in the window was either seen or counted missing (the first may
    // be the history sample, counted for the bookkeeping only)
    let missing = r["missing"].as_u64().unwrap();
    let (first, last) = (
        r["first_sequence"].as_u64().unwrap(),
        r["last_sequence"].as_u64().unwrap(),
    );
    let accounted = samples + missing;
    assert!(
        last - first + 1 == accounted || last - first == accounted,
        "sequences {first}..={last} vs {samples} samples + {missing} missing: {r}"
    );
    eprintln!(
        "stats: {rate:.1} Hz on the wall clock (server 1 kHz), {samples} samples, {missing} missing"
    );
}

/// docs/cli.md: a runtime condition (no such topic, nothing published) exits 1, bad input
/// (a flag, a file) 2; each is one line.
#[test]
fn errors_are_one_line_with_exit_code_1_at_run_time_and_2_for_bad_input() {
    let names = unique_names(); // nothing serves it
    let mut args = vec!["echo", "anchors", "--timeout-s", "0.2"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(
        o.status.code(),
        Some(1),
        "no such topic is a runtime condition"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no such topic"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let o = run(DEFORM, &["stats", "anchors", "--seconds", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(DEFORM, &["replay", "/nonexistent/file.bskrec"]);
    assert_eq!(o.status.code(), Some(2));
    let bogus = std::env::temp_dir().join(format!("not-a-recording-{}", std::process::id()));
    std::fs::write(&bogus, b"plain text").unwrap();
    let o = run(
        DEFORM,
        &["export-forces", bogus.to_str().unwrap(), "-o", "/dev/null"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a beamskel recording"));
    let _ = std::fs::remove_file(&bogus);
    // a live topic that stays quiet: the scene of a server that never calls
    // update_connections would be the real case; here a wrong topic of a live namespace
    let names = unique_names();
    let (_server, _, _) = server(&names);
    let mut args = vec!["echo", "mesh", "--timeout-s", "0.2"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(1), "no worker, no mesh topic");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // a bad namespace is bad input
    let o = run(
        DEFORM,
        &["echo", "anchors", "--prefix", "a b", "--timeout-s", "0.2"],
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn record_replay_is_bit_exact_and_export_forces_writes_csv_and_png() {
    let names = unique_names();
    let dir = std::env::temp_dir().join(format!("inspect-rec-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let file = dir.join("session.mcap");
    let started = Instant::now();
    let anchors = {
        let (_server, _, _) = server(&names);
        let mut args = vec![
            "record",
            "--seconds",
            "2",
            "-o",
            file.to_str().unwrap(),
            "--json",
        ];
        args.extend(ns(&names));
        let out = stdout_ok(&run(DEFORM, &args));
        let summary: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
        // a tenth of 2 s at 1 kHz: only a server or a recorder that stopped fails this
        assert!(
            summary["topics"]["anchors"].as_u64().unwrap() > 200,
            "{summary}"
        );
        assert_eq!(summary["topics"]["scene"], 1, "{summary}");
        // replaying into the namespace the server still serves is a runtime condition: one
        // line with the fix, exit 1 (docs/cli.md)
        let o = run(DEFORM, &["replay", file.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("--prefix"), "{err}");
        summary["topics"]["anchors"].as_u64().unwrap()
    }; // the simulated server stops here
    // too few subscribers within --timeout-s: exit 1
    let lonely = unique_names();
    let o = run(
        DEFORM,
        &[
            "replay",
            file.to_str().unwrap(),
            "--prefix",
            lonely.prefix(),
            "--wait-subscribers",
            "3",
            "--timeout-s",
            "0.2",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("only 0 of 3 subscribers"), "{err}");
    let served_s = started.elapsed().as_secs_f64();
    // what the file holds
    let mut r = RecordReader::open(&file).unwrap();
    assert_eq!(r.header().prefix, names.prefix());
    let mut recorded: Vec<Vec<u8>> = Vec::new();
    let mut topics = std::collections::BTreeSet::new();
    while let Some(e) = r.next_entry().unwrap() {
        topics.insert(e.sample.topic().as_str());
        if let RecordedSample::Anchors(a) = &e.sample {
            recorded.push(bincode::serde::encode_to_vec(a, bincode::config::standard()).unwrap());
        }
    }
    assert_eq!(recorded.len() as u64, anchors);
    assert!(topics.contains("device") && topics.contains("telemetry") && topics.contains("scene"));

    // replay under another prefix; the test subscribes first, replay waits for it
    let replay_names = unique_names();
    let mut cmd = Command::new(DEFORM);
    let _ = cmd
        .args([
            "replay",
            file.to_str().unwrap(),
            "--speed",
            "4",
            "--wait-subscribers",
            "1",
        ])
        .args([
            "--prefix",
            replay_names.prefix(),
            "--linger-s",
            "0.3",
            "--json",
        ]);
    let replay = Proc::spawn("deform replay", cmd);
    let node = node();
    let deadline = Instant::now() + Duration::from_secs(30);
    let svc = until(deadline, "the replay's topics", || {
        service::open::<_, AnchorFrame>(&node, &replay_names).ok()
    });
    let sub = svc.subscriber_builder().create().unwrap();
    let mut replayed: Vec<Vec<u8>> = Vec::new();
    while replayed.len() < recorded.len() {
        assert!(
            Instant::now() < deadline,
            "replayed {} of {} frames",
            replayed.len(),
            recorded.len()
        );
        while let Some(s) = sub.receive().unwrap() {
            let a = RecordedAnchors::from(s.payload());
            replayed.push(bincode::serde::encode_to_vec(&a, bincode::config::standard()).unwrap());
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    let exit = replay.wait(deadline.saturating_duration_since(Instant::now()));
    assert_eq!(exit.code, 0, "{}", exit.stderr);
    assert_eq!(replayed.len(), recorded.len());
    let first_diff = replayed.iter().zip(&recorded).position(|(a, b)| a != b);
    assert_eq!(
        first_diff, None,
        "replayed anchor frames differ from the recording"
    );

    // export-forces: one row per anchor frame, 4 columns per anchor, and a PNG
    let csv = dir.join("forces.csv");
    let png = dir.join("forces.png");
    let o = run(
        DEFORM,
        &[
            "export-forces",
            file.to_str().unwrap(),
            "-o",
            csv.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ],
    );
    stdout_ok(&o);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&head[..4], &["t_s", "sequence", "contact_force_n", "a0_fx"]);
    let na = (head.len() - 3) / 4;
    assert_eq!(head.len(), 3 + 4 * na);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, anchors);
    assert!(
        rows.windows(2).all(|w| w[1][0] >= w[0][0]),
        "time increases"
    );
    // t_s is device time in seconds: no more than the server ran on the wall clock, and no
    // less than its sequence numbers at 1 kHz allow (one period of slack for the first)
    let (t_last, seq_span) = (
        rows.last().unwrap()[0],
        rows.last().unwrap()[1] - rows[0][1],
    );
    assert!(
        t_last <= served_s,
        "{t_last} s of data from a server that ran {served_s:.3} s"
    );
    assert!(
        seq_span / 1000.0 <= t_last + 1e-3 + 1e-9,
        "{seq_span} ticks of a 1 kHz server in {t_last} s"
    );
    eprintln!("record: {anchors} anchor frames over {t_last:.3} s of device time (2 s asked)");
    // |F| column = norm of the components (simulated: fx only, = 0.1 k d (j+1))
    for r in &rows {
        let n = (r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt();
        assert!((r[6] - n).abs() <= 1e-12 * n.max(1.0));
    }
    assert!(
        rows.iter().any(|r| r[2] > 0.1),
        "the press shows in the contact force"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}
