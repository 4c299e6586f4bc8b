//! The `skeleton` tier (`deform_core::physical`) against the converged finite-element reference
//! of the project (committed values, not a FEM run) and against the physics it rests on: the felt
//! force at 0.2-2 mm on the four shipped objects and the unshipped thick ring, the ring's sides
//! bulging outward under a top press, linearity and superposition of the anchor motion, zero
//! force without contact and a contained non-finite input.
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Point3, Real, Vec3};
use deform_core::physical::reference::FEM_FELT_FORCE;
use deform_core::physical::{Calibration, PhysicalSkeletonModel};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, Scene};
use deform_core::tiers::SceneModel;
use std::path::{Path, PathBuf};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

/// The scene's object in the `skeleton` tier.
fn skeleton_tier(file: &str) -> SceneModel {
    let path = scenes().join(file);
    let mut scene = Scene::load(&path).unwrap();
    scene.model.kind = ModelKind::Skeleton;
    let object = scene.build_object(path.parent().unwrap()).unwrap();
    scene.build_model(object, None).unwrap()
}

/// A sphere of radius `r` pressed `depth` below `at` along `-normal`.
fn press(at: [Real; 3], normal: [Real; 3], r: Real, depth: Real) -> ToolState {
    let c = Vec3::from(at) + Vec3::from(normal) * (r - depth);
    ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: r },
        velocity: Vec3::zeros(),
    }
}

/// The worst relative felt-force error over the reference objects and depths with
/// `calibration`, printing the ratios.
fn worst_force_error(calibration: Calibration) -> (Real, String) {
    let mut worst: (Real, String) = (0.0, String::new());
    for e in FEM_FELT_FORCE {
        let path = scenes().join(e.scene);
        let scene = Scene::load(&path).unwrap();
        let object = scene.build_object(path.parent().unwrap()).unwrap();
        let anchors = scene.anchor_set(&object).unwrap();
        let mut params = scene.physical_parameters(&object);
        params.calibration = calibration;
        let mut model = PhysicalSkeletonModel::new(object, anchors, params).unwrap();
        let mut out = TickOutput::for_physics(&model, 1);
        let mut ratios = [0.0; 4];
        for (i, depth) in e.depths.into_iter().enumerate() {
            model.step(&[press(e.at, e.normal, e.probe_radius, depth)], &mut out);
            let f = out.tool_forces[0];
            // pushed back out along the normal
            assert!(
                f.dot(&Vec3::from(e.normal)) > 0.99 * f.norm(),
                "{}: {f}",
                e.scene
            );
            ratios[i] = f.norm() / e.force[i];
            let err = (ratios[i] - 1.0).abs();
            if err > worst.0 {
                worst = (err, format!("{} at {} mm", e.scene, depth * 1e3));
            }
        }
        println!(
            "{}: tier / FEM at 0.2, 0.5, 1, 2 mm = {ratios:.3?}",
            e.scene
        );
    }
    worst
}

#[test]
fn the_felt_force_is_within_20_percent_of_the_converged_fem() {
    // the goal for this tier, with the fitted factors ...
    let (fitted, at) = worst_force_error(Calibration::default());
    assert!(fitted <= 0.20, "worst {fitted:.3} on {at}");
    // ... and already with the textbook solutions: the fit is a correction, not the model
    let (textbook, at) = worst_force_error(Calibration::TEXTBOOK);
    assert!(textbook <= 0.20, "textbook: worst {textbook:.3} on {at}");
    assert!(
        fitted < textbook,
        "the fit improves on the textbook: {fitted} vs {textbook}"
    );
}

