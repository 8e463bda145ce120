#![forbid(unsafe_code)]
//! Equiangular sampling of `L_ss`, with `T(y)` by ratio tracking.

use super::common::*;
use crate::error::MethodError;
use crate::walk::methods::info::MethodInfo;
use crate::walk::methods::result::WalkResult;
use crate::walk::methods::setup::Setup;
use crate::walk::methods::tracker::Tracker;
use crate::walk::trace::Recorder;
use crate::walk::walker::WalkRng;

/// Equiangular sampling (Kulla and Fajardo 2012): `y` from `p(y) ∝ 1/(D² + (y − t_l)²)`, `T(y)`
/// by ratio tracking, score `T̂(y) μs(y) f(y) / p(y)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Equiangular;

impl crate::walk::methods::tracker::Stateless for Equiangular {}

impl Tracker for Equiangular {
    const INFO: MethodInfo = MethodInfo::light(
        "equiangular",
        "single scattering by equiangular sampling: y with p(y) proportional to 1/r², T(y) by ratio \
         tracking, score T_est(y)·μs(y)·f(y)/p(y)",
    )
    .titled("equiangular sampling")
    .on_majorant()
    .with_weights()
    .with_events(RATIO_LIGHT_EVENTS)
    .with_weight_rule("T_est × (1 − μt/μ̄) with μ̄");

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        equiangular_toward(setup, rng, recorder, |_, _, pdf| 1.0 / pdf)
    }
}
