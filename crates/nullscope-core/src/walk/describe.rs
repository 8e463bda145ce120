#![forbid(unsafe_code)]
//! What a method says of itself, so that the command line and the app need no knowledge of any
//! one method: the kinds of event its walks record and how each is named, the rule its caption
//! states, and its settings with their defaults and ranges.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::MethodError;
use crate::media::spectrum::{CHANNEL_NAMES, CHANNELS, Rgb};
use crate::walk::trace::{Event, EventKind};

/// One kind of event a method records, as the method names it.
///
/// The [`EventKind`] is the event's role: it decides how the app draws it (a hollow circle for a
/// null collision, a square for an absorption, …) and what the estimators do with it. The labels
/// are the method's own words for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct EventSpec {
    /// The role.
    pub kind: EventKind,
    /// A short name, for the legend and the event log ("control sample tc").
    pub label: &'static str,
    /// What the caption says when the event is shown ("control sample tc (the shorter … wins)").
    pub caption: &'static str,
}

impl EventSpec {
    /// An event kind with its label and caption.
    pub const fn new(kind: EventKind, label: &'static str, caption: &'static str) -> Self {
        Self {
            kind,
            label,
            caption,
        }
    }
}

/// The null collision of a method that tests each tentative collision with a uniform number.
pub const NULL: EventSpec = EventSpec::new(EventKind::Null, "null", "tentative collision");
/// A real collision that absorbs.
pub const ABSORPTION: EventSpec = EventSpec::new(EventKind::Absorption, "absorption", "absorbed");
/// A real collision that scatters.
pub const SCATTERING: EventSpec = EventSpec::new(EventKind::Scattering, "scattering", "scattered");
/// The photon leaving the ray at `L`.
pub const ESCAPE: EventSpec = EventSpec::new(EventKind::Escape, "escape at L", "escaped at L");
/// A tentative collision of a ratio estimator: never real, it weighs the estimate.
pub const WEIGHTED: EventSpec = EventSpec::new(
    EventKind::Null,
    "tentative collision",
    "tentative collision",
);

/// The events of a free-path method that walks tentative collisions.
pub const FREE_PATH_EVENTS: &[EventSpec] = &[NULL, ABSORPTION, SCATTERING, ESCAPE];

/// The events of a transmittance estimator that weighs every tentative collision.
pub const RATIO_EVENTS: &[EventSpec] = &[WEIGHTED, ESCAPE];

/// How a setting's value is read and bounded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OptionKind {
    /// A distance along the ray, greater than 0.
    Distance {
        /// The default as a fraction of the ray's length `L`.
        default_per_length: f64,
        /// The smallest value a slider offers (any value above 0 is valid).
        slider_min: f64,
    },
    /// One of named choices, stored as its index.
    Choice {
        /// The index of the default.
        default: u32,
        /// The names, as the command line spells them.
        choices: &'static [&'static str],
    },
    /// A real number in `min..=max`, such as a probability.
    Number {
        /// The default.
        default: f64,
        /// The smallest valid value.
        min: f64,
        /// The largest valid value.
        max: f64,
    },
    /// A whole number in `min..=max`.
    Count {
        /// The default.
        default: u32,
        /// The smallest valid value.
        min: u32,
        /// The largest valid value.
        max: u32,
    },
}

/// A setting of a method, such as ray marching's step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OptionSpec {
    /// The key, as the command line spells its flag (`step` is `--step`).
    pub key: &'static str,
    /// A short label for the app ("step h").
    pub label: &'static str,
    /// One line of help.
    pub help: &'static str,
    /// Its kind, default and range.
    pub kind: OptionKind,
}

impl OptionSpec {
    /// The default on a ray of length `length`.
    pub fn default_value(&self, length: f64) -> f64 {
        match self.kind {
            OptionKind::Distance {
                default_per_length, ..
            } => default_per_length * length,
            OptionKind::Count { default, .. } | OptionKind::Choice { default, .. } => {
                f64::from(default)
            }
            OptionKind::Number { default, .. } => default,
        }
    }

