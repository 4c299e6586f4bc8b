//! Beam-skeleton model tests through the public API (docs/model.md §3).
//!
//! Reference values: the paper's objects from `mesh::generators` with their defaults (ring:
//! torus R = 60 mm, r = 10 mm standing on the origin in the xz plane, top at z = 140 mm;
//! half shell 130 x 130 x 100 mm, wall 10 mm; holed cylinder r = 30/40 mm, h = 100 mm;
//! ellipsoid 60 x 60 x 40 mm). The expected behaviours are the paper's (Fig. 8: anchor forces
//! start at zero and grow while pressing, nearer anchors carry more), docs/model.md §6
//! acceptance checks 1-3 and 5, and exact identities of the model (sum of beam forces = F,
//! linearity at fixed P, mirror symmetry).

use deform_core::anchors::{AnchorParameters, AnchorSelectError};
use deform_core::contact::{Probe, ToolState};
use deform_core::interp::{InterpParameters, SurfaceInterpolator};
use deform_core::math::{Iso3, Point3, Real, UnitVec3, Vec3};
use deform_core::mesh::{ElasticObject, generators};
use deform_core::model::{AnchorChoice, BeamSkeletonModel, ModelBuildError, ModelParameters};
use deform_core::physics::TickOutput;
use deform_core::skeleton::{
    AnchorRule, SkeletonBuildError, SkeletonBuilder, SkeletonFormError, SkeletonInput,
    SkeletonParameters,
};

const PROBE: Real = 0.010;

fn ring() -> ElasticObject {
    generators::ring(&Default::default()).unwrap()
}

/// A sphere probe pressing `depth` into the surface point `p` with outward normal `n`.
fn press(p: &Point3, n: &Vec3, depth: Real) -> ToolState {
    let c = p + n * (PROBE - depth);
    ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: PROBE },
        velocity: Vec3::zeros(),
    }
}

/// The point of the ring's outer equator at angle `phi` from the top (in the ring plane) and
/// its outward normal.
fn ring_point(phi: Real) -> (Point3, Vec3) {
    let n = Vec3::new(phi.sin(), 0.0, phi.cos());
    (Point3::new(0.0, 0.0, 0.070) + n * 0.070, n)
}

fn top_press(depth: Real) -> ToolState {
    let (p, n) = ring_point(0.0);
    press(&p, &n, depth)
}

fn far_tool() -> ToolState {
    ToolState {
        world_t_tool: Iso3::translation(0.0, 0.0, 10.0),
        probe: Probe::Sphere { radius: PROBE },
        velocity: Vec3::zeros(),
    }
}

/// The paper's objects, each with the point and outward direction where it is pressed.
fn paper_objects() -> Vec<(&'static str, ElasticObject, ModelParameters, Point3, Vec3)> {
    let shell_params = ModelParameters {
        anchors: AnchorChoice::Select(AnchorParameters::half_shell()),
        skeleton: SkeletonParameters {
            epsilon: 0.5e-3,
            ..SkeletonParameters::default()
        },
        ..ModelParameters::default()
    };
    vec![
        (
            "ring",
            ring(),
            ModelParameters::default(),
            Point3::new(0.0, 0.0, 0.140),
            Vec3::z(),
        ),
        (
            "shell",
            generators::half_ellipse_shell(&Default::default()).unwrap(),
            shell_params,
            Point3::new(0.0, 0.0, 0.100),
            Vec3::z(),
        ),
        (
            "cylinder",
            generators::holed_cylinder(&Default::default()).unwrap(),
            ModelParameters {
                skeleton: SkeletonParameters {
                    epsilon: 0.5e-3,
                    ..SkeletonParameters::default()
                },
                ..ModelParameters::default()
            },
            Point3::new(0.040, 0.0, 0.050),
            Vec3::x(),
        ),
        (
            "ellipsoid",
            generators::ellipsoid(&Default::default()).unwrap(),
            ModelParameters::default(),
            Point3::new(0.0, 0.0, 0.080),
            Vec3::z(),
        ),
    ]
}

#[test]
fn beam_forces_sum_to_the_contact_force_on_every_paper_object() {
    for (name, object, params, p, n) in paper_objects() {
        let mut model = BeamSkeletonModel::new(object, &params).unwrap();
        let mut out = TickOutput::for_physics(&model, 1);
        for depth in [0.5e-3, 2e-3, 4e-3] {
            model.step(&[press(&p, &n, depth)], &mut out);
            assert!(!out.faults.any(), "{name}: {:?}", out.faults);
            assert_eq!(out.regions.len(), 1, "{name}");
            let f = out.regions[0].force;
            let sum: Vec3 = out.anchor_forces.iter().sum();
            assert!(f.norm() > 0.0, "{name}");
            assert!(
                (sum - f).norm() < 1e-12 * f.norm(),
                "{name}: {}",
                (sum - f).norm() / f.norm()
            );
            // The tool feels the opposite of the force on the object.
            assert!((out.tool_forces[0] + f).norm() < 1e-12 * f.norm(), "{name}");
            // Frictionless press: the force is along -n.
            assert!(f.normalize().dot(&-n) > 0.99, "{name}");
        }
    }
}

