#![forbid(unsafe_code)]
//! A user's walks, event by event, and what in them the scene contradicts (docs/theory.md
//! §6.5): a `μt` that differs from the scene's (a lookup bug), a `μ̄` below `μt`, a decision that
//! its `u` makes impossible, a tentative collision off the ray or behind the one before, a weight
//! that does not follow the method's rule, and events after the walk ended.
//!
//! A trace is CSV, `walk,t,event[,u,sigma_maj,sigma_t,weight]` (the header names the optional
//! columns, in any order), or JSON lines, `{"walk": 0, "t": 0.3, "event": "null", "u": 0.7,
//! "sigma_maj": 3.5, "sigma_t": 0.6, "weight": 1}`. The events are `tentative`, `null`, `real`,
//! `absorption`, `scattering` and `escape`; a `tentative` row followed by its outcome at the same
//! `t` is one event. `u` is the uniform number that decided: real when `u < μt/μ̄`.

use serde::Serialize;

use crate::services::check::samples::SamplesError;
use crate::walk::methods::{Method, Setup};
use crate::walk::trace::{Event, EventKind};

/// The most events a trace may hold.
pub const MAX_EVENTS: usize = 5_000_000;

/// The relative tolerance of a `μt` or `μ̄` that a user's code saw against the scene's: their
/// code's float32 or its interpolation may differ in the last digits.
pub const LOOKUP_TOLERANCE: f64 = 1e-4;

/// What a row of a trace says happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceEventKind {
    /// A tentative collision whose outcome another row gives (or none does).
    Tentative,
    /// A null collision.
    Null,
    /// A real collision, neither absorption nor scattering said.
    Real,
    /// A real collision that absorbs.
    Absorption,
    /// A real collision that scatters.
    Scattering,
    /// The walk left the ray.
    Escape,
}

impl TraceEventKind {
    fn parse(word: &str) -> Option<Self> {
        Some(match word.to_ascii_lowercase().as_str() {
            "tentative" => Self::Tentative,
            "null" => Self::Null,
            "real" => Self::Real,
            "absorption" | "absorbed" => Self::Absorption,
            "scattering" | "scattered" => Self::Scattering,
            "escape" | "escaped" => Self::Escape,
            _ => return None,
        })
    }

    /// Whether the event ends a free-path walk.
    fn ends_walk(self) -> bool {
        matches!(
            self,
            Self::Real | Self::Absorption | Self::Scattering | Self::Escape
        )
    }

    /// How much the kind says: a row that says more wins when rows at one `t` are merged.
    fn rank(self) -> u8 {
        match self {
            Self::Tentative => 0,
            Self::Null | Self::Escape => 1,
            Self::Real => 2,
            Self::Absorption | Self::Scattering => 3,
        }
    }
}

/// One event of a user's walk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TraceEvent {
    /// The line of the trace it was read from (the first, for merged rows).
    pub line: usize,
    /// Where along the ray.
    pub t: f64,
    /// What happened.
    pub kind: TraceEventKind,
    /// The uniform number that decided, as their code drew it.
    pub u: Option<f64>,
    /// The majorant, as their code saw it.
    pub sigma_maj: Option<f64>,
    /// `μt`, as their code looked it up.
    pub sigma_t: Option<f64>,
    /// The walk's weight after the event.
    pub weight: Option<f64>,
}

/// A user's walk.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceWalk {
    /// Its index in the trace.
    pub walk: u64,
    /// Its events, in order.
    pub events: Vec<TraceEvent>,
}

/// A user's trace: their walks, in the order of their first rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trace {
    /// The walks.
    pub walks: Vec<TraceWalk>,
}

/// What the scene contradicts in an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContradictionKind {
    /// A `μt` that differs from the scene's at that `t`: a lookup bug.
    Lookup,
    /// A `μ̄` below `μt`: the majorant does not bound there.
    MajorantBelow,
    /// A null or real decision that the event's `u` makes impossible.
    Decision,
    /// A tentative collision outside `[0, L]`, or an escape before `L`.
    OffRay,
    /// A tentative collision behind the one before it.
    Backwards,
    /// A weight that does not follow the method's rule.
    Weight,
    /// An event after the walk ended (a real collision or an escape).
    AfterEnd,
}

