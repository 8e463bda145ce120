//! Residual ratio tracking (Novák et al. 2014): `T = exp(−∫μc) · Π(1 − μr/μ̄r)`, ratio tracking of
//! the residual `μr = μt − μc` against its own majorant `μ̄r`.

use std::ops::ControlFlow;

use super::ratio::{check_cost, finish_transmittance};
use super::{Expected, Family, MethodInfo, Reference, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::medium::SigmaT;
use crate::tracking::trace::{Event, EventKind, Recorder};
use crate::tracking::walker::{WalkRng, sample_t_maj};

/// Transmittance by residual ratio tracking.
pub struct ResidualRatio;

impl Tracker for ResidualRatio {
    const INFO: MethodInfo = MethodInfo {
        name: "residual-ratio",
        summary: "residual ratio tracking: T ≈ exp(-∫μc) Π(1 - μr/μ̄r) with control μc",
        family: Family::Transmittance,
        needs_bound: false,
        uses_control: true,
        uses_majorant: true,
        weighted: true,
        biased: false,
    };

    fn check(setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_cost(
            Self::INFO.name,
            setup.residual_majorant.integral(),
            setup.cap,
        )?;
        super::common_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        match setup.medium.linear_only() {
            Some(linear) => walk_with(setup, linear, rng, recorder),
            None => walk_with(setup, &setup.medium, rng, recorder),
        }
    }

    fn expected(setup: &Setup, reference: &Reference) -> Expected {
        let residual_depth = setup.residual_majorant.integral();
        Expected {
            tentative: Some(residual_depth),
            lookups: Some(residual_depth),
            variance: reference
                .residual_second_moment_depth
                .map(|depth| (-depth).exp() - reference.transmittance * reference.transmittance),
        }
    }
}

/// One walk of residual ratio tracking, with `μt` looked up through `lookup`.
#[inline(always)]
fn walk_with<R: Recorder>(
    setup: &Setup,
    lookup: &impl SigmaT,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let medium = &setup.medium;
    let residual_control = &setup.residual_control;
    let mut estimate = (-setup.control_depth).exp();
    let mut lookups: u32 = 0;
    let (end, tentative) = sample_t_maj(
        &setup.residual_majorant,
        0.0,
        medium.length(),
        rng,
        setup.cap,
        |tentative, _| {
            let sigma_t = lookup.sigma_t(tentative.t);
            lookups += 1;
            let sigma_r = sigma_t - residual_control[tentative.segment];
            estimate *= 1.0 - sigma_r / tentative.sigma_maj;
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
