#![forbid(unsafe_code)]
//! Accumulation: many walks into the histogram and the estimates, without stalling the UI.
//!
//! There is one code path, [`run_slice`]: it runs batches of walks until a time budget is spent
//! and returns what they added, as an [`Accumulator`] to merge. A worker thread calls it in a
//! loop and sends each slice over a channel; where there are no threads (a web build, or a test
//! that wants to be deterministic), the UI thread calls it once per frame with a small budget.

use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::time::Duration;

use web_time::Instant;

use nullscope_core::stats::{run_range, run_range_spectral};
use nullscope_core::{Accumulator, Prepared};

/// Histogram bins of the free-path distances.
pub const HISTOGRAM_BINS: usize = 64;

/// Walks between two looks at the clock, at first; the batch grows while it is quick.
const FIRST_BATCH_WALKS: u64 = 16;

/// The largest batch.
const MAX_BATCH_WALKS: u64 = 8192;

/// Time budget of one slice on the worker thread.
const WORKER_SLICE: Duration = Duration::from_millis(12);

/// Time budget of one slice on the UI thread, per frame.
pub const UI_SLICE: Duration = Duration::from_millis(6);

/// Seed of the accumulated walks (the animation uses another).
pub const ACCUMULATION_SEED: u64 = 1;

/// What to accumulate.
#[derive(Clone)]
pub struct Job {
    /// Tags the job; slices of an older job are dropped.
    pub generation: u64,
    /// The method, prepared on the scene.
    pub prepared: Arc<Prepared>,
    /// Walk `i` draws from `walk_rng(seed, i)`.
    pub seed: u64,
}

/// What one slice added.
pub struct Slice {
    /// The job it belongs to.
    pub generation: u64,
    /// Its walks.
    pub accumulator: Accumulator,
    /// The index of the next walk to run.
    pub next_walk: u64,
    /// How long it ran.
    pub elapsed: Duration,
}

/// Runs walks of `job` from `*next_walk` on, in batches, until `budget` is spent.
pub fn run_slice(job: &Job, next_walk: &mut u64, budget: Duration) -> Slice {
    let start = Instant::now();
    let setup = job.prepared.setup();
    let mut accumulator = Accumulator::for_setup(setup, HISTOGRAM_BINS);
    let mut batch = FIRST_BATCH_WALKS;
    loop {
        let batch_start = Instant::now();
        if setup.is_chromatic() {
            run_range_spectral(
                &job.prepared,
                job.seed,
                *next_walk,
                batch,
                &mut accumulator,
                |_, _| {},
            );
        } else {
            run_range(
                &job.prepared,
                job.seed,
                *next_walk,
                batch,
                &mut accumulator,
                |_, _| {},
            );
        }
        *next_walk += batch;
        let elapsed = start.elapsed();
        if elapsed >= budget {
            break;
        }
        // Grow the batch while one takes less than an eighth of what is left of the budget.
        if batch_start.elapsed() * 8 < budget - elapsed {
            batch = (batch * 2).min(MAX_BATCH_WALKS);
        }
    }
    Slice {
        generation: job.generation,
        accumulator,
        next_walk: *next_walk,
        elapsed: start.elapsed(),
    }
}

enum Command {
    /// Run a job from this walk index on.
    Start(Job, u64),
    Stop,
}

/// Where slices are computed.
enum Backend {
    /// A worker thread.
    Thread {
        commands: Sender<Command>,
        slices: Receiver<Slice>,
    },
    /// The UI thread, one slice per frame.
    Sliced { job: Option<Job>, next_walk: u64 },
}

/// The running estimate after some number of walks: one point of the convergence plot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergencePoint {
    /// Walks so far.
    pub walks: u64,
    /// The running mean of the per-walk estimate.
    pub mean: f64,
    /// Its standard error.
    pub std_error: f64,
}

/// The convergence history keeps a point each time the walks grow by this factor: a few hundred
/// points from the first slice to 10^12 walks.
const HISTORY_GROWTH: f64 = 1.04;

/// The accumulation of one method on one scene, restarted on every edit.
pub struct Engine {
    backend: Backend,
    job: Option<Job>,
    generation: u64,
    total: Option<Accumulator>,
    /// The running estimate against the walks, since the last reset.
    history: Vec<ConvergencePoint>,
    /// Walks per second over the last second, measured on the slices' own clock.
    rate: RateMeter,
}

impl Default for Engine {
    fn default() -> Self {
        Self::threaded()
    }
}

impl Engine {
    /// An engine with a worker thread (or, if the thread cannot start, one on the UI thread).
    pub fn threaded() -> Self {
        let (commands, command_receiver) = mpsc::channel::<Command>();
        let (slice_sender, slices) = mpsc::sync_channel::<Slice>(8);
        let spawned = std::thread::Builder::new()
            .name("nullscope-walks".into())
            .spawn(move || worker(&command_receiver, &slice_sender));
        let backend = match spawned {
            Ok(_) => Backend::Thread { commands, slices },
            Err(_) => Backend::Sliced {
                job: None,
                next_walk: 0,
            },
        };
        Self::with_backend(backend)
    }

    /// An engine that runs on the UI thread, a slice per [`Engine::pump`].
    pub fn time_sliced() -> Self {
        Self::with_backend(Backend::Sliced {
            job: None,
            next_walk: 0,
        })
    }

    fn with_backend(backend: Backend) -> Self {
        Self {
            backend,
            job: None,
            generation: 0,
            total: None,
            history: Vec::new(),
            rate: RateMeter::default(),
        }
    }