impl ContradictionKind {
    /// Its name in a report.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lookup => "μt differs from the scene's (a lookup bug)",
            Self::MajorantBelow => "μ̄ below μt",
            Self::Decision => "a decision its u makes impossible",
            Self::OffRay => "off the ray",
            Self::Backwards => "behind the event before",
            Self::Weight => "a weight off the method's rule",
            Self::AfterEnd => "after the walk ended",
        }
    }

    /// Every kind, in report order.
    pub const ALL: [Self; 7] = [
        Self::Lookup,
        Self::MajorantBelow,
        Self::Decision,
        Self::OffRay,
        Self::Backwards,
        Self::Weight,
        Self::AfterEnd,
    ];
}

/// One contradiction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contradiction {
    /// The walk's position in the trace.
    pub walk: usize,
    /// The event's position in its walk.
    pub event: usize,
    /// The trace's line.
    pub line: usize,
    /// What kind.
    pub kind: ContradictionKind,
    /// What is wrong, with the numbers.
    pub message: String,
}

/// The numbers one row may carry, by column.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    walk: f64,
    t: f64,
    u: Option<f64>,
    sigma_maj: Option<f64>,
    sigma_t: Option<f64>,
    weight: Option<f64>,
}

impl Trace {
    /// Reads a trace: JSON lines when its first row starts with `{`, CSV otherwise. An error
    /// names the line.
    pub fn parse(text: &str) -> Result<Self, SamplesError> {
        let json = text
            .lines()
            .map(str::trim)
            .find(|line| !line.is_empty() && !line.starts_with('#'))
            .is_some_and(|line| line.starts_with('{'));
        let mut columns: Option<Vec<String>> = None;
        let mut walks: Vec<TraceWalk> = Vec::new();
        let mut positions: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
        let mut events = 0usize;
        for (index, line) in text.lines().enumerate() {
            let number = index + 1;
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let error = |message: String| SamplesError {
                line: number,
                message,
            };
            let (row, kind) = if json {
                json_row(line).map_err(error)?
            } else {
                let fields: Vec<&str> = line.split([',', ';', '\t']).map(str::trim).collect();
                let Some(names) = &columns else {
                    let names: Vec<String> = fields
                        .iter()
                        .map(|field| field.to_ascii_lowercase())
                        .collect();
                    for required in ["walk", "t", "event"] {
                        if !names.iter().any(|name| name == required) {
                            return Err(error(format!(
                                "the header `{line}` has no column `{required}`: a trace's \
                                 header is `walk,t,event` and any of `u,sigma_maj,sigma_t,weight`"
                            )));
                        }
                    }
                    if let Some(unknown) = names.iter().find(|name| {
                        !["walk", "t", "event", "u", "sigma_maj", "sigma_t", "weight"]
                            .contains(&name.as_str())
                    }) {
                        return Err(error(format!(
                            "unknown column `{unknown}`: the columns are walk, t, event, u, \
                             sigma_maj, sigma_t and weight"
                        )));
                    }
                    columns = Some(names);
                    continue;
                };
                csv_row(names, &fields).map_err(error)?
            };
            events += 1;
            if events > MAX_EVENTS {
                return Err(error(format!(
                    "more than {MAX_EVENTS} events: replay a part of the trace"
                )));
            }
            if row.walk < 0.0 || row.walk.fract() != 0.0 || row.walk > 2f64.powi(53) {
                return Err(error(format!("walk `{}` is not a walk's index", row.walk)));
            }
            let walk = row.walk as u64;
            let event = TraceEvent {
                line: number,
                t: row.t,
                kind,
                u: row.u,
                sigma_maj: row.sigma_maj,
                sigma_t: row.sigma_t,
                weight: row.weight,
            };
            let position = *positions.entry(walk).or_insert_with(|| {
                walks.push(TraceWalk {
                    walk,
                    events: Vec::new(),
                });
                walks.len() - 1
            });
            let events = &mut walks[position].events;
            // A tentative row and its outcome at the same t are one event.
            match events.last_mut() {
                Some(last)
                    if last.t == event.t
                        && (last.kind == TraceEventKind::Tentative
                            || (last.kind == TraceEventKind::Real && event.kind.rank() == 3)) =>
                {
                    last.kind = if event.kind.rank() >= last.kind.rank() {
                        event.kind
                    } else {
                        last.kind
                    };
                    last.u = last.u.or(event.u);
                    last.sigma_maj = last.sigma_maj.or(event.sigma_maj);
                    last.sigma_t = last.sigma_t.or(event.sigma_t);
                    last.weight = event.weight.or(last.weight);
                }
                _ => events.push(event),
            }
        }
        if walks.is_empty() {
            return Err(SamplesError {
                line: 0,
                message: "no events: the trace has no rows".into(),
            });
        }
        Ok(Self { walks })
    }