#[test]
fn a_ring_pressed_at_the_top_bulges_at_its_sides() {
    let mut model = skeleton_tier("ring.toml");
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(
        &[press([0.0, 0.0, 0.140], [0.0, 0.0, 1.0], 0.010, 1.0e-3)],
        &mut out,
    );
    let centre = Point3::new(0.0, 0.0, 0.070);
    let mut sides = 0;
    for (a, u) in model
        .anchors()
        .as_slice()
        .iter()
        .zip(&out.anchor_displacements)
    {
        let r = a.position - centre;
        // anchors near the horizontal diameter move away from the centre (thin-ring theory:
        // by about 0.46 of the top's motion); anchors near the top move down
        if r.z.abs() < 0.3 * r.norm() {
            sides += 1;
            assert!(u.x * r.x > 0.0, "side anchor at {r} moved {u}");
        }
        if r.z > 0.8 * r.norm() {
            assert!(u.z < 0.0, "top anchor at {r} moved {u}");
        }
    }
    assert!(sides >= 2, "the ring's default anchors include its sides");
}

#[test]
fn two_contacts_couple_through_the_ring_and_the_anchors_superpose() {
    let mut model = skeleton_tier("ring-two-contacts.toml");
    let mut out = TickOutput::for_physics(&model, 2);
    // on the outer equator of the tube at +-45 degrees from the top (centre (0, 0, 70) mm,
    // outer radius 70 mm)
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let (r, c) = (0.070, 0.070);
    let left = press([-r * h, 0.0, c + r * h], [-h, 0.0, h], 0.010, 1.0e-3);
    let right = press([r * h, 0.0, c + r * h], [h, 0.0, h], 0.010, 1.0e-3);
    let away = ToolState {
        world_t_tool: Iso3::translation(0.0, 0.0, 1.0),
        ..left
    };
    let run = |model: &mut SceneModel, out: &mut TickOutput, a: ToolState, b: ToolState| {
        model.step(&[away, away], out); // forget the regions
        model.step(&[a, b], out);
        (out.anchor_displacements.clone(), out.tool_forces.clone())
    };
    let (ul, fl) = run(&mut model, &mut out, left, away);
    let (ur, fr) = run(&mut model, &mut out, away, right);
    let (both, fb) = run(&mut model, &mut out, left, right);
    assert!(fl[0].norm() > 0.0 && fr[1].norm() > 0.0);
    // the two presses are mirror images: equal forces alone and together
    assert!((fl[0].norm() - fr[1].norm()).abs() < 1e-9 * fl[0].norm());
    // (together to 1e-3: the tessellation's diagonals break the mirror slightly, and the strong
    // coupling of two shoulders 90 degrees apart amplifies it)
    assert!(
        (fb[0].norm() - fb[1].norm()).abs() < 1e-3 * fb[0].norm(),
        "{} vs {}",
        fb[0].norm(),
        fb[1].norm()
    );
    // pressing one shoulder of the ring pushes the other one out, towards its probe: together
    // each probe feels more than alone (the finite-element model's cross compliance has the
    // same sign: crates/fem/examples/two_loads.rs)
    assert!(fb[0].norm() > 1.01 * fl[0].norm(), "{} vs {}", fb[0], fl[0]);
    // the coupled solve meets every region's series relation: the same forces again next tick
    model.step(&[left, right], &mut out);
    assert!((out.tool_forces[0] - fb[0]).norm() < 1e-9 * fb[0].norm());
    // the anchors superpose: each region's response scaled by its own (coupled) force
    let (sl, sr) = (fb[0].norm() / fl[0].norm(), fb[1].norm() / fr[1].norm());
    for j in 0..both.len() {
        let sum = ul[j] * sl + ur[j] * sr;
        assert!(
            (both[j] - sum).norm() <= 1e-9 * sum.norm().max(1e-9),
            "anchor {j}: {} vs {sum}",
            both[j]
        );
    }
    // mirror symmetry of the two presses about x = 0: the anchors' x motions cancel in sum
    let net: Real = both.iter().map(|u| u.x).sum();
    let scale: Real = both.iter().map(|u| u.norm()).sum();
    assert!(net.abs() < 0.05 * scale, "{net} vs {scale}");
    // no contact: no force, anchors at rest
    model.step(&[away, away], &mut out);
    assert!(out.tool_forces.iter().all(|f| *f == Vec3::zeros()));
    assert!(out.anchor_displacements.iter().all(|u| *u == Vec3::zeros()));
    // a non-finite pose is ignored, never written
    let bad = ToolState {
        world_t_tool: Iso3::translation(Real::NAN, 0.0, 0.0),
        ..left
    };
    model.step(&[bad, right], &mut out);
    assert!(out.faults.non_finite_input);
    assert!(
        out.tool_forces
            .iter()
            .chain(&out.anchor_displacements)
            .all(|v| v.iter().all(|x| x.is_finite()))
    );
}

