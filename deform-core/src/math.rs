//! Scalar and linear-algebra aliases: the only place nalgebra types are named.
//!
//! Everything in `deform-core` computes in [`Real`] = `f64`; the wire and the renderer may
//! narrow to `f32` at their own boundary.

/// The scalar type of every computation in this crate.
pub type Real = f64;
/// A 2-vector (beam-plane quantities: (radial, tangential)).
pub type Vec2 = nalgebra::Vector2<Real>;
/// A 3-vector (displacements, forces, directions).
pub type Vec3 = nalgebra::Vector3<Real>;
/// A point in 3-space \[m\].
pub type Point3 = nalgebra::Point3<Real>;
/// A unit 3-vector (axes, normals).
pub type UnitVec3 = nalgebra::Unit<Vec3>;
/// A 2x2 matrix (beam-plane compliance and stiffness).
pub type Mat2 = nalgebra::Matrix2<Real>;
/// A 3x3 matrix (world-frame stiffness and compliance).
pub type Mat3 = nalgebra::Matrix3<Real>;
/// A rigid transform.
pub type Iso3 = nalgebra::Isometry3<Real>;