    /// How many events, in all walks.
    pub fn events(&self) -> usize {
        self.walks.iter().map(|walk| walk.events.len()).sum()
    }

    /// Everything in the trace that `setup` contradicts, walk by walk, event by event. The
    /// weight rule is that of `method` where it has one (delta tracking's weight stays 1;
    /// ratio tracking's is multiplied by `1 − μt/μ̄` at each tentative collision).
    pub fn contradictions(&self, setup: &Setup, method: Option<Method>) -> Vec<Contradiction> {
        let medium = setup.medium();
        let length = setup.length();
        // A float32 tracker's positions are off by a few of float32's ulps.
        let slack = 1e-6 * length;
        let mut found = Vec::new();
        for (walk_index, walk) in self.walks.iter().enumerate() {
            let mut previous_t: Option<f64> = None;
            let mut ended: Option<&'static str> = None;
            let mut weight = 1.0;
            for (event_index, event) in walk.events.iter().enumerate() {
                let mut push = |kind: ContradictionKind, message: String| {
                    found.push(Contradiction {
                        walk: walk_index,
                        event: event_index,
                        line: event.line,
                        kind,
                        message,
                    });
                };
                let t = event.t;
                if let Some(end) = ended {
                    push(
                        ContradictionKind::AfterEnd,
                        format!(
                            "an event at t = {t} after the walk's {end} ended it",
                            t = Figure(t)
                        ),
                    );
                }
                let tentative = event.kind != TraceEventKind::Escape;
                // A tracker may log the tentative collision it drew past L before its escape.
                let past_end_then_escape = tentative
                    && t > length
                    && matches!(event.kind, TraceEventKind::Tentative | TraceEventKind::Null)
                    && walk
                        .events
                        .get(event_index + 1)
                        .is_some_and(|next| next.kind == TraceEventKind::Escape);
                if past_end_then_escape {
                    continue;
                }
                if tentative && !(-slack..=length + slack).contains(&t) {
                    push(
                        ContradictionKind::OffRay,
                        format!(
                            "a tentative collision at t = {t}, off the ray [0, {length}]",
                            t = Figure(t),
                            length = Figure(length)
                        ),
                    );
                }
                if event.kind == TraceEventKind::Escape && t < length - slack {
                    push(
                        ContradictionKind::OffRay,
                        format!(
                            "an escape at t = {t}, before the ray's end L = {length}: the \
                             walk stopped inside the medium",
                            t = Figure(t),
                            length = Figure(length)
                        ),
                    );
                }
                if let Some(before) = previous_t
                    && tentative
                    && t < before - slack
                {
                    push(
                        ContradictionKind::Backwards,
                        format!(
                            "t = {t} is behind the event before, at {before}",
                            t = Figure(t),
                            before = Figure(before)
                        ),
                    );
                }
                previous_t = Some(t);
                let on_ray = (0.0..=length).contains(&t);
                let scene_sigma_t = on_ray.then(|| medium.sigma_t(t.min(length)));
                let scene_sigma_maj = on_ray.then(|| setup.majorant.eval(t.min(length)));
                if let (Some(theirs), Some(scene)) = (event.sigma_t, scene_sigma_t)
                    && (theirs - scene).abs() > LOOKUP_TOLERANCE * scene.abs().max(1e-9)
                {
                    push(
                        ContradictionKind::Lookup,
                        format!(
                            "μt = {theirs} at t = {t}, where the scene's μt is \
                             {scene}: a lookup bug",
                            theirs = Figure(theirs),
                            t = Figure(t),
                            scene = Figure(scene)
                        ),
                    );
                }
                let sigma_t = event.sigma_t.or(scene_sigma_t);
                let sigma_maj = event.sigma_maj.or(scene_sigma_maj);
                if tentative
                    && let (Some(sigma_maj), Some(sigma_t)) = (sigma_maj, sigma_t)
                    && sigma_maj < sigma_t * (1.0 - LOOKUP_TOLERANCE)
                {
                    push(
                        ContradictionKind::MajorantBelow,
                        format!(
                            "μ̄ = {sigma_maj} is below μt = {sigma_t} at t = {t}: the \
                             majorant does not bound, and delta tracking is biased",
                            sigma_maj = Figure(sigma_maj),
                            sigma_t = Figure(sigma_t),
                            t = Figure(t)
                        ),
                    );
                }
                if let (Some(u), Some(sigma_maj), Some(sigma_t)) = (event.u, sigma_maj, sigma_t)
                    && sigma_maj > 0.0
                {
                    let threshold = sigma_t / sigma_maj;
                    let real = matches!(
                        event.kind,
                        TraceEventKind::Real
                            | TraceEventKind::Absorption
                            | TraceEventKind::Scattering
                    );
                    // A band of the lookup tolerance about the threshold: a u that close is
                    // the rounding of their μt or μ̄, not a wrong decision.
                    let band = LOOKUP_TOLERANCE * threshold.abs().max(1e-12);
                    if event.kind == TraceEventKind::Null && u < threshold - band {
                        push(
                            ContradictionKind::Decision,
                            format!(
                                "null at t = {t}, but u = {u} < μt/μ̄ = {threshold}: the \
                                 collision is real",
                                t = Figure(t),
                                u = Figure(u),
                                threshold = Figure(threshold)
                            ),
                        );
                    } else if real && u >= threshold + band {
                        push(
                            ContradictionKind::Decision,
                            format!(
                                "real at t = {t}, but u = {u} ≥ μt/μ̄ = {threshold}: \
                                 the collision is null",
                                t = Figure(t),
                                u = Figure(u),
                                threshold = Figure(threshold)
                            ),
                        );
                    }
                }
                // The method's weight rule: delta tracking's weight stays 1; ratio tracking's is
                // multiplied by 1 − μt/μ̄ at every tentative collision, whether or not the row
                // gives it, and checked where it does, against the weight before it.
                let expected = match method {
                    Some(Method::Delta | Method::Analytic | Method::Regular) => Some(1.0),
                    Some(Method::Ratio) if tentative => match (sigma_maj, sigma_t) {
                        (Some(sigma_maj), Some(sigma_t)) if sigma_maj > 0.0 => {
                            Some(weight * (1.0 - sigma_t / sigma_maj))
                        }
                        _ => None,
                    },
                    Some(Method::Ratio) => Some(weight),
                    _ => None,
                };
                if let (Some(theirs), Some(expected)) = (event.weight, expected)
                    && (theirs - expected).abs()
                        > LOOKUP_TOLERANCE * expected.abs().max(weight.abs()).max(1e-12)
                {
                    push(
                        ContradictionKind::Weight,
                        format!(
                            "weight {theirs} at t = {t}, where {}'s rule gives \
                             {expected}",
                            method.map_or("the method", Method::name)
                        ),
                    );
                }
                // The walk goes on from their weight (one wrong weight is one contradiction).
                weight = event.weight.or(expected).unwrap_or(weight);
                // A free-path walk ends at its real collision; ratio tracking's at its escape.
                let ends = match method {
                    Some(Method::Ratio) => event.kind == TraceEventKind::Escape,
                    _ => event.kind.ends_walk(),
                };
                if ends && ended.is_none() {
                    ended = Some(kind_word(event.kind));
                }
            }
        }
        found
    }

