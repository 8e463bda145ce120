#![forbid(unsafe_code)]
//! Residual ratio tracking (docs/theory.md §5.3): `T = exp(−∫μc) · Π(1 − μr/μ̄r)`, ratio tracking
//! of the residual `μr = μt − μc` against its own majorant `μ̄r`.

use super::control::Residual;
use super::info::MethodInfo;
use super::ratio::{check_whole_ray, ratio_lanes, ratio_walk, ratio_walk_rgb};
use super::result::RgbWalk;
use super::result::{Expected, WalkResult, WalkSink, Walks};
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{ESCAPE, EventSpec};
use crate::walk::exact::Reference;
use crate::walk::trace::{EventKind, Recorder};
use crate::walk::walker::WalkRng;

/// Transmittance by residual ratio tracking.
#[derive(Clone, Debug)]
pub struct ResidualRatio {
    /// The residual `μr = μt − μc` under its own majorant.
    residual: Residual,
}

impl Prepare for ResidualRatio {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self {
            residual: Residual::new(setup),
        })
    }
}

impl Tracker for ResidualRatio {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "residual-ratio",
        "residual ratio tracking: T ≈ exp(-∫μc) Π(1 - μr/μ̄r) with control μc",
    )
    .titled("residual ratio tracking")
    .on_majorant()
    .with_control()
    .with_weights()
    .with_events(&[
        EventSpec::new(
            EventKind::Null,
            "tentative collision",
            "tentative collision of the residual μr = μt − μc",
        ),
        ESCAPE,
    ])
    .with_weight_rule("weight × (1 − (μt − μc)/μ̄r) with μ̄r");

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        let depth = self.residual.majorant.integral();
        let mut warnings = check_whole_ray(&Self::INFO, setup, depth)?;
        warnings.extend(self.residual.clamped_warning(setup));
        Ok(warnings)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        // Ratio tracking of `μt − μc` against the residual majorant, from the control's
        // transmittance.
        ratio_walk(
            &self.residual.majorant,
            self.residual.control.as_slice(),
            self.residual.control_transmittance,
            setup,
            rng,
            recorder,
        )
    }

    const SPECTRAL: bool = true;

    #[inline]
    fn walk_rgb<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        ratio_walk_rgb(
            &self.residual.majorant,
            self.residual.control.as_slice(),
            self.residual.control_transmittance,
            setup,
            rng,
            recorder,
        )
    }

    #[inline]
    fn run_batch(&self, setup: &Setup, seed: u64, walks: Walks, sink: &mut impl WalkSink) -> bool {
        ratio_lanes(
            &self.residual.majorant,
            self.residual.control.as_slice(),
            self.residual.control_transmittance,
            setup,
            seed,
            walks,
            sink,
        )
    }

    fn expected(&self, _setup: &Setup, reference: &Reference) -> Expected {
        let residual_depth = self.residual.majorant.integral();
        Expected {
            tentative: Some(residual_depth),
            lookups: Some(residual_depth),
            variance: reference
                .residual_second_moment_depth
                .map(|depth| (-depth).exp() - reference.transmittance * reference.transmittance),
        }
    }
}
