//! The precomputed tier against its own equations, on synthetic tables (the tables from the
//! finite-element model are checked in `crates/fem`): the felt force solves the series relation
//! with the interpolated compliance, the anchors move by the tabulated response times the force,
//! two simultaneous loads superpose to round-off, and a table of another mesh is refused.
use deform_core::anchors::{AnchorParameters, AnchorSet};
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Mat3, Real, Vec3};
use deform_core::mesh::{ElasticObject, generators};
use deform_core::physics::{Physics, TickOutput};
use deform_core::precomputed::{
    PrecomputedBuildError, PrecomputedModel, PrecomputedParameters, ResponseTables, series_force,
};

const E: Real = 3.0e6;
const NU: Real = 0.47;

/// Deterministic synthetic tables: compliance and responses vary smoothly over the surface.
fn tables(object: &ElasticObject, anchors: &AnchorSet) -> ResponseTables {
    let pos = object.positions();
    let nv = pos.len();
    let normal_compliance = pos
        .iter()
        .map(|p| 1.0e-3 * (1.0 + 0.5 * (20.0 * p.x).sin() + 10.0 * p.z))
        .collect();
    let mut anchor_response = Vec::with_capacity(anchors.len() * nv);
    for j in 0..anchors.len() {
        for p in pos {
            let s = 1.0e-4 * (1.0 + j as Real) * (1.0 + p.z);
            let m = Mat3::new(
                s,
                0.1 * s,
                0.0,
                -0.2 * s,
                2.0 * s,
                0.3 * s,
                0.0,
                0.05 * s,
                s,
            );
            let mut row = [0.0; 9];
            row.copy_from_slice(m.transpose().as_slice()); // row-major
            anchor_response.push(row);
        }
    }
    ResponseTables {
        vertices: nv,
        anchors: anchors.len(),
        normal_compliance,
        anchor_response,
    }
}

fn model(max_contacts: usize) -> (PrecomputedModel, ResponseTables) {
    let ring = generators::ring(&Default::default()).unwrap();
    let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
    let t = tables(&ring, &anchors);
    let params = PrecomputedParameters {
        youngs_modulus: E,
        poisson_ratio: NU,
        max_contacts,
        max_tools: 2,
    };
    (
        PrecomputedModel::new(ring, anchors, t.clone(), params).unwrap(),
        t,
    )
}

/// A 10 mm sphere pressed `depth` into the ring's top (z = 0.140) at x, or its side (x = 0.070).
fn top(depth: Real) -> ToolState {
    ToolState {
        world_t_tool: Iso3::translation(0.0, 0.0, 0.150 - depth),
        probe: Probe::Sphere { radius: 0.010 },
        velocity: Vec3::zeros(),
    }
}

fn side(depth: Real) -> ToolState {
    ToolState {
        world_t_tool: Iso3::translation(0.080 - depth, 0.0, 0.070),
        ..top(0.0)
    }
}

