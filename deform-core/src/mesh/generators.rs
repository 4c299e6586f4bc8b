//! Parametric generators for the paper's three objects and a convex solid.
//!
//! Geometry from docs/model.md §6 "Proposed scene geometry" [our choice; the triangle
//! counts are the paper's Table I]. Every generator puts the *bottom centre* of the object at
//! the origin with z up (the paper fixes the bottom centre and puts the world frame there
//! \[paper\]), winds every triangle counter-clockwise seen from outside, and tags each vertex's
//! surface and support.
//!
//! ```text
//! object            default geometry                          triangles            Table I
//! half shell        outer semi-axes a=b=130, c=100 mm, wall t=10 mm (inner a-t, c-t);
//!                   n_lon=59, n_lat=23 on outer and inner (apex fans) + rim strip
//!                   T = 2·n_lon(2 n_lat - 1) + 2 n_lon = 4·n_lon·n_lat = 5428      5428
//! ring (torus)      major R=60 mm, tube r=10 mm (diameter 20), axis y (standing up)
//!                   T = 2·n_major·n_tube = 2·48·24 = 2304                          2304
//! holed cylinder    outer 40 mm, inner 30 mm, height 100 mm, axis z
//!                   T = 4·n_ang·n_ax + 4·n_ang = 4·36·21 = 3024                    3024
//! ellipsoid         semi-axes 60, 60, 40 mm, n_lon=48, n_lat=22
//!                   T = 2·n_lon·(n_lat - 1) = 2016                                 (none)
//!
//! analytic volumes (tests compare the signed volume to these):
//!   shell     (2/3) π (a² c - (a-t)² (c-t))
//!   ring      2 π² R r²
//!   cylinder  π (r_o² - r_i²) h
//!   ellipsoid (4/3) π a b c
//! ```
//!
//! Tags:
//! - shell: outer dome `Outer`, inner dome `Hole`; support = the rim (both z = 0 rings; a
//!   dome's "bottom centre" is empty, docs/model.md §7 Q9).
//! - ring: a torus has no separate hole surface; the half of the tube facing the torus axis
//!   (`cos v < 0`, v the tube angle measured from the direction away from the axis) is `Hole`,
//!   the rest (including the top and bottom lines `cos v = 0`) `Outer`. Support: vertices
//!   with `z <= support_height` (the lowest region; the ring stands on its outer rim).
//! - holed cylinder: outer wall and both caps' outer rings `Outer`, inner wall `Hole`;
//!   support = both z = 0 rings (the bottom annulus).
//! - ellipsoid: all `Outer`; support = vertices with `z <= support_height`.

use std::f64::consts::PI;

use super::{ElasticObject, MeshBuildError, ObjectBuildError, SurfaceKind, TriMesh};
use crate::math::{Point3, Real};

/// Why a generator failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GenerateError {
    /// A parameter is out of range (non-finite, non-positive, too few segments, or an inner
    /// size not smaller than the outer one). Fix: see `reason`.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// What is required of it.
        reason: &'static str,
    },
    /// The generated mesh failed validation (a generator bug for valid parameters).
    #[error("generated mesh is invalid: {0}")]
    Mesh(#[from] MeshBuildError),
    /// The tags produced an invalid object (e.g. a support height that covers everything).
    #[error("generated object is invalid: {0}")]
    Object(#[from] ObjectBuildError),
}

fn positive(name: &'static str, x: Real) -> Result<(), GenerateError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(GenerateError::InvalidParameter {
            name,
            reason: "must be finite and > 0",
        })
    }
}

fn at_least(name: &'static str, n: u32, min: u32) -> Result<(), GenerateError> {
    if n >= min {
        Ok(())
    } else {
        Err(GenerateError::InvalidParameter {
            name,
            reason: "too few segments (at least 3 around, 1 along; 2 latitude bands for an ellipsoid)",
        })
    }
}

/// Pushes the two triangles of the quad `a b c d`, counter-clockwise seen from outside.
fn quad(tris: &mut Vec<[u32; 3]>, a: u32, b: u32, c: u32, d: u32) {
    tris.push([a, b, c]);
    tris.push([a, c, d]);
}

