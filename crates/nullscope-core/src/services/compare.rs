#![forbid(unsafe_code)]
//! Every method that applies to a scene, side by side: each one's run is exactly what
//! `nullscope run` gives for it (the same [`run_report`], seed and walks), reduced to one row of
//! estimate, variance, cost and efficiency `1 / (variance × lookups)` against the closed forms.
//! A method that needs a bounding majorant on one that does not bound runs anyway and is marked
//! biased, with its measured bias.

use serde::Serialize;

use crate::services::report::{Report, run_report};
use crate::services::scene::Scene;
use crate::services::stats::RunControl;
use crate::walk::methods::{Family, Method, RunOptions};

/// What a row estimates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Quantity {
    /// `T(L)`, the transmittance (free-path and transmittance methods).
    #[serde(rename = "T(L)")]
    Transmittance,
    /// `L_ss`, the radiance singly scattered from the light (light methods).
    #[serde(rename = "L_ss")]
    SingleScattering,
}

impl Quantity {
    /// How the table writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Transmittance => "T(L)",
            Self::SingleScattering => "L_ss",
        }
    }

    /// The method that the efficiencies of this quantity are relative to.
    pub fn baseline(self) -> Method {
        match self {
            Self::Transmittance => Method::Delta,
            Self::SingleScattering => Method::LightDelta,
        }
    }
}

/// One method's row.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareRow {
    /// The method's name.
    pub method: &'static str,
    /// What it estimates.
    pub quantity: Quantity,
    /// Which question it answers: free paths (whose escapes estimate `T(L)`), `T(L)` alone, or
    /// `L_ss`.
    pub family: Family,
    /// The mean of the per-walk estimates.
    pub estimate: f64,
    /// Its standard error.
    pub std_error: f64,
    /// The exact value.
    pub exact: f64,
    /// `estimate − exact`.
    pub bias: f64,
    /// `|bias|` over the standard error (floored at double precision's resolution of the mean).
    pub sigmas_off: f64,
    /// `|bias|` over the exact standard error `σ/√N`, where the exact variance is known.
    pub sigmas_off_exact: Option<f64>,
    /// Whether the method is biased here: by construction (ray marching), or because it needs a
    /// bounding majorant and this one does not bound, or because walks hit the cap.
    pub biased: bool,
    /// Why, when it is.
    pub why_biased: Option<String>,
    /// The sample variance of one walk's estimate.
    pub variance: f64,
    /// Its closed form, where one exists.
    pub exact_variance: Option<f64>,
    /// Which variance `efficiency` is made of: the exact one, the sample's, or none, when the
    /// sample's cannot be trusted and no closed form exists.
    pub efficiency_from: VarianceSource,
    /// Why the sample variance cannot be trusted, where it cannot (whether or not the exact one
    /// stands in for it).
    pub variance_unreliable: Option<String>,
    /// Mean lookups of `μt` per walk.
    pub lookups_per_walk: f64,
    /// Its closed form, where one exists.
    pub expected_lookups_per_walk: Option<f64>,
    /// Mean tentative collisions per walk.
    pub tentative_per_walk: f64,
    /// Its closed form, where one exists.
    pub expected_tentative_per_walk: Option<f64>,
    /// `1 / (variance × lookups per walk)`, with the variance `efficiency_from` says: infinite
    /// for a zero-variance method, NaN (`null`) where no variance can be trusted.
    pub efficiency: f64,
    /// `efficiency` over the baseline's (delta tracking for `T(L)`, light-delta for `L_ss`), when
    /// the baseline ran.
    pub relative_efficiency: Option<f64>,
    /// Wall-clock time per walk, in nanoseconds, on all the run's threads.
    pub nanoseconds_per_walk: f64,
    /// Walks run.
    pub walks: u64,
}

/// Where the variance of an efficiency comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VarianceSource {
    /// The closed form.
    Exact,
    /// The sample's, which passed [`crate::services::stats::VarianceCheck`].
    Sample,
    /// None: the sample's failed the check and there is no closed form. The row is not ranked.
    Unreliable,
}

