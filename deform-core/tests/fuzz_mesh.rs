//! "Fuzz" runs of the mesh loaders (issue 12, item 6), as proptests: `load_obj_bytes` and
//! `load_stl_bytes` must return a mesh or a `MeshLoadError` for any bytes - never panic - and a
//! mesh they return builds an `ElasticObject` or fails with a typed error:
//!
//! - arbitrary bytes;
//! - the shipped OBJ (scenes/meshes/rubber-block.obj) and its binary STL export with bytes
//!   overwritten, inserted or cut (mostly well-formed, often with an index out of range, a
//!   non-number, a short record or a lying triangle count).
//!
//! Cases per property: `FUZZ_CASES` (default 200). The cargo-fuzz target `mesh_loaders` in
//! `fuzz/` runs the same calls under libFuzzer (`bash scripts/fuzz.sh`).
use deform_core::mesh::io::{load_obj_bytes, load_stl_bytes, to_stl_bytes};
use deform_core::mesh::{ElasticObject, SurfaceKind};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200)
}

fn shipped_obj() -> Vec<u8> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/meshes/rubber-block.obj");
    std::fs::read(path).unwrap()
}

/// Loads `bytes` both ways and builds an object from whatever loads; `Err` only for a panic
/// (caught), with its message.
fn load_all(bytes: &[u8]) -> Result<(), String> {
    std::panic::catch_unwind(|| {
        for mesh in [
            load_obj_bytes(bytes, "fuzz.obj"),
            load_stl_bytes(bytes, "fuzz.stl"),
        ]
        .into_iter()
        .flatten()
        {
            let n = mesh.positions().len();
            let _ = ElasticObject::new("fuzz", mesh, vec![SurfaceKind::Outer; n], vec![false; n]);
        }
    })
    .map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_default()
    })
}

/// `base` damaged by `edits`: (position fraction, kind, byte).
fn damaged(base: &[u8], edits: &[(f64, u8, u8)]) -> Vec<u8> {
    let mut v = base.to_vec();
    for &(at, kind, byte) in edits {
        let i = ((at * v.len() as f64) as usize).min(v.len());
        match kind % 3 {
            0 if i < v.len() => v[i] = byte,
            1 => v.insert(i, byte),
            _ => v.truncate(i),
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn any_bytes_load_or_fail(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        prop_assert_eq!(load_all(&bytes), Ok(()));
    }

    #[test]
    fn a_damaged_obj_loads_or_fails(
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>(), any::<u8>()), 1..8)
    ) {
        let bytes = damaged(&shipped_obj(), &edits);
        prop_assert_eq!(load_all(&bytes), Ok(()));
    }

    #[test]
    fn a_damaged_stl_loads_or_fails(
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>(), any::<u8>()), 1..8)
    ) {
        let mesh = load_obj_bytes(&shipped_obj(), "rubber-block.obj").unwrap();
        let bytes = damaged(&to_stl_bytes(&mesh), &edits);
        prop_assert_eq!(load_all(&bytes), Ok(()));
    }
}

#[test]
fn the_seed_meshes_load() {
    let obj = shipped_obj();
    let mesh = load_obj_bytes(&obj, "rubber-block.obj").unwrap();
    assert_eq!(mesh.positions().len(), 834);
    let stl = load_stl_bytes(&to_stl_bytes(&mesh), "rubber-block.stl").unwrap();
    assert_eq!(stl.triangles().len(), mesh.triangles().len());
}
