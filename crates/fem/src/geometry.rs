//! The objects' exact geometry: parameter spaces, maps to the scene frame, closest surface
//! points and outward normals, and the graded grid of each refinement level.
//!
//! Placement follows `deform_core::mesh::generators` exactly (z up, lowest point or bottom
//! centre at the origin):
//!
//! ```text
//! ring        torus standing upright, axis along y, tube centre circle of radius R in the xz
//!             plane about (0, 0, R + r); lowest point at the origin, top at z = 2 (R + r).
//!             parameters (q_x, q_y) in [-1,1]^2 -> tube cross-section disk (d_x, d_y) (O-grid),
//!             u in [0, 2 pi) periodic: x = ((R + r d_x) sin u, r d_y, R + r - (R + r d_x) cos u)
//! shell       dome resting on its rim at z = 0: outer semi-axes (a, a, c), inner (a - t, c - t)
//!             (q_x, q_y) -> unit disk d (O-grid), elevation psi = (1 - |d|) pi / 2, w in [0, 1]
//!             through the wall: x = (1-w) X(a, c) + w X(a - t, c - t),
//!             X(a, c) = (a cos psi d/|d|, c sin psi)
//! cylinder    tube about the z axis, bottom on z = 0: (theta periodic, r in [r_i, r_o], z in [0, h])
//! ellipsoid   semi-axes (a, b, c) about (0, 0, c): q in [-1,1]^3 -> unit ball (cubed-sphere
//!             O-grid: a cube core, equiangular shell layers), scaled by (a, b, c)
//! ```
//!
//! The O-grid maps (square to disk, cube to ball) are: inside the core `max|q| <= s0` linear,
//! `q r_c / s0`; outside, with `d = q / max|q|` on the cube surface and
//! `w = (max|q| - s0) / (1 - s0)`, the blend `(1 - w) r_c d + w S(d)` where `S` is the
//! equiangular projection of `d` onto the unit sphere. The map is smooth inside each sector; the
//! grids put the core boundary on grid lines and mirror the tetrahedral split at the centre, so
//! (on symmetric grids) no element straddles a sector plane.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

use serde::{Deserialize, Serialize};

use crate::error::FemError;
use crate::grid::{Axis, Grading, build_mesh, graded_axis};
use crate::mesh::{Mesh, add, norm, scale, sub, unit};

/// Size ratio between consecutive refinement levels.
pub const LEVEL_RATIO: f64 = 1.5;

/// A solid the mesher knows exactly. The four scene objects and two test domains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Geometry {
    /// The scene's ring (torus), see the module docs.
    Ring {
        /// Major radius \[m\].
        major: f64,
        /// Tube radius \[m\].
        tube: f64,
    },
    /// The scene's half elliptical shell.
    Shell {
        /// Outer horizontal semi-axis \[m\].
        a: f64,
        /// Outer vertical semi-axis \[m\].
        c: f64,
        /// Wall \[m\].
        wall: f64,
    },
    /// A tube (or, with `sector < 2 pi`, an annular sector `0 <= theta <= sector`).
    Cylinder {
        /// Inner radius \[m\].
        inner: f64,
        /// Outer radius \[m\].
        outer: f64,
        /// Height \[m\].
        height: f64,
        /// Angular extent \[rad\] (`2 pi` = the closed tube).
        sector: f64,
    },
    /// The scene's ellipsoid.
    Ellipsoid {
        /// Semi-axes \[m\].
        semi: [f64; 3],
    },
    /// An axis-aligned box `lo..hi`; a non-zero `distortion` bends it by a smooth map (curved
    /// faces and elements, for the patch test).
    Block {
        /// Lower corner \[m\].
        lo: [f64; 3],
        /// Upper corner \[m\].
        hi: [f64; 3],
        /// Amplitude of the smooth distortion, as a fraction of the box size (0 = a box).
        distortion: f64,
    },
}

/// Mesh sizes of a level: cell size far from the focus, at the focus, and the growth rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sizing {
    /// Largest cell size at level 0 \[m\].
    pub h_max: f64,
    /// Cell size at the focus at level 0 \[m\].
    pub h_focus: f64,
    /// Size growth per metre away from the focus (beyond the plateau).
    pub rate: f64,
    /// Distance from the focus within which cells keep the focus size \[m\] (the same on
    /// every level: it is a region, e.g. a contact zone, not a cell size).
    pub plateau: f64,
}

