#![forbid(unsafe_code)]
//! What the light methods share: their events, the check that a scene has a light, the score
//! at a real collision, and the walks toward a distance `y` (ratio tracking, free-path sampling
//! and equiangular sampling of `y`).

use std::ops::ControlFlow;

use crate::error::MethodError;
use crate::media::light::Light;
use crate::media::medium::Medium;
use crate::walk::describe::{EventSpec, NULL};
use crate::walk::methods::delta::delta_walk_of;
use crate::walk::methods::info::MethodInfo;
use crate::walk::methods::result::WalkResult;
use crate::walk::methods::setup::Setup;
use crate::walk::methods::tracker::common_check;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkEnd, WalkRng, uniform, walk_majorant};

/// The distance at which a walk scores the light.
pub(super) const LIGHT_SAMPLE: EventSpec = EventSpec::new(
    EventKind::LightSample,
    "y: the distance along the ray scored toward the light",
    "the light's contribution scored at y",
);

/// The events of free-path sampling toward the light: null collisions, then the score at the
/// real collision.
pub(super) const FREE_PATH_LIGHT_EVENTS: &[EventSpec] = &[NULL, LIGHT_SAMPLE];

/// The events of an estimator that draws `y` and estimates `T(y)` by ratio tracking.
pub(super) const RATIO_LIGHT_EVENTS: &[EventSpec] = &[RATIO_TO_Y, LIGHT_SAMPLE];

/// A tentative collision of the ratio tracking that estimates `T(y)` toward the scored `y`.
const RATIO_TO_Y: EventSpec = EventSpec::new(
    EventKind::Null,
    "tentative collision of the ratio tracking of T(y), the transmittance from 0 to y",
    "tentative collision of the ratio tracking that estimates T(y), the transmittance from the \
     ray's start to y",
);

/// The checks of every light method: a light, a grey medium, then the common checks.
pub(super) fn light_check(info: &MethodInfo, setup: &Setup) -> Result<Vec<String>, MethodError> {
    if setup.light.is_none() {
        return Err(MethodError::NotApplicable {
            method: info.name,
            requirement:
                "needs a point light in the scene: \"light\": {\"at\": t_l, \"distance\": \
                          D} (the preset point-light has one)"
                    .into(),
        });
    }
    if setup.is_chromatic() {
        return Err(MethodError::NotApplicable {
            method: info.name,
            requirement: "estimates single scattering in a grey medium, and this scene is \
                          chromatic (docs/theory.md §7 gives the per-channel form)"
                .into(),
        });
    }
    let mut warnings = common_check(info, setup)?;
    if setup.medium().albedo() == &crate::media::medium::Albedo::Constant(0.0) {
        warnings.push("the albedo is 0: nothing scatters, so L_ss = 0".into());
    }
    Ok(warnings)
}

/// The light of a checked setup.
#[inline(always)]
pub(super) fn light_of(setup: &Setup) -> Option<&Light> {
    setup.light.as_ref()
}

/// `μs(t)` from `μt(t)`.
#[inline(always)]
pub(super) fn sigma_s(medium: &Medium, t: f64, sigma_t: f64) -> f64 {
    medium.scattering_probability(t, sigma_t) * sigma_t
}

/// The last event of a light walk: the score at `y`.
#[inline(always)]
pub(super) fn record_score<R: Recorder>(
    recorder: &mut R,
    y: f64,
    lookups: u32,
    sigma_t: f64,
    sigma_maj: f64,
    weight: f64,
    score: f64,
) {
    if R::ENABLED {
        recorder.record(
            Event::new(EventKind::LightSample, y, lookups)
                .looked_up(sigma_t, sigma_maj)
                .weighted(weight, score),
        );
    }
}

/// A walk that scored nothing (escape, or no light).
#[inline(always)]
pub(super) fn no_score(tentative: u32, lookups: u32, capped: bool) -> WalkResult {
    WalkResult {
        estimate: 0.0,
        sample: None,
        tentative,
        lookups,
        capped,
    }
}

/// Ratio tracking of `T(y)` over `[0, y)`: the estimate, tentative collisions, lookups and how
/// the walk ended. Each tentative collision is recorded with the running estimate.
#[inline(always)]
pub(super) fn ratio_to<R: Recorder>(
    setup: &Setup,
    y: f64,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> (f64, u32, u32, WalkEnd) {
    let medium = setup.medium();
    let mut estimate = 1.0;
    let mut lookups: u32 = 0;
    let (end, tentative) = walk_majorant(
        &setup.majorant,
        0.0,
        y,
        rng,
        setup.cap,
        |tentative: crate::walk::walker::Tentative, _: &mut WalkRng| {
            let sigma_t = medium.sigma_t(tentative.t);
            lookups += 1;
            estimate *= 1.0 - sigma_t * tentative.inv_sigma_maj;
            if R::ENABLED {
                recorder.record(
                    Event::new(EventKind::Null, tentative.t, lookups)
                        .looked_up(sigma_t, tentative.sigma_maj)
                        .weighted(estimate, 0.0),
                );
            }
            ControlFlow::Continue(())
        },
    );
    (estimate, tentative, lookups, end)
}

/// Free-path sampling toward the light: delta tracking to the real collision at `y`, scoring
/// `factor(y, μt(y)) · (μs/μt)(y) · f(y)`; an escape scores 0.
#[inline(always)]
pub(super) fn free_path_toward<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
    factor: impl FnOnce(f64, f64) -> f64,
) -> WalkResult {
    let outcome = delta_walk_of(setup, rng, recorder);
    let (Some(collision), Some(light)) = (outcome.collision, light_of(setup)) else {
        return no_score(outcome.tentative, outcome.lookups, outcome.capped);
    };
    let y = collision.t;
    let weight = factor(y, collision.sigma_t);
    let score = weight
        * setup.medium().scattering_probability(y, collision.sigma_t)
        * light.radiance_factor(y);
    record_score(
        recorder,
        y,
        outcome.lookups,
        collision.sigma_t,
        collision.sigma_maj,
        weight,
        score,
    );
    WalkResult {
        estimate: score,
        sample: None,
        tentative: outcome.tentative,
        lookups: outcome.lookups,
        capped: outcome.capped,
    }
}

/// Equiangular sampling toward the light: `y` from the equiangular pdf `p` on `[0, L]`, `T(y)`
/// by ratio tracking, scoring `T̂(y) · factor(y, μt(y), p(y)) · μs(y) · f(y)`.
#[inline(always)]
pub(super) fn equiangular_toward<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
    factor: impl FnOnce(f64, f64, f64) -> f64,
) -> WalkResult {
    let Some(light) = light_of(setup) else {
        return no_score(0, 0, false);
    };
    let pdf = light.equiangular(0.0, setup.length());
    let y = pdf.sample(uniform(rng));
    let (transmittance, tentative, lookups, end) = ratio_to(setup, y, rng, recorder);
    let sigma_t = setup.medium().sigma_t(y);
    let lookups = lookups + 1;
    let weight = transmittance * factor(y, sigma_t, pdf.pdf(y));
    let score = weight * sigma_s(setup.medium(), y, sigma_t) * light.radiance_factor(y);
    record_score(
        recorder,
        y,
        lookups,
        sigma_t,
        setup.majorant.eval(y),
        weight,
        score,
    );
    WalkResult {
        estimate: score,
        sample: None,
        tentative,
        lookups,
        capped: end == WalkEnd::Capped,
    }
}
