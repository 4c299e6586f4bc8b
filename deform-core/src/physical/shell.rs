//! A thin shell under a point load (Reissner's shallow-shell solution) and the Kelvin function
//! `kei` its deflection follows.
//!
//! # Model
//!
//! A shallow shell of mid-surface radius `R`, wall `t`, Young's modulus `E` and Poisson's ratio
//! `nu`, loaded by a normal force `F` at a point, deflects under the load by
//!
//! ```text
//! w_0 = F R sqrt(3 (1 - nu^2)) / (4 E t^2)                        (Reissner 1946)
//! w(rho) = w_0 kei(rho / l) / kei(0),   l = sqrt(R t) / (12 (1 - nu^2))^(1/4),   kei(0) = -pi/4
//! ```
//!
//! at a distance `rho` from the load: a dimple of radius about `3 l` that decays with a small
//! ripple. The load is carried by bending and membrane action together: meridian beams alone
//! (the paper's skeleton) are far softer than this.
//!
//! # References
//!
//! E. Reissner, "Stresses and small displacements of shallow spherical shells", J. Math. Phys.
//! 25 (1946); S. Timoshenko and S. Woinowsky-Krieger, *Theory of Plates and Shells*, 2nd ed.,
//! §§ 98, 117; M. Abramowitz and I. Stegun, *Handbook of Mathematical Functions* 9.9.12 (kei).
use crate::math::Real;

/// Beyond this argument `kei(x)/kei(0)` is below 1e-3 and is taken as zero (the series loses
/// digits past it).
pub const KEI_CUTOFF: Real = 10.0;

/// The Kelvin function `kei(x)`, `x >= 0` (Abramowitz & Stegun 9.9.12, summed to round-off;
/// `-pi/4` at 0, 0 beyond [`KEI_CUTOFF`]).
#[must_use]
pub fn kei(x: Real) -> Real {
    if x.is_nan() || x <= 0.0 {
        return -std::f64::consts::FRAC_PI_4;
    }
    if x >= KEI_CUTOFF {
        return 0.0;
    }
    let q = 0.25 * x * x;
    let (mut ber, mut bei, mut tail) = (0.0, 0.0, 0.0);
    // term_k = q^(2k) / ((2k)!)^2 and q^(2k+1) / ((2k+1)!)^2
    let mut even = 1.0;
    let mut sign = 1.0;
    // digamma at integer n: psi(n) = -gamma + sum_{m < n} 1/m
    let gamma = 0.577_215_664_901_532_9;
    let mut harmonic = 0.0; // sum_{m=1}^{2k+1} 1/m, kept incrementally
    for k in 0..40 {
        let n = 2 * k;
        let odd = even * q / (((n + 1) * (n + 1)) as Real);
        ber += sign * even;
        bei += sign * odd;
        if k == 0 {
            harmonic = 1.0;
        } else {
            harmonic += 1.0 / n as Real + 1.0 / (n + 1) as Real;
        }
        tail += sign * (harmonic - gamma) * odd;
        let next = odd * q / (((n + 2) * (n + 2)) as Real);
        if next.abs() < 1e-18 && odd.abs() < 1e-18 {
            break;
        }
        even = next;
        sign = -sign;
    }
    -(0.5 * x).ln() * bei - std::f64::consts::FRAC_PI_4 * ber + tail
}

/// Reissner's shell under a point load (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLoadedShell {
    /// Deflection under the load per newton `w_0 / F` \[m/N\].
    pub compliance: Real,
    /// The decay length `l` \[m\].
    pub decay_length: Real,
}

impl PointLoadedShell {
    /// The shell of mid-surface radius `radius`, wall `wall` \[m\], of a material `e` \[Pa\],
    /// `nu`.
    #[must_use]
    pub fn new(radius: Real, wall: Real, e: Real, nu: Real) -> Self {
        let s = 1.0 - nu * nu;
        Self {
            compliance: radius * (3.0 * s).sqrt() / (4.0 * e * wall * wall),
            decay_length: (radius * wall).sqrt() / (12.0 * s).powf(0.25),
        }
    }

    /// `w(rho) / w_0` in \[-0.06, 1\].
    #[must_use]
    pub fn profile(&self, rho: Real) -> Real {
        kei(rho / self.decay_length) / kei(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kei_matches_the_tables() {
        // Abramowitz & Stegun table 9.12 (and mpmath's kei to 15 digits): kei(1) =
        // -0.494 994 64, kei(2) = -0.202 400 07, kei(5) = 0.011 187 59 (its first sign change
        // lies near x = 3.9)
        for (x, v) in [
            (1.0, -0.494_994_64),
            (2.0, -0.202_400_07),
            (5.0, 0.011_187_59),
        ] {
            assert!((kei(x) - v).abs() < 1e-8, "kei({x}) = {} vs {v}", kei(x));
        }
        assert!((kei(0.0) + std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        // continuous at 0 (x ln x -> 0)
        assert!((kei(1e-6) + std::f64::consts::FRAC_PI_4).abs() < 1e-9);
    }

    #[test]
    fn the_dimple_is_largest_under_the_load_and_decays() {
        let s = PointLoadedShell::new(0.165, 0.010, 3.0e6, 0.47);
        assert!((s.profile(0.0) - 1.0).abs() < 1e-15);
        let mut last = 1.0;
        for i in 1..30 {
            let p = s.profile(i as Real * 0.1 * s.decay_length);
            assert!(p < last, "monotone over the dimple");
            last = p;
        }
        assert!(s.profile(6.0 * s.decay_length).abs() < 0.02);
        // thinner walls are softer: w_0 ~ 1/t^2
        let thin = PointLoadedShell::new(0.165, 0.005, 3.0e6, 0.47);
        assert!((thin.compliance / s.compliance - 4.0).abs() < 1e-12);
    }
}
