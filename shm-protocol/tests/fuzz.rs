//! "Fuzz" runs of the wire and recording decoders (issue 12, item 6), as proptests with many
//! cases over arbitrary bytes: `cargo fuzz` is not set up here (docs/reliability.md says why).
//! Each entry point must return values or typed errors for any input - never panic, never
//! hang, never allocate past its limits:
//!
//! - `SceneSnapshot::decode` (the `scene` topic's blob): arbitrary bytes, and a valid blob
//!   with bytes overwritten and cut;
//! - `RecordReader` (recordings, both formats): arbitrary bytes behind each format's magic, and
//!   a valid MCAP recording with bytes overwritten and cut;
//! - `range::check_*` over frames made of arbitrary bytes.
//!
//! Cases per property: `FUZZ_CASES` (default 1000; the existing in-crate proptests run 256).
use std::io::Cursor;

use proptest::prelude::*;
use shm_protocol::record::{
    MCAP_MAGIC, McapRecordWriter, McapWriteOptions, RecordEntry, RecordHeader, RecordReader,
    RecordedSample,
};
use shm_protocol::{AnchorFrame, DeviceFrame, SceneSnapshot};

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000)
}

/// Reads every entry (at most one per input byte plus one: each entry consumes bytes).
fn read_all(bytes: &[u8]) -> usize {
    let Ok(mut r) = RecordReader::new(Cursor::new(bytes)) else {
        return 0;
    };
    let mut n = 0;
    loop {
        match r.next_entry() {
            Ok(Some(_)) => n += 1,
            Ok(None) => break,
            Err(_) if n <= bytes.len() => {
                n += 1; // an invalid entry: the reader goes on with the next, or ends
            }
            Err(_) => break,
        }
        assert!(n <= bytes.len() + 1, "more entries than bytes: a hang");
    }
    n
}

fn mcap_recording() -> Vec<u8> {
    let header = RecordHeader::new("fuzz", "ring", 1);
    let mut w = McapRecordWriter::new(
        Cursor::new(Vec::new()),
        &header,
        McapWriteOptions::default(),
    )
    .unwrap();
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
        .unwrap();
        w.write(&RecordEntry {
            received_ns: 11 + k,
            sample: RecordedSample::Device((&DeviceFrame::default()).into()),
        })
        .unwrap();
    }
    w.finish().unwrap().into_inner()
}

fn snapshot_blob() -> Vec<u8> {
    use shm_protocol::scene::SNAPSHOT_VERSION;
    use shm_protocol::{SceneAnchor, SnapshotField, SnapshotInterp};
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
    s.encode().unwrap().0
}

/// Decodes with the blob's own hash (so the decoder, not the hash check, meets the bytes).
fn decode(b: &[u8]) {
    let _ = SceneSnapshot::decode(b, shm_protocol::scene::blob_hash(b));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn scene_blobs_of_any_bytes_decode_or_fail(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        decode(&bytes);
    }

    #[test]
    fn damaged_scene_blobs_decode_or_fail(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..16),
        cut in any::<usize>(),
    ) {
        let mut b = snapshot_blob();
        let n = b.len();
        for (at, v) in edits {
            b[at % n] = v;
        }
        b.truncate(cut % (n + 1));
        decode(&b);
    }

    #[test]
    fn any_bytes_behind_the_mcap_magic_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        let mut all = MCAP_MAGIC.to_vec();
        all.extend(bytes);
        let _ = read_all(&all);
    }

    #[test]
    fn any_bytes_behind_the_bincode_magic_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        let mut all = shm_protocol::record::RECORD_MAGIC.to_vec();
        all.extend(bytes);
        let _ = read_all(&all);
    }

    #[test]
    fn damaged_mcap_recordings_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..16),
        cut in any::<usize>(),
    ) {
        let mut b = mcap_recording();
        let n = b.len();
        for (at, v) in edits {
            b[at % n] = v;
        }
        b.truncate(cut % (n + 1));
        let _ = read_all(&b);
    }

    #[test]
    fn frames_of_any_numbers_are_range_checked_without_panic(
        words in proptest::collection::vec(any::<u64>(), 64),
        counts in any::<(u32, u32, u32)>(),
    ) {
        let mut a = AnchorFrame { anchor_count: counts.0, contact_count: counts.1, ..AnchorFrame::default() };
        for (k, w) in words.iter().enumerate() {
            a.displacement[k % shm_protocol::MAX_ANCHORS][k % 3] = f64::from_bits(*w);
            a.contacts[k % shm_protocol::MAX_CONTACTS].depth = f64::from_bits(w.rotate_left(7));
        }
        if shm_protocol::range::check_anchors(&a).is_ok() {
            prop_assert!(a.displacement.as_flattened()[..3 * a.anchor_count as usize].iter().all(|x| x.is_finite()));
        }
        let mut d = DeviceFrame { tool_count: counts.2, ..DeviceFrame::default() };
        d.position = [f64::from_bits(words[0]), f64::from_bits(words[1]), f64::from_bits(words[2])];
        d.commanded_force = [f64::from_bits(words[3]), f64::from_bits(words[4]), f64::from_bits(words[5])];
        if shm_protocol::range::check_device(&d).is_ok() {
            prop_assert!(d.commanded_force.iter().all(|x| x.is_finite() && x.abs() <= shm_protocol::range::MAX_FORCE_N));
        }
    }
}

fn bincode_recording() -> Vec<u8> {
    let mut bytes = Vec::new();
    let header = RecordHeader::new("fuzz", "ring", 1);
    let mut w = shm_protocol::record::RecordWriter::new(&mut bytes, &header).unwrap();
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
        .unwrap();
    }
    w.flush().unwrap();
    drop(w);
    bytes
}

#[test]
fn the_seed_inputs_are_valid() {
    // the mutated inputs start from real ones: a recording of 6 entries, a decodable blob
    assert_eq!(read_all(&mcap_recording()), 6);
    assert_eq!(read_all(&bincode_recording()), 3);
    let b = snapshot_blob();
    assert!(!b.is_empty());
    assert!(SceneSnapshot::decode(&b, shm_protocol::scene::blob_hash(&b)).is_ok());
    // `scripts/fuzz.sh` asks for the same inputs as the cargo-fuzz targets' seed corpus
    // (fuzz/fuzz_targets: the first byte picks the variant)
    if let Some(dir) = std::env::var_os("FUZZ_SEED_DIR") {
        use shm_protocol::record::layout;
        let dir = std::path::PathBuf::from(dir);
        let seed = |target: &str, name: &str, pick: u8, bytes: &[u8]| {
            let d = dir.join(target);
            std::fs::create_dir_all(&d).unwrap();
            let mut v = vec![pick];
            v.extend_from_slice(bytes);
            std::fs::write(d.join(name), v).unwrap();
        };
        seed("recording_reader", "mcap", 0, &mcap_recording());
        seed("recording_reader", "bincode", 0, &bincode_recording());
        let d = dir.join("snapshot_decode");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("blob"), &b).unwrap();
        let a = AnchorFrame {
            anchor_count: 2,
            ..AnchorFrame::default()
        };
        seed("wire_samples", "anchors", 0, &layout::encode_anchors(&a));
        seed(
            "wire_samples",
            "device",
            1,
            &layout::encode_device(&DeviceFrame::default()),
        );
        seed(
            "wire_samples",
            "telemetry",
            2,
            &layout::encode_telemetry(&shm_protocol::TelemetryFrame::default()),
        );
    }
}
