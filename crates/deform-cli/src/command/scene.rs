//! `deform scene check` and `deform scene run`.
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use deform_core::scene::{AnchorMotion, HeadlessRun, LoadPhase, Scene};

use super::InputError;
use crate::cli::SceneCommand;
use crate::render::{self, View};

/// Runs a `scene` subcommand.
pub fn run(cmd: &SceneCommand) -> Result<()> {
    match cmd {
        SceneCommand::Check { file, json } => check(file, *json),
        SceneCommand::Run {
            file,
            seconds,
            rows_per_s,
        } => play(file, *seconds, *rows_per_s),
        SceneCommand::Figures {
            file,
            out_dir,
            times,
            magnify,
            azimuth_deg,
            elevation_deg,
            forces_seconds,
            tier,
            travel_m,
        } => figures(
            file,
            out_dir,
            times,
            *magnify,
            View {
                azimuth_deg: *azimuth_deg,
                elevation_deg: *elevation_deg,
            },
            *forces_seconds,
            Overrides {
                tier: tier.as_deref(),
                travel_m: *travel_m,
            },
        ),
    }
}

/// What `deform scene figures` may change in a scene before it runs.
#[derive(Debug, Clone, Copy, Default)]
struct Overrides<'a> {
    tier: Option<&'a str>,
    travel_m: Option<f64>,
}

impl Overrides<'_> {
    fn apply(&self, scene: &mut Scene) {
        use deform_core::scene::{ModelKind, MotionSpec};
        match self.tier {
            Some("paper") => scene.model.kind = ModelKind::Paper,
            Some("skeleton") => scene.model.kind = ModelKind::Skeleton,
            Some("precomputed") => scene.model.kind = ModelKind::Precomputed,
            _ => {}
        }
        let Some(t) = self.travel_m else { return };
        let motions = std::iter::once(scene.device.motion.as_mut())
            .chain(scene.tools.iter_mut().map(|tool| tool.motion.as_mut()));
        for motion in motions {
            if let Some(MotionSpec::PressHoldRelease { travel_m, .. }) = motion {
                *travel_m = t;
            }
        }
    }
}

fn load(file: &Path) -> Result<(Scene, HeadlessRun)> {
    load_with(file, Overrides::default())
}

fn load_with(file: &Path, overrides: Overrides<'_>) -> Result<(Scene, HeadlessRun)> {
    load_timed(file, overrides).map(|(scene, run, _)| (scene, run))
}

/// How long each phase of a scene's load took \[s\] (object, model, interpolation weights).
#[derive(Debug, Clone, Copy, Default)]
struct LoadTimes {
    object_s: f64,
    model_s: f64,
    interpolation_s: f64,
}

impl LoadTimes {
    fn total_s(&self) -> f64 {
        self.object_s + self.model_s + self.interpolation_s
    }
}

/// [`load_with`], timing each phase; on a terminal, a progress line on stderr names the phase
/// under way and the time so far, and is cleared at the end.
fn load_timed(file: &Path, overrides: Overrides<'_>) -> Result<(Scene, HeadlessRun, LoadTimes)> {
    let mut scene = Scene::load(file).map_err(|e| InputError(e.to_string()))?;
    overrides.apply(&mut scene);
    let dir = file.parent().unwrap_or(Path::new("."));
    // The precomputed tier's tables: from the cache, or computed once (progress on stderr).
    let tables = fem::precompute::scene_tables(
        &scene,
        dir,
        &fem::precompute::default_cache_dir(),
        &mut |done, total| {
            if super::progress_enabled() && (done == total || done % 10 == 0) {
                eprint!("\rprecomputing the response tables: {done}/{total} solves");
                if done == total {
                    eprintln!();
                }
            }
        },
    )
    .map_err(|e| InputError(format!("{}: {e}", file.display())))?;
    use std::time::Instant;
    let tty = super::progress_enabled();
    let started = Instant::now();
    let mut last = (Instant::now(), LoadPhase::Object);
    let mut times = LoadTimes::default();
    let mut shown = false;
    let mut progress = |phase: LoadPhase| {
        let took = last.0.elapsed().as_secs_f64();
        match last.1 {
            LoadPhase::Object => times.object_s = took,
            LoadPhase::Model => times.model_s = took,
            LoadPhase::Interpolation => times.interpolation_s = took,
            LoadPhase::Done => {}
        }
        last = (Instant::now(), phase);
        if tty && phase == LoadPhase::Done {
            if shown {
                eprint!("\r\x1b[K");
            }
        } else if tty {
            shown = true;
            eprint!(
                "\r\x1b[Kloading {}: {} ({:.1} s)",
                file.display(),
                phase.name(),
                started.elapsed().as_secs_f64()
            );
        }
    };
    let run = HeadlessRun::with_progress(&scene, dir, tables.map(|(t, _)| t), &mut progress)
        .map_err(|e| InputError(format!("{}: {e}", file.display())))?;
    Ok((scene, run, times))
}

