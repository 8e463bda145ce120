#![forbid(unsafe_code)]
//! Streaming statistics of many walks: nothing per sample is stored.
//!
//! Walk `i` draws from [`walk_rng`]`(seed, i)`. Walks are cut into fixed chunks, chunks run in
//! parallel, and their accumulators are merged in chunk order, so a result is the same to the last
//! bit on any number of threads.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use crate::media::spectrum::{CHANNELS, Rgb};
use crate::walk::methods::{Family, FreePathSample, Prepared, Setup, WalkResult, WalkSink};
use crate::walk::methods::{RgbSample, RgbWalk};
use crate::walk::trace::{EventKind, NoTrace};
use crate::walk::walker::walk_rng;

/// Walks per chunk, at most: the unit of parallel work and of deterministic merging.
pub const CHUNK_WALKS: u64 = 8192;

/// Walks per chunk, at least.
pub const MIN_CHUNK_WALKS: u64 = 16;

/// Tentative collisions a chunk may expect: long walks get shorter chunks, so that progress
/// moves and a stop takes effect within a fraction of a second.
const CHUNK_TENTATIVE: f64 = 4_194_304.0;

/// Walks per chunk for `prepared`: [`CHUNK_WALKS`], or fewer (a power of two, at least
/// [`MIN_CHUNK_WALKS`]) where `∫μ̄` says walks are long. It depends on the setup alone, so a
/// result is still the same on any number of threads.
pub fn chunk_walks(prepared: &Prepared) -> u64 {
    let depth = prepared.setup().majorant_depth;
    let long = depth * CHUNK_WALKS as f64 > CHUNK_TENTATIVE;
    if !long {
        // Short walks (and a NaN depth, which the checks refuse anyway).
        return CHUNK_WALKS;
    }
    let walks = (CHUNK_TENTATIVE / depth).max(MIN_CHUNK_WALKS as f64) as u64;
    // The largest power of two at most `walks`.
    1 << (63 - walks.leading_zeros())
}

/// What one chunk of walks accumulated, with its samples when they are kept.
type ChunkResult = (Accumulator, Kept);

/// The samples a chunk kept, in walk order.
enum Kept {
    /// None: the run keeps no samples.
    None,
    Grey(Vec<(u64, FreePathSample)>),
    Spectral(Vec<(u64, RgbSample)>),
    /// The walks' estimates, for methods that sample no distance.
    Estimates(Vec<(u64, f64)>),
}

/// A walk's sample as a [`SampleSink`] receives it: a free path, grey or with a weight per
/// channel, or the estimate of a method that samples no distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sample<'a> {
    /// A sample of a grey walk.
    Grey(&'a FreePathSample),
    /// A sample of a walk through a chromatic medium (one walk may give one per channel).
    Spectral(&'a RgbSample),
    /// The walk's estimate (of `T(L)` or `L_ss`; for chromatic media, the channels' mean), for
    /// a method that samples no distance.
    Estimate(f64),
}

/// How a long run shows progress and is stopped before its end.
#[derive(Clone, Copy, Default)]
pub struct RunControl<'a> {
    /// Once set, no new chunk starts: the result is that of the chunks done, in order, before
    /// the first that did not run.
    pub stop: Option<&'a AtomicBool>,
    /// Called, from any thread, with the number of walks done so far.
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
}

impl RunControl<'_> {
    fn stopped(&self) -> bool {
        self.stop.is_some_and(|stop| stop.load(Ordering::Relaxed))
    }
}

/// Where free-path samples go, in walk order: `(walk_index, sample)`.
pub type SampleSink<'a> = &'a mut dyn FnMut(u64, Sample<'_>);

/// Welford's running mean and variance, mergeable (Chan et al.), with the third and fourth
/// central sums and the extremes that [`VarianceCheck`] judges the variance by (the updates and
/// merges of Pébay 2008).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Welford {
    /// Number of values.
    pub count: u64,
    /// Their mean.
    pub mean: f64,
    /// Sum of squared deviations from the mean.
    pub m2: f64,
    /// Sum of cubed deviations from the mean.
    pub m3: f64,
    /// Sum of fourth powers of the deviations from the mean.
    pub m4: f64,
    /// The smallest value (`+∞` for none).
    pub min: f64,
    /// The largest value (`−∞` for none).
    pub max: f64,
}

