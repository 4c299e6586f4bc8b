//! `BeamSkeletonModel::step` allocates nothing after `new` (docs/runtime.md
//! §2): 10 000 steps of press-slide-hold-release on the paper's ring, twice over, with region
//! creation, skeleton rebuilds and release, counted by a global allocator.
//!
//! This is its own test binary because a global allocator is per binary.

use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Vec3};
use deform_core::mesh::generators;
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use deform_core::physics::TickOutput;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

/// Probe centre for tick `i` of a 5000-tick cycle: press 1500, slide and hold 2000, release 1500.
fn tool_at(i: usize) -> ToolState {
    let (top, radius, max_depth) = (0.140, 0.010, 3.0e-3);
    let k = i % 5000;
    let (depth, slide) = if k < 1500 {
        (max_depth * k as f64 / 1500.0 - 2e-4, 0.0)
    } else if k < 3500 {
        // Slide 8 mm along the ring and back: P moves, skeletons rebuild.
        let s = (k - 1500) as f64 / 2000.0;
        (max_depth, 0.008 * (std::f64::consts::PI * s).sin())
    } else {
        (max_depth * (1.0 - (k - 3500) as f64 / 1500.0) - 2e-4, 0.0)
    };
    ToolState {
        world_t_tool: Iso3::translation(slide, 0.0, top + radius - depth),
        probe: Probe::Sphere { radius },
        velocity: Vec3::zeros(),
    }
}

#[test]
fn ten_thousand_steps_of_press_hold_release_allocate_nothing() {
    let ring = generators::ring(&Default::default()).unwrap();
    let mut model = BeamSkeletonModel::new(ring, &ModelParameters::default()).unwrap();
    let mut out = TickOutput::for_physics(&model, 2);
    let far = ToolState {
        world_t_tool: Iso3::translation(0.0, 0.0, 1.0),
        ..tool_at(0)
    };
    let mut rebuilds = 0usize;
    let mut max_force: f64 = 0.0;
    let mut faults = 0usize;
    // The counter counts: one deliberate allocation is seen, then the counter is reset.
    counting_alloc::arm();
    let probe = std::hint::black_box(Box::new(1u64));
    drop(probe);
    assert_eq!(counting_alloc::take(), 1);
    for i in 0..10_000 {
        let tools = [tool_at(i), far];
        model.step(&tools, &mut out);
        rebuilds += out.regions.iter().filter(|r| r.rebuilt).count();
        max_force = max_force.max(out.tool_forces[0].norm());
        faults += usize::from(out.faults.any());
    }
    counting_alloc::disarm();
    let allocations = counting_alloc::allocations();
    // The run exercised what it claims to: contact, rebuilds while sliding, release.
    assert!(max_force > 1.0, "the probe never pressed: {max_force} N");
    assert!(rebuilds > 4, "only {rebuilds} skeleton builds");
    assert!(out.regions.is_empty(), "released at the end");
    assert_eq!(faults, 0);
    assert_eq!(allocations, 0, "step allocated {allocations} times");
}

