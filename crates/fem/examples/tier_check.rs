//! A model tier against the FEM, at one press of the scene given: the felt force at 0.5/1/2 mm
//! sphere depth (tier vs FEM rigid-sphere contact) and the anchor displacements per newton
//! (tier vs FEM patch load of the tier's force), and at 1 mm the surface the worker draws for the
//! tier (`deform_core::surface::TierSurface`: for `precomputed` the anchors carried by the
//! load-path field) and the plain anchor interpolation, against the FEM's surface under the same
//! sphere at the same depth (area-weighted relative L2 over the vertices off the support). The
//! `precomputed` tier's tables are built at LEVEL, the reference FEM is REF_LEVEL (default one
//! level finer).
//!
//! `cargo run --release -p fem --example tier_check -- scenes/ring.toml 0.0,0.0,0.14 [LEVEL] [TIER] [REF_LEVEL]`
//! (TIER: `precomputed`, the default, `skeleton` or `paper`)
use deform_core::contact::{Probe, ToolState};
use deform_core::interp::SurfaceInterpolator;
use deform_core::math::{Iso3, Vec3};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, Scene};
use deform_core::surface::TierSurface;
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
    let ref_level: usize = args.get(4).map_or(level + 1, |s| s.parse().unwrap());
    let interp =
        || SurfaceInterpolator::new(model.object(), model.anchors(), &scene.interp_parameters());
    let mut plain = TierSurface::new(&model, interp().unwrap(), None, 2).unwrap();
    let skeleton = scene.physical_parameters(model.object());
    let mut drawn = TierSurface::new(&model, interp().unwrap(), Some(skeleton), 2).unwrap();
    let reference = Model::graded(&scene, ref_level, Some([at[0], at[1], at[2]])).unwrap();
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
            ref_level,
            f_tier / f_fem
        );
        if depth == 1.0e-3 {
            let vc = model.object().vertex_count();
            let (mut u_drawn, mut u_plain) = (vec![Vec3::zeros(); vc], vec![Vec3::zeros(); vc]);
            let t = std::time::Instant::now();
            drawn.draw(
                &model,
                &out.regions,
                &out.anchor_displacements,
                &mut u_drawn,
            );
            let drawn_s = t.elapsed().as_secs_f64();
            plain.draw(
                &model,
                &out.regions,
                &out.anchor_displacements,
                &mut u_plain,
            );
            let object = model.object();
            let (mut e_drawn, mut e_plain, mut den) = (0.0, 0.0, 0.0);
            for v in (0..vc).filter(|&v| !object.support()[v]) {
                let x = object.positions()[v];
                let Some(us) = sol.displacement_at([x.x, x.y, x.z]).map(Vec3::from) else {
                    continue;
                };
                let w = object.vertex_areas()[v];
                e_drawn += w * (u_drawn[v] - us).norm_squared();
                e_plain += w * (u_plain[v] - us).norm_squared();
                den += w * us.norm_squared();
            }
            println!(
                "  surface at 1 mm vs FEM (same sphere, same depth), relative L2: drawn {:.3} ({:.2} ms), anchors interpolated {:.3}",
                (e_drawn / den).sqrt(),
                drawn_s * 1e3,
                (e_plain / den).sqrt()
            );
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
