//! The readable forms of the study: the terminal table, the markdown tables of docs/accuracy.md
//! and the log-log plots of error against time per update (plotters).
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use plotters::prelude::*;

use super::study::{FemLevel, ObjectReport, Report, Row};

fn us(s: f64) -> String {
    if !s.is_finite() {
        "-".into()
    } else if s < 1e-3 {
        format!("{:.1} us", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

fn g(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else if x.abs() >= 10.0 {
        format!("{x:.1}")
    } else if x.abs() >= 0.01 || x == 0.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.1e}")
    }
}

fn opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map_or_else(|| "-".into(), f)
}

/// The felt-force error of a row at the global depth: |model/FEM - 1|.
pub fn felt_error(r: &Row) -> f64 {
    r.felt
        .iter()
        .find(|p| (p.depth_m - 1.0e-3).abs() < 1e-12)
        .map_or(f64::NAN, |p| (p.ratio - 1.0).abs())
}

fn rows_of<'a>(report: &'a Report, object: &str, case: &str) -> Vec<&'a Row> {
    report
        .rows
        .iter()
        .filter(|r| r.object == object && r.case == case)
        .collect()
}

fn level_line(l: &FemLevel) -> String {
    let sphere_1mm = l
        .cases
        .first()
        .and_then(|c| c.sphere.get(2))
        .map_or(f64::NAN, |s| s.solve_s);
    let resolve = l.cases.first().map_or(f64::NAN, |c| c.force_resolve_s);
    format!(
        "level {}: {} dofs, {} elements, mesh {}, assemble {}, factorise {}, sphere solve {}, re-solve {}, {:.0} MB",
        l.level,
        l.dofs,
        l.elements,
        us(l.mesh_s),
        us(l.assemble_s),
        us(l.factor_s),
        us(sphere_1mm),
        us(resolve),
        l.peak_bytes as f64 / 1e6
    )
}

/// The terminal table.
pub fn table(report: &Report) -> String {
    let mut s = String::new();
    for o in &report.objects {
        let _ = writeln!(
            s,
            "{} ({}, {} triangles, probe r = {} mm) pressed at ({:.1}, {:.1}, {:.1}) mm",
            o.name,
            o.kind,
            o.triangles,
            o.probe_radius_m * 1e3,
            o.press_point[0] * 1e3,
            o.press_point[1] * 1e3,
            o.press_point[2] * 1e3
        );
        for l in &o.fem.levels {
            let _ = writeln!(s, "  FEM {}", level_line(l));
        }
        for e in &o.fem.estimate {
            let _ = writeln!(
                s,
                "  FEM estimate ({}): sphere force {} N at {} mm (error bars {}), unit-load error bars {}",
                e.case,
                e.sphere
                    .iter()
                    .map(|x| g(x.magnitude_n))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.sphere
                    .iter()
                    .map(|x| format!("{:.2}", x.depth_m * 1e3))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.sphere
                    .iter()
                    .map(|x| g(x.rel_err))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.unit_rel_err.map(g).join(", ")
            );
        }
        for case in ["normal", "oblique"] {
            let rows = rows_of(report, &o.name, case);
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(
                s,
                "  {case}: {:<24} {:>30} {:>8} {:>7} {:>18} {:>12} {:>6} {:>6} {:>10} {:>10} {:>10}",
                "configuration",
                "F/F_fem at 0.2, 0.5, 1, 2 mm",
                "d@8.5N",
                "anchors",
                "|U|/|U_fem| med",
                "cos min/mean",
                "L2",
                "max",
                "tick",
                "build",
                "frame"
            );
            for r in rows {
                let _ = writeln!(
                    s,
                    "  {:<8}{:<24} {:>30} {:>8} {:>7} {:>18} {:>12} {:>6} {:>6} {:>10} {:>10} {:>10}",
                    "",
                    r.config,
                    r.felt
                        .iter()
                        .map(|p| g(p.ratio))
                        .collect::<Vec<_>>()
                        .join(", "),
                    opt(r.max_force.model_depth_m, |d| format!("{:.2}mm", d * 1e3)),
                    format!("{}/{}", r.global.compared, r.knobs.anchors),
                    g(r.global.ratio_median),
                    format!("{}/{}", g(r.global.cos_min), g(r.global.cos_mean)),
                    g(r.global.surface_rel_l2),
                    g(r.global.surface_max_rel),
                    us(r.time.tick_median_s),
                    us(r.time.build_median_s),
                    us(r.time.frame_median_s)
                );
            }
        }
        s.push('\n');
    }
    s
}

