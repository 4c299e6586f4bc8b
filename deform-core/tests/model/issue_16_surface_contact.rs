//! Issue 16: the probe is felt wherever it touches the surface, not only where a vertex is.
//!
//! The bug: contact was found from the vertices inside the probe only. A holed cylinder lying
//! flat (outer radius 60 mm, hole 40 mm, height 20 mm) pressed 2 mm on its top face halfway
//! between the rings by the 10 mm sphere gave 0 N for the whole press - the face's triangles
//! are 20 mm wide and no vertex lay inside the probe - and a fast probe could cross a thin wall
//! between two ticks and be felt from the far side. Contact now comes from the triangles (the
//! contact module's docs), with a proxy that holds a probe whose centre crossed the surface.
//!
//! Reference values are geometric: the meshes below are built here with known faces (a cube,
//! a 10 mm plate, a prism of long sliver triangles), so depths and normals are known exactly;
//! force ratios are bounded by the Hertz factor `sqrt(R_eff)` of the two presses'
//! curvatures (force module: `c = (4/3) E* sqrt(R_eff)`).

use std::path::Path;

use deform_core::contact::{ContactTracker, Probe, ToolState, closest_point_on_triangle};
use deform_core::math::{Iso3, Point3, Real, Vec3};
use deform_core::mesh::generators::{self, HoledCylinderParameters};
use deform_core::mesh::{ElasticObject, SurfaceKind, TriMesh};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use deform_core::physics::{Physics, TickOutput};
use deform_core::precomputed::series_force;
use deform_core::scene::Scene;
use proptest::prelude::*;

const R: Real = 0.010;

fn sphere_at(c: Point3, r: Real) -> ToolState {
    ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: r },
        velocity: Vec3::zeros(),
    }
}

/// A closed object from a triangle list: the vertices at the lowest z are support.
fn object(name: &str, positions: Vec<Point3>, triangles: Vec<[u32; 3]>) -> ElasticObject {
    let zmin = positions
        .iter()
        .map(|p| p.z)
        .fold(Real::INFINITY, Real::min);
    let support = positions.iter().map(|p| p.z <= zmin + 1e-9).collect();
    let surface = vec![SurfaceKind::Outer; positions.len()];
    let mesh = TriMesh::new(positions, triangles).unwrap();
    ElasticObject::new(name, mesh, surface, support).unwrap()
}

/// An axis-aligned box `[0, sx] x [0, sy] x [0, sz]`, two triangles per face (12), outward.
pub fn cuboid(sx: Real, sy: Real, sz: Real) -> ElasticObject {
    let p = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 != 0 { sx } else { 0.0 },
                if i & 2 != 0 { sy } else { 0.0 },
                if i & 4 != 0 { sz } else { 0.0 },
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1], // z = 0, normal -z
        [4, 5, 7, 6], // z = sz, +z
        [0, 1, 5, 4], // y = 0, -y
        [2, 6, 7, 3], // y = sy, +y
        [0, 4, 6, 2], // x = 0, -x
        [1, 3, 7, 5], // x = sx, +x
    ];
    let mut t = Vec::new();
    for [a, b, c, d] in quads {
        t.push([a, b, c]);
        t.push([a, c, d]);
    }
    object("box", p, t)
}

/// A prism `length` long along x over an equilateral triangle of side `side` (z up): its three
/// long faces are two sliver triangles each (aspect length/side), the ends one triangle each.
pub fn sliver_prism(length: Real, side: Real) -> ElasticObject {
    let h = side * 3f64.sqrt() / 2.0;
    let section = [(0.0, 0.0), (side, 0.0), (0.5 * side, h)];
    let mut p = Vec::new();
    for x in [0.0, length] {
        for (y, z) in section {
            p.push(Point3::new(x, y, z));
        }
    }
    // ends: x = 0 (normal -x) and x = length (+x)
    let mut t = vec![[0, 2, 1], [3, 4, 5]];
    for k in 0..3u32 {
        let (a, b) = (k, (k + 1) % 3);
        t.push([a, b, b + 3]);
        t.push([a, b + 3, a + 3]);
    }
    object("sliver prism", p, t)
}

