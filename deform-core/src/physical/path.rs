//! Planar curved and straight beams by Castigliano's theorem: the compliance of a cantilever
//! along an arbitrary plane curve, clamped at one end, and the displacement field along it, by
//! the unit-load method (bending, axial and shear energy).
//!
//! # Model
//!
//! A beam runs along the plane curve `x(t)`, `t` in \[0, 1\], from its loaded end `x(0)` to its
//! clamp `x(1)`. A load `L = (F_1, F_2, M)` (force in the plane \[N\], couple about the plane's
//! normal \[N m\], counter-clockwise positive) applied at `x(t_b)` loads every section between
//! `t_b` and the clamp with
//!
//! ```text
//! m(s) = M + (x_b - x_s) x F        bending moment        (2-D cross product a x b = a1 b2 - a2 b1)
//! n(s) = F . tau_s                   axial force            (tau_s the unit tangent towards the clamp)
//! v(s) = F . nu_s                    shear force            (nu_s = tau_s rotated by +90 degrees)
//! ```
//!
//! i.e. `(m, n, v) = B_s(x_b) L` with `B_s(a)` the 3x3 matrix of rows `(-(a - x_s)_2, (a - x_s)_1, 1)`,
//! `(tau_1, tau_2, 0)`, `(nu_1, nu_2, 0)`. The complementary energy `1/2 sum ds (m^2/EI + n^2/EA +
//! k v^2/GA)` gives, by Castigliano / the unit-load method, the displacement and rotation
//! `(u_1, u_2, theta)` at `x(t_a)` per load at `x(t_b)`:
//!
//! ```text
//! W(t_a, t_b) = int_{max(t_a, t_b)}^{1} B_s(x_a)^T D B_s(x_b) ds,     D = diag(1/EI, 1/EA, k/GA)
//! ```
//!
//! (symmetric in a and b: Maxwell-Betti reciprocity). `W(0, 0)` is the 3x3 compliance of the
//! loaded end. The integral is the midpoint rule over [`SEGMENTS`] pieces of the loaded span, so
//! nothing is stored: a beam is a closed-form curve ([`Arc`]) evaluated on the fly.
//!
//! **Out of the plane.** A load `(F, M_1, M_2)` at `x(t_b)` (force along the plane's normal
//! `e_3`, couples about `e_1`, `e_2`) gives each section the moment `M = (x_b - x_s) x F e_3 +
//! (M_1, M_2)` in the plane: bending `m_b = M . nu_s`, torsion `t = M . tau_s`, and shear `F`:
//!
//! ```text
//! W_o(t_a, t_b) = int B_o(x_a)^T D_o B_o(x_b) ds,   D_o = diag(1/EI, 1/GJ, k/GA)
//! B_o(a) rows: (nu_1 r_2 - nu_2 r_1, nu_1, nu_2), (tau_1 r_2 - tau_2 r_1, tau_1, tau_2), (1, 0, 0),
//!              r = a - x_s
//! ```
//!
//! giving `(w, theta_1, theta_2)` at `x(t_a)` (Roark table 10: a quarter ring clamped at one
//! end deflects `F R^3 (pi/4 / EI + (3 pi/4 - 2) / GJ)` under an end load; the tests check it).
//!
//! **A clamp that gives.** A clamp held by a patch of an elastic body, not by a rigid wall,
//! turns a little under the moment it carries: out of the plane, rotational compliances `c_b`
//! (about `nu`) and `c_t` (about `tau`) at the clamp's section `x(1)` add the point term
//! `B_o(x_a)^T diag(c_b, c_t, c_v) B_o(x_b)` at `s = x(1)` to `W_o`
//! ([`BeamSection::clamp_out_of_plane`]; zero: a rigid clamp).
//!
//! For a circular arc of radius `R` with bending only this is the classical thin-ring theory
//! (Timoshenko, *Strength of Materials* I §83-84; Roark, *Formulas for Stress and Strain*,
//! table 9), which the tests check.
//!
//! # Units
//!
//! \[m\], \[N\], \[N m\], \[rad\]; compliances in \[m/N\], \[1/N\] and \[1/(N m)\].
use crate::math::{Mat3, Real, Vec2};

/// Midpoint-rule pieces of every span integral (the relative error of a smooth arc is about
/// `(span / SEGMENTS)^2 / 24`: 1e-4 for a half ring).
pub const SEGMENTS: usize = 96;

