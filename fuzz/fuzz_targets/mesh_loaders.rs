//! The mesh loaders (`load_obj_bytes`, `load_stl_bytes`) on any bytes, and the elastic object
//! built from whatever they return: a mesh or a typed error, never a panic or a hang.
#![no_main]
use deform_core::mesh::io::{load_obj_bytes, load_stl_bytes};
use deform_core::mesh::{ElasticObject, SurfaceKind};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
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
});
