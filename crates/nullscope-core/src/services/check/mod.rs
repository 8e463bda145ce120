#![forbid(unsafe_code)]
//! Judging someone else's tracker from its samples (docs/theory.md §6.5): the distances, escapes
//! and scatterings of free-path samples, or the mean and variance of per-walk estimates, against
//! the scene's exact answer; and where a check fails, the common bug whose distribution fits
//! the samples best ([`alternatives`]).

pub mod alternatives;
pub mod samples;
mod significance;
mod statistics;
pub mod trace;

use serde::Serialize;

use crate::error::MethodError;
use crate::media::spectrum::{CHANNEL_NAMES, CHANNELS};
use crate::services::scene::Scene;
use crate::services::stats::{VarianceCheck, Welford};
use crate::walk::exact::{Reference, References, cdf, light_variances};
use crate::walk::methods::{Family, Method, RunOptions, Setup};

pub use alternatives::{Alternative, Fit};
pub use samples::{FreePathRow, MAX_ROWS, Samples, SamplesError};
pub use statistics::{KS_CRITICAL, MIN_WALKS, Quantity, SIGMAS, WEIGHTED_CRITICAL};
pub use trace::{Contradiction, ContradictionKind, Trace};

use statistics::{ChannelSamples, channel_setups, indicator_count};

/// What the check is told about the samples beside the scene.
#[derive(Clone, Debug, Default)]
pub struct CheckOptions {
    /// What the estimates estimate (`None`: the method's quantity, else `T(L)`).
    pub quantity: Option<Quantity>,
    /// The method the samples claim to follow, whose closed-form variance their variance is
    /// checked against.
    pub method: Option<Method>,
    /// The scene's settings (the cap, the methods' settings).
    pub run: RunOptions,
}

/// One check: a statistic against its bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// What is checked, in a few words.
    pub name: String,
    /// The channel (`red`, `green`, `blue`) for a chromatic medium.
    pub channel: Option<&'static str>,
    /// What the statistic is.
    pub statistic_name: String,
    /// The statistic.
    pub statistic: f64,
    /// The bound it must stay at or under.
    pub bound: f64,
    /// The samples' value and the exact one, where the check compares two numbers.
    pub observed: Option<f64>,
    /// The exact value.
    pub exact: Option<f64>,
    /// Whether it held.
    pub passed: bool,
}

/// A report's verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every check held.
    Pass,
    /// Some check failed.
    Fail,
}

/// What `check` found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckReport {
    /// Pass or fail.
    pub verdict: Verdict,
    /// The samples' form.
    pub form: &'static str,
    /// What they estimate.
    pub quantity: Quantity,
    /// How many walks.
    pub walks: u64,
    /// Each check, in order.
    pub checks: Vec<Check>,
    /// The bug whose distribution fits best, when a check failed.
    pub diagnosis: Option<Fit>,
    /// How well each common bug fits, best first (when a check failed).
    pub alternatives: Vec<Fit>,
    /// What the checks could not judge, or judged on a shaky variance.
    pub warnings: Vec<String>,
}

/// Why a check cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckError {
    /// The scene or the method cannot be set up.
    #[error(transparent)]
    Method(#[from] MethodError),
    /// The samples do not fit the scene.
    #[error("{0}")]
    Samples(String),
}

/// Judges `samples` against the exact answers of `scene`.
pub fn check_samples(
    scene: &Scene,
    samples: &Samples,
    options: &CheckOptions,
) -> Result<CheckReport, CheckError> {
    let setup = scene.setup(&options.run)?;
    let walks = samples.walks();
    if walks < MIN_WALKS {
        return Err(CheckError::Samples(format!(
            "{walks} walk(s): the checks need at least {MIN_WALKS}"
        )));
    }
    let method_quantity = options.method.map(|method| match method.info().family {
        Family::Light => Quantity::SingleScattering,
        _ => Quantity::Transmittance,
    });
    let quantity = options
        .quantity
        .or(method_quantity)
        .unwrap_or(Quantity::Transmittance);
    if let (Some(method), Some(given)) = (options.method, options.quantity)
        && method_quantity != Some(given)
    {
        return Err(CheckError::Samples(format!(
            "--quantity {} and --method {method}, which estimates {}, disagree",
            given.name(),
            method_quantity.map_or("", |quantity| quantity.name())
        )));
    }
    let mut report = CheckReport {
        verdict: Verdict::Pass,
        form: samples.form(),
        quantity,
        walks,
        checks: Vec::new(),
        diagnosis: None,
        alternatives: Vec::new(),
        warnings: Vec::new(),
    };
    match samples {
        Samples::FreePath(rows) | Samples::Chromatic(rows) => {
            if quantity != Quantity::Transmittance {
                return Err(CheckError::Samples(
                    "free-path samples estimate T(L): --quantity lss takes the `estimate` form"
                        .into(),
                ));
            }
            let chromatic = matches!(samples, Samples::Chromatic(_));
            if chromatic != setup.is_chromatic() {
                return Err(CheckError::Samples(if chromatic {
                    "the samples have a weight per channel, but the scene's medium is grey: use \
                     the form `distance,weight,event`"
                        .into()
                } else {
                    "the scene's medium is chromatic: its samples need a weight per channel, \
                     `walk,distance,weight_r,weight_g,weight_b,event`"
                        .into()
                }));
            }
            check_free_paths(&setup, rows, walks, &mut report);
        }
        Samples::Estimates(estimates) => {
            check_estimates(scene, &setup, estimates, options, quantity, &mut report)?;
        }
    }
    if report.checks.iter().any(|check| !check.passed) {
        report.verdict = Verdict::Fail;
        report.alternatives = alternatives::rank(&setup, samples, walks, quantity, options.method);
        report.diagnosis = report.alternatives.first().cloned();
    }
    Ok(report)
}

