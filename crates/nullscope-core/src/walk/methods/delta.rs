#![forbid(unsafe_code)]
//! Delta (Woodcock) tracking (docs/theory.md §4.1): tentative collisions against `μ̄`, each real
//! with probability `μt/μ̄`. Needs a bounding majorant.

use std::ops::ControlFlow;

use super::info::MethodInfo;
use super::lanes::{self, LaneHandler};
use super::result::{Expected, FreePathSample, WalkResult, WalkSink, Walks};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::media::majorant::PiecewiseConstant;
use crate::media::medium::Medium;
use crate::walk::describe::FREE_PATH_EVENTS;
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{Tentative, WalkEnd, WalkRng, sample_t_maj, uniform};

/// Free-path sampling with null collisions.
#[derive(Clone, Copy, Debug, Default)]
pub struct Delta;

impl Stateless for Delta {}

/// A real collision found by a walk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Collision {
    /// Where.
    pub t: f64,
    /// `μt` there.
    pub sigma_t: f64,
    /// Its height in the rejection picture, if a uniform number decided it.
    pub height: Option<f64>,
    /// The majorant there (0 for the control collision of decomposition tracking).
    pub sigma_maj: f64,
    /// The probability that it scatters, when the tracker knows it without a lookup (the
    /// winning component's albedo for overlapping volumes); `None` asks the medium.
    pub scattering_probability: Option<f64>,
    /// The component whose own walk found it (overlapping volumes), which its event names.
    pub component: Option<u32>,
}

/// The outcome of a delta-tracking walk over `[0, t_end)`.
pub(super) struct DeltaOutcome {
    /// The real collision, if one came before `t_end`.
    pub collision: Option<Collision>,
    /// Tentative collisions, the real one included.
    pub tentative: u32,
    /// Lookups of `μt`.
    pub lookups: u32,
    /// Whether the cap stopped it.
    pub capped: bool,
}

/// [`delta_walk`] of a grey setup's medium against its majorant over the whole ray.
#[inline(always)]
pub(super) fn delta_walk_of<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> DeltaOutcome {
    delta_walk(
        setup.medium(),
        &setup.majorant,
        setup.length(),
        setup.cap,
        None,
        rng,
        recorder,
    )
}

/// Delta tracking of `medium` against `majorant` up to `t_end`; null events are tagged
/// `component`. The real collision is not recorded here: the caller classifies it.
#[inline(always)]
pub(super) fn delta_walk<R: Recorder>(
    medium: &Medium,
    majorant: &PiecewiseConstant,
    t_end: f64,
    cap: u32,
    component: Option<u32>,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> DeltaOutcome {
    let mut lookups: u32 = 0;
    let mut collision = None;
    let (end, tentative) = sample_t_maj(majorant, 0.0, t_end, rng, cap, |tentative, rng| {
        let sigma_t = medium.sigma_t(tentative.t);
        lookups += 1;
        let u = uniform(rng);
        let height = u * tentative.sigma_maj;
        if height < sigma_t {
            collision = Some(Collision {
                scattering_probability: None,
                t: tentative.t,
                sigma_t,
                height: Some(height),
                sigma_maj: tentative.sigma_maj,
                component,
            });
            return ControlFlow::Break(());
        }
        if R::ENABLED {
            recorder.record(
                Event::new(EventKind::Null, tentative.t, lookups)
                    .tested(height, tentative.sigma_maj, sigma_t)
                    .in_component(component),
            );
        }
        ControlFlow::Continue(())
    });
    DeltaOutcome {
        collision,
        tentative,
        lookups,
        capped: end == WalkEnd::Capped,
    }
}

/// Classifies the real collision (or the escape) that ended a free-path walk, records it, and
/// builds the walk's result.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn finish_free_path<R: Recorder>(
    setup: &Setup,
    collision: Option<Collision>,
    weight: f64,
    tentative: u32,
    lookups: u32,
    capped: bool,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let length = setup.length();
    let (distance, event) = match collision {
        Some(collision) => {
            let kind = match collision.scattering_probability {
                Some(probability) => {
                    if uniform(rng) < probability {
                        EventKind::Scattering
                    } else {
                        EventKind::Absorption
                    }
                }
                None => setup.real_event(collision.t, collision.sigma_t, rng),
            };
            (collision.t, kind)
        }
        None => (length, EventKind::Escape),
    };
    let estimate = if event == EventKind::Escape && !capped {
        weight
    } else {
        0.0
    };
    if R::ENABLED {
        let mut record = Event::new(event, distance, lookups).weighted(weight, estimate);
        if let Some(collision) = collision {
            record = record
                .looked_up(collision.sigma_t, collision.sigma_maj)
                .at_height(collision.height)
                .in_component(collision.component);
        }
        recorder.record(record);
    }
    WalkResult {
        estimate,
        sample: Some(FreePathSample {
            distance,
            weight,
            event,
        }),
        tentative,
        lookups,
        capped,
    }
}