    /// The walks as the app animates them: each event as the core's [`Event`], at height `u·μ̄`
    /// where `u` is given, with the scene's `μt` and `μ̄` where the trace has none. A `real`
    /// event with no absorption or scattering said is drawn as an absorption.
    pub fn events_of(&self, setup: &Setup) -> Vec<Vec<Event>> {
        let medium = setup.medium();
        let length = setup.length();
        self.walks
            .iter()
            .map(|walk| {
                let mut weight = 1.0;
                walk.events
                    .iter()
                    .enumerate()
                    .map(|(index, event)| {
                        // Drawn on the ray: an escape written at +∞ at L.
                        let t = event.t.min(if event.kind == TraceEventKind::Escape {
                            length
                        } else {
                            f64::MAX
                        });
                        let on_ray = t.clamp(0.0, length);
                        let sigma_t = event.sigma_t.unwrap_or_else(|| medium.sigma_t(on_ray));
                        let sigma_maj = event
                            .sigma_maj
                            .unwrap_or_else(|| setup.majorant.eval(on_ray));
                        weight = event.weight.unwrap_or(weight);
                        let kind = match event.kind {
                            TraceEventKind::Tentative | TraceEventKind::Null => EventKind::Null,
                            TraceEventKind::Real | TraceEventKind::Absorption => {
                                EventKind::Absorption
                            }
                            TraceEventKind::Scattering => EventKind::Scattering,
                            TraceEventKind::Escape => EventKind::Escape,
                        };
                        let estimate = if kind == EventKind::Escape {
                            weight
                        } else {
                            0.0
                        };
                        let base = Event::new(kind, t, index as u32 + 1).weighted(weight, estimate);
                        if kind == EventKind::Escape {
                            base
                        } else {
                            match event.u {
                                Some(u) => base.tested(u * sigma_maj, sigma_maj, sigma_t),
                                None => base.looked_up(sigma_t, sigma_maj),
                            }
                        }
                    })
                    .collect()
            })
            .collect()
    }
}