fn check_free_paths(setup: &Setup, rows: &[FreePathRow], walks: u64, report: &mut CheckReport) {
    let setups = channel_setups(setup);
    let length = setup.length();
    for (channel, channel_setup) in setups.iter().enumerate() {
        let name = (setups.len() == CHANNELS).then_some(CHANNEL_NAMES[channel]);
        let medium = channel_setup.medium();
        let reference = Reference::new(channel_setup).expect("a channel's setup is grey");
        let samples = ChannelSamples::new(rows, walks, channel, length);
        report.checks.push(Check {
            name: "real collisions on the ray [0, L]".into(),
            channel: name,
            statistic_name: "real collisions outside".into(),
            statistic: samples.outside as f64,
            bound: 0.0,
            observed: None,
            exact: None,
            passed: samples.outside == 0,
        });
        let statistic = samples.ks(|t| cdf(medium, t));
        let bound = samples.ks_bound();
        report.checks.push(Check {
            name: "distances follow the free-path CDF F(t) = 1 − T(t)".into(),
            channel: name,
            statistic_name: if samples.unweighted {
                "KS sup|F_N − F| (α = 0.001)".into()
            } else {
                "weighted KS sup|F_w − F| (α ≤ 0.001)".into()
            },
            statistic,
            bound,
            observed: None,
            exact: None,
            passed: statistic <= bound,
        });
        for (what, scores, exact) in [
            (
                "escape probability is T(L)",
                &samples.escape,
                reference.transmittance,
            ),
            (
                "scattering probability is ∫μs T",
                &samples.scattering,
                reference.scattering,
            ),
        ] {
            let off = samples.sigmas_off(scores, exact);
            if off.is_none() {
                report.warnings.push(format!(
                    "{what}{}: every walk scores {}, and a weighted score has no known \
                     variance: not judged (a rare event, unseen in {walks} walks)",
                    name.map(|name| format!(" ({name})")).unwrap_or_default(),
                    scores.mean
                ));
            }
            report.checks.push(Check {
                name: what.into(),
                channel: name,
                statistic_name: "|mean − exact| / (σ/√N)".into(),
                statistic: off.unwrap_or(0.0),
                bound: SIGMAS,
                observed: Some(scores.mean),
                exact: Some(exact),
                passed: off.is_none_or(|off| off <= SIGMAS),
            });
        }
    }
    if !setup.diagnostics.bound.bounding {
        report.warnings.push(
            "the scene's majorant does not bound μt everywhere: the exact answers hold for any \
             tracker, but delta tracking under this majorant is biased"
                .into(),
        );
    }
}

/// The exact mean and closed-form variance of the estimates, and what the variance is.
fn exact_of_estimates(
    scene: &Scene,
    setup: &Setup,
    references: &References,
    estimates: &[f64],
    options: &CheckOptions,
    quantity: Quantity,
) -> Result<(f64, Option<(f64, String)>), CheckError> {
    let exact = match quantity {
        Quantity::Transmittance => references.transmittance(),
        Quantity::SingleScattering => {
            let Some(reference) = references.grey() else {
                return Err(CheckError::Samples(
                    "L_ss estimates are checked on grey scenes only".into(),
                ));
            };
            reference.single_scattering.ok_or_else(|| {
                CheckError::Samples(
                    "--quantity lss: the scene has no light, so it has no L_ss".into(),
                )
            })?
        }
    };
    if let Some(method) = options.method {
        let prepared = scene.prepare(method, &options.run)?;
        // The light methods' closed forms are in `light_variances` (free-path sampling's holds
        // under a bounding majorant).
        let light = light_variances(setup).and_then(|variances| match method {
            Method::LightDelta if setup.diagnostics.bound.bounding => Some(variances.free_path),
            Method::Equiangular => Some(variances.equiangular),
            _ => None,
        });
        let variance = prepared.expected(references).variance.or(light);
        return Ok((
            exact,
            variance.map(|variance| (variance, format!("{method}'s closed form"))),
        ));
    }
    let binary = indicator_count(estimates).is_some();
    if quantity == Quantity::Transmittance && binary && !setup.is_chromatic() {
        return Ok((
            exact,
            Some((
                exact * (1.0 - exact),
                "the escape indicator's T(L)(1 − T(L))".into(),
            )),
        ));
    }
    Ok((exact, None))
}

