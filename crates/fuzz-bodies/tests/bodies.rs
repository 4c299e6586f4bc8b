//! The cargo-fuzz targets' bodies (`fuzz_bodies::*`, the very functions `fuzz/fuzz_targets`
//! call) on stable, in CI (issue 12, item 6): bounded proptests over random bytes and over
//! mutated seeds, plus every seed and every corpus file found in the repository.
//!
//! - `snapshot_decode`, `recording_reader`, `wire_samples`: random bytes (0-4 KiB) and each
//!   seed (`fuzz_bodies::seeds::generated`: a snapshot blob, an MCAP and a bincode recording,
//!   one image of each topic's sample) with bytes overwritten, inserted or cut; `FUZZ_CASES`
//!   cases per property (default 1000).
//! - `scene_toml`, `mesh_loaders`: their random and mutated runs are deform-core's
//!   `fuzz_scene` and `fuzz_mesh` (not repeated here); here their bodies run on the shipped
//!   scenes and meshes and on the corpus files.
//! - Corpus files: every file under `fuzz/corpus/<target>`, `fuzz/seeds/<target>` and
//!   `fuzz/artifacts/<target>` (what `scripts/fuzz.sh` left behind: a crash libFuzzer found is
//!   a failing test here until it is fixed) goes through its target's body.
//!
//! A body panics on a bug; proptest then shrinks the input and names it.
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fuzz_bodies::seeds;
use proptest::prelude::*;
use shm_protocol::record::RecordReader;
use shm_protocol::{AnchorFrame, DeviceFrame, SceneSnapshot};

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `base` damaged by `edits`: (position fraction, kind, byte) - overwrite, insert or cut.
fn damaged(base: &[u8], edits: &[(f64, u8, u8)]) -> Vec<u8> {
    let mut v = base.to_vec();
    for &(at, kind, byte) in edits {
        let i = ((at * v.len() as f64) as usize).min(v.len());
        match kind % 4 {
            0 | 1 if i < v.len() => v[i] = byte,
            2 => v.insert(i, byte),
            _ => v.truncate(i.max(1)),
        }
    }
    v
}

