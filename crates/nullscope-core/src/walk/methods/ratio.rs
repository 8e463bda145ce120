#![forbid(unsafe_code)]
//! Ratio tracking (docs/theory.md §5.2): every tentative collision in `[0, L)` multiplies the
//! estimate by `1 − μt/μ̄`; it never stops early.

use std::ops::ControlFlow;

use super::info::MethodInfo;
use super::lanes::{self, LaneHandler};
use super::result::RgbWalk;
use super::result::{Expected, WalkResult, WalkSink, Walks};
use super::setup::{Setup, sigma_t_rgb};
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::media::majorant::PiecewiseConstant;
use crate::media::medium::SigmaT;
use crate::media::spectrum::{CHANNELS, Rgb, mean};
use crate::walk::describe::RATIO_EVENTS;
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, NoTrace, Recorder};
use crate::walk::walker::{Handler, Tentative, WalkEnd, WalkRng, walk_majorant};

/// Transmittance by ratio tracking.
#[derive(Clone, Copy, Debug, Default)]
pub struct Ratio;

impl Stateless for Ratio {}

/// What ratio tracking and next-flight ratio tracking show of themselves: they walk the
/// majorant and weigh every tentative collision by `1 − μt/μ̄`.
pub(super) const fn ratio_info(name: &'static str, summary: &'static str) -> MethodInfo {
    MethodInfo::transmittance(name, summary)
        .on_majorant()
        .with_weights()
        .with_events(RATIO_EVENTS)
        .with_weight_rule("weight × (1 − μt/μ̄) with μ̄")
}

/// The checks of an estimator that walks all of `[0, L)` against a majorant of optical depth
/// `depth`: refused when that many tentative collisions pass the cap, then the common checks.
pub(super) fn check_whole_ray(
    info: &MethodInfo,
    setup: &Setup,
    depth: f64,
) -> Result<Vec<String>, MethodError> {
    // A depth that is not a number (an overflowing ray) is refused too.
    let affordable = depth <= f64::from(setup.cap);
    if !affordable {
        return Err(MethodError::TooCostly {
            method: info.name,
            expected: depth,
            cap: u64::from(setup.cap),
        });
    }
    super::tracker::common_check(info, setup)
}

impl Tracker for Ratio {
    const INFO: MethodInfo = ratio_info(
        "ratio",
        "ratio tracking: T ≈ Π(1 - μt/μ̄) over all tentative collisions in [0, L)",
    )
    .titled("ratio tracking");

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_whole_ray(&Self::INFO, setup, setup.majorant_depth)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        ratio_walk(&setup.majorant, &NoControl, 1.0, setup, rng, recorder)
    }

    const SPECTRAL: bool = true;

    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        ratio_walk_rgb(&setup.majorant, &NoControl, 1.0, setup, rng, recorder)
    }

    #[inline]
    fn run_batch(&self, setup: &Setup, seed: u64, walks: Walks, sink: &mut impl WalkSink) -> bool {
        ratio_lanes(&setup.majorant, &NoControl, 1.0, setup, seed, walks, sink)
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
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
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    match setup.medium().linear_only() {
        Some(linear) => ratio_walk_with(majorant, control, start, setup, linear, rng, recorder),
        None => ratio_walk_with(
            majorant,
            control,
            start,
            setup,
            setup.medium(),
            rng,
            recorder,
        ),
    }
}

