//! Contact detection and region-tracking tests on the paper's ring (docs/model.md §3.1-3.2).
//!
//! Reference values: the ring is the default torus (major radius 60 mm, tube radius 10 mm,
//! standing in the xz plane on the origin), so its top is (0, 0, 0.140) with outward normal +z.

use deform_core::contact::{ContactTracker, Probe, ToolState, closest_point_on_triangle};
use deform_core::math::{Iso3, Point3, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators::{self, RingParameters};
use proptest::prelude::*;

fn ring() -> ElasticObject {
    generators::ring(&RingParameters::default()).unwrap()
}

fn tracker(o: &ElasticObject, max: usize) -> ContactTracker {
    ContactTracker::new(o, max).unwrap()
}

/// A sphere of radius 10 mm whose lowest point is `depth` below the ring's top at angle `phi`
/// (measured in the ring plane from the top).
fn sphere_at(phi: f64, depth: f64) -> ToolState {
    let (r, top) = (0.010, 0.070);
    let dir = Vec3::new(phi.sin(), 0.0, phi.cos());
    let c = Point3::new(0.0, 0.0, 0.070) + dir * (top + r - depth);
    ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: r },
        velocity: Vec3::zeros(),
    }
}

#[test]
fn sphere_and_capsule_distances_are_analytic() {
    let s = Probe::Sphere { radius: 0.5 };
    let pose = Iso3::translation(1.0, 0.0, 0.0);
    assert!((s.distance(&pose, &Point3::new(3.0, 0.0, 0.0)).distance - 1.5).abs() < 1e-15);
    let c = Probe::Capsule {
        radius: 0.1,
        half_length: 1.0,
    };
    // Rotate the tool so that its z axis points along world x.
    let pose = Iso3::new(
        Vec3::zeros(),
        Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
    );
    let side = c.distance(&pose, &Point3::new(0.5, 0.3, 0.0));
    assert!((side.distance - 0.2).abs() < 1e-12);
    assert!((side.curvature - 5.0).abs() < 1e-12);
    let cap = c.distance(&pose, &Point3::new(1.5, 0.0, 0.0));
    assert!((cap.distance - 0.4).abs() < 1e-12);
    assert!((cap.curvature - 10.0).abs() < 1e-12);
    assert!(!Probe::Sphere { radius: -1.0 }.is_valid());
    assert!(
        !Probe::Capsule {
            radius: 1.0,
            half_length: f64::NAN
        }
        .is_valid()
    );
}

#[test]
fn pressing_the_top_of_the_ring_gives_one_region_at_the_top() {
    let o = ring();
    let mut t = tracker(&o, 4);
    let depth = 2e-3;
    let ev = t.update(&o, &[sphere_at(0.0, depth)]);
    assert_eq!(ev.created, 1);
    let r = t.regions();
    assert_eq!(r.len(), 1);
    let r = r[0];
    assert!(
        (r.point - Point3::new(0.0, 0.0, 0.140)).norm() < 5e-4,
        "{:?}",
        r.point
    );
    assert!(r.normal.dot(&Vec3::z()) > 0.999);
    // The depth is measured at vertices: within the tessellation sagitta of the true depth.
    assert!((r.depth - depth).abs() < 5e-4, "depth {}", r.depth);
    assert!(r.area > 0.0 && r.radius >= t.mean_edge_length());
    assert_eq!(r.face_vertices, o.mesh().triangles()[r.face as usize]);
}

#[test]
fn a_region_keeps_its_id_while_it_moves_and_is_released_when_the_tool_leaves() {
    let o = ring();
    let mut t = tracker(&o, 4);
    let _ = t.update(&o, &[sphere_at(0.0, 2e-3)]);
    let id = t.regions()[0].id;
    for i in 1..10 {
        let ev = t.update(&o, &[sphere_at(0.003 * i as f64, 2e-3 + 1e-4 * i as f64)]);
        assert_eq!(ev.created, 0);
        assert_eq!(t.regions().len(), 1);
        assert_eq!(t.regions()[0].id, id);
        assert!(!t.regions()[0].created);
    }
    let ev = t.update(&o, &[sphere_at(0.0, -1e-3)]);
    assert_eq!(ev.released, 1);
    assert!(t.regions().is_empty());
    let _ = t.update(&o, &[sphere_at(0.0, 2e-3)]);
    assert_ne!(t.regions()[0].id, id, "a released id is never reused");
}

