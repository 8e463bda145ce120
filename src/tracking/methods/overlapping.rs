//! Overlapping volumes: an independent delta-tracking free path in each component, each against a
//! tight grid fitted to that component alone; the shortest wins.

use super::delta::{Collision, delta_walk, finish_free_path};
use super::{Family, MethodInfo, Setup, Tracker, WalkResult};
use crate::tracking::error::MethodError;
use crate::tracking::trace::{Event, EventKind, Recorder};
use crate::tracking::walker::WalkRng;

/// Free-path sampling of a sum of components, one free path each.
pub struct Overlapping;

impl Tracker for Overlapping {
    const INFO: MethodInfo = MethodInfo {
        name: "overlapping",
        summary: "overlapping volumes: one delta-tracked free path per component, the shortest wins",
        family: Family::FreePath,
        needs_bound: true,
        uses_control: false,
        uses_majorant: false,
        weighted: false,
        biased: false,
    };

    fn check(setup: &Setup) -> Result<Vec<String>, MethodError> {
        let mut warnings = Vec::new();
        for (index, component) in setup.components.iter().enumerate() {
            if !component.bound.bounding {
                if !setup.allow_bias {
                    return Err(MethodError::NotBounding {
                        method: Self::INFO.name,
                        what: format!("component {index}'s own grid majorant"),
                        intervals: component.bound.intervals_text(),
                        deficit: component.bound.largest_deficit,
                    });
                }
                warnings.push(format!(
                    "component {index}'s majorant does not bound on {}: overlapping is biased here",
                    component.bound.intervals_text()
                ));
            }
            if !component.majorant.fit_guaranteed {
                warnings.push(format!(
                    "component {index}'s grid was fitted to sampled maxima: bounding is not \
                     guaranteed"
                ));
            }
        }
        Ok(warnings)
    }

    #[inline]
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let length = setup.medium.length();
        let mut best: Option<(usize, Collision)> = None;
        let mut tentative: u32 = 0;
        let mut lookups: u32 = 0;
        let mut capped = false;
        for (index, component) in setup.components.iter().enumerate() {
            // Only a collision before the best so far can win: walk no further than it.
            let t_end = best.map_or(length, |(_, collision)| collision.t);
            let outcome = delta_walk(
                &component.medium,
                &component.majorant.function,
                t_end,
                setup.cap,
                Some(index as u32),
                rng,
                recorder,
            );
            tentative += outcome.tentative;
            lookups += outcome.lookups;
            capped |= outcome.capped;
            if let Some(collision) = outcome.collision {
                if R::ENABLED {
                    recorder.record(Event {
                        t: collision.t,
                        height: collision.height,
                        sigma_maj: collision.sigma_maj,
                        sigma_t: Some(collision.sigma_t),
                        kind: EventKind::Candidate,
                        weight: 1.0,
                        estimate: 0.0,
                        lookups,
                        component: Some(index as u32),
                    });
                }
                best = Some((index, collision));
            }
        }
        // The winner's kind is drawn with its own component's albedo: no lookup of the others.
        let collision = best.map(|(index, collision)| Collision {
            scattering_probability: Some(setup.medium.component_albedo(index)),
            ..collision
        });
        finish_free_path(
            setup, collision, 1.0, tentative, lookups, capped, rng, recorder,
        )
    }
}
