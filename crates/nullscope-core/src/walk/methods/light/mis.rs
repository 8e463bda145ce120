#![forbid(unsafe_code)]
//! One-sample MIS of free-path and equiangular sampling of `L_ss`.

use super::common::*;
use crate::error::MethodError;
use crate::walk::describe::{OptionKind, OptionSpec, WEIGHTED};
use crate::walk::methods::info::MethodInfo;
use crate::walk::methods::result::WalkResult;
use crate::walk::methods::setup::Setup;
use crate::walk::methods::tracker::{Prepare, Tracker};
use crate::walk::trace::Recorder;
use crate::walk::walker::{WalkRng, uniform};

/// The MIS heuristic of [`LightMis`].
pub const HEURISTIC: OptionSpec = OptionSpec {
    key: "heuristic",
    label: "MIS heuristic",
    help: "how light-mis weighs its two techniques: balance (p_k / Σp) or power (p_k² / Σp²)",
    kind: OptionKind::Choice {
        default: 0,
        choices: &["balance", "power"],
    },
};

/// One-sample MIS of free-path (delta tracking) and equiangular sampling.
#[derive(Clone, Copy, Debug)]
pub struct LightMis {
    power: bool,
}

impl Prepare for LightMis {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self {
            power: HEURISTIC.choice_name(setup.setting(&HEURISTIC)) == Some("power"),
        })
    }
}

impl LightMis {
    /// The weight of the technique of density `mine` against the other's `other`.
    #[inline(always)]
    fn weight(&self, mine: f64, other: f64) -> f64 {
        let (mine, other) = if self.power {
            (mine * mine, other * other)
        } else {
            (mine, other)
        };
        if mine + other > 0.0 {
            mine / (mine + other)
        } else {
            0.0
        }
    }
}

impl Tracker for LightMis {
    const INFO: MethodInfo = MethodInfo::light(
        "light-mis",
        "single scattering by one-sample MIS: free path or equiangular, each with probability ½, \
         weighted by the balance (or power) heuristic of their densities (needs a bounding \
         majorant)",
    )
    .titled("MIS toward a light")
    .needing_bound()
    .on_majorant()
    .with_weights()
    .with_events(&[WEIGHTED, LIGHT_SAMPLE])
    .with_options(&[HEURISTIC]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let Some(light) = light_of(setup) else {
            return no_score(0, 0, false);
        };
        let medium = setup.medium();
        let equiangular = light.equiangular(0.0, medium.length());
        // The free-path density μt T at y, exact in one dimension (a renderer would estimate it).
        let free_path_pdf = |y: f64, sigma_t: f64| sigma_t * (-medium.optical_depth_to(y)).exp();
        // Each technique is picked with probability ½: its weight is 2 × its MIS weight.
        if uniform(rng) < 0.5 {
            free_path_toward(setup, rng, recorder, |y, sigma_t| {
                2.0 * self.weight(free_path_pdf(y, sigma_t), equiangular.pdf(y))
            })
        } else {
            equiangular_toward(setup, rng, recorder, |y, sigma_t, pdf| {
                2.0 * self.weight(pdf, free_path_pdf(y, sigma_t)) / pdf
            })
        }
    }
}
