#![forbid(unsafe_code)]
//! Accumulation: many walks into the histogram and the estimates, without stalling the UI.
//!
//! There is one code path, [`run_slice`]: it runs batches of walks until a time budget is spent
//! and returns what they added, as an [`Accumulator`] to merge. Worker threads (one per core)
//! call it in a loop and send each slice over a channel; where there are no threads (a web
//! build, or a test that wants to be deterministic), the UI thread calls it once per frame with a
//! small budget.
//!
//! The workers share one counter of walk indices: a batch claims the next indices from it and is
//! always run to its end, so the walks counted are exactly `0..n` once every slice is in, however
//! many workers ran them. A pause stops the workers but keeps their last slices; only a reset (or
//! a new start) drops what is in flight.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::time::Duration;

use web_time::Instant;

use nullscope_core::stats::run_range_unkept;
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

/// The most worker threads an engine starts, whatever the machine has.
pub const MAX_WORKERS: usize = 64;

/// What to accumulate.
#[derive(Clone)]
pub struct Job {
    /// Tags the accumulation; slices of an older one are dropped.
    pub generation: u64,
    /// The method, prepared on the scene.
    pub prepared: Arc<Prepared>,
    /// Walk `i` draws from `walk_rng(seed, i)`.
    pub seed: u64,
    /// The index of the next walk to claim, shared by every worker of the accumulation.
    pub next_walk: Arc<AtomicU64>,
}

/// What one slice added.
pub struct Slice {
    /// The accumulation it belongs to.
    pub generation: u64,
    /// Its walks.
    pub accumulator: Accumulator,
    /// How long it ran.
    pub elapsed: Duration,
    /// The CPU time its thread spent on it, where the system has a per-thread clock; else its
    /// wall-clock time.
    pub busy: Duration,
}

/// The calling thread's CPU time, where the system gives it.
fn thread_cpu_time() -> Option<Duration> {
    #[cfg(all(unix, not(target_arch = "wasm32")))]
    {
        cpu_time::ThreadTime::try_now()
            .ok()
            .map(|time| time.as_duration())
    }
    #[cfg(not(all(unix, not(target_arch = "wasm32"))))]
    {
        None
    }
}

/// Runs walks of `job`, each batch claiming the next indices from `job.next_walk`, until
/// `budget` is spent.
pub fn run_slice(job: &Job, budget: Duration) -> Slice {
    let start = Instant::now();
    let cpu_start = thread_cpu_time();
    let setup = job.prepared.setup();
    let mut accumulator = Accumulator::for_setup(setup, HISTOGRAM_BINS);
    let mut batch = FIRST_BATCH_WALKS;
    loop {
        let batch_start = Instant::now();
        let first = job.next_walk.fetch_add(batch, Ordering::Relaxed);
        run_range_unkept(&job.prepared, job.seed, first, batch, &mut accumulator);
        let elapsed = start.elapsed();
        if elapsed >= budget {
            break;
        }
        // Grow the batch while one takes less than an eighth of what is left of the budget.
        if batch_start.elapsed() * 8 < budget - elapsed {
            batch = (batch * 2).min(MAX_BATCH_WALKS);
        }
    }
    let elapsed = start.elapsed();
    let busy = match (cpu_start, thread_cpu_time()) {
        (Some(before), Some(after)) if after >= before => after - before,
        _ => elapsed,
    };
    Slice {
        generation: job.generation,
        accumulator,
        elapsed,
        busy,
    }
}

/// Runs the next `walks` walks of `job` in one batch.
fn run_counted(job: &Job, walks: u64) -> Slice {
    let start = Instant::now();
    let mut accumulator = Accumulator::for_setup(job.prepared.setup(), HISTOGRAM_BINS);
    let first = job.next_walk.fetch_add(walks, Ordering::Relaxed);
    run_range_unkept(&job.prepared, job.seed, first, walks, &mut accumulator);
    let elapsed = start.elapsed();
    Slice {
        generation: job.generation,
        accumulator,
        elapsed,
        busy: elapsed,
    }
}

enum Command {
    /// Run a job.
    Start(Job),
    Stop,
}

/// Where slices are computed.
enum Backend {
    /// Worker threads, one command channel each, and one channel for every slice.
    Threads {
        commands: Vec<Sender<Command>>,
        slices: Receiver<Slice>,
    },
    /// The browser's Web Workers, a chunk of walks at a time, merged in chunk order.
    #[cfg(target_arch = "wasm32")]
    Workers(Box<WebWorkers>),
    /// The UI thread, one slice per frame.
    Sliced {
        /// The job.
        job: Option<Job>,
        /// Walks per slice for a deterministic run (the tests'); `None`: a time budget.
        walks: Option<u64>,
    },
}

