#![forbid(unsafe_code)]
//! Ray marching: fixed steps with midpoint quadrature of the optical depth, solved inside the last
//! step as if the extinction were constant there (docs/theory.md §2.3). Biased: features thinner
//! than the step are missed or smeared.

use super::info::MethodInfo;
use super::regular::{analog_collision, analog_escape, analog_event};
use super::result::{Expected, WalkResult};
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{ABSORPTION, ESCAPE, EventSpec, OptionKind, OptionSpec, SCATTERING};
use crate::walk::exact::Reference;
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
        "free path by fixed steps h with midpoint quadrature (biased; the step h is a setting, L/64 \
         by default)",
    )
    .titled("ray marching")
    .biased_by_construction()
    .with_events(&[
        EventSpec::new(
            EventKind::Step,
            "march step h",
            "marched one step h: μt at its midpoint times h is added to the optical depth (a collision once it passes −ln(1−u))",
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
        let (marched, exact) = self.escape_probabilities(setup);
        if (marched - exact).abs() <= 1e-9 * exact.max(f64::MIN_POSITIVE) {
            // A profile whose pieces the midpoints integrate exactly (linear between the steps'
            // edges): no bias to speak of here.
            return Ok(vec![format!(
                "ray marching is exact here: its midpoint rule integrates this profile exactly \
                 (step h = {:.4})",
                self.step
            )]);
        }
        Ok(vec![format!(
            "ray marching's T(L) is biased by {:+.2e} (marched − exact) here (step h = {:.4}): \
             features thinner than h are missed",
            marched - exact,
            self.step
        )])
    }

    fn prepared_note(&self, setup: &Setup) -> Option<String> {
        let (marched, exact) = self.escape_probabilities(setup);
        Some(format!(
            "its walks escape with probability exp(−Σ μt(midpoint)·h) = {marched:.6}, which is \
             what its estimate converges to; the exact T(L) is {exact:.6}"
        ))
    }

    fn converges_to(&self, setup: &Setup) -> Option<f64> {
        let (marched, exact) = self.escape_probabilities(setup);
        (marched != exact).then_some(marched)
    }

    fn expected(&self, setup: &Setup, _reference: &Reference) -> Expected {
        let depths = self.marched_depths(setup);
        let marched = (-depths.last().copied().unwrap_or(0.0)).exp();
        // Step k is looked up when the walk reaches its start: probability exp(−depth to it).
        let lookups = std::iter::once(0.0)
            .chain(depths.iter().copied())
            .take(depths.len())
            .map(|depth| (-depth).exp())
            .sum();
        Expected {
            tentative: Some(1.0 - marched),
            lookups: Some(lookups),
            variance: Some(marched * (1.0 - marched)),
        }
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

impl RayMarching {
    /// Its walks' escape probability, `exp(−Σ μt(midpoint)·h)` (they escape when the marched
    /// depth stays below an exponential draw), which is its mean, and the exact `T(L)`.
    fn escape_probabilities(&self, setup: &Setup) -> (f64, f64) {
        let marched = (-self.marched_depths(setup).last().copied().unwrap_or(0.0)).exp();
        let exact = (-setup.medium().optical_depth_to(setup.length())).exp();
        (marched, exact)
    }

    /// The marched optical depth at the end of each step: the running sum of `μt` at the step's
    /// midpoint times its length, as the walk adds it. Bounded by `check`'s cap on the steps.
    fn marched_depths(&self, setup: &Setup) -> Vec<f64> {
        let length = setup.length();
        let mut depths = Vec::new();
        let mut depth = 0.0;
        // The walk's own loop, step for step.
        for step_index in 0..setup.cap {
            let t0 = f64::from(step_index) * self.step;
            if t0 >= length {
                break;
            }
            let t1 = (t0 + self.step).min(length);
            depth += setup.medium().sigma_t(0.5 * (t0 + t1)) * (t1 - t0);
            depths.push(depth);
        }
        depths
    }
}
