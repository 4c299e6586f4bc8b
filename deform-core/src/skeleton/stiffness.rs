//! Beam stiffness at P and released-end compliance at the anchor, straight and circular (module
//! docs, rows `width`, `C_P` and `K`, and "released-end compliance"); the only place the beam
//! kernel (`beam::{straight, curved}`) is called.

use super::arc::Arc;
use super::{BeamKind, BeamReport, SkeletonParameters, StraightReason};
use crate::beam::{
    CurvedBeam, CurvedBeamParameters, CurvedModel, Material, Section, StraightBeam,
    StraightBeamParameters,
};
use crate::math::{Mat2, Mat3, Real, UnitVec3, Vec3};

/// The section and theory every beam of one skeleton shares: a rectangle `width x depth`
/// (`I = depth width^3 / 12`), the material and the curved-beam options.
#[derive(Debug, Clone, Copy)]
pub(super) struct BeamSection {
    material: Material,
    youngs_modulus: Real,
    curved_model: CurvedModel,
    tangential_load: bool,
    chord_release: bool,
    /// Beam width `w` \[m\].
    pub(super) width: Real,
    /// Out-of-plane depth `h_z` \[m\].
    depth: Real,
    /// Second moment `I = h_z w^3 / 12` \[m^4\].
    inertia: Real,
}

impl BeamSection {
    /// The section of width `width` (out-of-plane depth `h_z = w`).
    pub(super) fn new(params: &SkeletonParameters, material: Material, width: Real) -> Self {
        let depth = width;
        Self {
            material,
            youngs_modulus: params.youngs_modulus,
            curved_model: params.curved_model,
            tangential_load: params.tangential_load,
            chord_release: params.chord_release,
            width,
            depth,
            inertia: depth * width * width * width / 12.0,
        }
    }

    /// A straight bending-only cantilever of length `chord` along the unit `axis`, clamped at
    /// the anchor: `K = (3EI/L^3)(I3 - e e^T)`, `C^A = (L^3/3EI)(I3 - e e^T)`.
    pub(super) fn straight(&self, chord: Real, axis: &Vec3, reason: StraightReason) -> BeamReport {
        let stiffness = straight_stiffness(
            &self.material,
            self.width,
            self.depth,
            chord,
            &UnitVec3::new_unchecked(*axis),
        )
        .unwrap_or_else(Mat3::zeros);
        let bend = Mat3::identity() - axis * axis.transpose();
        let ei = self.youngs_modulus * self.inertia;
        BeamReport {
            kind: BeamKind::Straight,
            straight_reason: reason,
            chord,
            stiffness,
            release_compliance: bend * (chord * chord * chord / (3.0 * ei)),
            ..BeamReport::default()
        }
    }

    /// The circular beam report for `arc` (chord length `chord`), or `BadBeam` if the beam
    /// kernel rejects it or its compliance is not definite.
    pub(super) fn circular(&self, chord: Real, arc: &Arc) -> Result<BeamReport, StraightReason> {
        let Arc {
            centre: c,
            e1,
            e2,
            radius: b,
            span,
        } = *arc;
        let Some(comp) = curved_compliance(
            &self.material,
            self.curved_model,
            b,
            self.width,
            self.depth,
            span,
        ) else {
            return Err(StraightReason::BadBeam);
        };
        let sym = (comp + comp.transpose()) * 0.5;
        let frame = nalgebra::Matrix3x2::from_columns(&[e1, e2]);
        let e1_a = e1 * span.cos() + e2 * span.sin();
        let e2_a = e1 * span.sin() - e2 * span.cos();
        let frame_a = nalgebra::Matrix3x2::from_columns(&[e1_a, e2_a]);
        let (stiffness, release) = if !self.tangential_load {
            // Radial load only.
            if sym[(0, 0)].is_nan() || sym[(0, 0)] <= 0.0 {
                return Err(StraightReason::BadBeam);
            }
            (
                e1 * e1.transpose() / sym[(0, 0)],
                e1_a * e1_a.transpose() * sym[(0, 0)],
            )
        } else if self.chord_release {
            // Only the in-plane load perpendicular to the chord: K = n n^T / (n^T C_P n).
            let chord_dir = (c + (e1_a * b)) - (c + (e1 * b));
            let Some(e) = chord_dir.try_normalize(1e-12 * b) else {
                return Err(StraightReason::BadBeam);
            };
            let m = e1.cross(&e2);
            let n = m.cross(&e);
            let (n_p, n_a) = (frame.transpose() * n, frame_a.transpose() * n);
            let (c_p, c_a) = (
                (n_p.transpose() * sym * n_p)[0],
                (n_a.transpose() * sym * n_a)[0],
            );
            if !(c_p > 0.0 && c_a > 0.0 && c_p.is_finite() && c_a.is_finite()) {
                return Err(StraightReason::BadBeam);
            }
            (n * n.transpose() / c_p, n * n.transpose() * c_a)
        } else {
            let Some(k2) = sym
                .try_inverse()
                .filter(|k| k[(0, 0)] > 0.0 && k.determinant() >= 0.0)
            else {
                return Err(StraightReason::BadBeam);
            };
            (
                frame * k2 * frame.transpose(),
                frame_a * sym * frame_a.transpose(),
            )
        };
        Ok(BeamReport {
            kind: BeamKind::Circular,
            straight_reason: StraightReason::Regular,
            chord,
            radius: b,
            span,
            centre: c,
            stiffness,
            release_compliance: release,
        })
    }
}

/// World-frame stiffness at P \[N/m\] of a straight bending-only cantilever clamped at the
/// anchor, rectangular section `width x depth` (`I = depth width^3 / 12`), along `axis`;
/// `None` if the beam kernel rejects the geometry.
fn straight_stiffness(
    material: &Material,
    width: Real,
    depth: Real,
    length: Real,
    axis: &UnitVec3,
) -> Option<Mat3> {
    let area = width * depth;
    let params = StraightBeamParameters {
        length,
        section: Section::General {
            area,
            second_moment: depth * width * width * width / 12.0,
            shear_area: 2.0 / 3.0 * area,
        },
        material: *material,
        shear: false,
        axial: false,
    };
    StraightBeam::new(&params)
        .ok()
        .map(|b| b.end_stiffness(axis))
}

/// Physical P-end compliance \[m/N\] in (e1 = e_r, e2 = e_theta towards the clamp), i.e. the
/// displacement per force along +e1, +e2 (the beam kernel's work-conjugate compliance,
/// whose basis (-e_r, -e_theta) gives the same matrix), of a circular cantilever of outer
/// radius `b`, width `width`, out-of-plane depth `depth` and span `span`, the tangential
/// load on the outer fibre; `None` if the kernel rejects the geometry.
fn curved_compliance(
    material: &Material,
    model: CurvedModel,
    b: Real,
    width: Real,
    depth: Real,
    span: Real,
) -> Option<Mat2> {
    let mut params = CurvedBeamParameters::new(b - 0.5 * width, width, span, depth, *material);
    params.model = model;
    CurvedBeam::new(&params)
        .ok()
        .map(|beam| beam.conjugate_compliance())
        .filter(|c| c.iter().all(|x| x.is_finite()))
}
