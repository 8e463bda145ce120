#![forbid(unsafe_code)]
//! A run of many walks of one method on one scene, summarised against the exact answer: what the
//! command line prints and the app's status bar shows.

use web_time::Instant;

use serde::Serialize;

use crate::error::MethodError;
use crate::media::medium::Media;
use crate::media::spectrum::{CHANNEL_NAMES, CHANNELS};
use crate::services::scene::Scene;
use crate::services::stats::{
    Accumulator, RunControl, SampleSink, VarianceCheck, Welford, run_parallel_with_samples,
};
use crate::walk::exact::{Reference, References};
use crate::walk::methods::{Family, Method, RunOptions};
use crate::walk::trace::{Event, EventKind};

/// Number of histogram bins of a report.
pub const REPORT_BINS: usize = 64;

/// `T(L)`: the estimate, its standard error and the exact value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TransmittanceReport {
    /// Mean of the per-walk estimates.
    pub estimate: f64,
    /// `σ/√N`.
    pub std_error: f64,
    /// `exp(−τ(0, L))`.
    pub exact: Option<f64>,
}

/// The variance of the per-walk estimate, whether the sample's can be trusted, and how far the
/// estimate lies from the exact answer in units of each.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VarianceReport {
    /// The sample variance.
    pub estimate: f64,
    /// The closed form, where one exists.
    pub exact: Option<f64>,
    /// Whether the sample variance can be trusted ([`VarianceCheck`]).
    pub reliable: bool,
    /// Why it cannot, where it cannot.
    pub reason: Option<String>,
    /// [`crate::services::stats::Welford::variance_of_variance`], one statistic the verdict rests on
    /// (`null` when every walk gave the same value).
    pub variance_of_variance: f64,
    /// [`crate::services::stats::Welford::largest_share`], the other.
    pub largest_share: f64,
    /// `(estimate − exact) / (s/√N)`, with the sample's standard deviation `s`.
    pub sigmas_off: f64,
    /// `(estimate − exact) / (σ/√N)`, with the exact `σ`, where it is known: the distance that a
    /// heavy tail cannot hide.
    pub sigmas_off_exact: Option<f64>,
}

impl VarianceReport {
    /// The report of the per-walk estimates `estimate` against the exact mean `exact_mean` and,
    /// where one exists, the exact variance.
    pub fn new(estimate: &Welford, exact_mean: f64, exact_variance: Option<f64>) -> Self {
        let check = VarianceCheck::of(estimate, Some(exact_mean), exact_variance);
        let deviation = estimate.mean - exact_mean;
        // Double precision resolves a mean of many walks to about 1e-13 of itself: a smaller
        // standard error would call rounding a bias.
        let resolution = crate::services::stats::RESOLUTION * exact_mean.abs();
        let sigmas = |std_error: f64| {
            let std_error = std_error.max(resolution);
            if std_error > 0.0 {
                deviation / std_error
            } else if deviation == 0.0 {
                0.0
            } else {
                deviation.signum() * f64::INFINITY
            }
        };
        let walks = estimate.count.max(1) as f64;
        Self {
            estimate: estimate.variance(),
            exact: exact_variance,
            reliable: check.reliable,
            reason: check.reason,
            variance_of_variance: check.variance_of_variance,
            largest_share: check.largest_share,
            sigmas_off: sigmas(estimate.std_error()),
            sigmas_off_exact: exact_variance
                .filter(|variance| variance.is_finite() && *variance >= 0.0)
                .map(|variance| sigmas((variance / walks).sqrt())),
        }
    }

    /// The variance a comparison ranks by: the exact one where known, else the sample's when it
    /// is reliable; `None` when neither can be trusted.
    pub fn trusted(&self) -> Option<f64> {
        self.exact.or(self.reliable.then_some(self.estimate))
    }
}

/// Cost per walk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CostReport {
    /// Mean tentative collisions in `[0, L)`, the real one included.
    pub tentative_per_walk: f64,
    /// Mean evaluations of `μt`.
    pub lookups_per_walk: f64,
    /// The closed form of `tentative_per_walk`, where one exists.
    pub expected_tentative_per_walk: Option<f64>,
    /// The closed form of `lookups_per_walk`, where one exists.
    pub expected_lookups_per_walk: Option<f64>,
}

