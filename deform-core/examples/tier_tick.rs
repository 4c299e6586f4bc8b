//! What each model tier costs per servo tick on the shipped scenes: the probe held 1 mm deep at
//! the scene's press point (regions held, no rebuild), 20 000 ticks per tier after 2 000 warm-up
//! ticks, the median and the 99th percentile of the per-tick time, and the cost of one region
//! (re)build (the first tick of a press).
//!
//! `cargo run --release -p deform-core --example tier_tick`
//! (timings on a loaded machine are upper bounds; compare the tiers within one run)
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Real, Vec3};
use deform_core::physical::reference::FEM_FELT_FORCE;
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, Scene};
use std::path::Path;
use std::time::Instant;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    println!("| scene | tier | tick median [us] | tick p99 [us] | first tick (build) [us] |");
    println!("|---|---|---|---|---|");
    for e in FEM_FELT_FORCE
        .iter()
        .filter(|e| !e.scene.starts_with("study/"))
    {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenes")
            .join(e.scene);
        for kind in [ModelKind::Paper, ModelKind::Skeleton] {
            let mut scene = Scene::load(&path).expect("shipped scene");
            scene.model.kind = kind;
            let object = scene.build_object(path.parent().unwrap()).expect("object");
            let mut model = scene.build_model(object, None).expect("model");
            let tools = scene.tools.len();
            let mut out = TickOutput::for_physics(&model, tools);
            let c = Vec3::from(e.at) + Vec3::from(e.normal) * (e.probe_radius - 1.0e-3);
            let away = ToolState {
                world_t_tool: Iso3::translation(0.0, 0.0, 10.0),
                probe: Probe::Sphere {
                    radius: e.probe_radius,
                },
                velocity: Vec3::zeros(),
            };
            let mut pose = vec![away; tools];
            pose[0].world_t_tool = Iso3::translation(c.x, c.y, c.z);
            let t0 = Instant::now();
            model.step(&pose, &mut out);
            let first = t0.elapsed().as_secs_f64() * 1e6;
            let mut samples: Vec<f64> = Vec::with_capacity(20_000);
            for i in 0..22_000 {
                let t = Instant::now();
                model.step(&pose, &mut out);
                let dt = t.elapsed().as_secs_f64() * 1e6;
                if i >= 2_000 {
                    samples.push(dt);
                }
            }
            samples.sort_by(f64::total_cmp);
            let f: Real = out.tool_forces[0].norm();
            assert!(f > 0.0, "{}: the probe presses", e.scene);
            println!(
                "| {} | {} | {:.2} | {:.2} | {:.1} |",
                e.scene,
                model.kind(),
                percentile(&samples, 0.5),
                percentile(&samples, 0.99),
                first
            );
        }
    }
}