/// Parameters of [`half_ellipse_shell`]. `Default` = the paper's S1 object (5428 triangles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfShellParameters {
    /// Outer horizontal semi-axis \[m\]. Default 0.130 (docs/model.md §6).
    pub outer_semi_axis_xy: Real,
    /// Outer vertical semi-axis (height) \[m\]. Default 0.100.
    pub outer_semi_axis_z: Real,
    /// Wall thickness \[m\] (inner semi-axes = outer - wall). Default 0.010 (Table I).
    pub wall: Real,
    /// Longitude segments. Default 59 (gives Table I's 5428 with 23 latitude bands).
    pub longitude_segments: u32,
    /// Latitude bands from rim to apex. Default 23.
    pub latitude_segments: u32,
}

impl Default for HalfShellParameters {
    fn default() -> Self {
        Self {
            outer_semi_axis_xy: 0.130,
            outer_semi_axis_z: 0.100,
            wall: 0.010,
            longitude_segments: 59,
            latitude_segments: 23,
        }
    }
}

/// A half elliptical shell (dome), rim on z = 0 (module docs).
///
/// # Errors
/// [`GenerateError::InvalidParameter`] for non-positive sizes, a wall not thinner than both
/// semi-axes, or fewer than 3 longitude / 1 latitude segments.
///
/// # Example
/// ```
/// use deform_core::mesh::generators::{half_ellipse_shell, HalfShellParameters};
/// let shell = half_ellipse_shell(&HalfShellParameters::default()).unwrap();
/// assert_eq!(shell.mesh().triangle_count(), 5428);
/// let bad = HalfShellParameters { wall: 0.2, ..Default::default() };
/// assert!(half_ellipse_shell(&bad).is_err());
/// ```
pub fn half_ellipse_shell(p: &HalfShellParameters) -> Result<ElasticObject, GenerateError> {
    positive("outer_semi_axis_xy", p.outer_semi_axis_xy)?;
    positive("outer_semi_axis_z", p.outer_semi_axis_z)?;
    positive("wall", p.wall)?;
    if p.wall >= p.outer_semi_axis_xy.min(p.outer_semi_axis_z) {
        return Err(GenerateError::InvalidParameter {
            name: "wall",
            reason: "must be smaller than both outer semi-axes",
        });
    }
    at_least("longitude_segments", p.longitude_segments, 3)?;
    at_least("latitude_segments", p.latitude_segments, 1)?;
    let (nl, nb) = (p.longitude_segments, p.latitude_segments);
    let per_dome = nl * nb + 1; // rings k = 0..nb-1, then the apex
    let mut pos = Vec::with_capacity(2 * per_dome as usize);
    let mut surface = Vec::with_capacity(pos.capacity());
    let mut support = Vec::with_capacity(pos.capacity());
    for (a, c, kind) in [
        (
            p.outer_semi_axis_xy,
            p.outer_semi_axis_z,
            SurfaceKind::Outer,
        ),
        (
            p.outer_semi_axis_xy - p.wall,
            p.outer_semi_axis_z - p.wall,
            SurfaceKind::Hole,
        ),
    ] {
        for k in 0..nb {
            let phi = 0.5 * PI * k as Real / nb as Real;
            for i in 0..nl {
                let th = 2.0 * PI * i as Real / nl as Real;
                let z = if k == 0 { 0.0 } else { c * phi.sin() };
                pos.push(Point3::new(
                    a * phi.cos() * th.cos(),
                    a * phi.cos() * th.sin(),
                    z,
                ));
                surface.push(kind);
                support.push(k == 0);
            }
        }
        pos.push(Point3::new(0.0, 0.0, c));
        surface.push(kind);
        support.push(false);
    }
    let idx = |dome: u32, i: u32, k: u32| dome * per_dome + k * nl + (i % nl);
    let apex = |dome: u32| dome * per_dome + nl * nb;
    let mut tris = Vec::with_capacity((4 * nl * nb) as usize);
    for dome in 0..2u32 {
        for k in 0..nb - 1 {
            for i in 0..nl {
                let (a, b, c, d) = (
                    idx(dome, i, k),
                    idx(dome, i + 1, k),
                    idx(dome, i + 1, k + 1),
                    idx(dome, i, k + 1),
                );
                if dome == 0 {
                    quad(&mut tris, a, b, c, d);
                } else {
                    quad(&mut tris, a, d, c, b);
                }
            }
        }
        for i in 0..nl {
            let (a, b, t) = (idx(dome, i, nb - 1), idx(dome, i + 1, nb - 1), apex(dome));
            if dome == 0 {
                tris.push([a, b, t]);
            } else {
                tris.push([a, t, b]);
            }
        }
    }
    for i in 0..nl {
        // Rim strip, facing -z.
        quad(
            &mut tris,
            idx(0, i, 0),
            idx(1, i, 0),
            idx(1, i + 1, 0),
            idx(0, i + 1, 0),
        );
    }
    let mesh = TriMesh::new(pos, tris)?;
    Ok(ElasticObject::new(
        "half-ellipse-shell",
        mesh,
        surface,
        support,
    )?)
}