#[test]
fn zero_force_gives_zero_displacement_everywhere() {
    let object = ring();
    let mut model = BeamSkeletonModel::new(object.clone(), &ModelParameters::default()).unwrap();
    let mut interp =
        SurfaceInterpolator::new(&object, model.anchors(), &InterpParameters::default()).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    let mut field = vec![Vec3::new(1.0, 1.0, 1.0); object.vertex_count()];
    let check = |out: &TickOutput, interp: &mut SurfaceInterpolator, field: &mut [Vec3]| {
        assert!(out.regions.is_empty());
        assert_eq!(out.tool_forces[0], Vec3::zeros());
        assert!(out.anchor_displacements.iter().all(|u| *u == Vec3::zeros()));
        assert!(out.anchor_forces.iter().all(|u| *u == Vec3::zeros()));
        let contacts: Vec<_> = out.regions.iter().map(|r| r.influence()).collect();
        interp.apply(&out.anchor_displacements, &contacts, field);
        assert!(field.iter().all(|u| *u == Vec3::zeros()));
    };
    // Never touched.
    model.step(&[far_tool()], &mut out);
    check(&out, &mut interp, &mut field);
    // Touching without penetration.
    model.step(&[top_press(-1e-4)], &mut out);
    check(&out, &mut interp, &mut field);
    // Pressed, then released: elastic, so everything returns to zero.
    model.step(&[top_press(3e-3)], &mut out);
    assert!(out.anchor_displacements.iter().any(|u| u.norm() > 1e-5));
    model.step(&[far_tool()], &mut out);
    check(&out, &mut interp, &mut field);
}

#[test]
fn displacements_and_anchor_forces_scale_linearly_with_force_at_fixed_p() {
    for rule in [
        AnchorRule::DepthShare { gamma: 1.0 },
        AnchorRule::ReleasedEnd,
    ] {
        let params = ModelParameters {
            rebuild_tolerance: 5e-3,
            skeleton: SkeletonParameters {
                anchor_rule: rule,
                ..SkeletonParameters::default()
            },
            ..ModelParameters::default()
        };
        let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
        let mut out = TickOutput::for_physics(&model, 1);
        model.step(&[top_press(1e-3)], &mut out);
        let (f1, d1) = (out.regions[0].force.norm(), out.regions[0].depth);
        let (u1, a1) = (out.anchor_displacements.clone(), out.anchor_forces.clone());
        model.step(&[top_press(2.5e-3)], &mut out);
        assert!(
            !out.regions[0].rebuilt,
            "P moved less than the tolerance: no rebuild"
        );
        let (f2, d2) = (out.regions[0].force.norm(), out.regions[0].depth);
        assert!(f2 > 2.0 * f1);
        let scale_u = match rule {
            AnchorRule::DepthShare { .. } => d2 / d1,
            AnchorRule::ReleasedEnd => f2 / f1,
        };
        for j in 0..u1.len() {
            assert!((out.anchor_forces[j] - a1[j] * (f2 / f1)).norm() <= 1e-12 * f2);
            let tol = 1e-12
                * out
                    .anchor_displacements
                    .iter()
                    .map(|u| u.norm())
                    .fold(0.0, Real::max);
            assert!(
                (out.anchor_displacements[j] - u1[j] * scale_u).norm() <= tol,
                "{rule:?} {j}"
            );
        }
    }
}

/// Ring vertex (i around the ring from the bottom, j around the tube from the outside).
fn ring_vertex(i: u32, j: u32) -> u32 {
    (i % 48) * 24 + (j % 24)
}

