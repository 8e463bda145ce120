#![forbid(unsafe_code)]
//! Next-flight estimators (docs/theory.md §5.4, §5.5): at the start and at every vertex of the walk, add the
//! probability `T_μ̄(t, L)` of flying to the end through the combined medium with no tentative
//! collision at all.

use std::ops::ControlFlow;

use super::delta::delta_expected;
use super::info::MethodInfo;
use super::ratio::{
    check_whole_ray, finish_transmittance, finish_transmittance_spectral, ratio_info,
    spectral_weighted,
};
use super::result::RgbWalk;
use super::result::{Expected, WalkResult};
use super::setup::{Setup, sigma_t_rgb};
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::media::spectrum::{CHANNELS, mean, scaled};
use crate::walk::describe::FREE_PATH_EVENTS;
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkEnd, WalkRng, uniform};

/// Next-flight estimation over a delta-tracking walk: `Σ T_μ̄(t_i, L)` over the start and each
/// null collision, until a real collision or the escape.
#[derive(Clone, Copy, Debug, Default)]
pub struct NextFlightDelta;

impl Stateless for NextFlightDelta {}

/// Next-flight estimation over a ratio-tracking walk: `Σ w_i T_μ̄(t_i, L)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct NextFlightRatio;

impl Stateless for NextFlightRatio {}

