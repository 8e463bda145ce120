#![forbid(unsafe_code)]
//! The majorant sweep: one method's variance, cost and efficiency against the majorant, the
//! course's "tight against loose majorant" made quantitative.
//!
//! Two sweeps of a fitted grid majorant: its scale (below 1 it does not bound, 1 is the tight
//! fit, above 1 it is loose) at the scene's cell count, and its cell count (1 to 256) at scale 1.
//! Each point is a run of the method ([`run_report`]); where the method has a closed form of its
//! variance or its lookups, the point uses it and says so. The cost of a walk is its lookups plus
//! `crossing_weight` times the cells it crosses, as a renderer's DDA pays for every cell it steps
//! into: `Σ_k T(t_k)` over the cells' starts `t_k` for a free-path method (it reaches `t_k` only
//! if no real collision came before), every cell for an estimator that walks to `L`.

use serde::Serialize;

use crate::error::{MethodError, SceneError};
use crate::media::cells::{GridFigures, GridSuggestion, suggest_grid};
use crate::media::majorant::{MajorantSpec, check_bound_over};
use crate::services::report::run_report;
use crate::services::scene::Scene;
use crate::services::stats::RunControl;
use crate::walk::methods::{Family, Method, RunOptions};

/// Why a sweep point could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The scene with the swept majorant is not valid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The method cannot run on it.
    #[error(transparent)]
    Method(#[from] MethodError),
}

/// The scales of the scale sweep: from half the tight fit, which does not bound, to four times
/// it.
pub const SCALES: [f64; 13] = [
    0.5, 0.7, 0.85, 1.0, 1.15, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0, 3.5, 4.0,
];

/// The cell counts of the cell sweep.
pub const CELLS: [usize; 9] = [1, 2, 4, 8, 16, 32, 64, 128, 256];

/// One point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The majorant's scale on the tight fit.
    pub scale: f64,
    /// Its cell count.
    pub cells: usize,
    /// `∫μ̄`: the tentative collisions of a walk that crosses all of `[0, L]`.
    pub majorant_integral: f64,
    /// Whether the majorant bounds `μt`.
    pub bounding: bool,
    /// Whether the method is biased at this point (it needs a bound that the majorant does not
    /// give), with the measured estimate's deviation in σ.
    pub biased: bool,
    /// The estimate's distance from the exact value, in standard errors.
    pub sigmas_off: f64,
    /// The variance of one walk: the closed form where one exists, else the sample's.
    pub variance: f64,
    /// Whether `variance` is the closed form.
    pub variance_exact: bool,
    /// Why the sample variance cannot be trusted, where it cannot; with no closed form either,
    /// the point's efficiency is NaN (`null`) and it is never the best.
    pub variance_unreliable: Option<String>,
    /// Lookups per walk: the closed form where one exists, else measured.
    pub lookups: f64,
    /// Whether `lookups` is the closed form.
    pub lookups_exact: bool,
    /// The cells a walk crosses, on average.
    pub crossings: f64,
    /// `lookups + crossing_weight × crossings`.
    pub cost: f64,
    /// `1 / (variance × cost)`.
    pub efficiency: f64,
}

/// Why ratio tracking's efficiency rises as its majorant loosens, and the bound it rises to.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LooseLimit {
    /// `1 / (T² ∫m ∫μt²/m)` for the tight fit `m`: the efficiency that scaling the majorant up
    /// approaches, from below, and never passes.
    pub efficiency: f64,
    /// The reason, in words, with the limit.
    pub explanation: String,
}

/// Both sweeps of one method on one scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sweep {
    /// The scene's name.
    pub scene: String,
    /// The method's name.
    pub method: &'static str,
    /// Walks per point.
    pub walks: u64,
    /// The cost of crossing a cell, in lookups.
    pub crossing_weight: f64,
    /// The scale sweep, at [`Sweep::scale_cells`] cells.
    pub scales: Vec<SweepPoint>,
    /// The cell count of the scale sweep: the scene's grid's, or 1 for a constant majorant.
    pub scale_cells: usize,
    /// The cell sweep, at scale 1 (tight).
    pub cells: Vec<SweepPoint>,
    /// The index of the most efficient unbiased point of `scales`.
    pub best_scale: Option<usize>,
    /// The index of the most efficient unbiased point of `cells`.
    pub best_cells: Option<usize>,
    /// The scene's own majorant, one crossing of it at the crossing weight (`crate::media::cells`).
    pub current: GridFigures,
    /// The tight grid of equal cells that costs least per unit of efficiency at the crossing
    /// weight, from the closed forms alone (no walks).
    pub suggestion: GridSuggestion,
    /// For ratio tracking (and its power-series twin), why its efficiency rises with the scale.
    pub loose_limit: Option<LooseLimit>,
}