    /// The names of a choice (empty for other kinds).
    pub fn choices(&self) -> &'static [&'static str] {
        match self.kind {
            OptionKind::Choice { choices, .. } => choices,
            _ => &[],
        }
    }

    /// The value of the choice named `name`.
    pub fn choice_value(&self, name: &str) -> Option<f64> {
        self.choices()
            .iter()
            .position(|choice| *choice == name)
            .map(|index| index as f64)
    }

    /// The name of a choice's value.
    pub fn choice_name(&self, value: f64) -> Option<&'static str> {
        let choices = self.choices();
        (value.fract() == 0.0 && value >= 0.0 && (value as usize) < choices.len())
            .then(|| choices[value as usize])
    }

    /// The range a slider offers on a ray of length `length`.
    pub fn slider_range(&self, length: f64) -> std::ops::RangeInclusive<f64> {
        match self.kind {
            OptionKind::Distance { slider_min, .. } => slider_min..=length.max(slider_min),
            OptionKind::Count { min, max, .. } => f64::from(min)..=f64::from(max),
            OptionKind::Number { min, max, .. } => min..=max,
            OptionKind::Choice { choices, .. } => 0.0..=choices.len().saturating_sub(1) as f64,
        }
    }

    /// Whether values are whole numbers.
    pub fn is_count(&self) -> bool {
        matches!(self.kind, OptionKind::Count { .. })
    }

    /// `Ok` when `value` is valid, or an error that names the setting and says why not.
    pub fn check(&self, value: f64) -> Result<(), MethodError> {
        let valid = match self.kind {
            OptionKind::Distance { .. } => value.is_finite() && value > 0.0,
            OptionKind::Count { min, max, .. } => {
                value.fract() == 0.0 && (f64::from(min)..=f64::from(max)).contains(&value)
            }
            OptionKind::Number { min, max, .. } => (min..=max).contains(&value),
            OptionKind::Choice { .. } => self.choice_name(value).is_some(),
        };
        if valid {
            return Ok(());
        }
        let message = match self.kind {
            OptionKind::Distance { .. } => format!("must be > 0, got {value}"),
            OptionKind::Count { min, max, .. } => {
                format!("must be a whole number between {min} and {max}, got {value}")
            }
            OptionKind::Number { min, max, .. } => {
                format!("must be a number between {min} and {max}, got {value}")
            }
            OptionKind::Choice { choices, .. } => {
                format!("must be one of {}, got {value}", choices.join(", "))
            }
        };
        Err(MethodError::Setting {
            field: self.key,
            message,
        })
    }
}

/// Values given to methods' settings, by key; a setting not given takes its default.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MethodSettings {
    values: BTreeMap<&'static str, f64>,
}

impl MethodSettings {
    /// Sets `spec`'s value.
    pub fn set(&mut self, spec: &OptionSpec, value: f64) {
        self.values.insert(spec.key, value);
    }

    /// The same settings with `spec` set to `value`.
    #[must_use]
    pub fn with(mut self, spec: &OptionSpec, value: f64) -> Self {
        self.set(spec, value);
        self
    }

    /// The value given for `spec`, if any.
    pub fn given(&self, spec: &OptionSpec) -> Option<f64> {
        self.values.get(spec.key).copied()
    }

    /// `spec`'s value on a ray of length `length`: the one given, or the default.
    pub fn value(&self, spec: &OptionSpec, length: f64) -> f64 {
        self.given(spec)
            .unwrap_or_else(|| spec.default_value(length))
    }

    /// Every value given, by key.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.values.iter().map(|(&key, &value)| (key, value))
    }
}

/// Three significant digits however small, for captions.
pub fn number(value: f64) -> String {
    if value != 0.0 && value.abs() < 0.01 {
        format!("{value:.2e}")
    } else {
        format!("{value:.3}")
    }
}

