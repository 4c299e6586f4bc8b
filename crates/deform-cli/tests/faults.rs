//! Readers against what breaks them (issue 12): a recorder stopped by SIGINT, SIGTERM or
//! SIGKILL, recordings with cut, invalid, out-of-order or absurd entries, wrong-layout and
//! hostile samples on the wire, and absurd flag values. Real binary, real shared memory,
//! unique prefixes; every wait polls a condition with a deadline.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::port::update_connections::UpdateConnections;
use mesh_worker::scene::ring_snapshot;
use mesh_worker::testing::{SimulatedServer, SimulatedServerParameters};
use serde_json::Value;
use shm_protocol::record::{
    RecordEntry, RecordFormat, RecordHeader, RecordReader, RecordWriter, RecordedAnchors,
    RecordedSample,
};
use shm_protocol::{AnchorFrame, Header, SceneHeader, ServiceNames, service};
use test_support::{Proc, monotonic_ns, run, wait_for};

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

fn names() -> ServiceNames {
    test_support::unique_names("faults", "ring")
}

fn ns(names: &ServiceNames) -> [&str; 4] {
    ["--prefix", names.prefix(), "--scene", names.scene()]
}

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "deform-faults-{tag}-{}-{}",
        std::process::id(),
        monotonic_ns()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Anchor frames readable from a recording being written (its complete chunks so far).
fn anchors_readable(file: &Path) -> usize {
    let Ok(mut r) = RecordReader::open(file) else {
        return 0;
    };
    let mut n = 0;
    while let Ok(Some(e)) = r.next_entry() {
        n += usize::from(matches!(e.sample, RecordedSample::Anchors(_)));
    }
    n
}

/// Every entry of a recording; panics on any read error or a truncation.
fn read_complete(file: &Path) -> Vec<RecordEntry> {
    let mut r = RecordReader::open(file).unwrap();
    let mut out = Vec::new();
    while let Some(e) = r.next_entry().unwrap() {
        out.push(e);
    }
    assert_eq!(r.truncation(), None, "{} is cut", file.display());
    out
}

