#![forbid(unsafe_code)]
//! Decomposition tracking (docs/theory.md §4.3): `μt = μc + μr`. The control part gets an analytic
//! free path, the residual is delta-tracked against `μ̄r`, and the shorter of the two wins; control
//! collisions need no lookup.

use std::ops::ControlFlow;

use super::control::Residual;
use super::delta::{Collision, finish_free_path};
use super::info::MethodInfo;
use super::result::{Expected, WalkResult};
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::media::medium::Albedo;
use crate::walk::describe::{ABSORPTION, Decision, ESCAPE, EventSpec, SCATTERING};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkEnd, WalkRng, sample_t_maj, uniform, unit_exponential};

/// Free-path sampling with a control medium.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// The residual `μr = μt − μc` under its own majorant.
    residual: Residual,
}

impl Prepare for Decomposition {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self {
            residual: Residual::new(setup),
        })
    }
}

impl Tracker for Decomposition {
    const INFO: MethodInfo = MethodInfo::free_path(
        "decomposition",
        "decomposition tracking: analytic control μc + delta-tracked residual, the shorter wins",
    )
    .titled("decomposition tracking")
    .needing_bound()
    .on_majorant()
    .with_control()
    .with_decision(Decision {
        height: "μc + u·μ̄r",
        against: "μt",
        update: None,
        update_null: None,
        untested: Some("the control medium's collision tc came before the residual's"),
    })
    .with_events(&[
        EventSpec::new(
            EventKind::ControlSample,
            "control sample tc (free path in μc alone; its dashed line)",
            "control sample tc (the shorter of tc and the residual's collision wins)",
        ),
        EventSpec::new(
            EventKind::Null,
            "null",
            "tentative collision of the residual μr = μt − μc under μ̄r = μ̄ − μc",
        ),
        ABSORPTION,
        SCATTERING,
        ESCAPE,
    ]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        let mut warnings = super::tracker::common_check(&Self::INFO, setup)?;
        warnings.extend(self.residual.clamped_warning(setup));
        let check = &setup.control_check;
        if !check.bounding {
            if !setup.allow_bias {
                return Err(MethodError::NotBounding {
                    method: Self::INFO.name,
                    what: "the control (it must stay ≤ μt, so that μr ≥ 0)".into(),
                    intervals: check.intervals_text(),
                    deficit: check.largest_deficit,
                });
            }
            warnings.push(format!(
                "the control exceeds μt on {}: decomposition is biased here",
                check.intervals_text()
            ));
        }
        Ok(warnings)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let medium = setup.medium();
        let length = medium.length();
        let t_control = setup
            .control
            .invert_integral(unit_exponential(rng))
            .unwrap_or(f64::INFINITY);
        if R::ENABLED {
            let t = t_control.min(length);
            recorder.record(
                Event::new(EventKind::ControlSample, t, 0)
                    .at_height(Some(setup.control.eval(t)))
                    .beyond_end(t_control > length),
            );
        }
        let mut lookups: u32 = 0;
        let mut collision = None;
        let residual_control = &self.residual.control;
        let (end, mut tentative) = sample_t_maj(
            &self.residual.majorant,
            0.0,
            t_control.min(length),
            rng,
            setup.cap,
            |tentative, rng| {
                let sigma_t = medium.sigma_t(tentative.t);
                lookups += 1;
                let sigma_r = sigma_t - residual_control[tentative.segment];
                let height = uniform(rng) * tentative.sigma_maj;
                if height < sigma_r {
                    collision = Some(Collision {
                        scattering_probability: None,
                        component: None,
                        t: tentative.t,
                        sigma_t,
                        height: Some(height + residual_control[tentative.segment]),
                        sigma_maj: tentative.sigma_maj,
                    });
                    return ControlFlow::Break(());
                }
                if R::ENABLED {
                    // Drawn on top of the control band: the residual lives above μc.
                    recorder.record(Event::new(EventKind::Null, tentative.t, lookups).tested(
                        height + residual_control[tentative.segment],
                        tentative.sigma_maj,
                        sigma_t,
                    ));
                }
                ControlFlow::Continue(())
            },
        );
        if end == WalkEnd::Reached && t_control < length {
            // The control collision wins. Its kind needs μt only when albedo varies by component.
            let sigma_t = match medium.albedo() {
                Albedo::Constant(_) => 0.0,
                Albedo::PerComponent(_) => {
                    lookups += 1;
                    medium.sigma_t(t_control)
                }
            };
            tentative += 1;
            collision = Some(Collision {
                scattering_probability: None,
                component: None,
                t: t_control,
                sigma_t,
                height: Some(0.5 * setup.control.eval(t_control)),
                sigma_maj: 0.0,
            });
        }
        finish_free_path(
            setup,
            collision,
            1.0,
            tentative,
            lookups,
            end == WalkEnd::Capped,
            rng,
            recorder,
        )
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        if !setup.diagnostics.bound.bounding || !setup.control_check.bounding {
            return Expected::default();
        }
        let control_lookups = match setup.medium().albedo() {
            Albedo::Constant(_) => 0.0,
            Albedo::PerComponent(_) => reference.control_times_transmittance,
        };
        let transmittance = reference.transmittance;
        Expected {
            tentative: Some(
                reference.residual_majorant_times_transmittance
                    + reference.control_times_transmittance,
            ),
            lookups: Some(reference.residual_majorant_times_transmittance + control_lookups),
            variance: Some(transmittance * (1.0 - transmittance)),
        }
    }
}