    /// Whether the walks run on a worker thread.
    pub fn is_threaded(&self) -> bool {
        matches!(self.backend, Backend::Thread { .. })
    }

    /// Starts accumulating the prepared method from zero, dropping anything older.
    pub fn start(&mut self, prepared: Arc<Prepared>) {
        self.total = None;
        self.history.clear();
        self.resume(prepared);
    }

    /// Goes on accumulating the prepared method after the walks already counted (they must be
    /// of the same method and scene: [`Engine::reset`] on every edit).
    pub fn resume(&mut self, prepared: Arc<Prepared>) {
        self.generation += 1;
        let empty = Accumulator::for_setup(prepared.setup(), HISTOGRAM_BINS);
        let job = Job {
            generation: self.generation,
            prepared,
            seed: ACCUMULATION_SEED,
        };
        let total = self.total.get_or_insert(empty);
        let first_walk = total.walks();
        self.rate = RateMeter::default();
        match &mut self.backend {
            Backend::Thread { commands, .. } => {
                // A dead worker only means no more slices; the UI stays up.
                let _ = commands.send(Command::Start(job.clone(), first_walk));
            }
            Backend::Sliced {
                job: sliced,
                next_walk,
            } => {
                *sliced = Some(job.clone());
                *next_walk = first_walk;
            }
        }
        self.job = Some(job);
    }

    /// Stops accumulating and forgets the statistics.
    pub fn reset(&mut self) {
        self.pause();
        self.total = None;
        self.history.clear();
    }

    /// Stops accumulating, keeping the statistics.
    pub fn pause(&mut self) {
        self.generation += 1;
        self.job = None;
        match &mut self.backend {
            Backend::Thread { commands, .. } => {
                let _ = commands.send(Command::Stop);
            }
            Backend::Sliced { job, .. } => *job = None,
        }
    }

    /// Whether walks are being accumulated.
    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// The statistics so far, if any walks were asked for since the last reset.
    pub fn total(&self) -> Option<&Accumulator> {
        self.total.as_ref()
    }

    /// The running estimate against the walks since the last reset, at walk counts spaced
    /// evenly on a log scale.
    pub fn history(&self) -> &[ConvergencePoint] {
        &self.history
    }

    /// Walks per second.
    pub fn walks_per_second(&self) -> f64 {
        self.rate.rate()
    }

    /// Collects what the worker computed (threaded), or computes one slice of at most `budget`
    /// (time-sliced). Call once per frame.
    pub fn pump(&mut self, budget: Duration) {
        let generation = self.generation;
        let mut slices = Vec::new();
        match &mut self.backend {
            Backend::Thread {
                slices: receiver, ..
            } => {
                while let Ok(slice) = receiver.try_recv() {
                    slices.push(slice);
                }
            }
            Backend::Sliced { job, next_walk } => {
                if let Some(job) = job {
                    slices.push(run_slice(job, next_walk, budget));
                }
            }
        }
        for slice in slices {
            if slice.generation != generation {
                continue;
            }
            self.rate.add(slice.accumulator.walks(), slice.elapsed);
            if let Some(total) = &mut self.total {
                total.merge(&slice.accumulator);
                let walks = total.walks();
                let due = self
                    .history
                    .last()
                    .is_none_or(|last| walks as f64 >= last.walks as f64 * HISTORY_GROWTH);
                if due && walks > 0 {
                    self.history.push(ConvergencePoint {
                        walks,
                        mean: total.estimate.mean,
                        std_error: total.estimate.std_error(),
                    });
                }
            }
        }
    }
}

fn worker(commands: &Receiver<Command>, slices: &SyncSender<Slice>) {
    let mut job: Option<Job> = None;
    let mut next_walk = 0;
    loop {
        // Idle: block until told what to do. Running: look for news between slices.
        let command = if job.is_some() {
            match commands.try_recv() {
                Ok(command) => Some(command),
                Err(mpsc::TryRecvError::Empty) => None,
                Err(mpsc::TryRecvError::Disconnected) => return,
            }
        } else {
            match commands.recv() {
                Ok(command) => Some(command),
                Err(_) => return,
            }
        };
        match command {
            Some(Command::Start(new_job, first_walk)) => {
                job = Some(new_job);
                next_walk = first_walk;
                continue;
            }
            Some(Command::Stop) => {
                job = None;
                continue;
            }
            None => {}
        }
        if let Some(current) = &job {
            let slice = run_slice(current, &mut next_walk, WORKER_SLICE);
            if slices.send(slice).is_err() {
                return;
            }
        }
    }
}

/// Walks per second over a sliding window.
#[derive(Default)]
struct RateMeter {
    samples: std::collections::VecDeque<(Instant, u64, Duration)>,
}

impl RateMeter {
    fn add(&mut self, walks: u64, elapsed: Duration) {
        let now = Instant::now();
        self.samples.push_back((now, walks, elapsed));
        while let Some(&(time, _, _)) = self.samples.front() {
            if now.duration_since(time) > Duration::from_secs(1) && self.samples.len() > 1 {
                self.samples.pop_front();
            } else {
                break;
            }
        }
    }

    /// Walks per second of wall-clock time over the window (the first slice's own time counts
    /// as the window's start).
    fn rate(&self) -> f64 {
        let (Some(first), Some(last)) = (self.samples.front(), self.samples.back()) else {
            return 0.0;
        };
        let walks: u64 = self.samples.iter().map(|sample| sample.1).sum();
        let seconds = last.0.duration_since(first.0).as_secs_f64() + first.2.as_secs_f64();
        if seconds > 0.0 {
            walks as f64 / seconds
        } else {
            0.0
        }
    }
}