/// A method that does not apply to the scene, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Skipped {
    /// The method's name.
    pub method: &'static str,
    /// Why it cannot run here.
    pub reason: String,
}

/// The comparison of every method on one scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The scene's name.
    pub scene: String,
    /// Walks per method.
    pub walks: u64,
    /// The seed of every method's walks.
    pub seed: u64,
    /// One row per method that ran, in the registry's order.
    pub rows: Vec<CompareRow>,
    /// The methods that do not apply, and why.
    pub skipped: Vec<Skipped>,
    /// Whether the comparison was stopped before every method ran.
    pub interrupted: bool,
}

/// The options a comparison runs with: every method runs, and one that is biased here says so in
/// its row instead of being left out.
pub fn compare_options(options: &RunOptions) -> RunOptions {
    RunOptions {
        allow_bias: true,
        ..options.clone()
    }
}

/// One method's row from its report. `why_biased` says why the method is biased on this scene
/// when it is, before any walk.
pub fn row_from_report(method: Method, report: &Report, why_biased: Option<String>) -> CompareRow {
    let (quantity, estimate, std_error, exact) = match &report.single_scattering {
        Some(single) => (
            Quantity::SingleScattering,
            single.estimate,
            single.std_error,
            single.exact,
        ),
        None => (
            Quantity::Transmittance,
            report.transmittance.estimate,
            report.transmittance.std_error,
            report.transmittance.exact.unwrap_or(f64::NAN),
        ),
    };
    let bias = estimate - exact;
    // The report's, whose standard error is floored at double precision's resolution.
    let sigmas_off = report.variance.sigmas_off.abs();
    // The run's own warnings say it best ("majorant does not bound on [1.106, 1.294]: delta is
    // biased here"); else what is known of the method, else the cap.
    let why_biased = report
        .warnings
        .iter()
        .find(|warning| warning.contains(" is biased"))
        .cloned()
        // Biased by construction, unless its own closed form shows it exact on this scene.
        .or(why_biased.filter(|_| {
            !report
                .warnings
                .iter()
                .any(|warning| warning.contains(" is exact here"))
        }))
        .or_else(|| {
            (report.capped_walks > 0).then(|| format!("{} walks hit the cap", report.capped_walks))
        });
    let variance = report.variance.estimate;
    let lookups = report.cost.lookups_per_walk;
    let efficiency_from = match (report.variance.exact, report.variance.reliable) {
        (Some(_), _) => VarianceSource::Exact,
        (None, true) => VarianceSource::Sample,
        (None, false) => VarianceSource::Unreliable,
    };
    let efficiency = match report.variance.trusted() {
        Some(trusted) if trusted * lookups > 0.0 => 1.0 / (trusted * lookups),
        // A zero variance (or no lookups): infinitely efficient. A NaN one: none at all.
        Some(trusted) if trusted * lookups == 0.0 => f64::INFINITY,
        _ => f64::NAN,
    };
    let sigmas_off_exact = report.variance.sigmas_off_exact.map(f64::abs);
    CompareRow {
        method: method.name(),
        quantity,
        family: method.info().family,
        estimate,
        std_error,
        exact,
        bias,
        sigmas_off,
        sigmas_off_exact,
        biased: why_biased.is_some(),
        why_biased,
        variance,
        exact_variance: report.variance.exact,
        efficiency_from,
        variance_unreliable: report.variance.reason.clone(),
        lookups_per_walk: lookups,
        expected_lookups_per_walk: report.cost.expected_lookups_per_walk,
        tentative_per_walk: report.cost.tentative_per_walk,
        expected_tentative_per_walk: report.cost.expected_tentative_per_walk,
        efficiency,
        relative_efficiency: None,
        nanoseconds_per_walk: 1e9 * report.seconds / report.walks.max(1) as f64,
        walks: report.walks,
    }
}

/// Why `method` is biased before any walk runs, if it is: by construction, or because it needs
/// a bounding majorant and the scene's does not bound (`bounding`).
pub fn known_bias(method: Method, bounding: bool) -> Option<String> {
    let info = method.info();
    if info.biased {
        return Some("biased by construction".to_owned());
    }
    (info.needs_bound && !bounding)
        .then(|| "needs a bounding majorant; this one does not bound".to_owned())
}