/// The caption of event `index` (counted from 1) of a walk: what happened, and the rule that
/// decided it, with its numbers.
pub fn caption(
    events: &[EventSpec],
    weight_rule: Option<&str>,
    decision: Decision,
    index: usize,
    event: &Event,
) -> String {
    let what = spec_of(events, event.kind).map_or(event.kind.name(), |spec| spec.caption);
    if let Some(caption) = chromatic_caption(what, index, event) {
        return caption;
    }
    let update = |kind: EventKind| match (decision.update, decision.update_null) {
        (_, Some(update)) | (Some(update), None) if kind == EventKind::Null => {
            format!("; {update}: w = {}", number(event.weight))
        }
        (Some(update), _) if kind.is_real() => format!("; {update}: w = {}", number(event.weight)),
        _ => String::new(),
    };
    let (height_name, against_name) = (
        of_component(decision.height, event.component),
        of_component(decision.against, event.component),
    );
    let rule = match (event.height, event.sigma_t) {
        // A real collision no uniform number tested against a majorant: an analog method's,
        // or decomposition's control collision.
        _ if event.kind.is_real() && event.sigma_maj <= 0.0 => {
            decision.untested.unwrap_or_default().to_owned()
        }
        (Some(height), Some(sigma_t)) if event.kind == EventKind::Null => format!(
            "{} = {} ≥ {} = {}, so null: fly on{}",
            height_name,
            number(height),
            against_name,
            number(sigma_t),
            update(event.kind)
        ),
        (Some(height), Some(sigma_t)) if event.kind.is_real() => format!(
            "{} = {} < {} = {}, so real{}{}",
            height_name,
            number(height),
            against_name,
            number(sigma_t),
            // What picked the real collision's kind: a second uniform number, by the albedo.
            match event.kind {
                _ if event.probabilities.is_some() => "",
                EventKind::Scattering =>
                    " (scattering rather than absorption, with probability \
                                          the albedo μs/μt)",
                EventKind::Absorption =>
                    " (absorption rather than scattering, with probability \
                                          1 − the albedo μs/μt)",
                _ => "",
            },
            update(event.kind)
        ),
        (None, Some(sigma_t)) if event.kind == EventKind::Null => match weight_rule {
            Some(rule) => format!(
                "μt = {}: {rule} = {}, so w = {}",
                number(sigma_t),
                number(event.sigma_maj),
                number(event.weight)
            ),
            None => format!("μt = {}", number(sigma_t)),
        },
        _ => String::new(),
    };
    let channel = event
        .channel
        .map(|channel| {
            format!(
                " (channel {})",
                CHANNEL_NAMES[usize::from(channel) % CHANNELS]
            )
        })
        .unwrap_or_default();
    let what = format!("{what}{channel}");
    if rule.is_empty() {
        format!("Event {index} at t = {:.3}: {what}", event.t)
    } else {
        format!("Event {index} at t = {:.3}: {what}; {rule}", event.t)
    }
}

/// How a caption writes a method's test at a tentative collision: the drawn height against the
/// extinction, and the weight's update where the method weights its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Decision {
    /// What the drawn height is, such as `u·μ̄`.
    pub height: &'static str,
    /// What it is compared with, such as `μt`.
    pub against: &'static str,
    /// The weight's update at a real collision, such as `w × (μt+|μn|)/μ̄`, for a method that
    /// weights.
    pub update: Option<&'static str>,
    /// The weight's update at a null collision, where it differs from the real one's.
    pub update_null: Option<&'static str>,
    /// What decided a real collision that no number tested against a majorant, where the
    /// method has such collisions and something to say of them.
    pub untested: Option<&'static str>,
}

impl Decision {
    /// Delta tracking's: `u·μ̄` against `μt`, no weight.
    pub const DELTA: Self = Self {
        height: "u·μ̄",
        against: "μt",
        update: None,
        update_null: None,
        untested: None,
    };
}

/// `[0.912, 0.520, 0.130]`.
pub fn rgb_text(values: Rgb) -> String {
    format!(
        "[{}, {}, {}]",
        number(values[0]),
        number(values[1]),
        number(values[2])
    )
}

/// The caption of an event of a walk that carries every channel: spectral tracking's
/// probabilities, hero-channel tracking's test in its hero channel, or the ratio estimators'
/// update of each channel. `None` for other events.
fn chromatic_caption(what: &str, index: usize, event: &Event) -> Option<String> {
    let sigma_t = event.sigma_t_rgb?;
    let head = format!("Event {index} at t = {:.3}: {what}", event.t);
    if let Some([p_a, p_s, p_n]) = event.probabilities {
        let drawn = match event.kind {
            EventKind::Absorption => "a, absorption",
            EventKind::Scattering => "s, scattering",
            _ => "n, a null collision",
        };
        return Some(format!(
            "{head}; u picks absorption, scattering or null with P(a) = {}, P(s) = {}, P(n) = {}: \
             drew {drawn} (the bar on the right decides; the point's height u·μ̄ only shows u)",
            number(p_a),
            number(p_s),
            number(p_n)
        ));
    }
    if let (Some(channel), Some(height)) = (event.channel, event.height) {
        let name = CHANNEL_NAMES[usize::from(channel) % CHANNELS];
        let hero_sigma = sigma_t[usize::from(channel) % CHANNELS];
        let verdict = if event.kind == EventKind::Null {
            format!("≥ μt,{name} = {}, so null", number(hero_sigma))
        } else {
            format!("< μt,{name} = {}, so real", number(hero_sigma))
        };
        return Some(format!(
            "{head}; in hero channel {name}: u·μ̄ = {} {verdict}",
            number(height)
        ));
    }
    if event.kind == EventKind::Null {
        return Some(format!(
            "{head}; μt = {} with μ̄ = {}: each channel's weight × (1 − μt,λ/μ̄)",
            rgb_text(sigma_t),
            number(event.sigma_maj)
        ));
    }
    None
}

