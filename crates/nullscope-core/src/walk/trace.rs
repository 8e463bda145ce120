#![forbid(unsafe_code)]
//! Traces: the events of one walk, recorded by the same handlers that the fast path runs.
//!
//! A handler is generic over a [`Recorder`]. With [`NoTrace`] every `record` call and the event it
//! would build compile away; with a `Vec<Event>` the walk is kept for the app to animate.

use serde::Serialize;

use crate::numerics::channels::Rgb;

/// What happened at an event of a walk: its role, which decides how the app draws it and what
/// the estimators do with it. Methods name their events in their own words
/// ([`crate::walk::describe::EventSpec`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A tentative collision with fictitious matter: the walk goes on.
    Null,
    /// A real collision that absorbs.
    Absorption,
    /// A real collision that scatters.
    Scattering,
    /// The photon left the medium at `L`.
    Escape,
    /// An analog step that crossed a boundary (regular tracking, ray marching).
    Step,
    /// The free path drawn in the control medium (decomposition tracking).
    ControlSample,
    /// A component's own free-path sample (overlapping volumes): the shortest wins.
    Candidate,
    /// The distance `y` at which a single-scattering estimator scores the light.
    LightSample,
    /// A point where a transmittance estimator looks `μt` up without the photon flying there
    /// (the power-series terms, the combs of unbiased ray marching): it is drawn on the `μt`
    /// curve.
    Evaluation,
}

impl EventKind {
    /// Whether the event is a real collision.
    pub fn is_real(self) -> bool {
        matches!(self, Self::Absorption | Self::Scattering)
    }

    /// Whether the photon flies to the event: control samples and overlapping candidates are
    /// proposals, not places it visits.
    pub fn is_flight(self) -> bool {
        !matches!(
            self,
            Self::ControlSample | Self::Candidate | Self::Evaluation
        )
    }

    /// The name used in CSV files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Null => "null",
            Self::Absorption => "absorption",
            Self::Scattering => "scattering",
            Self::Escape => "escape",
            Self::Step => "step",
            Self::ControlSample => "control_sample",
            Self::Candidate => "candidate",
            Self::LightSample => "light_sample",
            Self::Evaluation => "evaluation",
        }
    }
}

/// One event of a walk, as the app animates it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Where along the ray.
    pub t: f64,
    /// The height of the point in the rejection picture: `u · μ̄(t)`, with `u` the very uniform
    /// number that decided real or null (`u · (|μt| + |μn|)` for weighted tracking, where the two
    /// differ). `None` where no number decided (ratio tracking weighs every collision).
    pub height: Option<f64>,
    /// The majorant there (the residual majorant for residual methods); 0 for analog methods.
    pub sigma_maj: f64,
    /// `μt(t)` when it was looked up.
    pub sigma_t: Option<f64>,
    /// What happened.
    pub kind: EventKind,
    /// The walk's weight after the event (1 for unweighted methods).
    pub weight: f64,
    /// The walk's running estimate of `T(L)` after the event.
    pub estimate: f64,
    /// Lookups of `μt` so far in the walk.
    pub lookups: u32,
    /// For overlapping volumes: the component the event belongs to.
    pub component: Option<u32>,
    /// Through a chromatic medium, walked once per channel: the channel of the walk (0 red, 1
    /// green, 2 blue).
    pub channel: Option<u8>,
    /// Through a chromatic medium, walked once for all channels: `μt` of each channel there.
    pub sigma_t_rgb: Option<Rgb>,
    /// The walk's weight per channel after the event (its running estimate, for a
    /// transmittance estimator).
    pub weights: Option<Rgb>,
    /// The probabilities of absorption, scattering and a null collision that decided the event
    /// (`P_a`, `P_s`, `P_n`), for spectral tracking.
    pub probabilities: Option<Rgb>,
    /// Whether the sample fell past the ray's end `L`, where it is recorded (at `t = L`): a
    /// control sample of decomposition tracking beyond the ray.
    pub past_end: bool,
}

