//! Issue 13 (contact part): the tick's contact detection costs the same at any mesh size.
//!
//! The bug: the contact test visited every vertex on every tick, so the servo tick's cost
//! followed the vertex count (a 200 000-vertex ellipsoid missed 2014 ticks in 5 s). Detection
//! now goes through the bounding-volume hierarchy of the triangles; the tracker counts the
//! boxes and triangles its queries visit ([`ContactTracker::work`]), and this test holds the
//! count under a bound that does not depend on the mesh: counted, not timed.
//!
//! The meshes are the generator's ellipsoid (120 x 120 x 80 mm) at its default 2016
//! triangles and refined to about 1 000 000 vertices in a release build (50 000 in a debug
//! build, where building the object of a million takes minutes; run
//! `cargo test --release -p deform-core --test lib issue_13` for the million, about 20 s).

use deform_core::contact::{ContactTracker, Probe, ToolState};
use deform_core::math::{Iso3, Real, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators::{EllipsoidParameters, ellipsoid};

/// Most triangles one tick may test for one tool (a sphere: one crossing and one nearest
/// query); the bound of issue 13's "for example <= 64".
const TRIANGLES_PER_TICK: u32 = 64;

fn refined(segments: u32) -> ElasticObject {
    ellipsoid(&EllipsoidParameters {
        longitude_segments: segments,
        latitude_segments: segments,
        ..EllipsoidParameters::default()
    })
    .unwrap()
}

/// The most boxes and triangles a tick visits while a 10 mm sphere presses the ellipsoid's
/// flank (its equator at x = 60 mm) 0 to 3 mm deep, slides 10 mm along it at 2 mm per tick
/// (2 m/s at 1 kHz) and leaves.
fn worst_tick(o: &ElasticObject, t: &mut ContactTracker) -> (u32, u32) {
    let (side, z) = (0.060, 0.040);
    let r = 0.010;
    let (mut nodes, mut triangles) = (0, 0);
    let mut poses = Vec::new();
    for i in 0..=30 {
        poses.push(Iso3::translation(side + r - 1e-4 * i as Real, 0.0, z));
    }
    for i in 0..=5 {
        poses.push(Iso3::translation(
            side + r - 0.003,
            0.0,
            z + 0.002 * i as Real,
        ));
    }
    poses.push(Iso3::translation(side + 0.05, 0.0, z));
    for pose in poses {
        let _ = t.update(
            o,
            &[ToolState {
                world_t_tool: pose,
                probe: Probe::Sphere { radius: r },
                velocity: Vec3::zeros(),
            }],
        );
        nodes = nodes.max(t.work().nodes);
        triangles = triangles.max(t.work().triangles);
    }
    assert!(t.regions().is_empty());
    (nodes, triangles)
}

#[test]
fn the_contact_work_per_tick_is_bounded_independently_of_the_vertex_count() {
    let small = refined(48);
    let segments = if cfg!(debug_assertions) { 225 } else { 1001 };
    let large = refined(segments);
    assert!(
        large.vertex_count()
            >= if cfg!(debug_assertions) {
                50_000
            } else {
                1_000_000
            }
    );
    let mut small_tracker = ContactTracker::new(&small, 4).unwrap();
    let mut large_tracker = ContactTracker::new(&large, 4).unwrap();
    let (small_nodes, small_tris) = worst_tick(&small, &mut small_tracker);
    let (large_nodes, large_tris) = worst_tick(&large, &mut large_tracker);
    let depth = large_tracker.bvh().depth();
    println!(
        "{} vertices: {small_nodes} boxes, {small_tris} triangles; {} vertices (depth {depth}): {large_nodes} boxes, {large_tris} triangles",
        small.vertex_count(),
        large.vertex_count()
    );
    assert!(small_tris > 0 && large_tris > 0, "the press was detected");
    assert!(
        large_tris <= TRIANGLES_PER_TICK,
        "{large_tris} triangles in one tick"
    );
    assert!(
        small_tris <= TRIANGLES_PER_TICK,
        "{small_tris} triangles in one tick"
    );
    // boxes: O(log T) - a few per level of the tree, per query
    assert!(
        large_nodes <= 16 * depth,
        "{large_nodes} boxes at depth {depth}"
    );
}
