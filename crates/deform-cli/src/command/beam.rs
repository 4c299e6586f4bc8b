//! `deform beam`: evaluate one circular cantilever from the command line.
use anyhow::Result;
use deform_core::beam::{
    BeamBuildError, Clamp, CurvedBeam, CurvedBeamParameters, CurvedModel, EndLoad, Material, Plane,
    TangentialArm,
};

use super::InputError;
use crate::cli::{ArmArg, BeamArgs, ClampArg, ModelArg, PlaneArg};

/// `deform beam --json`: the free end's displacement and the end compliance.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct BeamReport {
    /// Radial displacement of the free end at mid radius, positive away from the centre [m].
    pub u: f64,
    /// Tangential displacement of the free end at mid radius, positive towards the clamp [m].
    pub v: f64,
    /// The 2x2 end compliance mapping (F1, F2) to (u, v), row-major [m/N].
    pub compliance: [[f64; 2]; 2],
    /// `exact` or `thin`.
    pub model: String,
    /// `stress` or `strain`.
    pub plane: String,
    /// `radial`, `axial` or `mean`.
    pub clamp: String,
}

/// Builds the beam, evaluates it and prints the result.
pub fn run(args: &BeamArgs) -> Result<()> {
    let beam = build(args).map_err(InputError)?;
    let load = EndLoad {
        radial: args.radial,
        tangential: args.tangential,
        couple: args.couple,
    };
    let d = beam.tip_displacement(&load);
    let c = beam.end_compliance();
    if !(d.iter().chain(c.iter()).all(|x| x.is_finite())) {
        return Err(InputError(
            "the result is not representable in f64 for these inputs: rescale the units".into(),
        )
        .into());
    }
    for w in warnings(&beam, d.norm()) {
        eprintln!("deform: warning: {w}");
    }
    if args.json {
        let out = BeamReport {
            u: d.x,
            v: d.y,
            compliance: [[c[(0, 0)], c[(0, 1)]], [c[(1, 0)], c[(1, 1)]]],
            model: model_name(args.model).into(),
            plane: plane_name(args.plane).into(),
            clamp: clamp_name(args.clamp).into(),
        };
        println!("{}", serde_json::to_string(&out)?);
    } else {
        let p = beam.parameters();
        println!(
            "model       {} ({}, clamp {}, tangential arm {})",
            model_name(args.model),
            match args.plane {
                PlaneArg::Stress => "plane stress",
                PlaneArg::Strain => "plane strain",
            },
            clamp_name(args.clamp),
            arm_name(args.tangential_arm),
        );
        println!(
            "beam        a = {:.6e} m, b = {:.6e} m, r0 = {:.6e} m, h = {:.6e} m, span = {:.6} rad, \
             thickness = {:.6e} m, L/h = {:.3}",
            beam.inner_radius(),
            beam.outer_radius(),
            p.mid_radius,
            p.width,
            p.span,
            p.thickness,
            beam.slenderness(),
        );
        println!(
            "load        F1 = {} N (radial, + towards the centre), F2 = {} N (tangential, + along -e_theta), M = {} N m",
            args.radial, args.tangential, args.couple
        );
        println!(
            "u           {:+.9e} m   radial displacement of the free end at r0 (+ away from the centre)",
            d.x
        );
        println!(
            "v           {:+.9e} m   tangential displacement of the free end at r0 (+ towards the clamp)",
            d.y
        );
        println!("compliance  [m/N], (F1, F2) -> (u, v):");
        println!("            [ {:+.9e}  {:+.9e} ]", c[(0, 0)], c[(0, 1)]);
        println!("            [ {:+.9e}  {:+.9e} ]", c[(1, 0)], c[(1, 1)]);
    }
    Ok(())
}