/// [`ratio_walk`] with `μt` looked up through `lookup` (a piecewise-linear medium's profile
/// itself, so that the loop holds no call).
#[inline(always)]
fn ratio_walk_with<R: Recorder, C: Control + ?Sized>(
    majorant: &PiecewiseConstant,
    control: &C,
    start: f64,
    setup: &Setup,
    lookup: &impl SigmaT,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let length = setup.length();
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

/// [`ratio_walk`] through every channel at once: one walk, one lookup of all channels per
/// tentative collision, and a running estimate per channel.
#[inline(always)]
pub(super) fn ratio_walk_rgb<R: Recorder, C: Control + ?Sized>(
    majorant: &PiecewiseConstant,
    control: &C,
    start: f64,
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> RgbWalk {
    let media = setup.channel_media();
    let length = setup.length();
    let mut estimate = [start; CHANNELS];
    let mut lookups: u32 = 0;
    let (end, tentative) = walk_majorant(
        majorant,
        0.0,
        length,
        rng,
        setup.cap,
        |tentative: Tentative, _: &mut WalkRng| {
            let sigma_t = sigma_t_rgb(media, tentative.t);
            lookups += 1;
            let sigma_c = control.in_segment(tentative.segment);
            for channel in 0..CHANNELS {
                estimate[channel] *= 1.0 - (sigma_t[channel] - sigma_c) * tentative.inv_sigma_maj;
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
        },
    );
    finish_transmittance_spectral(length, estimate, tentative, lookups, end, recorder)
}

/// `event` with the running estimate per channel as its weights.
#[inline(always)]
pub(super) fn spectral_weighted(event: Event, estimate: Rgb) -> Event {
    event
        .weighted(mean(estimate), mean(estimate))
        .weighted_rgb(estimate)
}

/// [`finish_transmittance`] with an estimate per channel.
#[inline(always)]
pub(super) fn finish_transmittance_spectral<R: Recorder>(
    length: f64,
    estimate: Rgb,
    tentative: u32,
    lookups: u32,
    end: WalkEnd,
    recorder: &mut R,
) -> RgbWalk {
    if R::ENABLED {
        recorder.record(spectral_weighted(
            Event::new(EventKind::Escape, length, lookups),
            estimate,
        ));
    }
    RgbWalk {
        estimate,
        samples: [None; CHANNELS],
        tentative,
        lookups,
        capped: end == WalkEnd::Capped,
    }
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
            self.recorder.record(
                Event::new(EventKind::Null, tentative.t, self.lookups)
                    .looked_up(sigma_t, tentative.sigma_maj)
                    .weighted(self.estimate, self.estimate),
            );
        }
        ControlFlow::Continue(())
    }
}

/// Walks `walks` of (residual) ratio tracking over `majorant` with traces off, in the lane
/// kernel ([`super::lanes`]), and hands each walk's result to `sink` as it ends (not in order).
/// Returns `false`, having run nothing, when the kernel cannot walk `majorant`. Under a constant
/// majorant each result is [`ratio_walk`]'s to the bit.
#[inline(always)]
pub(super) fn ratio_lanes<C: Control + ?Sized>(
    majorant: &PiecewiseConstant,
    control: &C,
    start: f64,
    setup: &Setup,
    seed: u64,
    walks: std::ops::Range<u64>,
    sink: &mut impl WalkSink,
) -> bool {
    let lane = RatioLane {
        control,
        start,
        length: setup.length(),
    };
    lanes::run_method(&lane, setup, majorant, seed, walks, sink)
}

/// (Residual) ratio tracking's step in the lane kernel ([`super::lanes`]): each tentative
/// collision multiplies the estimate by `1 − (μt − μc)/μ̄`, as [`RatioStep`] does.
struct RatioLane<'c, C: ?Sized> {
    /// `μc` per majorant segment (none for ratio tracking).
    control: &'c C,
    /// The estimate a walk starts from.
    start: f64,
    length: f64,
}

impl<C: Control + ?Sized> LaneHandler for RatioLane<'_, C> {
    type State = f64;

    const ENDS_IN_PLACE: bool = true;

    #[inline(always)]
    fn start(&self) -> f64 {
        self.start
    }

    #[inline(always)]
    fn tentative(
        &self,
        estimate: &mut f64,
        tentative: Tentative,
        sigma_t: f64,
        _: &mut WalkRng,
    ) -> bool {
        let sigma_r = sigma_t - self.control.in_segment(tentative.segment);
        *estimate *= 1.0 - sigma_r * tentative.inv_sigma_maj;
        false
    }

    #[inline(always)]
    fn finish(&self, estimate: &f64, end: WalkEnd, tentative: u32, _: &mut WalkRng) -> WalkResult {
        finish_transmittance(
            self.length,
            *estimate,
            tentative,
            tentative,
            end,
            &mut NoTrace,
        )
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
        recorder
            .record(Event::new(EventKind::Escape, length, lookups).weighted(estimate, estimate));
    }
    WalkResult {
        estimate,
        sample: None,
        tentative,
        lookups,
        capped: end == WalkEnd::Capped,
    }
}