impl Sizing {
    /// The sizes of `level` (every size divided by [`LEVEL_RATIO`]`^level`).
    pub fn at_level(&self, level: usize) -> Sizing {
        let f = LEVEL_RATIO.powi(level as i32);
        Sizing {
            h_max: self.h_max / f,
            h_focus: self.h_focus / f,
            rate: self.rate,
            plateau: self.plateau,
        }
    }
}

/// Closest point on a surface and the outward unit normal there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// The point \[m\].
    pub x: [f64; 3],
    /// Outward unit normal.
    pub normal: [f64; 3],
}

/// Core fraction of the O-grid parameter cube and the core's physical half-size.
const CORE_PHYS: f64 = 0.9;

fn sgn(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}

/// The O-grid square-to-disk map (module docs), `s0` the core half-size in parameters.
pub fn disk_map(q: [f64; 2], s0: f64) -> [f64; 2] {
    let rc = CORE_PHYS * s0;
    let s = q[0].abs().max(q[1].abs());
    if s <= s0 {
        return [q[0] * rc / s0, q[1] * rc / s0];
    }
    let d = [q[0] / s, q[1] / s];
    let w = (s - s0) / (1.0 - s0);
    let e = if d[0].abs() >= d[1].abs() {
        [sgn(d[0]), (FRAC_PI_4 * d[1] / d[0].abs()).tan()]
    } else {
        [(FRAC_PI_4 * d[0] / d[1].abs()).tan(), sgn(d[1])]
    };
    let en = (e[0] * e[0] + e[1] * e[1]).sqrt();
    [
        (1.0 - w) * rc * d[0] + w * e[0] / en,
        (1.0 - w) * rc * d[1] + w * e[1] / en,
    ]
}

/// The O-grid cube-to-ball map (module docs).
pub fn ball_map(q: [f64; 3], s0: f64) -> [f64; 3] {
    let rc = CORE_PHYS * s0;
    let s = q[0].abs().max(q[1].abs()).max(q[2].abs());
    if s <= s0 {
        return scale(q, rc / s0);
    }
    let d = scale(q, 1.0 / s);
    let w = (s - s0) / (1.0 - s0);
    let m = if d[0].abs() >= d[1].abs() && d[0].abs() >= d[2].abs() {
        0
    } else if d[1].abs() >= d[2].abs() {
        1
    } else {
        2
    };
    let mut e = [0.0; 3];
    for k in 0..3 {
        e[k] = if k == m {
            sgn(d[k])
        } else {
            (FRAC_PI_4 * d[k] / d[m].abs()).tan()
        };
    }
    let e = unit(e);
    add(scale(d, (1.0 - w) * rc), scale(e, w))
}