fn object_summary(report: &Report, o: &ObjectReport) -> Option<String> {
    let base = report
        .rows
        .iter()
        .find(|r| r.object == o.name && r.case == "normal" && r.config == "baseline")?;
    let f1 = base
        .felt
        .iter()
        .find(|p| (p.depth_m - 1e-3).abs() < 1e-12)?;
    let fit = 45.0 / 77.0 * (o.depth_range_m / 1e-3).sqrt();
    let compared: Vec<_> = base.global.anchors.iter().filter(|a| a.compared).collect();
    let still = compared
        .iter()
        .filter(|a| a.model_u_per_n.iter().all(|x| *x == 0.0))
        .count();
    let still = if still > 0 {
        format!(
            " {still} of the {} compared anchors lie within the skeleton's exclusion radius of P \
             (docs/model.md §3.4 item 7), get no beam and do not move at all in the model, while \
             the solid moves them most.",
            compared.len()
        )
    } else {
        String::new()
    };
    Some(format!(
        "- **{}**: at 1 mm the model's felt force is {} N, the elastic solid's {} N: **{}x {}** \
         (of which the Hertz fit's own overshoot at d = 1 mm, with its working range D = {:.1} mm, \
         is about (45/77) sqrt(D/d) = {}x). Per newton its compared anchors move {}x the solid's \
         (median; cosines {} to {}), and the surface field is off by {} (relative L2).{}",
        o.name,
        g(f1.model_n),
        g(f1.fem_n),
        g(if f1.ratio >= 1.0 {
            f1.ratio
        } else {
            1.0 / f1.ratio
        }),
        if f1.ratio >= 1.0 {
            "too stiff"
        } else {
            "too soft"
        },
        o.depth_range_m * 1e3,
        g(fit),
        g(base.global.ratio_median),
        g(base.global.cos_min),
        g(base.global.cos_max),
        g(base.global.surface_rel_l2),
        still
    ))
}

/// The goals of one tier (docs/tiers.md): felt force within `force` at 0.2-2 mm, compared
/// anchors with cosine >= `cos` and magnitude within `magnitude`, surface relative L2 <= `l2`.
struct Goal {
    force: f64,
    cos: f64,
    magnitude: f64,
    l2: f64,
}

fn goal(tier: &str) -> Option<Goal> {
    match tier {
        "skeleton" => Some(Goal {
            force: 0.20,
            cos: 0.95,
            magnitude: 0.25,
            l2: 0.30,
        }),
        "precomputed" => Some(Goal {
            force: 0.05,
            cos: 0.99,
            magnitude: 0.05,
            l2: 0.05,
        }),
        _ => None,
    }
}