/// Seed number `k` (modulo) of `target`, damaged (the seeds are built once per process).
fn mutated(target: &str, k: usize, edits: &[(f64, u8, u8)]) -> Vec<u8> {
    static BUILT: OnceLock<Vec<(&'static str, Vec<seeds::Seed>)>> = OnceLock::new();
    let built = BUILT.get_or_init(|| {
        fuzz_bodies::TARGETS
            .iter()
            .map(|(t, _)| (*t, seeds::generated(t)))
            .collect()
    });
    let s = &built.iter().find(|(t, _)| *t == target).unwrap().1;
    damaged(&s[k % s.len()].1, edits)
}

fn edits() -> impl Strategy<Value = Vec<(f64, u8, u8)>> {
    proptest::collection::vec((0.0..1.0f64, any::<u8>(), any::<u8>()), 1..16)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn snapshot_decode_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        fuzz_bodies::snapshot_decode(&bytes);
    }

    #[test]
    fn snapshot_decode_on_a_damaged_blob(k in any::<usize>(), e in edits()) {
        fuzz_bodies::snapshot_decode(&mutated("snapshot_decode", k, &e));
    }

    #[test]
    fn recording_reader_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        // the first byte puts nothing, the MCAP magic or the bincode magic in front
        fuzz_bodies::recording_reader(&bytes);
    }

    #[test]
    fn recording_reader_on_damaged_recordings(k in any::<usize>(), e in edits()) {
        fuzz_bodies::recording_reader(&mutated("recording_reader", k, &e));
    }

    #[test]
    fn wire_samples_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        fuzz_bodies::wire_samples(&bytes);
    }

    #[test]
    fn wire_samples_on_damaged_samples(k in any::<usize>(), e in edits()) {
        fuzz_bodies::wire_samples(&mutated("wire_samples", k, &e));
    }

    #[test]
    fn frames_of_any_numbers_are_range_checked_without_panic(
        words in proptest::collection::vec(any::<u64>(), 64),
        counts in any::<(u32, u32, u32)>(),
    ) {
        // structured frames (any 64-bit pattern in every value), beside the byte-level body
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

/// Entries of a recording read to the end (None if it does not open or an entry fails).
fn entries(bytes: &[u8]) -> Option<usize> {
    let mut r = RecordReader::new(bytes).ok()?;
    let mut n = 0;
    while r.next_entry().ok()?.is_some() {
        n += 1;
    }
    Some(n)
}

#[test]
fn the_seeds_are_valid_inputs() {
    // the mutations start from real inputs: a recording of 6 and one of 3 entries, a blob that
    // decodes, one sample image per topic that decodes
    assert_eq!(entries(&seeds::mcap_recording()), Some(6));
    assert_eq!(entries(&seeds::bincode_recording()), Some(3));
    let b = seeds::snapshot_blob();
    assert!(SceneSnapshot::decode(&b, shm_protocol::scene::blob_hash(&b)).is_ok());
    use shm_protocol::record::layout;
    let w = seeds::generated("wire_samples");
    assert_eq!(w.len(), 5);
    assert!(layout::decode_anchors(&w[0].1[1..]).is_ok());
    assert!(layout::decode_device(&w[1].1[1..]).is_ok());
    assert!(layout::decode_telemetry(&w[2].1[1..]).is_ok());
    assert!(layout::decode_scene(&w[3].1[1..]).is_ok());
    assert!(layout::decode_mesh(&w[4].1[1..]).is_ok());
    // the shipped files: every scene parses, the mesh loads both as OBJ and as its STL
    let scenes = seeds::shipped(&root(), "scene_toml");
    assert!(scenes.len() >= 6, "{} scenes", scenes.len());
    for (name, text) in &scenes {
        let text = std::str::from_utf8(text).unwrap();
        assert!(
            deform_core::scene::Scene::from_toml_str(text, name).is_ok(),
            "{name} does not parse"
        );
    }
    let meshes = seeds::shipped(&root(), "mesh_loaders");
    assert!(meshes.iter().any(|(n, _)| n.ends_with(".obj")));
    assert!(meshes.iter().any(|(n, _)| n.ends_with(".stl")));
}

#[test]
fn every_target_s_body_runs_on_its_seeds_and_corpus_files() {
    let root = root();
    for (target, body) in fuzz_bodies::TARGETS {
        let seeds = seeds::all(&root, target);
        assert!(!seeds.is_empty(), "{target} has no seeds");
        for (_, bytes) in &seeds {
            body(bytes);
        }
        let mut files = 0usize;
        for dir in ["corpus", "seeds", "artifacts"] {
            let Ok(rd) = std::fs::read_dir(root.join("fuzz").join(dir).join(target)) else {
                continue;
            };
            for e in rd.flatten() {
                let p = e.path();
                if p.is_file() {
                    let bytes = std::fs::read(&p).unwrap();
                    eprintln!("{target}: {}", p.display());
                    body(&bytes);
                    files += 1;
                }
            }
        }
        println!("{target}: {} seeds, {files} corpus files", seeds.len());
    }
    assert!(fuzz_bodies::body("mesh_loaders").is_some() && fuzz_bodies::body("nope").is_none());
}

#[test]
fn every_cargo_fuzz_target_is_one_call_of_its_body() {
    // fuzz/Cargo.toml's [[bin]]s and fuzz_bodies::TARGETS are the same set, and each target
    // file calls its body: what CI runs here is what libFuzzer runs
    let manifest = std::fs::read_to_string(root().join("fuzz/Cargo.toml")).unwrap();
    let bins = manifest.matches("[[bin]]").count();
    assert_eq!(bins, fuzz_bodies::TARGETS.len());
    for (target, _) in fuzz_bodies::TARGETS {
        assert!(
            manifest.contains(&format!("name = \"{target}\"")),
            "{target}"
        );
        let src =
            std::fs::read_to_string(root().join(format!("fuzz/fuzz_targets/{target}.rs"))).unwrap();
        assert!(
            src.contains(&format!("fuzz_bodies::{target}(data)")),
            "fuzz/fuzz_targets/{target}.rs does not call fuzz_bodies::{target}"
        );
    }
}
