#![forbid(unsafe_code)]
//! The distributions that common tracker bugs produce, and how well failing samples fit each
//! (docs/theory.md §6.5): every tentative collision taken as real, a majorant that does not
//! bound, the step drawn with `μt` at the current point, ray marching, a missing, doubled or
//! swapped albedo, and a transmittance reported in place of the escape indicator.

use serde::Serialize;

use crate::media::majorant::PiecewiseConstant;
use crate::media::medium::Medium;
use crate::numerics::quadrature::integrate_within;
use crate::services::check::samples::Samples;
use crate::services::check::significance;
use crate::services::check::statistics::{
    ChannelSamples, GRID, Quantity, SIGMAS, channel_setups, indicator_count,
};
use crate::services::stats::Welford;
use crate::walk::methods::{Family, Method, Setup};
use crate::walk::walker::{uniform, walk_rng};

/// Walks simulated for a bug with no closed form.
const SIMULATED_WALKS: u64 = 400_000;

/// The seed of the simulated bugs.
const SIMULATION_SEED: u64 = 0x6b75_6773;

/// Tentative collisions per simulated walk, at most.
const SIMULATION_CAP: u32 = 100_000;

/// Candidate constant majorants of the not-bounding bug, before the refinement.
const MAJORANT_CANDIDATES: usize = 40;

/// A common bug.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "bug", content = "value")]
pub enum Alternative {
    /// Every tentative collision taken as real: the majorant's free paths alone.
    AllReal,
    /// Delta tracking under a constant majorant `sigma_maj` that does not bound `μt`.
    NotBounding(f64),
    /// Delta tracking under the scene's own majorant, which does not bound `μt`.
    SceneMajorantNotBounding,
    /// The step drawn with `μt` at the current point, `−ln(1 − u)/μt(t)`, then tested.
    LocalStep,
    /// Ray marching with step `h`, the depth summed at each step's midpoint.
    RayMarching(f64),
    /// Every real collision scatters.
    AllScatter,
    /// Every real collision absorbs.
    AllAbsorb,
    /// A real collision scatters with probability `α²`.
    AlbedoSquared,
    /// A real collision scatters with probability `1 − α`.
    AlbedoSwapped,
    /// A transmittance reported where the escape indicator is expected.
    TransmittanceReported,
}

impl Alternative {
    /// The bug's name in a report, with its parameter.
    pub fn name(self) -> String {
        match self {
            Self::AllReal => "every tentative collision is real".into(),
            Self::NotBounding(sigma_maj) => {
                format!("a majorant that does not bound (μ̄ ≈ {sigma_maj:.3})")
            }
            Self::SceneMajorantNotBounding => "the scene's majorant does not bound".into(),
            Self::LocalStep => "the step is drawn with μt, not μ̄".into(),
            Self::RayMarching(step) => format!("ray marching (step h ≈ {step:.3})"),
            Self::AllScatter => "a missing albedo: every collision scatters".into(),
            Self::AllAbsorb => "a missing albedo: every collision absorbs".into(),
            Self::AlbedoSquared => "a doubled albedo".into(),
            Self::AlbedoSwapped => "absorption and scattering swapped".into(),
            Self::TransmittanceReported => "T reported instead of the escape indicator".into(),
        }
    }

