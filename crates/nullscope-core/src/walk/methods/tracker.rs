#![forbid(unsafe_code)]
//! The traits a method implements ([`Tracker`], made by [`Prepare`]) and the checks every method on a
//! majorant shares ([`common_check`]).

use super::info::MethodInfo;
use super::result::RgbWalk;
use super::result::{Expected, WalkResult, WalkSink, Walks};
use super::setup::Setup;
use crate::error::MethodError;
use crate::walk::exact::Reference;
use crate::walk::trace::Recorder;
use crate::walk::walker::WalkRng;

/// How a method is made on a setup. Its type holds what it prepares once per setup and that no
/// other method needs (the residual majorant, the components' own grids, the marching step);
/// [`Prepared`](super::Prepared) keeps it beside the shared setup.
pub trait Prepare: Sized {
    /// Prepares it on `setup`; an error says which setting or part of the scene is wrong.
    fn prepare(setup: &Setup) -> Result<Self, MethodError>;
}

/// A method that prepares nothing of its own: a unit type, made by `Default`.
pub trait Stateless: Default {}

impl<T: Stateless> Prepare for T {
    fn prepare(_setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self::default())
    }
}

/// A method: a small handler over the walker.
pub trait Tracker: Prepare + Send + Sync + std::fmt::Debug {
    /// What the registry shows of it.
    const INFO: MethodInfo;

    /// Whether it can run on `setup`: `Ok` with warnings, or an error that says why not.
    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        common_check(&Self::INFO, setup)
    }

    /// Whether one walk carries every channel of a chromatic medium ([`Tracker::walk_rgb`]).
    /// A method that does not runs once per channel there, on each channel's setup.
    const SPECTRAL: bool = false;

    /// One walk.
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult;

    /// One walk that carries every channel of `setup`'s medium (docs/theory.md §4.4). Methods
    /// with [`Tracker::SPECTRAL`] implement it; the default, for a grey setup, is the grey walk
    /// in every channel.
    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        self.walk(setup, rng, recorder).broadcast()
    }

    /// Runs `walks` (walk `i` seeded by `(seed, i)`) with traces off in a batched kernel of its
    /// own, handing each walk's result, the same to the bit as [`Tracker::walk`]'s, to
    /// `sink` in any order. Returns `false`, having run nothing, when it has no such kernel.
    #[inline]
    fn run_batch(
        &self,
        _setup: &Setup,
        _seed: u64,
        _walks: Walks,
        _sink: &mut impl WalkSink,
    ) -> bool {
        false
    }

    /// Its expected cost and variance, where closed forms exist.
    fn expected(&self, _setup: &Setup, _reference: &Reference) -> Expected {
        Expected::default()
    }

    /// What it chose for itself on this setup, in one line, where a setting leaves the choice to
    /// it (unbiased ray marching's comb size from the control, the terms a power series always
    /// takes): shown beside its settings.
    fn prepared_note(&self, _setup: &Setup) -> Option<String> {
        None
    }

    /// The exact value its estimate converges to on this setup, where that is not the exact
    /// answer (ray marching's marched transmittance); `None` for an unbiased method.
    fn converges_to(&self, _setup: &Setup) -> Option<f64> {
        None
    }
}

/// The checks shared by all methods that walk the majorant: bounding, empty cells, sampled fits.
pub fn common_check(info: &MethodInfo, setup: &Setup) -> Result<Vec<String>, MethodError> {
    let mut warnings = Vec::new();
    let bound = &setup.diagnostics.bound;
    if info.uses_majorant && !bound.bounding {
        if info.needs_bound {
            if !setup.allow_bias {
                return Err(MethodError::NotBounding {
                    method: info.name,
                    what: "the majorant".into(),
                    intervals: bound.intervals_text(),
                    deficit: bound.largest_deficit,
                });
            }
            warnings.push(format!(
                "majorant does not bound on {}: {} is biased here",
                bound.intervals_text(),
                info.name
            ));
        } else {
            warnings.push(format!(
                "majorant does not bound on {}: {} stays unbiased, with more variance",
                bound.intervals_text(),
                info.name
            ));
        }
    }
    if info.uses_majorant && !setup.diagnostics.empty_cells.is_empty() {
        warnings.push(format!(
            "majorant is zero on {} cell(s) where μt > 0: no collision can be sampled there, so \
             every estimate is biased",
            setup.diagnostics.empty_cells.len()
        ));
    }
    if info.uses_majorant && !setup.diagnostics.fit_guaranteed {
        warnings.push(
            "the grid majorant was fitted to sampled maxima of an expression: bounding is not \
             guaranteed"
                .into(),
        );
    }
    Ok(warnings)
}