/// The tiers against their goals: one row per object, load case and tier (the paper tier's
/// baseline for comparison), with what is met and by how much what is not.
fn tier_table(report: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## The tiers against their goals
"
    );
    let _ = writeln!(
        s,
        "`[model] kind` of docs/tiers.md, each with the scene's own parameters (the paper tier is the baseline row). Goals: `skeleton` felt force within 20 % at 0.2-2 mm, compared anchors with cosine >= 0.95 and magnitude within 25 %, surface L2 <= 0.30, tick <= 1.2x the paper tier's; `precomputed` within 5 %, cosine >= 0.99, magnitude within 5 %, L2 <= 0.05, tick <= 5 us, precompute <= 60 s. The surface field is what the worker draws: the `skeleton` tier's own field, the anchors' interpolation with the dent in the other tiers. Two surface errors: against the FEM under a patch load of the model's force (per newton: the field's shape), and against the FEM's surface under the same sphere at the same depth (what the eye sees: the probe's imprint and the FEM's own force); the goal is judged on the second where the report has it.\n"
    );
    let _ = writeln!(
        s,
        "| object | load | tier | worst force error | anchors compared | magnitude min-max | cos min | surface L2 per newton | surface L2 same depth | tick | precompute | goals missed |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for o in &report.objects {
        for case in ["normal", "oblique"] {
            let rows: Vec<_> = report
                .rows
                .iter()
                .filter(|r| {
                    r.object == o.name
                        && r.case == case
                        && (r.config == "baseline" || r.sweep == "tier")
                })
                .collect();
            let paper_tick = rows
                .iter()
                .find(|r| r.config == "baseline")
                .map(|r| r.time.tick_median_s);
            for r in rows {
                let tier = if r.config == "baseline" {
                    "paper"
                } else {
                    r.knobs.tier.as_ref()
                };
                let force = r
                    .felt
                    .iter()
                    .map(|p| (p.ratio - 1.0).abs())
                    .fold(0.0, f64::max);
                let gl = &r.global;
                let mut missed = Vec::new();
                // NaN never meets a goal
                let within = |x: f64, limit: f64| x <= limit;
                if let Some(goal) = goal(tier) {
                    if !within(force, goal.force) {
                        missed.push(format!("force {}", g(force)));
                    }
                    if gl.compared > 0 && !within(-gl.cos_min, -goal.cos) {
                        missed.push(format!("cos {}", g(gl.cos_min)));
                    }
                    let mag = (gl.ratio_min - 1.0).abs().max((gl.ratio_max - 1.0).abs());
                    if gl.compared > 0 && !within(mag, goal.magnitude) {
                        missed.push(format!("magnitude {}", g(mag)));
                    }
                    let surface = if gl.surface_same_depth_rel_l2.is_finite() {
                        gl.surface_same_depth_rel_l2
                    } else {
                        gl.surface_rel_l2
                    };
                    if !within(surface, goal.l2) {
                        missed.push(format!("L2 {}", g(surface)));
                    }
                    match (tier, paper_tick) {
                        ("skeleton", Some(p)) if r.time.tick_median_s > 1.2 * p => {
                            missed.push(format!("tick {}x", g(r.time.tick_median_s / p)));
                        }
                        ("precomputed", _) if r.time.tick_median_s > 5e-6 => {
                            missed.push("tick".into());
                        }
                        ("precomputed", _) if r.time.precompute_s > 60.0 => {
                            missed.push("precompute".into());
                        }
                        _ => {}
                    }
                }
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} - {} | {} | {} | {} | {} | {} | {} |",
                    o.name,
                    case,
                    tier,
                    g(force),
                    gl.compared,
                    g(gl.ratio_min),
                    g(gl.ratio_max),
                    g(gl.cos_min),
                    g(gl.surface_rel_l2),
                    g(gl.surface_same_depth_rel_l2),
                    us(r.time.tick_median_s),
                    if r.time.precompute_s > 0.5 {
                        format!("{:.1} s", r.time.precompute_s)
                    } else {
                        us(r.time.precompute_s)
                    },
                    if goal(tier).is_none() {
                        "(baseline)".to_string()
                    } else if missed.is_empty() {
                        "none".to_string()
                    } else {
                        missed.join(", ")
                    }
                );
            }
        }
    }
    s.push('\n');
    s
}

