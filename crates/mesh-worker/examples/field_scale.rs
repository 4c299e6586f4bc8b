//! The worker's frame at scale (issue 13): the `skeleton` tier's surface field for one contact
//! on a ring and a solid ellipsoid of about 200 000 and 1 000 000 vertices, evaluated on one
//! thread (`PhysicalSkeletonModel::surface_field`) and as the worker does it, in chunks on every
//! core (`DeformedScene::apply`), plus the time to load the scene from its snapshot (object,
//! anchors, interpolation weights, the field's model and contact hierarchy).
//!
//! Run: `cargo run --release -p mesh-worker --example field_scale` (prints a Markdown table;
//! `-- 200000` for one size only). Medians of 9 frames after one warm-up frame.
use std::time::Instant;

use deform_core::anchors::{AnchorParameters, AnchorSet};
use deform_core::interp::InterpParameters;
use deform_core::math::{Point3, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators::{self, EllipsoidParameters, RingParameters};
use deform_core::physical::{
    Calibration, FieldLoad, PhysicalParameters, PhysicalSkeletonModel, RingGeometry, Structure,
};
use mesh_worker::scene::DeformedScene;
use shm_protocol::{AnchorFrame, ContactRegion};
use wire_bridge::snapshot::{SnapshotRecord, field_section, of};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

struct Case {
    name: &'static str,
    object: ElasticObject,
    structure: Structure,
}

fn ring(target: usize) -> Case {
    // vertices = major x tube; tube = major / 5
    let major = ((target as f64 * 5.0).sqrt()).round() as u32;
    let g = RingParameters {
        major_segments: major,
        tube_segments: major / 5,
        ..RingParameters::default()
    };
    let object = generators::ring(&g).expect("ring");
    Case {
        name: "ring",
        structure: Structure::Ring(RingGeometry {
            centre: Point3::new(0.0, 0.0, g.major_radius + g.tube_radius),
            axis: Vec3::y_axis(),
            major_radius: g.major_radius,
            tube_radius: g.tube_radius,
        }),
        object,
    }
}

fn ellipsoid(target: usize) -> Case {
    // vertices ~ longitude x (latitude - 1); latitude = longitude
    let s = (target as f64).sqrt().round() as u32;
    let object = generators::ellipsoid(&EllipsoidParameters {
        longitude_segments: s,
        latitude_segments: s,
        ..EllipsoidParameters::default()
    })
    .expect("ellipsoid");
    Case {
        name: "ellipsoid",
        structure: Structure::Solid,
        object,
    }
}

fn main() {
    let sizes: Vec<usize> = match std::env::args().nth(1) {
        Some(s) => vec![s.parse().expect("a vertex count")],
        None => vec![200_000, 1_000_000],
    };
    println!(
        "| object | vertices | load (snapshot -> scene) | field, 1 thread | field, {} threads (worker frame) | speed-up |",
        rayon::current_num_threads()
    );
    println!("|---|---|---|---|---|---|");
    for &n in &sizes {
        for case in [ring(n), ellipsoid(n)] {
            let params = PhysicalParameters {
                youngs_modulus: 3.0e6,
                poisson_ratio: 0.47,
                max_contacts: 4,
                max_tools: 1,
                rebuild_tolerance: 0.0,
                structure: case.structure,
                calibration: Calibration::default(),
            };
            let anchors = AnchorSet::select(&case.object, &AnchorParameters::default()).unwrap();
            let mut snapshot = of(
                &case.object,
                &anchors,
                &InterpParameters::default(),
                SnapshotRecord {
                    name: case.name.to_owned(),
                    rate_hz: 1000.0,
                    effects: Vec::new(),
                    parameters: Vec::new(),
                    field: Default::default(),
                },
            );
            snapshot.field = field_section(&params);
            let t = Instant::now();
            let mut scene = DeformedScene::new(&snapshot, 1, None).expect("scene");
            let load_s = t.elapsed().as_secs_f64();
            // the top, pressed 1 mm with 2 N
            let (lo, hi) = case.object.bbox();
            let top = case
                .object
                .positions()
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.z.total_cmp(&b.1.z))
                .map(|(i, _)| i)
                .unwrap();
            let p = case.object.positions()[top];
            let nrm = case.object.normals()[top];
            let _ = (lo, hi);
            let load = FieldLoad {
                point: p,
                normal: nrm,
                depth: 0.001,
                radius: 0.003,
                force: -nrm.into_inner() * 2.0,
            };
            let mut frame = AnchorFrame {
                contact_count: 1,
                ..AnchorFrame::default()
            };
            frame.contacts[0] = ContactRegion {
                point: [p.x, p.y, p.z],
                normal: [nrm.x, nrm.y, nrm.z],
                depth: load.depth,
                radius: load.radius,
                force: [load.force.x, load.force.y, load.force.z],
                ..ContactRegion::default()
            };
            let model = PhysicalSkeletonModel::new(case.object.clone(), anchors, params).unwrap();
            let mut out = vec![Vec3::zeros(); case.object.vertex_count()];
            let mut one = Vec::new();
            let mut all = Vec::new();
            for k in 0..10 {
                let t = Instant::now();
                model.surface_field(&[load], &mut out);
                let a = t.elapsed().as_secs_f64();
                let t = Instant::now();
                scene.apply(&frame);
                let b = t.elapsed().as_secs_f64();
                if k > 0 {
                    one.push(a);
                    all.push(b);
                }
            }
            // the worker's field is the model's, bit for bit
            assert!(
                scene.displacement().iter().zip(&out).all(|(a, b)| a == b),
                "the chunked field differs from the whole field"
            );
            let (one, all) = (median(one), median(all));
            println!(
                "| {} | {} | {:.2} s | {:.1} ms | {:.1} ms | {:.2} |",
                case.name,
                case.object.vertex_count(),
                load_s,
                one * 1e3,
                all * 1e3,
                one / all
            );
        }
    }
}
