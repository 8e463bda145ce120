#![forbid(unsafe_code)]
//! The power-series estimator with a CMF-guided roulette (docs/theory.md §8.3): the series of
//! [`pseries-cumulative`](super::pseries_cumulative), its first terms taken always, up to the
//! order `k*` where the Poisson(τ̄) CMF reaches a threshold; past `k*`, term `k` is reached with
//! probability `min(1, τ̄/k)`, decided before `μt(x_k)` is looked up.
//!
//! Past `k*`, `W_k / P(reach k)` gains the factor `τ̄(1 − μt/μ̄)(x_k)/k · k/τ̄ = 1 − μt/μ̄`, ratio
//! tracking's: the tail of the sum is ratio tracking.

use super::info::MethodInfo;
use super::pseries_cumulative::{Lookup, SERIES_EVENTS, check_series, sum_series};
use super::result::WalkResult;
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{OptionKind, OptionSpec};
use crate::walk::trace::Recorder;
use crate::walk::walker::{WalkRng, uniform};

/// Transmittance by the power series, terms taken up to a Poisson CMF threshold.
#[derive(Clone, Copy, Debug)]
pub struct PseriesCmf {
    /// `τ̄ = ∫μ̄`.
    tau_bar: f64,
    /// The order `k*` up to which every term is taken.
    always: u32,
}

/// The Poisson CMF that the terms taken always reach.
pub const CMF_THRESHOLD: OptionSpec = OptionSpec {
    key: "cmf",
    label: "CMF threshold",
    help: "terms are taken always until the Poisson(τ̄) CMF reaches this (default 0.99)",
    kind: OptionKind::Number {
        default: 0.99,
        min: 0.0,
        max: 0.999_999,
    },
};

/// The smallest `k` with `P(Poisson(mean) ≤ k) ≥ threshold`, counted no further than `most`.
pub fn poisson_quantile(mean: f64, threshold: f64, most: u32) -> u32 {
    let mut pmf = (-mean).exp();
    let mut cmf = pmf;
    let mut k: u32 = 0;
    while cmf < threshold && k < most {
        k += 1;
        pmf *= mean / f64::from(k);
        cmf += pmf;
        // The CMF can round below a threshold near 1 and stop growing.
        if pmf < f64::EPSILON * cmf && f64::from(k) > mean {
            break;
        }
    }
    k
}

impl Prepare for PseriesCmf {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        let threshold = setup.setting(&CMF_THRESHOLD);
        CMF_THRESHOLD.check(threshold)?;
        let tau_bar = setup.majorant_depth;
        // Past the depth a series takes at all, check() refuses: no quantile to count.
        let always =
            if tau_bar.is_finite() && tau_bar <= super::pseries_cumulative::MAX_SERIES_DEPTH {
                poisson_quantile(tau_bar, threshold, setup.cap.saturating_add(1))
            } else {
                0
            };
        Ok(Self { tau_bar, always })
    }
}

impl PseriesCmf {
    /// The probability of reaching term `k` from term `k − 1`.
    #[inline(always)]
    fn continuation(&self, k: u32) -> f64 {
        if k <= self.always {
            1.0
        } else {
            (self.tau_bar / f64::from(k)).min(1.0)
        }
    }

    /// The expected number of terms past the zeroth, `Σ_{k≥1} P(reach k)`, when no term is 0 (a
    /// term whose `W_k` is 0 ends the sum early, so this bounds the lookups per walk).
    pub fn expected_terms(&self) -> f64 {
        if !(self.tau_bar.is_finite()
            && self.tau_bar <= super::pseries_cumulative::MAX_SERIES_DEPTH)
        {
            return f64::INFINITY;
        }
        let mut reach = 1.0;
        let mut sum: f64 = 0.0;
        let mut k: u32 = 1;
        while reach > 1e-17 * sum.max(1.0) && k < u32::MAX {
            reach *= self.continuation(k);
            sum += reach;
            k += 1;
        }
        sum
    }
}

impl Tracker for PseriesCmf {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "pseries-cmf",
        "power series: every term up to the Poisson(τ̄) CMF threshold --cmf, then a roulette τ̄/k",
    )
    .titled("power series to the CMF")
    .on_majorant()
    .with_weights()
    .starting(
        "The walk sums T = e^(−τ̄)·Σ_k W_k, τ̄ = ∫μ̄: at each term point x_k, drawn from μ̄, it \
         reads μt and multiplies W by τ̄(1 − μt/μ̄)/k; it takes every term up to a \
         threshold of Poisson(τ̄), then a roulette.",
    )
    .with_events(SERIES_EVENTS)
    .with_options(&[CMF_THRESHOLD]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_series(&Self::INFO, setup, self.expected_terms())
    }

    fn prepared_note(&self, _setup: &Setup) -> Option<String> {
        Some(format!(
            "terms 1…{} always (Poisson(τ̄ = {:.3}) CMF threshold), then a roulette τ̄/k",
            self.always, self.tau_bar
        ))
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let roulette = |k: u32, _: f64, rng: &mut WalkRng| {
            let p = self.continuation(k);
            (p >= 1.0 || uniform(rng) < p).then_some(p)
        };
        sum_series(setup, rng, recorder, roulette, Lookup::After)
    }
}

#[cfg(test)]
mod tests {
    use super::poisson_quantile;

    #[test]
    fn the_poisson_quantile_is_the_first_order_whose_cmf_reaches_the_threshold() {
        // Poisson(1): CMF 0.3679, 0.7358, 0.9197, 0.9810, 0.9963.
        assert_eq!(poisson_quantile(1.0, 0.99, 1000), 4);
        assert_eq!(poisson_quantile(1.0, 0.98, 1000), 3);
        assert_eq!(poisson_quantile(0.01, 0.99, 1000), 0);
        // Bounded by `most`, and a threshold the rounded CMF cannot reach ends.
        assert_eq!(poisson_quantile(50.0, 0.99, 10), 10);
        assert!(poisson_quantile(3.0, 0.999_999, 1000) < 30);
    }
}
