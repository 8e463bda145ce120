#![forbid(unsafe_code)]
//! Free-path sampling of `L_ss`: delta and weighted delta tracking, scoring `w (μs/μt) f` at the
//! real collision.

use super::common::*;
use crate::error::MethodError;
use crate::walk::methods::info::MethodInfo;
use crate::walk::methods::result::WalkResult;
use crate::walk::methods::setup::Setup;
use crate::walk::methods::tracker::Tracker;
use crate::walk::methods::weighted_delta::weighted_delta_walk;
use crate::walk::trace::Recorder;
use crate::walk::walker::{WalkEnd, WalkRng};

/// Free-path sampling by delta tracking: score `(μs/μt) f` at the real collision.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightDelta;

impl crate::walk::methods::tracker::Stateless for LightDelta {}

impl Tracker for LightDelta {
    const INFO: MethodInfo = MethodInfo::light(
        "light-delta",
        "single scattering by free-path sampling: delta tracking, scoring (μs/μt)·f at the real \
         collision (needs a bounding majorant)",
    )
    .titled("free paths toward a light")
    .needing_bound()
    .on_majorant()
    .with_events(FREE_PATH_LIGHT_EVENTS);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        free_path_toward(setup, rng, recorder, |_, _| 1.0)
    }
}

/// Free-path sampling by weighted delta tracking: score `w (μs/μt) f` at the real collision.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightWeightedDelta;

impl crate::walk::methods::tracker::Stateless for LightWeightedDelta {}

impl Tracker for LightWeightedDelta {
    const INFO: MethodInfo = MethodInfo::light(
        "light-weighted-delta",
        "single scattering by weighted delta tracking: score w·(μs/μt)·f at the real collision; \
         unbiased under any positive majorant",
    )
    .titled("weighted free paths toward a light")
    .on_majorant()
    .with_weights()
    .with_events(FREE_PATH_LIGHT_EVENTS);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let walk = weighted_delta_walk(setup, rng, recorder);
        let capped = walk.end == WalkEnd::Capped;
        let (Some(collision), Some(light)) = (walk.collision, light_of(setup)) else {
            return no_score(walk.tentative, walk.lookups, capped);
        };
        let t = collision.t;
        let score = walk.weight
            * setup.medium().scattering_probability(t, collision.sigma_t)
            * light.radiance_factor(t);
        record_score(
            recorder,
            t,
            walk.lookups,
            collision.sigma_t,
            collision.sigma_maj,
            walk.weight,
            score,
        );
        WalkResult {
            estimate: score,
            sample: None,
            tentative: walk.tentative,
            lookups: walk.lookups,
            capped,
        }
    }
}