impl Tracker for NextFlightDelta {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "next-flight-delta",
        "next-flight over delta tracking: T ≈ Σ T_μ̄(t_i, L) at the start and each null collision",
    )
    .titled("next-flight delta tracking")
    .needing_bound()
    .on_majorant()
    .with_events(FREE_PATH_EVENTS);

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let medium = setup.medium();
        let mut estimate = setup.majorant_transmittance_to_end(0.0, 0);
        let mut lookups: u32 = 0;
        let (end, tentative) = setup.sample_t_maj(rng, |tentative, rng| {
            let sigma_t = medium.sigma_t(tentative.t);
            lookups += 1;
            let height = uniform(rng) * tentative.sigma_maj;
            let real = height < sigma_t;
            if !real {
                estimate += setup.majorant_transmittance_to_end(tentative.t, tentative.segment);
            }
            if R::ENABLED {
                // The walk ends at a real collision, so drawing its kind for the picture
                // changes no number the estimate uses.
                let kind = if real {
                    setup.real_event(tentative.t, sigma_t, rng)
                } else {
                    EventKind::Null
                };
                recorder.record(
                    Event::new(kind, tentative.t, lookups)
                        .tested(height, tentative.sigma_maj, sigma_t)
                        .weighted(1.0, estimate),
                );
            }
            if real {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        if end == WalkEnd::Stopped {
            return WalkResult {
                estimate,
                sample: None,
                tentative,
                lookups,
                capped: false,
            };
        }
        finish_transmittance(medium.length(), estimate, tentative, lookups, end, recorder)
    }

    const SPECTRAL: bool = true;

    /// Through every channel at once, the walk goes on past a tentative collision with
    /// probability `q = min(1, max_λ |μn,λ|/μ̄)`, and each channel's weight is multiplied by
    /// `(μn,λ/μ̄)/q`: for a grey medium that is delta tracking, with every weight 1.
    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        let media = setup.channel_media();
        let mut weights = [1.0; CHANNELS];
        let mut estimate = [setup.majorant_transmittance_to_end(0.0, 0); CHANNELS];
        let mut lookups: u32 = 0;
        let (end, tentative) = setup.sample_t_maj(rng, |tentative, rng| {
            let sigma_t = sigma_t_rgb(media, tentative.t);
            lookups += 1;
            let null =
                sigma_t.map(|sigma_t| (tentative.sigma_maj - sigma_t) * tentative.inv_sigma_maj);
            let go_on = null
                .iter()
                .fold(0.0f64, |largest, null| largest.max(null.abs()))
                .min(1.0);
            let u = uniform(rng);
            let real = u >= go_on;
            if !real {
                for channel in 0..CHANNELS {
                    weights[channel] *= null[channel] / go_on;
                }
                let to_end = setup.majorant_transmittance_to_end(tentative.t, tentative.segment);
                let added = scaled(weights, to_end);
                for channel in 0..CHANNELS {
                    estimate[channel] += added[channel];
                }
            }
            if R::ENABLED {
                let kind = if real {
                    EventKind::Absorption
                } else {
                    EventKind::Null
                };
                recorder.record(spectral_weighted(
                    Event::new(kind, tentative.t, lookups)
                        .tested(u * tentative.sigma_maj, tentative.sigma_maj, mean(sigma_t))
                        .looked_up_rgb(sigma_t),
                    estimate,
                ));
            }
            if real {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        if end == WalkEnd::Stopped {
            return RgbWalk {
                estimate,
                samples: [None; CHANNELS],
                tentative,
                lookups,
                capped: false,
            };
        }
        finish_transmittance_spectral(setup.length(), estimate, tentative, lookups, end, recorder)
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        Expected {
            variance: None,
            ..delta_expected(setup, reference)
        }
    }
}

impl Tracker for NextFlightRatio {
    const INFO: MethodInfo = ratio_info(
        "next-flight-ratio",
        "next-flight over ratio tracking: T ≈ Σ w_i T_μ̄(t_i, L), w_i the ratio weights",
    )
    .titled("next-flight ratio tracking");

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_whole_ray(&Self::INFO, setup, setup.majorant_depth)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let medium = setup.medium();
        let mut weight = 1.0;
        let mut estimate = setup.majorant_transmittance_to_end(0.0, 0);
        let mut lookups: u32 = 0;
        let (end, tentative) = setup.sample_t_maj(rng, |tentative, _| {
            let sigma_t = medium.sigma_t(tentative.t);
            lookups += 1;
            weight *= 1.0 - sigma_t * tentative.inv_sigma_maj;
            estimate +=
                weight * setup.majorant_transmittance_to_end(tentative.t, tentative.segment);
            if R::ENABLED {
                recorder.record(
                    Event::new(EventKind::Null, tentative.t, lookups)
                        .looked_up(sigma_t, tentative.sigma_maj)
                        .weighted(weight, estimate),
                );
            }
            ControlFlow::Continue(())
        });
        finish_transmittance(medium.length(), estimate, tentative, lookups, end, recorder)
    }

    const SPECTRAL: bool = true;

    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        let media = setup.channel_media();
        let mut weights = [1.0; CHANNELS];
        let mut estimate = [setup.majorant_transmittance_to_end(0.0, 0); CHANNELS];
        let mut lookups: u32 = 0;
        let (end, tentative) = setup.sample_t_maj(rng, |tentative, _| {
            let sigma_t = sigma_t_rgb(media, tentative.t);
            lookups += 1;
            let to_end = setup.majorant_transmittance_to_end(tentative.t, tentative.segment);
            for channel in 0..CHANNELS {
                weights[channel] *= 1.0 - sigma_t[channel] * tentative.inv_sigma_maj;
                estimate[channel] += weights[channel] * to_end;
            }
            if R::ENABLED {
                recorder.record(spectral_weighted(
                    Event::new(EventKind::Null, tentative.t, lookups)
                        .looked_up(mean(sigma_t), tentative.sigma_maj)
                        .looked_up_rgb(sigma_t),
                    estimate,
                ));
            }
            ControlFlow::Continue(())
        });
        finish_transmittance_spectral(setup.length(), estimate, tentative, lookups, end, recorder)
    }

    fn expected(&self, setup: &Setup, _reference: &Reference) -> Expected {
        Expected {
            tentative: Some(setup.majorant_depth),
            lookups: Some(setup.majorant_depth),
            variance: None,
        }
    }
}
