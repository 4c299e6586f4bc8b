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

/// The proxy's query is bounded too: a 4 mm sphere crosses the half shell's 10 mm wall in one
/// tick (20 mm at 2 m/s in a 10 ms tick) at 45 degrees up its flank, ends 2 mm past the inner
/// surface, is held there for 5 ticks and pulled back out; at the shell's 5 428 triangles and
/// refined to about 1 000 000 vertices (release; 50 000 in debug). The held query skips the
/// far side's triangles by the normal cones of the hierarchy's nodes.
#[test]
fn the_proxy_of_a_probe_through_a_thin_wall_costs_the_same_at_any_mesh_size() {
    use deform_core::math::Point3;
    use deform_core::mesh::generators::{HalfShellParameters, half_ellipse_shell};
    let segments = if cfg!(debug_assertions) { 160 } else { 707 };
    for shell in [
        half_ellipse_shell(&HalfShellParameters::default()).unwrap(),
        half_ellipse_shell(&HalfShellParameters {
            longitude_segments: segments,
            latitude_segments: segments,
            ..HalfShellParameters::default()
        })
        .unwrap(),
    ] {
        let (a, c, r) = (0.130, 0.100, 0.004);
        let phi = std::f64::consts::FRAC_PI_4;
        let on = Point3::new(a * phi.cos(), 0.0, c * phi.sin());
        let n = Vec3::new(on.x / (a * a), 0.0, on.z / (c * c)).normalize();
        let start = on + n * (r + 0.001);
        let end = start - n * 0.020;
        let mut t = ContactTracker::new(&shell, 4).unwrap();
        let mut worst = 0;
        let mut path = vec![start];
        path.extend([end; 6]);
        path.push(start);
        for (i, c) in path.iter().enumerate() {
            let tool = ToolState {
                world_t_tool: Iso3::translation(c.x, c.y, c.z),
                probe: Probe::Sphere { radius: r },
                velocity: Vec3::zeros(),
            };
            let _ = t.update(&shell, &[tool]);
            worst = worst.max(t.work().triangles);
            if (1..7).contains(&i) {
                assert!(t.is_held(0), "tick {i}: not held");
                let g = t.regions()[0];
                assert!(g.normal.dot(&n) > 0.9, "tick {i}: felt from the far side");
                assert!(g.depth > 0.015, "tick {i}: depth {}", g.depth);
            }
        }
        println!("{} vertices: {worst} triangles", shell.vertex_count());
        assert!(t.regions().is_empty() && !t.is_held(0));
        assert!(worst <= TRIANGLES_PER_TICK, "{worst} triangles in one tick");
    }
}