/// Presses the ring's top with anchors in symmetric pairs under `(i, j) -> sym(i, j)` and
/// checks `u(sym x) = flip(u(x))` for the anchors and the interpolated surface field, to
/// `tol` relative to the largest value.
fn check_ring_symmetry(
    sym: fn(u32, u32) -> (u32, u32),
    flip: fn(Vec3) -> Vec3,
    tol: Real,
    check_field: bool,
) {
    let object = ring();
    let pairs = [(8, 0), (16, 0), (12, 12), (20, 12), (10, 6), (14, 18)];
    let mut anchors = Vec::new();
    for (i, j) in pairs {
        let (k, l) = sym(i, j);
        anchors.push(ring_vertex(i, j));
        anchors.push(ring_vertex(k, l));
    }
    let params = ModelParameters {
        anchors: AnchorChoice::Explicit(anchors),
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(object.clone(), &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(&[top_press(2e-3)], &mut out);
    assert!(!out.faults.any(), "{:?}", out.faults);
    let umax = out
        .anchor_displacements
        .iter()
        .map(|u| u.norm())
        .fold(0.0, Real::max);
    let fmax = out
        .anchor_forces
        .iter()
        .map(|u| u.norm())
        .fold(0.0, Real::max);
    assert!(umax > 1e-5 && fmax > 1e-3);
    for k in 0..pairs.len() {
        let (a, b) = (2 * k, 2 * k + 1);
        let du = (out.anchor_displacements[b] - flip(out.anchor_displacements[a])).norm();
        let df = (out.anchor_forces[b] - flip(out.anchor_forces[a])).norm();
        assert!(du <= tol * umax, "anchor pair {k}: {}", du / umax);
        assert!(df <= tol * fmax, "anchor pair {k}: {}", df / fmax);
    }
    if !check_field {
        return;
    }
    if !check_field {
        return;
    }
    let mut interp =
        SurfaceInterpolator::new(&object, model.anchors(), &InterpParameters::default()).unwrap();
    let mut field = vec![Vec3::zeros(); object.vertex_count()];
    let contacts: Vec<_> = out.regions.iter().map(|r| r.influence()).collect();
    interp.apply(&out.anchor_displacements, &contacts, &mut field);
    let fmax = field.iter().map(|u| u.norm()).fold(0.0, Real::max);
    for i in 0..48 {
        for j in 0..24 {
            let (k, l) = sym(i, j);
            let (v, w) = (ring_vertex(i, j) as usize, ring_vertex(k, l) as usize);
            let d = (field[w] - flip(field[v])).norm();
            assert!(d <= tol.max(1e-6) * fmax, "vertex ({i}, {j}): {}", d / fmax);
        }
    }
}

#[test]
fn mirror_symmetric_press_on_the_ring_gives_a_mirror_symmetric_field() {
    // x -> -x maps the ring's vertices onto each other, (i, j) -> (48 - i, j), but not its
    // triangles: every quad is split along one diagonal, and the mirror flips it. Sections,
    // curvatures and P inherit that asymmetry of the tessellation, measured up to 1.5e-3 of
    // the largest anchor value; the tolerance is 5e-3. The exact symmetry of the model itself
    // is checked on the half turn below, with the interpolated surface field; the field is not
    // compared here, because the interpolation's edge-graph geodesics run along the same
    // one-sided diagonals (measured: 2.7 % of the largest displacement at vertex (0, 3)).
    check_ring_symmetry(
        |i, j| ((48 - i) % 48, j),
        |v| Vec3::new(-v.x, v.y, v.z),
        5e-3,
        false,
    );
}

#[test]
fn a_press_on_the_ring_axis_keeps_the_meshs_exact_half_turn_symmetry() {
    // The half turn about the vertical axis through the top, (x, y) -> (-x, -y), maps the ring
    // mesh onto itself triangle for triangle, (i, j) -> (48 - i, 24 - j): the model must keep
    // that symmetry to round-off.
    check_ring_symmetry(
        |i, j| ((48 - i) % 48, (24 - j) % 24),
        |v| Vec3::new(-v.x, -v.y, v.z),
        1e-9,
        true,
    );
}

/// The shell pressed at its apex, 20 depth steps (the paper's Fig. 7(c)/8 press).
fn shell_press() -> (Vec<Real>, Vec<Vec<Real>>) {
    let (_, object, params, p, n) = paper_objects().swap_remove(1);
    let mut model = BeamSkeletonModel::new(object, &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    let dist: Vec<Real> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| (a.position - p).norm())
        .collect();
    let mut forces = Vec::new();
    for step in 1..=20 {
        model.step(&[press(&p, &n, 3e-3 * step as Real / 20.0)], &mut out);
        assert!(!out.faults.any());
        forces.push(out.anchor_forces.iter().map(|f| f.norm()).collect());
    }
    (dist, forces)
}

#[test]
fn every_anchor_force_starts_at_zero_and_grows_monotonically_while_pressing() {
    let (_, forces) = shell_press();
    let mut grown = 0;
    for j in 0..forces[0].len() {
        for s in 1..forces.len() {
            assert!(forces[s][j] >= forces[s - 1][j], "anchor {j} step {s}");
        }
        if forces[19][j] > 2.0 * forces[0][j] {
            grown += 1;
        }
    }
    assert!(grown >= 8, "only {grown} anchors carry a growing force");
}

#[test]
fn anchors_nearer_to_the_contact_carry_more_force() {
    // The paper's Fig. 8 claim on its own object; admissible anchors only.
    let (dist, forces) = shell_press();
    let last = &forces[19];
    let mut order: Vec<usize> = (0..dist.len()).filter(|&j| last[j] > 0.0).collect();
    order.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]));
    assert!(order.len() >= 6);
    for w in order.windows(2) {
        let (near, far) = (w[0], w[1]);
        if dist[far] - dist[near] > 1e-6 {
            assert!(
                last[near] > last[far],
                "anchor {near} at {} m vs {far} at {} m",
                dist[near],
                dist[far]
            );
        }
    }
    // The convex base model (straight beams only): the nearer half outweighs the farther half.
    let (_, object, params, p, n) = paper_objects().swap_remove(3);
    let mut model = BeamSkeletonModel::new(object, &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(&[press(&p, &n, 2e-3)], &mut out);
    let mut by_dist: Vec<(Real, Real)> = model
        .anchors()
        .as_slice()
        .iter()
        .zip(&out.anchor_forces)
        .map(|(a, f)| ((a.position - p).norm(), f.norm()))
        .filter(|(_, f)| *f > 0.0)
        .collect();
    by_dist.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = by_dist.len() / 2;
    let near: Real = by_dist[..half].iter().map(|x| x.1).sum();
    let far: Real = by_dist[by_dist.len() - half..].iter().map(|x| x.1).sum();
    assert!(near > 2.0 * far, "near {near} far {far}");
}