impl Tracker for Delta {
    const INFO: MethodInfo = MethodInfo::free_path(
        "delta",
        "delta (Woodcock) tracking: real with probability μt/μ̄ (needs a bounding majorant)",
    )
    .titled("delta tracking")
    .needing_bound()
    .on_majorant()
    .with_events(FREE_PATH_EVENTS);

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let outcome = delta_walk_of(setup, rng, recorder);
        finish_free_path(
            setup,
            outcome.collision,
            1.0,
            outcome.tentative,
            outcome.lookups,
            outcome.capped,
            rng,
            recorder,
        )
    }

    #[inline]
    fn run_batch(&self, setup: &Setup, seed: u64, walks: Walks, sink: &mut impl WalkSink) -> bool {
        lanes::run_method(
            &DeltaLane { setup },
            setup,
            &setup.majorant,
            seed,
            walks,
            sink,
        )
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        delta_expected(setup, reference)
    }
}

/// Delta tracking's decision in the lane kernel ([`super::lanes`]): at each tentative collision,
/// real when `u μ̄ < μt`, as [`delta_walk`] decides.
struct DeltaLane<'a> {
    setup: &'a Setup,
}

/// The last tentative collision of a free-path walk in the lane kernel: its place and `μt`
/// there, kept whatever the outcome (it is the real collision only if the walk stopped there).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LastTentative {
    pub t: f64,
    pub sigma_t: f64,
}

impl LaneHandler for DeltaLane<'_> {
    type State = LastTentative;

    #[inline(always)]
    fn start(&self) -> LastTentative {
        LastTentative::default()
    }

    #[inline(always)]
    fn tentative(
        &self,
        last: &mut LastTentative,
        tentative: Tentative,
        sigma_t: f64,
        rng: &mut WalkRng,
    ) -> bool {
        let t = tentative.t;
        let height = uniform(rng) * tentative.sigma_maj;
        // Kept whatever the outcome: it is the real collision only if the walk stops here.
        *last = LastTentative { t, sigma_t };
        height < sigma_t
    }

    #[inline(always)]
    fn finish(
        &self,
        last: &LastTentative,
        end: WalkEnd,
        tentative: u32,
        rng: &mut WalkRng,
    ) -> WalkResult {
        finish_free_path_lane(self.setup, end, *last, 1.0, tentative, rng)
    }
}

/// [`finish_free_path`] with traces off, for the lane kernel, written without a branch on how
/// the walk ended: a walk that stopped at its `last` tentative collision scatters or is absorbed
/// there, one that escaped or was capped ends at `L`. The draw that tells scattering from
/// absorption is made either way: after an escape it is never seen, as the lane's generator is
/// seeded again for its next walk. The result is [`finish_free_path`]'s to the bit.
#[inline(always)]
pub(super) fn finish_free_path_lane(
    setup: &Setup,
    end: WalkEnd,
    last: LastTentative,
    weight: f64,
    tentative: u32,
    rng: &mut WalkRng,
) -> WalkResult {
    let LastTentative { t, sigma_t } = last;
    let stopped = end == WalkEnd::Stopped;
    let capped = end == WalkEnd::Capped;
    let scatters = uniform(rng) < setup.medium().scattering_probability(t, sigma_t);
    let real = if scatters {
        EventKind::Scattering
    } else {
        EventKind::Absorption
    };
    let event = if stopped { real } else { EventKind::Escape };
    let distance = if stopped { t } else { setup.length() };
    let escaped = !stopped && !capped;
    WalkResult {
        estimate: if escaped { weight } else { 0.0 },
        sample: Some(FreePathSample {
            distance,
            weight,
            event,
        }),
        tentative,
        lookups: tentative,
        capped,
    }
}

/// Delta tracking's closed forms: `∫μ̄T` tentative collisions and lookups, variance `T(1 − T)`
/// (docs/theory.md §4.1). They hold only where the majorant bounds `μt`: elsewhere the walk
/// follows `min(μt, μ̄)`, and there are none.
pub(super) fn delta_expected(setup: &Setup, reference: &Reference) -> Expected {
    if !setup.diagnostics.bound.bounding {
        return Expected::default();
    }
    let transmittance = reference.transmittance;
    Expected {
        tentative: Some(reference.majorant_times_transmittance),
        lookups: Some(reference.majorant_times_transmittance),
        variance: Some(transmittance * (1.0 - transmittance)),
    }
}
