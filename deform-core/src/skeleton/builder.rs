//! [`SkeletonBuilder`]: validates the parameters once, then builds one skeleton per contact
//! (admissible anchors, one beam per anchor, the split, the anchor gains) without allocating.

use super::arc::{self, Chord};
use super::stiffness::BeamSection;
use super::{
    AnchorRule, BeamKind, BeamReport, Distribution, Skeleton, SkeletonBuildError,
    SkeletonFormError, SkeletonParameters, StraightReason, distribute, plane, section,
};
use crate::beam::{Material, Plane};
use crate::math::{Mat3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::{ElasticObject, SectionWorkspace};

/// The contact geometry a skeleton is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkeletonInput {
    /// Contact point P on the rest surface \[m\].
    pub point: Point3,
    /// Outward normal at P.
    pub normal: UnitVec3,
    /// Unit direction of the force the tool applies to the object (`-normal` without friction).
    pub direction: UnitVec3,
    /// Equivalent contact radius `a_c` \[m\].
    pub radius: Real,
}

/// Builds skeletons for one object and one anchor count; owns every scratch buffer, so
/// [`SkeletonBuilder::build`] allocates nothing.
///
/// # Example
///
/// The convex ellipsoid (60 x 60 x 40 mm, top at z = 0.080 m) pressed at its top: straight
/// beams only, the beam forces sum to the unit force.
///
/// ```
/// use deform_core::anchors::{AnchorParameters, AnchorSet};
/// use deform_core::math::{Point3, UnitVec3, Vec3};
/// use deform_core::mesh::generators;
/// use deform_core::skeleton::{BeamKind, Skeleton, SkeletonBuilder, SkeletonInput, SkeletonParameters};
///
/// let solid = generators::ellipsoid(&Default::default()).unwrap();
/// let anchors = AnchorSet::select(&solid, &AnchorParameters::default()).unwrap();
/// let pos: Vec<Point3> = anchors.as_slice().iter().map(|a| a.position).collect();
/// let nor: Vec<UnitVec3> = anchors.as_slice().iter().map(|a| a.normal).collect();
/// let mut builder = SkeletonBuilder::new(&solid, pos.len(), &SkeletonParameters::default()).unwrap();
/// let mut skeleton = Skeleton::new(pos.len());
/// let input = SkeletonInput {
///     point: Point3::new(0.0, 0.0, 0.080),
///     normal: UnitVec3::new_normalize(Vec3::z()),
///     direction: UnitVec3::new_normalize(-Vec3::z()),
///     radius: 0.003,
/// };
/// builder.build(&solid, &pos, &nor, &input, &mut skeleton).unwrap();
/// assert!(skeleton.beams().iter().all(|b| b.kind != BeamKind::Circular));
/// let sum: Vec3 = skeleton.force_gains().iter().sum();
/// assert!((sum + Vec3::z()).norm() < 1e-12);
/// // Degenerate case: a contact point off the surface is refused.
/// let off = SkeletonInput { point: Point3::new(0.0, 0.0, 0.1), ..input };
/// assert!(builder.build(&solid, &pos, &nor, &off, &mut skeleton).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct SkeletonBuilder {
    params: SkeletonParameters,
    beams: BeamSection,
    thin_axes: [usize; 3],
    anchor_count: usize,
    wall: Real,
    l_min_fixed: Real,
    half_span: Real,
    surface_tolerance: Real,
    section: SectionWorkspace,
    stiffness: Vec<Mat3>,
    forces: Vec<Vec3>,
    index: Vec<usize>,
}

