//! Residual ratio tracking (Novák et al. 2014): `T = exp(−∫μc) · Π(1 − μr/μ̄r)`, ratio tracking of
//! the residual `μr = μt − μc` against its own majorant `μ̄r`.

use super::ratio::{check_cost, ratio_lanes, ratio_walk};
use super::{Expected, Family, MethodInfo, Reference, Setup, Tracker, WalkResult, WalkSink};
use crate::tracking::error::MethodError;
use crate::tracking::trace::Recorder;
use crate::tracking::walker::WalkRng;

/// Transmittance by residual ratio tracking.
pub struct ResidualRatio;

impl Tracker for ResidualRatio {
    const INFO: MethodInfo = MethodInfo {
        name: "residual-ratio",
        summary: "residual ratio tracking: T ≈ exp(-∫μc) Π(1 - μr/μ̄r) with control μc",
        family: Family::Transmittance,
        needs_bound: false,
        uses_control: true,
        uses_majorant: true,
        weighted: true,
        biased: false,
    };

    fn check(setup: &Setup) -> Result<Vec<String>, MethodError> {
        check_cost(
            Self::INFO.name,
            setup.residual_majorant.integral(),
            setup.cap,
        )?;
        super::common_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        // Ratio tracking of `μt − μc` against the residual majorant, from the control's
        // transmittance.
        ratio_walk(
            &setup.residual_majorant,
            setup.residual_control.as_slice(),
            setup.control_transmittance,
            setup,
            rng,
            recorder,
        )
    }

    #[inline]
    fn run_batch(
        setup: &Setup,
        seed: u64,
        walks: std::ops::Range<u64>,
        sink: &mut impl WalkSink,
    ) -> bool {
        ratio_lanes(
            &setup.residual_majorant,
            setup.residual_control.as_slice(),
            setup.control_transmittance,
            setup,
            seed,
            walks,
            sink,
        )
    }

    fn expected(setup: &Setup, reference: &Reference) -> Expected {
        let residual_depth = setup.residual_majorant.integral();
        Expected {
            tentative: Some(residual_depth),
            lookups: Some(residual_depth),
            variance: reference
                .residual_second_moment_depth
                .map(|depth| (-depth).exp() - reference.transmittance * reference.transmittance),
        }
    }
}
