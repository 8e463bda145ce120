#![forbid(unsafe_code)]
//! The cumulative power-series estimator (docs/theory.md §8.2): the transmittance written as
//! `T = e^{−τ̄} Σ_k (∫(μ̄ − μt))^k / k!`, each term estimated by a product of independent random
//! points, and the sum cut by a Russian roulette on the running term.
//!
//! The points `x_j` have density `μ̄/τ̄` (uniform on `[0, L]` under a constant majorant), and
//! `w_j = τ̄ (1 − μt/μ̄)(x_j) / j`, which is `(μ̄ − μt)(x_j) · L / j` under a constant majorant;
//! the product `W_k = Π_{j≤k} w_j` has mean `(∫(μ̄ − μt))^k / k!`. The walk adds
//! `e^{−τ̄} W_k / P(reach k)`, reaching term `k` with probability
//! `q_k = min(1, |W_k| / P(reach k − 1))` once term `k − 1` is in: the roulette is played on the
//! contribution the term would make: a term it keeps with `q_k < 1` adds exactly `±e^{−τ̄}`, and
//! one it keeps surely at most `|w_k|` times the one before, so the variance is finite
//! (docs/theory.md §8.3 derives it for a homogeneous medium; a roulette on `|W_k|` alone makes it
//! infinite). The series converges
//! whatever the sign of `μ̄ − μt`, so a majorant that does not bound adds variance and no bias;
//! a cell where `μ̄ = 0` and `μt > 0` is never sampled, and biases it as it does every tracker.

use super::info::MethodInfo;
use super::ratio::finish_transmittance;
use super::result::{Expected, WalkResult};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::media::majorant::PiecewiseConstant;
use crate::walk::describe::{ESCAPE, EventSpec};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::WalkEnd;
use crate::walk::walker::{WalkRng, uniform};

/// Transmittance by the cumulative power series, with a roulette on the running term.
#[derive(Clone, Copy, Debug, Default)]
pub struct PseriesCumulative;

impl Stateless for PseriesCumulative {}

/// The largest `τ̄ = ∫μ̄` a power-series estimator takes: `e^{−τ̄}` is a normal number up to 708,
/// and the running products stay finite below this.
pub const MAX_SERIES_DEPTH: f64 = 700.0;

/// The event of a power-series term: a uniform point where `μt` is looked up.
pub(super) const TERM: EventSpec = EventSpec::new(
    EventKind::Evaluation,
    "term point x_k: μt read for the k-th term",
    "term point x_k, drawn anywhere on [0, L] from μ̄ (no photon flies): W_k = \
     W_(k−1)·τ̄(1 − μt/μ̄)/k, and w adds e^(−τ̄)·W_k / P(reach k), the roulette's chance of \
     getting this far",
);

/// The events of the power-series estimators that sum terms.
pub(super) const SERIES_EVENTS: &[EventSpec] = &[TERM, ESCAPE];

impl Tracker for PseriesCumulative {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "pseries-cumulative",
        "power series (Georgiev et al. 2019): T ≈ e^(−τ̄) Σ_k W_k / P(reach k), a roulette on \
         |W_k| / P(reach k−1)",
    )
    .titled("power series with a roulette")
    .on_majorant()
    .with_weights()
    .starting(
        "T = e^(−τ̄)·e^(∫(μ̄ − μt)), τ̄ = ∫μ̄: the walk sums the second factor's series Σ_k W_k \
         term by term. At a point x_k drawn from μ̄ it reads μt and multiplies W by \
         τ̄(1 − μt/μ̄)/k, the k-th term in expectation; a roulette ends the sum, and dividing by \
         P(reach k) keeps it unbiased. w is the estimate so far.",
    )
    .with_events(SERIES_EVENTS);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_series(&Self::INFO, setup, terms_while_large(setup.majorant_depth))
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        // Term k is reached with probability min(1, |W_k| / P(reach k−1)), known once x_k is
        // looked up: `running` is that ratio.
        let roulette = |_: u32, running: f64, rng: &mut WalkRng| {
            let p = running.abs().min(1.0);
            (p >= 1.0 || uniform(rng) < p).then_some(p)
        };
        sum_series(setup, rng, recorder, roulette, Lookup::Before)
    }

    fn expected(&self, setup: &Setup, _reference: &Reference) -> Expected {
        let moments = homogeneous_moments(setup);
        Expected {
            tentative: moments.map(|m| m.lookups),
            lookups: moments.map(|m| m.lookups),
            variance: moments.map(|m| m.central[2]),
        }
    }
}

