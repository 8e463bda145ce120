//! Ratio tracking (Cramer 1978; Novák et al. 2014): every tentative collision in `[0, L)`
//! multiplies the estimate by `1 − μt/μ̄`; it never stops early.

use std::ops::ControlFlow;

use super::{Expected, Family, MethodInfo, Reference, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::majorant::PiecewiseConstant;
use crate::tracking::medium::SigmaT;
use crate::tracking::trace::{Event, EventKind, Recorder};
use crate::tracking::walker::{Handler, Tentative, WalkEnd, WalkRng, walk_majorant};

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
        match setup.medium.linear_only() {
            Some(linear) => walk_with(setup, linear, rng, recorder),
            None => walk_with(setup, &setup.medium, rng, recorder),
        }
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

/// One walk of ratio tracking, with `μt` looked up through `lookup`.
#[inline(always)]
fn walk_with<R: Recorder>(
    setup: &Setup,
    lookup: &impl SigmaT,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    ratio_walk(
        &setup.majorant,
        &NoControl,
        1.0,
        setup,
        lookup,
        rng,
        recorder,
    )
}

/// What is taken from `μt` before the ratio: nothing for ratio tracking, the control `μc` of
/// each majorant segment for residual ratio tracking.
pub(super) trait Control {
    /// `μc` in majorant segment `segment`.
    fn in_segment(&self, segment: usize) -> f64;
}

/// No control: ratio tracking of `μt` itself.
pub(super) struct NoControl;

impl Control for NoControl {
    #[inline(always)]
    fn in_segment(&self, _: usize) -> f64 {
        0.0
    }
}

/// A control per segment of the majorant walked.
impl Control for [f64] {
    #[inline(always)]
    fn in_segment(&self, segment: usize) -> f64 {
        self[segment]
    }
}

/// One walk of (residual) ratio tracking over `majorant`, from the estimate `start`: each
/// tentative collision multiplies it by `1 − (μt − μc)/μ̄`.
#[inline(always)]
pub(super) fn ratio_walk<R: Recorder, C: Control + ?Sized>(
    majorant: &PiecewiseConstant,
    control: &C,
    start: f64,
    setup: &Setup,
    lookup: &impl SigmaT,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let length = setup.medium.length();
    let mut step = RatioStep {
        lookup,
        control,
        recorder,
        estimate: start,
        lookups: 0,
    };
    let (end, tentative) = walk_majorant(majorant, 0.0, length, rng, setup.cap, &mut step);
    let RatioStep {
        estimate,
        lookups,
        recorder,
        ..
    } = step;
    finish_transmittance(length, estimate, tentative, lookups, end, recorder)
}

/// The handler of (residual) ratio tracking: each tentative collision multiplies the estimate by
/// `1 − (μt − μc)/μ̄`.
struct RatioStep<'a, L, C: ?Sized, R> {
    lookup: &'a L,
    control: &'a C,
    recorder: &'a mut R,
    estimate: f64,
    lookups: u32,
}

impl<L: SigmaT, C: Control + ?Sized, R: Recorder> Handler for &mut RatioStep<'_, L, C, R> {
    const DRAWS_FROM_RNG: bool = false;

    #[inline(always)]
    fn tentative(&mut self, tentative: Tentative, _: &mut WalkRng) -> ControlFlow<()> {
        let sigma_t = self.lookup.sigma_t(tentative.t);
        self.lookups += 1;
        let sigma_r = sigma_t - self.control.in_segment(tentative.segment);
        self.estimate *= 1.0 - sigma_r * tentative.inv_sigma_maj;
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