#[test]
fn regions_stay_in_formation_order_and_release_keeps_the_order_of_the_rest() {
    let o = ring();
    let mut t = tracker(&o, 4);
    let a = 0.9; // about 52 degrees from the top
    let _ = t.update(&o, &[sphere_at(a, 2e-3), sphere_at(-a, -1e-3)]);
    let _ = t.update(
        &o,
        &[
            sphere_at(a, 2e-3),
            sphere_at(-a, 2e-3),
            sphere_at(0.0, -1e-3),
        ],
    );
    let _ = t.update(
        &o,
        &[
            sphere_at(a, 2e-3),
            sphere_at(-a, 2e-3),
            sphere_at(0.0, 2e-3),
        ],
    );
    let tools: Vec<u16> = t.regions().iter().map(|r| r.tool).collect();
    assert_eq!(tools, vec![0, 1, 2]);
    let ids: Vec<u32> = t.regions().iter().map(|r| r.id).collect();
    assert!(ids[0] < ids[1] && ids[1] < ids[2]);
    let _ = t.update(
        &o,
        &[
            sphere_at(a, 2e-3),
            sphere_at(-a, -1e-3),
            sphere_at(0.0, 2e-3),
        ],
    );
    let after: Vec<u32> = t.regions().iter().map(|r| r.id).collect();
    assert_eq!(after, vec![ids[0], ids[2]]);
}

#[test]
fn more_regions_than_capacity_are_dropped_and_counted() {
    let o = ring();
    let mut t = tracker(&o, 1);
    let ev = t.update(&o, &[sphere_at(0.9, 2e-3), sphere_at(-0.9, 2e-3)]);
    assert_eq!(ev.created, 1);
    assert_eq!(ev.dropped, 1);
    assert_eq!(t.regions().len(), 1);
}

#[test]
fn non_finite_tools_are_ignored() {
    let o = ring();
    let mut t = tracker(&o, 2);
    let mut bad = sphere_at(0.0, 2e-3);
    bad.world_t_tool.translation.vector.x = f64::NAN;
    let _ = t.update(&o, &[bad]);
    assert!(t.regions().is_empty());
}

#[test]
fn an_object_other_than_the_trackers_is_not_looked_at() {
    let o = ring();
    let mut t = tracker(&o, 2);
    let _ = t.update(&o, &[sphere_at(0.0, 2e-3)]);
    assert_eq!(t.regions().len(), 1);
    let other = generators::holed_cylinder(&Default::default()).unwrap();
    assert_ne!(other.vertex_count(), o.vertex_count());
    let ev = t.update(&other, &[sphere_at(0.0, 2e-3)]);
    assert_eq!(ev, Default::default());
    assert!(t.regions().is_empty());
}

#[test]
fn bad_tracker_inputs_are_typed_errors() {
    use deform_core::contact::ContactTrackerBuildError as E;
    let o = ring();
    assert_eq!(ContactTracker::new(&o, 0).unwrap_err(), E::BadCapacity);
    assert_eq!(
        ContactTracker::new(&o, u16::MAX as usize + 1).unwrap_err(),
        E::BadCapacity
    );
    assert!(ContactTracker::new(&o, u16::MAX as usize).is_ok());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn closest_point_on_triangle_is_no_farther_than_any_sampled_triangle_point(
        p in (-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0),
        q in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
    ) {
        let (a, b, c) = (Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.2, 0.0), Point3::new(0.3, 1.0, 0.4));
        let p = Point3::new(p.0, p.1, p.2);
        let x = closest_point_on_triangle(&p, &a, &b, &c);
        let d = (x - p).norm();
        // x lies in the triangle's plane and inside it (barycentric >= 0).
        let n = (b - a).cross(&(c - a));
        prop_assert!((x - a).dot(&n).abs() < 1e-12);
        // Sample the triangle with the barycentric point from q.
        let (u, v) = (q.0.abs(), q.1.abs());
        let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
        let s = a + (b - a) * u + (c - a) * v;
        prop_assert!(d <= (s - p).norm() + 1e-12);
    }
}

/// A capsule along x through the ring's hole at the ring's centre height: it cuts the tube on
/// both sides (x = +-50..60 mm), so one tool makes two regions; a radius of 52 mm makes it
/// touch the whole hole surface, one connected region.
fn capsule_through_hole(radius: f64) -> ToolState {
    ToolState {
        world_t_tool: Iso3::new(
            Vec3::new(0.0, 0.0, 0.070),
            Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
        ),
        probe: Probe::Capsule {
            radius,
            half_length: 0.055,
        },
        velocity: Vec3::zeros(),
    }
}

#[test]
fn a_merge_keeps_the_older_id_and_a_split_gives_the_rest_a_new_id() {
    let o = ring();
    let mut t = tracker(&o, 4);
    let _ = t.update(&o, &[capsule_through_hole(0.004)]);
    assert_eq!(t.regions().len(), 2, "one tool, two separate patches");
    let (old, young) = (t.regions()[0].id, t.regions()[1].id);
    assert!(t.regions().iter().all(|r| r.tool == 0));
    let ev = t.update(&o, &[capsule_through_hole(0.052)]);
    assert_eq!(t.regions().len(), 1, "the patches joined");
    assert_eq!(t.regions()[0].id, old, "a merge keeps the older id");
    assert_eq!((ev.created, ev.released), (0, 1));
    let ev = t.update(&o, &[capsule_through_hole(0.004)]);
    assert_eq!(t.regions().len(), 2);
    assert_eq!(ev.created, 1);
    let ids: Vec<u32> = t.regions().iter().map(|r| r.id).collect();
    assert_eq!(ids[0], old, "the old region stays first");
    assert!(ids[1] > young, "the split-off part is a new region");
}