/// Builds a skeleton at vertex `v` of `object` for force directions at 0, 30 and 60 degrees
/// to the inward normal; returns the number of successful builds.
fn build_at_vertex(
    builder: &mut SkeletonBuilder,
    object: &ElasticObject,
    anchors: &[Point3],
    normals: &[UnitVec3],
    skeleton: &mut deform_core::skeleton::Skeleton,
    v: usize,
) -> usize {
    let n = object.normals()[v].into_inner();
    let helper = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let t = n.cross(&helper).normalize();
    let mut ok = 0;
    for deg in [0.0f64, 30.0, 60.0] {
        let a = deg.to_radians();
        let dir = UnitVec3::new_normalize(-n * a.cos() + t * a.sin());
        let input = SkeletonInput {
            point: object.positions()[v],
            normal: object.normals()[v],
            direction: dir,
            radius: 3e-3,
        };
        match builder.build(object, anchors, normals, &input, skeleton) {
            Ok(()) => {
                ok += 1;
                let all_finite = skeleton
                    .force_gains()
                    .iter()
                    .chain(skeleton.displacement_gains())
                    .all(|g| g.iter().all(|x| x.is_finite()));
                assert!(all_finite, "vertex {v} at {deg} deg");
                let sum: Vec3 = skeleton.force_gains().iter().sum();
                assert!(
                    (sum - dir.into_inner()).norm() < 1e-9,
                    "vertex {v} at {deg} deg"
                );
            }
            Err(SkeletonFormError::NoAdmissibleAnchor { .. }) => {}
            Err(e) => panic!("vertex {v} at {deg} deg: {e}"),
        }
    }
    ok
}

#[test]
fn every_vertex_as_contact_point_gives_finite_forces_and_displacements() {
    // A skeleton per vertex and direction costs about 0.7 ms in a release build and 28-70 ms in
    // a debug build (ring 18 anchors - shell). So: every vertex of all three objects (and every
    // 5th for the second anchor rule) under `cargo test --release` (6 s here); in a debug build
    // every 32nd vertex of the ring and every 200th of the shell and the cylinder (every 400th
    // for the second anchor rule), deterministic strides, to keep the suite quick.
    let debug = cfg!(debug_assertions);
    for (name, object, params, _, _) in paper_objects().into_iter().take(3) {
        let model = BeamSkeletonModel::new(object.clone(), &params).unwrap();
        let anchors: Vec<Point3> = model
            .anchors()
            .as_slice()
            .iter()
            .map(|a| a.position)
            .collect();
        let normals: Vec<UnitVec3> = model
            .anchors()
            .as_slice()
            .iter()
            .map(|a| a.normal)
            .collect();
        for rule in [
            AnchorRule::DepthShare { gamma: 1.0 },
            AnchorRule::ReleasedEnd,
        ] {
            let sp = SkeletonParameters {
                anchor_rule: rule,
                ..params.skeleton
            };
            let mut builder = SkeletonBuilder::new(&object, anchors.len(), &sp).unwrap();
            let mut skeleton = deform_core::skeleton::Skeleton::new(anchors.len());
            let stride = match (debug, name, rule) {
                (false, _, AnchorRule::DepthShare { .. }) => 1,
                (false, _, _) => 5,
                (true, "ring", AnchorRule::DepthShare { .. }) => 32,
                (true, _, AnchorRule::DepthShare { .. }) => 200,
                (true, _, _) => 400,
            };
            let (mut tried, mut ok) = (0, 0);
            for v in (0..object.vertex_count()).step_by(stride) {
                tried += 3;
                ok += build_at_vertex(&mut builder, &object, &anchors, &normals, &mut skeleton, v);
            }
            assert!(
                ok * 10 >= tried * 9,
                "{name}: only {ok} of {tried} skeletons built"
            );
        }
    }
}

#[test]
fn impossible_anchors_are_typed_errors() {
    let bad = |anchors: Vec<u32>| {
        let params = ModelParameters {
            anchors: AnchorChoice::Explicit(anchors),
            ..ModelParameters::default()
        };
        BeamSkeletonModel::new(ring(), &params).unwrap_err()
    };
    assert!(matches!(
        bad(vec![]),
        ModelBuildError::Anchors(AnchorSelectError::ZeroAnchors)
    ));
    assert!(matches!(
        bad(vec![5, 1_000_000]),
        ModelBuildError::Anchors(AnchorSelectError::VertexOutOfRange { .. })
    ));
    // Bad numbers are named.
    let params = ModelParameters {
        skeleton: SkeletonParameters {
            youngs_modulus: -1.0,
            ..SkeletonParameters::default()
        },
        ..ModelParameters::default()
    };
    assert_eq!(
        BeamSkeletonModel::new(ring(), &params).unwrap_err(),
        ModelBuildError::Skeleton(SkeletonBuildError::BadParameter("youngs_modulus"))
    );
    let params = ModelParameters {
        rebuild_tolerance: Real::NAN,
        ..ModelParameters::default()
    };
    assert_eq!(
        BeamSkeletonModel::new(ring(), &params).unwrap_err(),
        ModelBuildError::BadParameter("rebuild_tolerance")
    );
}