/// Newton inverse of a 2-D map near `guess` (finite-difference Jacobian), clamped to `[-1,1]^2`.
fn invert2(f: &dyn Fn([f64; 2]) -> [f64; 2], target: [f64; 2], guess: [f64; 2]) -> [f64; 2] {
    let mut q = guess;
    for _ in 0..40 {
        let v = f(q);
        let r = [target[0] - v[0], target[1] - v[1]];
        if r[0].abs() + r[1].abs() < 1e-13 {
            break;
        }
        let h = 1e-7;
        let fx = f([q[0] + h, q[1]]);
        let fy = f([q[0], q[1] + h]);
        let j = [
            [(fx[0] - v[0]) / h, (fy[0] - v[0]) / h],
            [(fx[1] - v[1]) / h, (fy[1] - v[1]) / h],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det.abs() < 1e-300 {
            break;
        }
        let dq = [
            (j[1][1] * r[0] - j[0][1] * r[1]) / det,
            (-j[1][0] * r[0] + j[0][0] * r[1]) / det,
        ];
        q = [
            (q[0] + dq[0]).clamp(-1.0, 1.0),
            (q[1] + dq[1]).clamp(-1.0, 1.0),
        ];
    }
    q
}

/// Disk point to square parameters (inverse of [`disk_map`]).
fn disk_inverse(d: [f64; 2], s0: f64) -> [f64; 2] {
    let r = (d[0] * d[0] + d[1] * d[1]).sqrt().min(1.0);
    let guess = if r > 0.0 {
        let m = d[0].abs().max(d[1].abs()) / r; // max-norm of the unit direction
        [d[0] / r / m * r, d[1] / r / m * r]
    } else {
        [0.0, 0.0]
    };
    invert2(&|q| disk_map(q, s0), d, guess)
}

/// Ball point to cube parameters (inverse of [`ball_map`]; only the focus uses it, so a few
/// Newton steps from the radial guess).
fn ball_inverse(b: [f64; 3], s0: f64) -> [f64; 3] {
    let r = norm(b).min(1.0);
    let mut q = if r > 0.0 {
        let u = unit(b);
        let m = u[0].abs().max(u[1].abs()).max(u[2].abs());
        scale(u, r / m)
    } else {
        [0.0; 3]
    };
    for _ in 0..40 {
        let v = ball_map(q, s0);
        let res = sub(b, v);
        if norm(res) < 1e-13 {
            break;
        }
        let h = 1e-7;
        let mut j = [[0.0; 3]; 3];
        for c in 0..3 {
            let mut qc = q;
            qc[c] += h;
            let vc = ball_map(qc, s0);
            for r in 0..3 {
                j[r][c] = (vc[r] - v[r]) / h;
            }
        }
        let det = crate::element::det3(&j);
        if det.abs() < 1e-300 {
            break;
        }
        let ji = crate::element::inv3(&j, det);
        for r in 0..3 {
            q[r] =
                (q[r] + ji[r][0] * res[0] + ji[r][1] * res[1] + ji[r][2] * res[2]).clamp(-1.0, 1.0);
        }
    }
    q
}

/// Closest point on the ellipsoid with semi-axes `e` centred at the origin, and its normal.
fn ellipsoid_closest(p: [f64; 3], e: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    // x_i = e_i^2 p_i / (e_i^2 + t); find t with sum (e_i p_i / (e_i^2 + t))^2 = 1.
    let f = |t: f64| -> f64 {
        (0..3)
            .map(|i| (e[i] * p[i] / (e[i] * e[i] + t)).powi(2))
            .sum::<f64>()
            - 1.0
    };
    let emin = e[0].min(e[1]).min(e[2]);
    let pn = norm(p);
    let mut lo = -emin * emin + 1e-15 * emin * emin;
    let mut hi = emax(e) * pn + emax(e).powi(2);
    let x = if f(lo) < 0.0 || pn == 0.0 {
        // deep inside on the shortest axis: the nearest point is along it
        let k = (0..3).min_by(|&a, &b| e[a].total_cmp(&e[b])).unwrap_or(2);
        let mut x = [0.0; 3];
        x[k] = if p[k] < 0.0 { -e[k] } else { e[k] };
        x
    } else {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t = 0.5 * (lo + hi);
        std::array::from_fn(|i| e[i] * e[i] * p[i] / (e[i] * e[i] + t))
    };
    let n = unit([
        x[0] / (e[0] * e[0]),
        x[1] / (e[1] * e[1]),
        x[2] / (e[2] * e[2]),
    ]);
    (x, n)
}

fn emax(e: [f64; 3]) -> f64 {
    e[0].max(e[1]).max(e[2])
}

impl Geometry {
    /// The geometry of a scene object.
    ///
    /// # Errors
    /// [`FemError::UnsupportedObject`] for `kind = "mesh"` (no tetrahedral mesher);
    /// [`FemError::InvalidGeometry`] for dimensions the generators would refuse.
    pub fn from_scene(object: &deform_core::scene::ObjectSpec) -> Result<Self, FemError> {
        use deform_core::scene::ObjectSpec as O;
        let g = match *object {
            O::Ring {
                major_radius_m,
                tube_radius_m,
            } => Geometry::Ring {
                major: major_radius_m,
                tube: tube_radius_m,
            },
            O::HalfEllipseShell {
                semi_axis_xy_m,
                semi_axis_z_m,
                wall_m,
            } => Geometry::Shell {
                a: semi_axis_xy_m,
                c: semi_axis_z_m,
                wall: wall_m,
            },
            O::HoledCylinder {
                outer_radius_m,
                inner_radius_m,
                height_m,
            } => Geometry::Cylinder {
                inner: inner_radius_m,
                outer: outer_radius_m,
                height: height_m,
                sector: TAU,
            },
            O::Ellipsoid { semi_axes_m } => Geometry::Ellipsoid { semi: semi_axes_m },
            O::Mesh { ref path, .. } => {
                return Err(FemError::UnsupportedObject {
                    kind: "mesh",
                    detail: format!(
                        "`{path}`: the reference meshes only the parametric objects (ring, half_ellipse_shell, holed_cylinder, ellipsoid); there is no tetrahedral mesher for triangle files"
                    ),
                });
            }
        };
        g.validate()?;
        Ok(g)
    }

    fn validate(&self) -> Result<(), FemError> {
        let pos = |name: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(FemError::InvalidGeometry {
                    detail: format!("{name} must be finite and > 0 (got {x})"),
                })
            }
        };
        match *self {
            Geometry::Ring { major, tube } => {
                pos("major radius", major)?;
                pos("tube radius", tube)?;
                if tube >= major {
                    return Err(FemError::InvalidGeometry {
                        detail: "tube radius must be smaller than the major radius".into(),
                    });
                }
            }
            Geometry::Shell { a, c, wall } => {
                pos("semi-axis xy", a)?;
                pos("semi-axis z", c)?;
                pos("wall", wall)?;
                if wall >= a.min(c) {
                    return Err(FemError::InvalidGeometry {
                        detail: "wall must be thinner than both semi-axes".into(),
                    });
                }
            }
            Geometry::Cylinder {
                inner,
                outer,
                height,
                sector,
            } => {
                pos("inner radius", inner)?;
                pos("outer radius", outer)?;
                pos("height", height)?;
                pos("sector", sector)?;
                if inner >= outer || sector > TAU + 1e-12 {
                    return Err(FemError::InvalidGeometry {
                        detail: "need inner radius < outer radius and sector <= 2 pi".into(),
                    });
                }
            }
            Geometry::Ellipsoid { semi } => {
                for s in semi {
                    pos("semi-axis", s)?;
                }
            }
            Geometry::Block { lo, hi, distortion } => {
                for k in 0..3 {
                    pos("block size", hi[k] - lo[k])?;
                }
                if !(distortion.abs() < 0.2) {
                    return Err(FemError::InvalidGeometry {
                        detail: "distortion must be below 0.2".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The default sizes for this geometry (level 0): quadratic cells of 0.75 of the tube or
    /// wall thickness (ring, cylinder), four wall thicknesses along the shell's wall (at
    /// least two cells through it), 0.75 of the ellipsoid's shortest semi-axis; focus cells
    /// half that, growing at `rate` away from the focus.
    pub fn default_sizing(&self) -> Sizing {
        let thin = match *self {
            Geometry::Ring { tube, .. } => 2.0 * tube,
            Geometry::Shell { wall, .. } => 2.0 * wall,
            Geometry::Cylinder { inner, outer, .. } => 2.0 * (outer - inner),
            Geometry::Ellipsoid { semi } => semi[0].min(semi[1]).min(semi[2]),
            Geometry::Block { lo, hi, .. } => {
                (0..3).map(|k| hi[k] - lo[k]).fold(f64::INFINITY, f64::min)
            }
        };
        let h_max = match *self {
            Geometry::Ring { .. } | Geometry::Cylinder { .. } => 0.75 * thin,
            Geometry::Shell { .. } => 2.0 * thin,
            Geometry::Ellipsoid { .. } => 0.75 * thin,
            Geometry::Block { .. } => 0.5 * thin,
        };
        Sizing {
            h_max,
            h_focus: 0.5 * h_max,
            rate: 0.35,
            plateau: 0.0,
        }
    }

    /// The default sizes refined for `load` (level 0): cells of twice the load's length scale
    /// (so 0.6 of it at level 3) over a plateau of 1.2 times it around the load point, where
    /// the length scale is
    /// the patch radius of a force or a punch and the Hertz radius `(R depth)^½` of a sphere.
    pub fn sizing_for(&self, load: &crate::model::Load) -> Sizing {
        let base = self.default_sizing();
        let ell = match *load {
            crate::model::Load::Force { patch_radius, .. }
            | crate::model::Load::Indent { patch_radius, .. } => patch_radius,
            crate::model::Load::Sphere { radius, depth, .. } => (radius * depth.max(0.0)).sqrt(),
        };
        if !(ell > 0.0) {
            return base;
        }
        Sizing {
            h_focus: (2.0 * ell).min(base.h_focus),
            plateau: 1.2 * ell,
            ..base
        }
    }

    /// Map from parameters to the scene frame.
    pub fn map(&self, q: [f64; 3]) -> [f64; 3] {
        match *self {
            Geometry::Ring { major, tube } => {
                let d = disk_map([q[0], q[1]], ring_s0());
                let u = q[2];
                let rho = major + tube * d[0];
                [rho * u.sin(), tube * d[1], major + tube - rho * u.cos()]
            }
            Geometry::Shell { a, c, wall } => {
                let d = disk_map([q[0], q[1]], ring_s0());
                let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
                // sin(r pi/2)/r -> pi/2 at the apex
                let sr = if r > 1e-12 {
                    (r * FRAC_PI_2).sin() / r
                } else {
                    FRAC_PI_2
                };
                let cz = (r * FRAC_PI_2).cos();
                let w = q[2];
                let ah = (1.0 - w) * a + w * (a - wall);
                let ch = (1.0 - w) * c + w * (c - wall);
                [ah * sr * d[0], ah * sr * d[1], ch * cz]
            }
            Geometry::Cylinder { .. } => {
                let (th, r, z) = (q[0], q[1], q[2]);
                [r * th.cos(), r * th.sin(), z]
            }
            Geometry::Ellipsoid { semi } => {
                let b = ball_map(q, ball_s0());
                [semi[0] * b[0], semi[1] * b[1], semi[2] * (1.0 + b[2])]
            }
            Geometry::Block { lo, hi, distortion } => {
                let e: [f64; 3] = std::array::from_fn(|k| hi[k] - lo[k]);
                let t: [f64; 3] = std::array::from_fn(|k| (q[k] - lo[k]) / e[k]);
                let bump = |a: f64, b: f64| (PI * a).sin() * (PI * b).sin();
                let s = distortion;
                [
                    q[0] + s * e[0] * bump(t[1], t[2]) * (1.0 + t[0]),
                    q[1] + s * e[1] * bump(t[2], t[0]) * (1.0 - 0.5 * t[1]),
                    q[2] + s * e[2] * bump(t[0], t[1]) * (0.5 + t[2]),
                ]
            }
        }
    }

    /// Parameters of (approximately, for grading) the scene point `x`.
    fn param_of(&self, x: [f64; 3]) -> [f64; 3] {
        match *self {
            Geometry::Ring { major, tube } => {
                let cz = major + tube;
                let u = x[0].atan2(-(x[2] - cz)).rem_euclid(TAU);
                let rho = (x[0] * x[0] + (x[2] - cz).powi(2)).sqrt();
                let d = [(rho - major) / tube, x[1] / tube];
                let q = disk_inverse(d, ring_s0());
                [q[0], q[1], u]
            }
            Geometry::Shell { a, c, wall } => {
                // elevation from the mid surface, wall fraction from the radial position
                let am = a - 0.5 * wall;
                let cm = c - 0.5 * wall;
                let rxy = (x[0] * x[0] + x[1] * x[1]).sqrt();
                let psi = (x[2] / cm).atan2(rxy / am).clamp(0.0, FRAC_PI_2);
                let r = 1.0 - psi / FRAC_PI_2;
                let dir = if rxy > 0.0 {
                    [x[0] / rxy, x[1] / rxy]
                } else {
                    [1.0, 0.0]
                };
                let q = disk_inverse([r * dir[0], r * dir[1]], ring_s0());
                let ro = ((rxy / a).powi(2) + (x[2] / c).powi(2)).sqrt();
                let ri = ((rxy / (a - wall)).powi(2) + (x[2] / (c - wall)).powi(2)).sqrt();
                // w = 0 on the outer surface (ro = 1), 1 on the inner (ri = 1)
                let w = if (ri - ro).abs() > 0.0 {
                    ((ri - 1.0) / (ri - ro)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                [q[0], q[1], 1.0 - w]
            }
            Geometry::Cylinder { .. } => {
                let th = x[1].atan2(x[0]).rem_euclid(TAU);
                [th, (x[0] * x[0] + x[1] * x[1]).sqrt(), x[2]]
            }
            Geometry::Ellipsoid { semi } => {
                let b = [x[0] / semi[0], x[1] / semi[1], x[2] / semi[2] - 1.0];
                ball_inverse(b, ball_s0())
            }
            Geometry::Block { .. } => x,
        }
    }

    /// The grid of `level` graded towards the scene point `focus` (uniform when `None`).
    pub fn axes(&self, sizing: &Sizing, level: usize, focus: Option<[f64; 3]>) -> [Axis; 3] {
        let s = sizing.at_level(level);
        let fq = focus.map(|x| self.param_of(x));
        let gr = |k: usize, scale: f64| Grading {
            h_max: s.h_max,
            h_focus: if fq.is_some() { s.h_focus } else { s.h_max },
            rate: s.rate,
            plateau: s.plateau,
            focus: fq.map(|q| q[k]),
            scale,
        };
        match *self {
            Geometry::Ring { major, tube } => {
                let s0 = ring_s0();
                let mut ax = graded_axis(-1.0, 1.0, &[-s0, s0], gr(0, tube), None, 1);
                let mut ay = graded_axis(-1.0, 1.0, &[-s0, s0], gr(1, tube), None, 1);
                ax.mirror = Some(0.0);
                ay.mirror = Some(0.0);
                let au = graded_axis(0.0, TAU, &[], gr(2, major + tube), Some(TAU), 12);
                [ax, ay, au]
            }
            Geometry::Shell { a, c, wall } => {
                let s0 = ring_s0();
                let meridian = 0.5 * (a + c) * FRAC_PI_2; // metres per unit of disk radius
                let mut ax = graded_axis(-1.0, 1.0, &[-s0, s0], gr(0, meridian), None, 1);
                let mut ay = graded_axis(-1.0, 1.0, &[-s0, s0], gr(1, meridian), None, 1);
                ax.mirror = Some(0.0);
                ay.mirror = Some(0.0);
                let aw = graded_axis(0.0, 1.0, &[], gr(2, wall), None, 2);
                [ax, ay, aw]
            }
            Geometry::Cylinder {
                inner,
                outer,
                height,
                sector,
            } => {
                let closed = (sector - TAU).abs() < 1e-12;
                let at = graded_axis(
                    0.0,
                    sector,
                    &[],
                    gr(0, outer),
                    closed.then_some(TAU),
                    if closed { 12 } else { 1 },
                );
                let ar = graded_axis(inner, outer, &[], gr(1, 1.0), None, 2);
                let az = graded_axis(0.0, height, &[], gr(2, 1.0), None, 1);
                [at, ar, az]
            }
            Geometry::Ellipsoid { semi } => {
                let s0 = ball_s0();
                let mk = |k: usize| {
                    let mut a = graded_axis(-1.0, 1.0, &[-s0, s0], gr(k, semi[k]), None, 1);
                    a.mirror = Some(0.0);
                    a
                };
                [mk(0), mk(1), mk(2)]
            }
            Geometry::Block { lo, hi, .. } => {
                std::array::from_fn(|k| graded_axis(lo[k], hi[k], &[], gr(k, 1.0), None, 1))
            }
        }
    }

    /// The Tet10 mesh of `level`, graded towards `focus`.
    ///
    /// # Errors
    /// [`FemError::InvertedElement`] if an element's Jacobian is not positive.
    pub fn mesh(
        &self,
        sizing: &Sizing,
        level: usize,
        focus: Option<[f64; 3]>,
    ) -> Result<Mesh, FemError> {
        let axes = self.axes(sizing, level, focus);
        build_mesh(&axes, &|q| self.map(q))
    }

    /// Lowest z of the object (all scene objects: 0).
    pub fn lowest_z(&self) -> f64 {
        match *self {
            Geometry::Block { lo, .. } => lo[2],
            _ => 0.0,
        }
    }

    /// Closest point on the exact surface and the outward normal there. `None` for the
    /// distorted block (callers fall back to the mesh's own boundary).
    pub fn snap(&self, p: [f64; 3]) -> Option<SurfacePoint> {
        match *self {
            Geometry::Ring { major, tube } => {
                let cz = major + tube;
                let v = [p[0], 0.0, p[2] - cz];
                let vn = norm(v);
                let dir = if vn > 0.0 {
                    scale(v, 1.0 / vn)
                } else {
                    [0.0, 0.0, -1.0]
                };
                let c = add([0.0, 0.0, cz], scale(dir, major));
                let r = sub(p, c);
                let n = if norm(r) > 0.0 { unit(r) } else { dir };
                Some(SurfacePoint {
                    x: add(c, scale(n, tube)),
                    normal: n,
                })
            }
            Geometry::Cylinder {
                inner,
                outer,
                height,
                sector,
            } => {
                let rxy = (p[0] * p[0] + p[1] * p[1]).sqrt();
                let dir = if rxy > 0.0 {
                    [p[0] / rxy, p[1] / rxy, 0.0]
                } else {
                    [1.0, 0.0, 0.0]
                };
                let z = p[2].clamp(0.0, height);
                let r = rxy.clamp(inner, outer);
                let cands = [
                    SurfacePoint {
                        x: [outer * dir[0], outer * dir[1], z],
                        normal: dir,
                    },
                    SurfacePoint {
                        x: [inner * dir[0], inner * dir[1], z],
                        normal: scale(dir, -1.0),
                    },
                    SurfacePoint {
                        x: [r * dir[0], r * dir[1], height],
                        normal: [0.0, 0.0, 1.0],
                    },
                    SurfacePoint {
                        x: [r * dir[0], r * dir[1], 0.0],
                        normal: [0.0, 0.0, -1.0],
                    },
                ];
                if sector < TAU - 1e-12 {
                    return None;
                }
                cands
                    .into_iter()
                    .min_by(|a, b| norm(sub(a.x, p)).total_cmp(&norm(sub(b.x, p))))
            }
            Geometry::Ellipsoid { semi } => {
                let (x, n) = ellipsoid_closest([p[0], p[1], p[2] - semi[2]], semi);
                Some(SurfacePoint {
                    x: [x[0], x[1], x[2] + semi[2]],
                    normal: n,
                })
            }
            Geometry::Shell { a, c, wall } => {
                let lift = |pt: [f64; 3]| [pt[0], pt[1], pt[2].max(0.0)];
                let mut cands = Vec::new();
                for (ea, ec, sign) in [(a, c, 1.0), (a - wall, c - wall, -1.0)] {
                    let (x, n) = ellipsoid_closest(lift(p), [ea, ea, ec]);
                    if x[2] >= 0.0 {
                        cands.push(SurfacePoint {
                            x,
                            normal: scale(n, sign),
                        });
                    }
                }
                let rxy = (p[0] * p[0] + p[1] * p[1]).sqrt();
                let dir = if rxy > 0.0 {
                    [p[0] / rxy, p[1] / rxy]
                } else {
                    [1.0, 0.0]
                };
                let r = rxy.clamp(a - wall, a);
                cands.push(SurfacePoint {
                    x: [r * dir[0], r * dir[1], 0.0],
                    normal: [0.0, 0.0, -1.0],
                });
                cands
                    .into_iter()
                    .min_by(|u, v| norm(sub(u.x, p)).total_cmp(&norm(sub(v.x, p))))
            }
            Geometry::Block { lo, hi, distortion } => {
                if distortion != 0.0 {
                    return None;
                }
                let inside = (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]);
                let mut x: [f64; 3] = std::array::from_fn(|j| p[j].clamp(lo[j], hi[j]));
                let mut n = [0.0; 3];
                if inside {
                    // the nearest face
                    let (mut bd, mut bk, mut bs) = (f64::INFINITY, 0, 1.0);
                    for k in 0..3 {
                        for (v, s) in [(lo[k], -1.0), (hi[k], 1.0)] {
                            let d = (p[k] - v).abs();
                            if d < bd {
                                (bd, bk, bs) = (d, k, s);
                            }
                        }
                    }
                    x[bk] = if bs > 0.0 { hi[bk] } else { lo[bk] };
                    n[bk] = bs;
                } else {
                    // outside: the clamped point; normal along the largest excess
                    let ex: [f64; 3] = std::array::from_fn(|k| p[k] - x[k]);
                    let k = (0..3)
                        .max_by(|&a, &b| ex[a].abs().total_cmp(&ex[b].abs()))
                        .unwrap_or(2);
                    n[k] = sgn(ex[k]);
                }
                Some(SurfacePoint { x, normal: n })
            }
        }
    }

    /// A representative normal check used in tests: the outward normal of the surface at
    /// `x` computed from the mesh-independent snap.
    pub fn normal_at(&self, x: [f64; 3]) -> Option<[f64; 3]> {
        self.snap(x).map(|s| s.normal)
    }
}

fn ring_s0() -> f64 {
    0.5
}
fn ball_s0() -> f64 {
    0.5
}
