//! `deform export-forces FILE -o forces.csv [--plot forces.png]`: the force at every anchor
//! against time from a recording (the data of the paper's Fig. 8).
//!
//! ```text
//! t_s             (device_time_ns - first device_time_ns) * 1e-9 of each anchors frame
//!                 (receive time when the frame carries no device time)
//! contact_force_n sum over regions of |F_region|            [N] (force on the object)
//! aJ_fx,fy,fz     beam force at anchor J, summed over regions [N]
//! aJ_n            |F_J|                                      [N]
//! ```
//!
//! Limits: the reader skips (and counts) entries beyond the wire's capacities, so a damaged
//! frame of 200 000 anchors never becomes 800 000 columns; a file cut by a SIGKILL exports
//! every complete frame and says so once. A frame whose forces are not finite or above
//! [`PLOT_MAX_FORCE_N`] stays in the CSV (it is the data) but is left out of the plot (an
//! axis up to 1e200 N or NaN never reaches plotters), counted and reported once.
use std::fmt::Write as _;

use anyhow::{Context, Result};
use shm_protocol::record::RecordedSample;

use super::InputError;
use super::recording::Recording;

/// Largest force magnitude plotted [N]; a device exerts at most tens of newtons, so a larger
/// (or non-finite) value is damage, not data to scale an axis by.
pub const PLOT_MAX_FORCE_N: f64 = 1e6;

fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= PLOT_MAX_FORCE_N
}
use crate::cli::ExportForcesArgs;

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

pub fn run(args: &ExportForcesArgs) -> Result<()> {
    let mut r = Recording::open(&args.file)?;
    let mut rows: Vec<(f64, u64, f64, Vec<[f64; 3]>)> = Vec::new();
    let mut t0: Option<u64> = None;
    let mut anchors = 0usize;
    while let Some(e) = r.next()? {
        let RecordedSample::Anchors(a) = e.sample else {
            continue;
        };
        let t = if a.header.device_time_ns > 0 {
            a.header.device_time_ns
        } else {
            e.received_ns
        };
        let t0 = *t0.get_or_insert(t);
        let n = (a.anchor_count as usize).min(a.force.len());
        anchors = anchors.max(n);
        let c = (a.contact_count as usize).min(a.contacts.len());
        let contact: f64 = a.contacts[..c].iter().map(|r| norm(&r.force)).sum();
        rows.push((
            t.saturating_sub(t0) as f64 * 1e-9,
            a.header.sequence,
            contact,
            a.force[..n].to_vec(),
        ));
    }
    r.report("export-forces");
    if rows.is_empty() {
        return Err(InputError(format!(
            "{} holds no anchor frames; record the anchors topic (`deform record`)",
            args.file.display()
        ))
        .into());
    }
    let mut csv = String::from("t_s,sequence,contact_force_n");
    for j in 0..anchors {
        let _ = write!(csv, ",a{j}_fx,a{j}_fy,a{j}_fz,a{j}_n");
    }
    csv.push('\n');
    for (t, seq, contact, f) in &rows {
        let _ = write!(csv, "{t:.6},{seq},{contact:e}");
        for j in 0..anchors {
            let v = f.get(j).copied().unwrap_or([0.0; 3]);
            let _ = write!(csv, ",{:e},{:e},{:e},{:e}", v[0], v[1], v[2], norm(&v));
        }
        csv.push('\n');
    }
    std::fs::write(&args.output, csv)
        .with_context(|| format!("writing {}", args.output.display()))?;
    eprintln!(
        "deform export-forces: {} frames x {anchors} anchors over {:.3} s -> {}",
        rows.len(),
        rows.last().map_or(0.0, |r| r.0),
        args.output.display()
    );
    if let Some(png) = &args.plot {
        // frames with a force (or a time, also at most 1e6 s) that cannot be plotted are left
        // out (counted, said once)
        let ok = |r: &&(f64, u64, f64, Vec<[f64; 3]>)| {
            plottable(r.0) && plottable(r.2) && r.3.iter().all(|f| plottable(norm(f)))
        };
        let good: Vec<_> = rows.iter().filter(ok).collect();
        let left_out = rows.len() - good.len();
        if left_out > 0 {
            eprintln!(
                "deform export-forces: {left_out} frame(s) carry non-finite forces or forces above {PLOT_MAX_FORCE_N:e} N; kept in the CSV, left out of the plot"
            );
        }
        if good.is_empty() {
            return Err(InputError(format!(
                "no frame of {} has plottable forces (finite, at most {PLOT_MAX_FORCE_N:e} N); the CSV is written",
                args.file.display()
            ))
            .into());
        }
        // at most ~4000 points per series
        let step = good.len().div_ceil(4000).max(1);
        let picked: Vec<_> = good.iter().step_by(step).collect();
        let time: Vec<f64> = picked.iter().map(|r| r.0).collect();
        let mut series: Vec<(String, Vec<f64>)> = (0..anchors)
            .map(|j| {
                (
                    format!("anchor {j}"),
                    picked
                        .iter()
                        .map(|r| r.3.get(j).map_or(0.0, norm))
                        .collect(),
                )
            })
            .collect();
        series.push(("contact".to_owned(), picked.iter().map(|r| r.2).collect()));
        crate::render::lines_png(
            png,
            "Force at each anchor against time",
            "|F| [N]",
            &time,
            &series,
        )?;
        eprintln!("deform export-forces: plot -> {}", png.display());
    }
    Ok(())
}