fn build(args: &BeamArgs) -> Result<CurvedBeam, String> {
    let plane = match args.plane {
        PlaneArg::Stress => Plane::Stress,
        PlaneArg::Strain => Plane::Strain,
    };
    for (name, v) in [
        ("radial", args.radial),
        ("tangential", args.tangential),
        ("couple", args.couple),
    ] {
        if !v.is_finite() {
            return Err(format!("{name} = {v} is not finite: pass a finite load"));
        }
    }
    let material = Material::new(args.youngs, args.poisson, plane).map_err(flag)?;
    let mut p = match (
        args.inner_radius,
        args.outer_radius,
        args.mid_radius,
        args.width,
    ) {
        (Some(a), Some(b), None, None) => {
            CurvedBeamParameters::from_radii(a, b, args.span_rad, args.thickness, material)
                .map_err(flag)?
        }
        (None, None, Some(r), Some(h)) => {
            CurvedBeamParameters::new(r, h, args.span_rad, args.thickness, material)
        }
        (Some(_), None, None, None) => {
            return Err(
                "--inner-radius needs --outer-radius (or give --mid-radius and --width)".into(),
            );
        }
        (None, Some(_), None, None) => {
            return Err(
                "--outer-radius needs --inner-radius (or give --mid-radius and --width)".into(),
            );
        }
        (None, None, Some(_), None) => {
            return Err(
                "--mid-radius needs --width (or give --inner-radius and --outer-radius)".into(),
            );
        }
        (None, None, None, Some(_)) => {
            return Err(
                "--width needs --mid-radius (or give --inner-radius and --outer-radius)".into(),
            );
        }
        (None, None, None, None) => {
            return Err(
                "the geometry is missing: give --inner-radius A --outer-radius B, or --mid-radius R --width H"
                    .into(),
            );
        }
        _ => {
            return Err(
                "give the geometry one way only: --inner-radius/--outer-radius or --mid-radius/--width".into(),
            );
        }
    };
    p.clamp = match args.clamp {
        ClampArg::Radial => Clamp::Radial,
        ClampArg::Axial => Clamp::Axial,
        ClampArg::Mean => Clamp::Mean,
    };
    p.model = match args.model {
        ModelArg::Exact => CurvedModel::Exact,
        ModelArg::Thin => CurvedModel::Thin,
    };
    p.arm = match args.tangential_arm {
        ArmArg::Centre => TangentialArm::Centre,
        ArmArg::Mid => TangentialArm::Mid,
        ArmArg::Outer => TangentialArm::Outer,
    };
    CurvedBeam::new(&p).map_err(flag)
}

/// Prefixes the library's parameter name with `--` so the message names the flag (the
/// modulus is `--youngs-pa`, after the scene key `youngs_pa`).
fn flag(e: BeamBuildError) -> String {
    let text = e.to_string();
    match text.strip_prefix("youngs ") {
        Some(rest) => format!("--youngs-pa {rest}"),
        None => format!("--{text}"),
    }
}

/// Range-of-validity notes (docs/model.md §4.7): short thick bars and displacements
/// comparable to the width are outside what the closed form is accurate for.
fn warnings(beam: &CurvedBeam, displacement: f64) -> Vec<String> {
    let mut w = Vec::new();
    let slender = beam.slenderness();
    if slender < 4.0 {
        w.push(format!(
            "arc length / width = {slender:.2} < 4: against a fully clamped FEM the closed form is only good to a few percent (about 10% near 1)"
        ));
    }
    if displacement > beam.width() {
        w.push(format!(
            "the tip displacement ({displacement:.3e} m) exceeds the width ({:.3e} m): outside linear small-strain theory; read it as a compliance",
            beam.width()
        ));
    }
    w
}

fn model_name(m: ModelArg) -> &'static str {
    match m {
        ModelArg::Exact => "exact",
        ModelArg::Thin => "thin",
    }
}

fn plane_name(p: PlaneArg) -> &'static str {
    match p {
        PlaneArg::Stress => "stress",
        PlaneArg::Strain => "strain",
    }
}

fn clamp_name(c: ClampArg) -> &'static str {
    match c {
        ClampArg::Radial => "radial",
        ClampArg::Axial => "axial",
        ClampArg::Mean => "mean",
    }
}

fn arm_name(a: ArmArg) -> &'static str {
    match a {
        ArmArg::Centre => "centre",
        ArmArg::Mid => "mid",
        ArmArg::Outer => "outer",
    }
}
