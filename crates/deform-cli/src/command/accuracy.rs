//! `deform accuracy`: what accuracy costs in time. Every model configuration against a
//! converged finite-element reference of the same object (crates/fem), felt force, global
//! deformation and cost per row (the computation: [`study`]; the report and plots: [`report`]).
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use deform_core::scene::Scene;

use super::InputError;
use crate::cli::AccuracyArgs;

pub mod report;
pub mod study;

/// The objects studied when no file is given: the four shipped objects and one no shipped
/// scene uses.
pub const DEFAULT_SCENES: [&str; 5] = [
    "scenes/ring.toml",
    "scenes/half-ellipse-shell.toml",
    "scenes/holed-cylinder-grasp.toml",
    "scenes/ellipsoid.toml",
    "scenes/study/thick-ring.toml",
];

/// Runs the study and prints (JSON or a table), writing the report files with `--out`.
pub fn run(args: &AccuracyArgs) -> Result<()> {
    if let Some(from) = &args.from {
        let text = std::fs::read_to_string(from)
            .map_err(|e| InputError(format!("{}: {e}", from.display())))?;
        let report: study::Report = serde_json::from_str(&text).map_err(|e| {
            InputError(format!(
                "{}: not a report of `deform accuracy --json`: {e}",
                from.display()
            ))
        })?;
        return output(args, &report);
    }
    let quick = args.quick;
    let levels = args.levels.unwrap_or(if quick { 2 } else { 4 });
    if levels == 0 || levels > 12 {
        return Err(InputError(format!("--levels = {levels}: must be in 1..=12")).into());
    }
    if args.first_level > 12 {
        return Err(InputError(format!(
            "--first-level = {}: must be in 0..=12",
            args.first_level
        ))
        .into());
    }
    let ticks = args.ticks.unwrap_or(if quick { 200 } else { 2000 });
    if ticks == 0 {
        return Err(InputError("--ticks = 0: must be at least 1".into()).into());
    }
    let surface_samples = args.surface_samples.unwrap_or(if quick { 60 } else { 400 });
    if surface_samples == 0 {
        return Err(InputError("--surface-samples = 0: must be at least 1".into()).into());
    }
    let opts = study::Options {
        levels,
        first_level: args.first_level,
        quick,
        ticks,
        surface_samples,
        builds: if quick { 5 } else { 50 },
        frames: if quick { 3 } else { 30 },
    };
    let files: Vec<PathBuf> = if args.files.is_empty() {
        DEFAULT_SCENES.iter().map(PathBuf::from).collect()
    } else {
        args.files.clone()
    };
    // Load every scene first: a bad file fails before any long work.
    let mut scenes = Vec::new();
    for f in &files {
        let scene = Scene::load(f).map_err(|e| InputError(e.to_string()))?;
        if matches!(scene.object, deform_core::scene::ObjectSpec::Mesh { .. }) {
            return Err(InputError(format!(
                "{}: object kind `mesh` has no exact geometry for the finite-element reference \
                 (use ring, half_ellipse_shell, holed_cylinder or ellipsoid)",
                f.display()
            ))
            .into());
        }
        scenes.push(scene);
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| InputError(format!("{}: {e}", dir.display())))?;
    }
    let started = std::time::Instant::now();
    let say = |s: &str| {
        eprintln!(
            "deform: accuracy [{:>6.1} s] {s}",
            started.elapsed().as_secs_f64()
        )
    };
    let mut report = study::Report {
        schema: "deform-accuracy/1".into(),
        quick,
        fem_levels: (args.first_level..args.first_level + levels).collect(),
        depths_m: study::DEPTHS.to_vec(),
        phantom_max_n: study::PHANTOM_MAX_N,
        oblique_deg: study::OBLIQUE_DEG,
        global_depth_m: study::GLOBAL_DEPTH,
        anchor_share: study::ANCHOR_SHARE,
        patch_radius_m: study::PATCH_RADIUS,
        precision: study::Precision {
            real: "f64".into(),
            f32_exposed: false,
            note:
                "deform_core::math::Real is f64 and not a build feature; f32 vs f64 is not measured"
                    .into(),
        },
        beam_check: study::beam_check()?,
        objects: Vec::new(),
        rows: Vec::new(),
    };
    let done = match (&args.out, args.resume) {
        (Some(dir), true) => resume_from(dir, &mut report, &files, &opts)?,
        _ => Vec::new(),
    };
    for name in &done {
        say(&format!("{name}: kept from the earlier run (--resume)"));
    }
    // An object that fails (other than by bad input) is reported and skipped; the others are
    // still studied, their files written, and the exit code is 1.
    let mut failed = Vec::new();
    for (f, scene) in files.iter().zip(&scenes) {
        if done.contains(&scene.name) {
            continue;
        }
        match study::study_object(f, scene, &opts, &say) {
            Ok((obj, rows)) => {
                say(&format!("{}: done ({} rows)", scene.name, rows.len()));
                report.objects.push(obj);
                report.rows.extend(rows);
                if let Some(dir) = &args.out {
                    // keep what is done so far
                    write_out(dir, &report)?;
                }
            }
            Err(e) if e.chain().any(|c| c.downcast_ref::<InputError>().is_some()) => {
                return Err(e);
            }
            Err(e) => {
                say(&format!("{}: failed: {e:#}", scene.name));
                failed.push(scene.name.clone());
            }
        }
    }
    output(args, &report)?;
    if failed.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "the study failed for {} (the other objects are reported)",
            failed.join(", ")
        ))
    }
}