    /// The bug's kind, the same for every value of its parameter: one fit per kind is shown.
    pub fn kind(self) -> &'static str {
        match self {
            Self::AllReal => "all-real",
            Self::NotBounding(_) => "not-bounding",
            Self::SceneMajorantNotBounding => "scene-majorant-not-bounding",
            Self::LocalStep => "local-step",
            Self::RayMarching(_) => "ray-marching",
            Self::AllScatter => "all-scatter",
            Self::AllAbsorb => "all-absorb",
            Self::AlbedoSquared => "doubled-albedo",
            Self::AlbedoSwapped => "swapped-albedo",
            Self::TransmittanceReported => "transmittance-reported",
        }
    }

    /// Whether the bug has a parameter fitted to the samples, which fits any one number: the
    /// mean of estimates alone cannot single it out.
    fn is_fitted(self) -> bool {
        matches!(self, Self::NotBounding(_) | Self::RayMarching(_))
    }

    /// What the bug is and what the samples show, in a sentence.
    pub fn explanation(self, sigma_t_max: f64) -> String {
        match self {
            Self::AllReal => "the distances follow the free-path density of the majorant, \
                              μ̄ exp(−∫μ̄): every tentative collision is treated as real (the \
                              test u < μt/μ̄ is missing)"
                .into(),
            Self::NotBounding(sigma_maj) => format!(
                "the distances follow delta tracking under a majorant of about {sigma_maj:.3}, \
                 which does not bound μt (its largest value is {sigma_t_max:.3}): where \
                 μt > μ̄ too few collisions are real, the density of min(μt, μ̄)"
            ),
            Self::SceneMajorantNotBounding => "the distances follow delta tracking under the \
                                               scene's majorant, which does not bound μt: the \
                                               density of min(μt, μ̄)"
                .into(),
            Self::LocalStep => "the steps are drawn with μt at the current point, \
                                −ln(1 − u)/μt(t), instead of with the majorant μ̄"
                .into(),
            Self::RayMarching(step) => format!(
                "the distances follow ray marching with a step of about {step:.4} (the optical \
                 depth summed at each step's midpoint): biased, not an exact tracker"
            ),
            Self::AllScatter => "the distances are right, but every real collision scatters: \
                                 the albedo μs/μt is never applied"
                .into(),
            Self::AllAbsorb => "the distances are right, but every real collision absorbs: the \
                                albedo μs/μt is never applied (taken as 0)"
                .into(),
            Self::AlbedoSquared => "the distances are right, but a real collision scatters with \
                                    probability α² instead of α = μs/μt: the albedo is applied \
                                    twice"
                .into(),
            Self::AlbedoSwapped => "the distances are right, but a real collision scatters with \
                                    probability 1 − α: absorption and scattering are swapped"
                .into(),
            Self::TransmittanceReported => "the estimates are not 0 or 1, as the escape \
                                            indicator is, yet their mean is T(L): a \
                                            transmittance is reported in place of the \
                                            indicator, so the variance is not the method's"
                .into(),
        }
    }
}

/// How well the samples fit a bug.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// The bug.
    pub alternative: Alternative,
    /// Its name, with its parameter.
    pub name: String,
    /// Its kind: `all-real`, `not-bounding`, `local-step`, `ray-marching`, `all-scatter`,
    /// `all-absorb`, `doubled-albedo`, `swapped-albedo` or `transmittance-reported`.
    pub kind: &'static str,
    /// What it is.
    pub explanation: String,
    /// The largest of the checks' statistic over its bound under the bug's distribution: at
    /// most 1, the samples fit it.
    pub score: f64,
    /// Whether they do.
    pub fits: bool,
}

/// A bug's distribution in one channel: its CDF on `[0, L)` tabulated on [`GRID`] intervals,
/// its escape and scattering probabilities, and the walks it was simulated from (0: exact).
struct Law {
    cdf: Vec<f64>,
    escape: f64,
    scattering: f64,
    simulated: u64,
}

impl Law {
    /// The free paths of a process of collisions at `rate(t)`, each scattering with probability
    /// `scatter(t)`.
    fn of_rate(medium: &Medium, rate: impl Fn(f64) -> f64, scatter: impl Fn(f64) -> f64) -> Self {
        let length = medium.length();
        let width = length / GRID as f64;
        let mut depth = 0.0_f64;
        let mut cdf = Vec::with_capacity(GRID + 1);
        cdf.push(0.0);
        let mut scattering = 0.0;
        for k in 0..GRID {
            let (a, b) = (k as f64 * width, (k + 1) as f64 * width);
            let before = (-depth).exp();
            depth += integrate_within(&rate, a, b, 1e-12 * width, 4)
                .value
                .max(0.0);
            let after = (-depth).exp();
            scattering += scatter(0.5 * (a + b)) * (before - after);
            cdf.push(1.0 - after);
        }
        Self {
            cdf,
            escape: (-depth).exp(),
            scattering,
            simulated: 0,
        }
    }

    /// The free paths of optical depth `depth(t)` (non-decreasing, from 0), each real collision
    /// scattering with the medium's albedo.
    fn of_depth(medium: &Medium, depth: impl Fn(f64) -> f64) -> Self {
        let length = medium.length();
        let width = length / GRID as f64;
        let mut cdf = Vec::with_capacity(GRID + 1);
        cdf.push(0.0);
        let mut scattering = 0.0;
        let mut before = 1.0;
        for k in 0..GRID {
            let after = (-depth((k + 1) as f64 * width)).exp();
            scattering += albedo(medium, (k as f64 + 0.5) * width) * (before - after);
            cdf.push(1.0 - after);
            before = after;
        }
        Self {
            cdf,
            escape: before,
            scattering,
            simulated: 0,
        }
    }

