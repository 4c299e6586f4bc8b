//! One interpolation frame of the mesh worker (`DeformedScene::apply` + writing the f32
//! positions a mesh sample carries) for rings of about 2 000, 20 000 and 200 000 vertices:
//! `interpolate_frame` with the anchors displaced and one contact region pressing (the
//! falloff pass runs: one Dijkstra over the mesh per contact), `anchors_only` without a
//! contact (the sparse O(V k) anchor blend alone).
//!
//! Inputs are built up front from fixed values; the timed loop cycles through 8 prepared
//! anchor frames. Run: `cargo bench -p mesh-worker --bench frame`.
use mesh_worker::scene::{DeformedScene, ring_snapshot};
use shm_protocol::{AnchorFrame, ContactRegion};

fn main() {
    divan::main();
}

/// (major segments, tube segments) -> 2 000, 20 000, 200 000 vertices.
const SIZES: [(u32, u32); 3] = [(50, 40), (200, 100), (1000, 200)];

fn frames(scene: &DeformedScene, n: usize, contact: bool) -> Vec<AnchorFrame> {
    let object = scene.object();
    // The contact sits at the outermost vertex along +x, pressing 2 mm along -normal.
    let (v, _) = object
        .positions()
        .iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |b, (i, p)| if p.x > b.1 { (i, p.x) } else { b },
        );
    let p = object.positions()[v];
    let nrm = object.normals()[v];
    (0..n)
        .map(|k| {
            let mut f = AnchorFrame {
                anchor_count: 10,
                contact_count: u32::from(contact),
                ..AnchorFrame::default()
            };
            for (j, d) in f.displacement.iter_mut().take(10).enumerate() {
                *d = [1e-4 * (j as f64 + k as f64), -2e-4, 5e-5];
            }
            f.contacts[0] = ContactRegion {
                point: [p.x, p.y, p.z],
                normal: [nrm.x, nrm.y, nrm.z],
                depth: 0.002 + 1e-4 * k as f64,
                radius: 0.004,
                ..ContactRegion::default()
            };
            f
        })
        .collect()
}

#[divan::bench(args = SIZES, sample_count = 20, sample_size = 1)]
fn interpolate_frame(bencher: divan::Bencher, size: (u32, u32)) {
    let snapshot = ring_snapshot(size.0, size.1).expect("ring snapshot");
    let mut scene = DeformedScene::new(&snapshot, 1, None).expect("scene");
    let inputs = frames(&scene, 8, true);
    let mut out = vec![0.0f32; 3 * scene.vertex_count()];
    let mut i = 0;
    bencher.bench_local(|| {
        scene.apply(&inputs[i % inputs.len()]);
        scene.write_positions(&mut out);
        i += 1;
        divan::black_box(&out);
    });
}

#[divan::bench(args = SIZES, sample_count = 20, sample_size = 1)]
fn anchors_only(bencher: divan::Bencher, size: (u32, u32)) {
    let snapshot = ring_snapshot(size.0, size.1).expect("ring snapshot");
    let mut scene = DeformedScene::new(&snapshot, 1, None).expect("scene");
    let inputs = frames(&scene, 8, false);
    let mut out = vec![0.0f32; 3 * scene.vertex_count()];
    let mut i = 0;
    bencher.bench_local(|| {
        scene.apply(&inputs[i % inputs.len()]);
        scene.write_positions(&mut out);
        i += 1;
        divan::black_box(&out);
    });
}