/// Parameters of [`ring`]. `Default` = the paper's S2 object (2304 triangles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingParameters {
    /// Torus major radius (axis to tube centre) \[m\]. Default 0.060.
    pub major_radius: Real,
    /// Tube radius \[m\]. Default 0.010 (Table I thickness 20 mm = tube diameter).
    pub tube_radius: Real,
    /// Segments around the torus axis. Default 48.
    pub major_segments: u32,
    /// Segments around the tube. Default 24 (48·24·2 = 2304).
    pub tube_segments: u32,
    /// Vertices with `z <=` this are support \[m\]. Default 0.002 (the lowest few vertices).
    pub support_height: Real,
}

impl Default for RingParameters {
    fn default() -> Self {
        Self {
            major_radius: 0.060,
            tube_radius: 0.010,
            major_segments: 48,
            tube_segments: 24,
            support_height: 0.002,
        }
    }
}

/// A torus standing upright (axis y, in the xz plane), lowest point at the origin (module
/// docs for the tags).
///
/// # Errors
/// [`GenerateError::InvalidParameter`] for non-positive radii, `tube_radius >= major_radius`,
/// fewer than 3 segments either way, or a negative support height;
/// [`GenerateError::Object`] if the support height covers every vertex.
///
/// # Example
/// ```
/// use deform_core::mesh::generators::{ring, RingParameters};
/// let r = ring(&RingParameters::default()).unwrap();
/// assert_eq!(r.mesh().triangle_count(), 2304);
/// assert_eq!(r.mesh().euler_characteristic(), 0); // a torus
/// ```
pub fn ring(p: &RingParameters) -> Result<ElasticObject, GenerateError> {
    positive("major_radius", p.major_radius)?;
    positive("tube_radius", p.tube_radius)?;
    if p.tube_radius >= p.major_radius {
        return Err(GenerateError::InvalidParameter {
            name: "tube_radius",
            reason: "must be smaller than major_radius (a ring torus)",
        });
    }
    if !(p.support_height.is_finite() && p.support_height >= 0.0) {
        return Err(GenerateError::InvalidParameter {
            name: "support_height",
            reason: "must be finite and >= 0",
        });
    }
    at_least("major_segments", p.major_segments, 3)?;
    at_least("tube_segments", p.tube_segments, 3)?;
    let (nu, nv) = (p.major_segments, p.tube_segments);
    let (rr, r) = (p.major_radius, p.tube_radius);
    let centre_z = rr + r;
    let n = (nu * nv) as usize;
    let mut pos = Vec::with_capacity(n);
    let mut surface = Vec::with_capacity(n);
    let mut support = Vec::with_capacity(n);
    for i in 0..nu {
        let u = 2.0 * PI * i as Real / nu as Real;
        // e(u) points from the torus axis to the tube centre; u = 0 points down.
        let (ex, ez) = (u.sin(), -u.cos());
        for j in 0..nv {
            let v = 2.0 * PI * j as Real / nv as Real;
            let rho = rr + r * v.cos();
            let mut z = centre_z + rho * ez;
            if i == 0 && j == 0 {
                z = 0.0; // exact lowest point
            }
            pos.push(Point3::new(rho * ex, r * v.sin(), z));
            surface.push(if v.cos() < -1e-9 {
                SurfaceKind::Hole
            } else {
                SurfaceKind::Outer
            });
            support.push(z <= p.support_height);
        }
    }
    let idx = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut tris = Vec::with_capacity(2 * n);
    for i in 0..nu {
        for j in 0..nv {
            quad(
                &mut tris,
                idx(i, j),
                idx(i, j + 1),
                idx(i + 1, j + 1),
                idx(i + 1, j),
            );
        }
    }
    let mesh = TriMesh::new(pos, tris)?;
    Ok(ElasticObject::new("ring", mesh, surface, support)?)
}

