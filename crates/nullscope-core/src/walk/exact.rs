#![forbid(unsafe_code)]
//! Exact references (docs/theory.md §5 and §6): `T(L)`, `F(t)`, `p(t)`, and the integrals that the
//! closed forms of cost and variance are made of.

use serde::Serialize;

use crate::media::light::Light;
use crate::media::majorant::{PiecewiseConstant, samples_per_cell};
use crate::media::medium::{Media, Medium};
use crate::media::spectrum::CHANNELS;
use crate::numerics::quadrature::integrate_within;
use crate::walk::methods::control::Residual;
use crate::walk::methods::setup::Setup;

/// The exact answers of a setup: one [`Reference`] for a grey medium, one per channel for
/// chromatic media.
#[derive(Clone, Debug, PartialEq)]
pub enum References {
    /// A grey setup's.
    Grey(Reference),
    /// Each channel's (red, green, blue).
    Rgb(Box<[Reference; CHANNELS]>),
}

impl References {
    /// The references of `setup`, grey or per channel.
    pub fn new(setup: &Setup) -> Self {
        match Reference::channels(setup) {
            Some(channels) => Self::Rgb(Box::new(channels)),
            None => Self::Grey(Reference::of(setup)),
        }
    }

    /// The grey reference; `None` for chromatic media.
    pub fn grey(&self) -> Option<&Reference> {
        match self {
            Self::Grey(reference) => Some(reference),
            Self::Rgb(_) => None,
        }
    }

    /// Each channel's reference; `None` for a grey setup.
    pub fn channels(&self) -> Option<&[Reference; CHANNELS]> {
        match self {
            Self::Grey(_) => None,
            Self::Rgb(channels) => Some(channels),
        }
    }

    /// The references one by one: one for a grey setup, three for chromatic media.
    pub fn as_slice(&self) -> &[Reference] {
        match self {
            Self::Grey(reference) => std::slice::from_ref(reference),
            Self::Rgb(channels) => &channels[..],
        }
    }

    /// `T(L)`; for chromatic media, the mean over the channels, which the grey summary of a
    /// chromatic walk estimates.
    pub fn transmittance(&self) -> f64 {
        mean_of(self.as_slice(), |reference| reference.transmittance)
    }

    /// `∫_0^L μs T`; for chromatic media, the mean over the channels.
    pub fn scattering(&self) -> f64 {
        mean_of(self.as_slice(), |reference| reference.scattering)
    }

    /// `τ(0, L)`; for chromatic media, the largest over the channels.
    pub fn optical_depth(&self) -> f64 {
        self.as_slice()
            .iter()
            .map(|reference| reference.optical_depth)
            .fold(0.0, f64::max)
    }
}

fn mean_of(references: &[Reference], quantity: impl Fn(&Reference) -> f64) -> f64 {
    references.iter().map(quantity).sum::<f64>() / references.len() as f64
}

/// `T(t) = exp(−τ(0, t))`.
pub fn transmittance(medium: &Medium, t: f64) -> f64 {
    (-medium.optical_depth_to(t)).exp()
}

/// The free-path CDF `F(t) = 1 − T(t)`.
pub fn cdf(medium: &Medium, t: f64) -> f64 {
    -(-medium.optical_depth_to(t)).exp_m1()
}

/// The mean free-path density in each of `bins` equal bins of `[0, L)`: `(F(b) − F(a)) / width`,
/// what a histogram of `bins` bins of free-path distances estimates. They sum, times the width,
/// to `1 − T(L)`.
pub fn bin_densities(medium: &Medium, bins: usize) -> Vec<f64> {
    let bins = bins.max(1);
    let width = medium.length() / bins as f64;
    (0..bins)
        .map(|bin| {
            let a = bin as f64 * width;
            (cdf(medium, a + width) - cdf(medium, a)) / width
        })
        .collect()
}

/// [`bin_densities`] of each channel of `media`, averaged: what the histogram of a chromatic
/// walk's samples, by their mean weight, estimates (the grey medium's own for grey media).
pub fn mean_bin_densities(media: &Media, bins: usize) -> Vec<f64> {
    let channels = media.as_slice();
    let mut mean = bin_densities(&channels[0], bins);
    for medium in &channels[1..] {
        for (sum, density) in mean.iter_mut().zip(bin_densities(medium, bins)) {
            *sum += density;
        }
    }
    let count = channels.len() as f64;
    mean.iter_mut().for_each(|density| *density /= count);
    mean
}