/// The markdown body of docs/accuracy.md (tables, plots, where the model is wrong). Plot links
/// are `prefix/NAME.png`.
pub fn markdown(report: &Report, prefix: &str) -> String {
    let mut s = String::new();
    s.push_str(&tier_table(report));
    let _ = writeln!(
        s,
        "## Where the paper tier is wrong, by what factor, and why\n"
    );
    for o in &report.objects {
        if let Some(line) = object_summary(report, o) {
            let _ = writeln!(s, "{line}");
        }
    }
    let _ = writeln!(
        s,
        "\nWhy. The felt force comes from a purely local contact law (a Duffing cubic calibrated \
         to Hertz for a sphere on a half-space, docs/model.md §3.3). A real ring, shell or tube \
         is resisted by the object as a whole: its global bending compliance acts in series with \
         the local indentation (docs/model.md §8), and for the objects with a hole it dominates, \
         so a law that ignores it is as stiff as a solid block of the same rubber - a ring by \
         an order of magnitude and more. A solid ellipsoid is closest: there the local part \
         dominates, and what is left is the cubic's overshoot of Hertz at small depths and the \
         finite size of the object. The anchor motion is bounded by the local depth (rule A, \
         |dU_j| <= d, docs/model.md §3.7): the skeleton shares out the probe's depth by load \
         instead of solving for the object's compliance, so the anchors of a compliant object \
         move far too little per newton and, because the beam forces point along the load, in \
         directions the solid does not take (the ring's sides bulge outward in the solid, the \
         anchors move inward in the model). The released-end rule (C) is dimensioned but scales \
         with 1/(EI) of a beam section that is a modelling knob, so its magnitude is arbitrary.\n"
    );
    let _ = writeln!(
        s,
        "Precision: `deform_core::math::Real` is f64 and not a build feature, so f32 against \
         f64 is not measured (the one knob of issue 10's list not swept).\n"
    );
    let _ = writeln!(s, "## The thin curved beam against the exact one\n");
    let _ = writeln!(
        s,
        "Quarter circle, radial tip load (docs/model.md §4.3): the kernel promises exact/thin - 1 = (3/20)(h/R)^2 + O(h^4).\n"
    );
    let _ = writeln!(s, "| h/R | exact/thin - 1 | (3/20)(h/R)^2 |\n|---|---|---|");
    for b in &report.beam_check {
        let _ = writeln!(
            s,
            "| {} | {:.3e} | {:.3e} |",
            b.h_over_r, b.exact_over_thin_minus_1, b.promised
        );
    }
    s.push('\n');
    for o in &report.objects {
        let _ = writeln!(s, "## {}\n", o.name);
        let _ = writeln!(
            s,
            "`{}`: {} ({} vertices, {} triangles{}), probe {}; pressed at ({:.1}, {:.1}, {:.1}) mm, \
             outward normal ({:.2}, {:.2}, {:.2}).\n",
            o.file,
            o.kind,
            o.vertices,
            o.triangles,
            if o.has_hole { ", with a hole" } else { "" },
            o.probe_note,
            o.press_point[0] * 1e3,
            o.press_point[1] * 1e3,
            o.press_point[2] * 1e3,
            o.normal[0],
            o.normal[1],
            o.normal[2]
        );
        let _ = writeln!(
            s,
            "![error against time per update]({prefix}/{}.png)\n",
            o.name
        );
        let _ = writeln!(
            s,
            "FEM levels (quadratic tetrahedra graded towards the press point; times on this machine):\n"
        );
        let _ = writeln!(
            s,
            "| level | dofs | elements | mesh | assemble | factorise | sphere solve (1 mm) | force solve | re-solve | memory | felt-force error | surface error |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for l in &o.fem.levels {
            let c = &l.cases[0];
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} MB | {} | {} |",
                l.level,
                l.dofs,
                l.elements,
                us(l.mesh_s),
                us(l.assemble_s),
                us(l.factor_s),
                us(c.sphere.get(2).map_or(f64::NAN, |x| x.solve_s)),
                us(c.force_solve_s),
                us(c.force_resolve_s),
                l.peak_bytes as f64 / 1e6,
                g(c.felt_err),
                g(c.surface_err)
            );
        }
        s.push('\n');
        for e in &o.fem.estimate {
            let _ = writeln!(
                s,
                "FEM estimate, {} case: sphere contact force {} N at depths {} mm (error bars {}; {}); unit-force error bars {}.\n",
                e.case,
                e.sphere
                    .iter()
                    .map(|x| g(x.magnitude_n))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.sphere
                    .iter()
                    .map(|x| format!("{:.3}", x.depth_m * 1e3))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.sphere
                    .iter()
                    .map(|x| g(x.rel_err))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.sphere.first().map_or("-", |x| &x.method),
                e.unit_rel_err.map(g).join(", ")
            );
        }
        for case in ["normal", "oblique"] {
            let rows = rows_of(report, &o.name, case);
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(
                s,
                "### {}, {} load\n\n| configuration | anchors | F model/FEM at 0.2 / 0.5 / 1 / 2 mm | F at 1 mm: model / FEM [N] | depth at 8.5 N | FEM there [N] | anchors compared | \\|U\\|/\\|U_FEM\\| per N (median, min-max) | cos (min / mean / max) | surface L2 / max | tick | build | frame | precompute |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
                o.name, case
            );
            for r in rows {
                let f1 = r.felt.iter().find(|p| (p.depth_m - 1e-3).abs() < 1e-12);
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} / {} | {} | {} | {} | {} ({} - {}) | {} / {} / {} | {} / {} | {} | {} | {} | {} |",
                    r.config,
                    r.knobs.anchors,
                    r.felt
                        .iter()
                        .map(|p| g(p.ratio))
                        .collect::<Vec<_>>()
                        .join(" / "),
                    f1.map_or("-".into(), |p| g(p.model_n)),
                    f1.map_or("-".into(), |p| g(p.fem_n)),
                    opt(r.max_force.model_depth_m, |d| format!("{:.2} mm", d * 1e3)),
                    opt(r.max_force.fem_n, g),
                    r.global.compared,
                    g(r.global.ratio_median),
                    g(r.global.ratio_min),
                    g(r.global.ratio_max),
                    g(r.global.cos_min),
                    g(r.global.cos_mean),
                    g(r.global.cos_max),
                    g(r.global.surface_rel_l2),
                    g(r.global.surface_max_rel),
                    us(r.time.tick_median_s),
                    us(r.time.build_median_s),
                    us(r.time.frame_median_s),
                    us(r.time.precompute_s)
                );
            }
            if case == "oblique" {
                let _ = writeln!(
                    s,
                    "\nOblique case against the FEM under the force tilted by {} degrees (a push along the probe's path; the model's force stays along its contact normal):\n\n| configuration | \\|U\\|/\\|U_FEM\\| median | cos (min / mean / max) | surface L2 |\n|---|---|---|---|",
                    report.oblique_deg
                );
                for r in rows_of(report, &o.name, case) {
                    if let Some(t) = &r.tilted {
                        let _ = writeln!(
                            s,
                            "| {} | {} | {} / {} / {} | {} |",
                            r.config,
                            g(t.ratio_median),
                            g(t.cos_min),
                            g(t.cos_mean),
                            g(t.cos_max),
                            g(t.surface_rel_l2)
                        );
                    }
                }
            }
            s.push('\n');
        }
    }
    s
}