impl Default for Welford {
    fn default() -> Self {
        Self {
            count: 0,
            mean: 0.0,
            m2: 0.0,
            m3: 0.0,
            m4: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Welford {
    /// Adds one value (Pébay's one-value update of the central sums).
    #[inline(always)]
    pub fn push(&mut self, value: f64) {
        let before = self.count as f64;
        self.count += 1;
        let n = self.count as f64;
        let delta = value - self.mean;
        let delta_n = delta / n;
        let delta_n2 = delta_n * delta_n;
        let term = delta * delta_n * before;
        self.mean += delta_n;
        self.m4 += term * delta_n2 * (n * n - 3.0 * n + 3.0) + 6.0 * delta_n2 * self.m2
            - 4.0 * delta_n * self.m3;
        self.m3 += term * delta_n * (n - 2.0) - 3.0 * delta_n * self.m2;
        self.m2 += term;
        if value < self.min {
            self.min = value;
        }
        if value > self.max {
            self.max = value;
        }
    }

    /// Adds all the values another accumulator saw.
    pub fn merge(&mut self, other: &Self) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        let delta = other.mean - self.mean;
        let delta_n = delta / n;
        let delta_n2 = delta_n * delta_n;
        let m4 = self.m4
            + other.m4
            + delta * delta_n * delta_n2 * na * nb * (na * na - na * nb + nb * nb)
            + 6.0 * delta_n2 * (na * na * other.m2 + nb * nb * self.m2)
            + 4.0 * delta_n * (na * other.m3 - nb * self.m3);
        let m3 = self.m3
            + other.m3
            + delta * delta_n2 * na * nb * (na - nb)
            + 3.0 * delta_n * (na * other.m2 - nb * self.m2);
        self.m2 += other.m2 + delta * delta_n * na * nb;
        self.m3 = m3;
        self.m4 = m4;
        self.mean += delta_n * nb;
        self.count += other.count;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// The sample variance (with `n − 1`); 0 for fewer than two values.
    pub fn variance(&self) -> f64 {
        if self.count < 2 {
            0.0
        } else {
            self.m2 / (self.count - 1) as f64
        }
    }

    /// The standard error of the mean, `σ/√N`.
    pub fn std_error(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.variance() / self.count as f64).sqrt()
        }
    }

    /// The variance of the variance (VOV) of MCNP's statistical checks:
    /// `Σ(x − x̄)⁴ / (Σ(x − x̄)²)² − 1/N`, the estimated relative variance of the estimated
    /// variance of the mean. About `2/N` for normal values, `1/k` for a rare event seen `k`
    /// times; NaN when every value is the same.
    pub fn variance_of_variance(&self) -> f64 {
        if self.m2 > 0.0 {
            self.m4 / (self.m2 * self.m2) - 1.0 / self.count as f64
        } else {
            f64::NAN
        }
    }

    /// The share of the sum of squared deviations carried by the one value farthest from the
    /// mean: `max (x − x̄)² / Σ(x − x̄)²`. It falls toward 0 for values with a finite variance
    /// (like `log N / N` under a light tail, like `N^(1 − 2/α)` under a Pareto tail of index
    /// `α > 2`), and stays of order 1 under an infinite variance; NaN when every value is the
    /// same.
    pub fn largest_share(&self) -> f64 {
        if self.m2 > 0.0 {
            let farthest = (self.max - self.mean)
                .abs()
                .max((self.mean - self.min).abs());
            (farthest * farthest / self.m2).min(1.0)
        } else {
            f64::NAN
        }
    }
}

/// The largest VOV ([`Welford::variance_of_variance`]) at which a sample variance is trusted:
/// MCNP's criterion, 0.1 (the variance of the mean known to about ±30 %). Normal values reach it
/// at 20 walks, a rare event once it is seen 10 times.
pub const MAX_VARIANCE_OF_VARIANCE: f64 = 0.1;

/// The largest share of the sum of squared deviations that one walk may carry
/// ([`Welford::largest_share`]) before the sample variance is not trusted: one walk then sets the
/// error bar. Chosen from measurements (docs/theory.md §6.3): the largest share seen over every
/// method with a finite variance on every preset and the hostile scenes, 20 seeds of 20 000 walks,
/// was 0.195 (next-flight delta tracking on `step`, whose scores are rare), most below 0.06,
/// while the heavy-tailed estimators give 0.3–1.
pub const MAX_LARGEST_SHARE: f64 = 0.25;

/// The relative resolution of a mean of many walks in double precision: a spread of the walks
/// below it, or a distance from the exact answer below it, is rounding.
pub const RESOLUTION: f64 = 1e-13;

/// Whether a sample variance can be trusted: the statistics of the per-walk estimates that say
/// so, and the verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VarianceCheck {
    /// Whether the sample variance (and so `σ/√N`) can be trusted.
    pub reliable: bool,
    /// Why not, in one sentence; `None` when it can.
    pub reason: Option<String>,
    /// [`Welford::variance_of_variance`] (`null` when every walk gave the same value).
    pub variance_of_variance: f64,
    /// [`Welford::largest_share`] (`null` when every walk gave the same value).
    pub largest_share: f64,
}

impl VarianceCheck {
    /// Judges the sample variance of `estimate`. The exact mean and the closed-form variance,
    /// where known, tell a zero-variance estimator from a sample that has not yet seen the walks
    /// that differ.
    pub fn of(estimate: &Welford, exact_mean: Option<f64>, exact: Option<f64>) -> Self {
        let variance_of_variance = estimate.variance_of_variance();
        let largest_share = estimate.largest_share();
        let unreliable = |reason: String| Self {
            reliable: false,
            reason: Some(reason),
            variance_of_variance,
            largest_share,
        };
        if estimate.count < 2 {
            return unreliable("fewer than two walks: no variance yet".into());
        }
        if !(estimate.m2.is_finite() && estimate.mean.is_finite()) {
            return unreliable(
                "the walks' estimates overflow or are not numbers: no variance can be formed"
                    .into(),
            );
        }
        // A spread below double precision's resolution of the mean is rounding: no spread.
        let resolution = RESOLUTION * estimate.mean.abs();
        if estimate.m2 <= estimate.count as f64 * resolution * resolution {
            if let Some(exact) = exact.filter(|&exact| exact > resolution * resolution) {
                return unreliable(format!(
                    "every walk gave {}, but the exact variance is {exact:.3e}: the sample has not \
                     seen the walks that differ",
                    estimate.mean
                ));
            }
            if let Some(mean) = exact_mean.filter(|&mean| {
                (estimate.mean - mean).abs() > 4.0 * RESOLUTION * mean.abs().max(f64::MIN_POSITIVE)
            }) {
                return unreliable(format!(
                    "every walk gave {}, but the exact answer is {mean:.6e}: the sample has not \
                     seen the walks that differ (a rare event)",
                    estimate.mean
                ));
            }
            // Every walk the same, and nothing says otherwise: a zero-variance estimator.
            return Self {
                reliable: true,
                reason: None,
                variance_of_variance,
                largest_share,
            };
        }
        // A NaN statistic fails too (m2 and the mean are finite here, but m4 may not be).
        if variance_of_variance.is_nan() || variance_of_variance > MAX_VARIANCE_OF_VARIANCE {
            return unreliable(format!(
                "VOV = Σd⁴/(Σd²)² − 1/N (d: a walk's estimate minus the mean; the sample \
                 variance's own relative variance) is {variance_of_variance:.3} > \
                 {MAX_VARIANCE_OF_VARIANCE}: the variance rests on a few walks (a heavy tail, or \
                 a rare event seen too few times)"
            ));
        }
        if largest_share.is_nan() || largest_share > MAX_LARGEST_SHARE {
            return unreliable(format!(
                "one walk carries {:.0} % of the sum of squared deviations (more than {:.0} %): \
                 the variance is set by its largest walk, the mark of a heavy tail",
                100.0 * largest_share,
                100.0 * MAX_LARGEST_SHARE
            ));
        }
        Self {
            reliable: true,
            reason: None,
            variance_of_variance,
            largest_share,
        }
    }
}

/// A weighted histogram of free-path distances on `[0, L)` with fixed bins, and the escape mass.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Histogram {
    /// The ray length.
    pub length: f64,
    /// Sum of weights per bin.
    pub weights: Vec<f64>,
    /// Sum of squared weights per bin (for error bars).
    pub weights_squared: Vec<f64>,
    /// Sum of the weights of escaped samples.
    pub escape: f64,
    /// Number of samples.
    pub samples: u64,
    /// Bins per unit of length, `bins / length`: a sample's bin takes a product, not a division.
    #[serde(skip)]
    bins_per_length: f64,
    /// The last bin's index, `bins − 1`, as a float.
    #[serde(skip)]
    last_bin: f64,
}

