//! The cross-section by a beam plane: the section curvature at P and A that gives the paper's
//! outer radius `b = 1/|rho_min| + epsilon`, and the midpoint of the section path from P to A
//! that the mid-wall circle starts from (module docs, rows `section` and `radius`).

use super::arc::Chord;
use super::{SkeletonParameters, StraightReason};
use crate::math::{Point3, Real, UnitVec3};
use crate::mesh::{ElasticObject, Section, SectionWorkspace};

/// What the section by the plane through F gives.
#[derive(Debug, Clone, Copy)]
pub(super) struct PaperSection {
    /// The paper's outer radius `b` \[m\], or why the beam is straight (`Flat`).
    pub(super) radius: Result<Real, StraightReason>,
    /// The section path midpoint `M_o` for the mid-wall circle ([`loop_midpoint`]); `None`
    /// when the mid-wall circle is off or the section has no such path.
    pub(super) mid: Option<Point3>,
}

/// The section of `object` by the plane through P with unit normal `m`: the outer radius
/// `b = 1/min(|rho_P|, |rho_A|) + epsilon` (curvatures of the loops nearest P and A, three-point
/// circle over `+-half_span`; `b < L/2` becomes `L/2 + epsilon`; zero curvature or
/// `b > flat_ratio L` is `Flat`), and, if `params.mid_wall_arc`, the path midpoint.
pub(super) fn paper_section(
    object: &ElasticObject,
    workspace: &mut SectionWorkspace,
    chord: &Chord,
    m: &UnitVec3,
    params: &SkeletonParameters,
    half_span: Real,
) -> PaperSection {
    let (p, anchor) = (chord.p, &chord.anchor);
    // Section curvature at P and at A.
    let (rho_p, rho_a, mid) = {
        let section = object.section(&p, m, workspace);
        let mut near_p: Option<&[Point3]> = None;
        let mut near_a: Option<&[Point3]> = None;
        let (mut dp, mut da) = (Real::INFINITY, Real::INFINITY);
        for l in section.loops() {
            let pts = section.points(l);
            for q in pts {
                let x = (q - p).norm_squared();
                if x < dp {
                    dp = x;
                    near_p = Some(pts);
                }
                let y = (q - anchor).norm_squared();
                if y < da {
                    da = y;
                    near_a = Some(pts);
                }
            }
        }
        let mid = if params.mid_wall_arc {
            loop_midpoint(&section, &p, anchor)
        } else {
            None
        };
        let rp = near_p.and_then(|pts| object.section_curvature_at(pts, &p, half_span));
        let ra = near_a.and_then(|pts| object.section_curvature_at(pts, anchor, half_span));
        (rp, ra, mid)
    };
    PaperSection {
        radius: paper_radius(rho_p, rho_a, chord.length, params),
        mid,
    }
}

/// `b = 1/|rho_min| + epsilon` from the section curvatures at P and A (either may be missing).
fn paper_radius(
    rho_p: Option<Real>,
    rho_a: Option<Real>,
    chord: Real,
    params: &SkeletonParameters,
) -> Result<Real, StraightReason> {
    let rho_min = match (rho_p, rho_a) {
        (Some(a), Some(b)) => a.abs().min(b.abs()),
        (Some(a), None) | (None, Some(a)) => a.abs(),
        (None, None) => 0.0,
    };
    if rho_min.is_nan() || rho_min <= 0.0 || !rho_min.is_finite() {
        return Err(StraightReason::Flat);
    }
    let eps = params.epsilon;
    let mut b = 1.0 / rho_min + eps;
    if b > params.flat_ratio * chord {
        return Err(StraightReason::Flat);
    }
    if b < 0.5 * chord + eps.max(1e-12) {
        b = 0.5 * chord + eps.max(1e-9 * chord);
    }
    Ok(b)
}

/// The midpoint `M_o` of the section by the plane through P with unit normal `m` (a fresh
/// section, for the rotated planes).
pub(super) fn plane_midpoint(
    object: &ElasticObject,
    workspace: &mut SectionWorkspace,
    chord: &Chord,
    m: &UnitVec3,
) -> Option<Point3> {
    loop_midpoint(
        &object.section(&chord.p, m, workspace),
        &chord.p,
        &chord.anchor,
    )
}

/// The point halfway (by arc length) along the shorter path of the section loop through
/// P from P to the loop point nearest `anchor` (in `section`), or `None` if there is none.
pub(super) fn loop_midpoint(section: &Section<'_>, p: &Point3, anchor: &Point3) -> Option<Point3> {
    let mut best: Option<(&[Point3], usize)> = None;
    let mut dp = Real::INFINITY;
    for l in section.loops() {
        let pts = section.points(l);
        for (i, q) in pts.iter().enumerate() {
            let x = (q - p).norm_squared();
            if x < dp {
                dp = x;
                best = Some((pts, i));
            }
        }
    }
    let (pts, ip) = best?;
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let ia = (0..n).min_by(|&i, &j| {
        (pts[i] - anchor)
            .norm_squared()
            .total_cmp(&(pts[j] - anchor).norm_squared())
    })?;
    if ia == ip {
        return None;
    }
    // Forward path length ip -> ia and the loop perimeter.
    let seg = |i: usize| (pts[(i + 1) % n] - pts[i]).norm();
    let (mut forward, mut total) = (0.0, 0.0);
    for i in 0..n {
        let s = seg(i);
        total += s;
        if (i + n - ip) % n < (ia + n - ip) % n {
            forward += s;
        }
    }
    let backward = total - forward;
    let (step_forward, half) = if forward <= backward {
        (true, 0.5 * forward)
    } else {
        (false, 0.5 * backward)
    };
    let mut walked = 0.0;
    let mut i = ip;
    for _ in 0..n {
        let j = if step_forward {
            (i + 1) % n
        } else {
            (i + n - 1) % n
        };
        let s = (pts[j] - pts[i]).norm();
        if walked + s >= half {
            let t = if s > 0.0 { (half - walked) / s } else { 0.0 };
            return Some(pts[i] + (pts[j] - pts[i]) * t);
        }
        walked += s;
        i = j;
    }
    None
}