/// One point of a plot.
#[derive(Debug, Clone)]
struct Pt {
    x: f64,
    y: f64,
    label: String,
    fem: bool,
}

/// Indices of the Pareto front (no other point has both a smaller time and a smaller error),
/// sorted by time.
fn pareto(pts: &[Pt]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..pts.len())
        .filter(|&i| {
            pts[i].x.is_finite() && pts[i].y.is_finite() && pts[i].x > 0.0 && pts[i].y > 0.0
        })
        .collect();
    idx.sort_by(|&a, &b| {
        pts[a]
            .x
            .total_cmp(&pts[b].x)
            .then(pts[a].y.total_cmp(&pts[b].y))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if pts[i].y < best {
            best = pts[i].y;
            front.push(i);
        }
    }
    front
}

fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    y_desc: &str,
    pts: &[Pt],
) -> Result<()> {
    let good: Vec<&Pt> = pts
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite() && p.x > 0.0 && p.y > 0.0)
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for p in &good {
        x0 = x0.min(p.x);
        x1 = x1.max(p.x);
        y0 = y0.min(p.y);
        y1 = y1.max(p.y);
    }
    if good.is_empty() {
        (x0, x1, y0, y1) = (1e-6, 1.0, 1e-3, 1.0);
    }
    let (x0, x1) = (x0 / 2.0, x1 * 2.0);
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("time per update [s]")
        .y_desc(y_desc)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let front = pareto(pts);
    chart
        .draw_series(LineSeries::new(
            front.iter().map(|&i| (pts[i].x, pts[i].y)),
            BLACK.mix(0.5).stroke_width(2),
        ))?
        .label("Pareto front")
        .legend(|(x, y)| {
            PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.5).stroke_width(2))
        });
    let blue = RGBColor(30, 90, 200);
    let red = RGBColor(200, 40, 40);
    chart
        .draw_series(
            good.iter()
                .filter(|p| !p.fem)
                .map(|p| Circle::new((p.x, p.y), 4, blue.filled())),
        )?
        .label("model configurations")
        .legend(move |(x, y)| Circle::new((x + 9, y), 4, blue.filled()));
    chart
        .draw_series(
            good.iter()
                .filter(|p| p.fem)
                .map(|p| TriangleMarker::new((p.x, p.y), 6, red.filled())),
        )?
        .label("FEM levels")
        .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 6, red.filled()));
    // name the front's points, skipping a label that would overprint the previous one
    let (dx, dy) = ((x1 / x0).log10() / 12.0, (y1 / y0).log10() / 30.0);
    let mut placed: Vec<(f64, f64)> = Vec::new();
    for &i in &front {
        let p = &pts[i];
        let at = (p.x.log10(), p.y.log10());
        if placed
            .iter()
            .any(|q| (q.0 - at.0).abs() < dx && (q.1 - at.1).abs() < dy)
        {
            continue;
        }
        placed.push(at);
        chart.draw_series(std::iter::once(Text::new(
            p.label.clone(),
            (p.x, p.y),
            ("sans-serif", 12).into_font(),
        )))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// One PNG per object: felt-force error against the servo tick, surface error against the
/// graphics frame, model configurations and FEM levels (solve and re-solve) on the same axes,
/// the Pareto front drawn. Returns the files written.
pub fn plots(dir: &Path, report: &Report) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for o in &report.objects {
        let mut felt = Vec::new();
        let mut field = Vec::new();
        for r in report.rows.iter().filter(|r| r.object == o.name) {
            let tag = if r.case == "normal" { "" } else { " (obl.)" };
            felt.push(Pt {
                x: r.time.tick_median_s,
                y: felt_error(r),
                label: format!("{}{tag}", r.config),
                fem: false,
            });
            field.push(Pt {
                x: r.time.tick_median_s + r.time.frame_median_s,
                y: r.global.surface_rel_l2,
                label: format!("{}{tag}", r.config),
                fem: false,
            });
        }
        for l in &o.fem.levels {
            for c in &l.cases {
                let tag = if c.case == "normal" { "" } else { " (obl.)" };
                let solve = c.sphere.get(2).map_or(f64::NAN, |x| x.solve_s);
                let resolve = c.sphere.get(2).map_or(f64::NAN, |x| x.resolve_s);
                felt.push(Pt {
                    x: solve,
                    y: c.felt_err,
                    label: format!("FEM L{} solve{tag}", l.level),
                    fem: true,
                });
                felt.push(Pt {
                    x: resolve,
                    y: c.felt_err,
                    label: format!("FEM L{} re-solve{tag}", l.level),
                    fem: true,
                });
                field.push(Pt {
                    x: c.force_solve_s,
                    y: c.surface_err,
                    label: format!("FEM L{} solve{tag}", l.level),
                    fem: true,
                });
                field.push(Pt {
                    x: c.force_resolve_s,
                    y: c.surface_err,
                    label: format!("FEM L{} re-solve{tag}", l.level),
                    fem: true,
                });
            }
        }
        let path = dir.join(format!("{}.png", o.name));
        {
            let root = BitMapBackend::new(&path, (1600, 700)).into_drawing_area();
            root.fill(&WHITE)?;
            let (a, b) = root.split_horizontally(800);
            panel(
                &a,
                &format!("{}: felt force at 1 mm", o.name),
                "|F/F_FEM - 1|",
                &felt,
            )?;
            panel(
                &b,
                &format!("{}: surface field at the 1 mm force", o.name),
                "relative L2 error",
                &field,
            )?;
            root.present()
                .with_context(|| format!("writing {}", path.display()))?;
        }
        written.push(path);
    }
    Ok(written)
}