fn check(file: &Path, json: bool) -> Result<()> {
    let (scene, run, times) = load_timed(file, Overrides::default())?;
    let model = run.model();
    let object = model.object();
    let (v, t) = (
        object.mesh().positions().len(),
        object.mesh().triangles().len(),
    );
    let anchors = model.anchors();
    let max_contacts = deform_core::physics::Physics::max_regions(model);
    let interp = scene.interp_parameters();
    let k = interp.anchors_per_vertex.min(anchors.len());
    let fx = &scene.effects;
    let mut servo = vec![
        "read device".to_string(),
        format!(
            "contact detection ({} tool{}, up to {} region{})",
            scene.tools.len(),
            if scene.tools.len() == 1 { "" } else { "s" },
            max_contacts,
            if max_contacts == 1 { "" } else { "s" }
        ),
        format!("model tier: {}", model.kind()),
    ];
    if model.skeleton_model().is_some() {
        servo.extend([
            format!(
                "contact force ({:?} law, Hertz-calibrated)",
                fx.contact_force
            )
            .to_lowercase(),
            format!(
                "skeleton per region: {}{}",
                match (fx.straight_beams, fx.circular_beams) {
                    (true, true) => "straight + circular beams",
                    (true, false) => "straight beams only",
                    (false, true) =>
                        "circular beams only (anchors whose chord lies inside get no beam)",
                    (false, false) => "none",
                },
                if fx.tangential_load {
                    ", radial + tangential load"
                } else {
                    ", radial load only"
                }
            ),
            format!(
                "anchor motion: {}",
                match scene.model.anchor_motion {
                    AnchorMotion::ReleasedEnd => "released end (elastic)",
                    AnchorMotion::DepthShare => "depth share",
                }
            ),
        ]);
    } else if let deform_core::tiers::SceneModel::Skeleton(m) = model {
        let p = m.parameters();
        servo.extend([
            format!(
                "contact force: Hertz in series with the global compliance of the {} load paths to the support (calibration factor {:.2})",
                p.structure.name(),
                p.calibration.of(&p.structure)
            ),
            format!(
                "anchor motion: the {} load paths' displacement field, rebuilt per region",
                p.structure.name()
            ),
        ]);
    } else {
        servo.extend([
            "contact force: Hertz in series with the precomputed global compliance".to_string(),
            "anchor motion: precomputed linear elastic response".to_string(),
        ]);
    }
    servo.extend(
        run.pipeline()
            .stage_names()
            .into_iter()
            .skip(1)
            .map(str::to_string),
    );
    servo.extend([
        "force limiter".to_string(),
        "write device".into(),
        "publish".into(),
    ]);
    let surface = match run.model().physical_parameters() {
        Some(p) => format!(
            "the {} load paths' displacement at each of {v} vertices, plus the Hertz dent",
            p.structure.name()
        ),
        None => format!(
            "interpolate {v} vertices x {k} anchors, {} falloff near contacts",
            if fx.log_falloff {
                "logarithmic"
            } else {
                "linear"
            }
        ),
    };
    let worker = vec![
        surface,
        "support fixed".to_string(),
        "publish mesh".to_string(),
    ];
    // Memory [bytes]: what the process sizes at load (f64 = 8 B, u32 = 4 B).
    let mesh_b = v * (3 * 8) + t * (3 * 4);
    let object_b = v * (3 * 8 + 8 + 8 + 2) + 2 * 3 * t * 4;
    let interp_b = v * k * (4 + 8) + v * 8 * 3;
    let model_b = max_contacts * anchors.len() * (2 * 3 * 8 + 9 * 8) + anchors.len() * 3 * 8 * 3;
    // the contact tracker's hierarchy: about 2 nodes per triangle of 9 f64 + 2 u32, and the
    // triangle order
    let contact_b = 2 * t * (9 * 8 + 2 * 4) + t * 4;
    let total = mesh_b + object_b + interp_b + model_b + contact_b;
    let per_vertex = total as f64 / v.max(1) as f64;
    let resident = peak_resident_bytes();
    if json {
        let out = serde_json::json!({
            "name": scene.name,
            "object": { "kind": scene.object.kind(), "vertices": v, "triangles": t,
                        "has_hole": scene.object.has_hole(),
                        "min_wall_thickness_m": object.min_wall_thickness() },
            "anchors": { "outer": anchors.outer_count(), "total": anchors.len() },
            "effects": fx.enabled(),
            "servo_stages": servo,
            "worker_stages": worker,
            "capacities": { "tools": scene.tools.len(), "contacts": max_contacts,
                            "anchors": anchors.len(), "anchors_per_vertex": k },
            "rates_hz": { "servo": scene.rates.servo_hz, "graphics": scene.rates.graphics_hz },
            "memory_bytes": { "mesh": mesh_b, "object": object_b, "interpolation": interp_b,
                              "model": model_b, "contact": contact_b, "total": total,
                              "per_vertex": per_vertex,
                              "peak_resident": resident,
                              "peak_resident_per_vertex": resident.map(|r| r as f64 / v.max(1) as f64) },
            "load_s": { "object": times.object_s, "model": times.model_s,
                        "interpolation": times.interpolation_s, "total": times.total_s() },
        });
        println!("{out}");
        return Ok(());
    }
    println!("{}: ok - {}", file.display(), scene.description);
    println!(
        "object      {} ({v} vertices, {t} triangles{}, min wall {:.1} mm)",
        scene.object.kind(),
        if scene.object.has_hole() {
            ", with a hole"
        } else {
            ""
        },
        object.min_wall_thickness() * 1e3
    );
    println!(
        "material    E = {} Pa, Poisson {}",
        scene.material.youngs_pa, scene.material.poisson
    );
    println!(
        "anchors     {} ({} outer, {} inner)",
        anchors.len(),
        anchors.outer_count(),
        anchors.len() - anchors.outer_count()
    );
    println!("effects     {}", fx.enabled().join(", "));
    println!(
        "servo tick  at {} Hz:\n              {}",
        scene.rates.servo_hz,
        servo.join("\n              ")
    );
    println!(
        "worker      at {} Hz:\n              {}",
        scene.rates.graphics_hz,
        worker.join("\n              ")
    );
    println!(
        "capacities  tools {}, contact regions {}, anchors {}, anchors per vertex {k}",
        scene.tools.len(),
        max_contacts,
        anchors.len()
    );
    println!(
        "memory      {:.1} KiB (mesh {:.1}, object {:.1}, interpolation {:.1}, model {:.1}, contact hierarchy {:.1}): {per_vertex:.0} B per vertex",
        total as f64 / 1024.0,
        mesh_b as f64 / 1024.0,
        object_b as f64 / 1024.0,
        interp_b as f64 / 1024.0,
        model_b as f64 / 1024.0,
        contact_b as f64 / 1024.0
    );
    if let Some(r) = resident {
        println!(
            "resident    {:.1} MiB at its peak for this check ({:.0} B per vertex)",
            r as f64 / (1024.0 * 1024.0),
            r as f64 / v.max(1) as f64
        );
    }
    println!(
        "load        {:.2} s (object {:.2}, anchors and contact hierarchy {:.2}, interpolation weights {:.2})",
        times.total_s(),
        times.object_s,
        times.model_s,
        times.interpolation_s
    );
    Ok(())
}