/// Parameters of [`holed_cylinder`]. `Default` = the paper's S3 object (3024 triangles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoledCylinderParameters {
    /// Outer radius \[m\]. Default 0.040.
    pub outer_radius: Real,
    /// Hole radius \[m\]. Default 0.030 (wall 10 mm, Table I).
    pub inner_radius: Real,
    /// Height \[m\]. Default 0.100.
    pub height: Real,
    /// Angular segments. Default 36.
    pub angular_segments: u32,
    /// Axial segments. Default 20 (4·36·21 = 3024).
    pub axial_segments: u32,
}

impl Default for HoledCylinderParameters {
    fn default() -> Self {
        Self {
            outer_radius: 0.040,
            inner_radius: 0.030,
            height: 0.100,
            angular_segments: 36,
            axial_segments: 20,
        }
    }
}

/// A tube (cylinder with a coaxial hole), axis z, bottom on z = 0 (module docs for the tags).
///
/// # Errors
/// [`GenerateError::InvalidParameter`] for non-positive sizes, `inner_radius >= outer_radius`,
/// fewer than 3 angular or 1 axial segments.
///
/// # Example
/// ```
/// use deform_core::mesh::generators::{holed_cylinder, HoledCylinderParameters};
/// let c = holed_cylinder(&HoledCylinderParameters::default()).unwrap();
/// assert_eq!(c.mesh().triangle_count(), 3024);
/// ```
pub fn holed_cylinder(p: &HoledCylinderParameters) -> Result<ElasticObject, GenerateError> {
    positive("outer_radius", p.outer_radius)?;
    positive("inner_radius", p.inner_radius)?;
    positive("height", p.height)?;
    if p.inner_radius >= p.outer_radius {
        return Err(GenerateError::InvalidParameter {
            name: "inner_radius",
            reason: "must be smaller than outer_radius",
        });
    }
    at_least("angular_segments", p.angular_segments, 3)?;
    at_least("axial_segments", p.axial_segments, 1)?;
    let (na, nz) = (p.angular_segments, p.axial_segments);
    let per_wall = na * (nz + 1);
    let mut pos = Vec::with_capacity(2 * per_wall as usize);
    let mut surface = Vec::with_capacity(pos.capacity());
    let mut support = Vec::with_capacity(pos.capacity());
    for (r, kind) in [
        (p.outer_radius, SurfaceKind::Outer),
        (p.inner_radius, SurfaceKind::Hole),
    ] {
        for k in 0..=nz {
            let z = p.height * k as Real / nz as Real;
            for i in 0..na {
                let th = 2.0 * PI * i as Real / na as Real;
                pos.push(Point3::new(r * th.cos(), r * th.sin(), z));
                surface.push(kind);
                support.push(k == 0);
            }
        }
    }
    let idx = |wall: u32, i: u32, k: u32| wall * per_wall + k * na + (i % na);
    let mut tris = Vec::with_capacity((4 * na * (nz + 1)) as usize);
    for k in 0..nz {
        for i in 0..na {
            quad(
                &mut tris,
                idx(0, i, k),
                idx(0, i + 1, k),
                idx(0, i + 1, k + 1),
                idx(0, i, k + 1),
            );
            quad(
                &mut tris,
                idx(1, i, k),
                idx(1, i, k + 1),
                idx(1, i + 1, k + 1),
                idx(1, i + 1, k),
            );
        }
    }
    for i in 0..na {
        // Top cap (+z) and bottom cap (-z).
        quad(
            &mut tris,
            idx(0, i, nz),
            idx(0, i + 1, nz),
            idx(1, i + 1, nz),
            idx(1, i, nz),
        );
        quad(
            &mut tris,
            idx(0, i, 0),
            idx(1, i, 0),
            idx(1, i + 1, 0),
            idx(0, i + 1, 0),
        );
    }
    let mesh = TriMesh::new(pos, tris)?;
    Ok(ElasticObject::new(
        "holed-cylinder",
        mesh,
        surface,
        support,
    )?)
}