/// The free-path density `p(t) = μt(t) T(t)` on `[0, L)`.
pub fn density(medium: &Medium, t: f64) -> f64 {
    medium.sigma_t(t) * transmittance(medium, t)
}

/// The integrand of `L_ss`, `T(t) μs(t) f(t)`: the light singly scattered toward the eye from
/// around `t`.
pub fn single_scattering_density(medium: &Medium, light: &Light, t: f64) -> f64 {
    let sigma_t = medium.sigma_t(t);
    transmittance(medium, t)
        * medium.scattering_probability(t, sigma_t)
        * sigma_t
        * light.radiance_factor(t)
}

/// The exact quantities of a setup.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Reference {
    /// `τ(0, L)`.
    pub optical_depth: f64,
    /// The error bound of `optical_depth` (0 when exact).
    pub optical_depth_error: f64,
    /// `T(L)`.
    pub transmittance: f64,
    /// Whether `T(L)` underflowed to 0 or a subnormal.
    pub underflow: bool,
    /// `∫_0^L μs T`: the probability that the free path ends in a scattering.
    pub scattering: f64,
    /// `L_ss = ∫_0^L T μs f`, the radiance singly scattered from the scene's light (docs/theory.md
    /// §7), when there is one.
    pub single_scattering: Option<f64>,
    /// A bound on the quadrature error of `single_scattering`.
    pub single_scattering_error: f64,
    /// `∫_0^L μ̄ T`: expected tentative collisions of delta tracking.
    pub majorant_times_transmittance: f64,
    /// `∫_0^L μc T`: expected control collisions of decomposition tracking.
    pub control_times_transmittance: f64,
    /// `∫_0^L μ̄r T`: expected residual lookups of decomposition tracking.
    pub residual_majorant_times_transmittance: f64,
    /// `∫_0^L (2μt − μt²/μ̄)`: ratio tracking's `E[X²] = exp(−this)`.
    pub ratio_second_moment_depth: f64,
    /// `2∫μc + ∫(2μr − μr²/μ̄r)`: residual ratio tracking's `E[X²] = exp(−this)`; `None` when
    /// `μ̄r = 0` where `μr ≠ 0`.
    pub residual_second_moment_depth: Option<f64>,
}

/// Relative tolerance of the reference integrals.
const TOLERANCE: f64 = 1e-11;

/// The 15-point rules that one integral of a reference may take, shared among its pieces. The
/// integrands are smooth within a piece, where a few rules suffice; the budget bounds the work on
/// a rough expression, whose reference then has the quadrature's reported error.
const REFERENCE_RULES: usize = 4096;

impl Reference {
    /// The references of each channel of a chromatic setup; `None` for a grey one.
    pub fn channels(setup: &Setup) -> Option<[Self; CHANNELS]> {
        let [red, green, blue] = setup.channel_setups()?;
        Some([Self::of(red), Self::of(green), Self::of(blue)])
    }

    /// Computes the references of a grey `setup` by exact formulas where the medium is piecewise
    /// linear and adaptive Gauss–Kronrod quadrature on every smooth piece otherwise; `None` for
    /// chromatic media, whose channels each have theirs ([`References`]).
    pub fn new(setup: &Setup) -> Option<Self> {
        (!setup.is_chromatic()).then(|| Self::of(setup))
    }

