//! Surface-interpolation benchmarks (divan): one `SurfaceInterpolator::apply` frame.
//!
//! - `paper_objects`: the three paper meshes (Table I) with 8, 32 and 128 anchors, no contact
//!   (the O(V·k) part, k = 8).
//! - `paper_objects_one_contact`: the same with one log-falloff contact (adds one Dijkstra).
//! - `vertex_sweep`: rings of ~2 000, 20 000 and 200 000 vertices, 32 anchors, with and
//!   without a contact.
//! - `*_euclidean`: one contact with the cheaper Euclidean contact distance.
//!
//! Anchors are evenly strided non-support vertices (the cost does not depend on where they
//! are); anchor displacements are fixed pseudo-random values generated up front.
//!
//! Run: `cargo bench -p deform-core --bench interp`.

use deform_core::anchors::AnchorSet;
use deform_core::interp::{
    ContactDistance, ContactInfluence, InterpParameters, SurfaceInterpolator,
};
use deform_core::math::{Point3, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators::{self, RingParameters};

fn main() {
    divan::main();
}

fn strided_anchors(object: &ElasticObject, n: usize) -> AnchorSet {
    let free: Vec<u32> = (0..object.vertex_count() as u32)
        .filter(|&v| !object.support()[v as usize])
        .collect();
    let step = (free.len() / n).max(1);
    let picked: Vec<u32> = free.iter().step_by(step).take(n).copied().collect();
    AnchorSet::from_vertices(object, &picked).expect("strided anchors")
}

fn displacements(n: usize) -> Vec<Vec3> {
    // A fixed LCG: deterministic inputs.
    let mut s: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3
    };
    (0..n).map(|_| Vec3::new(next(), next(), next())).collect()
}

struct Case {
    interp: SurfaceInterpolator,
    u: Vec<Vec3>,
    out: Vec<Vec3>,
    contact: ContactInfluence,
}

fn case(object: &ElasticObject, anchors: usize) -> Case {
    case_with(object, anchors, ContactDistance::Geodesic)
}

fn case_with(object: &ElasticObject, anchors: usize, contact_distance: ContactDistance) -> Case {
    let set = strided_anchors(object, anchors);
    let p = InterpParameters {
        contact_distance,
        ..Default::default()
    };
    let interp = SurfaceInterpolator::new(object, &set, &p).expect("interpolator");
    let (_, hi) = object.bbox();
    let top = object.closest_point(&Point3::new(0.0, 0.0, hi.z + 0.01));
    Case {
        u: displacements(set.len()),
        out: vec![Vec3::zeros(); interp.vertex_count()],
        contact: ContactInfluence {
            point: top.point,
            displacement: -top.normal.into_inner() * 2e-3,
            radius: 0.005,
        },
        interp,
    }
}

fn paper_object(name: &str) -> ElasticObject {
    match name {
        "shell" => generators::half_ellipse_shell(&Default::default()),
        "ring" => generators::ring(&Default::default()),
        _ => generators::holed_cylinder(&Default::default()),
    }
    .expect("paper object")
}

const OBJECTS: [&str; 3] = ["shell", "ring", "cylinder"];

#[divan::bench(consts = [8, 32, 128], args = OBJECTS)]
fn paper_objects<const ANCHORS: usize>(bencher: divan::Bencher, object: &str) {
    let mut c = case(&paper_object(object), ANCHORS);
    bencher.bench_local(|| {
        c.interp.apply(divan::black_box(&c.u), &[], &mut c.out);
        divan::black_box(&c.out);
    });
}

#[divan::bench(consts = [8, 32, 128], args = OBJECTS)]
fn paper_objects_one_contact<const ANCHORS: usize>(bencher: divan::Bencher, object: &str) {
    let mut c = case(&paper_object(object), ANCHORS);
    let contacts = [c.contact];
    bencher.bench_local(|| {
        c.interp
            .apply(divan::black_box(&c.u), &contacts, &mut c.out);
        divan::black_box(&c.out);
    });
}

/// (major, tube) segments: 64·32 = 2 048, 200·100 = 20 000, 632·316 = 199 712 vertices.
const SWEEP: [(u32, u32); 3] = [(64, 32), (200, 100), (632, 316)];

fn fine_ring(segments: (u32, u32)) -> ElasticObject {
    generators::ring(&RingParameters {
        major_segments: segments.0,
        tube_segments: segments.1,
        ..Default::default()
    })
    .expect("fine ring")
}

#[divan::bench(args = SWEEP, sample_count = 30)]
fn vertex_sweep(bencher: divan::Bencher, segments: (u32, u32)) {
    let mut c = case(&fine_ring(segments), 32);
    bencher.bench_local(|| {
        c.interp.apply(divan::black_box(&c.u), &[], &mut c.out);
        divan::black_box(&c.out);
    });
}

#[divan::bench(args = SWEEP, sample_count = 30)]
fn vertex_sweep_one_contact(bencher: divan::Bencher, segments: (u32, u32)) {
    let mut c = case(&fine_ring(segments), 32);
    let contacts = [c.contact];
    bencher.bench_local(|| {
        c.interp
            .apply(divan::black_box(&c.u), &contacts, &mut c.out);
        divan::black_box(&c.out);
    });
}

#[divan::bench(args = SWEEP, sample_count = 30)]
fn vertex_sweep_one_contact_euclidean(bencher: divan::Bencher, segments: (u32, u32)) {
    let mut c = case_with(&fine_ring(segments), 32, ContactDistance::Euclidean);
    let contacts = [c.contact];
    bencher.bench_local(|| {
        c.interp
            .apply(divan::black_box(&c.u), &contacts, &mut c.out);
        divan::black_box(&c.out);
    });
}

#[divan::bench(args = OBJECTS)]
fn paper_objects_one_contact_euclidean(bencher: divan::Bencher, object: &str) {
    let mut c = case_with(&paper_object(object), 32, ContactDistance::Euclidean);
    let contacts = [c.contact];
    bencher.bench_local(|| {
        c.interp
            .apply(divan::black_box(&c.u), &contacts, &mut c.out);
        divan::black_box(&c.out);
    });
}
