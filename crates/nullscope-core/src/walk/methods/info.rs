#![forbid(unsafe_code)]
//! What a method says of itself: its family, its caption, its events and settings ([`MethodInfo`]).

use serde::Serialize;

use crate::walk::describe::{self, EventSpec, OptionSpec};
use crate::walk::trace::{Event, EventKind};

/// Which question a method answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// It samples a free-path distance (and, as its escape indicator, estimates `T(L)`).
    FreePath,
    /// It estimates the transmittance `T(L)` only.
    Transmittance,
    /// It estimates the single-scattered radiance `L_ss` from the scene's point light.
    Light,
}

/// What the registry knows of a method: everything the command line and the app show of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MethodInfo {
    /// The name used by the command line and the app, such as `weighted-delta`.
    pub name: &'static str,
    /// What a lecturer calls it, such as "weighted delta tracking": the app's title and
    /// toolbar. The name until [`MethodInfo::titled`] gives one.
    pub title: &'static str,
    /// A one-line description.
    pub summary: &'static str,
    /// Free-path sampling or transmittance estimation.
    pub family: Family,
    /// Whether it is biased unless `μ̄ ≥ μt` everywhere.
    pub needs_bound: bool,
    /// Whether it uses the control medium `μc`.
    pub uses_control: bool,
    /// Whether it walks tentative collisions against the majorant.
    pub uses_majorant: bool,
    /// Whether its free-path samples carry weights other than 1.
    pub weighted: bool,
    /// Whether it is biased by construction (ray marching).
    pub biased: bool,
    /// The kinds of event its walks record, each with the method's words for it, in the order
    /// a legend lists them.
    pub events: &'static [EventSpec],
    /// How its caption writes the weight update at a tentative collision that no uniform number
    /// decides (the ratio estimators), up to the majorant's value: `weight × (1 − μt/μ̄) with μ̄`.
    pub weight_rule: Option<&'static str>,
    /// How its caption writes a uniform number's test at a tentative collision: what the drawn
    /// height is (`u·μ̄` unless it says otherwise) and, for a method that weights its samples,
    /// the weight's update.
    pub decision: describe::Decision,
    /// Its settings, with their defaults and ranges.
    pub options: &'static [OptionSpec],
    /// What a walk does, in the words the animation's caption starts with, where the family's
    /// words do not say it (the power series write their series out).
    pub start: Option<&'static str>,
}

impl MethodInfo {
    /// A free-path sampler named `name`, described by `summary`; the builders below say what
    /// else is true of it.
    pub const fn free_path(name: &'static str, summary: &'static str) -> Self {
        Self::new(name, summary, Family::FreePath)
    }

    /// A transmittance estimator named `name`, described by `summary`.
    pub const fn transmittance(name: &'static str, summary: &'static str) -> Self {
        Self::new(name, summary, Family::Transmittance)
    }

    /// An estimator of the single-scattered radiance from the light, named `name`.
    pub const fn light(name: &'static str, summary: &'static str) -> Self {
        Self::new(name, summary, Family::Light)
    }

    const fn new(name: &'static str, summary: &'static str, family: Family) -> Self {
        Self {
            name,
            title: name,
            summary,
            family,
            needs_bound: false,
            uses_control: false,
            uses_majorant: false,
            weighted: false,
            biased: false,
            events: &[],
            weight_rule: None,
            decision: describe::Decision::DELTA,
            options: &[],
            start: None,
        }
    }

    /// What a lecturer calls it (the name until this is given).
    #[must_use]
    pub const fn titled(self, title: &'static str) -> Self {
        Self { title, ..self }
    }

    /// What a walk does, as the animation's caption says before its first event.
    #[must_use]
    pub const fn starting(self, start: &'static str) -> Self {
        Self {
            start: Some(start),
            ..self
        }
    }

    /// It is biased unless the majorant bounds `μt`.
    #[must_use]
    pub const fn needing_bound(self) -> Self {
        Self {
            needs_bound: true,
            ..self
        }
    }

    /// It walks tentative collisions against the majorant.
    #[must_use]
    pub const fn on_majorant(self) -> Self {
        Self {
            uses_majorant: true,
            ..self
        }
    }

    /// It uses the control medium `μc`.
    #[must_use]
    pub const fn with_control(self) -> Self {
        Self {
            uses_control: true,
            ..self
        }
    }

    /// Its samples or estimates carry weights other than 1.
    #[must_use]
    pub const fn with_weights(self) -> Self {
        Self {
            weighted: true,
            ..self
        }
    }

    /// It is biased by construction.
    #[must_use]
    pub const fn biased_by_construction(self) -> Self {
        Self {
            biased: true,
            ..self
        }
    }

    /// The kinds of event its walks record, in the order a legend lists them.
    #[must_use]
    pub const fn with_events(self, events: &'static [EventSpec]) -> Self {
        Self { events, ..self }
    }

    /// How its caption writes the weight update (see [`MethodInfo::weight_rule`]).
    #[must_use]
    pub const fn with_weight_rule(self, rule: &'static str) -> Self {
        Self {
            weight_rule: Some(rule),
            ..self
        }
    }

    /// How its caption writes its test (see [`MethodInfo::decision`]).
    #[must_use]
    pub const fn with_decision(self, decision: describe::Decision) -> Self {
        Self { decision, ..self }
    }

    /// Its settings.
    #[must_use]
    pub const fn with_options(self, options: &'static [OptionSpec]) -> Self {
        Self { options, ..self }
    }

    /// Whether the app writes each event's weight: weighted samples, and every transmittance
    /// estimator's running estimate.
    pub fn weights_shown(&self) -> bool {
        self.weighted || self.family != Family::FreePath
    }

    /// Whether its walk moves a photon along the ray, from one event to the next (tentative
    /// collisions, steps, a light's sample). A method that only reads `μt` at points it picks
    /// (the power series, unbiased ray marching) has no photon in flight.
    pub fn flies(&self) -> bool {
        self.events
            .iter()
            .any(|spec| spec.kind.is_flight() && spec.kind != EventKind::Escape)
    }

    /// The caption of event `index` (counted from 1) of one of its walks.
    pub fn caption(&self, index: usize, event: &Event) -> String {
        describe::caption(self.events, self.weight_rule, self.decision, index, event)
    }

    /// The event log's line on event `index` (counted from 0) of one of its walks.
    pub fn log_line(&self, index: usize, event: &Event) -> String {
        describe::log_line(self.events, self.weights_shown(), index, event)
    }

    /// Its words for events of `kind`, if it records them.
    pub fn event(&self, kind: EventKind) -> Option<&'static EventSpec> {
        self.events.iter().find(|spec| spec.kind == kind)
    }
}