    /// [`Reference::new`] of a setup known to be grey.
    fn of(setup: &Setup) -> Self {
        let medium = setup.medium();
        let optical_depth = medium.total_optical_depth();
        let transmittance = (-optical_depth).exp();
        let residual = Residual::new(setup);
        let breaks = breaks(setup, &residual);
        // One budget of rules shared among the pieces, so that the work is bounded however many
        // pieces there are and however rough the integrand is.
        let rules_per_piece = (REFERENCE_RULES / breaks.len().max(1)).max(4);
        let over_pieces = |f: &dyn Fn(f64) -> f64| -> f64 {
            breaks
                .windows(2)
                .map(|pair| {
                    let scale = f(0.5 * (pair[0] + pair[1])).abs().max(1e-300);
                    let tolerance = TOLERANCE * scale * (pair[1] - pair[0]);
                    integrate_within(f, pair[0], pair[1], tolerance, rules_per_piece).value
                })
                .sum()
        };
        let t_of = |t: f64| transmittance_at(medium, t);
        let majorant_times_transmittance = over_pieces(&|t| setup.majorant.eval(t) * t_of(t));
        let scattering = over_pieces(&|t| {
            let sigma_t = medium.sigma_t(t);
            medium.scattering_probability(t, sigma_t) * sigma_t * t_of(t)
        });
        let (single_scattering, single_scattering_error) = match &setup.light {
            Some(light) => {
                let (value, error) = single_scattering(setup, light, &breaks);
                (Some(value), error)
            }
            None => (None, 0.0),
        };
        let control_times_transmittance = over_pieces(&|t| setup.control.eval(t) * t_of(t));
        let residual_majorant_times_transmittance =
            over_pieces(&|t| residual.majorant.eval(t) * t_of(t));
        let ratio_second_moment_depth =
            over_pieces(&|t| second_moment_integrand(medium.sigma_t(t), setup.majorant.eval(t)));
        let cells = residual.majorant.values().len();
        let residual_empty = residual
            .majorant
            .edges()
            .windows(2)
            .zip(residual.majorant.values())
            .any(|(pair, &value)| {
                value == 0.0
                    && (medium
                        .max_on_sampled(pair[0], pair[1], samples_per_cell(cells, 256))
                        .0
                        - setup.control.eval(0.5 * (pair[0] + pair[1])))
                    .abs()
                        > 1e-12
            });
        let residual_second_moment_depth = (!residual_empty).then(|| {
            2.0 * setup.control_depth
                + over_pieces(&|t| {
                    let control = setup.control.eval(t);
                    second_moment_integrand(medium.sigma_t(t) - control, residual.majorant.eval(t))
                })
        });
        Self {
            optical_depth,
            optical_depth_error: medium.optical_depth_error(),
            transmittance,
            underflow: transmittance < f64::MIN_POSITIVE,
            scattering,
            single_scattering,
            single_scattering_error,
            majorant_times_transmittance,
            control_times_transmittance,
            residual_majorant_times_transmittance,
            ratio_second_moment_depth,
            residual_second_moment_depth,
        }
    }
}

/// `breaks` with the light's foot and `t_l ± 2^k D`: an integrand of `L_ss` peaks at the foot with
/// width `D`, and on these pieces it is smooth.
fn light_cuts(length: f64, light: &Light, breaks: &[f64]) -> Vec<f64> {
    let mut cuts = breaks.to_vec();
    cuts.push(light.at);
    for k in 0..40 {
        let offset = light.distance * f64::from(1u32 << k.min(30)) / 1024.0;
        cuts.push(light.at - offset);
        cuts.push(light.at + offset);
    }
    cuts.retain(|t| (0.0..=length).contains(t));
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// The exact variance per walk of two estimators of `L_ss` (docs/theory.md §7.4): the free-path
/// baseline against equiangular sampling, on the same scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LightVariances {
    /// `L_ss`.
    pub single_scattering: f64,
    /// Free-path sampling by delta tracking (`light-delta`): a real collision drawn with density
    /// `μt T` scores `(μs/μt) f`, so `E[X²] = ∫ T μs² f² / μt`. Exact under a bounding majorant.
    pub free_path: f64,
    /// Equiangular sampling with `T(y)` by ratio tracking (`equiangular`):
    /// `E[X²] = ∫ E[T̂(y)²] (μs f)² / p(y) dy`, with ratio tracking's
    /// `E[T̂(y)²] = exp(−∫_0^y (2μt − μt²/μmaj))`.
    pub equiangular: f64,
    /// Equiangular sampling had `T(y)` been known exactly: `∫ T² (μs f)² / p − L_ss²`, the part
    /// of `equiangular` that the pdf alone decides.
    pub equiangular_known_t: f64,
}

