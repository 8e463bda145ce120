#![forbid(unsafe_code)]
//! Weighted delta tracking (docs/theory.md §4.2) with the probabilities `Pr = |μt| / (|μt| + |μn|)`.
//! Unbiased for any positive majorant, bounding or not; with a bounding one it is delta tracking.

use std::ops::ControlFlow;

use super::delta::{
    Collision, LastTentative, delta_expected, finish_free_path, finish_free_path_lane,
};
use super::info::MethodInfo;
use super::lanes::{self, LaneHandler};
use super::result::{Expected, WalkResult, WalkSink, Walks};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::walk::describe::{Decision, FREE_PATH_EVENTS};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{Tentative, WalkEnd, WalkRng, uniform};

/// Free-path sampling with weights, for any positive majorant.
#[derive(Clone, Copy, Debug, Default)]
pub struct WeightedDelta;

impl Stateless for WeightedDelta {}

impl Tracker for WeightedDelta {
    const INFO: MethodInfo = MethodInfo::free_path(
        "weighted-delta",
        "weighted delta tracking, Pr = μt/(μt+|μn|): unbiased under any positive majorant",
    )
    .titled("weighted delta tracking")
    .on_majorant()
    .with_weights()
    .with_events(FREE_PATH_EVENTS)
    .with_decision(Decision {
        height: "u·(μt+|μn|)",
        against: "μt",
        update: Some("w × (μt+|μn|)/μ̄"),
        update_null: Some("w × sign(μn)·(μt+|μn|)/μ̄, negative where μ̄ < μt"),
        untested: None,
    });

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let walk = weighted_delta_walk(setup, rng, recorder);
        finish_free_path(
            setup,
            walk.collision,
            walk.weight,
            walk.tentative,
            walk.lookups,
            walk.end == WalkEnd::Capped,
            rng,
            recorder,
        )
    }

    #[inline]
    fn run_batch(&self, setup: &Setup, seed: u64, walks: Walks, sink: &mut impl WalkSink) -> bool {
        let lane = WeightedDeltaLane { setup };
        lanes::run_method(&lane, setup, &setup.majorant, seed, walks, sink)
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        // With a bounding majorant, weighted delta tracking is delta tracking with weights 1.
        delta_expected(setup, reference)
    }
}

/// Weighted delta tracking's decision and weights in the lane kernel ([`super::lanes`]), as
/// [`weighted_delta_walk`]'s.
struct WeightedDeltaLane<'a> {
    setup: &'a Setup,
}

/// A walk of [`WeightedDeltaLane`]: its weight, and its last tentative collision.
#[derive(Clone, Copy, Debug)]
struct WeightedLast {
    weight: f64,
    last: LastTentative,
}

impl LaneHandler for WeightedDeltaLane<'_> {
    type State = WeightedLast;

    #[inline(always)]
    fn start(&self) -> WeightedLast {
        WeightedLast {
            weight: 1.0,
            last: LastTentative::default(),
        }
    }

    #[inline(always)]
    fn tentative(
        &self,
        walk: &mut WeightedLast,
        tentative: Tentative,
        sigma_t: f64,
        rng: &mut WalkRng,
    ) -> bool {
        let (t, sigma_maj) = (tentative.t, tentative.sigma_maj);
        let sigma_n = sigma_maj - sigma_t;
        let total = sigma_t.abs() + sigma_n.abs();
        let factor = total / sigma_maj;
        let height = uniform(rng) * total;
        let real = height < sigma_t.abs();
        // The weight takes the sign of the branch taken; the collision is kept whatever the
        // outcome.
        let sign = if real { sigma_t } else { sigma_n };
        walk.weight *= factor.copysign(sign);
        walk.last = LastTentative { t, sigma_t };
        real
    }

    #[inline(always)]
    fn finish(
        &self,
        walk: &WeightedLast,
        end: WalkEnd,
        tentative: u32,
        rng: &mut WalkRng,
    ) -> WalkResult {
        finish_free_path_lane(self.setup, end, walk.last, walk.weight, tentative, rng)
    }
}

/// Where a weighted delta-tracking walk ended, with its weight.
pub(super) struct WeightedWalk {
    /// The real collision, if one came before `L`.
    pub collision: Option<Collision>,
    /// The weight, the real collision's update included.
    pub weight: f64,
    /// Tentative collisions.
    pub tentative: u32,
    /// Lookups of `μt`.
    pub lookups: u32,
    /// How the walk ended.
    pub end: WalkEnd,
}

/// One walk of weighted delta tracking over `[0, L)`, its null collisions recorded; the real
/// collision is the caller's to record.
#[inline(always)]
pub(super) fn weighted_delta_walk<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WeightedWalk {
    let medium = setup.medium();
    let mut weight = 1.0;
    let mut lookups: u32 = 0;
    let mut collision = None;
    let (end, tentative) = setup.sample_t_maj(rng, |tentative, rng| {
        let sigma_maj = tentative.sigma_maj;
        let sigma_t = medium.sigma_t(tentative.t);
        lookups += 1;
        let sigma_n = sigma_maj - sigma_t;
        let total = sigma_t.abs() + sigma_n.abs();
        // Both updates have magnitude (|μt| + |μn|)/μ̄: 1 wherever μ̄ bounds μt.
        let factor = total / sigma_maj;
        let height = uniform(rng) * total;
        if height < sigma_t.abs() {
            weight *= factor.copysign(sigma_t);
            collision = Some(Collision {
                scattering_probability: None,
                component: None,
                t: tentative.t,
                sigma_t,
                height: Some(height),
                sigma_maj,
            });
            return ControlFlow::Break(());
        }
        weight *= factor.copysign(sigma_n);
        if R::ENABLED {
            recorder.record(
                Event::new(EventKind::Null, tentative.t, lookups)
                    .tested(height, sigma_maj, sigma_t)
                    .weighted(weight, 0.0),
            );
        }
        ControlFlow::Continue(())
    });
    WeightedWalk {
        collision,
        weight,
        tentative,
        lookups,
        end,
    }
}