/// One line on event `index` (counted from 0) of a walk, for the event log.
pub fn log_line(events: &[EventSpec], weights_shown: bool, index: usize, event: &Event) -> String {
    let what = spec_of(events, event.kind).map_or(event.kind.name(), |spec| spec.label);
    let mut text = format!("{}. {what} at t = {:.3}", index + 1, event.t);
    if let Some(component) = event.component {
        text.push_str(&format!(" (component {component})"));
    }
    if let Some(channel) = event.channel {
        text.push_str(&format!(
            " (channel {})",
            CHANNEL_NAMES[usize::from(channel) % CHANNELS]
        ));
    }
    if let Some([p_a, p_s, p_n]) = event.probabilities {
        text.push_str(&format!(", P(a) {p_a:.2} P(s) {p_s:.2} P(n) {p_n:.2}"));
    } else if let Some(sigma_t) = event.sigma_t_rgb {
        text.push_str(&format!(", μt = {}", rgb_text(sigma_t)));
    } else if let (Some(height), Some(sigma_t)) = (event.height, event.sigma_t) {
        // u itself, then the test it took: u·μ̄ against μt, with μ̄ there.
        if event.sigma_maj > 0.0 {
            text.push_str(&format!(
                ", u = {:.3}: u·μ̄ = {height:.3} vs μt = {sigma_t:.3} (μ̄ = {:.3})",
                height / event.sigma_maj,
                event.sigma_maj
            ));
        } else {
            text.push_str(&format!(", u·μ̄ = {height:.3} vs μt = {sigma_t:.3}"));
        }
    } else if let Some(sigma_t) = event.sigma_t {
        text.push_str(&format!(", μt = {sigma_t:.3}"));
    }
    if let Some(weights) = event.weights {
        text.push_str(&format!(", w = {}", rgb_text(weights)));
    } else if weights_shown {
        text.push_str(&format!(", w = {:.3}", event.weight));
    }
    text
}

/// A method's words for a symbol of component `k` (overlapping volumes' `u·μmaj,k`, `μt,k
/// (component k's)`) with the component's own number, once an event records which.
pub fn of_component(text: &str, component: Option<u32>) -> String {
    match component {
        Some(component) => text
            .replace(" (component k's)", "")
            .replace(",k", &format!(",{component}")),
        None => text.to_owned(),
    }
}

/// The method's words for events of `kind`.
pub fn spec_of(events: &[EventSpec], kind: EventKind) -> Option<&EventSpec> {
    events.iter().find(|spec| spec.kind == kind)
}

#[cfg(test)]
mod tests {
    use crate::walk::methods::Method;
    use crate::walk::trace::{Event, EventKind};

    fn null_event(height: Option<f64>) -> Event {
        let event = Event::new(EventKind::Null, 1.5, 3).weighted(0.004, 0.004);
        match height {
            Some(height) => event.tested(height, 3.2, 0.5),
            None => event.looked_up(0.5, 3.2),
        }
    }

