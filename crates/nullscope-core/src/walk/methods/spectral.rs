#![forbid(unsafe_code)]
//! Free-path sampling through a chromatic medium with one walk for all channels (docs/theory.md
//! §4.4): spectral tracking, whose collision probabilities mix the channels by a scheme, and
//! hero-channel tracking, delta tracking in one channel drawn at random with the others weighted
//! by the balance heuristic.
//!
//! Through a grey medium both are delta tracking: every weight stays 1.

use std::ops::ControlFlow;

use super::delta::delta_expected;
use super::info::MethodInfo;
use super::result::{Expected, WalkResult};
use super::result::{RgbSample, RgbWalk};
use super::setup::{Setup, sigma_t_rgb};
use super::tracker::{Prepare, Stateless, Tracker};
use crate::error::MethodError;
use crate::media::medium::Medium;
use crate::media::spectrum::{CHANNELS, Rgb, mean};
use crate::walk::describe::{FREE_PATH_EVENTS, OptionKind, OptionSpec};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkEnd, WalkRng, uniform};

/// How spectral tracking picks absorption, scattering or a null collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// `P_x ∝ max_λ |μx,λ|`.
    Max,
    /// `P_x ∝ avg_λ |μx,λ|`.
    Average,
    /// History-aware: `P_x ∝ avg_λ |μx,λ w_λ|`, with `w` the walk's weights so far.
    History,
}

/// Spectral tracking's setting: the scheme of its collision probabilities.
pub const SCHEME: OptionSpec = OptionSpec {
    key: "scheme",
    label: "scheme",
    help: "collision probabilities: max (P(x) from the largest μx over channels), average (from their \
           mean), or history (from the mean of μx·w, the weights so far)",
    kind: OptionKind::Choice {
        default: 2,
        choices: &["max", "average", "history"],
    },
};

impl Scheme {
    /// The scheme a setting's value names.
    fn from_value(value: f64) -> Self {
        match SCHEME.choice_name(value) {
            Some("max") => Self::Max,
            Some("average") => Self::Average,
            _ => Self::History,
        }
    }

    /// The unnormalised probability of an event whose coefficient per channel is `sigma`.
    #[inline(always)]
    fn coefficient(self, sigma: Rgb, weights: Rgb) -> f64 {
        match self {
            Self::Max => sigma[0].abs().max(sigma[1].abs()).max(sigma[2].abs()),
            Self::Average => mean([sigma[0].abs(), sigma[1].abs(), sigma[2].abs()]),
            Self::History => mean([
                (sigma[0] * weights[0]).abs(),
                (sigma[1] * weights[1]).abs(),
                (sigma[2] * weights[2]).abs(),
            ]),
        }
    }
}

/// Spectral tracking (Kutz et al. 2017).
#[derive(Clone, Copy, Debug)]
pub struct Spectral {
    scheme: Scheme,
}

impl Prepare for Spectral {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self {
            scheme: Scheme::from_value(setup.setting(&SCHEME)),
        })
    }
}

/// `μa`, `μs` and `μn = μ̄ − μt` of every channel at `t`, from `μt` there.
#[inline(always)]
fn coefficients(media: [&Medium; CHANNELS], t: f64, sigma_t: Rgb, sigma_maj: f64) -> [Rgb; 3] {
    let mut sigma_a = [0.0; CHANNELS];
    let mut sigma_s = [0.0; CHANNELS];
    let mut sigma_n = [0.0; CHANNELS];
    for channel in 0..CHANNELS {
        sigma_s[channel] =
            media[channel].scattering_probability(t, sigma_t[channel]) * sigma_t[channel];
        sigma_a[channel] = sigma_t[channel] - sigma_s[channel];
        sigma_n[channel] = sigma_maj - sigma_t[channel];
    }
    [sigma_a, sigma_s, sigma_n]
}

/// The end of a chromatic free-path walk: a real collision with the weights it left, or the
/// escape (or the cap) with the weights carried to `L`.
#[inline(always)]
fn finish<R: Recorder>(
    length: f64,
    collision: Option<(f64, EventKind)>,
    weights: Rgb,
    tentative: u32,
    lookups: u32,
    end: WalkEnd,
    recorder: &mut R,
) -> RgbWalk {
    let capped = end == WalkEnd::Capped;
    let (distance, event) = collision.unwrap_or((length, EventKind::Escape));
    let estimate = if event == EventKind::Escape && !capped {
        weights
    } else {
        [0.0; CHANNELS]
    };
    if R::ENABLED && event == EventKind::Escape {
        recorder.record(
            Event::new(event, distance, lookups)
                .weighted(mean(weights), mean(estimate))
                .weighted_rgb(weights),
        );
    }
    RgbWalk {
        estimate,
        samples: [
            Some(RgbSample {
                distance,
                weights,
                event,
            }),
            None,
            None,
        ],
        tentative,
        lookups,
        capped,
    }
}

impl Tracker for Spectral {
    const INFO: MethodInfo = MethodInfo::free_path(
        "spectral",
        "spectral tracking: one walk for all channels; each tentative collision is absorption, \
         scattering or null (x = a, s, n) with probability P(x), mixed over the channels by the \
         scheme, and the weights become w·μx/(μ̄·P(x))",
    )
    .titled("spectral tracking")
    .on_majorant()
    .with_weights()
    .with_events(FREE_PATH_EVENTS)
    .with_options(&[SCHEME]);

