//! Beam benchmarks (divan): building a curved beam (which evaluates its end compliance) with
//! the exact and the thin model, one exact displacement-field evaluation, and the straight
//! beam's 3x3 end stiffness. Inputs are generated up front from a fixed seed and cycled.
//!
//! Run: `cargo bench -p deform-core --bench beam`.

use deform_core::beam::{
    CurvedBeam, CurvedBeamParameters, CurvedModel, EndLoad, Material, Plane, StraightBeam,
    StraightBeamParameters,
};
use divan::{Bencher, black_box};
use nalgebra::{Unit, Vector3};

fn main() {
    divan::main();
}

const N: usize = 256;

/// A small deterministic generator (SplitMix64) for the inputs.
fn uniforms(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64
        })
        .collect()
}

fn curved_params(model: CurvedModel) -> Vec<CurvedBeamParameters> {
    let u = uniforms(7, 3 * N);
    let mat = Material::new(3e6, 0.47, Plane::Stress).expect("material");
    (0..N)
        .map(|i| {
            let r = 0.02 + 0.1 * u[3 * i];
            let h = r * (1e-3 + 0.4 * u[3 * i + 1]);
            let span = 0.05 + 6.0 * u[3 * i + 2];
            let mut p = CurvedBeamParameters::new(r, h, span, 0.01, mat);
            p.model = model;
            p
        })
        .collect()
}

fn bench_build(bencher: Bencher, model: CurvedModel) {
    let params = curved_params(model);
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % N;
        let beam = CurvedBeam::new(black_box(&params[i])).expect("valid");
        black_box(beam.end_compliance())
    });
}

/// Validate + evaluate the end compliance, exact plane-elasticity model.
#[divan::bench]
fn curved_end_compliance_exact(bencher: Bencher) {
    bench_build(bencher, CurvedModel::Exact);
}

/// Validate + evaluate the end compliance, thin (Castigliano) model.
#[divan::bench]
fn curved_end_compliance_thin(bencher: Bencher) {
    bench_build(bencher, CurvedModel::Thin);
}

/// One evaluation of the exact displacement field u(r, θ), v(r, θ).
#[divan::bench]
fn curved_displacement_field(bencher: Bencher) {
    let beams: Vec<CurvedBeam> = curved_params(CurvedModel::Exact)
        .iter()
        .map(|p| CurvedBeam::new(p).expect("valid"))
        .collect();
    let u = uniforms(11, 2 * N);
    let points: Vec<(f64, f64)> = beams
        .iter()
        .enumerate()
        .map(|(i, b)| {
            (
                b.inner_radius() + u[2 * i] * b.width(),
                u[2 * i + 1] * b.span(),
            )
        })
        .collect();
    let load = EndLoad {
        radial: 0.3,
        tangential: -0.2,
        couple: 1e-3,
    };
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % N;
        let (r, t) = points[i];
        black_box(beams[i].displacement(black_box(r), black_box(t), &load))
    });
}

/// The straight beam's 3x3 end stiffness for an axis (beam prebuilt).
#[divan::bench]
fn straight_end_stiffness(bencher: Bencher) {
    let mat = Material::new(3e6, 0.47, Plane::Stress).expect("material");
    let u = uniforms(13, 4 * N);
    let beams: Vec<(StraightBeam, Unit<Vector3<f64>>)> = (0..N)
        .map(|i| {
            let mut p = StraightBeamParameters::circular(0.01 + 0.1 * u[4 * i], 0.005, mat);
            p.shear = true;
            let axis = Unit::new_normalize(Vector3::new(
                u[4 * i + 1] - 0.5,
                u[4 * i + 2] - 0.5,
                u[4 * i + 3] + 0.1,
            ));
            (StraightBeam::new(&p).expect("valid"), axis)
        })
        .collect();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % N;
        let (beam, axis) = &beams[i];
        black_box(beam.end_stiffness(black_box(axis)))
    });
}
