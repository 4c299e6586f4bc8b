//! Valid inputs for every fuzz target: what the stable tests mutate and what `scripts/fuzz.sh`
//! gives libFuzzer as its seed corpus (`cargo run -p fuzz-bodies --bin fuzz-seeds -- DIR`).
//!
//! The binary inputs are built here, in the format each body expects (for `recording_reader`
//! and `wire_samples` the first byte is the body's pick); the text and mesh inputs are the
//! repository's shipped files ([`shipped`]).
use std::io::Cursor;
use std::path::Path;

use shm_protocol::record::{
    McapRecordWriter, McapWriteOptions, RecordEntry, RecordHeader, RecordWriter, RecordedSample,
    layout,
};
use shm_protocol::scene::SNAPSHOT_VERSION;
use shm_protocol::{
    AnchorFrame, DeviceFrame, Header, SceneAnchor, SceneSnapshot, SnapshotField, SnapshotInterp,
    TelemetryFrame,
};

/// A named seed input.
pub type Seed = (String, Vec<u8>);

/// A 6-entry MCAP recording (three anchor frames, three device frames).
pub fn mcap_recording() -> Vec<u8> {
    let header = RecordHeader::new("fuzz", "ring", 1);
    let mut w = McapRecordWriter::new(
        Cursor::new(Vec::new()),
        &header,
        McapWriteOptions::default(),
    )
    .expect("an MCAP writer over a Vec");
    for k in 0..3u64 {
        let mut a = AnchorFrame {
            anchor_count: 2,
            ..AnchorFrame::default()
        };
        a.header.sequence = k;
        a.displacement[1] = [0.0, 0.0, 1e-3 * k as f64];
        w.write(&RecordEntry {
            received_ns: 10 + k,
            sample: RecordedSample::Anchors((&a).into()),
        })
        .expect("a valid entry into a Vec");
        w.write(&RecordEntry {
            received_ns: 11 + k,
            sample: RecordedSample::Device((&DeviceFrame::default()).into()),
        })
        .expect("a valid entry into a Vec");
    }
    w.finish().expect("an MCAP footer into a Vec").into_inner()
}

/// A 3-entry recording in the bincode v1 format.
pub fn bincode_recording() -> Vec<u8> {
    let mut bytes = Vec::new();
    let header = RecordHeader::new("fuzz", "ring", 1);
    let mut w = RecordWriter::new(&mut bytes, &header).expect("a writer over a Vec");
    for k in 0..3u64 {
        let mut a = AnchorFrame {
            anchor_count: 2,
            ..AnchorFrame::default()
        };
        a.header.sequence = k;
        w.write(&RecordEntry {
            received_ns: 10 + k,
            sample: RecordedSample::Anchors((&a).into()),
        })
        .expect("a valid entry into a Vec");
    }
    w.flush().expect("a flush into a Vec");
    drop(w);
    bytes
}

/// A decodable `scene` topic blob: one triangle, one anchor.
pub fn snapshot_blob() -> Vec<u8> {
    let s = SceneSnapshot {
        snapshot_version: SNAPSHOT_VERSION,
        name: "fuzz".into(),
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        triangles: vec![[0, 1, 2]],
        surface: vec![0; 3],
        support: vec![true, false, false],
        anchors: vec![SceneAnchor {
            position: [1.0, 0.0, 0.0],
            vertex: 1,
            kind: 0,
            normal: [1.0, 0.0, 0.0],
        }],
        interp: SnapshotInterp {
            anchors_per_vertex: 8,
            falloff: 0,
            contact_distance: 0,
            max_contacts: 1,
        },
        field: SnapshotField::default(),
        effects: vec!["contact_force".into()],
        rate_hz: 1000.0,
        parameters: vec![("E".into(), "3e6".into())],
    };
    s.encode().expect("a small valid snapshot encodes").0
}

fn picked(pick: u8, bytes: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(bytes.len() + 1);
    v.push(pick);
    v.extend_from_slice(bytes);
    v
}

/// The built seeds of `target` (none for `scene_toml` and `mesh_loaders`: theirs are
/// [`shipped`] files).
pub fn generated(target: &str) -> Vec<Seed> {
    match target {
        "snapshot_decode" => vec![("blob".into(), snapshot_blob())],
        "recording_reader" => vec![
            ("mcap".into(), picked(0, &mcap_recording())),
            ("bincode".into(), picked(0, &bincode_recording())),
        ],
        "wire_samples" => {
            let a = AnchorFrame {
                anchor_count: 2,
                ..AnchorFrame::default()
            };
            let blob = snapshot_blob();
            vec![
                ("anchors".into(), picked(0, &layout::encode_anchors(&a))),
                (
                    "device".into(),
                    picked(1, &layout::encode_device(&DeviceFrame::default())),
                ),
                (
                    "telemetry".into(),
                    picked(2, &layout::encode_telemetry(&TelemetryFrame::default())),
                ),
                (
                    "scene".into(),
                    picked(3, &layout::encode_scene(&Header::default(), &blob)),
                ),
                (
                    "mesh".into(),
                    picked(
                        4,
                        &layout::encode_mesh(&Header::default(), 7, &[0.0, 1.0, 2.0]),
                    ),
                ),
            ]
        }
        _ => Vec::new(),
    }
}

/// The shipped files that seed `target`, read from the repository at `root`: every scene
/// (`scenes/*.toml`, `scenes/tiers/*.toml`) for `scene_toml`; every mesh (`scenes/meshes/*.obj`)
/// and each one's binary STL export for `mesh_loaders`. Unreadable files are skipped.
pub fn shipped(root: &Path, target: &str) -> Vec<Seed> {
    let files = |dir: &str, ext: &str| -> Vec<(String, Vec<u8>)> {
        let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
            return Vec::new();
        };
        let mut v: Vec<_> = rd
            .filter_map(|e| {
                let p = e.ok()?.path();
                (p.extension()? == ext).then_some(())?;
                Some((
                    p.file_name()?.to_string_lossy().into_owned(),
                    std::fs::read(&p).ok()?,
                ))
            })
            .collect();
        v.sort();
        v
    };
    match target {
        "scene_toml" => {
            let mut v = files("scenes", "toml");
            v.extend(files("scenes/tiers", "toml"));
            v
        }
        "mesh_loaders" => {
            let mut v = Vec::new();
            for (name, bytes) in files("scenes/meshes", "obj") {
                if let Ok(mesh) = deform_core::mesh::io::load_obj_bytes(&bytes, &name) {
                    v.push((
                        format!("{name}.stl"),
                        deform_core::mesh::io::to_stl_bytes(&mesh),
                    ));
                }
                v.push((name, bytes));
            }
            v
        }
        _ => Vec::new(),
    }
}

/// Every seed of `target`: [`generated`] then [`shipped`].
pub fn all(root: &Path, target: &str) -> Vec<Seed> {
    let mut v = generated(target);
    v.extend(shipped(root, target));
    v
}