/// The majorant's diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MajorantReport {
    /// Whether `μ̄ ≥ μt` everywhere.
    pub bounding: bool,
    /// `∫μ̄`.
    pub integral: f64,
    /// `∫μt / ∫μ̄`.
    pub efficiency: f64,
}

/// `L_ss`, the radiance singly scattered from the light: the estimate against the exact value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SingleScatteringReport {
    /// Mean of the per-walk estimates.
    pub estimate: f64,
    /// `σ/√N`.
    pub std_error: f64,
    /// `∫_0^L T μs f` by adaptive quadrature.
    pub exact: f64,
    /// A bound on the quadrature error of `exact`.
    pub exact_error: f64,
    /// The relative error of one walk, `σ / L_ss`: what the distance pdf changes.
    pub relative_error_per_walk: f64,
}

/// One channel of a run through a chromatic medium.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelReport {
    /// `r`, `g` or `b`.
    pub channel: &'static str,
    /// `T_λ(L)`.
    pub transmittance: TransmittanceReport,
    /// The variance of the per-walk estimate of `T_λ(L)`.
    pub variance: f64,
    /// `∫μs,λ T_λ`, the probability that the free path ends in a scattering (free-path methods).
    pub scattering: Option<TransmittanceReport>,
    /// `τ_λ(0, L)`.
    pub optical_depth: f64,
}

/// The summary of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The scene's name.
    pub scene: String,
    /// The method's name.
    pub method: &'static str,
    /// Number of walks done (fewer than asked for when the run was interrupted).
    pub walks: u64,
    /// The seed.
    pub seed: u64,
    /// `T(L)`. A method that estimates `L_ss` has no estimate of it: `estimate` and `std_error`
    /// are then NaN (`null` in JSON) beside the exact value.
    pub transmittance: TransmittanceReport,
    /// `L_ss`, for a method that estimates it (docs/theory.md §7).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub single_scattering: Option<SingleScatteringReport>,
    /// Variance of the per-walk estimate.
    pub variance: VarianceReport,
    /// Cost.
    pub cost: CostReport,
    /// Majorant diagnostics.
    pub majorant: MajorantReport,
    /// `τ(0, L)`.
    pub optical_depth: f64,
    /// Walks that hit the cap.
    pub capped_walks: u64,
    /// Wall-clock seconds of the walks.
    pub seconds: f64,
    /// Walks per second.
    pub walks_per_second: f64,
    /// Whether the run was stopped before all the walks asked for were done.
    pub interrupted: bool,
    /// What the user should know: non-bounding majorants, bias, underflow, capped walks.
    pub warnings: Vec<String>,
    /// Per channel, for a chromatic scene (whose `transmittance` is then the mean over the
    /// channels).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<ChannelReport>>,
}

/// [`scene_warnings`] of each reference: a chromatic scene's name their channel.
pub fn media_warnings(references: &References) -> Vec<String> {
    match references {
        References::Grey(reference) => scene_warnings(reference),
        References::Rgb(channels) => CHANNEL_NAMES
            .iter()
            .zip(channels.iter())
            .flat_map(|(name, reference)| {
                scene_warnings(reference)
                    .into_iter()
                    .map(move |warning| format!("channel {name}: {warning}"))
            })
            .collect(),
    }
}

/// Warnings about the scene itself, for every method: underflow of `T(L)`.
pub fn scene_warnings(reference: &Reference) -> Vec<String> {
    let mut warnings = Vec::new();
    if reference.underflow {
        warnings.push(format!(
            "T(L) = exp(-{:.4e}) underflows to {:e}: estimates of it are 0 to double precision",
            reference.optical_depth, reference.transmittance
        ));
    }
    warnings
}

