//! Closest points and crossings between points, segments and triangles: the exact primitives
//! under the contact detection's bounding-volume hierarchy ([`super::bvh`]).
//!
//! # Model
//!
//! ```text
//! point-triangle     q = argmin_{x in T} |x - p|, with its barycentric coordinates (u, v, w)
//!                    (Voronoi regions of the vertices, edges and face, Ericson §5.1.5)
//! segment-segment    (s, t) = argmin |a0 + s (a1 - a0) - b0 - t (b1 - b0)|, s, t in [0, 1]
//!                    (Ericson §5.1.9; a degenerate segment is a point)
//! segment-triangle   0 if the segment crosses the triangle (Möller-Trumbore), else the least
//!                    of: both end points against the triangle, the segment against each edge
//!                    (the minimum of a convex distance over a segment and a triangle that do
//!                    not meet lies on the boundary of one of them)
//! segment crossing   a0 + t (a1 - a0) on T, t in [0, 1] (Möller-Trumbore; parallel: none)
//! ```
//!
//! Degenerate triangles (zero area) give a point of their edges or vertices, never NaN, as long
//! as the inputs are finite. Units: metres.
//!
//! # Reference
//!
//! C. Ericson, *Real-Time Collision Detection* (2005), §5.1.5 and §5.1.9; T. Möller and
//! B. Trumbore, "Fast, minimum storage ray/triangle intersection", J. Graphics Tools 2 (1997).

use crate::math::{Point3, Real};