/// The process's peak resident memory \[bytes\] (`VmHWM` of /proc/self/status; `None` where
/// there is no such file).
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn play(file: &Path, seconds: f64, rows_per_s: f64) -> Result<()> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(InputError(format!("--duration-s = {seconds}: must be a number > 0")).into());
    }
    if !(rows_per_s.is_finite() && rows_per_s > 0.0) {
        return Err(
            InputError(format!("--rows-per-s = {rows_per_s}: must be a number > 0")).into(),
        );
    }
    let (scene, mut run) = load(file)?;
    let dt = 1.0 / scene.rates.servo_hz;
    let steps = (seconds / dt).round() as usize;
    let every = ((1.0 / rows_per_s) / dt).round().max(1.0) as usize;
    let n_anchors = run.model().anchors().len();
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    let mut header = vec!["time_s".to_string()];
    for tool in &scene.tools {
        header.push(format!("{}_force_n", tool.name));
    }
    // the paper tier's beams carry a force to each anchor; the other tiers' load paths end at
    // the support, so their columns are each anchor's displacement
    let forces = run.model().skeleton_model().is_some();
    header.extend((0..n_anchors).map(|j| {
        if forces {
            format!("anchor{j}_n")
        } else {
            format!("anchor{j}_mm")
        }
    }));
    writeln!(w, "{}", header.join(","))?;
    let started = std::time::Instant::now();
    let mut said = false;
    for i in 1..=steps {
        run.step_to(i as f64 * dt);
        if i % every == 0 {
            let out = run.output();
            let mut row = vec![format!("{:.6}", run.time())];
            row.extend(out.tool_forces.iter().map(|f| format!("{:.6e}", f.norm())));
            if forces {
                row.extend(
                    out.anchor_forces
                        .iter()
                        .map(|f| format!("{:.6e}", f.norm())),
                );
            } else {
                row.extend(
                    out.anchor_displacements
                        .iter()
                        .map(|u| format!("{:.6e}", u.norm() * 1e3)),
                );
            }
            writeln!(w, "{}", row.join(","))?;
        }
        if !said && started.elapsed().as_secs_f64() > 1.0 {
            eprintln!("deform: playing {} s of scene time ...", seconds);
            said = true;
        }
    }
    w.flush()?;
    Ok(())
}