/// The flexibilities of a uniform cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamSection {
    /// `1 / (E I)` \[1/(N m^2)\].
    pub bending: Real,
    /// `1 / (E A)` \[1/N\].
    pub axial: Real,
    /// `k / (G A)` \[1/N\] (`k` the shear coefficient: 10/9 for a solid circle, 6/5 for a
    /// rectangle).
    pub shear: Real,
    /// `1 / (G J)` \[1/(N m^2)\] (torsion, for loads out of the plane).
    pub torsion: Real,
    /// The clamp's out-of-plane compliances `(c_b, c_t, c_v)`: rotation about `nu` and about
    /// `tau` per moment \[1/(N m)\], deflection per shear force \[m/N\] (module docs, "A clamp
    /// that gives"); zeros for a rigid clamp.
    pub clamp_out_of_plane: [Real; 3],
}

impl BeamSection {
    /// A solid circular section of radius `r` of a material with Young's modulus `e` \[Pa\]
    /// and Poisson's ratio `nu`.
    #[must_use]
    pub fn circle(r: Real, e: Real, nu: Real) -> Self {
        let area = std::f64::consts::PI * r * r;
        let inertia = 0.25 * area * r * r;
        let g = e / (2.0 * (1.0 + nu));
        Self {
            bending: 1.0 / (e * inertia),
            axial: 1.0 / (e * area),
            shear: 10.0 / 9.0 / (g * area),
            torsion: 1.0 / (g * 2.0 * inertia),
            clamp_out_of_plane: [0.0; 3],
        }
    }

    /// Bending only (the thin-beam limit): axial, shear and torsion flexibility zero.
    #[must_use]
    pub fn bending_only(ei: Real) -> Self {
        Self {
            bending: 1.0 / ei,
            axial: 0.0,
            shear: 0.0,
            torsion: 0.0,
            clamp_out_of_plane: [0.0; 3],
        }
    }
}

/// A circular arc of radius `radius` about the plane's origin, from the loaded end at polar
/// angle `from` to the clamp at `to` \[rad\] (either direction); points are
/// `radius (cos psi, sin psi)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Radius \[m\].
    pub radius: Real,
    /// Polar angle of the loaded end \[rad\].
    pub from: Real,
    /// Polar angle of the clamp \[rad\].
    pub to: Real,
    /// The cross-section.
    pub section: BeamSection,
}

impl Arc {
    /// The polar angle at parameter `t` in \[0, 1\].
    #[must_use]
    pub fn angle(&self, t: Real) -> Real {
        self.from + t * (self.to - self.from)
    }

    /// The point at parameter `t` \[m\].
    #[must_use]
    pub fn point(&self, t: Real) -> Vec2 {
        let psi = self.angle(t);
        Vec2::new(psi.cos(), psi.sin()) * self.radius
    }

    /// The parameter of polar angle `psi` (not clamped to \[0, 1\]).
    #[must_use]
    pub fn parameter(&self, psi: Real) -> Real {
        (psi - self.from) / (self.to - self.from)
    }

    /// `W(t_a, t_b)` (module docs): the displacement and rotation `(u_1, u_2, theta)` at
    /// `x(t_a)` per unit load `(F_1, F_2, M)` at `x(t_b)`. Zero when either point lies at or
    /// beyond the clamp.
    #[must_use]
    pub fn flexibility(&self, t_a: Real, t_b: Real) -> Mat3 {
        let s = &self.section;
        self.unit_load(t_a, t_b, [s.bending, s.axial, s.shear], [0.0; 3], influence)
    }

    /// `W_o(t_a, t_b)` (module docs, "Out of the plane"): the deflection out of the plane and
    /// the rotations about the plane's axes `(w, theta_1, theta_2)` at `x(t_a)` per unit load
    /// `(F, M_1, M_2)` at `x(t_b)` (force along the plane's normal, couples about its axes). Zero
    /// when either point lies at or beyond the clamp.
    #[must_use]
    pub fn out_of_plane_flexibility(&self, t_a: Real, t_b: Real) -> Mat3 {
        let s = &self.section;
        self.unit_load(
            t_a,
            t_b,
            [s.bending, s.torsion, s.shear],
            s.clamp_out_of_plane,
            out_of_plane_influence,
        )
    }