impl Event {
    /// Whether the event is a tentative collision against a majorant, whose outcome (null or
    /// real, or its weight) the animation holds back for a moment, "testing". Steps, escapes,
    /// evaluation points and the real collisions of analog methods have nothing to reveal.
    pub fn is_tested(&self) -> bool {
        matches!(
            self.kind,
            EventKind::Null | EventKind::Absorption | EventKind::Scattering
        ) && self.sigma_maj > 0.0
    }

    /// An event of `kind` at `t`, after `lookups` lookups in the walk: nothing looked up or
    /// tested, weight 1 and estimate 0 until the builder methods below say otherwise.
    #[inline(always)]
    pub const fn new(kind: EventKind, t: f64, lookups: u32) -> Self {
        Self {
            t,
            height: None,
            sigma_maj: 0.0,
            sigma_t: None,
            kind,
            weight: 1.0,
            estimate: 0.0,
            lookups,
            component: None,
            channel: None,
            sigma_t_rgb: None,
            weights: None,
            probabilities: None,
            past_end: false,
        }
    }

    /// A sample that fell past `L`, recorded at `L`.
    #[inline(always)]
    #[must_use]
    pub const fn beyond_end(self, past_end: bool) -> Self {
        Self { past_end, ..self }
    }

    /// Tested against the majorant `sigma_maj`: the point `height = u·μ̄` against `μt`.
    #[inline(always)]
    #[must_use]
    pub const fn tested(self, height: f64, sigma_maj: f64, sigma_t: f64) -> Self {
        Self {
            height: Some(height),
            sigma_maj,
            sigma_t: Some(sigma_t),
            ..self
        }
    }

    /// With `μt` looked up there and the majorant walked against, but no uniform number drawn.
    #[inline(always)]
    #[must_use]
    pub const fn looked_up(self, sigma_t: f64, sigma_maj: f64) -> Self {
        Self {
            sigma_t: Some(sigma_t),
            sigma_maj,
            ..self
        }
    }

    /// Drawn at `height` in the picture, with no majorant test (analog methods draw on `μt`).
    #[inline(always)]
    #[must_use]
    pub const fn at_height(self, height: Option<f64>) -> Self {
        Self { height, ..self }
    }

    /// With the walk's weight and running estimate after it.
    #[inline(always)]
    #[must_use]
    pub const fn weighted(self, weight: f64, estimate: f64) -> Self {
        Self {
            weight,
            estimate,
            ..self
        }
    }

    /// Of the walk that carries channel `channel` alone.
    #[inline(always)]
    #[must_use]
    pub const fn in_channel(self, channel: u8) -> Self {
        Self {
            channel: Some(channel),
            ..self
        }
    }

    /// With `μt` of each channel looked up there.
    #[inline(always)]
    #[must_use]
    pub const fn looked_up_rgb(self, sigma_t_rgb: Rgb) -> Self {
        Self {
            sigma_t_rgb: Some(sigma_t_rgb),
            ..self
        }
    }

    /// With the walk's weight per channel after it.
    #[inline(always)]
    #[must_use]
    pub const fn weighted_rgb(self, weights: Rgb) -> Self {
        Self {
            weights: Some(weights),
            ..self
        }
    }

    /// Decided with the probabilities `[P_a, P_s, P_n]`.
    #[inline(always)]
    #[must_use]
    pub const fn with_probabilities(self, probabilities: Rgb) -> Self {
        Self {
            probabilities: Some(probabilities),
            ..self
        }
    }

    /// Belonging to component `component` of an overlapping medium.
    #[inline(always)]
    #[must_use]
    pub const fn in_component(self, component: Option<u32>) -> Self {
        Self { component, ..self }
    }
}

/// Where a handler sends its events.
pub trait Recorder {
    /// Whether events are kept; handlers skip building them when not.
    const ENABLED: bool;

    /// Keeps one event.
    fn record(&mut self, event: Event);
}

/// Keeps nothing: the fast path.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTrace;

impl Recorder for NoTrace {
    const ENABLED: bool = false;

    #[inline(always)]
    fn record(&mut self, _event: Event) {}
}

impl Recorder for Vec<Event> {
    const ENABLED: bool = true;

    fn record(&mut self, event: Event) {
        self.push(event);
    }
}