impl Histogram {
    /// An empty histogram of `bins` bins over `[0, length)`.
    pub fn new(length: f64, bins: usize) -> Self {
        let bins = bins.max(1);
        Self {
            length,
            weights: vec![0.0; bins],
            weights_squared: vec![0.0; bins],
            escape: 0.0,
            samples: 0,
            bins_per_length: bins as f64 / length,
            last_bin: (bins - 1) as f64,
        }
    }

    /// Adds one sample.
    #[inline(always)]
    pub fn push(&mut self, sample: &FreePathSample) {
        self.samples += 1;
        // Without a branch on the kind of event (escape or real collision: the processor cannot
        // foresee it): an escape adds its weight to the escape mass and nothing to its bin.
        let escaped = sample.event == EventKind::Escape;
        let weight = sample.weight;
        let (to_bin, to_escape) = if escaped {
            (0.0, weight)
        } else {
            (weight, 0.0)
        };
        let bins = self.weights.len();
        // Clamped in floating point (a negative or NaN distance to bin 0, one at or past `L` to
        // the last bin) and converted to 32 bits: SSE2 converts to a signed 64-bit integer in
        // one instruction, which covers every `u32`, where a conversion to `usize` needs more.
        let bin = ((sample.distance * self.bins_per_length)
            .max(0.0)
            .min(self.last_bin) as u32 as usize)
            .min(bins - 1);
        self.escape += to_escape;
        self.weights[bin] += to_bin;
        self.weights_squared[bin] += to_bin * to_bin;
    }

    /// Adds the samples of a chromatic walk with the mean of their weights over the channels: one
    /// sample of the histogram, which then estimates the mean of the channels' densities (a walk
    /// per channel gives three samples, each weighted in its own channel).
    #[inline]
    pub fn push_mean(&mut self, walk: &RgbWalk) {
        self.push_weighted(walk, crate::media::spectrum::mean);
    }

    /// Adds the samples of a chromatic walk with their weights in `channel`: one sample of the
    /// histogram, whatever the number of the walk's samples.
    #[inline]
    pub fn push_channel(&mut self, walk: &RgbWalk, channel: usize) {
        self.push_weighted(walk, |weights| weights[channel]);
    }

    /// Adds the samples of a chromatic walk, each with `weight` of its weights: one sample of the
    /// histogram.
    #[inline]
    fn push_weighted(&mut self, walk: &RgbWalk, weight: impl Fn(Rgb) -> f64) {
        self.samples += 1;
        for sample in walk.samples.iter().flatten() {
            let weight = weight(sample.weights);
            if weight == 0.0 {
                continue;
            }
            if sample.event == EventKind::Escape {
                self.escape += weight;
                continue;
            }
            let bins = self.weights.len();
            let bin = ((sample.distance / self.length * bins as f64) as usize).min(bins - 1);
            self.weights[bin] += weight;
            self.weights_squared[bin] += weight * weight;
        }
    }

    /// Adds another histogram with the same bins.
    pub fn merge(&mut self, other: &Self) {
        for (a, b) in self.weights.iter_mut().zip(&other.weights) {
            *a += b;
        }
        for (a, b) in self.weights_squared.iter_mut().zip(&other.weights_squared) {
            *a += b;
        }
        self.escape += other.escape;
        self.samples += other.samples;
    }

    /// The estimated density in each bin: weight / (samples · bin width).
    pub fn density(&self) -> Vec<f64> {
        let width = self.length / self.weights.len() as f64;
        let norm = 1.0 / (self.samples.max(1) as f64 * width);
        self.weights.iter().map(|w| w * norm).collect()
    }

    /// The standard error of each bin's density: from the sample variance of the per-walk
    /// weight in the bin, `√((Σw²/N − (Σw/N)²) / N)`, over the bin width. (A walk that puts two
    /// samples in one bin, as a chromatic walk may, counts them as two walks.)
    pub fn density_std_error(&self) -> Vec<f64> {
        let width = self.length / self.weights.len() as f64;
        let n = self.samples.max(1) as f64;
        self.weights
            .iter()
            .zip(&self.weights_squared)
            .map(|(w, w2)| {
                let mean = w / n;
                ((w2 / n - mean * mean).max(0.0) / n).sqrt() / width
            })
            .collect()
    }

    /// The estimated escape probability: escape weight / samples.
    pub fn escape_mass(&self) -> f64 {
        self.escape / self.samples.max(1) as f64
    }
}

/// Everything accumulated over walks of one method.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Accumulator {
    /// The per-walk `T(L)` estimates.
    pub estimate: Welford,
    /// Total tentative collisions.
    pub tentative: u64,
    /// Total lookups of `μt`.
    pub lookups: u64,
    /// Walks that hit the cap.
    pub capped: u64,
    /// Walks that ended in absorption, scattering and escape (free-path methods).
    pub absorptions: u64,
    /// See `absorptions`.
    pub scatterings: u64,
    /// See `absorptions`.
    pub escapes: u64,
    /// The distance histogram (free-path methods); for a chromatic medium, of the samples'
    /// mean weights.
    pub histogram: Histogram,
    /// Per channel, for a chromatic medium.
    pub channels: Option<Box<ChannelAccumulator>>,
}

/// What walks through a chromatic medium accumulated in each channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelAccumulator {
    /// The per-walk estimates of `T_λ(L)`.
    pub estimate: [Welford; CHANNELS],
    /// The per-walk weight of scattering samples: estimates of `∫μs,λ T_λ`, the probability
    /// that the free path ends in a scattering.
    pub scattering: [Welford; CHANNELS],
    /// The weighted free-path histograms, estimating `μt,λ T_λ`.
    pub histograms: [Histogram; CHANNELS],
}

impl ChannelAccumulator {
    fn new(length: f64, bins: usize) -> Self {
        Self {
            estimate: [Welford::default(); CHANNELS],
            scattering: [Welford::default(); CHANNELS],
            histograms: std::array::from_fn(|_| Histogram::new(length, bins)),
        }
    }

    #[inline]
    fn push(&mut self, walk: &RgbWalk) {
        let scattering = walk.scattering();
        for (channel, histogram) in self.histograms.iter_mut().enumerate() {
            histogram.push_channel(walk, channel);
        }
        for (welford, value) in self.estimate.iter_mut().zip(walk.estimate) {
            welford.push(value);
        }
        for (welford, value) in self.scattering.iter_mut().zip(scattering) {
            welford.push(value);
        }
    }