fn figures(
    file: &Path,
    out_dir: &Path,
    times: &[f64],
    magnify: f64,
    view: View,
    forces_seconds: f64,
    overrides: Overrides<'_>,
) -> Result<()> {
    if times.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
        return Err(InputError("--times: every moment must be a number >= 0 s".into()).into());
    }
    if !(magnify.is_finite() && magnify > 0.0) {
        return Err(InputError(format!("--magnify = {magnify}: must be a number > 0")).into());
    }
    if !(forces_seconds.is_finite() && forces_seconds > 0.0) {
        return Err(InputError(format!(
            "--forces-duration-s = {forces_seconds}: must be a number > 0"
        ))
        .into());
    }
    std::fs::create_dir_all(out_dir)
        .map_err(|e| InputError(format!("{}: {e}", out_dir.display())))?;
    let (scene, mut run) = load_with(file, overrides)?;
    let name = match overrides.tier {
        Some(tier) => format!("{}-{tier}", scene.name),
        None => scene.name.clone(),
    };
    let dt = 1.0 / scene.rates.servo_hz;
    let rest: Vec<deform_core::math::Point3> = run.model().object().mesh().positions().to_vec();
    let triangles = run.model().object().mesh().triangles().to_vec();
    let mut sorted: Vec<f64> = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    // Colour scale: the largest displacement over all pictured moments (a first pass).
    let mut frames = Vec::new();
    let mut step = 0usize;
    for &t in &sorted {
        while (step as f64) * dt < t {
            step += 1;
            run.step_to(step as f64 * dt);
        }
        let d = run.interpolate().to_vec();
        let force = run
            .output()
            .tool_forces
            .iter()
            .map(|f| f.norm())
            .sum::<f64>();
        frames.push((t, d, force));
    }
    let vmax = frames
        .iter()
        .flat_map(|(_, d, _)| d.iter().map(|v| v.norm()))
        .fold(0.0, f64::max);
    for (t, d, force) in &frames {
        let deformed: Vec<_> = rest.iter().zip(d).map(|(p, u)| p + magnify * u).collect();
        let values: Vec<f64> = d.iter().map(|u| u.norm()).collect();
        let path = out_dir.join(format!("{name}-t{t:.2}s.png"));
        render::mesh_png(
            &path,
            &deformed,
            &triangles,
            &values,
            vmax,
            &format!(
                "{name} at t = {t:.2} s: |F| = {force:.2} N, max |u| = {:.3} mm (shape x{magnify})",
                values.iter().fold(0.0f64, |a, b| a.max(*b)) * 1e3
            ),
            view,
        )?;
        eprintln!("deform: wrote {}", path.display());
    }
    // Per-anchor force (paper tier) or displacement (the others) against time, from the start.
    let (_, mut run) = load_with(file, overrides)?;
    let forces = run.model().skeleton_model().is_some();
    let anchors = run.model().anchors().as_slice().to_vec();
    let steps = (forces_seconds / dt).round() as usize;
    let every = ((0.01 / dt).round() as usize).max(1);
    let mut time = Vec::new();
    let mut tool = vec![Vec::new(); scene.tools.len()];
    let mut per_anchor = vec![Vec::new(); anchors.len()];
    for i in 1..=steps {
        run.step_to(i as f64 * dt);
        if i % every == 0 {
            time.push(run.time());
            let out = run.output();
            for (k, f) in out.tool_forces.iter().enumerate() {
                tool[k].push(f.norm());
            }
            if forces {
                for (j, f) in out.anchor_forces.iter().enumerate() {
                    per_anchor[j].push(f.norm());
                }
            } else {
                for (j, u) in out.anchor_displacements.iter().enumerate() {
                    per_anchor[j].push(u.norm() * 1e3);
                }
            }
        }
    }
    let label = |j: usize| {
        let a = &anchors[j];
        format!(
            "{} anchor {j} ({:.0}, {:.0}, {:.0}) mm",
            match a.kind {
                deform_core::anchors::AnchorKind::Outer => "outer",
                deform_core::anchors::AnchorKind::Inner => "inner",
            },
            a.position.x * 1e3,
            a.position.y * 1e3,
            a.position.z * 1e3
        )
    };
    let mut series: Vec<(String, Vec<f64>)> = scene
        .tools
        .iter()
        .zip(tool)
        .map(|(t, v)| (format!("{} (contact force)", t.name), v))
        .collect();
    series.extend(
        per_anchor
            .iter()
            .enumerate()
            .map(|(j, v)| (label(j), v.clone())),
    );
    let (file_part, title, unit) = if forces {
        (
            "anchor-forces",
            format!("{name}: force at each anchor |F_j| and contact force"),
            "force [N]",
        )
    } else {
        (
            "anchor-motion",
            format!("{name}: displacement of each anchor |U_j| [mm] and contact force [N]"),
            "contact force [N], anchor displacement [mm]",
        )
    };
    let path = out_dir.join(format!("{name}-{file_part}.png"));
    render::lines_png(&path, &title, unit, &time, &series)?;
    eprintln!("deform: wrote {}", path.display());
    let csv = out_dir.join(format!("{name}-{file_part}.csv"));
    let mut text = String::from("time_s");
    for (name, _) in &series {
        text.push(',');
        text.push_str(&name.replace(',', ""));
    }
    text.push('\n');
    for (i, t) in time.iter().enumerate() {
        text.push_str(&format!("{t:.4}"));
        for (_, v) in &series {
            text.push_str(&format!(",{:.6e}", v[i]));
        }
        text.push('\n');
    }
    std::fs::write(&csv, text).with_context(|| format!("writing {}", csv.display()))?;
    eprintln!("deform: wrote {}", csv.display());
    Ok(())
}
