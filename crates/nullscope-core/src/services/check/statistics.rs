#![forbid(unsafe_code)]
//! What the checks and the diagnosis share: the levels, what the samples estimate, and the
//! free-path statistics of one channel (docs/theory.md §6.5).

use serde::Serialize;

use crate::services::check::samples::FreePathRow;
use crate::services::check::significance;
use crate::services::stats::Welford;
use crate::walk::methods::Setup;
use crate::walk::trace::EventKind;

/// The critical value of the two-sided Kolmogorov–Smirnov statistic `√N sup |F_N − F|` at
/// α = 0.001 (the Kolmogorov distribution's 0.999 quantile, 1.949 5): the bound of unweighted
/// free paths.
pub const KS_CRITICAL: f64 = 1.95;

/// The bound `c` of weighted free paths, `sup |F_w − F| ≤ c √(E[W²]/N)`, with `W = Σ|w|` of a
/// walk: by the reflection principle a process dominated by a Brownian motion of final variance
/// `E[W²]` passes `c σ` with probability at most `4 (1 − Φ(c))`, which is 0.001 at `c = 3.48`.
pub const WEIGHTED_CRITICAL: f64 = 3.48;

/// How many standard errors a mean may be from its exact value: `|mean − exact| ≤ 4σ/√N`, a
/// two-sided level of 6.3·10⁻⁵ for a Gaussian mean.
pub const SIGMAS: f64 = 4.0;

/// The fewest walks a file must hold to be judged: below, the statistics' asymptotic levels
/// do not hold.
pub const MIN_WALKS: u64 = 100;

/// What the samples estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// `T(L)`, the transmittance of the whole ray.
    Transmittance,
    /// `L_ss`, the light scattered once toward the eye (scenes with a light).
    SingleScattering,
}

impl Quantity {
    /// The name `--quantity` takes.
    pub fn name(self) -> &'static str {
        match self {
            Self::Transmittance => "transmittance",
            Self::SingleScattering => "lss",
        }
    }
}

/// The per-channel setups of a setup: itself for a grey one.
pub(crate) fn channel_setups(setup: &Setup) -> Vec<&Setup> {
    match setup.channel_setups() {
        Some(channels) => channels.iter().map(|setup| &**setup).collect(),
        None => vec![setup],
    }
}

/// Grid intervals of `[0, L)` that the diagnosis compares distributions on: the tables of the
/// bugs' CDFs, and the samples' weighted counts.
pub(crate) const GRID: usize = 4096;

/// The free-path statistics of one channel: the real collisions sorted by distance with their
/// weights, their weighted counts on the grid, and each walk's escape and scattering scores.
pub(crate) struct ChannelSamples {
    /// `(distance, weight)` of every real collision, by distance.
    pub real: Vec<(f64, f64)>,
    /// `Σ w 1[x ≤ kL/GRID]` for `k = 0 ..= GRID`: the weighted counts that the diagnosis
    /// compares the bugs' CDFs with.
    pub binned: Vec<f64>,
    /// Each walk's escape score `Σ w 1[escape]`.
    pub escape: Welford,
    /// Each walk's scattering score `Σ w 1[scattering]`.
    pub scattering: Welford,
    /// `E[W²]`, `W = Σ|w|` of a walk.
    pub mean_square_weight: f64,
    /// Whether every walk scores 0 or 1 with one row at most: an unweighted tracker.
    pub unweighted: bool,
    /// The walks.
    pub walks: u64,
    /// The ray's length.
    pub length: f64,
    /// Real collisions past `L` or before 0.
    pub outside: u64,
}

