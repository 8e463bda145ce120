#![forbid(unsafe_code)]
//! Regular tracking: add up the optical depth piece by piece of a piecewise-linear (or cubic)
//! medium until it passes `−ln(1 − u)`, then solve exactly inside the last piece
//! (docs/theory.md §2.2).

use super::info::MethodInfo;
use super::result::{Expected, FreePathSample, WalkResult};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::media::cubic::CubicProfile;
use crate::walk::describe::{ABSORPTION, ESCAPE, EventSpec, SCATTERING};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkRng, unit_exponential};

/// Exact free-path sampling by walking the pieces of a piecewise-linear medium.
#[derive(Clone, Copy, Debug, Default)]
pub struct Regular;

impl Stateless for Regular {}

impl Tracker for Regular {
    const INFO: MethodInfo = MethodInfo::free_path(
        "regular",
        "free path by regular tracking, piece by piece of the profile (μt linear on each piece)",
    )
    .titled("regular tracking")
    .with_events(&[
        EventSpec::new(
            EventKind::Step,
            "piece boundary (where μt changes formula)",
            "crossed a piece boundary: the piece's optical depth is added",
        ),
        ABSORPTION,
        SCATTERING,
        ESCAPE,
    ]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        if setup.medium().is_exact() {
            Ok(Vec::new())
        } else {
            Err(MethodError::NotApplicable {
                method: Self::INFO.name,
                requirement: "needs a sum of homogeneous, piecewise-linear and piecewise-cubic \
                              components; this medium has an expression (use delta or \
                              ray-marching)"
                    .into(),
            })
        }
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        if let Some(cubic) = setup.medium().cubic_profile() {
            return walk_cubic(setup, cubic, rng, recorder);
        }
        let profile = setup.medium().linear_part();
        let mut remaining = unit_exponential(rng);
        let mut lookups: u32 = 0;
        for segment in profile.segments() {
            lookups += 1;
            let depth = segment.optical_depth();
            if depth > remaining
                && let Some(s) = segment.solve_depth(remaining)
            {
                let t = segment.t0 + s;
                return analog_collision(setup, t, segment.eval(t), lookups, rng, recorder);
            }
            remaining -= depth;
            if R::ENABLED {
                recorder.record(analog_event(
                    segment.t1,
                    segment.mu1,
                    EventKind::Step,
                    lookups,
                ));
            }
        }
        let length = setup.length();
        analog_escape(length, profile.eval(length), lookups, recorder)
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        // Piece i is read whenever the free path reaches its start: probability T(t0_i).
        let medium = setup.medium();
        let reached = |t0: f64| (-medium.optical_depth_to(t0)).exp();
        let lookups = match medium.cubic_profile() {
            Some(cubic) => cubic.pieces().iter().map(|piece| reached(piece.t0)).sum(),
            None => medium
                .linear_part()
                .segments()
                .iter()
                .map(|segment| reached(segment.t0))
                .sum(),
        };
        let transmittance = reference.transmittance;
        Expected {
            tentative: Some(1.0 - transmittance),
            lookups: Some(lookups),
            variance: Some(transmittance * (1.0 - transmittance)),
        }
    }
}

/// Regular tracking piece by piece of a piecewise-cubic medium (a ray through a grid): each
/// piece's optical depth is a quartic, solved for the free path where it reaches the drawn depth.
fn walk_cubic<R: Recorder>(
    setup: &Setup,
    profile: &CubicProfile,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let mut remaining = unit_exponential(rng);
    let mut lookups: u32 = 0;
    for piece in profile.pieces() {
        lookups = lookups.saturating_add(1);
        let depth = piece.optical_depth();
        if depth > remaining
            && let Some(s) = piece.solve_depth(remaining)
        {
            let t = piece.t0 + s;
            return analog_collision(setup, t, profile.eval(t), lookups, rng, recorder);
        }
        remaining -= depth;
        if R::ENABLED {
            recorder.record(analog_event(
                piece.t1,
                profile.eval(piece.t1),
                EventKind::Step,
                lookups,
            ));
        }
    }
    let length = setup.length();
    analog_escape(length, profile.eval(length), lookups, recorder)
}

/// An event of an analog method, drawn on the `μt` curve.
pub(super) fn analog_event(t: f64, sigma_t: f64, kind: EventKind, lookups: u32) -> Event {
    Event::new(kind, t, lookups)
        .looked_up(sigma_t, 0.0)
        .at_height(Some(sigma_t))
}

/// The real collision that ends an analog walk at `t`, where `μt = sigma_t`: its kind drawn,
/// recorded, and the walk's result.
#[inline(always)]
pub(super) fn analog_collision<R: Recorder>(
    setup: &Setup,
    t: f64,
    sigma_t: f64,
    lookups: u32,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let event = setup.real_event(t, sigma_t, rng);
    if R::ENABLED {
        recorder.record(analog_event(t, sigma_t, event, lookups));
    }
    WalkResult {
        estimate: 0.0,
        sample: Some(FreePathSample {
            distance: t,
            weight: 1.0,
            event,
        }),
        tentative: 1,
        lookups,
        capped: false,
    }
}

/// The escape at `length` that ends an analog walk, drawn at height `sigma_t`.
#[inline(always)]
pub(super) fn analog_escape<R: Recorder>(
    length: f64,
    sigma_t: f64,
    lookups: u32,
    recorder: &mut R,
) -> WalkResult {
    if R::ENABLED {
        recorder
            .record(analog_event(length, sigma_t, EventKind::Escape, lookups).weighted(1.0, 1.0));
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