#[test]
fn a_contact_outside_the_object_is_a_typed_error() {
    let object = ring();
    let model = BeamSkeletonModel::new(object.clone(), &ModelParameters::default()).unwrap();
    let anchors: Vec<Point3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.position)
        .collect();
    let normals: Vec<UnitVec3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.normal)
        .collect();
    let mut builder =
        SkeletonBuilder::new(&object, anchors.len(), &model.parameters().skeleton).unwrap();
    let mut skeleton = deform_core::skeleton::Skeleton::new(anchors.len());
    let mut input = SkeletonInput {
        point: Point3::new(0.0, 0.0, 0.150),
        normal: UnitVec3::new_normalize(Vec3::z()),
        direction: UnitVec3::new_normalize(-Vec3::z()),
        radius: 3e-3,
    };
    let err = builder
        .build(&object, &anchors, &normals, &input, &mut skeleton)
        .unwrap_err();
    assert!(
        matches!(err, SkeletonFormError::ContactOffSurface { distance, .. } if (distance - 0.010).abs() < 1e-3)
    );
    assert!(!skeleton.is_valid());
    assert!(skeleton.force_gains().iter().all(|g| *g == Vec3::zeros()));
    input.point = Point3::new(Real::NAN, 0.0, 0.0);
    assert_eq!(
        builder.build(&object, &anchors, &normals, &input, &mut skeleton),
        Err(SkeletonFormError::NonFinite)
    );
    assert!(matches!(
        builder.build(&object, &anchors[1..], &normals[1..], &input, &mut skeleton),
        Err(SkeletonFormError::AnchorCount { .. })
    ));
}

#[test]
fn regions_accumulate_in_formation_order_and_a_release_drops_its_contribution() {
    let (pa, na) = ring_point(0.9);
    let (pb, nb) = ring_point(-0.9);
    let params = ModelParameters {
        rebuild_tolerance: 1e-4,
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 2);
    model.step(&[press(&pa, &na, 2e-3), press(&pb, &nb, -1e-3)], &mut out);
    let alone_a = out.anchor_displacements.clone();
    model.step(&[press(&pa, &na, 2e-3), press(&pb, &nb, 2e-3)], &mut out);
    assert_eq!(out.regions.len(), 2);
    assert_eq!(
        (out.regions[0].tool, out.regions[1].tool),
        (0, 1),
        "formation order"
    );
    let fa = out.regions[0].force;
    let fb = out.regions[1].force;
    let sum: Vec3 = out.anchor_forces.iter().sum();
    assert!((sum - fa - fb).norm() < 1e-12 * (fa.norm() + fb.norm()));
    assert!((out.tool_forces[0] + fa).norm() < 1e-12 * fa.norm());
    assert!((out.tool_forces[1] + fb).norm() < 1e-12 * fb.norm());
    // The first region is unaffected by the later one (it comes first in the order).
    model.step(&[press(&pa, &na, 2e-3), press(&pb, &nb, 2e-3)], &mut out);
    let both = out.anchor_displacements.clone();
    assert!(
        both.iter()
            .zip(&alone_a)
            .any(|(x, y)| (x - y).norm() > 1e-6)
    );
    // Release the first: what remains is the second region alone, as if it had been first.
    model.step(&[press(&pa, &na, -1e-3), press(&pb, &nb, 2e-3)], &mut out);
    assert_eq!(out.regions.len(), 1);
    let remaining = out.anchor_displacements.clone();
    let mut fresh = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut fresh_out = TickOutput::for_physics(&fresh, 2);
    fresh.step(&[far_tool(), press(&pb, &nb, 2e-3)], &mut fresh_out);
    for (x, y) in remaining.iter().zip(&fresh_out.anchor_displacements) {
        assert!((x - y).norm() < 1e-12, "{x} vs {y}");
    }
}

#[test]
fn non_finite_input_is_contained_and_flagged() {
    let mut model = BeamSkeletonModel::new(ring(), &ModelParameters::default()).unwrap();
    let mut out = TickOutput::for_physics(&model, 2);
    model.step(&[top_press(2e-3)], &mut out);
    let held = out.anchor_displacements.clone();
    let mut bad = top_press(2e-3);
    bad.world_t_tool.translation.vector.z = Real::NAN;
    model.step(&[bad, far_tool()], &mut out);
    assert!(out.faults.non_finite_input);
    assert_eq!(out.tool_forces, vec![Vec3::zeros(); 2]);
    assert!(
        out.anchor_displacements
            .iter()
            .chain(&out.anchor_forces)
            .all(|u| u.iter().all(|x| x.is_finite()))
    );
    // A bad probe shape too.
    let mut bad = top_press(2e-3);
    bad.probe = Probe::Sphere {
        radius: Real::INFINITY,
    };
    model.step(&[bad], &mut out);
    assert!(out.faults.non_finite_input);
    // Back to a valid tool: the same state as before.
    model.step(&[top_press(2e-3)], &mut out);
    assert!(!out.faults.any());
    for (x, y) in out.anchor_displacements.iter().zip(&held) {
        assert!((x - y).norm() < 1e-12);
    }
}

#[test]
fn capacity_overflows_are_flagged_not_fatal() {
    let params = ModelParameters {
        max_contacts: 1,
        max_tools: 2,
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 3);
    let (pa, na) = ring_point(0.9);
    let (pb, nb) = ring_point(-0.9);
    model.step(
        &[
            press(&pa, &na, 2e-3),
            press(&pb, &nb, 2e-3),
            top_press(2e-3),
        ],
        &mut out,
    );
    assert!(out.faults.tools_exceeded);
    assert!(out.faults.contacts_exceeded);
    assert_eq!(out.regions.len(), 1);
    assert_eq!(out.tool_forces[2], Vec3::zeros());
    // An output sized for another model is refused without writing.
    let other = BeamSkeletonModel::new(
        ring(),
        &ModelParameters {
            anchors: AnchorChoice::Explicit(vec![10, 200]),
            ..ModelParameters::default()
        },
    )
    .unwrap();
    let mut wrong = TickOutput::for_physics(&other, 1);
    model.step(&[top_press(2e-3)], &mut wrong);
    assert!(wrong.faults.output_mismatch);
}

