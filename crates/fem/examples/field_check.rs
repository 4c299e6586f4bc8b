//! The surface field a tier shows against the FEM, at one press of the scene given (a 10 mm
//! sphere DEPTH_MM deep at the surface point nearest POINT): the vertex displacements of the
//! anchor interpolation (what the worker draws for `paper`/`precomputed`) and of the tier's own
//! field (`skeleton`), as area-weighted relative L2 errors over the vertices off the support,
//! against the FEM under a patch load of the tier's force (per newton) and against the FEM's
//! surface under the same sphere at the same depth (what the eye sees). `FIELD_PROFILE=1` also
//! prints a meridian through P (normal and tangential motion per newton, FEM and tier).
//!
//! `cargo run --release -p fem --example field_check -- scenes/ring.toml 0.0,0.0,0.14 [LEVEL] [DEPTH_MM]`
//! (`scripts/surface-check.sh LEVEL` runs every shipped object)
use deform_core::contact::{Probe, ToolState};
use deform_core::interp::SurfaceInterpolator;
use deform_core::math::{Iso3, Vec3};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::{ModelKind, Scene};
use fem::{Load, Model};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = std::path::Path::new(&args[0]);
    let at: Vec<f64> = args[1].split(',').map(|s| s.parse().unwrap()).collect();
    let level: usize = args.get(2).map_or(2, |s| s.parse().unwrap());
    let depth = args.get(3).map_or(1.0, |s| s.parse::<f64>().unwrap()) * 1e-3;
    let mut scene = Scene::load(path).unwrap();
    scene.model.kind = ModelKind::Skeleton;
    let dir = path.parent().unwrap();
    let object = scene.build_object(dir).unwrap();
    let mut model = scene.build_model(object, None).unwrap();
    let mut interp =
        SurfaceInterpolator::new(model.object(), model.anchors(), &scene.interp_parameters())
            .unwrap();
    let reference = Model::graded(&scene, level, Some([at[0], at[1], at[2]])).unwrap();
    let sp = reference.snap([at[0], at[1], at[2]]).unwrap();
    let (n, p) = (Vec3::from(sp.normal), Vec3::from(sp.x));
    let c = p + n * (0.010 - depth);
    let tool = ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: 0.010 },
        velocity: Vec3::zeros(),
    };
    let mut out = TickOutput::for_physics(&model, 1);
    model.step(&[tool], &mut out);
    let force = out.regions[0].force;
    let vc = model.object().vertex_count();
    let mut interpolated = vec![Vec3::zeros(); vc];
    let contacts: Vec<_> = out.regions.iter().map(|r| r.influence()).collect();
    interp.apply(&out.anchor_displacements, &contacts, &mut interpolated);
    let loads: Vec<_> = out.regions.iter().map(|r| r.field_load()).collect();
    let mut field = vec![Vec3::zeros(); vc];
    assert!(model.surface_field(&loads, &mut field));
    let t = std::time::Instant::now();
    for _ in 0..20 {
        model.surface_field(&loads, &mut field);
    }
    let field_s = t.elapsed().as_secs_f64() / 20.0;
    let t = std::time::Instant::now();
    for _ in 0..20 {
        interp.apply(&out.anchor_displacements, &contacts, &mut interpolated);
    }
    let interp_s = t.elapsed().as_secs_f64() / 20.0;
    let fsol = reference
        .solve(&Load::Force {
            at: sp.x,
            force: [force.x, force.y, force.z],
            patch_radius: 0.004,
        })
        .unwrap();
    // the same probe at the same depth in the FEM: the surface the eye sees
    let ssol = reference
        .solve(&Load::Sphere {
            at: sp.x,
            radius: 0.010,
            depth,
        })
        .unwrap();
    let sphere_force = Vec3::from(ssol.reaction_n).norm();
    let object = model.object();
    let (mut num_s, mut num_ss, mut den_s) = (0.0, 0.0, 0.0);
    let (mut num_i, mut num_f, mut den) = (0.0, 0.0, 0.0);
    let (mut near_i, mut near_f, mut near_d) = (0.0, 0.0, 0.0);
    for v in 0..vc {
        if object.support()[v] {
            continue;
        }
        let x = object.positions()[v];
        let Some(u) = fsol.displacement_at([x.x, x.y, x.z]) else {
            continue;
        };
        let uf = Vec3::from(u);
        let w = object.vertex_areas()[v];
        if let Some(us) = ssol.displacement_at([x.x, x.y, x.z]).map(Vec3::from) {
            num_s += w * (field[v] - us).norm_squared();
            num_ss += w * (field[v] - us * (force.norm() / sphere_force)).norm_squared();
            den_s += w * us.norm_squared();
        }
        num_i += w * (interpolated[v] - uf).norm_squared();
        num_f += w * (field[v] - uf).norm_squared();
        den += w * uf.norm_squared();
        if (x.coords - p).norm() < 0.015 {
            near_i += w * (interpolated[v] - uf).norm_squared();
            near_f += w * (field[v] - uf).norm_squared();
            near_d += w * uf.norm_squared();
        }
    }
    if std::env::var_os("FIELD_PROFILE").is_some() {
        // a meridian in the x-z plane on the loaded face: the FEM's sphere-contact field (scaled
        // to the tier's force), the FEM patch-load field and the tier's, per newton [um/N]
        let mut rows: Vec<(f64, usize)> = (0..vc)
            .filter(|&v| {
                let x = object.positions()[v];
                x.y.abs() < 0.004 && x.x >= 0.0 && object.normals()[v].dot(&n) > -0.2
            })
            .map(|v| ((object.positions()[v].coords - p).norm(), v))
            .collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let scale = 1e6 / force.norm();
        for (rho, v) in rows.iter().step_by(2) {
            let x = object.positions()[*v];
            let nv = object.normals()[*v].into_inner();
            let us = ssol
                .displacement_at([x.x, x.y, x.z])
                .map(Vec3::from)
                .unwrap_or_default()
                * (1e6 / sphere_force);
            let uf = fsol
                .displacement_at([x.x, x.y, x.z])
                .map(Vec3::from)
                .unwrap_or_default()
                * scale;
            let ut = field[*v] * scale;
            println!(
                "rho {:5.1} mm  n.u: sphere {:8.2} patch {:8.2} tier {:8.2}   |u_t|: sphere {:7.2} tier {:7.2}",
                rho * 1e3,
                us.dot(&nv),
                uf.dot(&nv),
                ut.dot(&nv),
                (us - nv * us.dot(&nv)).norm(),
                (ut - nv * ut.dot(&nv)).norm()
            );
        }
    }
    if std::env::var_os("FIELD_TUBE").is_some() {
        for z in [0.01, 0.025, 0.04, 0.05, 0.06, 0.075, 0.09, 0.1] {
            let mut line = format!("z {:.0} mm:", z * 1e3);
            for th in [0.0f64, 90.0, 180.0] {
                let t = th.to_radians();
                let x = [0.04 * t.cos(), 0.04 * t.sin(), z];
                let u = fsol.displacement_at(x).map(Vec3::from).unwrap_or_default() / force.norm();
                let radial = Vec3::new(t.cos(), t.sin(), 0.0);
                line += &format!(
                    "  th {th:.0}: ux {:.1} ur {:.1} uz {:.1} um/N",
                    u.x * 1e6,
                    u.dot(&radial) * 1e6,
                    u.z * 1e6
                );
            }
            println!("{line}");
        }
    }
    println!(
        "against the FEM sphere at the same depth ({sphere_force:.3} N): field rel L2 {:.3}, scaled to the tier's force {:.3}",
        (num_s / den_s).sqrt(),
        (num_ss / (den_s * (force.norm() / sphere_force).powi(2))).sqrt()
    );
    println!(
        "{}: {vc} vertices; |F| {:.3} N at {:.1} mm; surface rel L2: interpolated {:.3}, field {:.3}; within 15 mm of P: {:.3} / {:.3}; frame: interpolated {:.0} us, field {:.0} us",
        path.display(),
        force.norm(),
        depth * 1e3,
        (num_i / den).sqrt(),
        (num_f / den).sqrt(),
        (near_i / near_d).sqrt(),
        (near_f / near_d).sqrt(),
        interp_s * 1e6,
        field_s * 1e6
    );
}
