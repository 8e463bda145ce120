#![forbid(unsafe_code)]
//! Unbiased ray marching (Kettunen et al. 2021; docs/theory.md §8.4).
//!
//! A comb of `M` evenly spaced points with a random offset `u_i` estimates the optical depth
//! without bias: `X_i = −(L/M) Σ_{j<M} μt((u_i + j) L/M)` has mean `−τ`. `e^{X_i}` alone is
//! biased upwards (`E[e^X] ≥ e^{E[X]}`); the estimator removes that bias with `N` more combs, `N`
//! drawn by a roulette, and the elementary symmetric means `m_k` of the combs' differences:
//!
//! `T̂ = (1/(N+1)) Σ_i e^{X_i} Σ_{k=0}^{N} m_k({X_j − X_i}_{j≠i}) / (k! P(N ≥ k))`.
//!
//! Given the pivot `X_i`, `m_k` of the others has mean `(−τ − X_i)^k`, so the inner sum has mean
//! `e^{−τ − X_i}`. In a homogeneous medium every comb gives `−τ` exactly and the estimate is
//! `T` itself: zero variance.
//!
//! The combs live in fixed-capacity arrays of [`MAX_ORDER`]` + 1` values on the stack, so a walk
//! allocates nothing; a walk whose roulette draws more combs, or more lookups than the cap,
//! stops there and is reported capped.

use super::info::MethodInfo;
use super::ratio::finish_transmittance;
use super::result::{Expected, WalkResult};
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{EventSpec, OptionKind, OptionSpec};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::WalkEnd;
use crate::walk::walker::{WalkRng, uniform};

/// The most correction combs `N` a walk takes: with `c ≤ 8`, `P(N ≥ 64)` is below `10⁻³⁴`.
pub const MAX_ORDER: usize = 64;

/// The number of points per comb, `M`; 0 chooses it from the control optical depth.
pub const TUPLE: OptionSpec = OptionSpec {
    key: "tuple",
    label: "comb points M (0: from ∫μc)",
    help: "points per comb M of unbiased ray marching (default 0: chosen from ∫μc)",
    kind: OptionKind::Count {
        default: 0,
        min: 0,
        max: 1 << 16,
    },
};

/// `p_Z`, the probability of no correction comb.
pub const P_ZERO: OptionSpec = OptionSpec {
    key: "pz",
    label: "p_Z, P(N = 0)",
    help: "the probability p_Z that unbiased ray marching takes no correction comb (default 0.9)",
    kind: OptionKind::Number {
        default: 0.9,
        min: 0.0,
        max: 0.999,
    },
};

/// `c`, the roulette's rate past the second comb.
pub const RATE: OptionSpec = OptionSpec {
    key: "roulette-c",
    label: "roulette c",
    help: "past N = 2, unbiased ray marching goes on to comb k with probability min(1, c/k) \
           (default 2)",
    kind: OptionKind::Number {
        default: 2.0,
        min: 0.1,
        max: 8.0,
    },
};

/// The tuple size the paper chooses for a control optical depth `tau_c`:
/// `max(1, round(N_CMF / 1.31945))`, `N_CMF = ⌈((0.015 + τc)(0.65 + τc)(60.3 + τc))^{1/3}⌉`.
pub fn tuple_size(tau_c: f64) -> u32 {
    let tau_c = tau_c.max(0.0);
    let n_cmf = ((0.015 + tau_c) * (0.65 + tau_c) * (60.3 + tau_c))
        .cbrt()
        .ceil();
    (n_cmf / 1.31945).round().clamp(1.0, f64::from(u32::MAX)) as u32
}

/// The comb of unbiased ray marching, shared with its zeroth order ([`super::marched_exp`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Comb {
    /// Points per comb, `M`.
    pub(super) points: u32,
    /// `L / M`.
    spacing: f64,
}