/// Runs `walks` walks of `method` on `scene` and summarises them. `samples`, if given, receives
/// every free-path sample in walk order; `control` shows progress and can stop the run early.
pub fn run_report(
    scene: &Scene,
    method: Method,
    options: &RunOptions,
    walks: u64,
    seed: u64,
    samples: Option<SampleSink<'_>>,
    control: RunControl<'_>,
) -> Result<(Report, Accumulator), MethodError> {
    let prepared = scene.prepare(method, options)?;
    let setup = prepared.setup();
    let references = References::new(setup);
    let mut warnings = prepared.check_with(&references)?;
    warnings.extend(media_warnings(&references));
    let expected = prepared.expected(&references);
    let start = Instant::now();
    let accumulator =
        run_parallel_with_samples(&prepared, seed, walks, REPORT_BINS, samples, control);
    let interrupted = accumulator.walks() < walks;
    let seconds = start.elapsed().as_secs_f64();
    let walks = accumulator.walks();
    if interrupted {
        warnings.push(format!(
            "interrupted: {walks} walks done, and the estimate is theirs"
        ));
    }
    if accumulator.capped > 0 {
        warnings.push(format!(
            "{} walk(s) hit the cap of {} tentative collisions: the estimate is biased",
            accumulator.capped, options.cap
        ));
    }
    let diagnostics = &setup.diagnostics;
    let free_path = method.info().family == Family::FreePath;
    let light = method.info().family == Family::Light;
    let channels = match (references.channels(), &accumulator.channels) {
        (Some(references), Some(channels)) => Some(
            (0..CHANNELS)
                .map(|channel| ChannelReport {
                    channel: CHANNEL_NAMES[channel],
                    transmittance: TransmittanceReport {
                        estimate: channels.estimate[channel].mean,
                        std_error: channels.estimate[channel].std_error(),
                        exact: Some(references[channel].transmittance),
                    },
                    variance: channels.estimate[channel].variance(),
                    scattering: free_path.then(|| TransmittanceReport {
                        estimate: channels.scattering[channel].mean,
                        std_error: channels.scattering[channel].std_error(),
                        exact: Some(references[channel].scattering),
                    }),
                    optical_depth: references[channel].optical_depth,
                })
                .collect(),
        ),
        _ => None,
    };
    let (exact_transmittance, optical_depth) =
        (references.transmittance(), references.optical_depth());
    // The light methods refuse chromatic media (their check), so their reference is grey.
    let grey = references.grey();
    let single_scattering = grey.and_then(|reference| reference.single_scattering);
    let single_scattering_error = grey.map_or(0.0, |reference| reference.single_scattering_error);
    let report = Report {
        scene: scene.file.name.clone(),
        method: method.name(),
        walks,
        seed,
        transmittance: if light {
            TransmittanceReport {
                estimate: f64::NAN,
                std_error: f64::NAN,
                exact: Some(exact_transmittance),
            }
        } else {
            TransmittanceReport {
                estimate: accumulator.estimate.mean,
                std_error: accumulator.estimate.std_error(),
                exact: Some(exact_transmittance),
            }
        },
        single_scattering: light.then_some(()).and(single_scattering).map(|exact| {
            SingleScatteringReport {
                estimate: accumulator.estimate.mean,
                std_error: accumulator.estimate.std_error(),
                exact,
                exact_error: single_scattering_error,
                relative_error_per_walk: if exact > 0.0 {
                    accumulator.estimate.variance().sqrt() / exact
                } else {
                    f64::NAN
                },
            }
        }),
        variance: VarianceReport::new(
            &accumulator.estimate,
            if light {
                single_scattering.unwrap_or(f64::NAN)
            } else {
                exact_transmittance
            },
            expected.variance,
        ),
        cost: CostReport {
            tentative_per_walk: accumulator.tentative_per_walk(),
            lookups_per_walk: accumulator.lookups_per_walk(),
            expected_tentative_per_walk: expected.tentative,
            expected_lookups_per_walk: expected.lookups,
        },
        majorant: MajorantReport {
            bounding: diagnostics.bound.bounding,
            integral: diagnostics.integral,
            efficiency: diagnostics.efficiency,
        },
        optical_depth,
        capped_walks: accumulator.capped,
        seconds,
        walks_per_second: if seconds > 0.0 {
            walks as f64 / seconds
        } else {
            0.0
        },
        interrupted,
        warnings,
        channels,
    };
    Ok((report, accumulator))
}