/// Sets each row's efficiency relative to its quantity's baseline.
pub fn set_relative_efficiencies(rows: &mut [CompareRow]) {
    let baseline = |quantity: Quantity| {
        rows.iter()
            .find(|row| row.method == quantity.baseline().name())
            .map(|row| row.efficiency)
    };
    let baselines = [
        baseline(Quantity::Transmittance),
        baseline(Quantity::SingleScattering),
    ];
    for row in rows.iter_mut() {
        let base = match row.quantity {
            Quantity::Transmittance => baselines[0],
            Quantity::SingleScattering => baselines[1],
        };
        row.relative_efficiency = base
            .filter(|base| base.is_finite() && *base > 0.0)
            .map(|base| row.efficiency / base)
            .filter(|relative| !relative.is_nan());
    }
}

/// Runs every method that applies to `scene`, `walks` walks each from `seed`, as `nullscope run`
/// would, and sets them side by side. `on_row` sees each row as it is done (the app fills its
/// table so); `control` can stop the comparison between and within methods.
pub fn compare(
    scene: &Scene,
    options: &RunOptions,
    walks: u64,
    seed: u64,
    control: RunControl<'_>,
    mut on_row: impl FnMut(&CompareRow),
) -> Comparison {
    let options = compare_options(options);
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    let mut interrupted = false;
    for &method in Method::ALL {
        if control
            .stop
            .is_some_and(|stop| stop.load(std::sync::atomic::Ordering::Relaxed))
        {
            interrupted = true;
            break;
        }
        if method.info().family == Family::Light && scene.light.is_none() {
            skipped.push(Skipped {
                method: method.name(),
                reason: "the scene has no light".to_owned(),
            });
            continue;
        }
        match run_report(scene, method, &options, walks, seed, None, control) {
            Ok((report, _)) => {
                interrupted |= report.interrupted;
                let row = row_from_report(
                    method,
                    &report,
                    known_bias(method, report.majorant.bounding),
                );
                on_row(&row);
                rows.push(row);
            }
            Err(error) => skipped.push(Skipped {
                method: method.name(),
                reason: error.to_string(),
            }),
        }
    }
    set_relative_efficiencies(&mut rows);
    Comparison {
        scene: scene.file.name.clone(),
        walks,
        seed,
        rows,
        skipped,
        interrupted,
    }
}

/// One point of a convergence curve: the running estimate after `walks` walks and its absolute
/// error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ConvergencePoint {
    /// Walks so far.
    pub walks: u64,
    /// The running estimate.
    pub estimate: f64,
    /// `|estimate − exact|`.
    pub error: f64,
}

/// The first walk count a convergence curve reports, and the growth of the next: each point
/// doubles the walks of the last.
pub const CONVERGENCE_FIRST: u64 = 16;

/// The convergence of `prepared` to `exact`: its running estimate after 16, 32, 64, … walks
/// (walk `i` seeded by `(seed, i)`), up to `walks`, which is always the last point. Runs on the
/// calling thread, walk by walk in order; stops early, with the points so far, when `control`
/// says so.
pub fn convergence(
    prepared: &crate::walk::methods::Prepared,
    exact: f64,
    walks: u64,
    seed: u64,
    control: RunControl<'_>,
) -> Vec<ConvergencePoint> {
    let length = prepared.setup().length();
    let mut accumulator = crate::services::stats::Accumulator::new(length, 1);
    let mut points = Vec::new();
    let mut done = 0;
    let mut next = CONVERGENCE_FIRST.min(walks);
    while done < walks {
        if control
            .stop
            .is_some_and(|stop| stop.load(std::sync::atomic::Ordering::Relaxed))
        {
            break;
        }
        crate::services::stats::run_range(
            prepared,
            seed,
            done,
            next - done,
            &mut accumulator,
            |_, _| {},
        );
        done = next;
        let estimate = accumulator.estimate.mean;
        points.push(ConvergencePoint {
            walks: done,
            estimate,
            error: (estimate - exact).abs(),
        });
        next = next.saturating_mul(2).min(walks);
    }
    points
}