impl ChannelSamples {
    /// Channel `channel`'s statistics of `rows`, on a ray of `length`.
    pub(crate) fn new(rows: &[FreePathRow], walks: u64, channel: usize, length: f64) -> Self {
        let mut sorted: Vec<&FreePathRow> = rows.iter().collect();
        sorted.sort_by_key(|row| row.walk);
        let mut escape = Welford::default();
        let mut scattering = Welford::default();
        let mut real = Vec::new();
        let mut square_weights = 0.0;
        let mut unweighted = true;
        let mut outside = 0;
        // A float32 tracker's distances are off by a few ulps of float32.
        let slack = 1e-6 * length;
        for group in sorted.chunk_by(|a, b| a.walk == b.walk) {
            let (mut escaped, mut scattered, mut absolute) = (0.0, 0.0, 0.0);
            for row in group {
                let weight = row.weights[channel];
                absolute += weight.abs();
                match row.event {
                    EventKind::Escape => escaped += weight,
                    event => {
                        if event == EventKind::Scattering {
                            scattered += weight;
                        }
                        if weight != 0.0 {
                            real.push((row.distance, weight));
                        }
                        if row.distance > length + slack || row.distance < -slack {
                            outside += 1;
                        }
                    }
                }
                if weight != 0.0 && weight != 1.0 {
                    unweighted = false;
                }
            }
            if absolute > 1.0 {
                unweighted = false;
            }
            escape.push(escaped);
            scattering.push(scattered);
            square_weights += absolute * absolute;
        }
        real.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut binned = Vec::with_capacity(GRID + 1);
        let (mut below, mut cumulative) = (0, 0.0);
        for k in 0..=GRID {
            let t = k as f64 * length / GRID as f64;
            while below < real.len() && real[below].0 <= t {
                cumulative += real[below].1;
                below += 1;
            }
            binned.push(cumulative);
        }
        Self {
            real,
            binned,
            escape,
            scattering,
            mean_square_weight: square_weights / walks as f64,
            unweighted,
            walks,
            length,
            outside,
        }
    }

    /// `sup_{t<L} |(1/N) Σ wᵢ 1[xᵢ ≤ t] − F(t)|` over the real collisions, the limit `t → L⁻`
    /// included.
    pub(crate) fn ks(&self, cdf: impl Fn(f64) -> f64) -> f64 {
        let n = self.walks as f64;
        let mut cumulative = 0.0;
        let mut sup: f64 = 0.0;
        for &(t, weight) in &self.real {
            let f = cdf(t);
            sup = sup.max((f - cumulative / n).abs());
            cumulative += weight;
            sup = sup.max((f - cumulative / n).abs());
        }
        sup.max((cdf(self.length) - cumulative / n).abs())
    }

    /// [`Self::ks`] on the grid alone, against a CDF tabulated on it: what the diagnosis
    /// compares, in time independent of the samples' number.
    pub(crate) fn ks_on_grid(&self, cdf: &[f64]) -> f64 {
        let n = self.walks as f64;
        self.binned
            .iter()
            .zip(cdf)
            .map(|(count, f)| (count / n - f).abs())
            .fold(0.0, f64::max)
    }

    /// The bound of [`Self::ks`]: `1.95/√N` unweighted, `3.48 √(E[W²]/N)` weighted.
    pub(crate) fn ks_bound(&self) -> f64 {
        let n = self.walks as f64;
        if self.unweighted {
            KS_CRITICAL / n.sqrt()
        } else {
            WEIGHTED_CRITICAL * (self.mean_square_weight / n).sqrt()
        }
    }

    /// How many standard errors the mean of `scores` (the escape or the scattering scores) is
    /// from `p`: for an unweighted tracker, a binomial count with its exact variance (exact
    /// where it is rare); otherwise by the sample's standard error. `None`: not judged.
    pub(crate) fn sigmas_off(&self, scores: &Welford, p: f64) -> Option<f64> {
        let count = self
            .unweighted
            .then(|| (scores.mean * scores.count as f64).round() as u64);
        significance::sigmas_off(scores, p, count, None)
    }
}

/// The number of 1s among `estimates` when every estimate is 0 or 1 (an indicator, a binomial
/// count); `None` otherwise.
pub(crate) fn indicator_count(estimates: &[f64]) -> Option<u64> {
    estimates
        .iter()
        .all(|&estimate| estimate == 0.0 || estimate == 1.0)
        .then(|| {
            estimates
                .iter()
                .filter(|&&estimate| estimate == 1.0)
                .count() as u64
        })
}