/// The face normal and area of triangle `f`.
fn face(o: &ElasticObject, f: usize) -> (Point3, Vec3, Real) {
    let [a, b, c] = o.mesh().triangles()[f].map(|v| o.positions()[v as usize]);
    let n = (b - a).cross(&(c - a));
    (
        Point3::from((a.coords + b.coords + c.coords) / 3.0),
        n.normalize(),
        0.5 * n.norm(),
    )
}

fn largest_face(o: &ElasticObject) -> usize {
    (0..o.mesh().triangle_count())
        .max_by(|a, b| face(o, *a).2.total_cmp(&face(o, *b).2))
        .unwrap()
}

/// The sphere of radius `r` whose centre sits `r - depth` out from `x` along `n`.
fn pressed(x: Point3, n: Vec3, r: Real, depth: Real) -> ToolState {
    sphere_at(x + n * (r - depth), r)
}

/// The force magnitude of a fresh press (the model first steps with the tool far away, so
/// every tier forms a new region and calibrates its law at this press).
fn force_of(model: &mut dyn Physics, tool: ToolState) -> Real {
    let mut out = TickOutput::for_physics(model, 1);
    model.step(&[sphere_at(Point3::new(1e3, 1e3, 1e3), R)], &mut out);
    model.step(&[tool], &mut out);
    let f = out.tool_forces[0];
    assert!(f.iter().all(|x| x.is_finite()));
    f.norm()
}

/// The Hertz radius `R_eff = 1 / (kappa_probe + max(H, 0))` of a region (force module) [m].
fn hertz_radius(o: &ElasticObject, t: &ContactTracker) -> Real {
    let g = t.regions()[0];
    1.0 / (g.probe_curvature + o.mean_curvature()[g.deepest_vertex as usize].max(0.0))
}

/// The centroid press of the largest face: finite, non-zero, growing with depth, its depth the
/// reach of the probe along the region normal (exact: a sphere whose centre is `r - d` from P
/// along the face normal reaches `s = -(r-d) cos(th) + sqrt(r^2 - (r-d)^2 sin^2(th))` along a
/// normal turned by `th` from it); and the press at that face's first vertex along its vertex
/// normal, within the Hertz factor `sqrt(R_eff)` of the two presses' curvatures (+-15 % for
/// the depths' sagitta and, in the skeleton tier, the global compliance at the two points).
fn check_press(name: &str, o: &ElasticObject, model: &mut dyn Physics) {
    check_press_with(name, o, model, None);
}

/// [`check_press`]; with `compliance` (the skeleton tier's global normal compliance at a
/// region [m/N]) the vertex press is compared with the series law's prediction from the two
/// points' curvatures and compliances instead of the Hertz factor alone.
fn check_press_with(
    name: &str,
    o: &ElasticObject,
    model: &mut dyn Physics,
    compliance: Option<&dyn Fn(&deform_core::contact::ContactRegion) -> Real>,
) {
    let f = largest_face(o);
    let (g, n, _) = face(o, f);
    let mut last = 0.0;
    let mut tracker = ContactTracker::new(o, 2).unwrap();
    for depth in [0.5e-3, 1.0e-3, 2.0e-3] {
        let tool = pressed(g, n, R, depth);
        let force = force_of(model, tool);
        assert!(
            force > last,
            "{name}: {force} N at {depth} m, {last} N before"
        );
        last = force;
        tracker.clear();
        let _ = tracker.update(o, &[tool]);
        assert_eq!(tracker.regions().len(), 1, "{name}");
        let region = tracker.regions()[0];
        assert!(
            (region.point - g).norm() < 1e-9,
            "{name}: P off the centroid"
        );
        let th = region.normal.angle(&n);
        let h = R - depth;
        let s = -h * th.cos() + (R * R - h * h * th.sin().powi(2)).sqrt();
        assert!(
            (region.depth - s).abs() < 1e-9,
            "{name}: depth {} for {s}",
            region.depth
        );
    }
    let r_centroid = hertz_radius(o, &tracker);
    let c_centroid = compliance.map(|c| c(&tracker.regions()[0]));
    let v = o.mesh().triangles()[f][0] as usize;
    let (xv, nv) = (o.positions()[v], o.normals()[v].into_inner());
    let tool = pressed(xv, nv, R, 2.0e-3);
    let force_v = force_of(model, tool);
    tracker.clear();
    let _ = tracker.update(o, &[tool]);
    let r_vertex = hertz_radius(o, &tracker);
    let hertz = match (compliance, c_centroid) {
        (Some(c), Some(c_centroid)) => {
            let e_star = 3.0e6 / (1.0 - 0.47 * 0.47);
            let c_vertex = c(&tracker.regions()[0]);
            let d_vertex = tracker.regions()[0].depth;
            // the tier's series law, d = d_Hertz(F) + c F (deform_core::precomputed)
            series_force(e_star, d_vertex, c_vertex, r_vertex)
                / series_force(e_star, 2.0e-3, c_centroid, r_centroid)
        }
        _ => (r_vertex / r_centroid).sqrt(),
    };
    let ratio = force_v / last / hertz;
    assert!(
        (0.85..1.15).contains(&ratio),
        "{name}: vertex/centroid = {} against the Hertz factor {hertz}",
        force_v / last
    );
}

