//! Presses one of the paper's objects at its top (the holed cylinder: its outer wall) with a sphere probe in 20 depth steps and
//! prints the data of the paper's Fig. 8 as CSV on stdout: the contact force and the force
//! carried by each anchor, anchors ordered from the nearest to the contact point to the
//! farthest.
//!
//! ```text
//! cargo run --release -p deform-core --example press-ring [-- --object shell|ring|cylinder|ellipsoid]
//!           [--steps N] [--max-depth METRES]
//! ```
//!
//! Columns: `depth_m` (probe penetration below the rest surface), `force_n` (|force on the
//! tool|), `anchor<k>_n` (|beam force| at the k-th nearest anchor).

use std::process::ExitCode;

use deform_core::anchors::AnchorParameters;
use deform_core::contact::{Probe, ToolState};
use deform_core::math::{Iso3, Real, Vec3};
use deform_core::mesh::{ElasticObject, generators};
use deform_core::model::{AnchorChoice, BeamSkeletonModel, ModelParameters};
use deform_core::physics::TickOutput;

const USAGE: &str =
    "usage: press-ring [--object shell|ring|cylinder|ellipsoid] [--steps N] [--max-depth METRES]";

struct Args {
    object: String,
    steps: usize,
    max_depth: Option<Real>,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        object: "ring".into(),
        steps: 20,
        max_depth: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .ok_or_else(|| format!("{name} needs a value\n{USAGE}"))
        };
        match a.as_str() {
            "--object" => args.object = value("--object")?,
            "--steps" => {
                let v = value("--steps")?;
                args.steps = v.parse().ok().filter(|&n| n > 0).ok_or_else(|| {
                    format!("--steps must be a positive integer, got `{v}`\n{USAGE}")
                })?;
            }
            "--max-depth" => {
                let v = value("--max-depth")?;
                args.max_depth = Some(
                    v.parse::<Real>()
                        .ok()
                        .filter(|d| d.is_finite() && *d > 0.0)
                        .ok_or_else(|| format!("--max-depth must be a positive number of metres, got `{v}`\n{USAGE}"))?,
                );
            }
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        }
    }
    Ok(args)
}

/// The object, its parameters and the outward direction of the press (the probe moves along
/// its opposite).
fn build(name: &str) -> Result<(ElasticObject, ModelParameters, Vec3), String> {
    let mut params = ModelParameters::default();
    let mut outward = Vec3::z();
    let (object, epsilon) = match name {
        "ring" => (generators::ring(&Default::default()), 1.0e-3),
        "shell" => {
            params.anchors = AnchorChoice::Select(AnchorParameters::half_shell());
            (generators::half_ellipse_shell(&Default::default()), 0.5e-3)
        }
        "cylinder" => {
            // The top of a holed cylinder is an annulus around empty space: press the outer
            // wall at mid height instead (a fingertip of the paper's Fig. 10 grasp).
            outward = Vec3::x();
            (generators::holed_cylinder(&Default::default()), 0.5e-3)
        }
        "ellipsoid" => (generators::ellipsoid(&Default::default()), 0.5e-3),
        other => {
            return Err(format!(
                "unknown object `{other}`: expected shell, ring, cylinder or ellipsoid\n{USAGE}"
            ));
        }
    };
    params.skeleton.epsilon = epsilon;
    let object = object.map_err(|e| format!("cannot generate the {name}: {e}"))?;
    Ok((object, params, outward))
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("press-ring: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let args = parse()?;
    let (object, params, outward) = build(&args.object)?;
    // The contact point: the surface point nearest to a far point along `outward` from the
    // bounding-box centre (the top of the ring, shell and ellipsoid; the cylinder's side).
    let (lo, hi) = object.bbox();
    let centre = nalgebra::center(&lo, &hi);
    let p_top = object
        .closest_point(&(centre + outward * (10.0 * object.bbox_diagonal())))
        .point
        .coords;
    let model = BeamSkeletonModel::new(object, &params).map_err(|e| format!("model: {e}"))?;
    let mut order: Vec<usize> = (0..model.anchors().len()).collect();
    let dist = |j: usize| (model.anchors().as_slice()[j].position.coords - p_top).norm();
    order.sort_by(|&a, &b| dist(a).total_cmp(&dist(b)));
    let radius = 0.010;
    // Default: the force law's working range, at most half the probe radius.
    let max_depth = args
        .max_depth
        .unwrap_or(model.depth_range().min(0.5 * radius));
    let mut model = model;
    let mut out = TickOutput::for_physics(&model, 1);
    let mut header = String::from("depth_m,force_n");
    for k in 0..order.len() {
        header.push_str(&format!(",anchor{k}_n"));
    }
    println!("{header}");
    for step in 1..=args.steps {
        let depth = max_depth * step as Real / args.steps as Real;
        let c = p_top + outward * (radius - depth);
        let tool = ToolState {
            world_t_tool: Iso3::translation(c.x, c.y, c.z),
            probe: Probe::Sphere { radius },
            velocity: Vec3::zeros(),
        };
        model.step(&[tool], &mut out);
        if out.faults.any() {
            eprintln!("press-ring: step {step}: faults {:?}", out.faults);
        }
        let mut row = format!("{depth:.6e},{:.6e}", out.tool_forces[0].norm());
        for &j in &order {
            row.push_str(&format!(",{:.6e}", out.anchor_forces[j].norm()));
        }
        println!("{row}");
    }
    Ok(())
}
