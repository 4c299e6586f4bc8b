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
//! The same solution moves the shell in its tangent plane, radially away from the load (Reissner's
//! stress function `phi = -(F R / 2 pi) (ker x + ln x)`, `x = rho / l`; the horizontal
//! displacement is the hoop strain times the radius, `u = rho (N_theta - nu N_rho) / (E t)`):
//!
//! ```text
//! u(rho) = rho R / (2 pi l^2 E t) [kei(x) + (1 + nu) g'(x) / x],   g'(x) = ker'(x) + 1 / x
//!        -> (1 + nu) F R / (2 pi E t rho)                         x >> 1: the membrane solution
//! ```
//!
//! (using `g'' + g'/x = -kei`, Kelvin's equation). Near the load `u` is small and points towards
//! it; beyond the dimple it is the membrane state that carries the load to the support: meridians
//! in compression, parallels in tension, the flanks pushed outward. On a dome this far field is
//! what moves most of the surface: at the half shell's flanks the finite-element model moves them
//! by 10-15 um/N, outward, where the dimple has decayed to nothing.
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

/// The derivative of the Kelvin function `ker'(x)`, `x > 0` (the derivative of Abramowitz &
/// Stegun 9.9.12 term by term; `-1/x` as `x -> 0`, 0 beyond [`KEI_CUTOFF`]).
#[must_use]
pub fn ker_derivative(x: Real) -> Real {
    if x.is_nan() || x <= 0.0 {
        return Real::NEG_INFINITY;
    }
    if x >= KEI_CUTOFF {
        return 0.0;
    }
    let q = 0.25 * x * x;
    let half = 0.5 * x;
    let gamma = 0.577_215_664_901_532_9;
    // ber = sum (-1)^k q^(2k) / ((2k)!)^2, bei = sum (-1)^k q^(2k+1) / ((2k+1)!)^2, and the
    // digamma sum of ker with psi(2k + 1) = -gamma + H_(2k)
    let (mut ber, mut dber, mut dbei, mut dtail) = (0.0, 0.0, 0.0, 0.0);
    let mut even = 1.0; // q^(2k) / ((2k)!)^2
    let mut sign = 1.0;
    let mut harmonic = 0.0; // H_(2k)
    for k in 0..40 {
        let n = 2 * k;
        let odd = even * q / (((n + 1) * (n + 1)) as Real); // q^(2k+1) / ((2k+1)!)^2
        ber += sign * even;
        // d/dx q^m = m q^(m-1) x / 2 = m (q^m / q) x / 2
        if k > 0 {
            dber += sign * n as Real * even / q * half;
            dtail += sign * (harmonic - gamma) * n as Real * even / q * half;
        }
        dbei += sign * (n + 1) as Real * odd / q * half;
        let next = odd * q / (((n + 2) * (n + 2)) as Real);
        if next.abs() < 1e-18 && odd.abs() < 1e-18 {
            break;
        }
        harmonic += 1.0 / (n + 1) as Real + 1.0 / (n + 2) as Real;
        even = next;
        sign = -sign;
    }
    -(half).ln() * dber - ber / x + std::f64::consts::FRAC_PI_4 * dbei + dtail
}

/// Reissner's shell under a point load (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLoadedShell {
    /// Deflection under the load per newton `w_0 / F` \[m/N\].
    pub compliance: Real,
    /// The decay length `l` \[m\].
    pub decay_length: Real,
    /// `R / (2 pi l^2 E t)` of the in-plane displacement \[1/N\].
    membrane: Real,
    /// Poisson's ratio.
    nu: Real,
}

impl PointLoadedShell {
    /// The shell of mid-surface radius `radius`, wall `wall` \[m\], of a material `e` \[Pa\],
    /// `nu`.
    #[must_use]
    pub fn new(radius: Real, wall: Real, e: Real, nu: Real) -> Self {
        let s = 1.0 - nu * nu;
        let decay_length = (radius * wall).sqrt() / (12.0 * s).powf(0.25);
        Self {
            compliance: radius * (3.0 * s).sqrt() / (4.0 * e * wall * wall),
            decay_length,
            membrane: radius / (2.0 * std::f64::consts::PI * decay_length.powi(2) * e * wall),
            nu,
        }
    }

    /// The in-plane displacement `u(rho) / F` \[m/N\], radially away from the load where
    /// positive (module docs); 0 at the load.
    #[must_use]
    pub fn in_plane(&self, rho: Real) -> Real {
        let x = rho / self.decay_length;
        if x.is_nan() || x <= 1e-9 {
            return 0.0;
        }
        let (kei, dker) = if x < KEI_CUTOFF {
            (kei(x), ker_derivative(x))
        } else {
            // the leading terms of ker + i kei = K0(x e^(i pi/4)) (Abramowitz & Stegun 9.10.3):
            // the tail is a few per mille of u here, the series stops at the cutoff
            let a = (std::f64::consts::PI / (2.0 * x)).sqrt() * (-x / 2f64.sqrt()).exp();
            let phase = x / 2f64.sqrt();
            (
                -a * (phase + std::f64::consts::FRAC_PI_8).sin(),
                -a * (phase - std::f64::consts::FRAC_PI_8).cos(),
            )
        };
        let g = dker + 1.0 / x;
        rho * self.membrane * (kei + (1.0 + self.nu) * g / x)
    }