/// The precomputed tier's step allocates nothing either (synthetic tables: their values do not
/// change the work per tick).
#[test]
fn precomputed_tier_steps_allocate_nothing() {
    use deform_core::anchors::{AnchorParameters, AnchorSet};
    use deform_core::physics::Physics;
    use deform_core::precomputed::{PrecomputedModel, PrecomputedParameters, ResponseTables};
    let ring = generators::ring(&Default::default()).unwrap();
    let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
    let nv = ring.vertex_count();
    let tables = ResponseTables {
        vertices: nv,
        anchors: anchors.len(),
        normal_compliance: vec![1.0e-3; nv],
        anchor_response: vec![
            [1.0e-4, 0.0, 0.0, 0.0, 1.0e-4, 0.0, 0.0, 0.0, 1.0e-4];
            nv * anchors.len()
        ],
    };
    let params = PrecomputedParameters {
        youngs_modulus: 3.0e6,
        poisson_ratio: 0.47,
        max_contacts: 2,
        max_tools: 2,
    };
    let mut model = PrecomputedModel::new(ring, anchors, tables, params).unwrap();
    let mut out = TickOutput::for_physics(&model, 2);
    let far = ToolState {
        world_t_tool: Iso3::translation(0.0, 0.0, 1.0),
        ..tool_at(0)
    };
    let mut max_force: f64 = 0.0;
    counting_alloc::arm();
    for i in 0..10_000 {
        model.step(&[tool_at(i), far], &mut out);
        max_force = max_force.max(out.tool_forces[0].norm());
    }
    counting_alloc::disarm();
    let allocations = counting_alloc::allocations();
    assert!(max_force > 0.1, "the probe never pressed: {max_force} N");
    assert_eq!(allocations, 0, "step allocated {allocations} times");
    // the worker's frame for this tier: the load-path field through the tier's anchors
    use deform_core::interp::{InterpParameters, SurfaceInterpolator};
    use deform_core::math::Point3;
    use deform_core::physical::{Calibration, PhysicalParameters, RingGeometry, Structure};
    use deform_core::surface::TierSurface;
    use deform_core::tiers::SceneModel;
    model.step(&[tool_at(2000), far], &mut out);
    assert!(!out.regions.is_empty(), "the probe holds a region");
    let model = SceneModel::Precomputed(model);
    let interp = SurfaceInterpolator::new(
        model.object(),
        model.anchors(),
        &InterpParameters {
            max_contacts: 2,
            ..InterpParameters::default()
        },
    )
    .unwrap();
    let skeleton = PhysicalParameters {
        youngs_modulus: 3.0e6,
        poisson_ratio: 0.47,
        max_contacts: 2,
        max_tools: 2,
        rebuild_tolerance: 5.0e-4,
        structure: Structure::Ring(RingGeometry {
            centre: Point3::new(0.0, 0.0, 0.070),
            axis: Vec3::y_axis(),
            major_radius: 0.060,
            tube_radius: 0.010,
        }),
        calibration: Calibration::default(),
    };
    let mut surface = TierSurface::new(&model, interp, Some(skeleton), 2).unwrap();
    let mut field = vec![Vec3::zeros(); model.object().vertex_count()];
    counting_alloc::arm();
    surface.draw(&model, &out.regions, &out.anchor_displacements, &mut field);
    counting_alloc::disarm();
    let allocations = counting_alloc::allocations();
    assert_eq!(allocations, 0, "the surface allocated {allocations} times");
    assert!(field.iter().any(|u| u.norm() > 0.0), "the surface moves");
}

/// The skeleton tier's step allocates nothing either, on each of its structures (ring, shell,
/// tube, solid), with region creation, response rebuilds while the probe slides, release, and a second
/// region held throughout (the coupled solve of several regions).
#[test]
fn skeleton_tier_steps_allocate_nothing() {
    use deform_core::anchors::{AnchorParameters, AnchorSet};
    use deform_core::math::Point3;
    use deform_core::physical::{
        Calibration, PhysicalParameters, PhysicalSkeletonModel, RingGeometry, Structure,
        TubeGeometry,
    };
    use deform_core::physics::Physics;
    let ring = generators::ring(&Default::default()).unwrap();
    let ring_structure = Structure::Ring(RingGeometry {
        centre: Point3::new(0.0, 0.0, 0.070),
        axis: Vec3::y_axis(),
        major_radius: 0.060,
        tube_radius: 0.010,
    });
    for structure in [
        ring_structure,
        Structure::Shell { wall: 0.02 },
        // the ring's geometry read as a tube standing on z = 0 (any geometry exercises the code)
        Structure::Tube(TubeGeometry {
            base: Point3::origin(),
            axis: Vec3::z_axis(),
            outer_radius: 0.070,
            inner_radius: 0.050,
            height: 0.140,
        }),
        Structure::Solid,
    ] {
        let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
        let params = PhysicalParameters {
            youngs_modulus: 3.0e6,
            poisson_ratio: 0.47,
            max_contacts: 2,
            max_tools: 2,
            rebuild_tolerance: 5.0e-4,
            structure,
            calibration: Calibration::default(),
        };
        let mut model = PhysicalSkeletonModel::new(ring.clone(), anchors, params).unwrap();
        let mut out = TickOutput::for_physics(&model, 2);
        // a second probe held 1 mm into the ring's outer side: two regions, the coupled solve
        let side = ToolState {
            world_t_tool: Iso3::translation(0.079, 0.0, 0.070),
            ..tool_at(0)
        };
        let mut max_force: f64 = 0.0;
        counting_alloc::arm();
        for i in 0..10_000 {
            model.step(&[tool_at(i), side], &mut out);
            max_force = max_force.max(out.tool_forces[0].norm());
        }
        counting_alloc::disarm();
        let allocations = counting_alloc::allocations();
        let name = structure.name();
        assert!(
            max_force > 0.1,
            "{name}: the probe never pressed: {max_force} N"
        );
        assert!(
            model.builds() > 2,
            "{name}: the slide rebuilds the responses"
        );
        assert_eq!(allocations, 0, "{name}: step allocated {allocations} times");
        // the worker's frame: the tier's surface field for this tick's regions
        let loads: Vec<_> = out.regions.iter().map(|r| r.field_load()).collect();
        assert!(!loads.is_empty(), "{name}: the side probe holds a region");
        let mut field = vec![Vec3::zeros(); model.object().vertex_count()];
        counting_alloc::arm();
        model.surface_field(&loads, &mut field);
        counting_alloc::disarm();
        let allocations = counting_alloc::allocations();
        assert_eq!(
            allocations, 0,
            "{name}: the field allocated {allocations} times"
        );
        assert!(
            field.iter().any(|u| u.norm() > 0.0),
            "{name}: the field moves"
        );
    }
}