fn paper(o: &ElasticObject) -> BeamSkeletonModel {
    BeamSkeletonModel::new(o.clone(), &ModelParameters::default()).unwrap()
}

#[test]
fn the_coarse_meshes_pressed_at_their_largest_face_feel_a_force_that_grows_with_depth() {
    for (name, o) in [
        ("cube 100 mm", cuboid(0.1, 0.1, 0.1)),
        ("plate 100 x 100 x 10 mm", cuboid(0.1, 0.1, 0.01)),
        ("sliver prism 300 x 20 mm", sliver_prism(0.3, 0.02)),
    ] {
        assert!(o.mesh().triangle_count() <= 12);
        check_press(name, &o, &mut paper(&o));
        // the skeleton tier: its series law with the global compliance at each point (a
        // corner of the cube is more compliant than its face's middle)
        let mut model = solid(&o);
        let probe = model.clone();
        let compliance = |g: &deform_core::contact::ContactRegion| {
            let h = o.mean_curvature()[g.deepest_vertex as usize];
            let c = probe.responses_at(&g.point, &g.normal, g.radius, h, &mut []);
            let n = g.normal.into_inner();
            n.dot(&(c * n)).max(0.0)
        };
        check_press_with(
            &format!("{name}, skeleton tier"),
            &o,
            &mut model,
            Some(&compliance),
        );
    }
}

/// The default `skeleton` tier over a mesh without a hole: a solid.
fn solid(o: &ElasticObject) -> deform_core::physical::PhysicalSkeletonModel {
    use deform_core::anchors::{AnchorParameters, AnchorSet};
    use deform_core::physical::{PhysicalParameters, PhysicalSkeletonModel, Structure};
    let anchors = AnchorSet::select(o, &AnchorParameters::default()).unwrap();
    let params = PhysicalParameters {
        youngs_modulus: 3.0e6,
        poisson_ratio: 0.47,
        max_contacts: 2,
        max_tools: 1,
        rebuild_tolerance: 5e-4,
        structure: Structure::Solid,
        calibration: Default::default(),
    };
    PhysicalSkeletonModel::new(o.clone(), anchors, params).unwrap()
}

#[test]
fn every_shipped_object_pressed_at_its_largest_face_feels_a_force_that_grows_with_depth() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let scene = Scene::load(&path).unwrap();
        let o = scene.build_object(&dir).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // the scene's own tier when it needs no precomputed tables, else the paper tier
        match scene.build_model(o.clone(), None) {
            Ok(mut model) => check_press(&name, &o, &mut model),
            Err(_) => check_press(&name, &o, &mut paper(&o)),
        }
        seen += 1;
    }
    assert!(seen >= 5, "only {seen} scenes");
}