fn kind_word(kind: TraceEventKind) -> &'static str {
    match kind {
        TraceEventKind::Tentative => "tentative collision",
        TraceEventKind::Null => "null collision",
        TraceEventKind::Real => "real collision",
        TraceEventKind::Absorption => "absorption",
        TraceEventKind::Scattering => "scattering",
        TraceEventKind::Escape => "escape",
    }
}

/// A finite number, or what is wrong with it.
fn finite(value: f64, name: &str) -> Result<f64, String> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(format!("{name} is not a finite number"))
    }
}

fn csv_row(names: &[String], fields: &[&str]) -> Result<(Row, TraceEventKind), String> {
    if fields.len() != names.len() {
        return Err(format!(
            "{} field(s) where the header has {}",
            fields.len(),
            names.len()
        ));
    }
    let mut row = Row::default();
    let mut kind = None;
    for (name, field) in names.iter().zip(fields) {
        if name == "event" {
            kind = Some(TraceEventKind::parse(field).ok_or_else(|| {
                format!(
                    "event `{field}` is none of tentative, null, real, absorption, scattering \
                     and escape"
                )
            })?);
            continue;
        }
        // An empty optional field is left out.
        if field.is_empty() && !matches!(name.as_str(), "walk" | "t") {
            continue;
        }
        // `t` may be +∞ (an escape written as a free path to infinity); the rest are finite.
        let value = field
            .parse::<f64>()
            .map_err(|_| format!("{name} `{field}` is not a number"))
            .and_then(|value| {
                if name == "t" && value == f64::INFINITY {
                    Ok(value)
                } else {
                    finite(value, name)
                }
            })?;
        match name.as_str() {
            "walk" => row.walk = finite(value, name)?,
            "t" => row.t = value,
            "u" => row.u = Some(value),
            "sigma_maj" => row.sigma_maj = Some(value),
            "sigma_t" => row.sigma_t = Some(value),
            _ => row.weight = Some(value),
        }
    }
    Ok((row, kind.expect("the header has an event column")))
}