    fn merge(&mut self, other: &Self) {
        for channel in 0..CHANNELS {
            self.estimate[channel].merge(&other.estimate[channel]);
            self.scattering[channel].merge(&other.scattering[channel]);
            self.histograms[channel].merge(&other.histograms[channel]);
        }
    }
}

impl Accumulator {
    /// An empty accumulator for a ray of `length` with `bins` histogram bins.
    pub fn new(length: f64, bins: usize) -> Self {
        Self {
            estimate: Welford::default(),
            tentative: 0,
            lookups: 0,
            capped: 0,
            absorptions: 0,
            scatterings: 0,
            escapes: 0,
            histogram: Histogram::new(length, bins),
            channels: None,
        }
    }

    /// An empty accumulator for walks of `setup`, per channel for a chromatic medium.
    pub fn for_setup(setup: &Setup, bins: usize) -> Self {
        let length = setup.length();
        let mut accumulator = Self::new(length, bins);
        if setup.is_chromatic() {
            accumulator.channels = Some(Box::new(ChannelAccumulator::new(length, bins)));
        }
        accumulator
    }

    /// Adds one walk through a chromatic medium, but not its grey estimate (the mean over the
    /// channels), which the caller sums.
    #[inline]
    fn push_spectral_all_but_estimate(&mut self, walk: &RgbWalk) {
        self.tentative += u64::from(walk.tentative);
        self.lookups += u64::from(walk.lookups);
        self.capped += u64::from(walk.capped);
        for sample in walk.samples.iter().flatten() {
            match sample.event {
                EventKind::Absorption => self.absorptions += 1,
                EventKind::Scattering => self.scatterings += 1,
                _ => self.escapes += 1,
            }
        }
        if walk.samples.iter().any(Option::is_some) {
            self.histogram.push_mean(walk);
        }
        if let Some(channels) = &mut self.channels {
            channels.push(walk);
        }
    }

    /// Adds one walk.
    #[inline(always)]
    pub fn push(&mut self, result: &WalkResult) {
        self.estimate.push(result.estimate);
        self.push_all_but_estimate(result);
    }

    /// Adds one walk's counts, events and sample, but not its estimate.
    #[inline(always)]
    fn push_all_but_estimate(&mut self, result: &WalkResult) {
        self.tentative += u64::from(result.tentative);
        self.lookups += u64::from(result.lookups);
        self.capped += u64::from(result.capped);
        if let Some(sample) = &result.sample {
            // One counter, picked by the event (an address, not three sums of flags).
            let counter = match sample.event {
                EventKind::Absorption => &mut self.absorptions,
                EventKind::Scattering => &mut self.scatterings,
                _ => &mut self.escapes,
            };
            *counter += 1;
            self.histogram.push(sample);
        }
    }

    /// Adds another accumulator.
    pub fn merge(&mut self, other: &Self) {
        self.estimate.merge(&other.estimate);
        self.tentative += other.tentative;
        self.lookups += other.lookups;
        self.capped += other.capped;
        self.absorptions += other.absorptions;
        self.scatterings += other.scatterings;
        self.escapes += other.escapes;
        self.histogram.merge(&other.histogram);
        if let (Some(mine), Some(theirs)) = (&mut self.channels, &other.channels) {
            mine.merge(theirs);
        }
    }

    /// The accumulator as bytes, every field's bits in little-endian words: what a browser's
    /// Web Worker, which shares no memory with the page, posts back. [`Accumulator::from_bytes`]
    /// reads them back bit for bit (NaNs and infinities included, which JSON cannot carry).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut words = Words::default();
        words.welford(&self.estimate);
        for count in [
            self.tentative,
            self.lookups,
            self.capped,
            self.absorptions,
            self.scatterings,
            self.escapes,
        ] {
            words.count(count);
        }
        words.histogram(&self.histogram);
        match &self.channels {
            Some(channels) => {
                words.count(1);
                for welford in channels.estimate.iter().chain(&channels.scattering) {
                    words.welford(welford);
                }
                for histogram in &channels.histograms {
                    words.histogram(histogram);
                }
            }
            None => words.count(0),
        }
        words.bytes
    }

    /// The accumulator [`Accumulator::to_bytes`] wrote; `None` for bytes it did not write (cut
    /// short, too long, or a histogram of an impossible size).
    pub fn from_bytes(bytes: &[u8]) -> Option<Self> {
        let mut read = Read { bytes };
        let estimate = read.welford()?;
        let mut counts = [0u64; 6];
        for count in &mut counts {
            *count = read.count()?;
        }
        let [
            tentative,
            lookups,
            capped,
            absorptions,
            scatterings,
            escapes,
        ] = counts;
        let histogram = read.histogram()?;
        let channels = match read.count()? {
            0 => None,
            1 => {
                let mut welfords = [Welford::default(); 2 * CHANNELS];
                for welford in &mut welfords {
                    *welford = read.welford()?;
                }
                let mut histograms = Vec::with_capacity(CHANNELS);
                for _ in 0..CHANNELS {
                    histograms.push(read.histogram()?);
                }
                Some(Box::new(ChannelAccumulator {
                    estimate: std::array::from_fn(|channel| welfords[channel]),
                    scattering: std::array::from_fn(|channel| welfords[CHANNELS + channel]),
                    histograms: histograms.try_into().ok()?,
                }))
            }
            _ => return None,
        };
        read.bytes.is_empty().then_some(Self {
            estimate,
            tentative,
            lookups,
            capped,
            absorptions,
            scatterings,
            escapes,
            histogram,
            channels,
        })
    }

    /// Number of walks.
    pub fn walks(&self) -> u64 {
        self.estimate.count
    }

    /// Mean tentative collisions per walk.
    pub fn tentative_per_walk(&self) -> f64 {
        self.tentative as f64 / self.walks().max(1) as f64
    }

    /// Mean lookups per walk.
    pub fn lookups_per_walk(&self) -> f64 {
        self.lookups as f64 / self.walks().max(1) as f64
    }
}

/// Runs walks `first .. first + count` of `method` on one thread into `accumulator`, calling
/// `on_walk` with each walk's index and result. No allocation per walk.
#[inline]
pub fn run_range(
    prepared: &Prepared,
    seed: u64,
    first: u64,
    count: u64,
    accumulator: &mut Accumulator,
    mut on_walk: impl FnMut(u64, &WalkResult),
) {
    // The estimates are summed about a shift (the first one) and merged into the Welford
    // accumulator once at the end: Welford's update divides per value, on the loop's critical
    // path.
    let mut sink = RangeSink {
        shifted: ShiftedSums::default(),
        accumulator,
        on_walk: &mut on_walk,
    };
    if !prepared.run_batch(seed, first..first + count, &mut sink) {
        for walk_index in first..first + count {
            let mut rng = walk_rng(seed, walk_index);
            let result = prepared.walk(&mut rng, &mut NoTrace);
            sink.walk_ended(walk_index, &result);
        }
    }
    let welford = sink.shifted.welford();
    sink.accumulator.estimate.merge(&welford);
}

