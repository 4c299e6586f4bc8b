//! Model benchmarks (divan): the skeleton build of one contact region (done when a region
//! forms or P moves beyond the rebuild tolerance) and the per-tick update of
//! `BeamSkeletonModel::step` with a region held (detection over every vertex + the linear
//! gains), for the paper's three objects with 8, 32 and 128 anchors. Contact points are
//! vertices picked up front with a fixed seed and cycled.
//!
//! Run: `cargo bench -p deform-core --bench model`.

use deform_core::anchors::{AnchorParameters, AnchorSet};
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Point3, UnitVec3};
use deform_core::mesh::{ElasticObject, generators};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use deform_core::physics::TickOutput;
use deform_core::skeleton::{Skeleton, SkeletonBuilder, SkeletonInput};
use divan::{Bencher, black_box};

fn main() {
    divan::main();
}

const OBJECTS: [&str; 3] = ["shell", "ring", "cylinder"];

fn object(name: &str) -> ElasticObject {
    match name {
        "shell" => generators::half_ellipse_shell(&Default::default()),
        "ring" => generators::ring(&Default::default()),
        _ => generators::holed_cylinder(&Default::default()),
    }
    .expect("paper object")
}

/// `n` anchors spread over the outer and hole surfaces (half each).
fn anchors(object: &ElasticObject, n: usize) -> AnchorSet {
    AnchorSet::select(object, &AnchorParameters::spread(n / 2, n - n / 2, 0.0)).expect("anchors")
}

/// 64 non-support vertices picked with a SplitMix64 stream (seed 11).
fn contact_vertices(object: &ElasticObject) -> Vec<usize> {
    let mut s: u64 = 11;
    let mut out = Vec::new();
    while out.len() < 64 {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        let v = ((z ^ (z >> 31)) % object.vertex_count() as u64) as usize;
        if !object.support()[v] {
            out.push(v);
        }
    }
    out
}

#[divan::bench(consts = [8, 32, 128], args = OBJECTS)]
fn skeleton_build<const N: usize>(bencher: Bencher, name: &str) {
    let object = object(name);
    let anchors = anchors(&object, N);
    let positions: Vec<Point3> = anchors.as_slice().iter().map(|a| a.position).collect();
    let normals: Vec<UnitVec3> = anchors.as_slice().iter().map(|a| a.normal).collect();
    let params = ModelParameters::default().skeleton;
    let mut builder = SkeletonBuilder::new(&object, anchors.len(), &params).expect("builder");
    let mut skeleton = Skeleton::new(anchors.len());
    let inputs: Vec<SkeletonInput> = contact_vertices(&object)
        .into_iter()
        .map(|v| SkeletonInput {
            point: object.positions()[v],
            normal: object.normals()[v],
            direction: UnitVec3::new_unchecked(-object.normals()[v].into_inner()),
            radius: 3e-3,
        })
        .collect();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % inputs.len();
        let r = builder.build(&object, &positions, &normals, &inputs[i], &mut skeleton);
        black_box((r, skeleton.force_gains()[0]))
    });
}

#[divan::bench(consts = [8, 32, 128], args = OBJECTS)]
fn step_with_one_region_held<const N: usize>(bencher: Bencher, name: &str) {
    let object = object(name);
    let anchors = anchors(&object, N);
    let v = contact_vertices(&object)[0];
    let (p, n) = (object.positions()[v], object.normals()[v].into_inner());
    let mut model = BeamSkeletonModel::with_anchors(object, anchors, &ModelParameters::default())
        .expect("model");
    let mut out = TickOutput::for_physics(&model, 1);
    let radius = 0.008;
    let c = p + n * (radius - 1.5e-3);
    let tool = ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius },
        velocity: Default::default(),
    };
    model.step(&[tool], &mut out); // the region forms and its skeleton is built here
    bencher.bench_local(|| {
        model.step(black_box(&[tool]), &mut out);
        black_box(out.tool_forces[0])
    });
}