/// The issue's press: the holed cylinder lying flat, top face at 20 mm, 2 mm deep halfway
/// between the rings (radius 50 mm) where no vertex lies within the probe.
#[test]
fn issue_16_the_coarse_top_face_of_a_flat_holed_cylinder_is_felt() {
    let o = generators::holed_cylinder(&HoledCylinderParameters {
        outer_radius: 0.060,
        inner_radius: 0.040,
        height: 0.020,
        ..HoledCylinderParameters::default()
    })
    .unwrap();
    let c = Point3::new(0.050, 0.0, 0.020 + R - 0.002);
    let inside = o.positions().iter().filter(|p| (*p - c).norm() < R).count();
    assert_eq!(inside, 0, "the issue's case: no vertex within the probe");
    let mut model = paper(&o);
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(&[sphere_at(c, R)], &mut out);
    assert_eq!(out.regions.len(), 1);
    let region = out.regions[0];
    assert!(
        (region.depth - 0.002).abs() < 1e-9,
        "depth {}",
        region.depth
    );
    assert!(region.normal.z > 1.0 - 1e-9);
    assert!(out.tool_forces[0].z > 0.1, "{} N", out.tool_forces[0].z);
}

/// Moves a sphere of radius `r` from `from` to `to` in `steps` ticks of the tracker; returns
/// per tick (held, normal z, depth, point z) of the tool's region (None without a region).
fn sweep(
    o: &ElasticObject,
    t: &mut ContactTracker,
    path: &[Point3],
    r: Real,
) -> Vec<Option<(bool, Real, Real, Point3)>> {
    path.iter()
        .map(|c| {
            let _ = t.update(o, &[sphere_at(*c, r)]);
            assert!(t.regions().len() <= 1);
            t.regions()
                .first()
                .map(|g| (g.held, g.normal.z, g.depth, g.point))
        })
        .collect()
}

/// A 10 mm plate crossed at 2 m/s: in one 10 ms tick (a late tick, 20 mm of travel: from 1 mm
/// above to 4 mm below the plate) and at 1 kHz (2 mm per tick): the probe is held on the top,
/// pushed up, its depth the travel below the top face; never a region on the bottom face.
#[test]
fn a_probe_crossing_a_10_mm_wall_is_held_on_the_side_it_came_from() {
    let plate = cuboid(0.1, 0.1, 0.01);
    let r = 0.005;
    let start = Point3::new(0.05, 0.05, 0.010 + r + 0.001);
    for (dt, ticks) in [(0.010, 1usize), (0.001, 10)] {
        let mut t = ContactTracker::new(&plate, 4).unwrap();
        let step = 2.0 * dt; // 2 m/s
        let mut path = vec![start];
        for i in 1..=ticks {
            path.push(start - Vec3::z() * (step * i as Real));
        }
        // then hold 3 ticks below the plate and come back up the same way
        for _ in 0..3 {
            path.push(*path.last().unwrap());
        }
        let down: Vec<Point3> = path.iter().rev().copied().collect();
        path.extend(down);
        let regions = sweep(&plate, &mut t, &path, r);
        for (c, g) in path.iter().zip(&regions) {
            let expected = 0.010 - (c.z - r); // the travel of the probe's bottom below the top
            match g {
                None => assert!(expected <= 1e-12, "no contact at {c:?}"),
                Some((held, nz, depth, p)) => {
                    assert!(*nz > 0.999, "felt from the far side at {c:?}: n_z {nz}");
                    assert!((p.z - 0.010).abs() < 1e-12, "P off the top face: {p:?}");
                    assert!((depth - expected).abs() < 1e-9, "{depth} vs {expected}");
                    assert_eq!(*held, c.z < 0.010, "held exactly while the centre is below");
                }
            }
        }
        assert!(regions.iter().any(|g| g.is_some_and(|g| g.0)), "never held");
        // the models' force on the tool pushes it back up, out the side it came from, at
        // every tick of the same path in which the probe is below the top
        let models: [(&str, Box<dyn Physics>); 2] = [
            ("paper", Box::new(paper(&plate))),
            ("skeleton", Box::new(solid(&plate))),
        ];
        for (tier, mut model) in models {
            let mut out = TickOutput::for_physics(&*model, 1);
            for c in &path {
                model.step(&[sphere_at(*c, r)], &mut out);
                let f = out.tool_forces[0];
                assert!(f.iter().all(|x| x.is_finite()));
                if c.z - r < 0.010 - 1e-6 {
                    assert!(
                        f.z > 0.0 && f.z > 0.99 * f.norm(),
                        "{tier}: force {f:?} at {c:?} does not push the probe back up"
                    );
                }
            }
        }
    }
}

