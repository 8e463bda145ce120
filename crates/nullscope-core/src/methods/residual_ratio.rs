#![forbid(unsafe_code)]
//! Residual ratio tracking (docs/theory.md §5.3): `T = exp(−∫μc) · Π(1 − μr/μ̄r)`, ratio tracking
//! of the residual `μr = μt − μc` against its own majorant `μ̄r`.

use super::ratio::{check_cost, ratio_lanes, ratio_walk};
use super::{
    Expected, Family, MethodInfo, Reference, Residual, Setup, Tracker, WalkResult, WalkSink,
};
use crate::describe::{ESCAPE, EventSpec};
use crate::error::MethodError;
use crate::trace::{EventKind, Recorder};
use crate::walker::WalkRng;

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
        events: &[
            EventSpec::new(
                EventKind::Null,
                "tentative collision",
                "tentative collision of the residual μr = μt − μc",
            ),
            ESCAPE,
        ],
        weight_rule: Some("weight × (1 − (μt − μc)/μ̄r) with μ̄r"),
        options: &[],
    };

    type Data = Residual;

    fn check(setup: &Setup, residual: &Residual) -> Result<Vec<String>, MethodError> {
        check_cost(Self::INFO.name, residual.majorant.integral(), setup.cap)?;
        let mut warnings = super::common_check(&Self::INFO, setup)?;
        warnings.extend(residual.clamped_warning(setup));
        Ok(warnings)
    }

    #[inline]
    fn walk<R: Recorder>(
        setup: &Setup,
        residual: &Residual,
        rng: &mut WalkRng,
        recorder: &mut R,
    ) -> WalkResult {
        // Ratio tracking of `μt − μc` against the residual majorant, from the control's
        // transmittance.
        ratio_walk(
            &residual.majorant,
            residual.control.as_slice(),
            residual.control_transmittance,
            setup,
            rng,
            recorder,
        )
    }

    #[inline]
    fn run_batch(
        setup: &Setup,
        residual: &Residual,
        seed: u64,
        walks: std::ops::Range<u64>,
        sink: &mut impl WalkSink,
    ) -> bool {
        ratio_lanes(
            &residual.majorant,
            residual.control.as_slice(),
            residual.control_transmittance,
            setup,
            seed,
            walks,
            sink,
        )
    }

    fn expected(_setup: &Setup, residual: &Residual, reference: &Reference) -> Expected {
        let residual_depth = residual.majorant.integral();
        Expected {
            tentative: Some(residual_depth),
            lookups: Some(residual_depth),
            variance: reference
                .residual_second_moment_depth
                .map(|depth| (-depth).exp() - reference.transmittance * reference.transmittance),
        }
    }
}