fn check_estimates(
    scene: &Scene,
    setup: &Setup,
    estimates: &[f64],
    options: &CheckOptions,
    quantity: Quantity,
    report: &mut CheckReport,
) -> Result<(), CheckError> {
    let references = References::new(setup);
    let (exact, variance) =
        exact_of_estimates(scene, setup, &references, estimates, options, quantity)?;
    let mut welford = Welford::default();
    estimates
        .iter()
        .for_each(|&estimate| welford.push(estimate));
    let trust = VarianceCheck::of(&welford, Some(exact), variance.as_ref().map(|v| v.0));
    if let Some(reason) = &trust.reason {
        report.warnings.push(format!(
            "the sample variance cannot be trusted, and the mean's bound rests on it: {reason}"
        ));
    }
    // Indicators (every estimate 0 or 1) are a binomial count; a closed-form variance gives
    // the mean's standard error exactly; else the sample's.
    let count = indicator_count(estimates);
    let off = significance::sigmas_off(
        &welford,
        exact,
        count.filter(|_| (0.0..=1.0).contains(&exact)),
        variance.as_ref().map(|v| v.0),
    );
    if off.is_none() {
        report.warnings.push(format!(
            "every walk gave {}, and no closed-form variance is known: the mean is not judged \
             (a rare event, unseen in {} walks)",
            welford.mean, welford.count
        ));
    }
    report.checks.push(Check {
        name: match quantity {
            Quantity::Transmittance => "mean estimate is T(L)".into(),
            Quantity::SingleScattering => "mean estimate is L_ss".into(),
        },
        channel: None,
        statistic_name: "|mean − exact| / (σ/√N)".into(),
        statistic: off.unwrap_or(0.0),
        bound: SIGMAS,
        observed: Some(welford.mean),
        exact: Some(exact),
        passed: off.is_none_or(|off| off <= SIGMAS),
    });
    match variance {
        // Every walk the same: the sample has not seen the walks that differ (a rare event),
        // and says nothing of the variance.
        Some((_, what)) if welford.m2 <= 0.0 => report.warnings.push(format!(
            "every walk gave {}: the variance is not checked against {what} (the walks that \
             differ were not seen in {} walks)",
            welford.mean, welford.count
        )),
        Some((exact_variance, what)) => {
            let sample = welford.variance();
            // On a log scale, where the sample variance's skewed spread (a few large walks
            // raise it, and its own spread with it) is nearly symmetric: the relative variance
            // of s² (`Welford::variance_of_variance`) is the variance of ln s². With no spread,
            // any exact spread is off.
            let relative = welford.variance_of_variance().max(0.0).sqrt();
            let off = if (sample - exact_variance).abs() <= 1e-12 * exact_variance.abs().max(1e-300)
            {
                0.0
            } else if sample > 0.0 && exact_variance > 0.0 && relative > 0.0 {
                (sample / exact_variance).ln().abs() / relative
            } else {
                f64::INFINITY
            };
            report.checks.push(Check {
                name: format!("variance is {what}"),
                channel: None,
                statistic_name: "|ln(s²/σ²)| / SE(ln s²)".into(),
                statistic: off,
                bound: SIGMAS,
                observed: Some(sample),
                exact: Some(exact_variance),
                passed: off <= SIGMAS,
            });
        }
        None => report.warnings.push(
            "the variance is not checked: give --method to check it against that method's \
             closed form"
                .into(),
        ),
    }
    Ok(())
}

/// What the check of a trace found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceReport {
    /// Pass when the scene contradicts nothing in the trace.
    pub verdict: Verdict,
    /// The walks.
    pub walks: usize,
    /// The events, in all walks.
    pub events: usize,
    /// How many contradictions of each kind, in [`ContradictionKind::ALL`]'s order.
    pub counts: Vec<(ContradictionKind, usize)>,
    /// Every contradiction, walk by walk.
    pub contradictions: Vec<Contradiction>,
}

/// Checks a user's trace against `scene`: every event that the scene contradicts.
pub fn check_trace(
    scene: &Scene,
    trace: &Trace,
    options: &CheckOptions,
) -> Result<TraceReport, CheckError> {
    let setup = scene.setup(&options.run)?;
    if setup.is_chromatic() {
        return Err(CheckError::Samples(
            "traces are checked on grey scenes: a chromatic scene's walks have a μt per channel"
                .into(),
        ));
    }
    let contradictions = trace.contradictions(&setup, options.method);
    let counts = ContradictionKind::ALL
        .iter()
        .map(|&kind| {
            (
                kind,
                contradictions.iter().filter(|c| c.kind == kind).count(),
            )
        })
        .filter(|(_, count)| *count > 0)
        .collect();
    Ok(TraceReport {
        verdict: if contradictions.is_empty() {
            Verdict::Pass
        } else {
            Verdict::Fail
        },
        walks: trace.walks.len(),
        events: trace.events(),
        counts,
        contradictions,
    })
}
