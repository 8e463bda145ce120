#![forbid(unsafe_code)]
//! Ray marching: fixed steps with midpoint quadrature of the optical depth, solved inside the last
//! step as if the extinction were constant there (docs/theory.md §2.3). Biased: features thinner
//! than the step are missed or smeared.

use super::info::MethodInfo;
use super::regular::{analog_collision, analog_escape, analog_event};
use super::result::WalkResult;
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{ABSORPTION, ESCAPE, EventSpec, OptionKind, OptionSpec, SCATTERING};
use crate::walk::trace::{EventKind, Recorder};
use crate::walk::walker::{WalkRng, unit_exponential};

/// Approximate free-path sampling with a fixed step.
#[derive(Clone, Copy, Debug)]
pub struct RayMarching {
    /// The step `h`.
    pub step: f64,
}

/// The marching step `h`.
pub const STEP: OptionSpec = OptionSpec {
    key: "step",
    label: "step h",
    help: "the ray-marching step h (default L/64)",
    kind: OptionKind::Distance {
        default_per_length: 1.0 / 64.0,
        slider_min: 1e-4,
    },
};

impl Prepare for RayMarching {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        let step = setup.setting(&STEP);
        STEP.check(step)?;
        Ok(Self { step })
    }
}

impl Tracker for RayMarching {
    const INFO: MethodInfo = MethodInfo::free_path(
        "ray-marching",
        "free path by fixed steps h with midpoint quadrature (biased; h is --step, default L/64)",
    )
    .biased_by_construction()
    .with_events(&[
        EventSpec::new(
            EventKind::Step,
            "march step h",
            "marched one step h: μt at its midpoint times h is added",
        ),
        ABSORPTION,
        SCATTERING,
        ESCAPE,
    ])
    .with_options(&[STEP]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        let steps = setup.length() / self.step;
        if steps > f64::from(setup.cap) {
            return Err(MethodError::TooCostly {
                method: Self::INFO.name,
                expected: steps,
                cap: u64::from(setup.cap),
            });
        }
        Ok(vec![format!(
            "ray marching is biased: features thinner than its step h = {:.4} are missed",
            self.step
        )])
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let length = setup.length();
        let step = self.step;
        let mut remaining = unit_exponential(rng);
        let mut lookups: u32 = 0;
        let mut step_index: u32 = 0;
        loop {
            let t0 = f64::from(step_index) * step;
            if t0 >= length {
                break;
            }
            let t1 = (t0 + step).min(length);
            let sigma_t = setup.medium().sigma_t(0.5 * (t0 + t1));
            lookups += 1;
            let depth = sigma_t * (t1 - t0);
            if depth > remaining {
                let t = t0 + remaining / sigma_t;
                return analog_collision(setup, t, sigma_t, lookups, rng, recorder);
            }
            remaining -= depth;
            if R::ENABLED {
                recorder.record(analog_event(t1, sigma_t, EventKind::Step, lookups));
            }
            step_index += 1;
        }
        analog_escape(length, 0.0, lookups, recorder)
    }
}