#[test]
fn the_skeleton_is_rebuilt_only_when_p_moves_more_than_the_tolerance() {
    let params = ModelParameters {
        rebuild_tolerance: 2e-3,
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    let mut rebuilt = Vec::new();
    for k in 0..=20 {
        let (p, n) = ring_point(0.002 * k as Real); // P slides 140 um per step
        model.step(&[press(&p, &n, 2e-3)], &mut out);
        rebuilt.push(out.regions[0].rebuilt);
    }
    assert!(rebuilt[0], "built on creation");
    let count = rebuilt.iter().filter(|r| **r).count();
    // 20 x 140 um = 2.8 mm of travel with a 2 mm tolerance: one rebuild after creation.
    assert!((2..=3).contains(&count), "{count} builds: {rebuilt:?}");
    let params = ModelParameters {
        rebuild_tolerance: 0.0,
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut count = 0;
    for k in 0..=20 {
        let (p, n) = ring_point(0.002 * k as Real);
        model.step(&[press(&p, &n, 2e-3)], &mut out);
        count += usize::from(out.regions[0].rebuilt);
    }
    // P moves on every step except where it sits on a mesh edge or vertex for a few steps.
    assert!(
        count >= 15,
        "tolerance 0 rebuilds whenever P moves: {count} of 21"
    );
}

#[test]
fn a_later_region_is_measured_against_the_surface_moved_by_the_earlier_ones() {
    // Two probes 0.45 rad (31 mm) apart on the ring's outer equator. The first press moves the
    // anchors near it inwards, so the surface under the second probe has receded: with the
    // sequential geometry update (§3.8) the second region is shallower and pushes less, and
    // the order of formation decides which one that is.
    let (pa, na) = ring_point(0.0);
    let (pb, nb) = ring_point(0.45);
    let run = |sequential: bool, a_first: bool| {
        let params = ModelParameters {
            sequential_geometry: sequential,
            ..ModelParameters::default()
        };
        let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
        let mut out = TickOutput::for_physics(&model, 2);
        let (a, b) = (press(&pa, &na, 2e-3), press(&pb, &nb, 2e-3));
        let (a_off, b_off) = (press(&pa, &na, -1e-3), press(&pb, &nb, -1e-3));
        let first = if a_first { [a, b_off] } else { [a_off, b] };
        model.step(&first, &mut out);
        model.step(&[a, b], &mut out);
        assert_eq!(out.regions.len(), 2);
        let depth_of = |tool: u16| out.regions.iter().find(|r| r.tool == tool).unwrap().depth;
        (
            depth_of(0),
            depth_of(1),
            out.tool_forces[0].norm(),
            out.tool_forces[1].norm(),
        )
    };
    let (da, db, fa, fb) = run(false, true);
    assert!((da - db).abs() < 2e-4, "rest depths {da} {db}");
    let (da_seq, db_seq, fa_seq, fb_seq) = run(true, true);
    assert!(
        (da_seq - da).abs() < 1e-12 && (fa_seq - fa).abs() < 1e-9 * fa,
        "the first is unchanged"
    );
    assert!(
        db_seq < db - 1e-5,
        "the second is shallower: {db_seq} vs {db}"
    );
    assert!(fb_seq < fb);
    let (da_rev, db_rev, _, _) = run(true, false);
    assert!(
        da_rev < da - 1e-5,
        "formed second, A is now the shallower: {da_rev} vs {da}"
    );
    assert!((db_rev - db).abs() < 1e-12);
}

#[test]
fn the_paper_ratio_split_is_selectable_and_reports_its_residual() {
    use deform_core::skeleton::Distribution;
    let params = ModelParameters {
        skeleton: SkeletonParameters {
            distribution: Distribution::PaperRatio,
            ..SkeletonParameters::default()
        },
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(&[top_press(2e-3)], &mut out);
    assert!(!out.faults.any());
    let region = out.regions[0];
    let skeleton = model.skeleton_of(region.id).unwrap();
    let report = skeleton.split_report();
    // The residual is |f - sum g_j| for the unit force direction f, as reported.
    let sum: Vec3 = skeleton.force_gains().iter().sum();
    assert!((report.residual - (skeleton.direction() - sum).norm()).abs() < 1e-12);
    let anchors: Vec3 = out.anchor_forces.iter().sum();
    assert!((anchors - region.force).norm() <= report.residual * region.force.norm() + 1e-9);
    // The ratio split keeps the trial-force ratios: nonzero gains, all finite.
    assert!(skeleton.force_gains().iter().any(|g| g.norm() > 1e-3));
}

#[test]
fn the_rendered_force_follows_the_frozen_law_of_the_region() {
    use deform_core::force::{ForceLaw, ForceLawKind};
    for kind in [ForceLawKind::Duffing, ForceLawKind::Linear] {
        let params = ModelParameters {
            force_law: kind,
            ..ModelParameters::default()
        };
        let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
        let mut out = TickOutput::for_physics(&model, 1);
        model.step(&[top_press(1e-3)], &mut out);
        let id = out.regions[0].id;
        let law = model.force_law_of(id).unwrap();
        assert_eq!(
            matches!(law, ForceLaw::Duffing { .. }),
            kind == ForceLawKind::Duffing
        );
        for depth in [1.5e-3, 3e-3] {
            model.step(&[top_press(depth)], &mut out);
            assert_eq!(model.force_law_of(id), Some(law), "frozen at creation");
            let r = out.regions[0];
            assert!((out.tool_forces[0].norm() - law.magnitude(r.depth)).abs() < 1e-9);
            assert!(
                (r.depth - depth).abs() < 1e-6,
                "depth {} vs {depth}",
                r.depth
            );
        }
    }
}

#[test]
fn the_arc_plane_search_finds_more_circular_beams_and_keeps_the_split_exact() {
    use deform_core::skeleton::{BeamKind, Skeleton};
    let object = ring();
    let model = BeamSkeletonModel::new(object.clone(), &ModelParameters::default()).unwrap();
    let anchors: Vec<Point3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.position)
        .collect();
    let normals: Vec<UnitVec3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.normal)
        .collect();
    let mut circular = [0usize; 2];
    for (k, search) in [false, true].into_iter().enumerate() {
        let sp = SkeletonParameters {
            arc_plane_search: search,
            ..SkeletonParameters::default()
        };
        let mut builder = SkeletonBuilder::new(&object, anchors.len(), &sp).unwrap();
        let mut skeleton = Skeleton::new(anchors.len());
        for v in (0..object.vertex_count()).step_by(97) {
            let n = object.normals()[v];
            let input = SkeletonInput {
                point: object.positions()[v],
                normal: n,
                direction: UnitVec3::new_normalize(-n.into_inner()),
                radius: 3e-3,
            };
            builder
                .build(&object, &anchors, &normals, &input, &mut skeleton)
                .unwrap();
            circular[k] += skeleton
                .beams()
                .iter()
                .filter(|b| b.kind == BeamKind::Circular)
                .count();
            let sum: Vec3 = skeleton.force_gains().iter().sum();
            assert!((sum + n.into_inner()).norm() < 1e-12);
        }
    }
    assert!(circular[1] > circular[0], "{circular:?}");
}

#[test]
fn a_region_without_admissible_anchors_renders_its_force_and_moves_nothing() {
    // Both anchors lie next to the top (closer than L_min = 0.1 x bbox diagonal = 20 mm).
    let params = ModelParameters {
        anchors: AnchorChoice::Explicit(vec![ring_vertex(24, 1), ring_vertex(23, 0)]),
        ..ModelParameters::default()
    };
    let mut model = BeamSkeletonModel::new(ring(), &params).unwrap();
    let mut out = TickOutput::for_physics(&model, 1);
    for depth in [1e-3, 2e-3] {
        model.step(&[top_press(depth)], &mut out);
        assert!(out.faults.skeleton_failed);
        assert!(
            out.tool_forces[0].norm() > 1.0,
            "the user still feels the contact"
        );
        assert!(
            out.anchor_displacements
                .iter()
                .chain(&out.anchor_forces)
                .all(|u| *u == Vec3::zeros())
        );
    }
    assert!(
        !out.regions[0].rebuilt,
        "a failed build is not retried while P stays"
    );
}

#[test]
fn ring_scene_anchor_forces_fall_with_distance_within_each_surface_kind() {
    // scenes/ring.toml: the fan of 6 outer and 4 inner anchors in the ring's plane that
    // scene/build.rs chooses, pressed at the top (0, 0, 140 mm) by the scene's 0.4 mm. The
    // issue-3 expectation (the paper's Fig. 8): nearer anchors carry more force. Measured
    // (|g| = |F^j|/|F|): outer 0.403 (36 mm), 0.013 (99 mm), 0.0015 (135 mm); inner 0.12
    // (51 mm), 0.004 (118 mm). Without the chord release the side anchors at 99 mm carried
    // 0.30 against 0.23 at 36 mm (the arch thrust of the circular beams).
    use deform_core::anchors::AnchorKind;
    use deform_core::scene::Scene;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let scene = Scene::load(dir.join("ring.toml")).unwrap();
    let object = scene.build_object(&dir).unwrap();
    let params = scene.model_parameters(&object);
    for chord_release in [true, false] {
        let params = ModelParameters {
            skeleton: SkeletonParameters {
                chord_release,
                ..params.skeleton
            },
            ..params.clone()
        };
        let mut model = BeamSkeletonModel::new(object.clone(), &params).unwrap();
        let mut out = TickOutput::for_physics(&model, 1);
        model.step(&[top_press(0.4e-3)], &mut out);
        assert!(!out.faults.any(), "{:?}", out.faults);
        let p = out.regions[0].point;
        assert!((p - Point3::new(0.0, 0.0, 0.140)).norm() < 1e-3);
        let mut ordered = true;
        for kind in [AnchorKind::Outer, AnchorKind::Inner] {
            let mut rows: Vec<(Real, Real)> = model
                .anchors()
                .as_slice()
                .iter()
                .zip(&out.anchor_forces)
                .filter(|(a, f)| a.kind == kind && f.norm() > 0.0)
                .map(|(a, f)| ((a.position - p).norm(), f.norm()))
                .collect();
            assert!(rows.len() >= 4, "{kind:?}: {} loaded anchors", rows.len());
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in rows.windows(2) {
                if w[1].0 - w[0].0 > 1e-3 && w[0].1 <= w[1].1 {
                    ordered = false;
                    assert!(
                        !chord_release,
                        "{kind:?}: {} N at {} m vs {} N at {} m",
                        w[0].1, w[0].0, w[1].1, w[1].0
                    );
                }
            }
        }
        // The full in-plane stiffness breaks the order (the measured issue-3 behaviour).
        assert_eq!(ordered, chord_release);
    }
}

/// Share of the beams whose chord leaves the material that are circular, over every
/// `stride`-th non-support vertex of `object` as contact point (force along -n).
fn circular_share(
    object: &ElasticObject,
    params: &ModelParameters,
    search: bool,
    stride: usize,
) -> Real {
    use deform_core::skeleton::{BeamKind, Skeleton, StraightReason};
    let model = BeamSkeletonModel::new(object.clone(), params).unwrap();
    let anchors: Vec<Point3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.position)
        .collect();
    let normals: Vec<UnitVec3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.normal)
        .collect();
    let sp = SkeletonParameters {
        arc_plane_search: search,
        ..params.skeleton
    };
    let mut builder = SkeletonBuilder::new(object, anchors.len(), &sp).unwrap();
    let mut skeleton = Skeleton::new(anchors.len());
    let (mut off, mut circular) = (0usize, 0usize);
    for v in (0..object.vertex_count()).step_by(stride) {
        if object.support()[v] {
            continue;
        }
        let n = object.normals()[v];
        let input = SkeletonInput {
            point: object.positions()[v],
            normal: n,
            direction: UnitVec3::new_normalize(-n.into_inner()),
            radius: 3e-3,
        };
        if builder
            .build(object, &anchors, &normals, &input, &mut skeleton)
            .is_err()
        {
            continue;
        }
        let sum: Vec3 = skeleton.force_gains().iter().sum();
        assert!((sum + n.into_inner()).norm() < 1e-12, "vertex {v}");
        for b in skeleton.beams() {
            match (b.kind, b.straight_reason) {
                (BeamKind::Circular, _) => {
                    off += 1;
                    circular += 1;
                }
                (BeamKind::Straight, StraightReason::Regular) | (BeamKind::None, _) => {}
                (BeamKind::Straight, _) => off += 1,
            }
        }
    }
    assert!(off > 100, "only {off} beams leave the material");
    circular as Real / off as Real
}