/// The exact moments of one walk of [`PseriesCumulative`] (docs/theory.md §8.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesMoments {
    /// `E[⟨T⟩^k]` for `k = 0 … 4`: `raw[1]` is `T(L)` (a check of the sum).
    pub raw: [f64; 5],
    /// `E[(⟨T⟩ − E⟨T⟩)^k]` for `k = 0 … 4`, summed about the mean (no cancellation of the raw
    /// moments): `central[2]` is the variance.
    pub central: [f64; 5],
    /// The expected lookups (terms tried) per walk.
    pub lookups: f64,
}

/// The exact moments of the cumulative estimator in a homogeneous medium under a constant
/// majorant (`None` for any other setup, or where the walk cap would cut the sum). There every
/// `w_k = a/k` with `a = τ̄ (1 − μt/μ̄)` is a number, so the walk's only randomness is where the
/// roulette stops it: with `R_k = W_k / P(reach k)` (`R_0 = 1`), term `k + 1` is reached with
/// `q = min(1, |R_k a/(k + 1)|)`, and a walk stopped after term `k` estimates
/// `e^{−τ̄} Σ_{j≤k} R_j`. The moments are sums over `k` of `P(reach k)(1 − q_{k+1})` times a
/// power of that estimate, to the last term whose probability is not below `1e−300`.
pub fn homogeneous_moments(setup: &Setup) -> Option<SeriesMoments> {
    let sigma_t = setup.medium().homogeneous_value()?;
    let majorant = &setup.majorant;
    if !majorant.is_constant() || setup.is_chromatic() {
        return None;
    }
    let sigma_maj = majorant.values()[0];
    let tau_bar = setup.majorant_depth;
    if !(sigma_maj > 0.0 && tau_bar > 0.0 && tau_bar <= MAX_SERIES_DEPTH) {
        return None;
    }
    let a = tau_bar * (1.0 - sigma_t / sigma_maj);
    let scale = (-tau_bar).exp();
    let (mut reach, mut running, mut sum) = (1.0_f64, 1.0_f64, 1.0_f64);
    // Each stopping point: its probability and its estimate.
    let mut stops = Vec::new();
    let mut lookups = 0.0;
    let mut k: u32 = 0;
    while reach > 1e-300 {
        // From term k, one lookup tries term k + 1 (the walk makes it whatever the roulette says).
        if k >= setup.cap {
            return None;
        }
        lookups += reach;
        let candidate = running * a / f64::from(k + 1);
        let q = candidate.abs().min(1.0);
        stops.push((reach * (1.0 - q), scale * sum));
        if q == 0.0 {
            break;
        }
        reach *= q;
        running = candidate / q;
        sum += running;
        k += 1;
    }
    let moments_about = |centre: f64| {
        let mut moments = [0.0; 5];
        for &(probability, estimate) in &stops {
            let mut power = probability;
            for moment in &mut moments {
                *moment += power;
                power *= estimate - centre;
            }
        }
        moments
    };
    let raw = moments_about(0.0);
    let central = moments_about(raw[1]);
    Some(SeriesMoments {
        raw,
        central,
        lookups,
    })
}

/// The terms a cumulative series takes with no roulette when every `|w_j|` is `τ̄/j` (a loose
/// majorant over thin matter): `|W_k| = τ̄^k/k!` stays at least 1 up to about `e·τ̄`; one more
/// for the tail. Its cost check uses this, not `τ̄`.
pub(super) fn terms_while_large(tau_bar: f64) -> f64 {
    // Beyond the depth a series takes at all, the check refuses on τ̄ itself: no count needed
    // (and none in bounded time: it runs to about e·τ̄).
    if !(tau_bar.is_finite() && tau_bar > 0.0 && tau_bar <= MAX_SERIES_DEPTH) {
        return tau_bar;
    }
    let mut log_term = 0.0;
    let mut k = 0.0;
    loop {
        let next = log_term + (tau_bar / (k + 1.0)).ln();
        if next < 0.0 {
            return k + 1.0;
        }
        log_term = next;
        k += 1.0;
    }
}

/// When a series' roulette for term `k` is played: after `μt(x_k)` is looked up (the
/// cumulative estimator's, which needs `W_k`), or before (the CMF estimator's, which does not).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Lookup {
    /// The roulette sees `W_k`.
    Before,
    /// The roulette is played first; a term it ends costs no lookup.
    After,
}