/// Without the proxy's memory (a fresh tracker each tick) the same end pose is felt from the
/// bottom: the case the proxy exists for.
#[test]
fn the_same_end_pose_without_a_past_is_felt_from_the_near_face() {
    let plate = cuboid(0.1, 0.1, 0.01);
    let r = 0.005;
    let end = Point3::new(0.05, 0.05, -0.004);
    let mut t = ContactTracker::new(&plate, 4).unwrap();
    let _ = t.update(&plate, &[sphere_at(end, r)]);
    assert!(t.regions()[0].normal.z < -0.999);
}

/// The 10 mm wall of the shipped holed cylinder crossed radially in one tick at 2 m/s (10 ms):
/// held on the outer side, pushed outwards.
#[test]
fn a_probe_crossing_the_holed_cylinder_wall_is_held_outside() {
    let o = generators::holed_cylinder(&HoledCylinderParameters::default()).unwrap();
    let r = 0.004;
    let mut t = ContactTracker::new(&o, 4).unwrap();
    let a = Point3::new(0.040 + r + 0.001, 0.0, 0.050);
    let b = a - Vec3::x() * 0.020; // centre at 25 mm: inside the hole, 5 mm off its wall
    let regions = sweep(&o, &mut t, &[a, b], r);
    let (held, _, depth, p) = regions[1].unwrap();
    assert!(held);
    assert!(p.x > 0.039, "P on the outer wall: {p:?}");
    assert!(t.regions()[0].normal.x > 0.99);
    assert!(depth > 0.015, "depth {depth}");
}

/// Sliding at constant depth across the diagonal between the two triangles of the cube's top
/// face and then around the cube's edge onto its side: the region's depth, normal and point
/// change continuously (steps of 0.1 mm along the path move them by O(0.1 mm)), and so does
/// the model's force magnitude.
#[test]
fn a_probe_sliding_across_an_edge_gives_a_continuous_contact() {
    let cube = cuboid(0.1, 0.1, 0.1);
    let d = 0.002;
    let h = R - d; // centre distance from the surface
    let mut path = Vec::new();
    // across the top face's diagonal (from (20, 40) to (100, 40) crosses x = y at 40 mm)
    for i in 0..=800 {
        path.push(Point3::new(0.020 + 1e-4 * i as Real, 0.040, 0.1 + h));
    }
    // around the edge x = 0.1, z = 0.1: the centre on a quarter circle of radius h
    for i in 0..=200 {
        let a = std::f64::consts::FRAC_PI_2 * i as Real / 200.0;
        path.push(Point3::new(0.1 + h * a.sin(), 0.040, 0.1 + h * a.cos()));
    }
    let mut t = ContactTracker::new(&cube, 4).unwrap();
    let mut model = paper(&cube);
    let mut out = TickOutput::for_physics(&model, 1);
    let mut last: Option<(Vec3, Real, Point3, Real)> = None;
    let mut id = None;
    for c in &path {
        let _ = t.update(&cube, &[sphere_at(*c, R)]);
        assert_eq!(t.regions().len(), 1, "at {c:?}");
        let g = t.regions()[0];
        assert_eq!(*id.get_or_insert(g.id), g.id, "one region all along");
        assert!((g.depth - d).abs() < 1e-12, "depth {} at {c:?}", g.depth);
        model.step(&[sphere_at(*c, R)], &mut out);
        let f = out.tool_forces[0].norm();
        if let Some((n, depth, p, f0)) = last {
            // the path's step is at most 0.1 mm (the arc: h pi/2 / 200 < 0.1 mm)
            let turn = n.angle(&g.normal.into_inner());
            assert!(
                turn < 0.1e-3 / h * 1.01 + 1e-9,
                "normal turned {turn} rad at {c:?}"
            );
            assert!((g.depth - depth).abs() < 1e-9);
            assert!((g.point - p).norm() < 1.01e-4, "P jumped at {c:?}");
            assert!((f - f0).abs() < 0.02 * f0, "force {f0} -> {f} at {c:?}");
        }
        last = Some((g.normal.into_inner(), g.depth, g.point, f));
    }
    // the normal ended up along the side face's
    assert!(t.regions()[0].normal.x > 0.999);
}

