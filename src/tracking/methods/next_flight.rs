//! Next-flight estimators (Cramer 1978): at the start and at every vertex of the walk, add the
//! probability `T_μ̄(t, L)` of flying to the end through the combined medium with no tentative
//! collision at all.

use std::ops::ControlFlow;

use super::delta::delta_expected;
use super::ratio::{check_cost, finish_transmittance};
use super::{Expected, Family, MethodInfo, Reference, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::trace::{Event, EventKind, Recorder};
use crate::tracking::walker::{WalkEnd, WalkRng, sample_t_maj, uniform};

/// Next-flight estimation over a delta-tracking walk: `Σ T_μ̄(t_i, L)` over the start and each
/// null collision, until a real collision or the escape.
pub struct NextFlightDelta;

/// Next-flight estimation over a ratio-tracking walk: `Σ w_i T_μ̄(t_i, L)`.
pub struct NextFlightRatio;

impl Tracker for NextFlightDelta {
    const INFO: MethodInfo = MethodInfo {
        name: "next-flight-delta",
        summary: "next-flight over delta tracking: T ≈ Σ T_μ̄(t_i, L) at the start and each null collision",
        family: Family::Transmittance,
        needs_bound: true,
        uses_control: false,
        uses_majorant: true,
        weighted: false,
        biased: false,
    };

    #[inline]
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let medium = &setup.medium;
        let mut estimate = setup.majorant_transmittance_to_end(0.0, 0);
        let mut lookups: u32 = 0;
        let (end, tentative) = sample_t_maj(
            &setup.majorant,
            0.0,
            medium.length(),
            rng,
            setup.cap,
            |tentative, rng| {
                let sigma_t = medium.sigma_t(tentative.t);
                lookups += 1;
                let height = uniform(rng) * tentative.sigma_maj;
                let real = height < sigma_t;
                if !real {
                    estimate += setup.majorant_transmittance_to_end(tentative.t, tentative.segment);
                }
                if R::ENABLED {
                    recorder.record(Event {
                        t: tentative.t,
                        height: Some(height),
                        sigma_maj: tentative.sigma_maj,
                        sigma_t: Some(sigma_t),
                        // The walk ends at a real collision, so drawing its kind for the
                        // picture changes no number the estimate uses.
                        kind: if real {
                            setup.real_event(tentative.t, sigma_t, rng)
                        } else {
                            EventKind::Null
                        },
                        weight: 1.0,
                        estimate,
                        lookups,
                        component: None,
                    });
                }
                if real {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        );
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

    fn expected(_setup: &Setup, reference: &Reference) -> Expected {
        Expected {
            variance: None,
            ..delta_expected(reference)
        }
    }
}

impl Tracker for NextFlightRatio {
    const INFO: MethodInfo = MethodInfo {
        name: "next-flight-ratio",
        summary: "next-flight over ratio tracking: T ≈ Σ w_i T_μ̄(t_i, L), w_i the ratio weights",
        family: Family::Transmittance,
        needs_bound: false,
        uses_control: false,
        uses_majorant: true,
        weighted: true,
        biased: false,
    };

    fn check(setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_cost(Self::INFO.name, setup.majorant_depth, setup.cap)?;
        super::common_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let medium = &setup.medium;
        let mut weight = 1.0;
        let mut estimate = setup.majorant_transmittance_to_end(0.0, 0);
        let mut lookups: u32 = 0;
        let (end, tentative) = sample_t_maj(
            &setup.majorant,
            0.0,
            medium.length(),
            rng,
            setup.cap,
            |tentative, _| {
                let sigma_t = medium.sigma_t(tentative.t);
                lookups += 1;
                weight *= 1.0 - sigma_t * tentative.inv_sigma_maj;
                estimate +=
                    weight * setup.majorant_transmittance_to_end(tentative.t, tentative.segment);
                if R::ENABLED {
                    recorder.record(Event {
                        t: tentative.t,
                        height: None,
                        sigma_maj: tentative.sigma_maj,
                        sigma_t: Some(sigma_t),
                        kind: EventKind::Null,
                        weight,
                        estimate,
                        lookups,
                        component: None,
                    });
                }
                ControlFlow::Continue(())
            },
        );
        finish_transmittance(medium.length(), estimate, tentative, lookups, end, recorder)
    }

    fn expected(setup: &Setup, _reference: &Reference) -> Expected {
        Expected {
            tentative: Some(setup.majorant_depth),
            lookups: Some(setup.majorant_depth),
            variance: None,
        }
    }
}
