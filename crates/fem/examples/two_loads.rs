//! The error of solving two simultaneous contacts region by region (the `skeleton` and
//! `precomputed` tiers: each region's depth against its own global compliance, the anchors
//! superposed) instead of together, measured with the finite-element model of the scene.
//!
//! With the FEM's global compliance matrix of the two contact points (unit patch loads, the
//! patch's own half-space part removed from the diagonal as in `fem::precompute`),
//! `C = [[c11, c12], [c21, c22]]`, the two contacts solve
//!
//! ```text
//! together:         delta_k = d_H(F_k) + sum_m c_km F_m      (2x2 nonlinear, Newton)
//! region by region: delta_k = d_H(F_k) + c_kk F_k            (what the tiers do)
//! ```
//!
//! and the example prints both forces, their ratio, and the tier's own forces for the same two
//! presses (`deform_core` through the scene).
//!
//! `cargo run --release -p fem --example two_loads -- [SCENE] [LEVEL] [DEPTH_MM]`
//! (default `scenes/ring-two-contacts.toml`, level 1, 2 mm: the top and the outer side)
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Vec3};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::Scene;
use fem::{Load, Model};

/// Hertz depth of a sphere of effective radius `r_e` at force `f` (E* = `e_star`).
fn hertz_depth(e_star: f64, r_e: f64, f: f64) -> f64 {
    (3.0 * f.max(0.0) / (4.0 * e_star * r_e.sqrt())).powf(2.0 / 3.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = std::path::PathBuf::from(
        args.first()
            .map_or("scenes/ring-two-contacts.toml", String::as_str),
    );
    let level: usize = args.get(1).map_or(1, |s| s.parse().expect("LEVEL"));
    let depth = args
        .get(2)
        .map_or(2.0, |s| s.parse::<f64>().expect("DEPTH_MM"))
        * 1e-3;
    let scene = Scene::load(&path).expect("scene");
    let (e, nu) = (scene.material.youngs_pa, scene.material.poisson);
    let e_star = e / (1.0 - nu * nu);
    // the two press points of ring-two-contacts: the top and the outer side at mid height
    let points = [[0.0, 0.0, 0.140], [0.070, 0.0, 0.070]];
    let model = Model::new(&scene, level).expect("FEM");
    let snaps: Vec<_> = points
        .iter()
        .map(|p| model.snap(*p).expect("on the surface"))
        .collect();
    let patch = 0.004;
    let local = 2.0 * (1.0 - nu * nu) / (std::f64::consts::PI * patch * e);
    let mut c = [[0.0; 2]; 2];
    for (m, sm) in snaps.iter().enumerate() {
        let n = Vec3::from(sm.normal);
        let sol = model
            .solve(&Load::Force {
                at: sm.x,
                force: [-n.x, -n.y, -n.z],
                patch_radius: patch,
            })
            .expect("solve");
        for (k, sk) in snaps.iter().enumerate() {
            let u = Vec3::from(sol.displacement_at(sk.x).expect("on the surface"));
            c[k][m] = -u.dot(&Vec3::from(sk.normal));
        }
    }
    c[0][0] -= local;
    c[1][1] -= local;
    println!(
        "FEM level {level} ({} dofs): global compliance [mm/N] c11 {:.4}, c22 {:.4}, c12 {:.4}, c21 {:.4} (reciprocity {:.1e})",
        model.stats().dofs,
        c[0][0] * 1e3,
        c[1][1] * 1e3,
        c[0][1] * 1e3,
        c[1][0] * 1e3,
        (c[0][1] - c[1][0]).abs() / c[0][1].abs().max(1e-30)
    );
    // Hertz radii: a 10 mm sphere on the torus (mean curvature about (1/r + 1/(R+-r))/2)
    let r_e = [1.0 / (100.0 + 57.1), 1.0 / (100.0 + 57.1)];
    let residual = |f: [f64; 2], cross: bool| {
        let mut g = [0.0; 2];
        for k in 0..2 {
            let other = if cross { c[k][1 - k] * f[1 - k] } else { 0.0 };
            g[k] = hertz_depth(e_star, r_e[k], f[k]) + c[k][k] * f[k] + other - depth;
        }
        g
    };
    let solve = |cross: bool| {
        let mut f = [depth / c[0][0], depth / c[1][1]];
        for _ in 0..100 {
            let g = residual(f, cross);
            // numerical Jacobian (2x2)
            let h = 1e-7;
            let mut j = [[0.0; 2]; 2];
            for m in 0..2 {
                let mut fp = f;
                fp[m] += h;
                let gp = residual(fp, cross);
                for k in 0..2 {
                    j[k][m] = (gp[k] - g[k]) / h;
                }
            }
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let df = [
                (j[1][1] * g[0] - j[0][1] * g[1]) / det,
                (j[0][0] * g[1] - j[1][0] * g[0]) / det,
            ];
            f = [(f[0] - df[0]).max(0.0), (f[1] - df[1]).max(0.0)];
            if df[0].abs() + df[1].abs() < 1e-12 {
                break;
            }
        }
        f
    };
    let (both, apart) = (solve(true), solve(false));
    println!(
        "both pressed {:.1} mm, FEM compliance: together {:.3} / {:.3} N, region by region {:.3} / {:.3} N (ratio {:.3} / {:.3})",
        depth * 1e3,
        both[0],
        both[1],
        apart[0],
        apart[1],
        apart[0] / both[0],
        apart[1] / both[1]
    );
    // the scene's tier for the same two presses
    let dir = path.parent().expect("folder");
    let object = scene.build_object(dir).expect("object");
    let mut tier = scene.build_model(object, None).expect("tier");
    let tools: Vec<ToolState> = snaps
        .iter()
        .map(|s| {
            let n = Vec3::from(s.normal);
            let centre = Vec3::from(s.x) + n * (0.010 - depth);
            ToolState {
                world_t_tool: Iso3::translation(centre.x, centre.y, centre.z),
                probe: Probe::Sphere { radius: 0.010 },
                velocity: Vec3::zeros(),
            }
        })
        .collect();
    let mut out = TickOutput::for_physics(&tier, tools.len());
    tier.step(&tools, &mut out);
    println!(
        "the scene's `{}` tier, both pressed: {:.3} / {:.3} N",
        tier.kind(),
        out.tool_forces[0].norm(),
        out.tool_forces[1].norm()
    );
}