impl Comb {
    /// The comb set by [`TUPLE`] on `setup`.
    pub(super) fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        let tuple = setup.setting(&TUPLE);
        TUPLE.check(tuple)?;
        let points = if tuple == 0.0 {
            tuple_size(setup.control_depth)
        } else {
            tuple as u32
        };
        Ok(Self {
            points,
            spacing: setup.length() / f64::from(points),
        })
    }

    /// Its size in words: `M = 4 points per comb (from ∫μc = 0.100)`.
    pub(super) fn note(&self, setup: &Setup) -> String {
        if setup.setting(&TUPLE) == 0.0 {
            format!(
                "M = {} points per comb (from ∫μc = {:.3})",
                self.points, setup.control_depth
            )
        } else {
            format!("M = {} points per comb", self.points)
        }
    }

    /// Refuses a comb of more points than the cap allows in one walk.
    pub(super) fn check(&self, info: &MethodInfo, setup: &Setup) -> Result<(), MethodError> {
        if self.points > setup.cap {
            return Err(MethodError::TooCostly {
                method: info.name,
                expected: f64::from(self.points),
                cap: u64::from(setup.cap),
            });
        }
        Ok(())
    }

    /// One comb, number `index` of the walk: `X = −(L/M) Σ_j μt((u + j) L/M)`, each point
    /// recorded with the comb's running `e^X`.
    #[inline(always)]
    pub(super) fn depth<R: Recorder>(
        &self,
        setup: &Setup,
        index: u32,
        lookups: &mut u32,
        rng: &mut WalkRng,
        recorder: &mut R,
    ) -> f64 {
        let offset = uniform(rng);
        let mut sum = 0.0;
        for j in 0..self.points {
            let t = (offset + f64::from(j)) * self.spacing;
            let sigma_t = setup.medium().sigma_t(t);
            sum += sigma_t;
            *lookups += 1;
            if R::ENABLED {
                let partial = (-self.spacing * sum).exp();
                recorder.record(
                    Event::new(EventKind::Evaluation, t, *lookups)
                        .looked_up(sigma_t, 0.0)
                        .weighted(partial, partial)
                        .in_component(Some(index)),
                );
            }
        }
        -self.spacing * sum
    }
}

/// The event of a comb's point.
pub(super) const COMB_POINT: EventSpec = EventSpec::new(
    EventKind::Evaluation,
    "comb point: μt read at M evenly spaced points",
    "a comb point: a comb is M points L/M apart, all shifted by one uniform u; each subtracts \
     (L/M)·μt there from X, the comb's estimate of −τ = −∫μt, and w = e^X falls",
);

/// The walk's end: what the estimate does with the combs, and why it is not `e^X`'s bias.
const COMBINED: EventSpec = EventSpec::new(
    EventKind::Escape,
    "escape at L",
    "escaped at L. Its estimate: each comb's e^(X_i) times correction terms from the others, \
     averaged; e^X alone is biased high (e^x is convex), the corrections undo that on average",
);

/// Transmittance by unbiased ray marching.
#[derive(Clone, Debug)]
pub struct UnbiasedRayMarching {
    comb: Comb,
    /// `1 / (k! P(N ≥ k))` for `k = 0…MAX_ORDER` (boxed: the registry's enum of prepared methods
    /// stays small).
    term_weights: Box<[f64; MAX_ORDER + 1]>,
    /// `P(N ≥ k)` for `k = 0…MAX_ORDER`.
    reach: Box<[f64; MAX_ORDER + 1]>,
    /// The roulette's `c`.
    rate: f64,
}

impl Prepare for UnbiasedRayMarching {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        let comb = Comb::prepare(setup)?;
        let p_zero = setup.setting(&P_ZERO);
        P_ZERO.check(p_zero)?;
        let rate = setup.setting(&RATE);
        RATE.check(rate)?;
        let mut reach = [0.0; MAX_ORDER + 1];
        let mut term_weights = [0.0; MAX_ORDER + 1];
        let mut factorial = 1.0;
        for k in 0..=MAX_ORDER {
            reach[k] = match k {
                0 => 1.0,
                1 | 2 => 1.0 - p_zero,
                _ => reach[k - 1] * (rate / k as f64).min(1.0),
            };
            if k > 0 {
                factorial *= k as f64;
            }
            term_weights[k] = 1.0 / (factorial * reach[k]);
        }
        Ok(Self {
            comb,
            term_weights: Box::new(term_weights),
            reach: Box::new(reach),
            rate,
        })
    }
}

