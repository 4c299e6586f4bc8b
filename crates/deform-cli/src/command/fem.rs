//! `deform fem`: the finite-element reference of a scene's object under one load, per level
//! and extrapolated (crates/fem).
use std::sync::Arc;

use anyhow::Result;
use deform_core::scene::{ObjectSpec, Scene};
use fem::{Convergence, FemError, Load, StudyOptions};

use super::InputError;
use crate::cli::FemArgs;

fn vec3(name: &str, v: &[f64]) -> Result<[f64; 3], InputError> {
    match v {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(InputError(format!(
            "--{name}: need three finite numbers X,Y,Z (got {v:?})"
        ))),
    }
}

fn parse_point(name: &str, s: &str) -> Result<[f64; 3], InputError> {
    let parts: Result<Vec<f64>, _> = s.split(',').map(|p| p.trim().parse::<f64>()).collect();
    match parts {
        Ok(v) => vec3(name, &v),
        Err(_) => Err(InputError(format!(
            "--{name} {s}: need three numbers X,Y,Z"
        ))),
    }
}

fn positive(name: &str, x: f64) -> Result<f64, InputError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(InputError(format!(
            "--{name} = {x}: must be a number > 0 [m]"
        )))
    }
}

/// The load the arguments describe.
fn load_of(args: &FemArgs) -> Result<Load, InputError> {
    let at = vec3("at", &args.at)?;
    let patch_radius = positive("patch-radius", args.patch_radius)?;
    match (&args.force, args.indent, args.sphere_radius, args.depth) {
        (Some(f), None, None, None) => Ok(Load::Force {
            at,
            force: vec3("force", f)?,
            patch_radius,
        }),
        (None, Some(d), None, None) => Ok(Load::Indent {
            at,
            depth: positive("indent", d)?,
            patch_radius,
        }),
        (None, None, Some(r), Some(d)) => {
            let radius = positive("sphere-radius", r)?;
            let depth = positive("depth", d)?;
            if depth >= radius {
                return Err(InputError(format!(
                    "--depth = {depth}: must be smaller than --sphere-radius = {radius}"
                )));
            }
            Ok(Load::Sphere { at, radius, depth })
        }
        _ => Err(InputError(
            "give exactly one load: --force FX,FY,FZ, --indent D, or --sphere-radius R --depth D"
                .into(),
        )),
    }
}

fn fem_error(e: FemError) -> anyhow::Error {
    match e {
        FemError::UnsupportedObject { .. }
        | FemError::InvalidGeometry { .. }
        | FemError::InvalidMaterial { .. }
        | FemError::InvalidLoad { .. }
        | FemError::NoSupport { .. }
        | FemError::InvalidOptions { .. } => InputError(e.to_string()).into(),
        other => anyhow::Error::new(other),
    }
}

/// Runs the study and prints it.
pub fn run(args: &FemArgs) -> Result<()> {
    let scene = Scene::load(&args.file).map_err(|e| InputError(e.to_string()))?;
    if let ObjectSpec::Mesh { path, .. } = &scene.object {
        return Err(InputError(format!(
            "{}: object kind = \"mesh\" ({path}): the finite-element reference meshes only the parametric objects (ring, half_ellipse_shell, holed_cylinder, ellipsoid)",
            args.file.display()
        ))
        .into());
    }
    let load = load_of(args)?;
    if args.levels == 0 || args.levels > 8 {
        return Err(InputError(format!("--levels = {}: must be in 1..=8", args.levels)).into());
    }
    if args.first_level > 8 {
        return Err(InputError(format!(
            "--first-level = {}: must be in 0..=8",
            args.first_level
        ))
        .into());
    }
    let queries = args
        .query
        .iter()
        .map(|q| parse_point("query", q))
        .collect::<Result<Vec<_>, _>>()?;
    let progress: Option<fem::ProgressFn> = super::progress_enabled().then(|| {
        let start = std::time::Instant::now();
        Arc::new(move |p: &fem::Progress| {
            let dofs = p.dofs.map_or(String::new(), |d| format!(", {d} dofs"));
            eprint!(
                "\rdeform fem: level {} ({}/{}) {}{dofs} [{:.1} s]   ",
                p.level,
                p.index + 1,
                p.of,
                p.stage,
                start.elapsed().as_secs_f64()
            );
            if p.stage == "done" && p.index + 1 == p.of {
                eprintln!();
            }
        }) as fem::ProgressFn
    });
    let opts = StudyOptions {
        levels: args.levels,
        first_level: args.first_level,
        queries,
        uniform: false,
        progress,
    };
    let c = fem::converge(&scene, &load, &opts).map_err(fem_error)?;
    if args.json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        print_table(&c);
    }
    Ok(())
}

fn print_table(c: &Convergence) {
    println!(
        "{:>5} {:>8} {:>8} {:>8} {:>9} {:>8} {:>9} {:>8}  {:>34}  {:>34}",
        "level",
        "dofs",
        "elements",
        "asm_s",
        "factor_s",
        "solve_s",
        "resolve_s",
        "mem_MB",
        "load_point_u [m]",
        "reaction_n [N]"
    );
    let v = |a: [f64; 3]| format!("{:+.4e} {:+.4e} {:+.4e}", a[0], a[1], a[2]);
    for l in &c.levels {
        println!(
            "{:>5} {:>8} {:>8} {:>8.3} {:>9.3} {:>8.3} {:>9.4} {:>8.0}  {:>34}  {:>34}",
            l.level,
            l.dofs,
            l.elements,
            l.assemble_s,
            l.factor_s,
            l.solve_s,
            l.resolve_s,
            l.peak_bytes as f64 / 1e6,
            v(l.load_point_u),
            v(l.reaction_n)
        );
        for q in &l.query {
            println!("      query {} -> u {}", v(q.x), v(q.u));
        }
    }
    let e = &c.estimate;
    println!(
        "estimate ({}{}): load_point_u {} m, reaction_n {} N, relative error {:.2e}",
        e.method,
        e.order.map_or(String::new(), |p| format!(", order {p:.2}")),
        v(e.load_point_u),
        v(e.reaction_n),
        e.rel_err
    );
    for q in &e.query {
        println!("      query {} -> u {}", v(q.x), v(q.u));
    }
}
