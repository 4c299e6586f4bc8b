//! Shared builders for the beam tests.

use deform_core::beam::{
    Clamp, CurvedBeam, CurvedBeamParameters, CurvedModel, Material, Plane, TangentialArm,
};

pub const CLAMPS: [Clamp; 3] = [Clamp::Radial, Clamp::Axial, Clamp::Mean];
pub const ARMS: [TangentialArm; 3] = [
    TangentialArm::Centre,
    TangentialArm::Mid,
    TangentialArm::Outer,
];

/// The paper's rubber (docs/model.md §4.6): E = 3e6 Pa, μ = 0.47, plane stress.
pub fn rubber() -> Material {
    Material::new(3e6, 0.47, Plane::Stress).expect("valid material")
}

/// A curved beam from (a, b) with explicit clamp, arm and model, unit thickness.
pub fn curved(
    a: f64,
    b: f64,
    span: f64,
    clamp: Clamp,
    arm: TangentialArm,
    model: CurvedModel,
) -> CurvedBeam {
    let mut p = CurvedBeamParameters::from_radii(a, b, span, 1.0, rubber()).expect("valid radii");
    p.clamp = clamp;
    p.arm = arm;
    p.model = model;
    CurvedBeam::new(&p).expect("valid beam")
}

/// A curved beam from (R, h).
pub fn curved_rh(
    r: f64,
    h: f64,
    span: f64,
    clamp: Clamp,
    arm: TangentialArm,
    model: CurvedModel,
) -> CurvedBeam {
    let mut p = CurvedBeamParameters::new(r, h, span, 1.0, rubber());
    p.clamp = clamp;
    p.arm = arm;
    p.model = model;
    CurvedBeam::new(&p).expect("valid beam")
}

pub use crate::common::rel;
