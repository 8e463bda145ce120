#![forbid(unsafe_code)]
//! Analytic inversion of the CDF in a homogeneous medium (docs/theory.md §2.1):
//! `t = −ln(1 − u) / μt`.

use super::info::MethodInfo;
use super::result::{Expected, FreePathSample, WalkResult};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{ABSORPTION, ESCAPE, SCATTERING};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkRng, unit_exponential};

/// Closed-form free-path sampling; homogeneous media only.
#[derive(Clone, Copy, Debug, Default)]
pub struct Analytic;

impl Stateless for Analytic {}

impl Tracker for Analytic {
    const INFO: MethodInfo = MethodInfo::free_path(
        "analytic",
        "free path by analytic inversion, t = -ln(1-u)/μt (homogeneous media only)",
    )
    .titled("analytic sampling")
    .with_events(&[ABSORPTION, SCATTERING, ESCAPE]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        match setup.medium().homogeneous_value() {
            Some(_) => Ok(Vec::new()),
            None => Err(MethodError::NotApplicable {
                method: Self::INFO.name,
                requirement: "needs a homogeneous medium (only homogeneous components); use \
                              regular, delta or another tracker for this one"
                    .into(),
            }),
        }
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let length = setup.length();
        let sigma_t = setup.medium().homogeneous_value().unwrap_or(0.0);
        let t = if sigma_t > 0.0 {
            unit_exponential(rng) / sigma_t
        } else {
            f64::INFINITY
        };
        let (distance, event) = if t < length {
            (t, setup.real_event(t, sigma_t, rng))
        } else {
            (length, EventKind::Escape)
        };
        let escaped = event == EventKind::Escape;
        if R::ENABLED {
            recorder.record(
                Event::new(event, distance, 0)
                    .looked_up(sigma_t, 0.0)
                    .at_height(Some(sigma_t))
                    .weighted(1.0, f64::from(u8::from(escaped))),
            );
        }
        WalkResult {
            estimate: f64::from(u8::from(escaped)),
            sample: Some(FreePathSample {
                distance,
                weight: 1.0,
                event,
            }),
            tentative: u32::from(!escaped),
            lookups: 0,
            capped: false,
        }
    }

    fn expected(&self, _setup: &Setup, reference: &Reference) -> Expected {
        let transmittance = reference.transmittance;
        Expected {
            tentative: Some(1.0 - transmittance),
            lookups: Some(0.0),
            variance: Some(transmittance * (1.0 - transmittance)),
        }
    }
}