#[test]
fn the_felt_force_solves_the_series_relation_and_the_anchors_follow_the_table() {
    let (mut m, t) = model(2);
    let mut out = TickOutput::for_physics(&m, 1);
    m.step(&[top(1.0e-3)], &mut out);
    assert!(!out.faults.any(), "{:?}", out.faults);
    let r = out.regions[0];
    let f = out.tool_forces[0];
    assert!(f.z > 0.0, "the hand is pushed back up: {f}");
    assert!((f + r.force).norm() < 1e-15 * f.norm());
    // the force's magnitude against the series relation at this region's compliance
    let obj = m.object();
    let nv = t.vertices;
    // recompute the interpolated compliance from the face the region reports is not exposed;
    // bound it by the face's vertex values instead
    let near: Vec<Real> = obj
        .positions()
        .iter()
        .enumerate()
        .filter(|(_, p)| (*p - r.point).norm() < 0.006)
        .map(|(v, _)| t.normal_compliance[v])
        .collect();
    let (cmin, cmax) = near
        .iter()
        .fold((Real::INFINITY, 0.0 as Real), |(a, b), &c| {
            (a.min(c), b.max(c))
        });
    let e_star = E / (1.0 - NU * NU);
    let kappa = 1.0 / 0.010 + obj.mean_curvature().iter().cloned().fold(0.0, Real::max);
    let hi = series_force(e_star, r.depth, cmin, 0.010);
    let lo = series_force(e_star, r.depth, cmax, 1.0 / kappa);
    assert!(
        (lo..=hi).contains(&f.norm()),
        "{} N not in [{lo}, {hi}]",
        f.norm()
    );
    // a compliant object: the force is far below a solid block's Hertz force at this depth
    let hertz = 4.0 / 3.0 * e_star * 0.010_f64.sqrt() * r.depth.powf(1.5);
    assert!(f.norm() < 0.5 * hertz);
    // anchors move by G(A_j, P) F: bounded by the table's values near P times |F|
    for (j, u) in out.anchor_displacements.iter().enumerate() {
        let gmax = (0..nv)
            .filter(|&v| (obj.positions()[v] - r.point).norm() < 0.006)
            .map(|v| Mat3::from_row_slice(&t.anchor_response[j * nv + v]).norm())
            .fold(0.0, Real::max);
        assert!(u.norm() <= gmax * f.norm() * (1.0 + 1e-12), "anchor {j}");
        assert!(u.norm() > 0.0, "anchor {j} moved");
    }
    assert!(out.anchor_forces.iter().all(|a| *a == Vec3::zeros()));
}

#[test]
fn two_simultaneous_loads_superpose_to_round_off() {
    let (mut m, _) = model(4);
    let mut out = TickOutput::for_physics(&m, 2);
    let away = ToolState {
        world_t_tool: Iso3::translation(1.0, 1.0, 1.0),
        ..top(0.0)
    };
    m.step(&[top(1.5e-3), away], &mut out);
    let (u_a, f_a) = (out.anchor_displacements.clone(), out.tool_forces[0]);
    m.step(&[away, side(1.0e-3)], &mut out);
    let (u_b, f_b) = (out.anchor_displacements.clone(), out.tool_forces[1]);
    m.step(&[top(1.5e-3), side(1.0e-3)], &mut out);
    assert_eq!(out.regions.len(), 2);
    assert!((out.tool_forces[0] - f_a).norm() <= 1e-14 * f_a.norm());
    assert!((out.tool_forces[1] - f_b).norm() <= 1e-14 * f_b.norm());
    for j in 0..u_a.len() {
        let sum = u_a[j] + u_b[j];
        assert!(
            (out.anchor_displacements[j] - sum).norm() <= 1e-14 * sum.norm(),
            "anchor {j}: {} vs {}",
            out.anchor_displacements[j],
            sum
        );
    }
}

#[test]
fn the_force_grows_with_depth_and_vanishes_without_contact() {
    let (mut m, _) = model(2);
    let mut out = TickOutput::for_physics(&m, 1);
    let mut last = 0.0;
    for k in 1..=20 {
        m.step(&[top(k as Real * 1e-4)], &mut out);
        let f = out.tool_forces[0].norm();
        assert!(
            f > last,
            "depth {} mm: {f} N after {last} N",
            k as Real * 0.1
        );
        last = f;
    }
    m.step(&[top(-1e-3)], &mut out);
    assert_eq!(out.tool_forces[0], Vec3::zeros());
    assert!(out.anchor_displacements.iter().all(|u| *u == Vec3::zeros()));
}

#[test]
fn tables_of_another_mesh_or_with_bad_entries_are_refused() {
    let ring = generators::ring(&Default::default()).unwrap();
    let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
    let mut t = tables(&ring, &anchors);
    let params = PrecomputedParameters {
        youngs_modulus: E,
        poisson_ratio: NU,
        max_contacts: 1,
        max_tools: 1,
    };
    t.vertices += 1;
    assert!(matches!(
        PrecomputedModel::new(ring.clone(), anchors.clone(), t.clone(), params),
        Err(PrecomputedBuildError::Mismatch { .. })
    ));
    t.vertices -= 1;
    t.normal_compliance[5] = -1.0;
    assert!(matches!(
        PrecomputedModel::new(ring.clone(), anchors.clone(), t.clone(), params),
        Err(PrecomputedBuildError::BadEntry(5))
    ));
    t.normal_compliance[5] = 0.0;
    t.anchor_response[3][4] = Real::NAN;
    assert!(matches!(
        PrecomputedModel::new(ring, anchors, t, params),
        Err(PrecomputedBuildError::BadEntry(_))
    ));
}