impl UnbiasedRayMarching {
    /// `P(N > MAX_ORDER | N ≥ MAX_ORDER)`, the roulette's step past the buffer.
    fn continuation_past(&self) -> f64 {
        (self.rate / (MAX_ORDER + 1) as f64).min(1.0)
    }

    /// The expected number of combs per walk, `1 + Σ_{k≥1} P(N ≥ k)` (up to [`MAX_ORDER`]).
    pub fn expected_combs(&self) -> f64 {
        1.0 + self.reach[1..].iter().sum::<f64>()
    }

    /// `Σ_i e^{X_i} Σ_k m_k({X_j − X_i}_{j≠i}) / (k! P(N ≥ k)) / (N + 1)` over `depths`.
    #[inline(always)]
    fn combine(&self, depths: &[f64]) -> f64 {
        let order = depths.len() - 1;
        if order == 0 {
            return depths[0].exp();
        }
        let mut total = 0.0;
        let mut means = [0.0f64; MAX_ORDER + 1];
        for (pivot, &x_pivot) in depths.iter().enumerate() {
            // The elementary symmetric means of the others' differences, one value at a time:
            // adding the n-th value y, m_k += (k/n)(m_{k−1} y − m_k) for k = n…1.
            means[..=order].fill(0.0);
            means[0] = 1.0;
            let mut n = 0usize;
            for (other, &x_other) in depths.iter().enumerate() {
                if other == pivot {
                    continue;
                }
                n += 1;
                let y = x_other - x_pivot;
                for k in (1..=n).rev() {
                    means[k] += (k as f64 / n as f64) * (means[k - 1] * y - means[k]);
                }
            }
            let series: f64 = means[..=order]
                .iter()
                .zip(self.term_weights.iter())
                .map(|(m, weight)| m * weight)
                .sum();
            total += x_pivot.exp() * series;
        }
        total / depths.len() as f64
    }
}

