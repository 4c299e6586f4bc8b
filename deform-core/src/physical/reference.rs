//! The converged finite-element felt force the `skeleton` tier's [`Calibration`] was fitted to,
//! kept with the code so that the fit (`cargo run --release -p deform-core --example
//! calibrate_skeleton`) and the tests use the same numbers.
//!
//! Source: docs/accuracy/tables.md, "FEM estimate, normal case" (crate `fem`: linear elasticity,
//! quadratic tetrahedra, four levels graded towards the press point, rigid frictionless sphere
//! contact; the finest level or the Richardson estimate; generated at commit a7e6f04). The study
//! regenerated at c2acc3f, with each level graded for the smallest sphere contact, agrees to
//! within 3 % at 0.5-2 mm and 11 % at 0.2 mm (the shell; its 0.2 mm value is the least
//! converged); the fit and the tests keep these values so that they do not move with each run.
//!
//! [`Calibration`]: super::Calibration
use crate::math::Real;

/// One object's converged felt force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FemFeltForce {
    /// Scene file, relative to the repository's `scenes/`.
    pub scene: &'static str,
    /// The press point on the rest surface \[m\].
    pub at: [Real; 3],
    /// The outward normal there.
    pub normal: [Real; 3],
    /// The rigid sphere's radius \[m\].
    pub probe_radius: Real,
    /// The sphere's depth below the press point along `-normal` \[m\].
    pub depths: [Real; 4],
    /// The felt force at each depth \[N\].
    pub force: [Real; 4],
}

/// The depths of every entry \[m\].
pub const DEPTHS: [Real; 4] = [0.2e-3, 0.5e-3, 1.0e-3, 2.0e-3];

/// The four shipped objects and the study's unshipped thick ring.
pub const FEM_FELT_FORCE: [FemFeltForce; 5] = [
    FemFeltForce {
        scene: "ring.toml",
        at: [0.0, 0.0, 0.140],
        normal: [0.0, 0.0, 1.0],
        probe_radius: 0.010,
        depths: DEPTHS,
        force: [0.13, 0.34, 0.70, 1.44],
    },
    FemFeltForce {
        scene: "half-ellipse-shell.toml",
        at: [0.0, 0.0, 0.100],
        normal: [0.0, 0.0, 1.0],
        probe_radius: 0.010,
        depths: DEPTHS,
        force: [0.44, 1.53, 3.23, 6.98],
    },
    FemFeltForce {
        scene: "holed-cylinder-grasp.toml",
        at: [0.040, 0.0, 0.050],
        normal: [1.0, 0.0, 0.0],
        probe_radius: 0.008,
        depths: DEPTHS,
        force: [0.63, 2.00, 4.52, 10.4],
    },
    FemFeltForce {
        scene: "ellipsoid.toml",
        at: [0.0, 0.0, 0.080],
        normal: [0.0, 0.0, 1.0],
        probe_radius: 0.010,
        depths: DEPTHS,
        force: [1.44, 5.23, 14.2, 38.1],
    },
    FemFeltForce {
        scene: "study/thick-ring.toml",
        at: [0.0, 0.0, 0.130],
        normal: [0.0, 0.0, 1.0],
        probe_radius: 0.010,
        depths: DEPTHS,
        force: [0.54, 1.59, 3.58, 7.85],
    },
];