impl SkeletonBuilder {
    /// Validates the parameters and sizes every buffer for `anchor_count` anchors on `object`.
    ///
    /// # Errors
    ///
    /// [`SkeletonBuildError`] for a parameter out of range, no anchors, or an object without a
    /// positive wall thickness.
    pub fn new(
        object: &ElasticObject,
        anchor_count: usize,
        params: &SkeletonParameters,
    ) -> Result<Self, SkeletonBuildError> {
        let p = params;
        let bad = SkeletonBuildError::BadParameter;
        if !(p.youngs_modulus.is_finite() && p.youngs_modulus > 0.0) {
            return Err(bad("youngs_modulus"));
        }
        let material = Material::new(p.youngs_modulus, p.poisson_ratio, Plane::Stress)
            .map_err(|_| bad("poisson_ratio"))?;
        if !(p.epsilon.is_finite() && p.epsilon >= 0.0) {
            return Err(bad("epsilon"));
        }
        if !(p.width_fraction > 0.0 && p.width_fraction < 1.0) {
            return Err(bad("width_fraction"));
        }
        if !(p.flat_ratio.is_finite() && p.flat_ratio > 1.0) {
            return Err(bad("flat_ratio"));
        }
        if !(p.min_length_fraction.is_finite() && p.min_length_fraction >= 0.0) {
            return Err(bad("min_length_fraction"));
        }
        if !(p.curvature_span_edges.is_finite() && p.curvature_span_edges > 0.0) {
            return Err(bad("curvature_span_edges"));
        }
        if let AnchorRule::DepthShare { gamma } = p.anchor_rule
            && !(0.0..=1.0).contains(&gamma)
        {
            return Err(bad("gamma"));
        }
        if anchor_count == 0 {
            return Err(SkeletonBuildError::NoAnchors);
        }
        let t_min = object.min_wall_thickness();
        if !(t_min.is_finite() && t_min > 0.0) {
            return Err(SkeletonBuildError::BadWallThickness);
        }
        let width = p.width_fraction * t_min;
        let edge = object.mean_edge_length();
        let (lo, hi) = object.bbox();
        let extent = hi - lo;
        let mut thin_axes = [0, 1, 2];
        thin_axes.sort_by(|&a, &b| extent[a].total_cmp(&extent[b]));
        Ok(Self {
            params: *p,
            beams: BeamSection::new(p, material, width),
            thin_axes,
            anchor_count,
            wall: t_min,
            l_min_fixed: p.min_length_fraction * object.bbox_diagonal(),
            half_span: p.curvature_span_edges * edge,
            surface_tolerance: 0.5 * edge.max(1e-9),
            section: object.section_workspace(),
            stiffness: vec![Mat3::zeros(); anchor_count],
            forces: vec![Vec3::zeros(); anchor_count],
            index: Vec::with_capacity(anchor_count),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn parameters(&self) -> &SkeletonParameters {
        &self.params
    }

    /// Beam width `w` \[m\] (also the out-of-plane depth `h_z`).
    #[must_use]
    pub fn beam_width(&self) -> Real {
        self.beams.width
    }

    /// `L_min` for a contact of equivalent radius `radius` \[m\].
    #[must_use]
    pub fn min_length(&self, radius: Real) -> Real {
        (3.0 * radius).max(self.l_min_fixed)
    }

    /// Builds the skeleton of one contact into `out` (see the module docs). Allocation-free.
    ///
    /// `anchor_positions` are the anchors' current positions (rest plus the displacement of
    /// earlier regions, docs/model.md §3.8), `anchor_normals` their rest outward normals.
    ///
    /// # Errors
    ///
    /// [`SkeletonFormError`]; `out` is cleared (zero gains) on error.
    pub fn build(
        &mut self,
        object: &ElasticObject,
        anchor_positions: &[Point3],
        anchor_normals: &[UnitVec3],
        input: &SkeletonInput,
        out: &mut Skeleton,
    ) -> Result<(), SkeletonFormError> {
        crate::physics::count_region_build();
        out.clear();
        let n = self.anchor_count;
        if anchor_positions.len() != n || anchor_normals.len() != n || out.beams.len() != n {
            return Err(SkeletonFormError::AnchorCount {
                expected: n,
                got: anchor_positions.len(),
            });
        }
        let finite = input.point.coords.iter().all(|x| x.is_finite())
            && input.normal.iter().all(|x| x.is_finite())
            && input.direction.iter().all(|x| x.is_finite())
            && input.radius.is_finite()
            && input.radius >= 0.0
            && anchor_positions
                .iter()
                .all(|a| a.coords.iter().all(|x| x.is_finite()));
        if !finite || (input.direction.norm() - 1.0).abs() > 1e-6 {
            return Err(SkeletonFormError::NonFinite);
        }
        let distance = object.signed_distance(&input.point);
        if distance.is_nan() || distance.abs() > self.surface_tolerance {
            return Err(SkeletonFormError::ContactOffSurface {
                distance,
                tolerance: self.surface_tolerance,
            });
        }
        let l_min = self.min_length(input.radius);
        self.index.clear();
        for (j, a) in anchor_positions.iter().enumerate() {
            if (a - input.point).norm() >= l_min {
                self.index.push(j);
            }
        }
        if self.index.is_empty() {
            return Err(SkeletonFormError::NoAdmissibleAnchor { l_min });
        }
        // Anchors whose beam is not built (a straight one with straight beams off) keep kind
        // `None` and leave the split.
        let mut m = 0;
        for k in 0..self.index.len() {
            let j = self.index[k];
            let Some(beam) = self.beam(object, &anchor_positions[j], &anchor_normals[j], input)
            else {
                continue;
            };
            self.stiffness[m] = beam.stiffness;
            self.index[m] = j;
            out.beams[j] = beam;
            m += 1;
        }
        self.index.truncate(m);
        if m == 0 {
            return Err(SkeletonFormError::NoBeam);
        }
        let f = input.direction.into_inner();
        let report = match self.params.distribution {
            Distribution::Compatible => {
                distribute::compatible_split(&self.stiffness[..m], &f, &mut self.forces[..m])
            }
            Distribution::PaperRatio => {
                distribute::ratio_split(&self.stiffness[..m], &f, &f, &mut self.forces[..m])
            }
        };
        for k in 0..m {
            let j = self.index[k];
            let g = self.forces[k];
            out.force_gain[j] = g;
            out.displacement_gain[j] = match self.params.anchor_rule {
                AnchorRule::DepthShare { gamma } => distribute::depth_share_gain(&g, gamma),
                AnchorRule::ReleasedEnd => out.beams[j].release_compliance * g,
            };
        }
        let all_finite = out
            .force_gain
            .iter()
            .chain(out.displacement_gain.iter())
            .all(|g| g.iter().all(|x| x.is_finite()));
        if !all_finite {
            out.clear();
            return Err(SkeletonFormError::NonFinite);
        }
        out.point = input.point;
        out.direction = f;
        out.report = report;
        out.rule = self.params.anchor_rule;
        out.valid = true;
        Ok(())
    }

    /// One anchor's beam (module docs, the table): straight if P-A lies inside the object,
    /// else a circular beam in the first plane that holds an arc, else straight; `None` where
    /// that would be a straight beam and straight beams are off (nothing is built).
    fn beam(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        anchor_normal: &UnitVec3,
        input: &SkeletonInput,
    ) -> Option<BeamReport> {
        let p = input.point;
        let inside = object.segment_inside(&p, anchor);
        if inside && !self.params.straight_beams {
            return None;
        }
        let beam = self.beam_of_kind(object, anchor, anchor_normal, input, inside);
        (beam.kind != BeamKind::Straight || self.params.straight_beams).then_some(beam)
    }

    /// [`Self::beam`] once it is known whether P-A lies `inside` the object.
    fn beam_of_kind(
        &mut self,
        object: &ElasticObject,
        anchor: &Point3,
        anchor_normal: &UnitVec3,
        input: &SkeletonInput,
        inside: bool,
    ) -> BeamReport {
        let p = input.point;
        let chord_vec = anchor - p;
        let length = chord_vec.norm();
        let e = chord_vec / length;
        if inside {
            return self.beams.straight(length, &e, StraightReason::Regular);
        }
        if !self.params.circular_beams {
            return self.beams.straight(length, &e, StraightReason::CircularOff);
        }
        // The beam plane through P, A and F (fallbacks: n_P, n_A, the bbox axes).
        let Some(m) = plane::beam_plane(
            &e,
            &input.direction,
            &input.normal,
            anchor_normal,
            &self.thin_axes,
        ) else {
            return self.beams.straight(length, &e, StraightReason::NoPlane);
        };
        let chord = Chord {
            p,
            anchor: *anchor,
            e,
            length,
        };
        // The radius b comes from the section by the plane through F [paper]; the rotated
        // planes keep it (they only search for a path through material) [our choice].
        let paper = section::paper_section(
            object,
            &mut self.section,
            &chord,
            &m,
            &self.params,
            self.half_span,
        );
        let mut reason = match paper.radius {
            Err(r) if !self.params.mid_wall_arc => r,
            _ => StraightReason::NoArc,
        };
        // The plane through F first; then (arc_plane_search) the planes rotated about P-A by
        // +-k pi/8, k = 1..4, nearest first; of a mirror pair that both hold an arc the
        // shorter arc wins, so that mirror-symmetric contacts get mirror-symmetric beams.
        for turns in plane::turn_groups(self.params.arc_plane_search) {
            let mut best: Option<BeamReport> = None;
            for &turn in turns {
                let mk = plane::rotated(&m, &e, turn);
                // The plane through F reuses its section's path midpoint.
                let mid = if turn == 0 {
                    MidPoint::Known(paper.mid)
                } else {
                    MidPoint::FromSection
                };
                match self.arc_or_mid_wall(
                    object,
                    &chord,
                    anchor_normal,
                    input,
                    &mk,
                    paper.radius,
                    mid,
                ) {
                    Ok(beam) => {
                        if best.is_none_or(|b| beam.radius * beam.span < b.radius * b.span) {
                            best = Some(beam);
                        }
                    }
                    Err(StraightReason::BadBeam) => reason = StraightReason::BadBeam,
                    Err(_) => {}
                }
            }
            if let Some(beam) = best {
                return beam;
            }
        }
        self.beams.straight(length, &e, reason)
    }

    /// In the plane with unit normal `m`: the circle of the paper's radius (if `paper_b` is
    /// one), else (mid_wall_arc) the mid-wall circle from the path midpoint `mid`; or why
    /// neither fits.
    #[allow(clippy::too_many_arguments)]
    fn arc_or_mid_wall(
        &mut self,
        object: &ElasticObject,
        chord: &Chord,
        anchor_normal: &UnitVec3,
        input: &SkeletonInput,
        m: &UnitVec3,
        paper_b: Result<Real, StraightReason>,
        mid: MidPoint,
    ) -> Result<BeamReport, StraightReason> {
        let mut reason = StraightReason::NoArc;
        if let Ok(b) = paper_b {
            let normals = (&input.normal, anchor_normal);
            let beam = arc::paper_arc(object, chord, normals, m, b, self.beams.width)
                .and_then(|arc| self.beams.circular(chord.length, &arc));
            match beam {
                Ok(beam) => return Ok(beam),
                Err(StraightReason::NoArc) => {}
                Err(r) => reason = r,
            }
        }
        if self.params.mid_wall_arc {
            let mid_outer = match mid {
                MidPoint::Known(mid) => mid,
                MidPoint::FromSection => {
                    section::plane_midpoint(object, &mut self.section, chord, m)
                }
            };
            let Some(mid_outer) = mid_outer else {
                return Err(StraightReason::NoArc);
            };
            let width = self.beams.width;
            let arc = arc::mid_wall_arc(
                object,
                chord,
                m,
                &mid_outer,
                self.wall,
                width,
                self.params.flat_ratio,
            )?;
            return self.beams.circular(chord.length, &arc);
        }
        Err(reason)
    }
}

/// Where the mid-wall circle of a plane takes its section path midpoint from.
#[derive(Debug, Clone, Copy)]
enum MidPoint {
    /// Already known: the plane through F, whose section gave the paper's radius.
    Known(Option<Point3>),
    /// A rotated plane: cut its own section (only when its paper arc failed).
    FromSection,
}