/// The figures of an accumulation as one CSV table, for slides and papers: a header comment,
/// then rows `row,t_min,t_max,value,std_error,exact`. The first rows are the run's figures
/// (`T(L)`, lookups and tentative collisions per walk: `t_min` and `t_max` empty), then one
/// `density` row per histogram bin of the free-path samples, with the exact density of the bin
/// (`medium`'s, from its CDF). `exact` is the closed form (`expected`), empty where none is known.
pub fn accumulation_csv(
    title: &str,
    accumulator: &Accumulator,
    references: &References,
    expected: &crate::walk::methods::Expected,
    media: &Media,
) -> String {
    let optional = |value: Option<f64>| value.map_or(String::new(), |value| format!("{value}"));
    let mut text = format!(
        "# nullscope: {}; {} walks\nrow,t_min,t_max,value,std_error,exact\n",
        title.replace(['\n', '\r'], " "),
        accumulator.walks()
    );
    text.push_str(&format!(
        "T(L),,,{},{},{}\n",
        accumulator.estimate.mean,
        accumulator.estimate.std_error(),
        references.transmittance()
    ));
    text.push_str(&format!(
        "lookups per walk,,,{},,{}\n",
        accumulator.lookups_per_walk(),
        optional(expected.lookups)
    ));
    text.push_str(&format!(
        "tentative collisions per walk,,,{},,{}\n",
        accumulator.tentative_per_walk(),
        optional(expected.tentative)
    ));
    let histogram = &accumulator.histogram;
    let density = histogram.density();
    let errors = histogram.density_std_error();
    let exact = crate::walk::exact::mean_bin_densities(media, density.len());
    let width = histogram.length / density.len().max(1) as f64;
    for (bin, ((value, error), exact)) in density.iter().zip(&errors).zip(&exact).enumerate() {
        text.push_str(&format!(
            "density,{},{},{value},{error},{exact}\n",
            bin as f64 * width,
            (bin + 1) as f64 * width
        ));
    }
    text
}

/// The plot's data as one long CSV table, for slides and papers (pgfplots, gnuplot, pandas): a
/// header comment, then rows `curve,t,value,weight`.
/// - `sigma_t` (or `sigma_t_red`, `_green`, `_blue` for a chromatic medium) at each of `ts`;
/// - `sigma_maj` and `sigma_c`, two rows per cell (its left and right edge), so that a step plot
///   of the rows draws the majorant and the control exactly;
/// - one row per event of `walk` (its kind's name as `curve`, `value` the height it is drawn at,
///   `weight` the walk's weight after it), for the walk on screen.
pub fn plot_csv(
    title: &str,
    setup: &crate::walk::methods::Setup,
    ts: &[f64],
    walk: &[Event],
) -> String {
    let mut text = format!(
        "# nullscope plot data: {}\ncurve,t,value,weight\n",
        title.replace(['\n', '\r'], " ")
    );
    match setup.media() {
        Media::Rgb(channels) => {
            for (name, medium) in CHANNEL_NAMES.iter().zip(channels.iter()) {
                for &t in ts {
                    text.push_str(&format!("sigma_t_{name},{t},{},\n", medium.sigma_t(t)));
                }
            }
        }
        Media::Grey(medium) => {
            for &t in ts {
                text.push_str(&format!("sigma_t,{t},{},\n", medium.sigma_t(t)));
            }
        }
    }
    for (name, steps) in [("sigma_maj", &setup.majorant), ("sigma_c", &setup.control)] {
        for (cell, value) in steps.values().iter().enumerate() {
            let edges = &steps.edges()[cell..=cell + 1];
            text.push_str(&format!("{name},{},{value},\n", edges[0]));
            text.push_str(&format!("{name},{},{value},\n", edges[1]));
        }
    }
    let length = setup.length();
    for event in walk {
        // The escape is drawn at `L` on the axis.
        let (t, height) = match event.kind {
            EventKind::Escape => (length, 0.0),
            _ => (event.t, event.height.or(event.sigma_t).unwrap_or(0.0)),
        };
        text.push_str(&format!(
            "{},{t},{height},{}\n",
            event.kind.name(),
            event.weight
        ));
    }
    text
}
