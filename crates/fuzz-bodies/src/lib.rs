//! The bodies of the cargo-fuzz targets in `fuzz/fuzz_targets` as plain functions: each target
//! is one line (`fuzz_target!(|data: &[u8]| fuzz_bodies::scene_toml(data))`), and the stable
//! test suite (`tests/bodies.rs`) runs the very same bodies on random and mutated seed inputs,
//! so CI exercises every target without nightly or libFuzzer (docs/reliability.md, Fuzzing).
//!
//! Test infrastructure, not a library of the product: a body **panics** when it finds a bug
//! (that is how libFuzzer and proptest see one). On any input a correct decoder returns a value
//! or a typed error; the bodies add the invariants named in their docs.
//!
//! [`seeds`] are the valid inputs the mutations start from (and what `scripts/fuzz.sh` gives
//! libFuzzer as its seed corpus, through the `fuzz-seeds` binary).

pub mod seeds;

use deform_core::mesh::io::{load_obj_bytes, load_stl_bytes};
use deform_core::mesh::{ElasticObject, SurfaceKind};
use shm_protocol::record::{MCAP_MAGIC, RECORD_MAGIC, RecordReader, layout};
use shm_protocol::scene::blob_hash;
use shm_protocol::{AnchorFrame, DeviceFrame, SceneSnapshot, TelemetryFrame, range};

/// A fuzz target's body.
pub type Body = fn(&[u8]);

/// Every target: its name (the `[[bin]]` of `fuzz/Cargo.toml`) and its body.
pub const TARGETS: [(&str, Body); 5] = [
    ("scene_toml", scene_toml),
    ("snapshot_decode", snapshot_decode),
    ("recording_reader", recording_reader),
    ("wire_samples", wire_samples),
    ("mesh_loaders", mesh_loaders),
];

/// The body of the target called `name`, if there is one.
pub fn body(name: &str) -> Option<Body> {
    TARGETS.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}

/// `scene_toml`: the scene parser (`Scene::from_toml_str`) on any text (bytes that are not
/// UTF-8 are skipped): a scene or a typed error, never a panic or a hang.
pub fn scene_toml(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = deform_core::scene::Scene::from_toml_str(text, "fuzz.toml");
    }
}

/// `snapshot_decode`: the `scene` topic's blob decoder (`SceneSnapshot::decode`) on any bytes,
/// with the hash a reader would check (the blob's own, so the decoder itself is reached) and a
/// wrong one.
pub fn snapshot_decode(data: &[u8]) {
    let _ = SceneSnapshot::decode(data, blob_hash(data));
    let _ = SceneSnapshot::decode(data, 0);
}

/// `recording_reader`: the recording reader (`RecordReader`, both formats) on any bytes. The
/// first byte picks what goes in front (nothing, the MCAP magic, the bincode format's magic);
/// the reader opens the file and reads every entry to the end.
///
/// # Panics
///
/// When the reader yields more entries (or recoverable errors) than the file has bytes (each
/// call must consume input: more would be a hang), or reads on after an error it does not
/// call recoverable.
pub fn recording_reader(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let mut bytes = Vec::with_capacity(rest.len() + 8);
    match pick % 3 {
        0 => {}
        1 => bytes.extend_from_slice(&MCAP_MAGIC),
        _ => bytes.extend_from_slice(&RECORD_MAGIC),
    }
    bytes.extend_from_slice(rest);
    let Ok(mut r) = RecordReader::new(bytes.as_slice()) else {
        return;
    };
    let mut calls = 0usize;
    loop {
        calls += 1;
        assert!(calls <= bytes.len() + 2, "more entries than bytes: a hang");
        match r.next_entry() {
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) if e.is_recoverable() => {}
            Err(_) => {
                assert!(
                    matches!(r.next_entry(), Ok(None)),
                    "the read ends after an error"
                );
                break;
            }
        }
    }
    let _ = r.truncation();
}

/// `wire_samples`: the raw wire sample validators on any bytes. The first byte picks the topic
/// (`% 5`: anchors, device, telemetry, scene, mesh) and, with its top bit clear, pads a short
/// input with zeros to the frame's size (so the value checks are reached, not only the length
/// check); the rest is the `#[repr(C)]` image fed to `record::layout::decode_*` (what a reader
/// of a raw sample or an MCAP message runs), then the header check and the value ranges
/// (`range::check_*`) a subscriber applies before using a frame.
///
/// # Panics
///
/// When a frame that passes its range check holds a non-finite displacement, force or
/// position.
pub fn wire_samples(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let fill = |size: usize| {
        let mut v = rest.to_vec();
        if v.len() < size && pick & 0x80 == 0 {
            v.resize(size, 0);
        }
        v
    };
    match pick % 5 {
        0 => {
            let bytes = fill(size_of::<AnchorFrame>());
            if let Ok(f) = layout::decode_anchors(&bytes) {
                let _ = f.header.check::<AnchorFrame>(None);
                if range::check_anchors(&f).is_ok() {
                    let n = (f.anchor_count as usize).min(shm_protocol::MAX_ANCHORS);
                    assert!(
                        f.displacement[..n]
                            .as_flattened()
                            .iter()
                            .all(|x| x.is_finite()),
                        "an anchor frame that passed its range check is not finite"
                    );
                }
            }
        }
        1 => {
            let bytes = fill(size_of::<DeviceFrame>());
            if let Ok(f) = layout::decode_device(&bytes) {
                let _ = f.header.check::<DeviceFrame>(None);
                if range::check_device(&f).is_ok() {
                    assert!(
                        f.commanded_force.iter().all(|x| x.is_finite())
                            && f.position.iter().all(|x| x.is_finite()),
                        "a device frame that passed its range check is not finite"
                    );
                }
            }
        }
        2 => {
            let bytes = fill(size_of::<TelemetryFrame>());
            if let Ok(f) = layout::decode_telemetry(&bytes) {
                let _ = f.header.check::<TelemetryFrame>(None);
                let _ = range::check_telemetry(&f);
            }
        }
        3 => {
            let _ = layout::decode_scene(rest);
        }
        _ => {
            let _ = layout::decode_mesh(rest);
        }
    }
}

/// `mesh_loaders`: the mesh loaders (`load_obj_bytes`, `load_stl_bytes`) on any bytes, and the
/// elastic object built from whatever they return: a mesh or a typed error, never a panic or a
/// hang.
pub fn mesh_loaders(data: &[u8]) {
    for mesh in [
        load_obj_bytes(data, "fuzz.obj"),
        load_stl_bytes(data, "fuzz.stl"),
    ]
    .into_iter()
    .flatten()
    {
        let n = mesh.positions().len();
        let _ = ElasticObject::new("fuzz", mesh, vec![SurfaceKind::Outer; n], vec![false; n]);
    }
}
