#![forbid(unsafe_code)]
//! One walk at a time: the events the core recorded, revealed one by one.
//!
//! Each event has a slot of `1/speed` seconds. During the first half of its slot it is "being
//! tested" (the photon flies to it and it is ringed); then it shows its outcome. After the last
//! event the walk lingers, fades into the past walks, and a new one starts.

use std::collections::VecDeque;

use std::sync::Arc;

use nullscope_core::check::Trace;
use nullscope_core::methods::FreePathSample;
use nullscope_core::{Event, EventKind, Method, Prepared, Setup, WalkResult, walk_rng};

/// Seed of the animated walks (the accumulation uses another).
pub const ANIMATION_SEED: u64 = 2018;

/// Past walks kept, fading.
pub const PAST_WALKS: usize = 4;

/// Slots that a finished walk lingers before the next one starts.
const LINGER_SLOTS: f64 = 2.0;

/// Events per second, at most.
pub const MAX_SPEED: f64 = 60.0;

/// The animation of single walks.
pub struct Animation {
    /// Whether time runs.
    pub playing: bool,
    /// Events per second.
    pub speed: f64,
    /// The index of the walk shown (walk `i` draws from `walk_rng(ANIMATION_SEED, i)`).
    pub walk_index: u64,
    /// Its events, as the core recorded them.
    pub trace: Vec<Event>,
    /// What the walk returned.
    pub result: Option<WalkResult>,
    /// How many events are on screen; the last of them is the current one.
    pub revealed: usize,
    /// Time into the current event's slot, in slots: below 0.5 it is being tested.
    pub phase: f64,
    /// Older walks, newest first.
    pub past: VecDeque<Vec<Event>>,
    /// A user's walks played in place of the method's own (`nullscope open SCENE --trace`).
    pub replay: Option<Replay>,
    /// The `(revision, method)` the walk belongs to.
    key: Option<(u64, Method)>,
}

/// A user's trace, played walk by walk as the app plays its own, with what the scene
/// contradicts in each event.
pub struct Replay {
    /// Where it came from, as the controls name it.
    pub source: String,
    /// The trace as read.
    pub trace: Trace,
    /// Each walk's events, drawn as the core's (for the scene revision and method of the key).
    walks: Vec<Vec<Event>>,
    /// Each walk's events' contradictions, joined into one sentence (`None`: none).
    flags: Vec<Vec<Option<String>>>,
    /// Contradictions in all walks.
    pub contradictions: usize,
    /// Walks with one at least.
    pub contradicted_walks: usize,
}

impl Replay {
    /// The replay of `trace`, read from `source`; its events are made when the animation syncs.
    pub fn new(trace: Trace, source: String) -> Self {
        Self {
            source,
            trace,
            walks: Vec::new(),
            flags: Vec::new(),
            contradictions: 0,
            contradicted_walks: 0,
        }
    }

    /// Makes the walks' events and contradictions against `setup`, under `method`'s weight rule.
    fn prepare(&mut self, setup: &Setup, method: Method) {
        if setup.is_chromatic() {
            // A chromatic scene has a μt per channel: the trace is not replayed on it.
            self.walks.clear();
            self.flags.clear();
            self.contradictions = 0;
            self.contradicted_walks = 0;
            return;
        }
        self.walks = self.trace.events_of(setup);
        let found = self.trace.contradictions(setup, Some(method));
        self.flags = self
            .walks
            .iter()
            .map(|events| vec![None; events.len()])
            .collect();
        for contradiction in &found {
            let flag = &mut self.flags[contradiction.walk][contradiction.event];
            let place = format!("line {} of {}: ", contradiction.line, self.source);
            *flag = Some(match flag.take() {
                // The same line named once, its contradictions after it.
                Some(before) if before.starts_with(&place) => {
                    format!("{before}; {}", contradiction.message)
                }
                Some(before) => format!("{before}; {place}{}", contradiction.message),
                None => format!("{place}{}", contradiction.message),
            });
        }
        self.contradictions = found.len();
        self.contradicted_walks = self
            .flags
            .iter()
            .filter(|flags| flags.iter().any(Option::is_some))
            .count();
    }

    /// Walks in the trace.
    pub fn walk_count(&self) -> usize {
        self.trace.walks.len()
    }

    /// Whether its walks are played: not on a chromatic scene.
    pub fn is_playing(&self) -> bool {
        !self.walks.is_empty()
    }

    /// The result of replayed walk `index`, as the animation's controls read it: its end and
    /// its weight there.
    fn result(events: &[Event]) -> WalkResult {
        let last = events.last();
        let sample = last
            .filter(|event| event.kind.is_real() || event.kind == EventKind::Escape)
            .map(|event| FreePathSample {
                distance: event.t,
                weight: event.weight,
                event: event.kind,
            });
        WalkResult {
            estimate: last
                .filter(|event| event.kind == EventKind::Escape)
                .map_or(0.0, |event| event.weight),
            sample,
            tentative: events
                .iter()
                .filter(|event| event.kind != EventKind::Escape)
                .count() as u32,
            lookups: events.len() as u32,
            capped: false,
        }
    }
}

impl Default for Animation {
    fn default() -> Self {
        Self {
            playing: true,
            speed: 4.0,
            walk_index: 0,
            trace: Vec::new(),
            result: None,
            revealed: 0,
            phase: 0.0,
            past: VecDeque::new(),
            replay: None,
            key: None,
        }
    }
}