/// Parameters of [`ellipsoid`]. `Default` = a 120 × 120 × 80 mm rubber ellipsoid with 2016
/// triangles (inside the paper's 2000-6000 range; the paper has no convex object).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipsoidParameters {
    /// Semi-axis along x \[m\]. Default 0.060.
    pub semi_axis_x: Real,
    /// Semi-axis along y \[m\]. Default 0.060.
    pub semi_axis_y: Real,
    /// Semi-axis along z \[m\]. Default 0.040.
    pub semi_axis_z: Real,
    /// Longitude segments. Default 48.
    pub longitude_segments: u32,
    /// Latitude bands, pole to pole. Default 22 (2·48·21 = 2016 triangles).
    pub latitude_segments: u32,
    /// Vertices with `z <=` this are support \[m\]. Default 0.002 (the bottom pole cap).
    pub support_height: Real,
}

impl Default for EllipsoidParameters {
    fn default() -> Self {
        Self {
            semi_axis_x: 0.060,
            semi_axis_y: 0.060,
            semi_axis_z: 0.040,
            longitude_segments: 48,
            latitude_segments: 22,
            support_height: 0.002,
        }
    }
}

/// A lat-long ellipsoid, bottom pole at the origin (module docs).
///
/// # Errors
/// [`GenerateError::InvalidParameter`] for non-positive semi-axes, fewer than 3 longitude or
/// 2 latitude segments, a negative support height; [`GenerateError::Object`] if the support
/// covers every vertex.
///
/// # Example
/// ```
/// use deform_core::mesh::generators::{ellipsoid, EllipsoidParameters};
/// let e = ellipsoid(&EllipsoidParameters::default()).unwrap();
/// assert_eq!(e.mesh().triangle_count(), 2016);
/// assert!(!e.has_hole());
/// ```
pub fn ellipsoid(p: &EllipsoidParameters) -> Result<ElasticObject, GenerateError> {
    positive("semi_axis_x", p.semi_axis_x)?;
    positive("semi_axis_y", p.semi_axis_y)?;
    positive("semi_axis_z", p.semi_axis_z)?;
    if !(p.support_height.is_finite() && p.support_height >= 0.0) {
        return Err(GenerateError::InvalidParameter {
            name: "support_height",
            reason: "must be finite and >= 0",
        });
    }
    at_least("longitude_segments", p.longitude_segments, 3)?;
    at_least("latitude_segments", p.latitude_segments, 2)?;
    let (nl, nb) = (p.longitude_segments, p.latitude_segments);
    let (a, b, c) = (p.semi_axis_x, p.semi_axis_y, p.semi_axis_z);
    let n = (nl * (nb - 1) + 2) as usize;
    let mut pos = Vec::with_capacity(n);
    pos.push(Point3::new(0.0, 0.0, 2.0 * c)); // top pole = 0
    for k in 1..nb {
        let t = PI * k as Real / nb as Real;
        for i in 0..nl {
            let th = 2.0 * PI * i as Real / nl as Real;
            pos.push(Point3::new(
                a * t.sin() * th.cos(),
                b * t.sin() * th.sin(),
                c + c * t.cos(),
            ));
        }
    }
    pos.push(Point3::origin()); // bottom pole = n - 1
    let top = 0u32;
    let bottom = (n - 1) as u32;
    let idx = |i: u32, k: u32| 1 + (k - 1) * nl + (i % nl);
    let mut tris = Vec::with_capacity((2 * nl * (nb - 1)) as usize);
    for i in 0..nl {
        tris.push([top, idx(i, 1), idx(i + 1, 1)]);
        for k in 1..nb - 1 {
            quad(
                &mut tris,
                idx(i, k),
                idx(i, k + 1),
                idx(i + 1, k + 1),
                idx(i + 1, k),
            );
        }
        tris.push([idx(i, nb - 1), bottom, idx(i + 1, nb - 1)]);
    }
    let support = pos.iter().map(|q| q.z <= p.support_height).collect();
    let surface = vec![SurfaceKind::Outer; pos.len()];
    let mesh = TriMesh::new(pos, tris)?;
    Ok(ElasticObject::new("ellipsoid", mesh, surface, support)?)
}
