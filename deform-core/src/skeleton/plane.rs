//! Beam planes: the plane through P, A and F with its fallbacks, and the rotated planes of the
//! arc-plane search (module docs, rows `plane` and `planes`).

use crate::math::{Real, UnitVec3, Vec3};

/// The rotations tried, in steps of pi/8 about P-A, grouped as they are compared: the plane
/// through F alone, then the mirror pairs (+k, -k) nearest first, then the perpendicular plane.
const TURN_GROUPS: [&[u8]; 5] = [&[0], &[1, 7], &[2, 6], &[3, 5], &[4]];

/// The unit normal of the beam plane: `e x f`, else `e x n_P`, else `e x n_A`, else the
/// bounding-box axis (thinnest first, `thin_axes`) within 0.1 of perpendicular to `e`,
/// projected off `e` (for a ring pressed towards its opposite side this is the ring's own
/// plane) \[our choice\]; `None` if none fits.
pub(super) fn beam_plane(
    e: &Vec3,
    direction: &UnitVec3,
    normal: &UnitVec3,
    anchor_normal: &UnitVec3,
    thin_axes: &[usize; 3],
) -> Option<UnitVec3> {
    let sin_min = 1e-3;
    for c in [*direction, *normal, *anchor_normal] {
        let m = e.cross(&c);
        if m.norm() > sin_min {
            return Some(UnitVec3::new_normalize(m));
        }
    }
    for &k in thin_axes {
        let a = Vec3::ith(k, 1.0);
        if a.dot(e).abs() < 0.1 {
            return UnitVec3::try_new(a - e * a.dot(e), 1e-12);
        }
    }
    None
}

/// The groups of rotations to try: the plane through F only, or (`search`) every group.
pub(super) fn turn_groups(search: bool) -> impl Iterator<Item = &'static [u8]> {
    TURN_GROUPS.into_iter().take(if search { 5 } else { 1 })
}

/// The plane with unit normal `m` rotated about the unit chord `e` by `turn x pi/8`.
pub(super) fn rotated(m: &UnitVec3, e: &Vec3, turn: u8) -> UnitVec3 {
    let theta = Real::from(turn) * std::f64::consts::PI / 8.0;
    UnitVec3::new_normalize(m.into_inner() * theta.cos() + e.cross(m) * theta.sin())
}
