//! Residual ratio tracking (Novák et al. 2014): `T = exp(−∫μc) · Π(1 − μr/μ̄r)`, ratio tracking of
//! the residual `μr = μt − μc` against its own majorant `μ̄r`.

use std::ops::ControlFlow;

use super::ratio::{check_cost, finish_transmittance};
use super::{Expected, Family, MethodInfo, Reference, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::medium::SigmaT;
use crate::tracking::trace::{Event, EventKind, Recorder};
use crate::tracking::walker::{Handler, Tentative, WalkRng, walk_majorant};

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
    let length = setup.medium.length();
    let mut step = ResidualStep {
        lookup,
        residual_control: &setup.residual_control,
        recorder,
        estimate: setup.control_transmittance,
        lookups: 0,
    };
    let (end, tentative) = walk_majorant(
        &setup.residual_majorant,
        0.0,
        length,
        rng,
        setup.cap,
        &mut step,
    );
    let ResidualStep {
        estimate,
        lookups,
        recorder,
        ..
    } = step;
    finish_transmittance(length, estimate, tentative, lookups, end, recorder)
}

/// The handler of residual ratio tracking: each tentative collision multiplies the estimate by
/// `1 − μr/μ̄r`.
struct ResidualStep<'a, L, R> {
    lookup: &'a L,
    residual_control: &'a [f64],
    recorder: &'a mut R,
    estimate: f64,
    lookups: u32,
}

impl<L: SigmaT, R: Recorder> Handler for &mut ResidualStep<'_, L, R> {
    #[inline(always)]
    fn tentative(&mut self, tentative: Tentative, _: &mut WalkRng) -> ControlFlow<()> {
        let sigma_t = self.lookup.sigma_t(tentative.t);
        self.lookups += 1;
        let sigma_r = sigma_t - self.residual_control[tentative.segment];
        self.estimate *= 1.0 - sigma_r / tentative.sigma_maj;
        if R::ENABLED {
            self.recorder.record(Event {
                t: tentative.t,
                height: None,
                sigma_maj: tentative.sigma_maj,
                sigma_t: Some(sigma_t),
                kind: EventKind::Null,
                weight: self.estimate,
                estimate: self.estimate,
                lookups: self.lookups,
                component: None,
            });
        }
        ControlFlow::Continue(())
    }
}
