//! Out-of-domain inputs: one typed error per parameter, naming it by its CLI flag.

use deform_core::beam::{
    BeamBuildError, CurvedBeam, CurvedBeamParameters, Material, Plane, Section, StraightBeam,
    StraightBeamParameters,
};
use std::f64::consts::TAU;

fn mat() -> Material {
    Material::new(3e6, 0.47, Plane::Stress).expect("material")
}

fn param_of(e: BeamBuildError) -> &'static str {
    match e {
        BeamBuildError::NonFinite { param, .. } | BeamBuildError::OutOfRange { param, .. } => param,
        BeamBuildError::NotRepresentable { quantity } => quantity,
    }
}

fn curved_err(f: impl Fn(&mut CurvedBeamParameters)) -> BeamBuildError {
    let mut p = CurvedBeamParameters::new(0.1, 0.01, 1.0, 0.01, mat());
    f(&mut p);
    CurvedBeam::new(&p).expect_err("must be refused")
}

#[test]
fn material_errors_name_youngs_and_poisson() {
    for e in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = Material::new(e, 0.3, Plane::Stress).expect_err("bad E");
        assert_eq!(param_of(err), "youngs");
    }
    for mu in [-1.0, 0.5, 0.7, -3.0, f64::NAN] {
        let err = Material::new(3e6, mu, Plane::Strain).expect_err("bad mu");
        assert_eq!(param_of(err), "poisson");
    }
    assert!(Material::new(3e6, -0.999, Plane::Stress).is_ok());
    assert!(Material::new(3e6, 0.4999, Plane::Strain).is_ok());
}

#[test]
fn radii_errors_name_inner_and_outer_radius() {
    let from = |a, b| CurvedBeamParameters::from_radii(a, b, 1.0, 0.01, mat());
    assert_eq!(param_of(from(0.0, 0.1).expect_err("a = 0")), "inner-radius");
    assert_eq!(
        param_of(from(-0.1, 0.1).expect_err("a < 0")),
        "inner-radius"
    );
    assert_eq!(
        param_of(from(f64::NAN, 0.1).expect_err("a NaN")),
        "inner-radius"
    );
    assert_eq!(param_of(from(0.1, 0.1).expect_err("a = b")), "outer-radius");
    assert_eq!(param_of(from(0.2, 0.1).expect_err("a > b")), "outer-radius");
    assert_eq!(
        param_of(from(0.1, f64::INFINITY).expect_err("b inf")),
        "outer-radius"
    );
}

#[test]
fn curved_errors_name_mid_radius_width_span_and_thickness() {
    assert_eq!(param_of(curved_err(|p| p.mid_radius = 0.0)), "mid-radius");
    assert_eq!(
        param_of(curved_err(|p| p.mid_radius = f64::NAN)),
        "mid-radius"
    );
    assert_eq!(param_of(curved_err(|p| p.width = 0.0)), "width");
    assert_eq!(param_of(curved_err(|p| p.width = 0.2)), "width"); // = 2R: a = 0
    assert_eq!(param_of(curved_err(|p| p.width = 0.3)), "width");
    assert_eq!(
        param_of(curved_err(|p| p.width = f64::NEG_INFINITY)),
        "width"
    );
    assert_eq!(param_of(curved_err(|p| p.span = 0.0)), "span-rad");
    assert_eq!(param_of(curved_err(|p| p.span = -1.0)), "span-rad");
    assert_eq!(param_of(curved_err(|p| p.span = TAU)), "span-rad");
    assert_eq!(param_of(curved_err(|p| p.span = 7.0)), "span-rad");
    assert_eq!(param_of(curved_err(|p| p.span = f64::NAN)), "span-rad");
    assert_eq!(param_of(curved_err(|p| p.thickness = 0.0)), "thickness");
    assert_eq!(
        param_of(curved_err(|p| p.thickness = f64::INFINITY)),
        "thickness"
    );
}

#[test]
fn error_messages_state_the_value_and_the_valid_range() {
    let err = curved_err(|p| p.span = 7.0);
    assert_eq!(
        err.to_string(),
        "span-rad = 7 is out of range: must be in (0, 2*pi) rad"
    );
    let err = curved_err(|p| p.width = f64::NAN);
    assert_eq!(
        err.to_string(),
        "width = NaN is not finite: pass a finite number"
    );
}

#[test]
fn straight_errors_name_length_and_section_parameters() {
    let base = StraightBeamParameters::circular(0.1, 0.01, mat());
    let err = |p: StraightBeamParameters| param_of(StraightBeam::new(&p).expect_err("refused"));
    assert_eq!(
        err(StraightBeamParameters {
            length: 0.0,
            ..base
        }),
        "length"
    );
    assert_eq!(
        err(StraightBeamParameters {
            length: f64::NAN,
            ..base
        }),
        "length"
    );
    assert_eq!(
        err(StraightBeamParameters {
            section: Section::Circular { radius: -1.0 },
            ..base
        }),
        "section-radius"
    );
    let general = |area, second_moment, shear_area| StraightBeamParameters {
        section: Section::General {
            area,
            second_moment,
            shear_area,
        },
        ..base
    };
    assert_eq!(err(general(0.0, 1e-9, 1e-4)), "area");
    assert_eq!(err(general(1e-4, f64::INFINITY, 1e-4)), "second-moment");
    assert_eq!(err(general(1e-4, 1e-9, -1e-4)), "shear-area");
}

#[test]
fn overflowing_parameters_are_refused_not_propagated() {
    let tiny = Material::new(1e-300, 0.3, Plane::Stress).expect("finite, positive");
    let p = CurvedBeamParameters::new(1.0, 1e-3, 1.0, 1e-300, tiny);
    assert!(matches!(
        CurvedBeam::new(&p),
        Err(BeamBuildError::NotRepresentable { .. })
    ));
    let s = StraightBeamParameters::circular(1e200, 1e-100, tiny);
    assert!(matches!(
        StraightBeam::new(&s),
        Err(BeamBuildError::NotRepresentable { .. })
    ));
}