/// The anchors' displacement per newton against the committed converged finite-element values
/// of the accuracy study (docs/accuracy/accuracy.json, the `baseline` rows of the normal load
/// case: the FEM under a patch load along -n at the press point, read at the scene's anchors;
/// the compared anchors are those the FEM moves by at least 10 % of its largest). The skeleton
/// tier has the same anchors as the baseline (the scene's).
#[test]
fn the_anchors_move_as_the_converged_fem_does() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/accuracy/accuracy.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let study: serde_json::Value = serde_json::from_str(&text).unwrap();
    // (object, scene file, magnitude tolerance, share): the goal is 25 %; the solid sits
    // at its edge (docs/tiers.md). Anchors the FEM moves by at least `share` of its largest motion
    // are held to the same goal as the study's compared ones: on the dome, its flanks (about 5 %
    // of the apex's motion, moved outward by the shell's membrane field)
    let cases = [
        ("ring", "ring.toml", 0.25, 1.0),
        (
            "holed-cylinder-grasp",
            "holed-cylinder-grasp.toml",
            0.25,
            1.0,
        ),
        ("thick-ring", "study/thick-ring.toml", 0.25, 1.0),
        ("half-ellipse-shell", "half-ellipse-shell.toml", 0.25, 0.03),
        ("ellipsoid", "ellipsoid.toml", 0.30, 1.0),
    ];
    for (object, file, tolerance, share) in cases {
        let row = study["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["object"] == object && r["case"] == "normal" && r["config"] == "baseline")
            .unwrap_or_else(|| panic!("{object}: no baseline row"));
        let reference = FEM_FELT_FORCE.iter().find(|e| e.scene == file).unwrap();
        let mut model = skeleton_tier(file);
        let mut out = TickOutput::for_physics(&model, model.max_tools());
        let mut tools = vec![
            ToolState {
                world_t_tool: Iso3::translation(0.0, 0.0, 10.0),
                ..press(reference.at, reference.normal, reference.probe_radius, 0.0)
            };
            model.max_tools()
        ];
        tools[0] = press(
            reference.at,
            reference.normal,
            reference.probe_radius,
            1.0e-3,
        );
        model.step(&tools, &mut out);
        let f = out.tool_forces[0].norm();
        let mut compared = 0;
        let fem_of = |a: &serde_json::Value| {
            let fem: Vec<Real> = serde_json::from_value(a["fem_u_per_n"].clone()).unwrap();
            Vec3::new(fem[0], fem[1], fem[2])
        };
        let largest = row["global"]["anchors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| fem_of(a).norm())
            .fold(0.0, Real::max);
        for a in row["global"]["anchors"].as_array().unwrap() {
            let j = a["index"].as_u64().unwrap() as usize;
            let rest: Vec<Real> = serde_json::from_value(a["rest"].clone()).unwrap();
            let anchor = model.anchors().as_slice()[j].position;
            assert!((anchor - Point3::new(rest[0], rest[1], rest[2])).norm() < 1e-9);
            let fem = fem_of(a);
            let tier = out.anchor_displacements[j] / f;
            if !a["compared"].as_bool().unwrap() && fem.norm() < share * largest {
                println!(
                    "{object} anchor {j} (not compared: the FEM moves it little): tier {:.2e} m/N, FEM {:.2e} m/N, cos {:.3}",
                    tier.norm(),
                    fem.norm(),
                    tier.dot(&fem) / (tier.norm() * fem.norm())
                );
                continue;
            }
            compared += 1;
            let cos = tier.dot(&fem) / (tier.norm() * fem.norm());
            let ratio = tier.norm() / fem.norm();
            println!("{object} anchor {j}: |u| tier/FEM {ratio:.3}, cos {cos:.4}");
            assert!(cos >= 0.95, "{object} anchor {j}: cos {cos}");
            assert!(
                (ratio - 1.0).abs() <= tolerance,
                "{object} anchor {j}: ratio {ratio}"
            );
        }
        assert!(compared >= 2, "{object}: {compared} anchors compared");
    }
}

/// The surface field (`deform_core::physical::field`, what the worker draws for this tier) is the
/// anchors' own load-path response wherever there is an anchor: with the local share of the depth
/// set to zero (no Hertz dent) it equals the anchor displacements the step published (to 1e-3 of
/// the largest: the field tabulates the ring's beam field along each half ring, the anchors
/// integrate it), so the anchors' check against the converged FEM above holds for the field at
/// the anchors. It is linear in the force, zero on the support, and finite for any input.
#[test]
fn the_surface_field_is_the_anchors_response_and_is_linear() {
    for (file, at, normal) in [
        ("ring.toml", [0.0, 0.0, 0.140], [0.0, 0.0, 1.0]),
        (
            "half-ellipse-shell.toml",
            [0.0, 0.0, 0.100],
            [0.0, 0.0, 1.0],
        ),
        ("ellipsoid.toml", [0.0, 0.0, 0.080], [0.0, 0.0, 1.0]),
    ] {
        let mut model = skeleton_tier(file);
        let mut out = TickOutput::for_physics(&model, model.max_tools());
        let far = ToolState {
            world_t_tool: Iso3::translation(0.0, 0.0, 10.0),
            ..press(at, normal, 0.010, 0.0)
        };
        let mut tools = vec![far; model.max_tools()];
        tools[0] = press(at, normal, 0.010, 1.0e-3);
        model.step(&tools, &mut out);
        assert_eq!(out.regions.len(), 1, "{file}");
        let mut load = out.regions[0].field_load();
        load.depth = 0.0; // no local share: the load paths alone
        let n = model.object().vertex_count();
        let mut field = vec![Vec3::zeros(); n];
        assert!(model.surface_field(&[load], &mut field), "{file}");
        let largest = out
            .anchor_displacements
            .iter()
            .map(|u| u.norm())
            .fold(0.0, f64::max);
        assert!(largest > 0.0, "{file}: the anchors move");
        for (a, u) in model
            .anchors()
            .as_slice()
            .iter()
            .zip(&out.anchor_displacements)
        {
            let f = field[a.vertex as usize];
            assert!(
                (f - u).norm() <= 1e-3 * largest,
                "{file}: anchor at vertex {}: field {f} vs anchor {u}",
                a.vertex
            );
        }
        let mut doubled = vec![Vec3::zeros(); n];
        let twice = deform_core::physical::FieldLoad {
            force: load.force * 2.0,
            ..load
        };
        assert!(model.surface_field(&[twice], &mut doubled));
        let mut moved = 0;
        for v in 0..n {
            assert!((doubled[v] - field[v] * 2.0).norm() <= 1e-12 + 1e-9 * field[v].norm());
            if model.object().support()[v] {
                assert_eq!(field[v], Vec3::zeros(), "{file}: support vertex {v}");
            } else if field[v].norm() > 0.0 {
                moved += 1;
            }
        }
        assert!(moved > n / 4, "{file}: only {moved} of {n} vertices move");
        // a load with non-finite values is skipped, not spread over the surface
        let bad = deform_core::physical::FieldLoad {
            force: Vec3::new(f64::NAN, 0.0, 1.0),
            ..load
        };
        assert!(model.surface_field(&[bad], &mut field));
        assert!(field.iter().all(|u| *u == Vec3::zeros()), "{file}");
    }
}

/// With the local share of the depth, the surface meets the probe: the vertex under a ring's and
/// a shell's top press moves down by the probe's depth (global motion plus the Hertz imprint;
/// within 15 %, the vertex sits up to half an edge from P), and the ring's sides bulge outward in
/// the field as they do at the anchors.
#[test]
fn the_surface_field_follows_the_probe_and_bulges_the_ring() {
    for (file, top) in [
        ("ring.toml", [0.0, 0.0, 0.140]),
        ("half-ellipse-shell.toml", [0.0, 0.0, 0.100]),
    ] {
        let depth = 1.0e-3;
        let mut model = skeleton_tier(file);
        let mut out = TickOutput::for_physics(&model, model.max_tools());
        let far = ToolState {
            world_t_tool: Iso3::translation(0.0, 0.0, 10.0),
            ..press(top, [0.0, 0.0, 1.0], 0.010, 0.0)
        };
        let mut tools = vec![far; model.max_tools()];
        tools[0] = press(top, [0.0, 0.0, 1.0], 0.010, depth);
        model.step(&tools, &mut out);
        let loads: Vec<_> = out.regions.iter().map(|r| r.field_load()).collect();
        let object = model.object();
        let mut field = vec![Vec3::zeros(); object.vertex_count()];
        assert!(model.surface_field(&loads, &mut field));
        let p = Point3::from(top);
        let (v, _) = object
            .positions()
            .iter()
            .enumerate()
            .map(|(v, x)| (v, (x - p).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        let down = -field[v].z;
        println!(
            "{file}: the vertex under the probe moves {:.3} mm for a {:.1} mm press",
            down * 1e3,
            depth * 1e3
        );
        assert!(
            (down / depth - 1.0).abs() < 0.15,
            "{file}: {down} m for {depth} m"
        );
        if file == "ring.toml" {
            let centre = Point3::new(0.0, 0.0, 0.070);
            let mut sides = 0;
            for (x, u) in object.positions().iter().zip(&field) {
                let r = x - centre;
                if r.z.abs() < 0.1 * r.norm() && r.x.abs() > 0.06 {
                    sides += 1;
                    assert!(u.x * r.x > 0.0, "side vertex at {r} moved {u}");
                }
            }
            assert!(sides >= 4, "{sides} side vertices");
        }
    }
}

/// A press on the ring's flat side (along its axis) goes through the half rings' out-of-plane
/// bending and torsion and the turning of their clamp on its support patch: the anchors near the
/// top move along the press, and the felt force is the finite-element model's within 25 %
/// (0.034 N at 1 mm: `cargo run --release -p fem --example tier_check -- scenes/ring.toml
/// 0,0.01,0.13 1 skeleton`, FEM level 2, 137 541 dofs, and level 3; 0.033 N at level 4. The tier
/// gives 1.19x; 1.32x with a rigid clamp: docs/tiers.md), where the local (Hertz) contact alone
/// would give about 13 N.
#[test]
fn a_press_on_the_rings_flat_side_bends_and_twists_the_ring() {
    let mut model = skeleton_tier("ring.toml");
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(
        &[press([0.0, 0.010, 0.130], [0.0, 1.0, 0.0], 0.010, 1.0e-3)],
        &mut out,
    );
    let f = out.tool_forces[0].norm();
    println!("side press 1 mm: {f:.4} N (FEM level 2: 0.034 N)");
    assert!((f / 0.034 - 1.0).abs() < 0.25, "{f} N");
    let mut top = 0;
    for (a, u) in model
        .anchors()
        .as_slice()
        .iter()
        .zip(&out.anchor_displacements)
    {
        if a.position.z > 0.10 {
            top += 1;
            assert!(-u.y > 0.99 * u.norm(), "anchor at {} moved {u}", a.position);
        }
    }
    assert!(top >= 2, "{top} anchors near the top");
}
