//! Recordings in MCAP (issue 14, item 4) as other tools see them: a `deform record` file read
//! by the `mcap` Python package from PyPI (channel list, message counts, the raw channels
//! decoded by `mcap-ros1-support` into the same numbers this crate reads), `deform info` on a
//! whole and on a cut file, and `deform convert` of a bincode (version 1) recording.
//!
//! The Python packages go into a venv under the target directory (`target/tmp/mcap-venv`;
//! `scripts/ci.sh` makes it first, this test makes it when it is missing). Without `python3`
//! or without PyPI the test fails and says what is missing; it never skips.
use std::path::{Path, PathBuf};
use std::process::Command;

use mesh_worker::scene::ring_snapshot;
use mesh_worker::testing::{SimulatedServer, SimulatedServerParameters};
use serde_json::Value;
use shm_protocol::record::{
    RecordEntry, RecordFormat, RecordHeader, RecordReader, RecordWriter, RecordedSample,
};
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};
use test_support::{monotonic_ns, run};

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");
/// The versions the test was written against (PyPI).
const PY_PACKAGES: [&str; 2] = ["mcap==1.6.0", "mcap-ros1-support==0.9.0"];

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "deform-mcap-{tag}-{}-{}",
        std::process::id(),
        monotonic_ns()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ns(names: &ServiceNames) -> [&str; 4] {
    ["--prefix", names.prefix(), "--scene", names.scene()]
}