    /// `int_{max(t_a, t_b)}^1 B(x_a)^T diag(flex) B(x_b) ds` by the midpoint rule over
    /// [`SEGMENTS`] pieces, plus the clamp's point term `B(x_a)^T diag(clamp) B(x_b)` at `x(1)`,
    /// for the section-force influence `B` (in or out of the plane).
    fn unit_load(
        &self,
        t_a: Real,
        t_b: Real,
        flex: [Real; 3],
        clamp: [Real; 3],
        b_of: fn(&Vec2, &Vec2, &Vec2, &Vec2) -> Mat3,
    ) -> Mat3 {
        let start = t_a.max(t_b).max(0.0);
        if start >= 1.0 {
            return Mat3::zeros();
        }
        let (a, b) = (self.point(t_a), self.point(t_b));
        let dt = (1.0 - start) / SEGMENTS as Real;
        let d = Mat3::from_diagonal(&nalgebra::Vector3::from(flex)) * self.piece_length(dt);
        let (x, tau, nu) = self.section_at(1.0);
        let c = Mat3::from_diagonal(&nalgebra::Vector3::from(clamp));
        let mut w = b_of(&a, &x, &tau, &nu).transpose() * c * b_of(&b, &x, &tau, &nu);
        for i in 0..SEGMENTS {
            let (x, tau, nu) = self.section_at(start + (i as Real + 0.5) * dt);
            w += b_of(&a, &x, &tau, &nu).transpose() * d * b_of(&b, &x, &tau, &nu);
        }
        w
    }

    /// The section at parameter `t`: its centre `x`, the unit tangent `tau` towards the clamp and
    /// `nu` (`tau` turned by +90 degrees).
    fn section_at(&self, t: Real) -> (Vec2, Vec2, Vec2) {
        let (sin, cos) = self.angle(t).sin_cos();
        let tau = Vec2::new(-sin, cos) * (self.to - self.from).signum();
        (
            Vec2::new(cos, sin) * self.radius,
            tau,
            Vec2::new(-tau.y, tau.x),
        )
    }

    /// The arc length of a parameter step `dt` \[m\].
    fn piece_length(&self, dt: Real) -> Real {
        self.radius * (self.to - self.from).abs() * dt
    }
}

impl Arc {
    /// `W(t_i, 0)` and `W_o(t_i, 0)` at the `n + 1` stations `t_i = i / n` (`w.len()` and
    /// `w_o.len()` must be `n + 1`), by one sweep from the clamp: `B_s(a)` is affine in `a`, so
    /// both integrals are running sums of `a`-free terms (midpoint rule, [`STATION_PIECES`]
    /// pieces between stations). What the surface field evaluates thousands of targets from.
    pub fn station_fields(&self, w: &mut [Mat3], w_o: &mut [Mat3]) {
        let n = w.len().min(w_o.len()).saturating_sub(1);
        if n == 0 {
            return;
        }
        let b = self.point(0.0);
        let pieces = n * STATION_PIECES;
        let dt = 1.0 / pieces as Real;
        let ds = self.piece_length(dt);
        let sec = &self.section;
        let d =
            Mat3::from_diagonal(&nalgebra::Vector3::new(sec.bending, sec.axial, sec.shear)) * ds;
        let d_o =
            Mat3::from_diagonal(&nalgebra::Vector3::new(sec.bending, sec.torsion, sec.shear)) * ds;
        let origin = Vec2::zeros();
        let mut sums = StationSums::default();
        let station = |i: usize| self.point(i as Real / n as Real);
        (w[n], w_o[n]) = sums.at(&station(n));
        // the clamp's point term (out of the plane), for every station before it
        let (x, tau, nu) = self.section_at(1.0);
        let db_o = Mat3::from_diagonal(&nalgebra::Vector3::from(sec.clamp_out_of_plane))
            * out_of_plane_influence(&b, &x, &tau, &nu);
        sums.s_o += out_of_plane_influence(&origin, &x, &tau, &nu).transpose() * db_o;
        sums.p_o += Row3::new(nu.x, tau.x, 0.0) * db_o;
        sums.q_o += Row3::new(nu.y, tau.y, 0.0) * db_o;
        for k in (0..pieces).rev() {
            let (x, tau, nu) = self.section_at((k as Real + 0.5) * dt);
            let db = d * influence(&b, &x, &tau, &nu);
            sums.s += influence(&origin, &x, &tau, &nu).transpose() * db;
            sums.r += db.row(0);
            let db_o = d_o * out_of_plane_influence(&b, &x, &tau, &nu);
            sums.s_o += out_of_plane_influence(&origin, &x, &tau, &nu).transpose() * db_o;
            sums.p_o += Row3::new(nu.x, tau.x, 0.0) * db_o;
            sums.q_o += Row3::new(nu.y, tau.y, 0.0) * db_o;
            if k % STATION_PIECES == 0 {
                let i = k / STATION_PIECES;
                (w[i], w_o[i]) = sums.at(&station(i));
            }
        }
    }
}

type Row3 = nalgebra::RowVector3<Real>;