    const SPECTRAL: bool = true;

    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        self.walk_rgb(setup, rng, recorder).grey_summary()
    }

    /// Through a grey medium every weight stays 1 and the walk is delta tracking's, with its
    /// closed forms (none where the majorant does not bound).
    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        delta_expected(setup, reference)
    }

    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        let media = setup.channel_media();
        let scheme = self.scheme;
        let mut weights = [1.0; CHANNELS];
        let mut lookups: u32 = 0;
        let mut collision = None;
        let (end, tentative) = setup.sample_t_maj(rng, |tentative, rng| {
            let t = tentative.t;
            let sigma_t = sigma_t_rgb(media, t);
            lookups += 1;
            let sigma = coefficients(media, t, sigma_t, tentative.sigma_maj);
            let chances = [
                scheme.coefficient(sigma[0], weights),
                scheme.coefficient(sigma[1], weights),
                scheme.coefficient(sigma[2], weights),
            ];
            let total = chances[0] + chances[1] + chances[2];
            if !(total > 0.0 && total.is_finite()) {
                // Nothing left to carry in any channel: the walk ends with no weight.
                weights = [0.0; CHANNELS];
                collision = Some((t, EventKind::Absorption));
                return ControlFlow::Break(());
            }
            let u = uniform(rng) * total;
            let (event, x) = if u < chances[0] {
                (EventKind::Absorption, 0)
            } else if u < chances[0] + chances[1] {
                (EventKind::Scattering, 1)
            } else {
                (EventKind::Null, 2)
            };
            // w ← w ⊙ μx / (μ̄ P_x), with P_x = chances[x] / total.
            let factor = total * tentative.inv_sigma_maj / chances[x];
            for channel in 0..CHANNELS {
                weights[channel] *= sigma[x][channel] * factor;
            }
            if R::ENABLED {
                let probabilities = [chances[0] / total, chances[1] / total, chances[2] / total];
                recorder.record(
                    Event::new(event, t, lookups)
                        .looked_up(mean(sigma_t), tentative.sigma_maj)
                        .at_height(Some(u / total * tentative.sigma_maj))
                        .looked_up_rgb(sigma_t)
                        .weighted(mean(weights), 0.0)
                        .weighted_rgb(weights)
                        .with_probabilities(probabilities),
                );
            }
            if event == EventKind::Null {
                ControlFlow::Continue(())
            } else {
                collision = Some((t, event));
                ControlFlow::Break(())
            }
        });
        finish(
            setup.length(),
            collision,
            weights,
            tentative,
            lookups,
            end,
            recorder,
        )
    }
}

/// Hero-channel tracking: delta tracking in one channel drawn uniformly, the others weighted by
/// the balance heuristic over the three channels' path densities.
#[derive(Clone, Copy, Debug, Default)]
pub struct Hero;

impl Stateless for Hero {}

impl Tracker for Hero {
    const INFO: MethodInfo = MethodInfo::free_path(
        "hero",
        "hero-channel tracking: delta tracking in a channel drawn at random, every channel \
         weighted by the balance heuristic (needs a bounding majorant)",
    )
    .titled("hero-channel tracking")
    .needing_bound()
    .on_majorant()
    .with_weights()
    .with_events(FREE_PATH_EVENTS);

    const SPECTRAL: bool = true;

    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        self.walk_rgb(setup, rng, recorder).grey_summary()
    }

    /// Through a grey medium every weight stays 1 and the walk is delta tracking's, with its
    /// closed forms (none where the majorant does not bound).
    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        delta_expected(setup, reference)
    }

    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        let media = setup.channel_media();
        let hero = ((uniform(rng) * CHANNELS as f64) as usize).min(CHANNELS - 1);
        // p_λ / p_hero: each channel's path density over the hero's, which is 1 for the hero.
        let mut ratios = [1.0; CHANNELS];
        let balance = |ratios: Rgb| {
            let sum = ratios[0] + ratios[1] + ratios[2];
            let scale = CHANNELS as f64 / sum;
            [ratios[0] * scale, ratios[1] * scale, ratios[2] * scale]
        };
        let mut lookups: u32 = 0;
        let mut collision = None;
        let (end, tentative) = setup.sample_t_maj(rng, |tentative, rng| {
            let t = tentative.t;
            let sigma_t = sigma_t_rgb(media, t);
            lookups += 1;
            let height = uniform(rng) * tentative.sigma_maj;
            let sigma = coefficients(media, t, sigma_t, tentative.sigma_maj);
            let (event, x) = if height < sigma_t[hero] {
                let scatters = uniform(rng) * sigma_t[hero] < sigma[1][hero];
                if scatters {
                    (EventKind::Scattering, 1)
                } else {
                    (EventKind::Absorption, 0)
                }
            } else {
                (EventKind::Null, 2)
            };
            let hero_sigma = sigma[x][hero];
            for channel in 0..CHANNELS {
                ratios[channel] *= sigma[x][channel] / hero_sigma;
            }
            if R::ENABLED {
                recorder.record(
                    Event::new(event, t, lookups)
                        .tested(height, tentative.sigma_maj, sigma_t[hero])
                        .looked_up_rgb(sigma_t)
                        .in_channel(hero as u8)
                        .weighted_rgb(balance(ratios)),
                );
            }
            if event == EventKind::Null {
                ControlFlow::Continue(())
            } else {
                collision = Some((t, event));
                ControlFlow::Break(())
            }
        });
        let weights = balance(ratios);
        finish(
            setup.length(),
            collision,
            weights,
            tentative,
            lookups,
            end,
            recorder,
        )
    }
}