/// For a method whose variance is ratio tracking's, `T²(exp(∫μt²/μ̄) − 1)`, the limit of its
/// efficiency as the majorant is scaled up, from the tight point (scale 1). With `μ̄ = s m`, the
/// variance is `T²(exp(A/s) − 1)` with `A = ∫μt²/m` and the lookups `s ∫m`, so variance × lookups
/// is `T² ∫m A (exp(A/s) − 1)/(A/s)`, which falls toward `T² ∫m A` as `s` grows (`(eˣ − 1)/x`
/// falls toward 1 as `x` does): the efficiency rises to `1/(T² ∫m A)`.
pub fn loose_limit(method: Method, tight: &SweepPoint, transmittance: f64) -> Option<LooseLimit> {
    if !matches!(method, Method::Ratio | Method::PseriesRatio) || !tight.variance_exact {
        return None;
    }
    let t2 = transmittance * transmittance;
    let a = (tight.variance / t2).ln_1p();
    let product = t2 * tight.majorant_integral * a;
    if !(product.is_finite() && product > 0.0) {
        return None;
    }
    let efficiency = 1.0 / product;
    Some(LooseLimit {
        efficiency,
        explanation: format!(
            "Why efficiency rises with a looser majorant (left): ratio tracking's variance \
             T²(exp(∫μt²/μ̄) − 1), with T = T(L), falls faster than 1/scale while its lookups ∫μ̄ grow only like \
             scale, so variance × lookups falls.\nVariance × lookups falls toward a floor, T²·∫μ̄·∫μt²/μ̄ at \
             scale 1 = {product:.4e}: the efficiency rises toward 1/floor = {efficiency:.4e}, \
             {times:.1}× the tight fit's, and never passes it, while each walk costs ever more.\n\
             The same reason on the right: finer tight cells bring μ̄ down to μt, so the lookups \
             fall and the variance rises, and the efficiency may fall.",
            times = efficiency * tight.variance * tight.cost
        ),
    })
}

/// The cell count a scene's majorant sweeps its scale at.
pub fn scale_cells(scene: &Scene) -> usize {
    match &scene.file.majorant {
        MajorantSpec::Grid { cells, .. } => *cells,
        MajorantSpec::Cells(values) => values.len(),
        MajorantSpec::Segments(segments) => segments.len(),
        MajorantSpec::Constant(_) => 1,
    }
}

/// How a sweep runs.
#[derive(Clone, Debug, Default)]
pub struct SweepSettings {
    /// The methods' options (biased methods run regardless: their points are marked).
    pub options: RunOptions,
    /// Walks per point.
    pub walks: u64,
    /// The cost of crossing a cell, in lookups.
    pub crossing_weight: f64,
}