/// The page's workers, and the chunks of the current accumulation.
#[cfg(target_arch = "wasm32")]
pub struct WebWorkers {
    pool: super::web_workers::Pool,
    /// The chunks handed out and merged, with each answer's time in its worker.
    order: Option<super::walk_worker::InOrder<(Accumulator, Duration)>>,
    /// What the workers prepare: [`super::walk_worker::recipe`].
    recipe: String,
    /// The accumulation stops after this many walks, when given.
    limit: Option<u64>,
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
    /// The walk counter of the current accumulation (kept across a pause, so that a resume goes
    /// on after every walk claimed before it).
    next_walk: Option<Arc<AtomicU64>>,
    total: Option<Accumulator>,
    /// The running estimate against the walks, since the last reset.
    history: Vec<ConvergencePoint>,
    /// Walks per second over the last second, measured on the slices' own clock.
    rate: RateMeter,
    /// Milliseconds of the UI thread's time per [`Engine::pump`], the latest last.
    pump_ms: std::collections::VecDeque<f64>,
}

impl Default for Engine {
    fn default() -> Self {
        Self::threaded()
    }
}

/// The worker threads for this machine: one per core the system lets the process use.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

impl Engine {
    /// An engine with a worker thread per core (or, if no thread can start, one on the UI
    /// thread). In a browser, a Web Worker per core.
    pub fn threaded() -> Self {
        #[cfg(target_arch = "wasm32")]
        {
            Self::web_workers()
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            Self::with_workers(default_workers())
        }
    }

    /// An engine on the page's Web Workers, one per core; on the UI thread where none starts.
    #[cfg(target_arch = "wasm32")]
    pub fn web_workers() -> Self {
        match super::web_workers::Pool::start() {
            Some(pool) => Self::with_backend(Backend::Workers(Box::new(WebWorkers {
                pool,
                order: None,
                recipe: String::new(),
                limit: None,
            }))),
            None => Self::time_sliced(),
        }
    }

    /// Whether the accumulation has every walk of its limit ([`Engine::set_walk_limit`]).
    pub fn limit_reached(&self) -> bool {
        #[cfg(target_arch = "wasm32")]
        if let Backend::Workers(workers) = &self.backend {
            return workers.order.as_ref().is_some_and(|order| order.done());
        }
        false
    }

    /// Whether the walks need a recipe to run ([`Engine::set_recipe`]): the Web Workers prepare
    /// the method themselves.
    pub fn wants_recipe(&self) -> bool {
        #[cfg(target_arch = "wasm32")]
        {
            matches!(self.backend, Backend::Workers(_))
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            false
        }
    }

    /// What the Web Workers prepare for the next start or resume: [`super::walk_worker::recipe`].
    pub fn set_recipe(&mut self, recipe: String) {
        #[cfg(target_arch = "wasm32")]
        if let Backend::Workers(workers) = &mut self.backend {
            workers.recipe = recipe;
        }
        #[cfg(not(target_arch = "wasm32"))]
        let _ = recipe;
    }

    /// Stops the accumulation after exactly `limit` walks (a link's `walks=`): then its total is,
    /// to the bit, what `nullscope run` gives for as many walks with the same seed. Only the Web
    /// Workers count chunk by chunk; elsewhere it returns false and changes nothing.
    pub fn set_walk_limit(&mut self, limit: Option<u64>) -> bool {
        #[cfg(target_arch = "wasm32")]
        if let Backend::Workers(workers) = &mut self.backend {
            workers.limit = limit;
            return true;
        }
        let _ = limit;
        false
    }

    /// An engine with `workers` worker threads (at least one, at most [`MAX_WORKERS`]); if none
    /// can start, it runs on the UI thread. Fewer start if the system refuses more.
    pub fn with_workers(workers: usize) -> Self {
        let (slice_sender, slices) = mpsc::sync_channel::<Slice>(8);
        let mut commands = Vec::new();
        for index in 0..workers.clamp(1, MAX_WORKERS) {
            let (command_sender, command_receiver) = mpsc::channel::<Command>();
            let slice_sender = slice_sender.clone();
            let spawned = std::thread::Builder::new()
                .name(format!("nullscope-walks-{index}"))
                .spawn(move || worker(&command_receiver, &slice_sender));
            if spawned.is_err() {
                break;
            }
            commands.push(command_sender);
        }
        let backend = if commands.is_empty() {
            Backend::Sliced {
                job: None,
                walks: None,
            }
        } else {
            Backend::Threads { commands, slices }
        };
        Self::with_backend(backend)
    }