    /// The exact free paths of `medium`, each scattering with probability `scatter(α)`.
    fn exact_with_albedo(medium: &Medium, scatter: impl Fn(f64) -> f64) -> Self {
        Self::of_rate(
            medium,
            |t| medium.sigma_t(t),
            |t| scatter(albedo(medium, t)),
        )
    }

    /// The laws's score against `samples`.
    fn score(&self, samples: &ChannelSamples) -> f64 {
        let inflate = if self.simulated > 0 {
            (1.0 + samples.walks as f64 / self.simulated as f64).sqrt()
        } else {
            1.0
        };
        // On the grid: the table's own resolution, and a time that does not grow with the
        // samples.
        let ks = samples.ks_on_grid(&self.cdf) / (samples.ks_bound() * inflate);
        let off = |scores: &Welford, p: f64| {
            samples
                .sigmas_off(scores, p)
                .map_or(0.0, |off| off / (SIGMAS * inflate))
        };
        ks.max(off(&samples.escape, self.escape))
            .max(off(&samples.scattering, self.scattering))
    }
}

/// The albedo `μs/μt` at `t`.
fn albedo(medium: &Medium, t: f64) -> f64 {
    medium.scattering_probability(t, medium.sigma_t(t))
}

/// Delta tracking's bug of drawing each step with `μt` at the current point, simulated.
fn local_step(medium: &Medium, majorant: &PiecewiseConstant) -> Law {
    let length = medium.length();
    let mut distances = Vec::with_capacity(SIMULATED_WALKS as usize);
    let (mut escapes, mut scatterings) = (0u64, 0u64);
    for walk in 0..SIMULATED_WALKS {
        let mut rng = walk_rng(SIMULATION_SEED, walk);
        let mut t = 0.0;
        let mut ended = false;
        for _ in 0..SIMULATION_CAP {
            let sigma_here = medium.sigma_t(t);
            if sigma_here <= 0.0 {
                break;
            }
            t += -(-uniform(&mut rng)).ln_1p() / sigma_here;
            if t >= length {
                break;
            }
            let sigma_t = medium.sigma_t(t);
            if uniform(&mut rng) * majorant.eval(t) < sigma_t {
                distances.push(t);
                if uniform(&mut rng) < medium.scattering_probability(t, sigma_t) {
                    scatterings += 1;
                }
                ended = true;
                break;
            }
        }
        if !ended {
            escapes += 1;
        }
    }
    distances.sort_by(f64::total_cmp);
    let n = SIMULATED_WALKS as f64;
    let mut cdf = Vec::with_capacity(GRID + 1);
    let mut below = 0;
    for k in 0..=GRID {
        let t = k as f64 * length / GRID as f64;
        while below < distances.len() && distances[below] <= t {
            below += 1;
        }
        cdf.push(below as f64 / n);
    }
    Law {
        cdf,
        escape: escapes as f64 / n,
        scattering: scatterings as f64 / n,
        simulated: SIMULATED_WALKS,
    }
}

/// The bugs that apply to a setup's channel, each with its law, in the same order for every
/// channel: the scene's not-bounding majorant is among them when `scene_not_bounding` (in a
/// channel that it bounds, its law is the exact one).
fn laws(setup: &Setup, scene_not_bounding: bool) -> Vec<(Alternative, Law)> {
    let medium = setup.medium();
    let majorant = &setup.majorant;
    let mut laws = vec![
        (
            Alternative::AllReal,
            Law::of_rate(medium, |t| majorant.eval(t), |t| albedo(medium, t)),
        ),
        (Alternative::LocalStep, local_step(medium, majorant)),
        (
            Alternative::AllScatter,
            Law::exact_with_albedo(medium, |_| 1.0),
        ),
        (
            Alternative::AllAbsorb,
            Law::exact_with_albedo(medium, |_| 0.0),
        ),
        (
            Alternative::AlbedoSquared,
            Law::exact_with_albedo(medium, |albedo| albedo * albedo),
        ),
        (
            Alternative::AlbedoSwapped,
            Law::exact_with_albedo(medium, |albedo| 1.0 - albedo),
        ),
    ];
    if scene_not_bounding {
        laws.push((
            Alternative::SceneMajorantNotBounding,
            Law::of_rate(
                medium,
                |t| medium.sigma_t(t).min(majorant.eval(t)),
                |t| albedo(medium, t),
            ),
        ));
    }
    laws
}