/// One point: the method on `scene` under a fitted grid of `cells` cells times `scale`.
pub fn sweep_point(
    scene: &Scene,
    method: Method,
    settings: &SweepSettings,
    cells: usize,
    scale: f64,
    control: RunControl<'_>,
) -> Result<SweepPoint, SweepError> {
    let SweepSettings {
        options,
        walks,
        crossing_weight,
    } = settings;
    let (walks, crossing_weight) = (*walks, *crossing_weight);
    let mut file = scene.file.clone();
    file.majorant = MajorantSpec::Grid { cells, scale };
    let scene = Scene::new(file)?;
    let options = RunOptions {
        allow_bias: true,
        ..options.clone()
    };
    let (report, _) = run_report(&scene, method, &options, walks, 1, None, control)?;
    let transmittance = &report.transmittance;
    let (estimate, std_error, exact) = match &report.single_scattering {
        Some(single) => (single.estimate, single.std_error, single.exact),
        None => (
            transmittance.estimate,
            transmittance.std_error,
            transmittance.exact.unwrap_or(f64::NAN),
        ),
    };
    let sigmas_off = if std_error > 0.0 || estimate != exact {
        report.variance.sigmas_off.abs()
    } else {
        0.0
    };
    let bounding = report.majorant.bounding;
    let biased = method.info().needs_bound && !bounding;
    let (variance, variance_exact) = match report.variance.exact {
        Some(exact) => (exact, true),
        None => (report.variance.estimate, false),
    };
    let variance_unreliable = report.variance.reason.clone();
    let trusted = variance_exact || report.variance.reliable;
    let (lookups, lookups_exact) = match report.cost.expected_lookups_per_walk {
        Some(expected) => (expected, true),
        None => (report.cost.lookups_per_walk, false),
    };
    let crossings = if method.info().family == Family::FreePath {
        // A free path reaches the start of cell k with probability T(t_k).
        // Over chromatic media, a walk per channel: the mean over the channels.
        let majorant = &scene.majorant.function;
        let media = scene.media.as_slice();
        media
            .iter()
            .map(|medium| {
                majorant.edges()[..majorant.values().len()]
                    .iter()
                    .map(|&t| (-medium.optical_depth_to(t)).exp())
                    .sum::<f64>()
            })
            .sum::<f64>()
            / media.len() as f64
    } else {
        cells as f64
    };
    let cost = lookups + crossing_weight * crossings;
    let efficiency = if !trusted {
        f64::NAN
    } else if variance * cost > 0.0 {
        1.0 / (variance * cost)
    } else {
        f64::INFINITY
    };
    Ok(SweepPoint {
        scale,
        cells,
        majorant_integral: report.majorant.integral,
        bounding,
        biased,
        sigmas_off,
        variance,
        variance_exact,
        variance_unreliable,
        lookups,
        lookups_exact,
        crossings,
        cost,
        efficiency,
    })
}

/// The index of the most efficient point that is not biased; of equally efficient points, the
/// first (the tighter scale, the fewer cells).
pub fn best(points: &[SweepPoint]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (index, point) in points.iter().enumerate() {
        if point.biased || !point.efficiency.is_finite() {
            continue;
        }
        // A relative margin, so that rounding does not pick a later point of equal efficiency.
        if best.is_none_or(|b| point.efficiency > points[b].efficiency * (1.0 + 1e-12)) {
            best = Some(index);
        }
    }
    best
}

/// Both sweeps of `method` on `scene`, `settings.walks` walks per point. `on_point` sees each point as it
/// is done, with the sweep it belongs to (`true` for the scale sweep).
pub fn sweep(
    scene: &Scene,
    method: Method,
    settings: &SweepSettings,
    control: RunControl<'_>,
    mut on_point: impl FnMut(bool, &SweepPoint),
) -> Result<Sweep, SweepError> {
    let at_cells = scale_cells(scene);
    let mut scales = Vec::with_capacity(SCALES.len());
    for &scale in &SCALES {
        let point = sweep_point(scene, method, settings, at_cells, scale, control)?;
        on_point(true, &point);
        scales.push(point);
    }
    let mut cells = Vec::with_capacity(CELLS.len());
    for &count in &CELLS {
        let point = sweep_point(scene, method, settings, count, 1.0, control)?;
        on_point(false, &point);
        cells.push(point);
    }
    let current = GridFigures::of(
        &scene.media,
        &scene.majorant.function,
        check_bound_over(scene.media.as_slice(), &scene.majorant.function, false).bounding,
        settings.crossing_weight,
    );
    // The limit is ratio tracking's closed form, which a grey medium has (per channel, none).
    let loose_limit = scene.media.grey().and_then(|medium| {
        let tight = scales.iter().find(|point| point.scale == 1.0)?;
        loose_limit(method, tight, (-medium.total_optical_depth()).exp())
    });
    Ok(Sweep {
        loose_limit,
        current,
        suggestion: suggest_grid(&scene.media, settings.crossing_weight),
        scene: scene.file.name.clone(),
        method: method.name(),
        walks: settings.walks,
        crossing_weight: settings.crossing_weight,
        best_scale: best(&scales),
        best_cells: best(&cells),
        scales,
        scale_cells: at_cells,
        cells,
    })
}