/// Closest point to `p` on the triangle `(a, b, c)` (Ericson §5.1.5; degenerate triangles give a
/// point of the triangle's edges or vertices).
///
/// # Example
///
/// ```
/// use deform_core::contact::closest_point_on_triangle;
/// use deform_core::math::Point3;
/// let (a, b, c) = (Point3::origin(), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0));
/// let q = closest_point_on_triangle(&Point3::new(0.25, 0.25, 3.0), &a, &b, &c);
/// assert_eq!(q, Point3::new(0.25, 0.25, 0.0));
/// assert_eq!(closest_point_on_triangle(&Point3::new(-1.0, -1.0, 0.0), &a, &b, &c), a);
/// ```
#[must_use]
pub fn closest_point_on_triangle(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> Point3 {
    closest_point_barycentric(p, a, b, c).0
}

/// [`closest_point_on_triangle`] with the barycentric coordinates `[wa, wb, wc]` of the point
/// (non-negative, summing to 1; a zero marks the edge or vertex the point lies on).
#[must_use]
pub(crate) fn closest_point_barycentric(
    p: &Point3,
    a: &Point3,
    b: &Point3,
    c: &Point3,
) -> (Point3, [Real; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let den = d1 - d3;
        let v = if den > 0.0 { d1 / den } else { 0.0 };
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let den = d2 - d6;
        let w = if den > 0.0 { d2 / den } else { 0.0 };
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let den = (d4 - d3) + (d5 - d6);
        let w = if den > 0.0 { (d4 - d3) / den } else { 0.0 };
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let sum = va + vb + vc;
    if sum.is_nan() || sum <= 0.0 {
        return (*a, [1.0, 0.0, 0.0]);
    }
    let v = vb / sum;
    let w = vc / sum;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// Closest points of the segments `p0 p1` and `q0 q1`: `(s, t)` with the points
/// `p0 + s (p1 - p0)` and `q0 + t (q1 - q0)` (Ericson §5.1.9).
#[must_use]
pub(crate) fn closest_segment_segment(
    p0: &Point3,
    p1: &Point3,
    q0: &Point3,
    q1: &Point3,
) -> (Real, Real) {
    const EPS: Real = 1e-300;
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    if a <= EPS && e <= EPS {
        return (0.0, 0.0);
    }
    if a <= EPS {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= EPS {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > 0.0 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Where the segment `a0 a1` crosses the triangle `(a, b, c)`: `(t, [wa, wb, wc])` with the
/// crossing `a0 + t (a1 - a0)`, `t` in `[0, 1]`; `None` if it does not (or runs parallel to it).
#[must_use]
pub(crate) fn segment_crosses_triangle(
    a0: &Point3,
    a1: &Point3,
    a: &Point3,
    b: &Point3,
    c: &Point3,
) -> Option<(Real, [Real; 3])> {
    let dir = a1 - a0;
    let e1 = b - a;
    let e2 = c - a;
    let h = dir.cross(&e2);
    let det = e1.dot(&h);
    let scale = e1.norm() * e2.norm() * dir.norm();
    if det.is_nan() || det.abs() <= 1e-14 * scale {
        return None;
    }
    let inv = 1.0 / det;
    let s = a0 - a;
    let u = inv * s.dot(&h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(&e1);
    let v = inv * dir.dot(&q);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = inv * e2.dot(&q);
    if (0.0..=1.0).contains(&t) {
        Some((t, [1.0 - u - v, u, v]))
    } else {
        None
    }
}

/// The closest points of the segment `a0 a1` and the triangle `(a, b, c)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SegmentTriangle {
    /// The point of the triangle \[m\].
    pub(crate) point: Point3,
    /// Its barycentric coordinates.
    pub(crate) weights: [Real; 3],
    /// The point of the segment \[m\].
    pub(crate) core: Point3,
    /// Their distance squared \[m^2\] (0 when the segment crosses the triangle).
    pub(crate) distance_squared: Real,
}

/// Closest points of the segment `a0 a1` (a point when `a0 == a1`) and the triangle
/// `(a, b, c)` (module docs).
#[must_use]
pub(crate) fn closest_segment_triangle(
    a0: &Point3,
    a1: &Point3,
    a: &Point3,
    b: &Point3,
    c: &Point3,
) -> SegmentTriangle {
    let point_case = |p: &Point3| {
        let (q, w) = closest_point_barycentric(p, a, b, c);
        SegmentTriangle {
            point: q,
            weights: w,
            core: *p,
            distance_squared: (q - p).norm_squared(),
        }
    };
    let mut best = point_case(a0);
    if a0 == a1 {
        return best;
    }
    if let Some((t, w)) = segment_crosses_triangle(a0, a1, a, b, c) {
        let x = a0 + (a1 - a0) * t;
        return SegmentTriangle {
            point: x,
            weights: w,
            core: x,
            distance_squared: 0.0,
        };
    }
    let end = point_case(a1);
    if end.distance_squared < best.distance_squared {
        best = end;
    }
    let corners = [a, b, c];
    for k in 0..3 {
        let (e0, e1) = (corners[k], corners[(k + 1) % 3]);
        let (s, t) = closest_segment_segment(a0, a1, e0, e1);
        let on_seg = a0 + (a1 - a0) * s;
        let on_edge = e0 + (e1 - e0) * t;
        let d2 = (on_seg - on_edge).norm_squared();
        if d2 < best.distance_squared {
            let mut w = [0.0; 3];
            w[k] = 1.0 - t;
            w[(k + 1) % 3] = t;
            best = SegmentTriangle {
                point: on_edge,
                weights: w,
                core: on_seg,
                distance_squared: d2,
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_through_a_triangle_is_at_distance_zero() {
        let (a, b, c) = (
            Point3::origin(),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        );
        let r = closest_segment_triangle(
            &Point3::new(0.2, 0.2, 1.0),
            &Point3::new(0.2, 0.2, -1.0),
            &a,
            &b,
            &c,
        );
        assert_eq!(r.distance_squared, 0.0);
        assert!((r.point - Point3::new(0.2, 0.2, 0.0)).norm() < 1e-15);
        // Parallel above the face: the end points decide.
        let r = closest_segment_triangle(
            &Point3::new(0.1, 0.1, 0.5),
            &Point3::new(0.3, 0.1, 0.5),
            &a,
            &b,
            &c,
        );
        assert!((r.distance_squared - 0.25).abs() < 1e-15);
        // Across an edge, outside: the segment-edge pair decides.
        let r = closest_segment_triangle(
            &Point3::new(0.5, -1.0, 0.3),
            &Point3::new(0.5, 1.0, 0.3),
            &Point3::new(0.0, 0.0, 0.0),
            &Point3::new(1.0, 0.0, 0.0),
            &Point3::new(0.5, 0.0, -1.0),
        );
        assert!((r.distance_squared - 0.09).abs() < 1e-15);
    }
}