    /// `w(rho) / w_0` in \[-0.06, 1\].
    #[must_use]
    pub fn profile(&self, rho: Real) -> Real {
        kei(rho / self.decay_length) / kei(0.0)
    }
}

/// Samples of [`PointLoadedShell::profile`] and [`PointLoadedShell::in_plane`] over
/// `rho < KEI_CUTOFF l`, read by linear interpolation: what a surface field of thousands of
/// targets reads instead of three Kelvin series per target (relative difference below 1e-3 of
/// the largest value; beyond the samples the exact values, which are cheap there). On the stack,
/// 4 KiB.
#[derive(Debug, Clone)]
pub struct SampledShell {
    shell: PointLoadedShell,
    step: Real,
    samples: [[Real; 2]; SHELL_SAMPLES],
}

/// Samples of a [`SampledShell`].
pub const SHELL_SAMPLES: usize = 257;

impl SampledShell {
    /// Samples `shell`.
    #[must_use]
    pub fn new(shell: &PointLoadedShell) -> Self {
        let step = KEI_CUTOFF * shell.decay_length / (SHELL_SAMPLES - 1) as Real;
        let mut samples = [[0.0; 2]; SHELL_SAMPLES];
        for (i, s) in samples.iter_mut().enumerate() {
            let rho = i as Real * step;
            *s = [shell.profile(rho), shell.in_plane(rho)];
        }
        Self {
            shell: *shell,
            step,
            samples,
        }
    }

    fn read(&self, rho: Real, k: usize) -> Option<Real> {
        let t = rho / self.step;
        if !(t >= 0.0 && t < (SHELL_SAMPLES - 1) as Real) {
            return None;
        }
        let i = t as usize;
        let f = t - i as Real;
        Some(self.samples[i][k] * (1.0 - f) + self.samples[i + 1][k] * f)
    }

    /// [`PointLoadedShell::profile`], sampled.
    #[must_use]
    pub fn profile(&self, rho: Real) -> Real {
        self.read(rho, 0).unwrap_or_else(|| self.shell.profile(rho))
    }

    /// [`PointLoadedShell::in_plane`], sampled.
    #[must_use]
    pub fn in_plane(&self, rho: Real) -> Real {
        self.read(rho, 1)
            .unwrap_or_else(|| self.shell.in_plane(rho))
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
    fn ker_derivative_matches_the_tables() {
        // mpmath 1.3: diff(lambda t: ker(0, t), x)
        for (x, v) in [
            (0.5, -1.819_799_753_317_35),
            (1.0, -0.694_603_891_100_691),
            (2.0, -0.106_600_965_881_053),
            (5.0, 0.017_193_403_828_393_1),
            (8.0, -0.000_879_724_099_141_472),
        ] {
            let d = ker_derivative(x);
            assert!((d - v).abs() < 1e-9, "ker'({x}) = {d} vs {v}");
        }
    }

    #[test]
    fn the_in_plane_field_is_the_membrane_solution_beyond_the_dimple() {
        let (r, t, e, nu) = (0.169, 0.010, 3.0e6, 0.47);
        let s = PointLoadedShell::new(r, t, e, nu);
        assert_eq!(s.in_plane(0.0), 0.0);
        // a cap of radius rho carries F by meridians at slope rho / R: N = -F R / (2 pi rho^2),
        // the parallels' tension is as large, and u = rho (1 + nu) N / (E t)
        // (the bending tail decays as exp(-x / sqrt 2))
        for (x, tolerance) in [(12.0, 1e-2), (20.0, 1e-4), (30.0, 1e-6)] {
            let rho = x * s.decay_length;
            let membrane = (1.0 + nu) * r / (2.0 * std::f64::consts::PI * e * t * rho);
            let u = s.in_plane(rho);
            assert!(
                (u / membrane - 1.0).abs() < tolerance,
                "x {x}: {u} vs {membrane}"
            );
        }
        // continuous across the series cutoff
        let (below, above) = (
            s.in_plane((KEI_CUTOFF - 1e-9) * s.decay_length),
            s.in_plane((KEI_CUTOFF + 1e-9) * s.decay_length),
        );
        assert!((below / above - 1.0).abs() < 5e-3, "{below} vs {above}");
        // towards the load inside the dimple, away from it beyond
        assert!(s.in_plane(0.3 * s.decay_length) < 0.0);
        assert!(s.in_plane(3.0 * s.decay_length) > 0.0);
    }

    #[test]
    fn the_samples_read_as_the_series() {
        let s = PointLoadedShell::new(0.169, 0.010, 3.0e6, 0.47);
        let t = SampledShell::new(&s);
        let top = (0..2000)
            .map(|i| s.in_plane(i as Real * 1e-4).abs())
            .fold(0.0, Real::max);
        for i in 0..2000 {
            let rho = i as Real * 1.3e-4;
            assert!(
                (t.profile(rho) - s.profile(rho)).abs() < 1e-3,
                "profile at {rho}"
            );
            assert!(
                (t.in_plane(rho) - s.in_plane(rho)).abs() < 1e-3 * top,
                "in-plane at {rho}: {} vs {}",
                t.in_plane(rho),
                s.in_plane(rho)
            );
        }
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