/// Steps that the ray-marching bug is tried at, from `L` down to `L/1024` evenly in `log h`,
/// before the search about the best.
const RAY_MARCHING_STEPS: usize = 240;

/// Ray marching's free paths with step `step`: `μt` at each step's midpoint (the last step,
/// cut at `L`, at its own midpoint), so that the depth is piecewise linear in `t`.
fn ray_marching(medium: &Medium, step: f64) -> Law {
    let length = medium.length();
    let steps = (length / step).ceil().max(1.0) as usize;
    let mut prefix = Vec::with_capacity(steps + 1);
    let mut rates = Vec::with_capacity(steps);
    prefix.push(0.0);
    for k in 0..steps {
        let start = k as f64 * step;
        let end = (start + step).min(length);
        let rate = medium.sigma_t(0.5 * (start + end)).max(0.0);
        rates.push(rate);
        prefix.push(prefix[k] + rate * (end - start));
    }
    Law::of_depth(medium, |t| {
        let k = ((t / step) as usize).min(steps - 1);
        prefix[k] + rates[k] * (t - k as f64 * step)
    })
}

/// The not-bounding bug's law under a constant `sigma_maj`.
fn not_bounding(medium: &Medium, sigma_maj: f64) -> Law {
    Law::of_rate(
        medium,
        |t| medium.sigma_t(t).min(sigma_maj),
        |t| albedo(medium, t),
    )
}