    /// An engine that runs on the UI thread, a slice per [`Engine::pump`].
    pub fn time_sliced() -> Self {
        Self::with_backend(Backend::Sliced {
            job: None,
            walks: None,
        })
    }

    /// An engine that runs `walks` walks on the UI thread per [`Engine::pump`], whatever the time
    /// they take: the same statistics on every run, for tests of what the screen shows.
    pub fn counted(walks: u64) -> Self {
        Self::with_backend(Backend::Sliced {
            job: None,
            walks: Some(walks.max(1)),
        })
    }

    fn with_backend(backend: Backend) -> Self {
        Self {
            backend,
            job: None,
            generation: 0,
            next_walk: None,
            total: None,
            history: Vec::new(),
            rate: RateMeter::default(),
            pump_ms: std::collections::VecDeque::new(),
        }
    }

    /// Whether the walks run on worker threads.
    pub fn is_threaded(&self) -> bool {
        match &self.backend {
            Backend::Threads { .. } => true,
            #[cfg(target_arch = "wasm32")]
            Backend::Workers(_) => true,
            Backend::Sliced { .. } => false,
        }
    }

    /// How many threads run walks: the workers, or 1 for the UI thread.
    pub fn workers(&self) -> usize {
        match &self.backend {
            Backend::Threads { commands, .. } => commands.len(),
            #[cfg(target_arch = "wasm32")]
            Backend::Workers(workers) => workers.pool.len(),
            Backend::Sliced { .. } => 1,
        }
    }

    /// Walks claimed so far by the current accumulation: every one of them is in
    /// [`Engine::total`] once its slice has been pumped in.
    pub fn claimed_walks(&self) -> u64 {
        #[cfg(target_arch = "wasm32")]
        if let Backend::Workers(workers) = &self.backend
            && let Some(order) = &workers.order
        {
            return order.claimed_walks();
        }
        self.next_walk
            .as_ref()
            .map_or(0, |next| next.load(Ordering::Relaxed))
    }

    /// Starts accumulating the prepared method from zero, dropping anything older.
    pub fn start(&mut self, prepared: Arc<Prepared>) {
        self.reset();
        self.resume(prepared);
    }

    /// Goes on accumulating the prepared method after the walks already claimed (they must be
    /// of the same method and scene: [`Engine::reset`] on every edit).
    pub fn resume(&mut self, prepared: Arc<Prepared>) {
        let empty = Accumulator::for_setup(prepared.setup(), HISTOGRAM_BINS);
        let total = self.total.get_or_insert(empty);
        let first_walk = total.walks();
        let next_walk = self
            .next_walk
            .get_or_insert_with(|| Arc::new(AtomicU64::new(first_walk)));
        let job = Job {
            generation: self.generation,
            prepared,
            seed: ACCUMULATION_SEED,
            next_walk: Arc::clone(next_walk),
        };
        self.rate = RateMeter::default();
        match &mut self.backend {
            Backend::Threads { commands, .. } => {
                for worker in commands.iter() {
                    // A dead worker only means fewer slices; the UI stays up.
                    let _ = worker.send(Command::Start(job.clone()));
                }
            }
            #[cfg(target_arch = "wasm32")]
            Backend::Workers(workers) => {
                // Chunks go on from the last one handed out (after a pause), else from the walks
                // merged.
                if workers.order.is_none() {
                    let chunk_walks = nullscope_core::stats::chunk_walks(&job.prepared);
                    workers.order = Some(super::walk_worker::InOrder::new(
                        chunk_walks,
                        first_walk / chunk_walks,
                        workers.limit,
                    ));
                }
            }
            Backend::Sliced { job: sliced, .. } => *sliced = Some(job.clone()),
        }
        self.job = Some(job);
    }

    /// Stops accumulating and forgets the statistics (slices in flight are dropped).
    pub fn reset(&mut self) {
        self.pause();
        #[cfg(target_arch = "wasm32")]
        if let Backend::Workers(workers) = &mut self.backend {
            workers.order = None;
        }
        self.generation += 1;
        self.next_walk = None;
        self.total = None;
        self.history.clear();
    }