#[test]
fn most_beams_that_leave_the_material_are_circular_on_the_paper_objects() {
    // Measured with the same strides (the module docs give the every-vertex values): the
    // paper's plane and the mid-wall circle (default) 16 / 66 / 45 %, with the arc plane
    // search 90 / 93 / 89 % (ring / shell / cylinder); the paper's plane alone gave
    // 6 / 27 / 13 %. The bounds leave 4-5 points of margin.
    for ((name, object, params, _, _), (default_min, search_min)) in paper_objects()
        .into_iter()
        .take(3)
        .zip([(0.12, 0.85), (0.60, 0.88), (0.40, 0.85)])
    {
        let share = circular_share(&object, &params, false, 37);
        assert!(share >= default_min, "{name}: {share}");
        let searched = circular_share(&object, &params, true, 61);
        assert!(searched >= search_min, "{name} with search: {searched}");
        let paper_only = circular_share(
            &object,
            &ModelParameters {
                skeleton: SkeletonParameters {
                    mid_wall_arc: false,
                    ..params.skeleton
                },
                ..params.clone()
            },
            false,
            37,
        );
        assert!(paper_only < share, "{name}: {paper_only} vs {share}");
    }
}

#[test]
fn no_beam_carries_force_along_its_chord_with_the_chord_release() {
    // The chord release (module docs): circular beams, like the bending-only straight ones,
    // carry no force along P-A; with the full stiffness the circular ones do (arch thrust).
    use deform_core::skeleton::{BeamKind, Skeleton};
    let object = ring();
    let model = BeamSkeletonModel::new(object.clone(), &ModelParameters::default()).unwrap();
    let anchors: Vec<Point3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.position)
        .collect();
    let normals: Vec<UnitVec3> = model
        .anchors()
        .as_slice()
        .iter()
        .map(|a| a.normal)
        .collect();
    let (p, n) = ring_point(0.3);
    let input = SkeletonInput {
        point: p,
        normal: UnitVec3::new_normalize(n),
        direction: UnitVec3::new_normalize(-n),
        radius: 3e-3,
    };
    for release in [true, false] {
        let sp = SkeletonParameters {
            chord_release: release,
            ..SkeletonParameters::default()
        };
        let mut builder = SkeletonBuilder::new(&object, anchors.len(), &sp).unwrap();
        let mut skeleton = Skeleton::new(anchors.len());
        builder
            .build(&object, &anchors, &normals, &input, &mut skeleton)
            .unwrap();
        let mut circular = 0;
        let mut max_along: Real = 0.0;
        for ((b, g), a) in skeleton
            .beams()
            .iter()
            .zip(skeleton.force_gains())
            .zip(&anchors)
        {
            let e = (a - p).normalize();
            match b.kind {
                BeamKind::Straight => assert!(g.dot(&e).abs() < 1e-12, "straight: {g:?}"),
                BeamKind::Circular => {
                    circular += 1;
                    max_along = max_along.max(g.dot(&e).abs() / g.norm().max(1e-300));
                }
                BeamKind::None => assert_eq!(*g, Vec3::zeros()),
            }
        }
        assert!(circular >= 2, "{circular} circular beams");
        if release {
            assert!(max_along < 1e-9, "{max_along}");
        } else {
            assert!(max_along > 0.1, "{max_along}");
        }
    }
}