/// The largest `μt` over the channels, sampled on the grid.
fn largest_sigma_t(setups: &[&Setup]) -> f64 {
    setups
        .iter()
        .map(|setup| {
            let medium = setup.medium();
            let length = medium.length();
            (0..=GRID)
                .map(|k| medium.sigma_t(k as f64 * length / GRID as f64))
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Every bug that applies, with how well `samples` fit it, best first.
pub fn rank(
    setup: &Setup,
    samples: &Samples,
    walks: u64,
    quantity: Quantity,
    method: Option<Method>,
) -> Vec<Fit> {
    let setups = channel_setups(setup);
    let sigma_t_max = largest_sigma_t(&setups);
    let scene_not_bounding = !setup.diagnostics.bound.bounding;
    let length = setup.length();
    let fit = |alternative: Alternative, score: f64| Fit {
        alternative,
        name: alternative.name(),
        kind: alternative.kind(),
        explanation: alternative.explanation(sigma_t_max),
        score,
        fits: score <= 1.0,
    };
    let mut fits = Vec::new();
    match samples {
        Samples::FreePath(rows) | Samples::Chromatic(rows) => {
            let channels: Vec<ChannelSamples> = (0..setups.len())
                .map(|channel| ChannelSamples::new(rows, walks, channel, length))
                .collect();
            // One alternative's score is its worst channel's.
            let mut scores: Vec<(Alternative, f64)> = Vec::new();
            for (setup, samples) in setups.iter().zip(&channels) {
                for (index, (alternative, law)) in
                    laws(setup, scene_not_bounding).iter().enumerate()
                {
                    let score = law.score(samples);
                    match scores.get_mut(index) {
                        Some(entry) => entry.1 = entry.1.max(score),
                        None => scores.push((*alternative, score)),
                    }
                }
            }
            // A fitted bug's score at one value of its parameter: its worst channel's.
            let worst = |law: &dyn Fn(&Medium) -> Law| {
                setups
                    .iter()
                    .zip(&channels)
                    .map(|(setup, samples)| law(setup.medium()).score(samples))
                    .fold(0.0, f64::max)
            };
            if sigma_t_max > 0.0 {
                let not_bounding_score =
                    |sigma_maj: f64| worst(&|medium| not_bounding(medium, sigma_maj));
                let (sigma_maj, score) = refine(not_bounding_score, sigma_t_max);
                scores.push((Alternative::NotBounding(sigma_maj), score));
            }
            let ray_marching_score = |step: f64| worst(&|medium| ray_marching(medium, step));
            let (step, score) = best_step(ray_marching_score, length);
            scores.push((Alternative::RayMarching(step), score));
            fits.extend(
                scores
                    .into_iter()
                    .map(|(alternative, score)| fit(alternative, score)),
            );
        }
        Samples::Estimates(estimates) => {
            let mut welford = Welford::default();
            estimates
                .iter()
                .for_each(|&estimate| welford.push(estimate));
            if quantity == Quantity::Transmittance {
                let count = indicator_count(estimates);
                let off = |p: f64, inflate: f64| {
                    significance::sigmas_off(&welford, p, count, None)
                        .map_or(f64::INFINITY, |off| off / (SIGMAS * inflate))
                };
                let escape_of = |laws: Vec<f64>| laws.iter().sum::<f64>() / laws.len() as f64;
                let per_channel: Vec<Vec<(Alternative, Law)>> = setups
                    .iter()
                    .map(|setup| laws(setup, scene_not_bounding))
                    .collect();
                for index in 0..per_channel[0].len() {
                    let alternative = per_channel[0][index].0;
                    // The albedo does not change T, and a fitted parameter fits any mean.
                    if alternative.is_fitted()
                        || matches!(
                            alternative,
                            Alternative::AllScatter
                                | Alternative::AllAbsorb
                                | Alternative::AlbedoSquared
                                | Alternative::AlbedoSwapped
                        )
                    {
                        continue;
                    }
                    let escape = escape_of(
                        per_channel
                            .iter()
                            .map(|laws| laws[index].1.escape)
                            .collect(),
                    );
                    let inflate = if per_channel[0][index].1.simulated > 0 {
                        (1.0 + walks as f64 / SIMULATED_WALKS as f64).sqrt()
                    } else {
                        1.0
                    };
                    fits.push(fit(alternative, off(escape, inflate)));
                }
                let indicator_expected =
                    method.is_some_and(|method| method.info().family == Family::FreePath);
                if indicator_expected && count.is_none() {
                    let exact = crate::walk::exact::References::new(setup).transmittance();
                    fits.push(fit(Alternative::TransmittanceReported, off(exact, 1.0)));
                }
            }
        }
    }
    // Best first; among the bugs that fit, one with no parameter fitted to the samples first
    // (a fitted one has a freedom to fit that the other lacks).
    fits.sort_by(|a, b| {
        (!a.fits, a.fits && a.alternative.is_fitted())
            .cmp(&(!b.fits, b.fits && b.alternative.is_fitted()))
            .then(a.score.total_cmp(&b.score))
    });
    // The best fit of each kind.
    let mut seen = Vec::new();
    fits.retain(|fit| {
        let first = !seen.contains(&fit.kind);
        seen.push(fit.kind);
        first
    });
    fits
}

/// The ray-marching step whose law fits best: a scan of [`RAY_MARCHING_STEPS`] steps, then a
/// finer scan between the neighbours of each of the best few (the score is rough in `h`: a
/// step boundary crossing a jump of `μt` moves it at once).
fn best_step(score: impl Fn(f64) -> f64, length: f64) -> (f64, f64) {
    let ratio = 1024f64.powf(1.0 / (RAY_MARCHING_STEPS - 1) as f64);
    let mut scanned: Vec<(f64, f64)> = (0..RAY_MARCHING_STEPS)
        .map(|index| {
            let step = length / ratio.powi(index as i32);
            (step, score(step))
        })
        .collect();
    scanned.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut best = scanned[0];
    for &(centre, _) in scanned.iter().take(6) {
        for sub in 0..=24 {
            let step = centre / ratio * ratio.powf(sub as f64 / 12.0);
            let candidate = (step, score(step));
            if candidate.1 < best.1 {
                best = candidate;
            }
        }
    }
    best
}

/// The constant majorant below `sigma_t_max` whose not-bounding law fits best: a scan of
/// [`MAJORANT_CANDIDATES`] values, then a golden-section search about the best.
fn refine(score: impl Fn(f64) -> f64, sigma_t_max: f64) -> (f64, f64) {
    let step = sigma_t_max / MAJORANT_CANDIDATES as f64;
    let (best, _) = (1..MAJORANT_CANDIDATES)
        .map(|index| {
            let sigma_maj = index as f64 * step;
            (sigma_maj, score(sigma_maj))
        })
        .fold((step, f64::INFINITY), |best, candidate| {
            if candidate.1 < best.1 {
                candidate
            } else {
                best
            }
        });
    let (mut lo, mut hi) = (
        (best - step).max(0.25 * step),
        (best + step).min(sigma_t_max),
    );
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..24 {
        let a = hi - ratio * (hi - lo);
        let b = lo + ratio * (hi - lo);
        if score(a) <= score(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    let sigma_maj = 0.5 * (lo + hi);
    (sigma_maj, score(sigma_maj))
}