    #[test]
    fn the_caption_states_the_rule_of_the_method_walked() {
        let ratio = Method::Ratio.info().caption(3, &null_event(None));
        assert!(
            ratio.contains("1 − μt/μ̄") && ratio.contains("3.200"),
            "{ratio}"
        );
        let residual = Method::ResidualRatio.info().caption(3, &null_event(None));
        assert!(
            residual.contains("(μt − μc)/μ̄r") && residual.contains("3.200"),
            "{residual}"
        );
        // Small weights keep their digits.
        assert!(residual.contains("4.00e-3"), "{residual}");
        let delta = Method::Delta.info().caption(3, &null_event(Some(2.0)));
        assert!(
            delta.contains("u·μ̄ = 2.000 ≥ μt") && delta.contains("null"),
            "{delta}"
        );
        // Decomposition's height is μc + u·μ̄r, and its control collision was tested by nothing.
        let decomposition = Method::Decomposition.info();
        let null = decomposition.caption(3, &null_event(Some(2.0)));
        assert!(null.contains("μc + u·μ̄r = 2.000 ≥ μt"), "{null}");
        let control = Event::new(EventKind::Scattering, 0.7, 0)
            .looked_up(0.0, 0.0)
            .at_height(Some(0.1));
        let control = decomposition.caption(2, &control);
        assert!(
            control.contains("the control medium's collision tc came before")
                && !control.contains("u·"),
            "{control}"
        );
        // Overlapping volumes name the component the event tested, once it is recorded.
        let overlapping = Method::Overlapping.info();
        let unnamed = overlapping.caption(3, &null_event(Some(2.0)));
        assert!(
            unnamed.contains("u·μmaj,k = 2.000 ≥ μt,k (component k's)"),
            "{unnamed}"
        );
        let named = overlapping.caption(3, &null_event(Some(2.0)).in_component(Some(1)));
        assert!(
            named.contains("u·μmaj,1 = 2.000 ≥ μt,1 = ") && !named.contains(",k"),
            "{named}"
        );
        // An analog method's real collision has no test to state.
        let analog = Event::new(EventKind::Absorption, 0.7, 2)
            .looked_up(0.6, 0.0)
            .at_height(Some(0.6));
        let regular = Method::Regular.info().caption(2, &analog);
        assert!(
            !regular.contains("u·") && !regular.contains("so real"),
            "{regular}"
        );
        // Weighted delta tracking's height is u·(μt+|μn|), and its weight's update is stated.
        let weighted = Method::WeightedDelta
            .info()
            .caption(3, &null_event(Some(2.0)));
        assert!(
            weighted.contains("u·(μt+|μn|) = 2.000 ≥ μt")
                && weighted.contains("w × sign(μn)·(μt+|μn|)/μ̄")
                && weighted.contains("w = 4.00e-3"),
            "{weighted}"
        );
        // Its real branch's update has no sign to state.
        let real = Event::new(EventKind::Scattering, 1.5, 3)
            .weighted(0.004, 0.004)
            .tested(0.2, 3.2, 0.5);
        let weighted_real = Method::WeightedDelta.info().caption(3, &real);
        assert!(
            weighted_real.contains("so real")
                && weighted_real.contains("w × (μt+|μn|)/μ̄: w = 4.00e-3")
                && !weighted_real.contains("sign("),
            "{weighted_real}"
        );
    }

    #[test]
    fn every_method_names_each_kind_of_event_once() {
        for &method in Method::ALL {
            let info = method.info();
            assert!(!info.events.is_empty(), "{method}");
            for (index, spec) in info.events.iter().enumerate() {
                assert!(
                    !spec.label.is_empty() && !spec.caption.is_empty(),
                    "{method}"
                );
                assert!(
                    info.events[..index]
                        .iter()
                        .all(|other| other.kind != spec.kind),
                    "{method} names {:?} twice",
                    spec.kind
                );
            }
        }
    }

    #[test]
    fn settings_are_checked_against_their_specs() {
        use crate::walk::methods::overlapping::COMPONENT_CELLS;
        use crate::walk::methods::ray_marching::STEP;
        assert!(STEP.check(0.01).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let error = STEP.check(bad).unwrap_err().to_string();
            assert!(error.starts_with("step: must be > 0"), "{error}");
        }
        assert!(COMPONENT_CELLS.check(16.0).is_ok());
        for bad in [0.0, 2.5, 1e9] {
            let error = COMPONENT_CELLS.check(bad).unwrap_err().to_string();
            assert!(
                error.starts_with("component-cells: must be a whole number"),
                "{error}"
            );
        }
        assert_eq!(STEP.default_value(4.0), 4.0 / 64.0);
        assert_eq!(Method::option_spec("step"), Some(&STEP));
        assert_eq!(Method::option_spec("no-such-setting"), None);
    }
}