/// `deform record` without --seconds, stopped by `sig` once it has written a good part of a
/// second of samples: exit 0, a summary, and a file that reads back completely with exactly
/// the entries the summary counts, the anchor frames in order.
fn record_until(sig: &str) {
    let names = names();
    let snapshot = ring_snapshot(24, 8).unwrap();
    let _server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let d = dir("sig");
    let file = d.join("session.mcap");
    let mut cmd = Command::new(DEFORM);
    let _ = cmd
        .args(["record", "-o", file.to_str().unwrap(), "--json"])
        .args(ns(&names));
    let rec = Proc::spawn("deform record", cmd);
    wait_for("the recorder to start", Duration::from_secs(30), || {
        rec.has("deform record: recording")
    });
    // 60 anchor frames in complete chunks (a chunk is finished every 100 ms)
    wait_for(
        "60 anchor frames readable from the recording",
        Duration::from_secs(30),
        || anchors_readable(&file) >= 60,
    );
    rec.signal(sig);
    let exit = rec.wait(Duration::from_secs(30));
    assert_eq!(exit.code, 0, "{sig}: {}", exit.stderr);
    let summary = exit.json();
    assert_eq!(summary["stopped"], "signal", "{summary}");
    let entries = read_complete(&file);
    assert_eq!(
        entries.len() as u64,
        summary["samples"].as_u64().unwrap(),
        "{sig}: the file holds every sample the recorder counted: {summary}"
    );
    let seqs: Vec<u64> = entries
        .iter()
        .filter_map(|e| match &e.sample {
            RecordedSample::Anchors(a) => Some(a.header.sequence),
            _ => None,
        })
        .collect();
    assert_eq!(
        seqs.len() as u64,
        summary["topics"]["anchors"].as_u64().unwrap()
    );
    assert!(seqs.len() > 20, "{sig}: {} anchor frames", seqs.len());
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{sig}: in order");
    // every reader accepts it, with nothing to report
    let o = run(
        DEFORM,
        &[
            "export-forces",
            file.to_str().unwrap(),
            "-o",
            d.join("f.csv").to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("ends "), "{}", stderr(&o));
    assert_eq!(
        RecordReader::open(&file).unwrap().format(),
        RecordFormat::Mcap
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn record_stopped_by_sigint_leaves_a_complete_file() {
    record_until("-INT");
}

#[test]
fn record_stopped_by_sigterm_leaves_a_complete_file() {
    record_until("-TERM");
}

/// SIGKILL cannot be caught: the MCAP file has no summary and may end inside a chunk. Every
/// reader then uses the complete chunks and says so once.
#[test]
fn a_recording_cut_by_sigkill_is_read_up_to_its_last_complete_entry() {
    let names = names();
    let snapshot = ring_snapshot(24, 8).unwrap();
    let _server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let d = dir("kill");
    let file = d.join("session.mcap");
    let mut cmd = Command::new(DEFORM);
    let _ = cmd
        .args(["record", "-o", file.to_str().unwrap()])
        .args(ns(&names));
    let rec = Proc::spawn("deform record", cmd);
    wait_for(
        "30 anchor frames readable from the recording",
        Duration::from_secs(30),
        || anchors_readable(&file) >= 30,
    );
    rec.signal("-KILL");
    assert_eq!(rec.wait_killed(), None);
    let mut r = RecordReader::open(&file).unwrap();
    let mut anchors = 0;
    while let Some(e) = r.next_entry().unwrap() {
        anchors += u64::from(matches!(e.sample, RecordedSample::Anchors(_)));
    }
    assert!(anchors > 10, "{anchors}");
    // a killed recorder never writes the summary
    assert!(
        r.truncation().is_some(),
        "a SIGKILLed MCAP file has no summary"
    );
    let csv = d.join("f.csv");
    let o = run(
        DEFORM,
        &[
            "export-forces",
            file.to_str().unwrap(),
            "-o",
            csv.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let notes = stderr(&o).matches("ends without its summary").count();
    assert_eq!(notes, 1, "{}", stderr(&o));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert_eq!(rows as u64, anchors);
    let _ = std::fs::remove_dir_all(&d);
}

fn anchors_entry(seq: u64, received_ns: u64, force: f64) -> RecordEntry {
    let mut f = AnchorFrame {
        anchor_count: 4,
        contact_count: 1,
        ..AnchorFrame::default()
    };
    f.header.sequence = seq;
    f.header.device_time_ns = 1_000_000 * (seq + 1);
    for j in 0..4 {
        f.force[j] = [force * (j as f64 + 1.0), 0.0, 0.0];
    }
    f.contacts[0].force = [force, 0.0, 0.0];
    RecordEntry {
        received_ns,
        sample: RecordedSample::Anchors((&f).into()),
    }
}

fn write_recording(file: &Path, entries: &[RecordEntry]) {
    let mut w = RecordWriter::create(file, &RecordHeader::new("p", "ring", 1)).unwrap();
    for e in entries {
        w.write(e).unwrap();
    }
    w.flush().unwrap();
}

/// A cut file given to `replay` and `export-forces`: the complete entries, one note each.
#[test]
fn readers_report_a_cut_once_and_use_the_rest() {
    let d = dir("cut");
    let file = d.join("cut.bskrec");
    let entries: Vec<RecordEntry> = (0..20)
        .map(|i| anchors_entry(i, 1_000_000 * i, 1.0))
        .collect();
    write_recording(&file, &entries);
    let len = std::fs::metadata(&file).unwrap().len();
    let f = std::fs::OpenOptions::new().write(true).open(&file).unwrap();
    f.set_len(len - 100).unwrap();
    drop(f);
    let csv = d.join("f.csv");
    let o = run(
        DEFORM,
        &[
            "export-forces",
            file.to_str().unwrap(),
            "-o",
            csv.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("ends inside entry 19").count(),
        1,
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        1 + 19
    );
    let names = names();
    let o = run(
        DEFORM,
        &[
            "replay",
            file.to_str().unwrap(),
            "--prefix",
            names.prefix(),
            "--speed",
            "0",
            "--lead-s",
            "0",
            "--linger-s",
            "0",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("ends inside entry 19").count(),
        1,
        "{}",
        stderr(&o)
    );
    let v: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert_eq!(v["sent"], 19);
    let _ = std::fs::remove_dir_all(&d);
}

/// Times that go back and a gap of 30 years: the replay neither panics nor sleeps; both are
/// counted and said once.
#[test]
fn replay_clamps_out_of_order_and_huge_gaps() {
    let d = dir("time");
    let file = d.join("time.bskrec");
    let year = 365 * 24 * 3600 * 1_000_000_000u64;
    write_recording(
        &file,
        &[
            anchors_entry(0, 5_000_000_000, 1.0),
            anchors_entry(1, 1_000, 1.0), // goes back
            anchors_entry(2, 30 * year, 1.0),
            anchors_entry(3, 30 * year + 1_000_000, 1.0),
            anchors_entry(4, u64::MAX, 1.0),
        ],
    );
    let names = names();
    let mut cmd = Command::new(DEFORM);
    let _ = cmd.args([
        "replay",
        file.to_str().unwrap(),
        "--prefix",
        names.prefix(),
        "--lead-s",
        "0",
        "--linger-s",
        "0",
        "--max-gap-s",
        "0.05",
        "--json",
    ]);
    let exit = Proc::spawn("deform replay", cmd).wait(Duration::from_secs(60));
    assert_eq!(exit.code, 0, "{}", exit.stderr);
    assert_eq!(exit.json()["sent"], 5);
    assert_eq!(
        exit.stderr
            .matches("received before the one ahead of it")
            .count(),
        1,
        "{}",
        exit.stderr
    );
    assert!(
        exit.stderr
            .contains("2 gaps longer than --max-gap-s 0.05 s"),
        "{}",
        exit.stderr
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Forces of 1e200 N and NaN, and a frame of 200 000 anchors: the CSV keeps the plausible
/// data, the plot is drawn (in bounded time), the invalid frame is skipped, each said once.
#[test]
fn export_forces_limits_absurd_forces_and_oversized_frames() {
    let d = dir("forces");
    let file = d.join("forces.bskrec");
    let mut huge = RecordedAnchors::from(&AnchorFrame::default());
    huge.anchor_count = 200_000;
    huge.force = vec![[1.0, 0.0, 0.0]; 200_000];
    let mut entries = vec![
        anchors_entry(0, 0, 1.0),
        anchors_entry(1, 1_000_000, 1e200),
        anchors_entry(2, 2_000_000, f64::NAN),
        RecordEntry {
            received_ns: 3_000_000,
            sample: RecordedSample::Anchors(huge),
        },
    ];
    entries.extend((3..10).map(|i| anchors_entry(i, 1_000_000 * (i + 1), 2.0)));
    write_recording(&file, &entries);
    let (csv, png) = (d.join("f.csv"), d.join("f.png"));
    let mut cmd = Command::new(DEFORM);
    let _ = cmd.args([
        "export-forces",
        file.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    let exit = Proc::spawn("deform export-forces", cmd).wait(Duration::from_secs(120));
    assert_eq!(exit.code, 0, "{}", exit.stderr);
    assert!(
        exit.stderr.contains("skipped 1 invalid entry (first: entry 3 of the recording is invalid: anchor_count holds 200000 items, at most 64 allowed)"),
        "{}",
        exit.stderr
    );
    assert!(
        exit.stderr
            .contains("2 frame(s) carry non-finite forces or forces above 1e6 N"),
        "{}",
        exit.stderr
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let head = text.lines().next().unwrap();
    assert_eq!(head.split(',').count(), 3 + 4 * 4, "{head}");
    assert_eq!(text.lines().count(), 1 + 10);
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&d);
}

/// A publisher of `anchors` whose every 10th frame has another layout hash (or, with
/// `out_of_range`, a 1e300 m displacement), and of a `scene` whose blob's name claims 2^40
/// bytes (with a matching hash).
struct FaultyPublisher {
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl FaultyPublisher {
    fn start(names: &ServiceNames) -> Self {
        Self::start_with(names, false)
    }

    fn start_with(names: &ServiceNames, out_of_range: bool) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = std::sync::mpsc::channel();
        let (names, s2) = (names.clone(), stop.clone());
        let handle = std::thread::spawn(move || {
            let node = test_support::node();
            let anchors = service::create::<_, AnchorFrame>(&node, &names).unwrap();
            let scene = service::create_scene(&node, &names).unwrap();
            let (blob, _) = ring_snapshot(8, 4).unwrap().encode().unwrap();
            // snapshot_version (1 byte), then the name's length: claim 2^40
            let mut bad = blob[..1].to_vec();
            bad.extend(bincode::encode_to_vec(1u64 << 40, bincode::config::standard()).unwrap());
            bad.extend(&blob[2..]);
            let hash = shm_protocol::scene::blob_hash(&bad);
            let scene_pub = scene
                .publisher_builder()
                .initial_max_slice_len(bad.len())
                .create()
                .unwrap();
            let mut s = scene_pub.loan_slice_uninit(bad.len()).unwrap();
            *s.user_header_mut() = SceneHeader {
                header: Header::for_payload::<SceneHeader>(hash),
                blob_len: bad.len() as u64,
            };
            s.write_from_slice(&bad).send().unwrap();
            let publ = anchors.publisher_builder().create().unwrap();
            tx.send(()).unwrap();
            let mut seq = 0u64;
            while !s2.load(Ordering::Relaxed) {
                let mut f = AnchorFrame {
                    header: Header::for_payload::<AnchorFrame>(hash),
                    anchor_count: 2,
                    ..AnchorFrame::default()
                };
                f.header.sequence = seq;
                f.header.device_time_ns = monotonic_ns();
                f.header.publish_time_ns = monotonic_ns();
                if seq % 10 == 5 && out_of_range {
                    f.displacement[1] = [0.0, 1e300, 0.0];
                } else if seq % 10 == 5 {
                    f.header.layout_hash ^= 1;
                }
                publ.send_copy(f).unwrap();
                if seq.is_multiple_of(10) {
                    let _ = scene_pub.update_connections();
                }
                seq += 1;
                std::thread::sleep(Duration::from_millis(1)); // the publisher's pace
            }
        });
        rx.recv_timeout(Duration::from_secs(30)).unwrap();
        Self {
            stop,
            handle: Some(handle),
        }
    }
}

impl Drop for FaultyPublisher {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

#[test]
fn one_wrong_layout_sample_does_not_end_echo_stats_or_record() {
    let names = names();
    let _p = FaultyPublisher::start(&names);
    // echo: 40 good samples, the bad ones among them skipped, said once
    let mut args = vec!["echo", "anchors", "--count", "40", "--json"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 40);
    for l in out.lines() {
        let v: Value = serde_json::from_str(l).unwrap();
        assert_ne!(
            v["sample"]["header"]["sequence"].as_u64().unwrap() % 10,
            5,
            "{l}"
        );
    }
    let err = stderr(&o);
    assert_eq!(err.matches("skipping a sample on").count(), 1, "{err}");
    assert!(err.contains("layout"), "{err}");
    // stats: runs its second, counts the rejects
    let mut args = vec!["stats", "anchors", "--seconds", "0.5", "--json"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert!(v["rejected_samples"].as_u64().unwrap() >= 1, "{v}");
    assert!(v["samples"].as_u64().unwrap() >= 1, "{v}");
    // record: the file holds only good samples
    let d = dir("layout");
    let file = d.join("r.mcap");
    let mut args = vec![
        "record",
        "--seconds",
        "0.5",
        "--topics",
        "anchors",
        "-o",
        file.to_str().unwrap(),
        "--json",
    ];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert!(v["rejected"].as_u64().unwrap() >= 1, "{v}");
    let entries = read_complete(&file);
    assert_eq!(entries.len() as u64, v["samples"].as_u64().unwrap());
    assert!(entries.iter().all(|e| match &e.sample {
        RecordedSample::Anchors(a) => a.header.sequence % 10 != 5,
        _ => false,
    }));
    let _ = std::fs::remove_dir_all(&d);
}

/// Frames with a value out of its physical range (`shm_protocol::range`) are skipped by the
/// inspectors, counted and said once: `echo` prints only the valid ones, `stats` counts the
/// rejects.
#[test]
fn out_of_range_frames_are_skipped_counted_and_said_once() {
    let names = names();
    let _p = FaultyPublisher::start_with(&names, true);
    let mut args = vec!["echo", "anchors", "--count", "40", "--json"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 40);
    for l in out.lines() {
        let v: Value = serde_json::from_str(l).unwrap();
        assert_ne!(
            v["sample"]["header"]["sequence"].as_u64().unwrap() % 10,
            5,
            "an out-of-range frame was printed: {l}"
        );
    }
    let err = stderr(&o);
    assert_eq!(err.matches("skipping a sample on").count(), 1, "{err}");
    assert!(err.contains("out of range: displacement[1]"), "{err}");
    let mut args = vec!["stats", "anchors", "--seconds", "0.5", "--json"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert!(v["rejected_samples"].as_u64().unwrap() >= 1, "{v}");
}

#[test]
fn a_scene_sample_claiming_a_huge_length_is_reported_not_allocated() {
    let names = names();
    let _p = FaultyPublisher::start(&names);
    let mut args = vec!["echo", "scene", "--count", "1", "--json"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    let e = v["sample"]["error"].as_str().unwrap_or_default();
    assert!(e.contains("LimitExceeded"), "{v}");
}

/// Every seconds, rate and speed flag: absurd, non-finite or negative values are one line on
/// stderr naming the flag, exit code 2, before anything runs.
#[test]
fn absurd_seconds_rate_and_speed_flags_exit_2_with_one_line() {
    let cases: &[(&[&str], &str)] = &[
        (&["replay", "x.bskrec", "--speed", "1e-300"], "--speed"),
        (&["replay", "x.bskrec", "--speed=-1"], "--speed"),
        (&["replay", "x.bskrec", "--lead-s", "1e300"], "--lead-s"),
        (&["replay", "x.bskrec", "--lead-s", "nan"], "--lead-s"),
        (&["replay", "x.bskrec", "--linger-s", "inf"], "--linger-s"),
        (&["replay", "x.bskrec", "--timeout-s=-3"], "--timeout-s"),
        (&["replay", "x.bskrec", "--max-gap-s", "1e7"], "--max-gap-s"),
        // --seconds is the old spelling of --duration-s (a hidden alias): clap names the new one
        (&["record", "-o", "x", "--seconds", "1e300"], "--duration-s"),
        (&["record", "-o", "x", "--duration-s", "0"], "--duration-s"),
        (&["stats", "anchors", "--seconds", "NaN"], "--duration-s"),
        (&["stats", "anchors", "--timeout-s", "1e300"], "--timeout-s"),
        (
            &["stats", "anchors", "--poll-us", "18446744073709551615"],
            "--poll-us",
        ),
        (&["echo", "anchors", "--timeout-s", "1e300"], "--timeout-s"),
        (
            &["scene", "run", "s.toml", "--duration-s", "1e300"],
            "--duration-s",
        ),
        (
            &["scene", "run", "s.toml", "--rows-per-s", "0"],
            "--rows-per-s",
        ),
        (
            &["scene", "figures", "s.toml", "--times", "0,1e300"],
            "--times",
        ),
    ];
    for (args, flag) in cases {
        let o = run(DEFORM, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    // the accepted edges still parse (and then fail for the missing file, exit 2)
    let o = run(DEFORM, &["replay", "/nonexistent.bskrec", "--speed", "0"]);
    assert!(stderr(&o).contains("nonexistent"), "{}", stderr(&o));
}

/// A scene file or a scene's mesh that is a FIFO, `/dev/zero` or too large: one line, exit 2,
/// at once (the FIFO used to hang the loader, `/dev/zero` to read without end).
#[test]
fn scene_and_mesh_files_that_are_not_regular_or_too_large_exit_2_at_once() {
    let d = dir("files");
    let fifo = d.join("mesh.obj");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
    );
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    std::fs::write(d.join("big.toml"), vec![b'#'; 2 * 1024 * 1024]).unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/ellipsoid.toml"),
    )
    .unwrap();
    let object = "kind = \"ellipsoid\"\nsemi_axes_m = [0.060, 0.060, 0.040]";
    assert!(base.contains(object));
    let scene = |mesh: &str| base.replace(object, &format!("kind = \"mesh\"\npath = \"{mesh}\""));
    std::fs::write(d.join("fifo.toml"), scene("mesh.obj")).unwrap();
    std::fs::write(d.join("zero.toml"), scene("zero.obj")).unwrap();
    let fifo_scene = d.join("scene-fifo.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo_scene)
            .status()
            .is_ok_and(|s| s.success())
    );
    let cases = [
        ("fifo.toml", "not a regular file"),
        ("zero.toml", "not a regular file"),
        ("scene-fifo.toml", "not a regular file"),
        ("big.toml", "larger than 1048576 bytes"),
    ];
    for (file, needle) in cases {
        let mut cmd = Command::new(DEFORM);
        let _ = cmd.args(["scene", "check", d.join(file).to_str().unwrap()]);
        let exit = Proc::spawn("deform scene check", cmd).wait(Duration::from_secs(60));
        assert_eq!(exit.code, 2, "{file}: {}", exit.stderr);
        assert_eq!(
            exit.stderr.trim().lines().count(),
            1,
            "{file}: {}",
            exit.stderr
        );
        assert!(exit.stderr.contains(needle), "{file}: {}", exit.stderr);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A full disk (`/dev/full`): `record` stops with one line naming the cause once, exit 1, and
/// the fix.
#[test]
fn record_on_a_full_disk_stops_with_one_line() {
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full on this machine; nothing to check");
        return;
    }
    let names = names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let _server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let mut cmd = Command::new(DEFORM);
    let _ = cmd
        .args(["record", "--seconds", "30", "-o", "/dev/full"])
        .args(ns(&names));
    let exit = Proc::spawn("deform record", cmd).wait(Duration::from_secs(60));
    assert_eq!(exit.code, 1, "{}", exit.stderr);
    let last = exit.stderr.lines().last().unwrap_or_default();
    assert!(last.contains("No space left on device"), "{}", exit.stderr);
    assert_eq!(
        exit.stderr
            .lines()
            .filter(|l| l.starts_with("deform:"))
            .count(),
        1,
        "{}",
        exit.stderr
    );
    assert_eq!(
        last.matches("No space left").count(),
        1,
        "the cause once: {last}"
    );
    // the MCAP header goes out at creation, so /dev/full refuses it there; a disk that fills
    // up later ends the recording with "the file holds every chunk written before (readers
    // use them ...)"
    assert!(
        last.contains("check the path and the free space")
            || last.contains("every chunk written before (readers use them"),
        "{last}"
    );
}

/// Every subscriber slot taken by readers that never read: `echo`, `stats` and `record` say
/// once that they wait for a slot and go on when one frees; after their wait (`--timeout-s`
/// for `echo` and `stats`) one line with the fix, exit 1 (a runtime condition, docs/cli.md).
/// The server is undisturbed.
#[test]
fn taken_subscriber_slots_make_the_inspectors_wait_then_one_line_with_the_fix() {
    let names = names();
    let snapshot = ring_snapshot(16, 6).unwrap();
    let server =
        SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot)).unwrap();
    let node = test_support::node();
    let svc = service::open::<_, AnchorFrame>(&node, &names).unwrap();
    let mut idle = Vec::new();
    while let Ok(s) = svc.subscriber_builder().create() {
        idle.push(s);
        assert!(idle.len() <= 64, "no subscriber limit");
    }
    // a short wait: one note that it waits, then one line with the fix, exit 1
    let mut args = vec!["echo", "anchors", "--count", "1", "--timeout-s", "0.3"];
    args.extend(ns(&names));
    let o = run(DEFORM, &args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.trim().lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(lines[0].contains("waiting up to 0.3 s"), "{err}");
    assert!(
        lines[1].contains("every subscriber slot") && lines[1].contains("try again"),
        "{err}"
    );
    let ticks = server.ticks();
    wait_for("the server to go on", Duration::from_secs(30), || {
        server.ticks() > ticks + 10
    });
    // `echo`, `stats` and `record` started while every slot is taken wait for one: a slot
    // freed during the wait lets each of them go on and end normally
    let file = dir("slots").join("waited.mcap");
    let file_arg = file.to_str().unwrap().to_owned();
    let waiting = [
        vec!["echo", "anchors", "--count", "1", "--timeout-s", "60"],
        vec!["stats", "anchors", "--seconds", "0.2", "--timeout-s", "60"],
        vec![
            "record",
            "-o",
            file_arg.as_str(),
            "--topics",
            "anchors",
            "--seconds",
            "0.3",
        ],
    ];
    for w in waiting {
        let mut cmd = Command::new(DEFORM);
        let _ = cmd.args(&w).args(ns(&names));
        let mut p = Proc::spawn(w[0], cmd);
        wait_for(
            "the reader to say it waits",
            Duration::from_secs(30),
            || p.has("waiting up to"),
        );
        p.assert_running();
        let freed = idle.pop();
        drop(freed);
        let e = p.wait(Duration::from_secs(60));
        assert_eq!(e.code, 0, "{}: {}", w[0], e.stderr);
        assert!(!e.stderr.contains("try again"), "{}: {}", w[0], e.stderr);
        // the slot it took is free again once it ended: take it back for the next one
        wait_for(
            "the slot to be free again",
            Duration::from_secs(30),
            || match svc.subscriber_builder().create() {
                Ok(s) => {
                    idle.push(s);
                    true
                }
                Err(_) => false,
            },
        );
    }
    assert!(anchors_readable(&file) > 0, "record wrote what it read");
    drop(idle.pop());
    let o = run(DEFORM, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
