#![forbid(unsafe_code)]
//! The zeroth order of unbiased ray marching (docs/theory.md §8.4): `T̂ = e^{X}` of one comb,
//! `X = −(L/M) Σ_{j<M} μt((u + j) L/M)`. `X` is an unbiased estimate of `−τ`, but the
//! exponential is convex, so `E[e^X] ≥ e^{−τ}`: this is the bias the correction combs remove,
//! shown beside them.

use super::info::MethodInfo;
use super::result::{Expected, WalkResult};
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use super::unbiased_ray_marching::{COMB_POINT, Comb, TUPLE};
use crate::error::MethodError;
use crate::walk::describe::EventSpec;
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::WalkRng;

/// The walk's end: its estimate, and its bias.
const ONE_COMB: EventSpec = EventSpec::new(
    EventKind::Escape,
    "escape at L",
    "escaped at L. Its estimate is e^X of its one comb: biased high, since e^x is convex \
     (Jensen); unbiased ray marching adds the combs that correct it",
);

/// Transmittance as the exponential of one comb's ray-marched optical depth (biased).
#[derive(Clone, Copy, Debug)]
pub struct MarchedExp {
    comb: Comb,
}

impl Prepare for MarchedExp {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self {
            comb: Comb::prepare(setup)?,
        })
    }
}

impl Tracker for MarchedExp {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "marched-exp",
        "T ≈ e^X of one comb's ray-marched depth X (biased upwards: E[e^X] ≥ e^E[X]; unbiased \
         ray marching's zeroth order)",
    )
    .titled("e^X of a marched depth")
    .starting(
        "The walk reads μt on one comb of M evenly spaced points, shifted by a uniform u: \
         X = −(L/M)·Σμt estimates −τ (τ = ∫μt), and its estimate is e^X.",
    )
    .with_control()
    .with_weights()
    .biased_by_construction()
    .with_events(&[COMB_POINT, ONE_COMB])
    .with_options(&[TUPLE]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        self.comb.check(&Self::INFO, setup)?;
        Ok(vec![format!(
            "marched-exp is biased: e^X of a ray-marched depth over-estimates T on average \
             (M = {} points per comb)",
            self.comb.points
        )])
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let mut lookups = 0;
        let estimate = self.comb.depth(setup, 0, &mut lookups, rng, recorder).exp();
        if R::ENABLED {
            recorder.record(
                Event::new(EventKind::Escape, setup.length(), lookups).weighted(estimate, estimate),
            );
        }
        WalkResult {
            estimate,
            sample: None,
            tentative: lookups,
            lookups,
            capped: false,
        }
    }

    fn prepared_note(&self, setup: &Setup) -> Option<String> {
        Some(self.comb.note(setup))
    }

    fn expected(&self, _setup: &Setup, _reference: &Reference) -> Expected {
        let lookups = f64::from(self.comb.points);
        Expected {
            tentative: Some(lookups),
            lookups: Some(lookups),
            variance: None,
        }
    }
}