/// What the worker draws for the precomputed tier (`deform_core::physical::anchored`): the
/// skeleton tier's load-path field of the same object, corrected so that it passes through the
/// tier's own anchor displacements, zero on the support, and the load-path field itself at the
/// contact (the correction fades there). Synthetic tables: the anchors move by the tables, not
/// by the load paths, so the residuals are large and the correction is exercised.
#[test]
fn the_drawn_surface_passes_through_the_anchors_and_is_the_load_path_field_at_the_contact() {
    use deform_core::interp::SurfaceInterpolator;
    use deform_core::scene::Scene;
    use deform_core::surface::TierSurface;
    use deform_core::tiers::SceneModel;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let scene = Scene::load(dir.join("ring.toml")).unwrap();
    let object = scene.build_object(&dir).unwrap();
    let anchors = scene.anchor_set(&object).unwrap();
    let t = tables(&object, &anchors);
    let model = SceneModel::Precomputed(
        PrecomputedModel::new(object, anchors, t, scene.precomputed_parameters()).unwrap(),
    );
    let interp = || {
        SurfaceInterpolator::new(model.object(), model.anchors(), &scene.interp_parameters())
            .unwrap()
    };
    let skeleton = scene.physical_parameters(model.object());
    let mut drawn = TierSurface::new(&model, interp(), Some(skeleton), 2).unwrap();
    let mut plain = TierSurface::new(&model, interp(), None, 2).unwrap();
    assert!(drawn.is_field(&model) && !plain.is_field(&model));
    let mut m = model;
    let mut out = TickOutput::for_physics(&m, 1);
    m.step(&[top(1.0e-3)], &mut out);
    assert_eq!(out.regions.len(), 1);
    let nv = m.object().vertex_count();
    let (mut u, mut u_plain) = (vec![Vec3::zeros(); nv], vec![Vec3::zeros(); nv]);
    drawn.draw(&m, &out.regions, &out.anchor_displacements, &mut u);
    plain.draw(&m, &out.regions, &out.anchor_displacements, &mut u_plain);
    assert!(u.iter().all(|x| x.iter().all(|c| c.is_finite())));
    // through every anchor, exactly
    for (j, a) in m.anchors().as_slice().iter().enumerate() {
        let want = out.anchor_displacements[j];
        let got = u[a.vertex as usize];
        assert!(
            (got - want).norm() <= 1e-12 * want.norm().max(1e-9),
            "anchor {j}: drawn {got}, tier {want}"
        );
    }
    // nothing moves on the support
    let support = m.object().support();
    assert!(
        (0..nv)
            .filter(|&v| support[v])
            .all(|v| u[v] == Vec3::zeros())
    );
    // at the contact: the load-path field (skeleton tier of the same object, same force), not
    // the anchors' interpolation
    let SceneModel::Precomputed(pm) = &m else {
        unreachable!()
    };
    let field = deform_core::physical::PhysicalSkeletonModel::new(
        pm.object().clone(),
        pm.anchors().clone(),
        skeleton,
    )
    .unwrap();
    let loads: Vec<_> = out.regions.iter().map(|r| r.field_load()).collect();
    let mut u_field = vec![Vec3::zeros(); nv];
    field.surface_field(&loads, &mut u_field);
    let p = out.regions[0].point;
    let near = (0..nv)
        .min_by(|&a, &b| {
            let d = |v: usize| (m.object().positions()[v] - p).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let correction = (u[near] - u_field[near]).norm();
    assert!(
        correction <= 1e-3 * u_field[near].norm(),
        "the correction at the contact is {correction} m against a field of {} m",
        u_field[near].norm()
    );
    // between the anchors and the contact it is not the plain interpolation of the anchors
    let (mut differ, mut size) = (0.0, 0.0);
    for v in 0..nv {
        differ += (u[v] - u_plain[v]).norm_squared();
        size += u[v].norm_squared();
    }
    assert!(differ > 1e-4 * size, "{differ} vs {size}");
}