/// Runs walks `first .. first + count` into `accumulator`, keeping no sample: [`run_range`] on a
/// grey setup, [`run_range_rgb`] on chromatic media.
#[inline]
pub fn run_range_unkept(
    prepared: &Prepared,
    seed: u64,
    first: u64,
    count: u64,
    accumulator: &mut Accumulator,
) {
    if prepared.setup().is_chromatic() {
        run_range_rgb(prepared, seed, first, count, accumulator, |_, _| {});
    } else {
        run_range(prepared, seed, first, count, accumulator, |_, _| {});
    }
}

/// [`run_range`] through a chromatic medium: every walk carries all channels
/// ([`Prepared::walk_rgb`]), `accumulator` (made by [`Accumulator::for_setup`]) takes each
/// channel's estimates and histogram, and `on_walk` each walk.
pub fn run_range_rgb(
    prepared: &Prepared,
    seed: u64,
    first: u64,
    count: u64,
    accumulator: &mut Accumulator,
    mut on_walk: impl FnMut(u64, &RgbWalk),
) {
    let mut shifted = ShiftedSums::default();
    for walk_index in first..first + count {
        let mut rng = walk_rng(seed, walk_index);
        let walk = prepared.walk_rgb(&mut rng, &mut NoTrace);
        shifted.push(walk.mean_estimate());
        accumulator.push_spectral_all_but_estimate(&walk);
        on_walk(walk_index, &walk);
    }
    accumulator.estimate.merge(&shifted.welford());
}

/// Where [`run_range`] puts each walk: the sums, the counts and the samples.
struct RangeSink<'a, S> {
    shifted: ShiftedSums,
    accumulator: &'a mut Accumulator,
    on_walk: &'a mut S,
}

impl<S: FnMut(u64, &WalkResult)> WalkSink for RangeSink<'_, S> {
    #[inline(always)]
    fn walk_ended(&mut self, walk_index: u64, result: &WalkResult) {
        self.shifted.push(result.estimate);
        self.accumulator.push_all_but_estimate(result);
        (self.on_walk)(walk_index, result);
    }
}

/// Sums of powers of values less a shift (the first value), for the moments of a few thousand
/// values without a division per value.
#[derive(Clone, Copy, Debug)]
struct ShiftedSums {
    count: u64,
    shift: f64,
    sum: f64,
    sum_of_squares: f64,
    sum_of_cubes: f64,
    sum_of_fourths: f64,
    min: f64,
    max: f64,
}