/// The checks of a power-series estimator whose expected number of terms is about `depth`:
/// `0 < τ̄` small enough for `e^{−τ̄}`, the cost under the cap, then the checks of every method
/// on a majorant (one that does not bound only adds variance: the method needs no bound).
pub(super) fn check_series(
    info: &MethodInfo,
    setup: &Setup,
    depth: f64,
) -> Result<Vec<String>, MethodError> {
    let tau_bar = setup.majorant_depth;
    let positive = tau_bar > 0.0;
    if !positive {
        return Err(MethodError::NotApplicable {
            method: info.name,
            requirement: "needs a majorant with ∫μ̄ > 0: its points are drawn from μ̄".into(),
        });
    }
    // A depth that is not a number is refused too.
    let representable = tau_bar <= MAX_SERIES_DEPTH;
    if !representable {
        return Err(MethodError::NotApplicable {
            method: info.name,
            requirement: format!(
                "needs ∫μ̄ ≤ {MAX_SERIES_DEPTH} (it is {tau_bar:.4e}): e^(−∫μ̄) and the series' \
                 terms leave floating point; lower the majorant"
            ),
        });
    }
    let affordable = depth <= f64::from(setup.cap);
    if !affordable {
        return Err(MethodError::TooCostly {
            method: info.name,
            expected: depth,
            cap: u64::from(setup.cap),
        });
    }
    super::tracker::common_check(info, setup)
}

/// One walk of a power series `e^{−τ̄} Σ_k W_k / P(reach k)`, its points drawn from `μ̄`:
/// `roulette(k, W_k / P(reach k − 1), rng)` says whether term `k ≥ 1` is reached, with the
/// probability of that given term `k − 1` (`None` ends the sum). Under [`Lookup::After`] it is
/// called before `x_k` is looked up, with `W_(k−1) / P(reach k − 1)`.
#[inline(always)]
pub(super) fn sum_series<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
    mut roulette: impl FnMut(u32, f64, &mut WalkRng) -> Option<f64>,
    when: Lookup,
) -> WalkResult {
    let length = setup.length();
    let majorant = &setup.majorant;
    let tau_bar = setup.majorant_depth;
    let constant = majorant.is_constant().then(|| majorant.values()[0]);
    let scale = (-tau_bar).exp();
    // W_k and P(reach k).
    let mut term = 1.0;
    let mut reach = 1.0;
    let mut estimate = scale;
    let mut lookups: u32 = 0;
    let mut capped = false;
    let mut k: u32 = 1;
    loop {
        if when == Lookup::After {
            match roulette(k, term / reach, rng) {
                Some(p) => reach *= p,
                None => break,
            }
        }
        if lookups >= setup.cap {
            capped = true;
            break;
        }
        let (x, sigma_maj) = point_on_majorant(majorant, constant, tau_bar, length, rng);
        let sigma_t = setup.medium().sigma_t(x);
        lookups += 1;
        term *= tau_bar * (1.0 - sigma_t / sigma_maj) / f64::from(k);
        if when == Lookup::Before {
            match roulette(k, term / reach, rng) {
                Some(p) => reach *= p,
                None => {
                    if R::ENABLED {
                        recorder.record(
                            Event::new(EventKind::Evaluation, x, lookups)
                                .looked_up(sigma_t, sigma_maj)
                                .weighted(0.0, estimate),
                        );
                    }
                    break;
                }
            }
        }
        let contribution = scale * term / reach;
        // A majorant far below μt makes |w| large and the terms grow like e^(τ̄ |1 − μt/μ̄|) before
        // they fall: past floating point, the walk stops there and says so.
        if !(contribution.is_finite() && (estimate + contribution).is_finite()) {
            capped = true;
            break;
        }
        estimate += contribution;
        if R::ENABLED {
            recorder.record(
                Event::new(EventKind::Evaluation, x, lookups)
                    .looked_up(sigma_t, sigma_maj)
                    .weighted(contribution, estimate),
            );
        }
        // Every later term is a multiple of this one.
        if term == 0.0 {
            break;
        }
        k += 1;
    }
    let end = if capped {
        WalkEnd::Capped
    } else {
        WalkEnd::Reached
    };
    finish_transmittance(length, estimate, lookups, lookups, end, recorder)
}

/// A point `x` with density `μ̄/τ̄`, with `μ̄(x)`: uniform on `[0, L)` under a `constant`
/// majorant, else by inverting `∫_0^x μ̄`.
#[inline(always)]
pub(super) fn point_on_majorant(
    majorant: &PiecewiseConstant,
    constant: Option<f64>,
    tau_bar: f64,
    length: f64,
    rng: &mut WalkRng,
) -> (f64, f64) {
    match constant {
        Some(sigma_maj) => (uniform(rng) * length, sigma_maj),
        None => match majorant.invert_integral_in(uniform(rng) * tau_bar) {
            Some((x, segment)) => (x, majorant.values()[segment]),
            // Only at a rounding of u·τ̄ up to τ̄: the last cell with a value.
            None => (length, majorant.eval(length)),
        },
    }
}