    /// Stops accumulating, keeping the statistics; the slices the workers are finishing still
    /// count when they arrive.
    pub fn pause(&mut self) {
        self.job = None;
        match &mut self.backend {
            Backend::Threads { commands, .. } => {
                for worker in commands.iter() {
                    let _ = worker.send(Command::Stop);
                }
            }
            // The chunks in flight still come and count; no new one goes out.
            #[cfg(target_arch = "wasm32")]
            Backend::Workers(_) => {}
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

    /// Whether walks the workers claimed are not yet in [`Engine::total`] (after a pause, the
    /// slices they were finishing).
    pub fn has_slices_in_flight(&self) -> bool {
        self.is_threaded()
            && self
                .total
                .as_ref()
                .is_some_and(|total| total.walks() < self.claimed_walks())
    }

    /// Walks per second of wall-clock time, all workers together.
    pub fn walks_per_second(&self) -> f64 {
        self.rate.rate()
    }

    /// Walks per second of a worker's own running time: what one core does.
    pub fn walks_per_second_per_core(&self) -> f64 {
        self.rate.rate_per_core()
    }

    /// The mean of the UI thread's milliseconds per [`Engine::pump`] over the last frames:
    /// merging the workers' slices, or running the UI thread's own slice.
    pub fn pump_ms(&self) -> f64 {
        if self.pump_ms.is_empty() {
            0.0
        } else {
            self.pump_ms.iter().sum::<f64>() / self.pump_ms.len() as f64
        }
    }

    /// Collects what the workers computed (threaded), or computes one slice of at most `budget`
    /// (time-sliced). Call once per frame.
    pub fn pump(&mut self, budget: Duration) {
        let start = Instant::now();
        self.collect(budget);
        self.pump_ms
            .push_back(start.elapsed().as_secs_f64() * 1000.0);
        while self.pump_ms.len() > PUMP_WINDOW {
            self.pump_ms.pop_front();
        }
    }

    fn collect(&mut self, budget: Duration) {
        let generation = self.generation;
        let mut slices = Vec::new();
        #[cfg(target_arch = "wasm32")]
        let mut failure: Option<String> = None;
        match &mut self.backend {
            Backend::Threads {
                slices: receiver, ..
            } => {
                while let Ok(slice) = receiver.try_recv() {
                    slices.push(slice);
                }
            }
            #[cfg(target_arch = "wasm32")]
            Backend::Workers(workers) => {
                failure = workers
                    .collect(generation, self.job.as_ref(), &mut slices)
                    .err();
            }
            Backend::Sliced { job, walks } => {
                if let Some(job) = job {
                    slices.push(match walks {
                        Some(walks) => run_counted(job, *walks),
                        None => run_slice(job, budget),
                    });
                }
            }
        }
        #[cfg(target_arch = "wasm32")]
        if let Some(failure) = failure {
            log::warn!("nullscope: the walks go on on the page's thread: {failure}");
            self.fall_back_to_page();
        }
        for slice in slices {
            if slice.generation != generation {
                continue;
            }
            self.rate
                .add(slice.accumulator.walks(), slice.elapsed, slice.busy);
            if let Some(total) = &mut self.total {
                total.merge(&slice.accumulator);
                #[cfg(target_arch = "wasm32")]
                if let Backend::Workers(workers) = &self.backend
                    && workers.order.as_ref().is_some_and(|order| order.done())
                {
                    // The fixed number of walks is in: the accumulation is over.
                    self.job = None;
                }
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

#[cfg(target_arch = "wasm32")]
impl WebWorkers {
    /// Takes the workers' answers of `generation`, in chunk order, into `slices`, and hands the
    /// next chunks of `job` to the idle workers. An error means the workers cannot go on (one did
    /// not load, or answered what the page cannot read).
    fn collect(
        &mut self,
        generation: u64,
        job: Option<&Job>,
        slices: &mut Vec<Slice>,
    ) -> Result<(), String> {
        if let Some(failure) = self.pool.take_failures().into_iter().next() {
            return Err(failure);
        }
        for answer in self.pool.take_answers() {
            if answer.header.generation != generation || answer.header.skipped {
                continue;
            }
            if let Some(error) = answer.header.error {
                return Err(error);
            }
            let accumulator = Accumulator::from_bytes(&answer.bytes)
                .ok_or("a worker's accumulator did not read back")?;
            let elapsed = Duration::from_secs_f64(answer.header.elapsed_ms.max(0.0) / 1000.0);
            let Some(order) = &mut self.order else {
                continue;
            };
            for (accumulator, elapsed) in order.arrived(answer.header.chunk, (accumulator, elapsed))
            {
                slices.push(Slice {
                    generation,
                    accumulator,
                    elapsed,
                    busy: elapsed,
                });
            }
        }
        let (Some(job), Some(order)) = (job, &mut self.order) else {
            return Ok(());
        };
        for index in self.pool.room() {
            let Some((chunk, first, count)) = order.next_chunk() else {
                break;
            };
            let request = super::walk_worker::ChunkRequest {
                generation,
                chunk,
                first,
                count,
                seed: job.seed,
                bins: HISTOGRAM_BINS,
                recipe: (!self.pool.has_recipe(index, generation)).then(|| self.recipe.clone()),
            };
            if !self.pool.send(index, &request) {
                return Err(format!("worker {index} refused a chunk"));
            }
        }
        Ok(())
    }
}

impl Engine {
    /// Goes on with the walks on the page's thread, from the walks merged so far (the workers'
    /// chunks in flight are dropped): where the workers cannot run.
    #[cfg(target_arch = "wasm32")]
    fn fall_back_to_page(&mut self) {
        let job = self.job.take();
        self.backend = Backend::Sliced {
            job: None,
            walks: None,
        };
        self.generation += 1;
        self.next_walk = None;
        if let Some(job) = job {
            self.resume(job.prepared);
        }
    }
}

/// Frames over which [`Engine::pump_ms`] is averaged.
const PUMP_WINDOW: usize = 120;

/// A worker's loop. A slice the channel has no room for (the UI thread draws slowly) is kept, and
/// the next slices are merged into it: the worker never waits on the UI, and the UI gets fewer,
/// larger slices. Before it obeys a command it hands over what it kept, so that a pause loses no
/// walk.
fn worker(commands: &Receiver<Command>, slices: &SyncSender<Slice>) {
    let mut job: Option<Job> = None;
    let mut kept: Option<Slice> = None;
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
        if let Some(command) = command {
            if let Some(slice) = kept.take()
                && slices.send(slice).is_err()
            {
                return;
            }
            job = match command {
                Command::Start(new_job) => Some(new_job),
                Command::Stop => None,
            };
            continue;
        }
        if let Some(current) = &job {
            let slice = run_slice(current, WORKER_SLICE);
            let slice = match kept.take() {
                Some(mut older) => {
                    older.accumulator.merge(&slice.accumulator);
                    older.elapsed += slice.elapsed;
                    older.busy += slice.busy;
                    older
                }
                None => slice,
            };
            match slices.try_send(slice) {
                Ok(()) => {}
                Err(mpsc::TrySendError::Full(slice)) => kept = Some(slice),
                Err(mpsc::TrySendError::Disconnected(_)) => return,
            }
        }
    }
}

/// Walks per second over a sliding window.
#[derive(Default)]
struct RateMeter {
    samples: std::collections::VecDeque<RateSample>,
}

/// A slice as [`RateMeter`] counts it.
#[derive(Clone, Copy)]
struct RateSample {
    /// When it arrived.
    arrived: Instant,
    walks: u64,
    /// Its wall-clock time.
    elapsed: Duration,
    /// Its thread's CPU time.
    busy: Duration,
}

impl RateMeter {
    fn add(&mut self, walks: u64, elapsed: Duration, busy: Duration) {
        let now = Instant::now();
        self.samples.push_back(RateSample {
            arrived: now,
            walks,
            elapsed,
            busy,
        });
        while let Some(first) = self.samples.front() {
            if now.duration_since(first.arrived) > Duration::from_secs(1) && self.samples.len() > 1
            {
                self.samples.pop_front();
            } else {
                break;
            }
        }
    }

    /// The walks in the window.
    fn walks(&self) -> u64 {
        self.samples.iter().map(|sample| sample.walks).sum()
    }

    /// Walks per second of the slices' own CPU time over the window: one core's rate.
    fn rate_per_core(&self) -> f64 {
        let seconds: f64 = self
            .samples
            .iter()
            .map(|sample| sample.busy.as_secs_f64())
            .sum();
        if seconds > 0.0 {
            self.walks() as f64 / seconds
        } else {
            0.0
        }
    }

    /// Walks per second of wall-clock time over the window (the first slice's own time counts
    /// as the window's start).
    fn rate(&self) -> f64 {
        let (Some(first), Some(last)) = (self.samples.front(), self.samples.back()) else {
            return 0.0;
        };
        let seconds =
            last.arrived.duration_since(first.arrived).as_secs_f64() + first.elapsed.as_secs_f64();
        if seconds > 0.0 {
            self.walks() as f64 / seconds
        } else {
            0.0
        }
    }
}