/// Distance from `c` to the object's surface by brute force over its triangles.
fn brute_distance(o: &ElasticObject, c: &Point3) -> Real {
    o.mesh()
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, d] = t.map(|v| o.positions()[v as usize]);
            (closest_point_on_triangle(c, &a, &b, &d) - c).norm()
        })
        .fold(Real::INFINITY, Real::min)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// A sphere anywhere around the cube - exactly over an edge, a vertex or a face, at zero
    /// depth or deeper - either touches nothing (its centre at least r from the surface) or
    /// makes one region whose values are finite and whose depth is r minus the centre's
    /// distance to the surface (the cube is convex and its faces flat, so this is exact).
    #[test]
    fn a_sphere_at_a_feature_of_the_cube_has_the_exact_depth(
        feature in 0usize..3,
        u in 0.0f64..1.0,
        v in 0.0f64..1.0,
        gap in prop_oneof![Just(0.0), Just(R), 0.0f64..R, R..2.0 * R],
    ) {
        let cube = cuboid(0.1, 0.1, 0.1);
        // a point of the top face (feature 0), of its edge y = 0 (1) or its corner (2)
        let x = match feature {
            0 => Point3::new(0.1 * u, 0.1 * v, 0.1),
            1 => Point3::new(0.1 * u, 0.0, 0.1),
            _ => Point3::new(0.1, 0.1, 0.1),
        };
        // outward: straight up, or tilted out over the edge / corner
        let dir = match feature {
            0 => Vec3::z(),
            1 => Vec3::new(0.0, -v, 1.0 - v).normalize(),
            _ => Vec3::new(u, v, 1.0).normalize(),
        };
        let c = x + dir * gap;
        let mut t = ContactTracker::new(&cube, 2).unwrap();
        let _ = t.update(&cube, &[sphere_at(c, R)]);
        let dist = brute_distance(&cube, &c);
        if dist >= R {
            prop_assert!(t.regions().is_empty());
        } else {
            prop_assert_eq!(t.regions().len(), 1);
            let g = t.regions()[0];
            prop_assert!((g.depth - (R - dist)).abs() < 1e-9, "depth {} vs {}", g.depth, R - dist);
            prop_assert!(g.point.iter().all(|x| x.is_finite()));
            prop_assert!((g.normal.norm() - 1.0).abs() < 1e-12);
            prop_assert!(g.area.is_finite() && g.area > 0.0 && g.radius > 0.0);
            prop_assert!((g.face_weights.iter().sum::<Real>() - 1.0).abs() < 1e-12);
        }
    }

    /// Long sliver triangles and capsules in any orientation: every region's values are
    /// finite and its depth positive; no NaN leaves the tracker.
    #[test]
    fn capsules_on_slivers_give_finite_regions(
        x in -0.02f64..0.32,
        y in -0.02f64..0.04,
        z in -0.02f64..0.04,
        ax in -1.0f64..1.0,
        ay in -1.0f64..1.0,
        half in 0.0f64..0.05,
    ) {
        let prism = sliver_prism(0.3, 0.02);
        let tool = ToolState {
            world_t_tool: Iso3::new(Vec3::new(x, y, z), Vec3::new(ax, ay, 0.0)),
            probe: Probe::Capsule { radius: 0.006, half_length: half },
            velocity: Vec3::zeros(),
        };
        let mut t = ContactTracker::new(&prism, 8).unwrap();
        let _ = t.update(&prism, &[tool]);
        for g in t.regions() {
            prop_assert!(g.depth > 0.0 && g.depth.is_finite());
            prop_assert!(g.point.iter().chain(g.normal.iter()).all(|v| v.is_finite()));
            prop_assert!(g.area.is_finite() && g.radius.is_finite());
        }
    }
}
