//! A model tier against the FEM, at one press of the scene given: the felt force at 0.5/1/2 mm
//! sphere depth (tier vs FEM rigid-sphere contact) and the anchor displacements per newton
//! (tier vs FEM patch load of the tier's force). The `precomputed` tier's tables are built at
//! LEVEL, the reference FEM is one level finer.
//!
//! `cargo run --release -p fem --example tier_check -- scenes/ring.toml 0.0,0.0,0.14 [LEVEL] [TIER]`
//! (TIER: `precomputed`, the default, `skeleton` or `paper`)
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Vec3};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, Scene};
use fem::precompute::{PrecomputeOptions, response_tables};
use fem::{Load, Model};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = std::path::Path::new(&args[0]);
    let at: Vec<f64> = args[1].split(',').map(|s| s.parse().unwrap()).collect();
    let level: usize = args.get(2).map_or(1, |s| s.parse().unwrap());
    let mut scene = Scene::load(path).unwrap();
    scene.model.kind = match args.get(3).map_or("precomputed", String::as_str) {
        "precomputed" => ModelKind::Precomputed,
        "skeleton" => ModelKind::Skeleton,
        "paper" => ModelKind::Paper,
        other => panic!("unknown tier {other}: precomputed, skeleton or paper"),
    };
    let dir = path.parent().unwrap();
    let object = scene.build_object(dir).unwrap();
    let anchors = scene.anchor_set(&object).unwrap();
    let tables = (scene.model.kind == ModelKind::Precomputed).then(|| {
        let t = std::time::Instant::now();
        let opts = PrecomputeOptions {
            level,
            ..PrecomputeOptions::default()
        };
        let (tables, report) =
            response_tables(&scene, &object, &anchors, &opts, &mut |_, _| {}).unwrap();
        println!(
            "precompute level {level}: {} dofs, {} solves, {:.1} s",
            report.dofs,
            report.solves,
            t.elapsed().as_secs_f64()
        );
        tables
    });
    let mut model = scene.build_model(object, tables).unwrap();
    let reference = Model::graded(&scene, level + 1, Some([at[0], at[1], at[2]])).unwrap();
    let sp = reference.snap([at[0], at[1], at[2]]).unwrap();
    let n = Vec3::from(sp.normal);
    let p = Vec3::from(sp.x);
    let mut out = TickOutput::for_physics(&model, 1);
    for depth in [0.5e-3, 1.0e-3, 2.0e-3] {
        let c = p + n * (0.010 - depth);
        let tool = ToolState {
            world_t_tool: Iso3::translation(c.x, c.y, c.z),
            probe: Probe::Sphere { radius: 0.010 },
            velocity: Vec3::zeros(),
        };
        model.step(&[tool], &mut out);
        let f_tier = out.tool_forces[0].norm();
        let sol = reference
            .solve(&Load::Sphere {
                at: sp.x,
                radius: 0.010,
                depth,
            })
            .unwrap();
        let f_fem = Vec3::from(sol.reaction_n).norm();
        println!(
            "depth {:.1} mm: tier {f_tier:.3} N, FEM (level {}) {f_fem:.3} N, ratio {:.2}",
            depth * 1e3,
            level + 1,
            f_tier / f_fem
        );
        if depth == 1.0e-3 {
            let force = -out.tool_forces[0];
            let fsol = reference
                .solve(&Load::Force {
                    at: sp.x,
                    force: [force.x, force.y, force.z],
                    patch_radius: 0.004,
                })
                .unwrap();
            for (j, a) in model.anchors().as_slice().iter().enumerate() {
                let u_fem = Vec3::from(
                    fsol.displacement_at([a.position.x, a.position.y, a.position.z])
                        .unwrap(),
                );
                let u_tier = out.anchor_displacements[j];
                let cos = u_fem.dot(&u_tier) / (u_fem.norm() * u_tier.norm()).max(1e-300);
                println!(
                    "  anchor {j} at {:?}: |u| tier {:.4} mm, FEM {:.4} mm, ratio {:.2}, cos {cos:.3}",
                    [a.position.x, a.position.y, a.position.z].map(|x| (x * 1e3).round()),
                    u_tier.norm() * 1e3,
                    u_fem.norm() * 1e3,
                    u_tier.norm() / u_fem.norm().max(1e-300),
                );
            }
        }
    }
}
