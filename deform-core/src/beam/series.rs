//! Cancellation-free special functions of the curved-beam formulas (private).
//!
//! Each function below is a difference of nearly equal quantities when its argument is small;
//! for small arguments it is summed as a power series whose terms all have one sign (or, for
//! the trigonometric ones, alternate with rapidly falling magnitude), otherwise it is evaluated
//! directly, where the cancellation costs at most a factor of about 12 (3.5 bits).
//!
//! ```text
//! n(z)  = (1+z²) atanh z − z     = Σ_{k≥1} 4k z^{2k+1}/(4k²−1)
//! m1(z) = z − (1−z²) atanh z     = Σ_{k≥1} 2 z^{2k+1}/(4k²−1)
//! m2(z) = z + (1−z²) atanh z     (no cancellation)
//! w(z)  = atanh z − z            = Σ_{k≥1} z^{2k+1}/(2k+1)
//! q(z)  = −(z² + ln(1−z²))       = Σ_{k≥2} z^{2k}/k
//! f(x)  = x − sin x              = Σ_{k≥1} (−1)^{k+1} x^{2k+1}/(2k+1)!
//! icc(α)= ∫₀^α (1−cos φ)² dφ = 3α/2 − 2 sin α + sin 2α/4
//!       = Σ_{k≥2} (−1)^{k+1} (2 − 2^{2k−1}) α^{2k+1}/(2k+1)!
//! ```
//!
//! Reference: `refs/curved-beam.md` (b) "Cancellation-free form" and (e)1, (e)3 [paper's
//! quantities, our evaluation].

use crate::math::Real;

/// Below this z the z-functions are summed as series (terms fall like z²: at 0.5 about 30 terms).
const Z_SERIES: Real = 0.5;
/// Below this argument the trigonometric differences are summed as series.
const X_SERIES: Real = 1.0;
/// Series stop once a term is below this fraction of the running sum.
const TOL: Real = 1e-18;
/// Hard cap on series terms (never reached for the thresholds above).
const MAX_TERMS: usize = 200;

/// Sums `Σ_{k≥1} c(k) z^{2k+1}` for a positive coefficient sequence, until the terms vanish.
fn odd_series(z: Real, c: impl Fn(Real) -> Real) -> Real {
    let z2 = z * z;
    let mut power = z;
    let mut sum = 0.0;
    for k in 1..MAX_TERMS {
        power *= z2;
        let term = c(k as Real) * power;
        sum += term;
        if term <= TOL * sum {
            break;
        }
    }
    sum
}

/// n(z) = (1+z²) atanh z − z, for 0 ≤ z < 1 (N = 4R² n(z)).
pub(crate) fn n_of_z(z: Real) -> Real {
    if z < Z_SERIES {
        odd_series(z, |k| 4.0 * k / (4.0 * k * k - 1.0))
    } else {
        (1.0 + z * z) * z.atanh() - z
    }
}

/// m1(z) = z − (1−z²) atanh z, for 0 ≤ z < 1.
pub(crate) fn m1_of_z(z: Real) -> Real {
    if z < Z_SERIES {
        odd_series(z, |k| 2.0 / (4.0 * k * k - 1.0))
    } else {
        z - (1.0 - z) * (1.0 + z) * z.atanh()
    }
}

/// m2(z) = z + (1−z²) atanh z, for 0 ≤ z < 1 (a sum of positive terms).
pub(crate) fn m2_of_z(z: Real) -> Real {
    z + (1.0 - z) * (1.0 + z) * z.atanh()
}

/// w(z) = atanh z − z, for 0 ≤ z < 1.
pub(crate) fn w_of_z(z: Real) -> Real {
    if z < Z_SERIES {
        odd_series(z, |k| 1.0 / (2.0 * k + 1.0))
    } else {
        z.atanh() - z
    }
}

/// q(z) = −(z² + ln(1−z²)) = Σ_{k≥2} z^{2k}/k, for 0 ≤ z < 1.
pub(crate) fn q_of_z(z: Real) -> Real {
    let z2 = z * z;
    if z < Z_SERIES {
        let mut power = z2;
        let mut sum = 0.0;
        for k in 2..MAX_TERMS {
            power *= z2;
            let term = power / k as Real;
            sum += term;
            if term <= TOL * sum {
                break;
            }
        }
        sum
    } else {
        -(z2 + (-z2).ln_1p())
    }
}

