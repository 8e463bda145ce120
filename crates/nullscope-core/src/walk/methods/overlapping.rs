#![forbid(unsafe_code)]
//! Overlapping volumes: an independent delta-tracking free path in each component, each against a
//! tight grid fitted to that component alone; the shortest wins (docs/theory.md §4.5).

use super::delta::{Collision, delta_walk, finish_free_path};
use super::info::MethodInfo;
use super::result::WalkResult;
use super::setup::Setup;
use super::tracker::{Prepare, Tracker};
use crate::error::MethodError;
use crate::media::majorant::{BoundCheck, DEFAULT_GRID_CELLS, MAX_CELLS, Majorant, check_bound};
use crate::media::medium::Medium;
use crate::walk::describe::{ABSORPTION, ESCAPE, EventSpec, OptionKind, OptionSpec, SCATTERING};
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::WalkRng;

/// Free-path sampling of a sum of components, one free path each.
#[derive(Clone, Debug)]
pub struct Overlapping {
    /// Every component with its own tight majorant.
    pub components: Vec<ComponentSetup>,
}

/// Cells of each component's own tight grid.
pub const COMPONENT_CELLS: OptionSpec = OptionSpec {
    key: "component-cells",
    label: "cells per component",
    help: "cells of each component's own tight grid majorant",
    kind: OptionKind::Count {
        default: DEFAULT_GRID_CELLS as u32,
        min: 1,
        max: MAX_CELLS as u32,
    },
};

/// One component of an overlapping medium, with its own tight majorant.
#[derive(Clone, Debug)]
pub struct ComponentSetup {
    /// The component alone.
    pub medium: Medium,
    /// Its tight grid majorant.
    pub majorant: Majorant,
    /// Where that majorant fails to bound it (only possible for sampled fits).
    pub bound: BoundCheck,
}

impl Prepare for Overlapping {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        let cells = setup.setting(&COMPONENT_CELLS);
        COMPONENT_CELLS.check(cells)?;
        let medium = setup.medium();
        let components = (0..medium.components().len())
            .map(|index| {
                let component = medium.component_medium(index);
                let majorant = Majorant::fit(&component, cells as usize, 1.0);
                let bound = check_bound(&component, &majorant.function, false);
                ComponentSetup {
                    medium: component,
                    majorant,
                    bound,
                }
            })
            .collect();
        Ok(Self { components })
    }
}

impl Tracker for Overlapping {
    const INFO: MethodInfo = MethodInfo::free_path(
        "overlapping",
        "overlapping volumes: one delta-tracked free path per component, the shortest wins",
    )
    .titled("overlapping volumes")
    .needing_bound()
    .with_events(&[
        EventSpec::new(
            EventKind::Null,
            "null, in its component's colour",
            "tentative collision of one component against its own majorant",
        ),
        EventSpec::new(
            EventKind::Candidate,
            "candidate per component",
            "a component's candidate (the shortest wins)",
        ),
        ABSORPTION,
        SCATTERING,
        ESCAPE,
    ])
    // Each component is tested on its own: its own majorant's height against its own μt.
    .with_decision(crate::walk::describe::Decision {
        height: "u·μmaj,k",
        against: "μt,k (component k's)",
        update: None,
        update_null: None,
        untested: None,
    })
    .with_options(&[COMPONENT_CELLS]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        let mut warnings = Vec::new();
        for (index, component) in self.components.iter().enumerate() {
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
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let length = setup.length();
        let mut best: Option<(usize, Collision)> = None;
        let mut tentative: u32 = 0;
        let mut lookups: u32 = 0;
        let mut capped = false;
        for (index, component) in self.components.iter().enumerate() {
            // Only a collision before the best so far can win: walk no further than it.
            let t_end = best.map_or(length, |(_, collision)| collision.t);
            // The cap bounds the whole walk, all components together.
            let left = setup.cap.saturating_sub(tentative);
            if left == 0 {
                capped = true;
                break;
            }
            let outcome = delta_walk(
                &component.medium,
                &component.majorant.function,
                t_end,
                left,
                Some(index as u32),
                rng,
                recorder,
            );
            tentative += outcome.tentative;
            lookups += outcome.lookups;
            capped |= outcome.capped;
            if let Some(collision) = outcome.collision {
                if R::ENABLED {
                    recorder.record(
                        Event::new(EventKind::Candidate, collision.t, lookups)
                            .looked_up(collision.sigma_t, collision.sigma_maj)
                            .at_height(collision.height)
                            .in_component(Some(index as u32)),
                    );
                }
                best = Some((index, collision));
            }
        }
        // The winner's kind is drawn with its own component's albedo: no lookup of the others.
        let collision = best.map(|(index, collision)| Collision {
            scattering_probability: Some(setup.medium().component_albedo(index)),
            ..collision
        });
        finish_free_path(
            setup, collision, 1.0, tentative, lookups, capped, rng, recorder,
        )
    }
}
