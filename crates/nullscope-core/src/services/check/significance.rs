#![forbid(unsafe_code)]
//! How far a mean is from its exact value, in standard errors at one level whatever the sample:
//! the Gaussian `z` where the variance is known or well estimated, and for a count of rare
//! events (`N p (1 − p)` small) the exact binomial test, given as the `z` of the same two-sided
//! level (docs/theory.md §6.5).

use crate::services::stats::Welford;

/// Above this `N p (1 − p)` a binomial count is near enough to Gaussian for the 4σ rule.
const GAUSSIAN_COUNT: f64 = 25.0;

/// The most terms a binomial tail sums (each past the mode is smaller than the one before).
const MAX_TERMS: usize = 200_000;

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, nine terms: 15 digits).
fn ln_gamma(x: f64) -> f64 {
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = COEFFICIENTS[0];
    for (index, coefficient) in COEFFICIENTS.iter().enumerate().skip(1) {
        sum += coefficient / (x + index as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// `ln P(X = k)` for `X ~ Binomial(n, p)`, `0 < p < 1`.
fn ln_pmf(n: f64, k: f64, p: f64) -> f64 {
    ln_gamma(n + 1.0) - ln_gamma(k + 1.0) - ln_gamma(n - k + 1.0)
        + k * p.ln()
        + (n - k) * (-p).ln_1p()
}

/// The two-sided p-value of `k` events in `n` trials of probability `p`:
/// `min(1, 2 min(P(X ≤ k), P(X ≥ k)))`.
fn binomial_p_value(n: u64, k: u64, p: f64) -> f64 {
    if p <= 0.0 {
        return if k == 0 { 1.0 } else { 0.0 };
    }
    if p >= 1.0 {
        return if k == n { 1.0 } else { 0.0 };
    }
    let (nf, kf) = (n as f64, k as f64);
    let term = |j: u64| ln_pmf(nf, j as f64, p).exp();
    // The tail on the side of k away from the mean: its terms fall from k outward.
    let tail = if kf >= nf * p {
        (k..=n).take(MAX_TERMS).map(term).sum::<f64>()
    } else {
        (0..=k).rev().take(MAX_TERMS).map(term).sum::<f64>()
    };
    (2.0 * tail).min(1.0)
}

/// `erfc(x)` for `x ≥ 0`, to a relative 1.2·10⁻⁷ (Numerical Recipes' `erfcc`): enough to name
/// the `z` of a p-value.
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * x);
    t * (-x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
        .exp()
}

/// The `z ≥ 0` whose two-sided Gaussian tail `erfc(z/√2)` is `p_value` (∞ for 0).
fn z_of(p_value: f64) -> f64 {
    if p_value <= 0.0 {
        return f64::INFINITY;
    }
    if p_value >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 40.0_f64);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if erfc(mid / std::f64::consts::SQRT_2) > p_value {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// How many standard errors the mean of `scores` is from `exact`, at the Gaussian level of that
/// many σ:
/// - `count`: the scores are indicators (0 or 1), `count` of them 1: the binomial count, exact
///   where it is far from Gaussian;
/// - `variance`: the scores' exact variance, where it is known;
/// - otherwise the sample's standard error.
///
/// `None` when it cannot be judged: the sample has no spread and the mean is not the exact one
/// (a rare score, unseen), with no exact variance to judge by.
pub(crate) fn sigmas_off(
    scores: &Welford,
    exact: f64,
    count: Option<u64>,
    variance: Option<f64>,
) -> Option<f64> {
    let n = scores.count as f64;
    let difference = (scores.mean - exact).abs();
    if difference <= 1e-12 * exact.abs().max(1e-300) {
        return Some(0.0);
    }
    if let Some(k) = count {
        let spread = exact * (1.0 - exact) * n;
        if spread < GAUSSIAN_COUNT {
            return Some(z_of(binomial_p_value(scores.count, k, exact)));
        }
        return Some(difference / (exact * (1.0 - exact) / n).sqrt());
    }
    if let Some(variance) = variance.filter(|&variance| variance > 0.0) {
        return Some(difference / (variance / n).sqrt());
    }
    let std_error = scores.std_error();
    (std_error > 0.0).then(|| difference / std_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials() {
        for (n, factorial) in [(1u32, 1.0f64), (5, 120.0), (10, 3_628_800.0)] {
            let x = f64::from(n) + 1.0;
            assert!((ln_gamma(x) - factorial.ln()).abs() < 1e-12, "{n}");
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn binomial_tails_and_their_z() {
        // P(X ≥ 3) for Binomial(10, 0.1) = 0.0701908264.
        let p = binomial_p_value(10, 3, 0.1);
        assert!((p - 2.0 * 0.070_190_826_4).abs() < 1e-9, "{p}");
        // No event in 1000 trials at p = 1e-5: nothing unusual.
        assert!(binomial_p_value(1000, 0, 1e-5) > 0.99);
        // The z of the 4σ level is 4.
        let level = erfc(4.0 / std::f64::consts::SQRT_2);
        assert!((level - 6.334e-5).abs() < 1e-8, "{level}");
        assert!((z_of(level) - 4.0).abs() < 1e-6);
    }

    #[test]
    fn a_rare_event_unseen_or_seen_once_is_no_failure() {
        // N = 1000 walks, p = 1e-5: no escape is the likely outcome, one is rare but not 4σ.
        let mut none = Welford::default();
        (0..1000).for_each(|_| none.push(0.0));
        let z = sigmas_off(&none, 1e-5, Some(0), None).expect("judged");
        assert!(z < 1.0, "{z}");
        let mut once = none;
        once.push(1.0);
        let z = sigmas_off(&once, 1e-5, Some(1), None).expect("judged");
        assert!(z < 4.0, "{z}");
        // Ten in 1000 at p = 1e-5 is far off.
        let z = sigmas_off(&once, 1e-5, Some(10), None).expect("judged");
        assert!(z > 4.0, "{z}");
        // No spread and no exact variance: not judged.
        assert_eq!(sigmas_off(&none, 1e-5, None, None), None);
    }
}
