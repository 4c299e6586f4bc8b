//! Fits the `skeleton` tier's per-family calibration factors (`deform_core::physical::Calibration`)
//! to the converged finite-element felt force (`deform_core::physical::reference`): for each
//! family, the factor in [0.5, 1.5] that minimises the worst relative force error over its objects
//! and depths, and the errors before (the textbook solutions, factor 1) and after. The bounds are
//! a physical judgement: a textbook solution that needs more than +-50 % is the wrong model, not
//! a constant to tune (the solid's fit stops at the bound: its remaining error is the local
//! contact's, where the factor has little leverage).
//!
//! `cargo run --release -p deform-core --example calibrate_skeleton`
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Real, Vec3};
use deform_core::physical::reference::{FEM_FELT_FORCE, FemFeltForce};
use deform_core::physical::{Calibration, PhysicalSkeletonModel, Structure};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::Scene;
use std::path::Path;

/// The tier's felt force over the reference's depths with `calibration`.
fn forces(entry: &FemFeltForce, calibration: Calibration) -> ([Real; 4], Structure) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes")
        .join(entry.scene);
    let scene = Scene::load(&path).expect("shipped scene");
    let object = scene.build_object(path.parent().unwrap()).expect("object");
    let anchors = scene.anchor_set(&object).expect("anchors");
    let mut params = scene.physical_parameters(&object);
    params.calibration = calibration;
    let structure = params.structure;
    let mut model = PhysicalSkeletonModel::new(object, anchors, params).expect("tier");
    let mut out = TickOutput::for_physics(&model, 1);
    let mut f = [0.0; 4];
    for (i, d) in entry.depths.iter().enumerate() {
        let c = Vec3::from(entry.at) + Vec3::from(entry.normal) * (entry.probe_radius - d);
        let tool = ToolState {
            world_t_tool: Iso3::translation(c.x, c.y, c.z),
            probe: Probe::Sphere {
                radius: entry.probe_radius,
            },
            velocity: Vec3::zeros(),
        };
        model.step(&[tool], &mut out);
        f[i] = out.tool_forces[0].norm();
    }
    (f, structure)
}

fn worst(entries: &[&FemFeltForce], calibration: Calibration) -> Real {
    entries
        .iter()
        .flat_map(|e| {
            let (f, _) = forces(e, calibration);
            (0..4).map(move |i| (f[i] / e.force[i] - 1.0).abs())
        })
        .fold(0.0, Real::max)
}

fn main() {
    let families: Vec<(&FemFeltForce, Structure)> = FEM_FELT_FORCE
        .iter()
        .map(|e| (e, forces(e, Calibration::TEXTBOOK).1))
        .collect();
    let mut fitted = Calibration::TEXTBOOK;
    for name in ["ring", "shell", "solid"] {
        let members: Vec<&FemFeltForce> = families
            .iter()
            .filter(|(_, s)| s.name() == name)
            .map(|(e, _)| *e)
            .collect();
        let Some(structure) = families
            .iter()
            .find(|(_, s)| s.name() == name)
            .map(|(_, s)| *s)
        else {
            continue;
        };
        let mut best = (Real::INFINITY, 1.0);
        for k in 0..=100 {
            let factor = 0.5 + 0.01 * k as Real;
            let mut c = Calibration::TEXTBOOK;
            c.set(&structure, factor);
            let w = worst(&members, c);
            if w < best.0 {
                best = (w, factor);
            }
        }
        fitted.set(&structure, best.1);
        eprintln!(
            "{name}: factor {:.2}, worst force error {:.3}",
            best.1, best.0
        );
    }
    println!("fitted: {fitted:?}");
    println!(
        "| object | family | tier / FEM at 0.2, 0.5, 1, 2 mm: textbook (factor 1) | calibrated |"
    );
    println!("|---|---|---|---|");
    for (e, s) in &families {
        let (before, _) = forces(e, Calibration::TEXTBOOK);
        let (after, _) = forces(e, fitted);
        let fmt = |f: [Real; 4]| {
            (0..4)
                .map(|i| format!("{:.2}", f[i] / e.force[i]))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        println!(
            "| {} | {} (factor {:.2}) | {} | {} |",
            e.scene,
            s.name(),
            fitted.of(s),
            fmt(before),
            fmt(after)
        );
    }
}