/// [`LightVariances`] of a grey `setup` with a light; `None` for a chromatic one or no light.
/// Adaptive quadrature on the pieces of `L_ss`'s integral; ratio tracking's second-moment depth
/// to each node is integrated on the node's piece from a running sum.
pub fn light_variances(setup: &Setup) -> Option<LightVariances> {
    if setup.is_chromatic() {
        return None;
    }
    let light = setup.light.as_ref()?;
    let medium = setup.medium();
    let length = medium.length();
    let residual = Residual::new(setup);
    let cuts = light_cuts(length, light, &breaks(setup, &residual));
    let pdf = light.equiangular(0.0, length);
    let rules = (4 * REFERENCE_RULES / cuts.len().max(1)).max(8);
    let sigma_s = |t: f64, sigma_t: f64| medium.scattering_probability(t, sigma_t) * sigma_t;
    let second_moment_depth =
        |t: f64| second_moment_integrand(medium.sigma_t(t), setup.majorant.eval(t));
    let integral = |f: &dyn Fn(f64) -> f64, a: f64, b: f64| {
        let scale = f(0.5 * (a + b)).abs().max(1e-300);
        integrate_within(f, a, b, TOLERANCE * scale * (b - a), rules).value
    };
    let (mut single_scattering, mut free_path, mut equiangular, mut known_t) = (0.0, 0.0, 0.0, 0.0);
    // ∫_0^a (2μt − μt²/μmaj), carried from piece to piece.
    let mut depth_before = 0.0;
    for pair in cuts.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        single_scattering += integral(&|t| single_scattering_density(medium, light, t), a, b);
        free_path += integral(
            &|t| {
                let sigma_t = medium.sigma_t(t);
                if sigma_t > 0.0 {
                    let scattered = sigma_s(t, sigma_t) * light.radiance_factor(t);
                    transmittance_at(medium, t) * scattered * scattered / sigma_t
                } else {
                    0.0
                }
            },
            a,
            b,
        );
        let scored = |y: f64| {
            let scattered = sigma_s(y, medium.sigma_t(y)) * light.radiance_factor(y);
            scattered * scattered / pdf.pdf(y)
        };
        equiangular += integral(
            &|y| {
                let depth = depth_before + integral(&second_moment_depth, a, y);
                (-depth).exp() * scored(y)
            },
            a,
            b,
        );
        known_t += integral(
            &|y| {
                let transmittance = transmittance_at(medium, y);
                transmittance * transmittance * scored(y)
            },
            a,
            b,
        );
        depth_before += integral(&second_moment_depth, a, b);
    }
    let squared = single_scattering * single_scattering;
    Some(LightVariances {
        single_scattering,
        free_path: free_path - squared,
        equiangular: equiangular - squared,
        equiangular_known_t: known_t - squared,
    })
}

/// `L_ss = ∫_0^L T μs f` and a bound on its quadrature error, on [`light_cuts`]' pieces.
fn single_scattering(setup: &Setup, light: &Light, breaks: &[f64]) -> (f64, f64) {
    let medium = setup.medium();
    let cuts = light_cuts(medium.length(), light, breaks);
    let integrand = |t: f64| single_scattering_density(medium, light, t);
    let rules = (4 * REFERENCE_RULES / cuts.len().max(1)).max(8);
    cuts.windows(2)
        .map(|pair| {
            let scale = integrand(0.5 * (pair[0] + pair[1])).abs().max(1e-300);
            let tolerance = TOLERANCE * scale * (pair[1] - pair[0]);
            let piece = integrate_within(integrand, pair[0], pair[1], tolerance, rules);
            (piece.value, piece.error)
        })
        .fold((0.0, 0.0), |(value, error), (v, e)| (value + v, error + e))
}

fn transmittance_at(medium: &Medium, t: f64) -> f64 {
    (-medium.optical_depth_to(t)).exp()
}

/// `2μ − μ²/μ̄`, with `0` where `μ̄ = 0` (then `μ` is 0 too, or the setup is flagged).
fn second_moment_integrand(sigma: f64, sigma_maj: f64) -> f64 {
    if sigma_maj > 0.0 {
        2.0 * sigma - sigma * sigma / sigma_maj
    } else {
        0.0
    }
}