fn ok_stdout(o: &std::process::Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A Python with `mcap` and `mcap_ros1` importable: `$BEAMSKEL_MCAP_PYTHON`, else the venv
/// under the target directory, made (and filled from PyPI) when missing.
fn python_with_mcap() -> PathBuf {
    let imports = |py: &Path| {
        Command::new(py)
            .args(["-c", "import mcap, mcap_ros1"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if let Some(p) = std::env::var_os("BEAMSKEL_MCAP_PYTHON") {
        let p = PathBuf::from(p);
        assert!(
            imports(&p),
            "BEAMSKEL_MCAP_PYTHON={} cannot import mcap and mcap_ros1; pip install {}",
            p.display(),
            PY_PACKAGES.join(" ")
        );
        return p;
    }
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mcap-venv");
    let py = venv.join("bin").join("python");
    if imports(&py) {
        return py;
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "this test reads a recording with the `mcap` Python package and needs python3 \
                 (not found: {e}); install python3 with its venv module (Debian: apt-get install \
                 python3 python3-venv) or set BEAMSKEL_MCAP_PYTHON to a python that has {}",
                PY_PACKAGES.join(" ")
            )
        });
    assert!(
        made.status.success(),
        "python3 -m venv {} failed (Debian: apt-get install python3-venv): {}",
        venv.display(),
        String::from_utf8_lossy(&made.stderr)
    );
    let pip = Command::new(&py)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .args(PY_PACKAGES)
        .output()
        .unwrap();
    assert!(
        pip.status.success(),
        "could not install {} from PyPI into {}: {}",
        PY_PACKAGES.join(" "),
        venv.display(),
        String::from_utf8_lossy(&pip.stderr)
    );
    assert!(imports(&py), "{} still cannot import mcap", py.display());
    py
}

/// Reads the file with the `mcap` package: the summary's channels and counts, the
/// attachments, the first 50 messages of the raw anchors channel decoded by
/// `mcap-ros1-support` (sequence, anchor_count, the force of every anchor) and of its JSON
/// twin; forces as the bits of each f64, so the comparison is exact.
const READER_PY: &str = r#"
import json, struct, sys
from mcap.reader import make_reader
from mcap_ros1.decoder import DecoderFactory

path, anchors_topic = sys.argv[1], sys.argv[2]

def bits(x):
    """The IEEE 754 bits of a float, as an integer (exact through JSON)."""
    return struct.unpack("<Q", struct.pack("<d", x))[0]

with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    summary = reader.get_summary()
    channels = {}
    for cid, c in summary.channels.items():
        schema = summary.schemas.get(c.schema_id)
        channels[c.topic] = {
            "message_encoding": c.message_encoding,
            "schema_name": schema.name if schema else "",
            "schema_encoding": schema.encoding if schema else "",
            "messages": summary.statistics.channel_message_counts.get(cid, 0),
        }
    attachments = [(a.name, a.media_type, len(a.data)) for a in reader.iter_attachments()]
    decoded = []
    for _schema, _channel, _message, m in reader.iter_decoded_messages(topics=[anchors_topic]):
        n = m.anchor_count
        decoded.append({
            "sequence": m.header.sequence,
            "anchor_count": n,
            "force": [[bits(v.x), bits(v.y), bits(v.z)] for v in m.force[:n]],
        })
        if len(decoded) == 50:
            break
    twin = []
    for _schema, _channel, message in reader.iter_messages(topics=[anchors_topic + "/json"]):
        t = json.loads(message.data)
        t["force"] = [[bits(x) for x in v] for v in t["force"]]
        twin.append(t)
        if len(twin) == 50:
            break
print(json.dumps({
    "channels": channels,
    "attachments": attachments,
    "message_count": summary.statistics.message_count,
    "decoded": decoded,
    "twin": twin,
}))
"#;

#[test]
fn a_recording_is_read_by_the_mcap_python_package_with_the_same_channels_and_counts() {
    let python = python_with_mcap();
    let names = test_support::unique_names("mcap", "ring");
    let snapshot = ring_snapshot(24, 8).unwrap();
    let d = dir("py");
    let file = d.join("session.mcap");
    let summary: Value = {
        let _server =
            SimulatedServer::start(SimulatedServerParameters::new(names.clone(), snapshot))
                .unwrap();
        let mut args = vec![
            "record",
            "--seconds",
            "1",
            "-o",
            file.to_str().unwrap(),
            "--json",
        ];
        args.extend(ns(&names));
        let out = ok_stdout(&run(DEFORM, &args));
        serde_json::from_str(out.lines().last().unwrap()).unwrap()
    };
    let recorded = |t: &str| summary["topics"][t].as_u64().unwrap_or(0);
    assert!(recorded("anchors") > 50, "{summary}");
    assert_eq!(recorded("scene"), 1, "{summary}");

    // what deform info says
    let info: Value = serde_json::from_str(&ok_stdout(&run(
        DEFORM,
        &["info", file.to_str().unwrap(), "--json"],
    )))
    .unwrap();
    assert_eq!(info["format"], "mcap", "{info}");
    assert_eq!(info["finished"], true, "{info}");
    assert_eq!(info["samples"], summary["samples"], "{info}");

    // what the mcap package says
    let anchors_topic = format!("/{}/{}/anchors", names.prefix(), names.scene());
    let py = Command::new(&python)
        .args(["-c", READER_PY])
        .arg(&file)
        .arg(&anchors_topic)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "the mcap package could not read {}: {}",
        file.display(),
        String::from_utf8_lossy(&py.stderr)
    );
    let got: Value = serde_json::from_slice(&py.stdout).unwrap();
    let channels = got["channels"].as_object().unwrap();
    // the channel list: one raw channel per recorded topic, a JSON twin per fixed-size one
    let mut expected: Vec<String> = Vec::new();
    for t in ["anchors", "device", "telemetry", "scene", "mesh"] {
        if recorded(t) > 0 {
            expected.push(format!("/{}/{}/{t}", names.prefix(), names.scene()));
            if !matches!(t, "scene" | "mesh") {
                expected.push(format!("/{}/{}/{t}/json", names.prefix(), names.scene()));
            }
        }
    }
    expected.sort();
    let mut listed: Vec<String> = channels.keys().cloned().collect();
    listed.sort();
    assert_eq!(listed, expected);
    // the message counts: the recorder's per topic, twice for the twins, and deform info's
    for (topic, c) in channels {
        let t = topic.trim_end_matches("/json").rsplit('/').next().unwrap();
        assert_eq!(c["messages"].as_u64(), Some(recorded(t)), "{topic}: {c}");
        let info_count = info["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|i| i["topic"] == topic.as_str())
            .map(|i| i["messages"].clone());
        assert_eq!(info_count, Some(c["messages"].clone()), "{topic}");
    }
    assert_eq!(
        got["message_count"].as_u64().unwrap(),
        channels
            .values()
            .map(|c| c["messages"].as_u64().unwrap())
            .sum::<u64>()
    );
    let raw = &channels[&anchors_topic];
    assert_eq!(raw["message_encoding"], "ros1");
    assert_eq!(raw["schema_encoding"], "ros1msg");
    assert_eq!(raw["schema_name"], "beamskel/AnchorFrame");
    let twin = &channels[&format!("{anchors_topic}/json")];
    assert_eq!(twin["message_encoding"], "json");
    assert_eq!(twin["schema_encoding"], "jsonschema");
    // the scene snapshot as an attachment
    let att = got["attachments"].as_array().unwrap();
    assert_eq!(att.len(), 1, "{att:?}");
    assert!(att[0][0].as_str().unwrap().starts_with("scene-"), "{att:?}");

    // the ROS 1 decoding of the raw bytes and the JSON twin carry the numbers this crate reads
    let mut r = RecordReader::open(&file).unwrap();
    let mut ours: Vec<AnchorFrame> = Vec::new();
    while let Some(e) = r.next_entry().unwrap() {
        if let RecordedSample::Anchors(a) = e.sample {
            ours.push(a.to_frame());
        }
        if ours.len() == 50 {
            break;
        }
    }
    let decoded = got["decoded"].as_array().unwrap();
    let twins = got["twin"].as_array().unwrap();
    assert_eq!(decoded.len(), 50);
    assert_eq!(twins.len(), 50);
    let mut nonzero = 0;
    for ((f, d), j) in ours.iter().zip(decoded).zip(twins) {
        assert_eq!(d["sequence"].as_u64(), Some(f.header.sequence));
        assert_eq!(j["sequence"].as_u64(), Some(f.header.sequence));
        assert_eq!(d["anchor_count"].as_u64(), Some(u64::from(f.anchor_count)));
        let n = f.anchor_count as usize;
        let want: Vec<Vec<u64>> = f.force[..n]
            .iter()
            .map(|v| v.iter().map(|x| x.to_bits()).collect())
            .collect();
        let from_ros1: Vec<Vec<u64>> = serde_json::from_value(d["force"].clone()).unwrap();
        let from_twin: Vec<Vec<u64>> = serde_json::from_value(j["force"].clone()).unwrap();
        assert_eq!(from_ros1, want, "frame {}", f.header.sequence);
        assert_eq!(from_twin, want, "frame {}", f.header.sequence);
        nonzero += usize::from(f.force[..n].iter().flatten().any(|x| *x != 0.0));
    }
    assert!(nonzero > 0, "the 50 frames compared carry some force");
    // sizes, for docs/recordings.md (printed, not asserted): the same entries as bincode v1
    // and as MCAP without the JSON twins
    let all = read_all(&file);
    let mut v1 = Vec::new();
    let mut w = RecordWriter::new(&mut v1, r.header()).unwrap();
    for e in &all {
        w.write(e).unwrap();
    }
    drop(w);
    let mut bare = shm_protocol::record::McapRecordWriter::new(
        std::io::Cursor::new(Vec::new()),
        r.header(),
        shm_protocol::record::McapWriteOptions {
            json_twins: false,
            compress: true,
        },
    )
    .unwrap();
    for e in &all {
        bare.write(e).unwrap();
    }
    let bare = bare.finish().unwrap().into_inner().len();
    eprintln!(
        "{} samples over {:.2} s: MCAP {} bytes, MCAP without JSON twins {bare} bytes, bincode v1 {} bytes",
        all.len(),
        summary["seconds"],
        std::fs::metadata(&file).unwrap().len(),
        v1.len()
    );
    let _ = std::fs::remove_dir_all(&d);
}

fn entries(n: u64) -> Vec<RecordEntry> {
    (0..n)
        .flat_map(|k| {
            let mut a = AnchorFrame {
                anchor_count: 4,
                ..AnchorFrame::default()
            };
            a.header.sequence = k;
            a.header.device_time_ns = 1_000_000 * k;
            a.force[2] = [0.1 * k as f64, -0.5, 1.0 / 3.0];
            let mut d = DeviceFrame::default();
            d.header.sequence = k;
            d.position = [0.01, 0.02 * k as f64, 0.15];
            [
                RecordEntry {
                    received_ns: 5_000 + 1_000_000 * k,
                    sample: RecordedSample::Anchors((&a).into()),
                },
                RecordEntry {
                    received_ns: 5_001 + 1_000_000 * k,
                    sample: RecordedSample::Device((&d).into()),
                },
            ]
        })
        .collect()
}

fn read_all(file: &Path) -> Vec<RecordEntry> {
    let mut r = RecordReader::open(file).unwrap();
    let mut out = Vec::new();
    while let Some(e) = r.next_entry().unwrap() {
        out.push(e);
    }
    out
}

/// `deform convert` rewrites a bincode (version 1) recording as MCAP entry for entry, bit for
/// bit; `deform info` describes both; the converted file's forces export the same CSV.
#[test]
fn convert_rewrites_a_bincode_recording_as_mcap_bit_for_bit() {
    let d = dir("convert");
    let old = d.join("old.bskrec");
    let new = d.join("new.mcap");
    let want = entries(300);
    let mut w = RecordWriter::create(&old, &RecordHeader::new("p", "ring", 1)).unwrap();
    for e in &want {
        w.write(e).unwrap();
    }
    w.flush().unwrap();
    drop(w);
    let out = ok_stdout(&run(
        DEFORM,
        &["convert", old.to_str().unwrap(), new.to_str().unwrap()],
    ));
    assert!(out.contains("converted 600 entries"), "{out}");
    assert_eq!(
        RecordReader::open(&new).unwrap().format(),
        RecordFormat::Mcap
    );
    assert_eq!(read_all(&new), want);
    assert_eq!(read_all(&old), want);
    let old_info: Value = serde_json::from_str(&ok_stdout(&run(
        DEFORM,
        &["info", old.to_str().unwrap(), "--json"],
    )))
    .unwrap();
    let new_info: Value = serde_json::from_str(&ok_stdout(&run(
        DEFORM,
        &["info", new.to_str().unwrap(), "--json"],
    )))
    .unwrap();
    assert_eq!(old_info["format"], "bincode");
    assert_eq!(new_info["format"], "mcap");
    for i in [&old_info, &new_info] {
        assert_eq!(i["samples"], 600, "{i}");
        assert_eq!(i["topics"]["anchors"], 300, "{i}");
        assert_eq!(i["finished"], true, "{i}");
        // first receive time 5 000 ns, last 5 001 + 299 * 1 000 000 ns
        assert_eq!(i["first_ns"], 5_000, "{i}");
        assert_eq!(i["last_ns"], 299_005_001, "{i}");
    }
    let csv = |f: &Path, out: &str| {
        let path = d.join(out);
        let _ = ok_stdout(&run(
            DEFORM,
            &[
                "export-forces",
                f.to_str().unwrap(),
                "-o",
                path.to_str().unwrap(),
            ],
        ));
        std::fs::read_to_string(path).unwrap()
    };
    assert_eq!(csv(&old, "old.csv"), csv(&new, "new.csv"));
    // converting a file onto itself is refused
    let o = run(
        DEFORM,
        &["convert", new.to_str().unwrap(), new.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&d);
}

/// A cut MCAP file (no summary): `deform info` says it is not finished and counts the
/// complete part; a file that is not a recording is one line with the fix, exit 2.
#[test]
fn info_reports_a_cut_file_and_refuses_a_foreign_one_in_one_line() {
    let d = dir("info");
    let whole = d.join("whole.mcap");
    let old = d.join("old.bskrec");
    let mut w = RecordWriter::create(&old, &RecordHeader::new("p", "ring", 1)).unwrap();
    for e in entries(2000) {
        w.write(&e).unwrap();
    }
    w.flush().unwrap();
    drop(w);
    let _ = ok_stdout(&run(
        DEFORM,
        &["convert", old.to_str().unwrap(), whole.to_str().unwrap()],
    ));
    let bytes = std::fs::read(&whole).unwrap();
    let cut = d.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = run(DEFORM, &["info", cut.to_str().unwrap(), "--json"]);
    let info: Value = serde_json::from_str(&ok_stdout(&o)).unwrap();
    assert_eq!(info["finished"], false, "{info}");
    let n = info["samples"].as_u64().unwrap();
    assert!(n > 0 && n < 4000, "{info}");
    assert_eq!(n as usize, read_all(&cut).len());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("ends without its summary").count(), 1, "{err}");
    // the table form
    let text = ok_stdout(&run(DEFORM, &["info", whole.to_str().unwrap()]));
    assert!(
        text.contains("Format:       mcap (record version 2), finished"),
        "{text}"
    );
    assert!(
        text.contains("Topic: /p/ring/anchors | Type: beamskel/AnchorFrame (ros1msg) | Encoding: ros1 | Count: 2000"),
        "{text}"
    );
    // not a recording
    let junk = d.join("junk.mcap");
    std::fs::write(&junk, b"not a recording at all").unwrap();
    let o = run(DEFORM, &["info", junk.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("give a file written by `deform record`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