/// The running sums of [`Arc::station_fields`], from the clamp to the current station: `B_s(a)`
/// is `B_s(0)` plus `a` in its first row (in the plane) or its first column (out of it), so
/// `W(a) = S + (-a_2, a_1, 0)^T R` and `W_o(a) = S_o + e_0 (a_2 P_o - a_1 Q_o)`.
#[derive(Default)]
struct StationSums {
    s: Mat3,
    r: Row3,
    s_o: Mat3,
    p_o: Row3,
    q_o: Row3,
}

impl StationSums {
    fn at(&self, a: &Vec2) -> (Mat3, Mat3) {
        let w = self.s + nalgebra::Vector3::new(-a.y, a.x, 0.0) * self.r;
        let mut w_o = self.s_o;
        let row = self.p_o * a.y - self.q_o * a.x;
        for j in 0..3 {
            w_o[(0, j)] += row[j];
        }
        (w, w_o)
    }
}

/// Midpoint pieces between two stations of [`Arc::station_fields`].
pub const STATION_PIECES: usize = 4;

/// `B_o(a)` of the module docs: the bending moment about `nu`, the torque about `tau` and the
/// shear at `x` per unit out-of-plane load `(F, M_1, M_2)` at `a`.
fn out_of_plane_influence(a: &Vec2, x: &Vec2, tau: &Vec2, nu: &Vec2) -> Mat3 {
    let r = a - x;
    Mat3::new(
        nu.x * r.y - nu.y * r.x,
        nu.x,
        nu.y,
        tau.x * r.y - tau.y * r.x,
        tau.x,
        tau.y,
        1.0,
        0.0,
        0.0,
    )
}

