//! Ratio tracking (Cramer 1978; Novák et al. 2014): every tentative collision in `[0, L)`
//! multiplies the estimate by `1 − μt/μ̄`; it never stops early.

use std::ops::ControlFlow;

use super::{Expected, Family, MethodInfo, Reference, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::trace::{Event, EventKind, Recorder};
use crate::tracking::walker::{WalkEnd, WalkRng, sample_t_maj};

/// Transmittance by ratio tracking.
pub struct Ratio;

/// Refuses a walk whose expected length passes the cap.
pub(super) fn check_cost(name: &'static str, expected: f64, cap: u32) -> Result<(), MethodError> {
    if expected > f64::from(cap) {
        return Err(MethodError::TooCostly {
            method: name,
            expected,
            cap: u64::from(cap),
        });
    }
    Ok(())
}

impl Tracker for Ratio {
    const INFO: MethodInfo = MethodInfo {
        name: "ratio",
        summary: "ratio tracking: T ≈ Π(1 - μt/μ̄) over all tentative collisions in [0, L)",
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
        let mut estimate = 1.0;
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
                estimate *= 1.0 - sigma_t / tentative.sigma_maj;
                if R::ENABLED {
                    recorder.record(Event {
                        t: tentative.t,
                        height: None,
                        sigma_maj: tentative.sigma_maj,
                        sigma_t: Some(sigma_t),
                        kind: EventKind::Null,
                        weight: estimate,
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

    fn expected(setup: &Setup, reference: &Reference) -> Expected {
        let bounded_everywhere = setup.diagnostics.empty_cells.is_empty();
        Expected {
            tentative: Some(setup.majorant_depth),
            lookups: Some(setup.majorant_depth),
            variance: bounded_everywhere.then(|| {
                // E[X²] = exp(−∫(2μt − μt²/μ̄)) for a Poisson process of rate μ̄.
                (-reference.ratio_second_moment_depth).exp()
                    - reference.transmittance * reference.transmittance
            }),
        }
    }
}

/// Records the escape of a transmittance walk and builds its result.
#[inline(always)]
pub(super) fn finish_transmittance<R: Recorder>(
    length: f64,
    estimate: f64,
    tentative: u32,
    lookups: u32,
    end: WalkEnd,
    recorder: &mut R,
) -> WalkResult {
    if R::ENABLED {
        recorder.record(Event {
            t: length,
            height: None,
            sigma_maj: 0.0,
            sigma_t: None,
            kind: EventKind::Escape,
            weight: estimate,
            estimate,
            lookups,
            component: None,
        });
    }
    WalkResult {
        estimate,
        sample: None,
        tentative,
        lookups,
        capped: end == WalkEnd::Capped,
    }
}
