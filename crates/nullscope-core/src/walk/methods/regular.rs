#![forbid(unsafe_code)]
//! Regular tracking: add up the optical depth piece by piece of a piecewise-linear (or cubic)
//! medium until it passes `−ln(1 − u)`, then solve exactly inside the last piece
//! (docs/theory.md §2.2).

use super::info::MethodInfo;
use super::result::{Expected, FreePathSample, WalkResult};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::media::cubic::CubicPiece;
use crate::media::profile::LinearSegment;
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
        let length = setup.length();
        match setup.medium().cubic_profile() {
            Some(cubic) => walk_pieces(setup, cubic.pieces(), cubic.eval(length), rng, recorder),
            None => {
                let profile = setup.medium().linear_part();
                walk_pieces(
                    setup,
                    profile.segments(),
                    profile.eval(length),
                    rng,
                    recorder,
                )
            }
        }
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

/// A piece of a profile that regular tracking walks: linear, or cubic (a ray through a grid).
trait Piece {
    /// Where it starts and ends.
    fn span(&self) -> (f64, f64);
    /// Its whole optical depth.
    fn optical_depth(&self) -> f64;
    /// The distance from its start at which its optical depth reaches `r`, if it does.
    fn solve_depth(&self, r: f64) -> Option<f64>;
    /// `μt` at `t` inside it.
    fn value(&self, t: f64) -> f64;
    /// `μt` just left of its end.
    fn end_value(&self) -> f64;
}

impl Piece for LinearSegment {
    #[inline(always)]
    fn span(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    #[inline(always)]
    fn optical_depth(&self) -> f64 {
        LinearSegment::optical_depth(self)
    }
    #[inline(always)]
    fn solve_depth(&self, r: f64) -> Option<f64> {
        LinearSegment::solve_depth(self, r)
    }
    #[inline(always)]
    fn value(&self, t: f64) -> f64 {
        self.eval(t)
    }
    #[inline(always)]
    fn end_value(&self) -> f64 {
        self.mu1
    }
}

impl Piece for CubicPiece {
    #[inline(always)]
    fn span(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    #[inline(always)]
    fn optical_depth(&self) -> f64 {
        CubicPiece::optical_depth(self)
    }
    #[inline(always)]
    fn solve_depth(&self, r: f64) -> Option<f64> {
        CubicPiece::solve_depth(self, r)
    }
    /// Never below 0, as `CubicProfile::eval`.
    #[inline(always)]
    fn value(&self, t: f64) -> f64 {
        self.eval(t).max(0.0)
    }
    #[inline(always)]
    fn end_value(&self) -> f64 {
        self.eval(self.t1).max(0.0)
    }
}

/// Regular tracking over `pieces`: add up their optical depths until the drawn depth is passed,
/// then solve inside the last piece; `escape_value` is `μt(L)`, where an escape is drawn.
#[inline(always)]
fn walk_pieces<P: Piece, R: Recorder>(
    setup: &Setup,
    pieces: &[P],
    escape_value: f64,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> WalkResult {
    let mut remaining = unit_exponential(rng);
    let mut lookups: u32 = 0;
    for piece in pieces {
        lookups = lookups.saturating_add(1);
        let depth = piece.optical_depth();
        let (t0, t1) = piece.span();
        if depth > remaining
            && let Some(s) = piece.solve_depth(remaining)
        {
            let t = t0 + s;
            return analog_collision(setup, t, piece.value(t), lookups, rng, recorder);
        }
        remaining -= depth;
        if R::ENABLED {
            recorder.record(analog_event(
                t1,
                piece.end_value(),
                EventKind::Step,
                lookups,
            ));
        }
    }
    analog_escape(setup.length(), escape_value, lookups, recorder)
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