impl Animation {
    /// Makes sure the walk shown belongs to this scene revision and method; a stale one is
    /// dropped, with the past walks, and a new one recorded (none when the method cannot run).
    pub fn sync(&mut self, revision: u64, method: Method, runnable: Option<&Arc<Prepared>>) {
        let key = Some((revision, method));
        if self.key == key {
            return;
        }
        self.key = key;
        self.past.clear();
        if let Some(prepared) = runnable {
            if let Some(replay) = &mut self.replay {
                replay.prepare(prepared.setup(), method);
            }
            self.record(prepared);
        } else {
            self.trace.clear();
            self.result = None;
            self.revealed = 0;
        }
    }

    /// Plays the trace's walks in place of the method's own; `None` goes back to the method's.
    pub fn set_replay(&mut self, replay: Option<Replay>) {
        self.replay = replay;
        self.walk_index = 0;
        // Re-synced on the next frame: the walk is re-recorded from the replay or the method.
        self.key = None;
    }

    /// The contradiction of each event of the walk shown, when it is a replayed one.
    pub fn flags(&self) -> Option<&[Option<String>]> {
        let replay = self.replay.as_ref()?;
        let count = replay.flags.len();
        (count > 0).then(|| replay.flags[(self.walk_index % count as u64) as usize].as_slice())
    }

    /// The contradiction of the current event, if the walk is replayed and the scene
    /// contradicts it.
    pub fn current_flag(&self) -> Option<&str> {
        let index = self.revealed.checked_sub(1)?;
        self.flags()?.get(index)?.as_deref()
    }

    fn record(&mut self, prepared: &Prepared) {
        if let Some(replay) = &self.replay
            && !replay.walks.is_empty()
        {
            let events = &replay.walks[(self.walk_index % replay.walks.len() as u64) as usize];
            self.trace = events.clone();
            self.result = Some(Replay::result(events));
            self.revealed = 0;
            self.phase = 0.0;
            return;
        }
        let mut rng = walk_rng(ANIMATION_SEED, self.walk_index);
        let mut trace = Vec::new();
        let result = prepared.walk(&mut rng, &mut trace);
        self.trace = trace;
        self.result = Some(result);
        self.revealed = 0;
        self.phase = 0.0;
    }

    /// Starts the next walk; the current one joins the past walks.
    pub fn new_walk(&mut self, prepared: &Prepared) {
        if !self.trace.is_empty() {
            let trace = std::mem::take(&mut self.trace);
            self.past.push_front(trace);
            self.past.truncate(PAST_WALKS);
        }
        self.walk_index += 1;
        self.record(prepared);
    }

    /// Whether every event of the walk is on screen.
    pub fn finished(&self) -> bool {
        self.revealed >= self.trace.len()
    }

    /// Shows the next event with its outcome (the → key). Returns false at the end of a walk.
    pub fn step(&mut self) -> bool {
        if self.finished() {
            return false;
        }
        self.revealed += 1;
        self.phase = 0.5;
        true
    }

    /// The events on screen, in order.
    pub fn visible(&self) -> &[Event] {
        &self.trace[..self.revealed.min(self.trace.len())]
    }

    /// The current event and whether it is still being tested.
    pub fn current(&self) -> Option<(&Event, bool)> {
        let index = self.revealed.checked_sub(1)?;
        self.trace
            .get(index)
            .map(|event| (event, self.phase < 0.5 && event.is_tested()))
    }

    /// Where the photon is: it flies from the previous event to the current one while that one
    /// is tested (the first half of its slot), and is at once at an event that no test decides,
    /// whose outcome the caption already names.
    pub fn photon_t(&self) -> f64 {
        let visible = self.visible();
        let flights: Vec<f64> = visible
            .iter()
            .filter(|event| event.kind.is_flight())
            .map(|event| event.t)
            .collect();
        let Some(&target) = flights.last() else {
            return 0.0;
        };
        let from = flights.len().checked_sub(2).map_or(0.0, |i| flights[i]);
        let progress = if visible
            .last()
            .is_some_and(|event| event.kind.is_flight() && event.is_tested())
        {
            (self.phase / 0.5).clamp(0.0, 1.0)
        } else {
            1.0
        };
        from + (target - from) * progress
    }

    /// Advances time by `dt` seconds; starts a new walk when the current one has lingered.
    /// Returns whether anything moved.
    pub fn advance(&mut self, dt: f64, prepared: &Prepared) -> bool {
        if !self.playing || self.result.is_none() {
            return false;
        }
        self.phase += dt.max(0.0) * self.speed.clamp(0.1, MAX_SPEED);
        // At most a handful of events per frame, so that a long stall does not skip a walk.
        let mut guard = 0;
        while self.phase >= 1.0 && guard < 8 {
            guard += 1;
            if self.finished() {
                if self.phase >= LINGER_SLOTS {
                    self.new_walk(prepared);
                } else {
                    break;
                }
            } else {
                self.revealed += 1;
                self.phase -= 1.0;
            }
        }
        true
    }
}

/// The event log's line on event `index` of a walk of `method`, as drawn.
pub fn log_line(method: Method, index: usize, event: &Event) -> String {
    super::palette::display(&method.info().log_line(index, event))
}