fn json_row(line: &str) -> Result<(Row, TraceEventKind), String> {
    let value: serde_json::Value =
        serde_json::from_str(line).map_err(|error| format!("not a JSON object: {error}"))?;
    let object = value
        .as_object()
        .ok_or_else(|| "not a JSON object".to_owned())?;
    let number = |name: &str| -> Result<Option<f64>, String> {
        match object.get(name) {
            None | Some(serde_json::Value::Null) => Ok(None),
            Some(value) => value
                .as_f64()
                .ok_or_else(|| format!("{name} is not a number"))
                .and_then(|value| finite(value, name))
                .map(Some),
        }
    };
    let required = |name: &str| -> Result<f64, String> {
        number(name)?.ok_or_else(|| format!("no `{name}`: each event has walk, t and event"))
    };
    let event = object
        .get("event")
        .and_then(serde_json::Value::as_str)
        .ok_or_else(|| "no `event`: each event has walk, t and event".to_owned())?;
    let kind = TraceEventKind::parse(event).ok_or_else(|| {
        format!(
            "event `{event}` is none of tentative, null, real, absorption, scattering and escape"
        )
    })?;
    Ok((
        Row {
            walk: required("walk")?,
            t: required("t")?,
            u: number("u")?,
            sigma_maj: number("sigma_maj")?,
            sigma_t: number("sigma_t")?,
            weight: number("weight")?,
        },
        kind,
    ))
}

/// A figure of a contradiction's message: six decimals at most, trailing zeros dropped
/// (`6.2`, not `6.200000`; `0.885714`, not every digit of the double).
struct Figure(f64);