impl Tracker for UnbiasedRayMarching {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "unbiased-ray-marching",
        "unbiased ray marching (Kettunen et al. 2021): combs of M points, N more by a roulette, \
         and their symmetric means",
    )
    .titled("unbiased ray marching")
    .starting(
        "The walk reads μt on combs of M evenly spaced points (M set by ∫μc), each shifted by \
         its own u: X = −(L/M)·Σμt estimates −τ, but e^X alone is biased (E[e^X] ≠ e^E[X]). A \
         roulette adds N more combs (none with probability p_Z), whose differences correct \
         that bias exactly; w is the estimate so far.",
    )
    .with_control()
    .with_weights()
    .with_events(&[COMB_POINT, COMBINED])
    .with_options(&[TUPLE, P_ZERO, RATE]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        self.comb.check(&Self::INFO, setup)?;
        // Its expected lookups, not only one comb's, must fit under the cap.
        let expected = f64::from(self.comb.points) * self.expected_combs();
        if expected > f64::from(setup.cap) {
            return Err(MethodError::TooCostly {
                method: Self::INFO.name,
                expected,
                cap: u64::from(setup.cap),
            });
        }
        Ok(Vec::new())
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        // The order N by inversion with one u: the largest k with P(N ≥ k) > u (P(N ≥ 1) = 1 − p_Z).
        let u = uniform(rng);
        let mut order = 0usize;
        while order < MAX_ORDER && self.reach[order + 1] > u {
            order += 1;
        }
        // The roulette would go on past the buffer (with c ≤ 8, a chance below 10⁻³⁴).
        let mut capped = order == MAX_ORDER && self.reach[MAX_ORDER] * self.continuation_past() > u;
        // Each comb costs M lookups, and the cap bounds them.
        let affordable = (setup.cap / self.comb.points).max(1) as usize - 1;
        if order > affordable {
            order = affordable;
            capped = true;
        }
        let mut depths = [0.0f64; MAX_ORDER + 1];
        let mut lookups: u32 = 0;
        for (index, depth) in depths[..=order].iter_mut().enumerate() {
            *depth = self
                .comb
                .depth(setup, index as u32, &mut lookups, rng, recorder);
        }
        let estimate = self.combine(&depths[..=order]);
        let length = setup.length();
        let end = if capped {
            WalkEnd::Capped
        } else {
            WalkEnd::Reached
        };
        finish_transmittance(length, estimate, lookups, lookups, end, recorder)
    }

    fn prepared_note(&self, setup: &Setup) -> Option<String> {
        Some(format!(
            "{}; {:.3} combs per walk on average (1 + E[N])",
            self.comb.note(setup),
            self.expected_combs()
        ))
    }

    fn expected(&self, setup: &Setup, _reference: &Reference) -> Expected {
        let lookups = f64::from(self.comb.points) * self.expected_combs();
        // Every comb of a homogeneous medium is −τ exactly.
        let length = setup.length();
        let (max, exact) = setup.medium().max_on(0.0, length);
        let homogeneous = exact && setup.medium().min_on(0.0, length) == max;
        Expected {
            tentative: Some(lookups),
            lookups: Some(lookups),
            variance: homogeneous.then_some(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `e_k / C(n, k)` of `values`, by summing the products of every subset of size `k`.
    fn symmetric_mean_by_subsets(values: &[f64], k: usize) -> f64 {
        let n = values.len();
        let mut sum = 0.0;
        let mut count = 0.0;
        for mask in 0u32..(1 << n) {
            if mask.count_ones() as usize == k {
                sum += (0..n)
                    .filter(|i| mask & (1 << i) != 0)
                    .map(|i| values[i])
                    .product::<f64>();
                count += 1.0;
            }
        }
        sum / count
    }

    #[test]
    fn the_combination_of_combs_matches_its_formula_written_out() {
        let method = UnbiasedRayMarching {
            comb: Comb {
                points: 1,
                spacing: 1.0,
            },
            term_weights: Box::new({
                // P(N ≥ k) = 0.1 · 0.8^(k−1) for k ≥ 1, a made-up roulette.
                let mut weights = [0.0; MAX_ORDER + 1];
                let mut factorial = 1.0;
                for (k, weight) in weights.iter_mut().enumerate() {
                    if k > 0 {
                        factorial *= k as f64;
                    }
                    let reach = if k == 0 {
                        1.0
                    } else {
                        0.1 * 0.8f64.powi(k as i32 - 1)
                    };
                    *weight = 1.0 / (factorial * reach);
                }
                weights
            }),
            reach: Box::new([0.0; MAX_ORDER + 1]),
            rate: 2.0,
        };
        let depths = [-1.3, -0.7, -1.9, -1.1, -0.4];
        for order in 0..depths.len() {
            let depths = &depths[..=order];
            let mut expected = 0.0;
            for (pivot, &x_pivot) in depths.iter().enumerate() {
                let others: Vec<f64> = depths
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != pivot)
                    .map(|(_, &x)| x - x_pivot)
                    .collect();
                let series: f64 = (0..=order)
                    .map(|k| symmetric_mean_by_subsets(&others, k) * method.term_weights[k])
                    .sum();
                expected += x_pivot.exp() * series;
            }
            expected /= depths.len() as f64;
            let combined = method.combine(depths);
            assert!(
                (combined - expected).abs() <= 1e-12 * expected.abs(),
                "order {order}: {combined} vs {expected}"
            );
        }
    }

    #[test]
    fn equal_combs_give_their_exponential_exactly() {
        let method = UnbiasedRayMarching {
            comb: Comb {
                points: 1,
                spacing: 1.0,
            },
            term_weights: Box::new([1.0; MAX_ORDER + 1]),
            reach: Box::new([1.0; MAX_ORDER + 1]),
            rate: 2.0,
        };
        let depths = [-2.5; 7];
        assert_eq!(method.combine(&depths), (-2.5f64).exp());
    }
}
