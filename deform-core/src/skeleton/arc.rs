//! Arc geometry of a circular beam in one plane: the circle of the paper's radius `b` and the
//! mid-wall circle through P, M and A, each accepted only if its mid fibre runs through
//! material (module docs, rows `centre`, `arc` and `mid-wall circle`).

use super::StraightReason;
use crate::math::{Point3, Real, UnitVec3, Vec3};
use crate::mesh::ElasticObject;

/// Interior points of an arc whose mid fibre must lie inside the object (at k/(n+1) of the
/// span, k = 1..n) for the arc to count as running through material.
const ARC_SAMPLES: u8 = 7;

/// The chord P-A of one beam.
#[derive(Debug, Clone, Copy)]
pub(super) struct Chord {
    /// The contact point P \[m\].
    pub(super) p: Point3,
    /// The anchor A \[m\].
    pub(super) anchor: Point3,
    /// Unit direction `(A - P)/L`.
    pub(super) e: Vec3,
    /// Length `L = |A - P|` \[m\].
    pub(super) length: Real,
}

/// One arc from P (at angle 0) to A (at angle `span`), outer fibre through both.
#[derive(Debug, Clone, Copy)]
pub(super) struct Arc {
    /// Centre `C` \[m\].
    pub(super) centre: Point3,
    /// Radial unit vector at P, `(P - C)/b`.
    pub(super) e1: Vec3,
    /// Unit tangent at P towards A along the arc.
    pub(super) e2: Vec3,
    /// Outer radius `b` \[m\].
    pub(super) radius: Real,
    /// Span `alpha` \[rad\], in (0, 2 pi).
    pub(super) span: Real,
}

/// Whether the mid fibre (radius `b - width/2`) of the arc with centre `c`, frame (`e1`, `e2`)
/// and `span` is inside the object at `ARC_SAMPLES` interior points.
fn arc_inside(
    object: &ElasticObject,
    c: &Point3,
    e1: &Vec3,
    e2: &Vec3,
    b: Real,
    span: Real,
    width: Real,
) -> bool {
    let r_mid = b - 0.5 * width;
    (1..=ARC_SAMPLES).all(|k| {
        let th = span * Real::from(k) / Real::from(ARC_SAMPLES + 1);
        object.contains(&(c + (e1 * th.cos() + e2 * th.sin()) * r_mid))
    })
}

/// The arc of outer radius `b` from P to A in the plane with unit normal `m`: the centre on
/// the bisector of P-A opposite the mean outward normal `n_P + n_A` first, the minor arc
/// before the major one; `BadBeam` if `width >= b`, `NoArc` if none runs through material.
pub(super) fn paper_arc(
    object: &ElasticObject,
    chord: &Chord,
    normals: (&UnitVec3, &UnitVec3),
    m: &UnitVec3,
    b: Real,
    width: Real,
) -> Result<Arc, StraightReason> {
    let (p, anchor, e) = (chord.p, chord.anchor, chord.e);
    let chord_vec = e * chord.length;
    if width >= b {
        return Err(StraightReason::BadBeam);
    }
    // Centre candidates: opposite the mean outward normal first.
    let q = m.cross(&e).normalize();
    let mean_n = normals.0.into_inner() + normals.1.into_inner();
    let h = (b * b - 0.25 * chord.length * chord.length).max(0.0).sqrt();
    let mid = p + chord_vec * 0.5;
    let first_sign = if q.dot(&mean_n) > 0.0 { -1.0 } else { 1.0 };
    let minor = 2.0 * (0.5 * chord.length / b).min(1.0).asin();
    for sign in [first_sign, -first_sign] {
        let c = mid + q * (sign * h);
        let e1 = (p - c) / b;
        // e2: in-plane unit tangent at P with A at +minor.
        let mut t = m.cross(&e1);
        if (anchor - c).dot(&t) < 0.0 {
            t = -t;
        }
        for (span, e2) in [(minor, t), (std::f64::consts::TAU - minor, -t)] {
            if arc_inside(object, &c, &e1, &e2, b, span, width) {
                return Ok(Arc {
                    centre: c,
                    e1,
                    e2,
                    radius: b,
                    span,
                });
            }
        }
    }
    Err(StraightReason::NoArc)
}

/// The arc through P, the mid-wall point `M = M_o - (wall/2) n_o` and A in the plane with unit
/// normal `m`, where `mid_outer` is `M_o`, the midpoint of the section path from P to A
/// ([`loop_midpoint`](super::section::loop_midpoint)); `NoArc` if M is outside the object, the
/// circle is degenerate, thinner than `width` or flatter than `flat_ratio L`, or the arc leaves
/// the material.
pub(super) fn mid_wall_arc(
    object: &ElasticObject,
    chord: &Chord,
    m: &UnitVec3,
    mid_outer: &Point3,
    wall: Real,
    width: Real,
    flat_ratio: Real,
) -> Result<Arc, StraightReason> {
    let (p, anchor) = (chord.p, &chord.anchor);
    // Inward in-plane direction at the path midpoint: towards the material.
    let sp = object.closest_point(mid_outer);
    let n = sp.normal.into_inner() - m.into_inner() * sp.normal.dot(m);
    let Some(n) = n.try_normalize(1e-9) else {
        return Err(StraightReason::NoArc);
    };
    let mw = mid_outer - n * (0.5 * wall);
    if !object.contains(&mw) {
        return Err(StraightReason::NoArc);
    }
    // Circumcircle of P, M, A (all in the plane).
    let (u, v) = (mw - p, anchor - p);
    let uxv = u.cross(&v);
    let denom = 2.0 * uxv.norm_squared();
    if denom.is_nan() || denom <= 0.0 {
        return Err(StraightReason::NoArc);
    }
    let c = p + (uxv.cross(&u) * v.norm_squared() + v.cross(&uxv) * u.norm_squared()) / denom;
    let b = (p - c).norm();
    if !(b.is_finite() && b > width) || b > flat_ratio * chord.length {
        return Err(StraightReason::NoArc);
    }
    let e1 = (p - c) / b;
    let mut t = m.cross(&e1);
    let angle = |x: &Point3, t: &Vec3| {
        let d = x - c;
        let a = d.dot(t).atan2(d.dot(&e1));
        if a < 0.0 {
            a + std::f64::consts::TAU
        } else {
            a
        }
    };
    let (mut th_m, mut th_a) = (angle(&mw, &t), angle(anchor, &t));
    if th_m > th_a {
        t = -t;
        th_m = angle(&mw, &t);
        th_a = angle(anchor, &t);
    }
    if !(th_m < th_a && th_a > 0.0) {
        return Err(StraightReason::NoArc);
    }
    if !arc_inside(object, &c, &e1, &t, b, th_a, width) {
        return Err(StraightReason::NoArc);
    }
    Ok(Arc {
        centre: c,
        e1,
        e2: t,
        radius: b,
        span: th_a,
    })
}