/// `B_s(a)` of the module docs: section forces `(m, n, v)` at `x` per unit load at `a`.
fn influence(a: &Vec2, x: &Vec2, tau: &Vec2, nu: &Vec2) -> Mat3 {
    let r = a - x;
    Mat3::new(-r.y, r.x, 1.0, tau.x, tau.y, 0.0, nu.x, nu.y, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Roark table 9 / Timoshenko: a quarter ring clamped at one end, loaded at the other
    /// (thin, bending only): radial load: u_r = F R^3 pi/(4 EI); rotation per couple:
    /// theta = M R (pi/2) / EI.
    #[test]
    fn a_quarter_ring_matches_thin_ring_theory() {
        let (r, ei) = (0.06, 0.02);
        let arc = Arc {
            radius: r,
            from: 0.0,
            to: PI / 2.0,
            section: BeamSection::bending_only(ei),
        };
        let w = arc.flexibility(0.0, 0.0);
        // the tip at (R, 0), clamp at (0, R): a force along e_1 (radial)
        let radial = w[(0, 0)];
        let exact = PI / 4.0 * r * r * r / ei;
        assert!((radial / exact - 1.0).abs() < 1e-4, "{radial} vs {exact}");
        let rot = w[(2, 2)];
        assert!((rot / (r * PI / 2.0 / ei) - 1.0).abs() < 1e-12);
        // tangential: (3 pi / 4 - 2) R^3 / EI
        let tang = w[(1, 1)];
        let exact_t = (3.0 * PI / 4.0 - 2.0) * r * r * r / ei;
        assert!((tang / exact_t - 1.0).abs() < 1e-4, "{tang} vs {exact_t}");
        // reciprocity and positive definiteness
        assert!((w - w.transpose()).norm() < 1e-12 * w.norm());
        assert!(w.symmetric_eigen().eigenvalues.iter().all(|l| *l > 0.0));
    }

    /// A ring pinched by two opposite forces (Timoshenko §84): held at the bottom, the two
    /// half rings join at the top without rotation; the top moves by (pi/4 - 2/pi) F R^3/EI
    /// and the ends of the horizontal diameter move apart by (2/pi - 1/2) F R^3 / EI.
    /// Roark table 10: a quarter ring clamped at one end under an out-of-plane end load F
    /// deflects `F R^3 (pi/4 / EI + (3 pi/4 - 2) / GJ)`; reciprocity holds.
    #[test]
    fn a_quarter_ring_out_of_plane_matches_roark() {
        let (r, ei, gj) = (0.06, 0.02, 0.015);
        let section = BeamSection {
            torsion: 1.0 / gj,
            ..BeamSection::bending_only(ei)
        };
        let arc = Arc {
            radius: r,
            from: 0.0,
            to: PI / 2.0,
            section,
        };
        let w = arc.out_of_plane_flexibility(0.0, 0.0);
        let expected = r.powi(3) * (PI / 4.0 / ei + (0.75 * PI - 2.0) / gj);
        assert!(
            (w[(0, 0)] / expected - 1.0).abs() < 1e-3,
            "{} vs {expected}",
            w[(0, 0)]
        );
        let ab = arc.out_of_plane_flexibility(0.3, 0.7);
        let ba = arc.out_of_plane_flexibility(0.7, 0.3);
        assert!((ab - ba.transpose()).norm() < 1e-9 * ab.norm());
        assert!(w.symmetric_eigenvalues().iter().all(|e| *e > 0.0));
        // a clamp that turns: the end load's torque at the clamp is F R (the clamp at (0, R)
        // with tangent -e_1, the load at (R, 0)), its bending moment about nu is F R too, so the
        // end deflects by (c_b + c_t) F R^2 more; reciprocity still holds
        let (c_b, c_t) = (0.3, 0.7);
        let given = Arc {
            section: BeamSection {
                clamp_out_of_plane: [c_b, c_t, 0.0],
                ..section
            },
            ..arc
        };
        let wg = given.out_of_plane_flexibility(0.0, 0.0);
        let extra = wg[(0, 0)] - w[(0, 0)];
        assert!(
            (extra / ((c_b + c_t) * r * r) - 1.0).abs() < 1e-9,
            "{extra} vs {}",
            (c_b + c_t) * r * r
        );
        let ab = given.out_of_plane_flexibility(0.3, 0.7);
        let ba = given.out_of_plane_flexibility(0.7, 0.3);
        assert!((ab - ba.transpose()).norm() < 1e-9 * ab.norm());
        assert!(wg.symmetric_eigenvalues().iter().all(|e| *e > 0.0));
        // in the plane nothing changes
        assert_eq!(given.flexibility(0.0, 0.0), arc.flexibility(0.0, 0.0));
    }

    /// The stations of one sweep are the per-point integrals (to the midpoint rule's error).
    #[test]
    fn station_fields_match_the_direct_integrals() {
        let arc = Arc {
            radius: 0.06,
            from: 0.4,
            to: 2.0 * PI - 0.3,
            section: BeamSection {
                clamp_out_of_plane: [0.4, 0.9, 1e-4],
                ..BeamSection::circle(0.01, 3.0e6, 0.47)
            },
        };
        let n = 16;
        let (mut w, mut w_o) = (vec![Mat3::zeros(); n + 1], vec![Mat3::zeros(); n + 1]);
        arc.station_fields(&mut w, &mut w_o);
        for i in 0..=n {
            let t = i as Real / n as Real;
            let (d, d_o) = (
                arc.flexibility(t, 0.0),
                arc.out_of_plane_flexibility(t, 0.0),
            );
            let scale = arc.flexibility(0.0, 0.0).norm();
            let scale_o = arc.out_of_plane_flexibility(0.0, 0.0).norm();
            assert!(
                (w[i] - d).norm() < 1e-3 * scale,
                "station {i}: {} vs {d}",
                w[i]
            );
            assert!(
                (w_o[i] - d_o).norm() < 1e-3 * scale_o,
                "station {i}: {} vs {d_o}",
                w_o[i]
            );
        }
        assert_eq!(w[n], Mat3::zeros(), "nothing loads the clamp");
    }

    #[test]
    fn two_half_rings_give_the_pinched_ring() {
        let (r, ei) = (0.06, 0.02);
        let s = BeamSection::bending_only(ei);
        // clamp at psi = -pi/2 (bottom), load at +pi/2 (top), both ways round
        let a = Arc {
            radius: r,
            from: PI / 2.0,
            to: -PI / 2.0,
            section: s,
        };
        let b = Arc {
            radius: r,
            from: PI / 2.0,
            to: 1.5 * PI,
            section: s,
        };
        let ka = a.flexibility(0.0, 0.0).try_inverse().unwrap();
        let kb = b.flexibility(0.0, 0.0).try_inverse().unwrap();
        let c = (ka + kb).try_inverse().unwrap();
        let top = c[(1, 1)];
        let k = r * r * r / ei;
        assert!(
            (top / ((PI / 4.0 - 2.0 / PI) * k) - 1.0).abs() < 1e-3,
            "{top}"
        );
        // the side point of beam a, at psi = 0 (t = 1/2), under a unit downward force
        let load = ka * c * nalgebra::Vector3::new(0.0, -1.0, 0.0);
        let side = a.flexibility(0.5, 0.0) * load;
        assert!(side.x > 0.0, "the side bulges outward: {side}");
        assert!(
            (side.x / (0.5 * (2.0 / PI - 0.5) * k) - 1.0).abs() < 2e-3,
            "{side}"
        );
    }
}