/// Every point where an integrand may have a kink or a jump: the medium's pieces, the cells of the
/// majorant, control and residual, and for expressions a fine uniform grid.
fn breaks(setup: &Setup, residual: &Residual) -> Vec<f64> {
    let length = setup.medium().length();
    let mut breaks: Vec<f64> = Vec::new();
    breaks.extend(setup.medium().linear_part().segments().iter().map(|s| s.t0));
    if let Some(cubic) = setup.medium().cubic_profile() {
        breaks.extend(cubic.pieces().iter().map(|piece| piece.t0));
    }
    let cells = |function: &PiecewiseConstant| function.edges().to_vec();
    breaks.extend(cells(&setup.majorant));
    breaks.extend(cells(&setup.control));
    breaks.extend(cells(&residual.majorant));
    if !setup.medium().is_exact() {
        breaks.extend((0..=256).map(|i| length * f64::from(i) / 256.0));
    }
    // Where the optical depth reaches 2^k: T decays on that scale, which may be far finer than
    // the ray (μt = 1e-300 over L = 1e308 puts all of ∫μ̄T within the first 1e-7 of it), and a
    // rule whose nodes all fall where T has vanished would see nothing.
    breaks.extend((-6..=7).filter_map(|k| setup.medium().invert_optical_depth(2f64.powi(k))));
    breaks.push(length);
    breaks.retain(|t| (0.0..=length).contains(t));
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    thin(breaks)
}

/// The most pieces a reference integral is cut into.
const MAX_PIECES: usize = 8192;

/// At most [`MAX_PIECES`] pieces, keeping the ends: on a grid of a million cells, pieces of
/// many cells each (adaptive quadrature refines where kinks are), so that the references take
/// a bounded time.
fn thin(breaks: Vec<f64>) -> Vec<f64> {
    if breaks.len() <= MAX_PIECES + 1 {
        return breaks;
    }
    let last = breaks[breaks.len() - 1];
    let step = breaks.len().div_ceil(MAX_PIECES);
    let mut kept: Vec<f64> = breaks.iter().copied().step_by(step).collect();
    if kept.last() != Some(&last) {
        kept.push(last);
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::media::majorant::{Majorant, MajorantSpec};
    use crate::media::medium::{AlbedoSpec, ComponentSpec};
    use crate::walk::methods::RunOptions;

    #[test]
    fn bin_densities_are_the_exponential_ones_and_sum_to_the_collision_probability() {
        // Homogeneous μt = 0.7 on [0, 3]: bin k of width 0.75 holds e^{−0.7a} − e^{−0.7b}.
        let medium = Medium::new(
            3.0,
            &[ComponentSpec::Homogeneous(0.7)],
            &AlbedoSpec::Constant(0.5),
        )
        .unwrap();
        let bins = bin_densities(&medium, 4);
        for (k, density) in bins.iter().enumerate() {
            let (a, b) = (0.75 * k as f64, 0.75 * (k + 1) as f64);
            let exact = ((-0.7 * a).exp() - (-0.7 * b).exp()) / 0.75;
            assert!(
                (density - exact).abs() < 1e-14,
                "bin {k}: {density} vs {exact}"
            );
        }
        let mass: f64 = bins.iter().sum::<f64>() * 0.75;
        assert!((mass - (1.0 - (-2.1f64).exp())).abs() < 1e-14);
    }

    #[test]
    fn homogeneous_closed_forms() {
        let (mu, mu_maj, length) = (0.7, 2.0, 3.0);
        let medium = Medium::new(
            length,
            &[ComponentSpec::Homogeneous(mu)],
            &AlbedoSpec::Constant(1.0),
        )
        .unwrap();
        let majorant = Majorant::new(&MajorantSpec::Constant(mu_maj), &medium, "majorant").unwrap();
        let control = PiecewiseConstant::uniform(length, vec![0.3]);
        let setup = Setup::new(medium, &majorant, control, &RunOptions::default()).unwrap();
        let reference = Reference::new(&setup).expect("a grey setup");
        let transmittance = (-mu * length).exp();
        assert!((reference.transmittance - transmittance).abs() < 1e-15);
        // ∫ μ̄ e^{−μt} dt = μ̄ (1 − T)/μ
        let expected = mu_maj * (1.0 - transmittance) / mu;
        assert!((reference.majorant_times_transmittance - expected).abs() < 1e-12);
        let depth = (2.0 * mu - mu * mu / mu_maj) * length;
        assert!((reference.ratio_second_moment_depth - depth).abs() < 1e-12);
        // residual: μr = 0.4, μ̄r = 1.7
        let residual_depth = 2.0 * 0.3 * length + (2.0 * 0.4 - 0.16 / 1.7) * length;
        assert!((reference.residual_second_moment_depth.unwrap() - residual_depth).abs() < 1e-12);
    }
}