impl Default for ShiftedSums {
    fn default() -> Self {
        Self {
            count: 0,
            shift: 0.0,
            sum: 0.0,
            sum_of_squares: 0.0,
            sum_of_cubes: 0.0,
            sum_of_fourths: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl ShiftedSums {
    #[inline(always)]
    fn push(&mut self, value: f64) {
        if self.count == 0 {
            self.shift = value;
        }
        self.count += 1;
        let deviation = value - self.shift;
        let square = deviation * deviation;
        self.sum += deviation;
        self.sum_of_squares += square;
        self.sum_of_cubes += square * deviation;
        self.sum_of_fourths += square * square;
        // Plain comparisons: `f64::min` spends instructions on NaN, which a comparison leaves
        // out of the extremes (and the moments then say NaN).
        if value < self.min {
            self.min = value;
        }
        if value > self.max {
            self.max = value;
        }
    }

    fn welford(&self) -> Welford {
        if self.count == 0 {
            return Welford::default();
        }
        let n = self.count as f64;
        let d = self.sum / n;
        let (s2, s3, s4) = (self.sum_of_squares, self.sum_of_cubes, self.sum_of_fourths);
        // Central sums from the shifted ones.
        // Rounding can take a sum of squares below 0; a NaN stays NaN.
        let non_negative = |x: f64| if x < 0.0 { 0.0 } else { x };
        let m2 = non_negative(s2 - self.sum * d);
        let m3 = s3 - 3.0 * d * s2 + 2.0 * n * d * d * d;
        let m4 = non_negative(s4 - 4.0 * d * s3 + 6.0 * d * d * s2 - 3.0 * n * d * d * d * d);
        Welford {
            count: self.count,
            mean: self.shift + d,
            m2,
            m3,
            m4,
            min: self.min,
            max: self.max,
        }
    }
}

/// The writer of [`Accumulator::to_bytes`]: 8-byte little-endian words.
#[derive(Default)]
struct Words {
    bytes: Vec<u8>,
}

impl Words {
    fn count(&mut self, value: u64) {
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }

    fn real(&mut self, value: f64) {
        self.count(value.to_bits());
    }

    fn welford(&mut self, welford: &Welford) {
        self.count(welford.count);
        for value in [
            welford.mean,
            welford.m2,
            welford.m3,
            welford.m4,
            welford.min,
            welford.max,
        ] {
            self.real(value);
        }
    }

    fn histogram(&mut self, histogram: &Histogram) {
        self.real(histogram.length);
        self.count(histogram.weights.len() as u64);
        for &value in histogram.weights.iter().chain(&histogram.weights_squared) {
            self.real(value);
        }
        self.real(histogram.escape);
        self.count(histogram.samples);
    }
}

/// The reader of [`Accumulator::from_bytes`].
struct Read<'a> {
    bytes: &'a [u8],
}

impl Read<'_> {
    /// The most bins a histogram read back may have.
    const MOST_BINS: u64 = 1 << 20;

    fn count(&mut self) -> Option<u64> {
        let (word, rest) = self.bytes.split_first_chunk::<8>()?;
        self.bytes = rest;
        Some(u64::from_le_bytes(*word))
    }

    fn real(&mut self) -> Option<f64> {
        self.count().map(f64::from_bits)
    }

    fn welford(&mut self) -> Option<Welford> {
        Some(Welford {
            count: self.count()?,
            mean: self.real()?,
            m2: self.real()?,
            m3: self.real()?,
            m4: self.real()?,
            min: self.real()?,
            max: self.real()?,
        })
    }

    fn histogram(&mut self) -> Option<Histogram> {
        let length = self.real()?;
        let bins = self.count()?;
        if bins == 0 || bins > Self::MOST_BINS {
            return None;
        }
        let mut histogram = Histogram::new(length, bins as usize);
        for weight in &mut histogram.weights {
            *weight = self.real()?;
        }
        for weight in &mut histogram.weights_squared {
            *weight = self.real()?;
        }
        histogram.escape = self.real()?;
        histogram.samples = self.count()?;
        Some(histogram)
    }
}

/// Runs `walks` walks of a prepared method in parallel on the current rayon pool.
pub fn run_parallel(prepared: &Prepared, seed: u64, walks: u64, bins: usize) -> Accumulator {
    run_parallel_with_samples(prepared, seed, walks, bins, None, RunControl::default())
}

/// Like [`run_parallel`], hands every walk's sample, in walk order, to `samples` (its free-path
/// samples for a free-path method, its estimate for the others), and shows
/// progress and stops as `control` says. A stopped run's accumulator holds fewer walks.
pub fn run_parallel_with_samples(
    prepared: &Prepared,
    seed: u64,
    walks: u64,
    bins: usize,
    mut samples: Option<SampleSink<'_>>,
    control: RunControl<'_>,
) -> Accumulator {
    let setup = prepared.setup();
    let chromatic = setup.is_chromatic();
    let free_path = prepared.info().family == Family::FreePath;
    let chunk_walks = chunk_walks(prepared);
    let chunks = walks.div_ceil(chunk_walks);
    let done = AtomicU64::new(0);
    // Chunks are merged in order, a group at a time, so memory stays bounded for any `walks`.
    let group = if samples.is_some() {
        4 * rayon::current_num_threads() as u64
    } else {
        256
    };
    let mut total = Accumulator::for_setup(setup, bins);
    let mut group_start = 0;
    while group_start < chunks {
        let group_end = (group_start + group).min(chunks);
        let keep_samples = samples.is_some();
        let parts: Vec<Option<ChunkResult>> = (group_start..group_end)
            .into_par_iter()
            .map(|chunk| {
                if control.stopped() {
                    return None;
                }
                let first = chunk * chunk_walks;
                let count = chunk_walks.min(walks - first);
                let mut accumulator = Accumulator::for_setup(setup, bins);
                let kept = match (chromatic, keep_samples) {
                    (_, true) if !free_path => {
                        let mut kept = Vec::with_capacity(count as usize);
                        if chromatic {
                            run_range_rgb(
                                prepared,
                                seed,
                                first,
                                count,
                                &mut accumulator,
                                |i, w| {
                                    kept.push((i, w.mean_estimate()));
                                },
                            );
                        } else {
                            run_range(prepared, seed, first, count, &mut accumulator, |i, w| {
                                kept.push((i, w.estimate));
                            });
                        }
                        Kept::Estimates(kept)
                    }
                    (false, true) => {
                        let mut kept = Vec::with_capacity(count as usize);
                        run_range(prepared, seed, first, count, &mut accumulator, |i, w| {
                            kept.extend(w.sample.map(|sample| (i, sample)));
                        });
                        Kept::Grey(kept)
                    }
                    (true, true) => {
                        let mut kept = Vec::with_capacity(count as usize);
                        run_range_rgb(prepared, seed, first, count, &mut accumulator, |i, w| {
                            kept.extend(w.samples.iter().flatten().map(|sample| (i, *sample)));
                        });
                        Kept::Spectral(kept)
                    }
                    (_, false) => {
                        run_range_unkept(prepared, seed, first, count, &mut accumulator);
                        Kept::None
                    }
                };
                if let Some(progress) = control.progress {
                    progress(done.fetch_add(count, Ordering::Relaxed) + count);
                }
                Some((accumulator, kept))
            })
            .collect();
        // Chunks are taken in order up to the first that did not run.
        let ran = parts.iter().take_while(|part| part.is_some()).count();
        for (accumulator, kept) in parts.iter().flatten().take(ran) {
            total.merge(accumulator);
            if let Some(sink) = samples.as_mut() {
                match kept {
                    Kept::None => {}
                    Kept::Grey(kept) => {
                        for (walk_index, sample) in kept {
                            sink(*walk_index, Sample::Grey(sample));
                        }
                    }
                    Kept::Spectral(kept) => {
                        for (walk_index, sample) in kept {
                            sink(*walk_index, Sample::Spectral(sample));
                        }
                    }
                    Kept::Estimates(kept) => {
                        for &(walk_index, estimate) in kept {
                            sink(walk_index, Sample::Estimate(estimate));
                        }
                    }
                }
            }
        }
        if ran < parts.len() {
            break;
        }
        group_start = group_end;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Method;

    /// The central sums of `values`, computed directly.
    fn direct_moments(values: &[f64]) -> (f64, f64, f64, f64) {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sum = |power: i32| values.iter().map(|x| (x - mean).powi(power)).sum::<f64>();
        (mean, sum(2), sum(3), sum(4))
    }

    #[test]
    fn pushed_shifted_and_merged_moments_are_the_direct_ones() {
        // Skewed values of three magnitudes, cut unevenly: every path to the moments agrees.
        let values: Vec<f64> = (0..1000)
            .map(|i| {
                let x = f64::from(i);
                (x * 0.37).sin().powi(3) * 10.0 + if i % 97 == 0 { 50.0 } else { 0.0 } + 3.0
            })
            .collect();
        let (mean, m2, m3, m4) = direct_moments(&values);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        let mut pushed = Welford::default();
        values.iter().for_each(|&x| pushed.push(x));
        let mut merged = Welford::default();
        for part in values.chunks(137) {
            let mut shifted = ShiftedSums::default();
            part.iter().for_each(|&x| shifted.push(x));
            merged.merge(&shifted.welford());
        }
        for (name, welford) in [("pushed", pushed), ("merged", merged)] {
            assert_eq!(welford.count, 1000, "{name}");
            assert!(close(welford.mean, mean), "{name}: mean {}", welford.mean);
            assert!(
                close(welford.m2, m2),
                "{name}: m2 {} against {m2}",
                welford.m2
            );
            assert!(
                close(welford.m3, m3),
                "{name}: m3 {} against {m3}",
                welford.m3
            );
            assert!(
                close(welford.m4, m4),
                "{name}: m4 {} against {m4}",
                welford.m4
            );
            assert_eq!(
                welford.min,
                values.iter().copied().fold(f64::INFINITY, f64::min)
            );
            assert_eq!(
                welford.max,
                values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            );
        }
        // VOV and the largest share from their definitions.
        let vov = m4 / (m2 * m2) - 1e-3;
        assert!(close(pushed.variance_of_variance(), vov));
        let farthest = values
            .iter()
            .map(|x| (x - mean).powi(2))
            .fold(0.0, f64::max);
        assert!(close(pushed.largest_share(), farthest / m2));
    }

    #[test]
    fn the_variance_check_passes_normal_values_and_fails_heavy_tails_and_unseen_events() {
        let mut rng = crate::walk::walker::walk_rng(7, 0);
        let mut uniform = || crate::walk::walker::uniform(&mut rng);
        // 20 000 uniform values: VOV ≈ 0.8/N, largest share ≈ 3/N.
        let mut flat = Welford::default();
        (0..20_000).for_each(|_| flat.push(uniform()));
        let check = VarianceCheck::of(&flat, Some(0.5), Some(1.0 / 12.0));
        assert!(check.reliable, "{check:?}");
        assert!(check.variance_of_variance < 1e-3, "{check:?}");
        // Pareto values of tail index α (a finite mean; an infinite variance for α < 2).
        let fired = |alpha: f64, values: u32| {
            (0..20)
                .filter(|&seed| {
                    let mut rng = crate::walk::walker::walk_rng(100 + seed, u64::from(values));
                    let mut pareto = Welford::default();
                    (0..values).for_each(|_| {
                        pareto.push(
                            (1.0 - crate::walk::walker::uniform(&mut rng)).powf(-1.0 / alpha),
                        );
                    });
                    !VarianceCheck::of(&pareto, Some(alpha / (alpha - 1.0)), None).reliable
                })
                .count()
        };
        // An infinite variance is caught in most seeds (18 of 20 here, 14 at 200 000 values);
        // a tail of index 3 (a finite variance) or 5 (a finite fourth moment) in none.
        assert!(fired(1.5, 20_000) >= 15, "{}", fired(1.5, 20_000));
        assert!(fired(1.5, 200_000) >= 12, "{}", fired(1.5, 200_000));
        assert_eq!(fired(3.0, 200_000), 0);
        assert_eq!(fired(5.0, 200_000), 0);
        // A constant that is the exact answer: a zero-variance estimator.
        let mut constant = Welford::default();
        (0..100).for_each(|_| constant.push(0.25));
        assert!(VarianceCheck::of(&constant, Some(0.25), Some(0.0)).reliable);
        assert!(VarianceCheck::of(&constant, Some(0.25), None).reliable);
        // Zeros against a positive exact mean or variance: the rare event was not seen.
        let mut zeros = Welford::default();
        (0..100).for_each(|_| zeros.push(0.0));
        let unseen = VarianceCheck::of(&zeros, Some(1e-13), None);
        assert!(!unseen.reliable && unseen.reason.is_some_and(|r| r.contains("rare")));
        assert!(!VarianceCheck::of(&zeros, Some(0.0), Some(1e-13)).reliable);
        // A rare event seen 5 times in 10 000: VOV ≈ 1/5.
        let mut rare = Welford::default();
        (0..10_000).for_each(|i| rare.push(if i % 2000 == 0 { 1.0 } else { 0.0 }));
        let check = VarianceCheck::of(&rare, Some(5e-4), Some(5e-4 * (1.0 - 5e-4)));
        assert!(!check.reliable, "{check:?}");
        assert!((check.variance_of_variance - 0.2).abs() < 0.01, "{check:?}");
        // Seen 50 times: VOV ≈ 1/50, trusted.
        let mut seen = Welford::default();
        (0..10_000).for_each(|i| seen.push(if i % 200 == 0 { 1.0 } else { 0.0 }));
        assert!(VarianceCheck::of(&seen, Some(5e-3), None).reliable);
        // A walk that overflowed, or gave NaN: never trusted.
        for bad in [f64::NAN, f64::INFINITY] {
            let mut broken = Welford::default();
            (0..100).for_each(|i| broken.push(f64::from(i)));
            broken.push(bad);
            let check = VarianceCheck::of(&broken, Some(50.0), None);
            assert!(!check.reliable, "{bad}: {check:?}");
            let mut shifted = ShiftedSums::default();
            (0..100).for_each(|i| shifted.push(f64::from(i)));
            shifted.push(bad);
            assert!(!VarianceCheck::of(&shifted.welford(), Some(50.0), None).reliable);
        }
        // A spread of a few ulps (a zero-variance estimator's rounding) is no spread.
        let mut rounding = Welford::default();
        (0..1000).for_each(|i| rounding.push(0.3 + f64::from(i % 3) * f64::EPSILON * 0.3));
        assert!(VarianceCheck::of(&rounding, Some(0.3), Some(0.0)).reliable);
        // Fewer than two walks.
        let mut one = Welford::default();
        one.push(1.0);
        assert!(!VarianceCheck::of(&one, None, None).reliable);
    }

    #[test]
    fn unweighted_bin_errors_are_the_binomial_ones() {
        // 1000 walks, 100 of them in bin 0 with weight 1: the bin's mass 0.1 has the binomial
        // standard error √(0.1 · 0.9 / 1000); bin width 0.5.
        let mut histogram = Histogram::new(1.0, 2);
        histogram.samples = 1000;
        histogram.weights[0] = 100.0;
        histogram.weights_squared[0] = 100.0;
        let errors = histogram.density_std_error();
        let expected = (0.1f64 * 0.9 / 1000.0).sqrt() / 0.5;
        assert!((errors[0] - expected).abs() < 1e-15, "{errors:?}");
        assert_eq!(errors[1], 0.0);
    }

    #[test]
    fn samples_fall_in_their_bins_and_the_edges_are_clamped() {
        // 8 bins over [0, 4): bin `⌊2 d⌋`; a negative or NaN distance in bin 0, one at or past
        // `L` (or huge) in the last; an escape adds to the escape mass alone.
        let mut histogram = Histogram::new(4.0, 8);
        let sample = |distance: f64, event: EventKind| FreePathSample {
            distance,
            weight: 1.0,
            event,
        };
        let cases = [
            (0.0, 0),
            (0.49, 0),
            (0.5, 1),
            (3.99, 7),
            (-1.0, 0),
            (-0.0, 0),
            (f64::NAN, 0),
            (f64::NEG_INFINITY, 0),
            (4.0, 7),
            (1e300, 7),
            (f64::INFINITY, 7),
        ];
        for (distance, bin) in cases {
            let before = histogram.weights.clone();
            histogram.push(&sample(distance, EventKind::Absorption));
            for (index, (after, before)) in histogram.weights.iter().zip(&before).enumerate() {
                let added = if index == bin { 1.0 } else { 0.0 };
                assert_eq!(*after, before + added, "distance {distance}, bin {index}");
            }
        }
        histogram.push(&sample(1.0, EventKind::Escape));
        assert_eq!(histogram.escape, 1.0);
        assert_eq!(histogram.weights.iter().sum::<f64>(), cases.len() as f64);
        assert_eq!(histogram.weights_squared, histogram.weights);
        assert_eq!(histogram.samples, cases.len() as u64 + 1);
        // Each walk's event goes to its own counter.
        let mut accumulator = Accumulator::new(4.0, 8);
        let events = [
            EventKind::Escape,
            EventKind::Absorption,
            EventKind::Scattering,
            EventKind::Escape,
            EventKind::Scattering,
            EventKind::Escape,
        ];
        for event in events {
            accumulator.push(&WalkResult {
                estimate: 0.0,
                sample: Some(sample(1.0, event)),
                tentative: 2,
                lookups: 3,
                capped: false,
            });
        }
        assert_eq!(
            (
                accumulator.absorptions,
                accumulator.scatterings,
                accumulator.escapes
            ),
            (1, 2, 3)
        );
        assert_eq!((accumulator.tentative, accumulator.lookups), (12, 18));
    }

    #[test]
    fn an_accumulator_comes_back_from_its_bytes_bit_for_bit() {
        // A grey scene and a chromatic one (per-channel sums), walked; and an empty accumulator,
        // whose extremes are infinite.
        for (preset, method) in [("step", Method::Delta), ("rgb-cloud", Method::Spectral)] {
            let scene = crate::services::scene::Preset::find(preset)
                .unwrap()
                .scene()
                .unwrap();
            let setup = scene
                .setup(&crate::walk::methods::RunOptions::default())
                .unwrap();
            let prepared = method.prepare(&std::sync::Arc::new(setup)).unwrap();
            let walked = run_parallel(&prepared, 3, 5000, 64);
            let empty = Accumulator::for_setup(prepared.setup(), 64);
            for accumulator in [walked, empty] {
                let bytes = accumulator.to_bytes();
                let back = Accumulator::from_bytes(&bytes).expect("its own bytes");
                // Bit for bit: the same bytes again (== would call NaN unequal).
                assert_eq!(back.to_bytes(), bytes, "{preset}");
                assert_eq!(back.walks(), accumulator.walks(), "{preset}");
                assert_eq!(back.channels.is_some(), accumulator.channels.is_some());
                // Bytes it did not write are refused: cut short, or one word too many.
                assert!(Accumulator::from_bytes(&bytes[..bytes.len() - 1]).is_none());
                let mut longer = bytes.clone();
                longer.extend_from_slice(&[0; 8]);
                assert!(Accumulator::from_bytes(&longer).is_none());
            }
        }
        assert!(Accumulator::from_bytes(&[]).is_none());
    }

    #[test]
    fn run_range_agrees_with_pushing_every_walk() {
        let scene = crate::services::scene::Preset::find("step")
            .unwrap()
            .scene()
            .unwrap();
        let setup = std::sync::Arc::new(
            scene
                .setup(&crate::walk::methods::RunOptions::default())
                .unwrap(),
        );
        for method in [Method::Ratio, Method::Delta, Method::WeightedDelta] {
            let prepared = method.prepare(&setup).unwrap();
            let mut by_range = Accumulator::new(4.0, 16);
            run_range(&prepared, 5, 100, 5000, &mut by_range, |_, _| {});
            let mut by_push = Accumulator::new(4.0, 16);
            for walk_index in 100..5100 {
                let result = prepared.walk(&mut walk_rng(5, walk_index), &mut NoTrace);
                by_push.push(&result);
            }
            let (a, b) = (by_range.estimate, by_push.estimate);
            assert_eq!(a.count, b.count);
            assert!(
                (a.mean - b.mean).abs() <= 1e-12 * b.mean.abs().max(1.0),
                "{method}"
            );
            assert!((a.variance() - b.variance()).abs() <= 1e-10 * b.variance().max(1e-300));
            assert_eq!(by_range.tentative, by_push.tentative);
            assert_eq!(by_range.histogram, by_push.histogram);
        }
    }

    #[test]
    fn long_walks_get_short_chunks_and_a_stop_keeps_a_prefix() {
        let scene = |majorant: f64| {
            crate::services::scene::Scene::parse(
                &format!(
                    r#"{{"length": 10, "extinction": [{{"homogeneous": 0.01}}],
                        "majorant": {{"constant": {majorant}}}}}"#
                ),
                crate::services::scene::SceneFormat::Json,
            )
            .unwrap()
        };
        let options = crate::walk::methods::RunOptions::default();
        let short = scene(2.0).prepare(Method::Ratio, &options).unwrap();
        assert_eq!(chunk_walks(&short), CHUNK_WALKS);
        let long = scene(20_000.0).prepare(Method::Ratio, &options).unwrap();
        // ∫μ̄ = 2·10⁵: 4 194 304 / 2·10⁵ ≈ 21, so 16 walks a chunk.
        assert_eq!(chunk_walks(&long), 16);
        // A stop before the start runs nothing; progress counts what ran.
        let stop = AtomicBool::new(true);
        let control = RunControl {
            stop: Some(&stop),
            progress: None,
        };
        let none = run_parallel_with_samples(&short, 1, 100_000, 8, None, control);
        assert_eq!(none.walks(), 0);
        let seen = AtomicU64::new(0);
        let record = |done: u64| {
            seen.fetch_max(done, Ordering::Relaxed);
        };
        let control = RunControl {
            stop: None,
            progress: Some(&record),
        };
        let all = run_parallel_with_samples(&short, 1, 20_000, 8, None, control);
        assert_eq!(all.walks(), 20_000);
        assert_eq!(seen.load(Ordering::Relaxed), 20_000);
    }

    #[test]
    fn welford_merge_matches_one_pass() {
        let values: Vec<f64> = (0..1000).map(|i| f64::from(i).sin() * 3.0 + 1.0).collect();
        let mut whole = Welford::default();
        values.iter().for_each(|&v| whole.push(v));
        let mut left = Welford::default();
        let mut right = Welford::default();
        values[..377].iter().for_each(|&v| left.push(v));
        values[377..].iter().for_each(|&v| right.push(v));
        left.merge(&right);
        assert_eq!(left.count, whole.count);
        assert!((left.mean - whole.mean).abs() < 1e-12);
        assert!((left.variance() - whole.variance()).abs() < 1e-10);
        let mean = values.iter().sum::<f64>() / 1000.0;
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 999.0;
        assert!((whole.variance() - variance).abs() < 1e-10);
    }
}