/// Sums an alternating odd series `Σ_{k≥k0} (−1)^{k+1} c(k) x^{2k+1}/(2k+1)!`.
fn alternating_odd_factorial_series(x: Real, k0: usize, c: impl Fn(usize) -> Real) -> Real {
    let x2 = x * x;
    // x^{2k+1}/(2k+1)! for k = 0 is x.
    let mut power_over_factorial = x;
    let mut sum = 0.0;
    for k in 1..MAX_TERMS {
        let kk = k as Real;
        power_over_factorial *= x2 / ((2.0 * kk) * (2.0 * kk + 1.0));
        if k < k0 {
            continue;
        }
        let sign = if k % 2 == 1 { 1.0 } else { -1.0 };
        let term = sign * c(k) * power_over_factorial;
        sum += term;
        if term.abs() <= TOL * sum.abs() {
            break;
        }
    }
    sum
}

/// f(x) = x − sin x, accurate to a few ulps for every x ≥ 0 (odd in x).
pub(crate) fn x_minus_sin(x: Real) -> Real {
    if x.abs() < X_SERIES {
        alternating_odd_factorial_series(x, 1, |_| 1.0)
    } else {
        x - x.sin()
    }
}

/// icc(α) = ∫₀^α (1 − cos φ)² dφ = 3α/2 − 2 sin α + sin 2α / 4 (≈ α⁵/20 for small α).
pub(crate) fn one_minus_cos_squared_integral(alpha: Real) -> Real {
    if alpha.abs() < X_SERIES {
        alternating_odd_factorial_series(alpha, 2, |k| {
            let two_pow = (2.0 as Real).powi(2 * k as i32 - 1);
            2.0 - two_pow
        })
    } else {
        2.0 * x_minus_sin(alpha) - 0.25 * x_minus_sin(2.0 * alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: Real, b: Real) -> Real {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn series_and_direct_forms_agree_at_the_switch_point() {
        // At the threshold both branches are accurate to ~1e-15, so they must agree.
        let z = Z_SERIES * (1.0 - 1e-12);
        let direct_n = (1.0 + z * z) * z.atanh() - z;
        let direct_m1 = z - (1.0 - z) * (1.0 + z) * z.atanh();
        let direct_w = z.atanh() - z;
        let direct_q = -(z * z + (-z * z).ln_1p());
        assert!(rel(n_of_z(z), direct_n) < 1e-14);
        assert!(rel(m1_of_z(z), direct_m1) < 1e-14);
        assert!(rel(w_of_z(z), direct_w) < 1e-14);
        assert!(rel(q_of_z(z), direct_q) < 1e-14);
        let x = X_SERIES * (1.0 - 1e-12);
        assert!(rel(x_minus_sin(x), x - x.sin()) < 1e-14);
        let direct_icc = 1.5 * x - 2.0 * x.sin() + 0.25 * (2.0 * x).sin();
        assert!(rel(one_minus_cos_squared_integral(x), direct_icc) < 1e-13);
    }

    #[test]
    fn small_argument_leading_terms() {
        // Leading terms of the series, from the expansions in the module docs.
        let z: Real = 1e-6;
        assert!(rel(n_of_z(z), 4.0 / 3.0 * z.powi(3)) < 1e-11);
        assert!(rel(m1_of_z(z), 2.0 / 3.0 * z.powi(3)) < 1e-11);
        assert!(rel(w_of_z(z), z.powi(3) / 3.0) < 1e-11);
        assert!(rel(q_of_z(z), z.powi(4) / 2.0) < 1e-11);
        assert!(rel(m2_of_z(z), 2.0 * z) < 1e-11);
        let x: Real = 1e-5;
        assert!(rel(x_minus_sin(x), x.powi(3) / 6.0) < 1e-9);
        assert!(rel(one_minus_cos_squared_integral(x), x.powi(5) / 20.0) < 1e-9);
    }
}
