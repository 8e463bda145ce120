//! Ray marching: fixed steps with midpoint quadrature of the optical depth, solved inside the last
//! step as if the extinction were constant there. Biased: features thinner than the step are
//! missed or smeared.

use super::regular::analog_event;
use super::{Family, FreePathSample, MethodInfo, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::trace::{EventKind, Recorder};
use crate::tracking::walker::{WalkRng, unit_exponential};

/// Approximate free-path sampling with a fixed step.
pub struct RayMarching;

impl Tracker for RayMarching {
    const INFO: MethodInfo = MethodInfo {
        name: "ray-marching",
        summary: "free path by fixed steps with midpoint quadrature (biased; step --step, default L/64)",
        family: Family::FreePath,
        needs_bound: false,
        uses_control: false,
        uses_majorant: false,
        weighted: false,
        biased: true,
    };

    fn check(setup: &Setup) -> Result<Vec<String>, MethodError> {
        let steps = setup.medium.length() / setup.step;
        if steps > f64::from(setup.cap) {
            return Err(MethodError::TooCostly {
                method: Self::INFO.name,
                expected: steps,
                cap: u64::from(setup.cap),
            });
        }
        Ok(vec![format!(
            "ray marching is biased: features thinner than its step h = {:.4} are missed",
            setup.step
        )])
    }

    #[inline]
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let length = setup.medium.length();
        let step = setup.step;
        let mut remaining = unit_exponential(rng);
        let mut lookups: u32 = 0;
        let mut step_index: u32 = 0;
        loop {
            let t0 = f64::from(step_index) * step;
            if t0 >= length {
                break;
            }
            let t1 = (t0 + step).min(length);
            let sigma_t = setup.medium.sigma_t(0.5 * (t0 + t1));
            lookups += 1;
            let depth = sigma_t * (t1 - t0);
            if depth > remaining {
                let t = t0 + remaining / sigma_t;
                let event = setup.real_event(t, sigma_t, rng);
                if R::ENABLED {
                    recorder.record(analog_event(t, sigma_t, event, lookups));
                }
                return WalkResult {
                    estimate: 0.0,
                    sample: Some(FreePathSample {
                        distance: t,
                        weight: 1.0,
                        event,
                    }),
                    tentative: 1,
                    lookups,
                    capped: false,
                };
            }
            remaining -= depth;
            if R::ENABLED {
                recorder.record(analog_event(t1, sigma_t, EventKind::Step, lookups));
            }
            step_index += 1;
        }
        if R::ENABLED {
            let mut event = analog_event(length, 0.0, EventKind::Escape, lookups);
            event.estimate = 1.0;
            recorder.record(event);
        }
        WalkResult {
            estimate: 1.0,
            sample: Some(FreePathSample {
                distance: length,
                weight: 1.0,
                event: EventKind::Escape,
            }),
            tentative: 0,
            lookups,
            capped: false,
        }
    }
}