/// The contact tracker's update allocates nothing either with its new structures: the queries
/// of the bounding-volume hierarchy, the proxy holding a probe that crosses a thin wall in one
/// tick, a capsule queried piece by piece, several tools and regions forming, merging and
/// releasing - 10 000 updates (5 000 of each tracker).
#[test]
fn contact_tracker_updates_allocate_nothing() {
    use deform_core::contact::ContactTracker;
    use deform_core::math::{Point3, Real};
    use deform_core::mesh::{ElasticObject, SurfaceKind, TriMesh};
    // a 100 x 100 x 10 mm plate, two triangles per face
    let p: Vec<Point3> = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 != 0 { 0.1 } else { 0.0 },
                if i & 2 != 0 { 0.1 } else { 0.0 },
                if i & 4 != 0 { 0.01 } else { 0.0 },
            )
        })
        .collect();
    let mut t = Vec::new();
    for [a, b, c, d] in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        t.push([a, b, c]);
        t.push([a, c, d]);
    }
    let support = p.iter().map(|q| q.z == 0.0).collect();
    let surface = vec![SurfaceKind::Outer; 8];
    let plate = ElasticObject::new("plate", TriMesh::new(p, t).unwrap(), surface, support).unwrap();
    let ring = generators::ring(&Default::default()).unwrap();
    let mut on_plate = ContactTracker::new(&plate, 4).unwrap();
    let mut on_ring = ContactTracker::new(&ring, 4).unwrap();
    let sphere = |c: Point3, r: Real| ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: r },
        velocity: Vec3::zeros(),
    };
    let capsule = |i: usize| ToolState {
        world_t_tool: Iso3::new(
            Vec3::new(0.0, 0.0, 0.070),
            Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
        ),
        probe: Probe::Capsule {
            // 4 or 6 mm (two patches in the hole) and, 2 ticks in 100, 52 mm (one patch
            // filling it: a merge, then a split)
            radius: match i % 100 {
                0..50 => 0.004,
                50..52 => 0.052,
                _ => 0.006,
            },
            half_length: 0.055,
        },
        velocity: Vec3::zeros(),
    };
    let (mut held, mut regions, mut work) = (0usize, 0usize, 0u64);
    counting_alloc::arm();
    for i in 0..5_000 {
        // through the plate in one tick (20 mm), hold, back
        let z = if i % 20 < 10 { 0.016 } else { -0.004 };
        let _ = on_plate.update(&plate, &[sphere(Point3::new(0.05, 0.05, z), 0.005)]);
        held += usize::from(on_plate.is_held(0));
        work += u64::from(on_plate.work().triangles);
        let _ = on_ring.update(&ring, &[tool_at(i), capsule(i)]);
        regions += on_ring.regions().len();
        work += u64::from(on_ring.work().triangles);
    }
    counting_alloc::disarm();
    let allocations = counting_alloc::allocations();
    assert!(held > 500, "the proxy held {held} times");
    assert!(regions > 5_000, "{regions} regions");
    assert!(work > 0);
    assert_eq!(allocations, 0, "update allocated {allocations} times");
}
