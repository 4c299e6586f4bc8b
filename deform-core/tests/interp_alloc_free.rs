//! `SurfaceInterpolator::apply`, `ElasticObject::section` and the point queries allocate
//! nothing after construction (docs/runtime.md §2), counted by a
//! global allocator over many frames with contacts, on the paper's half shell.
//!
//! Its own test binary because a global allocator is per binary.

use deform_core::anchors::{AnchorParameters, AnchorSet};
use deform_core::interp::{ContactInfluence, Falloff, InterpParameters, SurfaceInterpolator};
use deform_core::math::{Point3, UnitVec3, Vec3};
use deform_core::mesh::generators;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn interpolation_sections_and_queries_allocate_nothing() {
    let shell = generators::half_ellipse_shell(&Default::default()).unwrap();
    let anchors = AnchorSet::select(&shell, &AnchorParameters::half_shell()).unwrap();
    let mut interps: Vec<SurfaceInterpolator> = [Falloff::Logarithmic, Falloff::Linear]
        .into_iter()
        .map(|falloff| {
            let p = InterpParameters {
                falloff,
                max_contacts: 2,
                ..Default::default()
            };
            SurfaceInterpolator::new(&shell, &anchors, &p).unwrap()
        })
        .collect();
    let mut out = vec![Vec3::zeros(); shell.vertex_count()];
    let mut u = vec![Vec3::zeros(); anchors.len()];
    let mut ws = shell.section_workspace();
    let mut admissible: Vec<usize> = Vec::with_capacity(anchors.len());
    let mut moved = 0.0f64;
    let mut loops = 0usize;
    let mut inside = 0usize;

    counting_alloc::arm();
    let probe = std::hint::black_box(Box::new(1u64));
    drop(probe);
    assert_eq!(counting_alloc::take(), 1, "the counter counts");
    for frame in 0..200 {
        let t = frame as f64 / 200.0;
        for (j, d) in u.iter_mut().enumerate() {
            *d = Vec3::new(0.0, 0.0, -1e-3 * t * (j % 5) as f64);
        }
        let a = 0.6 * t;
        let contacts = [
            ContactInfluence {
                point: Point3::new(0.130 * a.sin() * 0.5, 0.0, 0.100 * a.cos()),
                displacement: Vec3::new(0.0, 0.0, -3e-3 * t),
                radius: 0.006,
            },
            ContactInfluence {
                point: Point3::new(0.0, 0.09, 0.06),
                displacement: Vec3::new(0.0, -1e-3, 0.0),
                radius: 0.004,
            },
        ];
        let interp = &mut interps[frame % 2];
        interp.apply(&u, &contacts[..1 + frame % 2], &mut out);
        moved = moved.max(out.iter().map(|o| o.norm()).fold(0.0, f64::max));

        let normal = UnitVec3::new_normalize(Vec3::new(a.cos(), a.sin(), 0.0));
        let sec = shell.section(&Point3::new(0.0, 0.0, 0.05), &normal, &mut ws);
        loops += sec.loops().len();

        let sp = shell.closest_point(&contacts[0].point);
        inside += usize::from(shell.contains(&Point3::new(0.0, 0.0, 0.095)));
        inside += usize::from(shell.segment_inside(&sp.point, &anchors.as_slice()[0].position));
        admissible.clear();
        anchors.admissible(&sp.point, 0.03, &mut admissible);
    }
    counting_alloc::disarm();
    let allocations = counting_alloc::allocations();
    // The run exercised what it claims to.
    assert!(moved > 2e-3, "nothing moved: {moved}");
    assert!(loops >= 200, "sections found {loops} loops");
    assert!(inside >= 200, "the inside point was not inside");
    assert!(!admissible.is_empty());
    assert_eq!(allocations, 0, "allocated {allocations} times");
}