impl std::fmt::Display for Figure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text = format!("{:.6}", self.0);
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            &text
        };
        f.write_str(if text == "-0" { "0" } else { text })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::services::scene::Preset;
    use crate::walk::methods::RunOptions;

    fn step() -> Setup {
        Preset::find("step")
            .unwrap()
            .scene()
            .unwrap()
            .setup(&RunOptions::default())
            .unwrap()
    }

    /// μt of step.json at t.
    fn sigma_t(t: f64) -> f64 {
        step().medium().sigma_t(t)
    }

    #[test]
    fn reads_csv_and_json_lines_and_merges_a_tentative_row_with_its_outcome() {
        let csv = Trace::parse(
            "walk,t,event,u,sigma_maj\n0,0.5,tentative,0.9,3.5\n0,0.5,null,,\n0,1.5,real,0.1,3.5\n0,1.5,scattering,,\n1,4,escape,,\n",
        )
        .unwrap();
        assert_eq!(csv.walks.len(), 2);
        assert_eq!(csv.walks[0].events.len(), 2);
        assert_eq!(csv.walks[0].events[0].kind, TraceEventKind::Null);
        assert_eq!(csv.walks[0].events[0].u, Some(0.9));
        assert_eq!(csv.walks[0].events[1].kind, TraceEventKind::Scattering);
        let json = Trace::parse(
            "{\"walk\": 0, \"t\": 0.5, \"event\": \"null\", \"u\": 0.9}\n{\"walk\": 0, \"t\": 4, \"event\": \"escape\"}\n",
        )
        .unwrap();
        assert_eq!(json.walks[0].events.len(), 2);
        let error = Trace::parse("walk,t\n0,1\n").unwrap_err();
        assert!(error.message.contains("no column `event`"), "{error}");
        let error = Trace::parse("walk,t,event\n0,1,bounce\n").unwrap_err();
        assert_eq!(error.line, 2);
        let error = Trace::parse("{\"walk\": 0, \"event\": \"null\"}\n").unwrap_err();
        assert!(error.message.contains("no `t`"), "{error}");
    }

    /// Each kind of contradiction is found, and a right walk has none.
    #[test]
    fn finds_each_kind_of_contradiction() {
        let setup = step();
        let at = |t: f64| sigma_t(t);
        let right = format!(
            "walk,t,event,u,sigma_maj,sigma_t,weight\n0,0.5,null,0.9,3.5,{},1\n0,1.5,scattering,0.1,3.5,{},1\n1,4,escape,,,,1\n",
            at(0.5),
            at(1.5)
        );
        let trace = Trace::parse(&right).unwrap();
        assert_eq!(trace.contradictions(&setup, Some(Method::Delta)), vec![]);
        let cases: [(String, ContradictionKind); 7] = [
            (
                "0,1.5,null,0.9,3.5,0.6,1\n".into(),
                ContradictionKind::Lookup,
            ),
            (
                format!("0,1.5,null,0.99,2.0,{},1\n", at(1.5)),
                ContradictionKind::MajorantBelow,
            ),
            (
                format!("0,1.5,null,0.1,3.5,{},1\n", at(1.5)),
                ContradictionKind::Decision,
            ),
            (
                format!("0,0.5,absorption,0.9,3.5,{},1\n", at(0.5)),
                ContradictionKind::Decision,
            ),
            ("0,4.5,null,0.9,3.5,,1\n".into(), ContradictionKind::OffRay),
            (
                format!("0,0.5,null,0.9,3.5,{},0.5\n", at(0.5)),
                ContradictionKind::Weight,
            ),
            (
                format!(
                    "0,1.5,absorption,0.1,3.5,{},1\n0,2.0,null,0.9,3.5,{},1\n",
                    at(1.5),
                    at(2.0)
                ),
                ContradictionKind::AfterEnd,
            ),
        ];
        for (rows, kind) in cases {
            let trace =
                Trace::parse(&format!("walk,t,event,u,sigma_maj,sigma_t,weight\n{rows}")).unwrap();
            let found = trace.contradictions(&setup, Some(Method::Delta));
            assert!(
                found.iter().any(|c| c.kind == kind),
                "{kind:?} in {rows}: {found:?}"
            );
            assert!(found.iter().all(|c| c.line >= 2));
        }
        let backwards = Trace::parse("walk,t,event\n0,1.0,null\n0,0.5,null\n").unwrap();
        let found = backwards.contradictions(&setup, None);
        assert!(
            found.iter().any(|c| c.kind == ContradictionKind::Backwards),
            "{found:?}"
        );
        // Ratio tracking's weight: w·(1 − μt/μ̄) after each tentative collision.
        let w = 1.0 - at(0.5) / 3.5;
        let ratio = Trace::parse(&format!(
            "walk,t,event,weight\n0,0.5,null,{w}\n0,4,escape,{w}\n"
        ))
        .unwrap();
        assert_eq!(ratio.contradictions(&setup, Some(Method::Ratio)), vec![]);
        let wrong = Trace::parse("walk,t,event,weight\n0,0.5,null,0.9\n").unwrap();
        assert!(
            wrong
                .contradictions(&setup, Some(Method::Ratio))
                .iter()
                .any(|c| c.kind == ContradictionKind::Weight)
        );
    }

    /// What a right tracker may write is no contradiction: a ratio weight given on the escape
    /// row alone, the tentative collision drawn past L before the escape, float32 positions and
    /// an escape at +∞.
    #[test]
    fn a_right_tracker_written_loosely_is_not_contradicted() {
        let setup = step();
        let at = |t: f64| sigma_t(t);
        let w = (1.0 - at(0.5) / 3.5) * (1.0 - at(1.5) / 3.5);
        let ratio = Trace::parse(&format!(
            "walk,t,event,weight\n0,0.5,null,\n0,1.5,null,\n0,4.7,tentative,\n0,4,escape,{w}\n"
        ))
        .unwrap();
        assert_eq!(ratio.contradictions(&setup, Some(Method::Ratio)), vec![]);
        let float32 = Trace::parse(&format!(
            "walk,t,event,u,sigma_t\n0,0.5,null,0.9,{}\n0,{},escape,,\n1,inf,escape,,\n",
            at(0.5) as f32,
            4.0f32 - f32::EPSILON * 2.0
        ))
        .unwrap();
        assert_eq!(float32.contradictions(&setup, Some(Method::Delta)), vec![]);
        // A u on the threshold, to float32's rounding, decides either way.
        let threshold = at(1.5) / 3.5;
        let edge = Trace::parse(&format!(
            "walk,t,event,u\n0,1.5,null,{}\n",
            threshold * (1.0 - 1e-6)
        ))
        .unwrap();
        assert_eq!(edge.contradictions(&setup, Some(Method::Delta)), vec![]);
    }

    #[test]
    fn animates_the_events_at_the_height_of_their_u() {
        let setup = step();
        let trace = Trace::parse("walk,t,event,u\n0,0.5,null,0.9\n0,1.5,real,0.1\n").unwrap();
        let walks = trace.events_of(&setup);
        assert_eq!(walks[0].len(), 2);
        assert_eq!(walks[0][0].kind, EventKind::Null);
        assert!((walks[0][0].height.unwrap() - 0.9 * 3.5).abs() < 1e-12);
        assert_eq!(walks[0][1].kind, EventKind::Absorption);
    }
}