/// `--resume`: moves the objects of `files` that `dir/accuracy.json` already holds, with their
/// rows, into `report` and returns their names. No file is no object; a report written with
/// other settings is an input error (it would mix two studies).
fn resume_from(
    dir: &Path,
    report: &mut study::Report,
    files: &[PathBuf],
    opts: &study::Options,
) -> Result<Vec<String>> {
    let path = dir.join("accuracy.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(InputError(format!("{}: {e}", path.display())).into()),
    };
    let earlier: study::Report = serde_json::from_str(&text).map_err(|e| {
        InputError(format!(
            "{}: not a report of `deform accuracy` ({e}); remove it or drop --resume",
            path.display()
        ))
    })?;
    if earlier.quick != opts.quick || earlier.fem_levels != report.fem_levels {
        return Err(InputError(format!(
            "{}: written with other settings (quick {}, FEM levels {:?}; now quick {}, levels \
             {:?}); remove it or drop --resume",
            path.display(),
            earlier.quick,
            earlier.fem_levels,
            opts.quick,
            report.fem_levels
        ))
        .into());
    }
    let wanted = |file: &str| files.iter().any(|f| Path::new(file) == f.as_path());
    let mut done = Vec::new();
    for object in earlier.objects {
        if wanted(&object.file) && !done.contains(&object.name) {
            done.push(object.name.clone());
            report.objects.push(object);
        }
    }
    report.rows.extend(
        earlier
            .rows
            .into_iter()
            .filter(|r| done.contains(&r.object)),
    );
    Ok(done)
}

fn output(args: &AccuracyArgs, report: &study::Report) -> Result<()> {
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| InputError(format!("{}: {e}", dir.display())))?;
        write_out(dir, report)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(report)?);
    } else {
        print!("{}", report::table(report));
    }
    Ok(())
}

fn write_out(dir: &Path, report: &study::Report) -> Result<()> {
    let json = dir.join("accuracy.json");
    std::fs::write(&json, serde_json::to_string(report)?)
        .with_context(|| format!("writing {}", json.display()))?;
    eprintln!("deform: wrote {}", json.display());
    for path in report::plots(dir, report)? {
        eprintln!("deform: wrote {}", path.display());
    }
    let md = dir.join("tables.md");
    let prefix = dir
        .file_name()
        .map_or_else(|| ".".to_string(), |s| s.to_string_lossy().into_owned());
    std::fs::write(&md, report::markdown(report, &prefix))
        .with_context(|| format!("writing {}", md.display()))?;
    eprintln!("deform: wrote {}", md.display());
    Ok(())
}
