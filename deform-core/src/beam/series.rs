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
//! g(z)  = Y/n − Û/(16 m1 m2) = [16 m1 m2 Y − n Û] / (16 n m1 m2)
//!         (both terms ≈ 3/z³, g = O(1/z): the numerator's z⁴ terms cancel exactly, so for
//!          small z it is formed as a truncated power series with that coefficient set to 0)
//! ```
//!
//! Reference: docs/model.md §4.2 "Cancellation-free form" and §4.5 items 1 and 3 [paper's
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

/// Below this z the arm gap g(z) is formed from power series (degree ≤ [`GAP_DEGREE`]).
const Z_GAP: Real = 0.05;
/// Highest power of z kept in the gap series: relative truncation (z²)^9 < 1e-20 at Z_GAP.
const GAP_DEGREE: usize = 26;

type Poly = [Real; GAP_DEGREE + 1];

/// Product of two power series in z, truncated at [`GAP_DEGREE`].
fn poly_mul(a: &Poly, b: &Poly) -> Poly {
    let mut c = [0.0; GAP_DEGREE + 1];
    for (i, &ai) in a.iter().enumerate() {
        if ai == 0.0 {
            continue;
        }
        for (j, &bj) in b.iter().enumerate().take(GAP_DEGREE + 1 - i) {
            c[i + j] += ai * bj;
        }
    }
    c
}

/// Evaluates a power series at z (Horner).
fn poly_eval(a: &Poly, z: Real) -> Real {
    a.iter().rev().fold(0.0, |acc, &c| acc * z + c)
}

/// g(z) = Y/n − Û/(16 m1 m2), the bending gap between the F2 field (through O) and the couple
/// −r0 F2 that moves the force to the centroid, with Y = 2 + y2 z² + y4 z⁴ and
/// Û = 32z + 8[(1+μ)(w(1−z²)² − z³(2−z²)) + (1−μ)(w(1+z²) − z q)].
///
/// `u_hat`, `n`, `m12` are the caller's Û, n(z), m1(z) m2(z), used above [`Z_GAP`].
pub(crate) fn arm_gap(
    z: Real,
    mu: Real,
    y2: Real,
    y4: Real,
    u_hat: Real,
    n: Real,
    m12: Real,
) -> Real {
    let y = 2.0 + y2 * z * z + y4 * z * z * z * z;
    if z >= Z_GAP {
        return y / n - u_hat / (16.0 * m12);
    }
    let mut n_s = [0.0; GAP_DEGREE + 1];
    let mut m1_s = [0.0; GAP_DEGREE + 1];
    let mut w_s = [0.0; GAP_DEGREE + 1];
    let mut q_s = [0.0; GAP_DEGREE + 1];
    let mut k = 1;
    while 2 * k < GAP_DEGREE {
        let kk = k as Real;
        n_s[2 * k + 1] = 4.0 * kk / (4.0 * kk * kk - 1.0);
        m1_s[2 * k + 1] = 2.0 / (4.0 * kk * kk - 1.0);
        w_s[2 * k + 1] = 1.0 / (2.0 * kk + 1.0);
        if k >= 2 {
            q_s[2 * k] = 1.0 / kk;
        }
        k += 1;
    }
    let mut m2_s = m1_s.map(|c| -c);
    m2_s[1] = 2.0;
    let mut y_s = [0.0; GAP_DEGREE + 1];
    y_s[0] = 2.0;
    y_s[2] = y2;
    y_s[4] = y4;
    // Û as a series.
    let mut one_m_z2_sq = [0.0; GAP_DEGREE + 1];
    one_m_z2_sq[0] = 1.0;
    one_m_z2_sq[2] = -2.0;
    one_m_z2_sq[4] = 1.0;
    let mut one_p_z2 = [0.0; GAP_DEGREE + 1];
    one_p_z2[0] = 1.0;
    one_p_z2[2] = 1.0;
    let g1 = poly_mul(&w_s, &one_m_z2_sq);
    let g2 = poly_mul(&w_s, &one_p_z2);
    let mut u_s = [0.0; GAP_DEGREE + 1];
    for p in 0..=GAP_DEGREE {
        let mut c1 = g1[p];
        if p == 3 {
            c1 -= 2.0;
        }
        if p == 5 {
            c1 += 1.0;
        }
        // z q shifts q up by one power.
        let zq = if p >= 1 { q_s[p - 1] } else { 0.0 };
        u_s[p] = 8.0 * ((1.0 + mu) * c1 + (1.0 - mu) * (g2[p] - zq));
    }
    u_s[1] += 32.0;
    let lhs = poly_mul(&poly_mul(&m1_s, &m2_s), &y_s).map(|c| 16.0 * c);
    let rhs = poly_mul(&n_s, &u_s);
    let mut num = [0.0; GAP_DEGREE + 1];
    for p in 0..=GAP_DEGREE {
        num[p] = lhs[p] - rhs[p];
    }
    // Exactly: the z⁴ coefficients are 16·(2/3)·2·2 = 128/3 = (4/3)·32; drop the rounding.
    num[4] = 0.0;
    poly_eval(&num, z) / (16.0 * n * m12)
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
    fn arm_gap_series_and_direct_forms_agree_at_the_switch_point() {
        // Direct form loses ~1/z² = 400x at the switch, so agreement to ~1e-12 is expected.
        let z = Z_GAP * (1.0 - 1e-12);
        for &(mu, kappa) in &[(0.47, 0.0), (-0.9, 1.0), (0.2, 0.5)] {
            let (mu, kappa): (Real, Real) = (mu, kappa);
            let y2 = 4.0 * kappa * (1.0 + mu) - 2.0 - 4.0 * mu;
            let y4 = (1.0 - kappa) * (1.0 + mu);
            let w = w_of_z(z);
            let z2 = z * z;
            let u_hat = 32.0 * z
                + 8.0
                    * ((1.0 + mu) * (w * (1.0 - z2) * (1.0 - z2) - z * z2 * (2.0 - z2))
                        + (1.0 - mu) * (w * (1.0 + z2) - z * q_of_z(z)));
            let n = n_of_z(z);
            let m12 = m1_of_z(z) * m2_of_z(z);
            let y = 2.0 + y2 * z2 + y4 * z2 * z2;
            let direct = y / n - u_hat / (16.0 * m12);
            let series = arm_gap(z, mu, y2, y4, u_hat, n, m12);
            assert!(rel(series, direct) < 1e-11, "{series} vs {direct}");
        }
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
