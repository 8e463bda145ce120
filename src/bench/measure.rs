#![forbid(unsafe_code)]
//! The timing of the benchmark (native only): the throughput of each scenario in tentative
//! collisions per second beside the limit of the hardware, the parallel scaling, and the targets
//! they are held to.
//!
//! Every figure is measured on the calling thread with
//! [`run_range`](nullscope_core::stats::run_range), the same loop that
//! [`nullscope_core::stats::run_parallel`] runs in each chunk, except the parallel-scaling
//! figure, which runs [`run_parallel`] on rayon pools of 1 and 2 threads.
//!
//! The limit is a bare loop that does only the irreducible work of a tentative collision: one
//! uniform sample from the walk generator, one `−ln(1 − u)` step (the same
//! [`unit_exponential`] the walker uses) and one add. Each method's figure is also given as a
//! ratio to it.

use std::hint::black_box;
use std::time::{Duration, Instant};

use serde::Serialize;

use nullscope_core::stats::{Accumulator, run_parallel};
use nullscope_core::walker::{unit_exponential, walk_rng};

use super::scenarios::{
    BENCH_BINS, BENCH_SEED, LONG_PROFILE_SCENARIO, REFERENCE_SCENARIO, Scenario, scenarios,
};

/// Walks of the parallel-scaling figure.
pub const SCALING_WALKS: u64 = 1_000_000;

/// The bare loop: `steps` unit exponential steps from one walk generator, summed. Returns the sum
/// so that nothing is optimised away.
#[inline(never)]
pub fn bare_loop(steps: u64) -> f64 {
    let mut rng = walk_rng(BENCH_SEED, 0);
    let mut t = 0.0;
    for _ in 0..steps {
        t += unit_exponential(&mut rng);
    }
    t
}

/// The same loop with the standard library's `f64::ln`, for comparison with a fast logarithm.
#[inline(never)]
pub fn bare_loop_std_ln(steps: u64) -> f64 {
    let mut rng = walk_rng(BENCH_SEED, 0);
    let mut t = 0.0;
    for _ in 0..steps {
        t += -(1.0 - nullscope_core::walker::uniform(&mut rng)).ln();
    }
    t
}

/// One measured throughput.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Figure {
    /// The scenario's name.
    pub name: String,
    /// What was measured.
    pub description: String,
    /// Median over repetitions of tentative collisions per second, on one core.
    pub tentative_per_second: f64,
    /// The best repetition.
    pub best_tentative_per_second: f64,
    /// Mean tentative collisions per walk.
    pub tentative_per_walk: f64,
    /// Median walks per second.
    pub walks_per_second: f64,
    /// The median over rounds of this figure's rate over the bare loop's in the same round.
    pub ratio_to_limit: f64,
    /// Repetitions measured (one per round).
    pub repetitions: usize,
    /// Tentative collisions per second of each round, for ratios taken round by round.
    #[serde(skip)]
    pub round_rates: Vec<f64>,
}

/// The parallel-scaling figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scaling {
    /// The scenario run.
    pub scenario: String,
    /// Walks per run.
    pub walks: u64,
    /// Best seconds on a pool of 1 thread.
    pub seconds_1_thread: f64,
    /// Best seconds on a pool of 2 threads.
    pub seconds_2_threads: f64,
    /// `seconds_1_thread / seconds_2_threads`.
    pub speedup: f64,
    /// Whether both runs gave the same accumulator, to the last bit.
    pub identical: bool,
}

/// A performance target beside its measured figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Target {
    /// What is measured.
    pub what: String,
    /// The target, in words.
    pub target: String,
    /// The measured figure, in the target's unit.
    pub measured: f64,
    /// Whether the target is met.
    pub met: bool,
}

/// Everything `nullscope bench` measures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// Seconds spent on each figure.
    pub seconds_per_figure: f64,
    /// What the one-core figures are timed with: "thread CPU time" (Linux) or "wall-clock time".
    pub clock: String,
    /// The bare loop with the walker's `−ln(1 − u)`: the limit.
    pub limit_per_second: f64,
    /// The bare loop with the standard library's `ln`, for comparison.
    pub std_ln_limit_per_second: f64,
    /// One figure per scenario.
    pub figures: Vec<Figure>,
    /// Parallel scaling (absent when a filter left out the reference scenario).
    pub scaling: Option<Scaling>,
    /// The targets, each beside its measured figure.
    pub targets: Vec<Target>,
    /// Peak resident memory of this process (Linux `VmHWM`), in bytes.
    pub peak_rss_bytes: Option<u64>,
    /// The volume figures (absent when a filter left them out).
    pub volume: Option<super::volume::VolumeFigures>,
}

/// The CPU time this thread has run, from [`cpu_time::ThreadTime`]
/// (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`, exact to the nanosecond, unlike the scheduler's
/// tick-updated counters); `None` where the system has no such clock.
#[cfg(unix)]
pub fn thread_cpu_seconds() -> Option<f64> {
    cpu_time::ThreadTime::try_now()
        .ok()
        .map(|time| time.as_duration().as_secs_f64())
}

/// The CPU time this thread has run; `None`: this system's clock is not read.
#[cfg(not(unix))]
pub fn thread_cpu_seconds() -> Option<f64> {
    None
}

/// A clock for one thread's work: its CPU time where the system gives it (so that other
/// processes on a shared machine do not count), else wall-clock time.
#[derive(Clone, Copy, Debug)]
struct WorkClock {
    wall: Instant,
    cpu: Option<f64>,
}

impl WorkClock {
    fn start() -> Self {
        Self {
            cpu: thread_cpu_seconds(),
            wall: Instant::now(),
        }
    }

    fn seconds(&self) -> f64 {
        let wall = self.wall.elapsed().as_secs_f64();
        match (self.cpu, thread_cpu_seconds()) {
            (Some(start), Some(now)) if now > start => now - start,
            _ => wall,
        }
    }
}

/// What the one-core figures are timed with.
pub fn clock_name() -> &'static str {
    if thread_cpu_seconds().is_some() {
        "thread CPU time"
    } else {
        "wall-clock time"
    }
}

/// One thing the bench times: `work(first, size)` does `size` units (steps or walks) from
/// `first` on and returns how many elements (steps or tentative collisions) it processed.
struct Timed<'a> {
    work: Box<dyn FnMut(u64, u64) -> u64 + 'a>,
    /// Units per repetition, after calibration.
    size: u64,
    /// Where the next repetition starts.
    offset: u64,
    /// Elements per second of each round's repetition.
    rates: Vec<f64>,
}

impl<'a> Timed<'a> {
    /// Calibrates (and warms up) `work`: its size grows until one repetition takes at least
    /// `min_repetition`.
    fn new(min_repetition: Duration, mut work: impl FnMut(u64, u64) -> u64 + 'a) -> Self {
        let min_repetition = min_repetition.as_secs_f64();
        let mut size: u64 = 256;
        let mut offset: u64 = 0;
        loop {
            let clock = WorkClock::start();
            let elements = work(offset, size);
            offset += size;
            black_box(elements);
            if clock.seconds() >= min_repetition || size >= 1 << 40 {
                break;
            }
            size *= 2;
        }
        Self {
            work: Box::new(work),
            size,
            offset,
            rates: Vec::new(),
        }
    }

    /// Runs one repetition and records its rate.
    fn repeat(&mut self) {
        let clock = WorkClock::start();
        let elements = (self.work)(self.offset, self.size);
        let seconds = clock.seconds();
        self.offset += self.size;
        // A repetition too short for the clock to see counts as none.
        self.rates.push(if seconds > 0.0 {
            elements as f64 / seconds
        } else {
            f64::NAN
        });
    }
}

/// Times every `timed` in rounds, a repetition of each per round, until `budget` is spent (and
/// at least three rounds): a machine whose speed drifts (another guest waking up) then slows
/// every figure of a round alike, and a ratio taken within each round cancels the drift.
fn run_rounds(timed: &mut [Timed<'_>], budget: Duration) {
    let start = Instant::now();
    let mut rounds = 0;
    while start.elapsed() < budget || rounds < 3 {
        for one in timed.iter_mut() {
            one.repeat();
        }
        rounds += 1;
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The median of the finite values.
fn finite_median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut values: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
    median(&mut values)
}

/// The median over rounds of `numerator[r] / denominator[r]`: a ratio of two figures measured
/// side by side, round by round.
pub fn ratio_of_rounds(numerator: &[f64], denominator: &[f64]) -> f64 {
    finite_median(
        numerator
            .iter()
            .zip(denominator)
            .map(|(a, b)| if *b > 0.0 { a / b } else { f64::NAN }),
    )
}

/// Runs [`SCALING_WALKS`] walks of `scenario` with [`run_parallel`] on a pool of `threads`
/// threads, `repetitions` times; returns the best seconds and the last accumulator.
pub fn time_parallel(
    scenario: &Scenario,
    threads: usize,
    walks: u64,
    repetitions: usize,
) -> Result<(f64, Accumulator), rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..repetitions.max(1) {
        let start = Instant::now();
        let accumulator =
            pool.install(|| run_parallel(&scenario.prepared, BENCH_SEED, walks, BENCH_BINS));
        best = best.min(start.elapsed().as_secs_f64());
        last = Some(accumulator);
    }
    let last =
        last.unwrap_or_else(|| Accumulator::new(scenario.prepared.setup().length(), BENCH_BINS));
    Ok((best, last))
}

/// The peak resident memory of this process, from `/proc/self/status` (Linux only).
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    let kilobytes: u64 = line
        .trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kilobytes * 1024)
}

/// Measures everything, spending about `seconds_per_figure` on each figure. With a `filter`, only
/// the scenarios whose name contains it are measured, and the scaling figure only if the
/// reference scenario is among them.
pub fn run_bench(
    seconds_per_figure: f64,
    filter: Option<&str>,
) -> Result<BenchReport, rayon::ThreadPoolBuildError> {
    let budget = Duration::from_secs_f64(seconds_per_figure.max(0.01));
    let all = scenarios();
    let scenarios: Vec<&Scenario> = all
        .iter()
        .filter(|scenario| filter.is_none_or(|text| scenario.name.contains(text)))
        .collect();
    // Every figure is timed in the same rounds, interleaved, for about `budget` each in all.
    let min_repetition = (budget / 20).max(Duration::from_millis(2));
    let mut counts = vec![(0u64, 0u64); scenarios.len()];
    let (limit_rates, std_ln_rates, scenario_rates) = {
        let mut timed = vec![
            Timed::new(min_repetition, |_, steps| {
                black_box(bare_loop(steps));
                steps
            }),
            Timed::new(min_repetition, |_, steps| {
                black_box(bare_loop_std_ln(steps));
                steps
            }),
        ];
        for (scenario, count) in scenarios.iter().zip(counts.iter_mut()) {
            timed.push(Timed::new(min_repetition, move |first, walks| {
                let accumulator = scenario.run_walks(first, walks);
                count.0 += walks;
                count.1 += accumulator.tentative;
                black_box(&accumulator);
                accumulator.tentative
            }));
        }
        run_rounds(&mut timed, budget * (scenarios.len() as u32 + 2));
        let mut rates = timed.into_iter().map(|one| one.rates);
        let limit_rates = rates.next().unwrap_or_default();
        let std_ln_rates = rates.next().unwrap_or_default();
        (limit_rates, std_ln_rates, rates.collect::<Vec<_>>())
    };
    let limit = finite_median(limit_rates.iter().copied());
    let std_ln_limit = finite_median(std_ln_rates.iter().copied());
    let figures: Vec<Figure> = scenarios
        .iter()
        .zip(scenario_rates)
        .zip(counts)
        .map(|((scenario, round_rates), (walks, tentative))| {
            let rate = finite_median(round_rates.iter().copied());
            let best = round_rates
                .iter()
                .copied()
                .filter(|rate| rate.is_finite())
                .fold(0.0, f64::max);
            let tentative_per_walk = tentative as f64 / walks.max(1) as f64;
            Figure {
                name: scenario.name.to_owned(),
                description: scenario.description.to_owned(),
                tentative_per_second: rate,
                best_tentative_per_second: best,
                tentative_per_walk,
                walks_per_second: if tentative_per_walk > 0.0 {
                    rate / tentative_per_walk
                } else {
                    0.0
                },
                ratio_to_limit: ratio_of_rounds(&round_rates, &limit_rates),
                repetitions: round_rates.len(),
                round_rates,
            }
        })
        .collect();
    let scaling = match scenarios
        .iter()
        .find(|scenario| scenario.name == REFERENCE_SCENARIO)
    {
        Some(reference) => {
            // 10⁶ walks take about 0.1 s on one core: the best of several repetitions (about
            // 0.2 s each for both pools, at least 5) keeps a shared machine's hiccups out.
            let repetitions = ((seconds_per_figure / 0.2).ceil() as usize).clamp(5, 20);
            let (seconds_1_thread, one) = time_parallel(reference, 1, SCALING_WALKS, repetitions)?;
            let (seconds_2_threads, two) = time_parallel(reference, 2, SCALING_WALKS, repetitions)?;
            Some(Scaling {
                scenario: reference.name.to_owned(),
                walks: SCALING_WALKS,
                seconds_1_thread,
                seconds_2_threads,
                speedup: seconds_1_thread / seconds_2_threads,
                identical: one == two,
            })
        }
        None => None,
    };
    let mut targets = targets(&figures, &limit_rates, scaling.as_ref());
    let volume = filter
        .is_none_or(|text| "volume".contains(text))
        .then(super::volume::volume_figures)
        .flatten();
    if let Some(volume) = &volume {
        targets.extend(volume_targets(volume));
    }
    Ok(BenchReport {
        seconds_per_figure,
        clock: clock_name().to_owned(),
        limit_per_second: limit,
        std_ln_limit_per_second: std_ln_limit,
        figures,
        scaling,
        targets,
        peak_rss_bytes: peak_rss_bytes(),
        volume,
    })
}

fn targets(figures: &[Figure], limit_rates: &[f64], scaling: Option<&Scaling>) -> Vec<Target> {
    let figure = |name: &str| figures.iter().find(|figure| figure.name == name);
    // A ratio of two figures, taken round by round.
    let ratio = |numerator: &str, denominator: &str| {
        Some(ratio_of_rounds(
            &figure(numerator)?.round_rates,
            &figure(denominator)?.round_rates,
        ))
    };
    let over_limit =
        |name: &str| figure(name).map(|figure| ratio_of_rounds(&figure.round_rates, limit_rates));
    let mut targets = Vec::new();
    if let Some(reference) = figure(REFERENCE_SCENARIO) {
        let rate = reference.tentative_per_second;
        targets.push(Target {
            what:
                "ratio tracking, constant μmaj, 8-point profile: M tentative collisions/s on one core"
                    .to_owned(),
            target: "≥ 50".to_owned(),
            measured: rate / 1e6,
            met: rate >= 50e6,
        });
        let share = over_limit(REFERENCE_SCENARIO).unwrap_or(0.0);
        targets.push(Target {
            what:
                "ratio tracking, constant μmaj, 8-point profile: tentative collisions/s over the bare \
                   loop's"
                    .to_owned(),
            target: "≥ 0.5".to_owned(),
            measured: share,
            met: share >= 0.5,
        });
        // Time per collision of the long profile over the short: the short's rate over the long's.
        if let Some(slowdown) = ratio(REFERENCE_SCENARIO, LONG_PROFILE_SCENARIO) {
            targets.push(Target {
                what:
                    "ratio tracking, constant μmaj: time per tentative collision, 100 000-point over \
                       8-point profile"
                        .to_owned(),
                target: "≤ 1.3".to_owned(),
                measured: slowdown,
                met: slowdown <= 1.3,
            });
        }
    }
    // Round two: every path near the limit, not only ratio tracking.
    for (name, what, at_least) in [
        (
            "delta/constant/8-point",
            "delta tracking, constant μmaj, 8-point profile: tentative collisions/s over the bare \
             loop's",
            0.35,
        ),
        (
            REFERENCE_SCENARIO,
            "ratio tracking, constant μmaj, 8-point profile: tentative collisions/s over the bare \
             loop's (round two)",
            0.75,
        ),
        (
            "ratio/constant/expression",
            "ratio tracking on the expression 1 + 0.8 sin(6t): tentative collisions/s over the \
             bare loop's",
            0.3,
        ),
    ] {
        if let Some(measured) = over_limit(name) {
            targets.push(Target {
                what: what.to_owned(),
                target: format!("≥ {at_least}"),
                measured,
                met: measured >= at_least,
            });
        }
    }
    if let Some(share) = ratio("ratio/grid-64/8-point", REFERENCE_SCENARIO) {
        targets.push(Target {
            what: "ratio tracking under a 64-cell grid: tentative collisions/s over the same \
                   profile's under a constant μmaj"
                .to_owned(),
            target: "≥ 0.5".to_owned(),
            measured: share,
            met: share >= 0.5,
        });
    }
    if let Some(slowdown) = ratio(REFERENCE_SCENARIO, "ratio/constant/100000-point-graded") {
        targets.push(Target {
            what: "ratio tracking, constant μmaj: time per tentative collision, 100 000 unevenly \
                   spread points over 8 points"
                .to_owned(),
            target: "≤ 1.5".to_owned(),
            measured: slowdown,
            met: slowdown <= 1.5,
        });
    }
    if let Some(scaling) = scaling {
        targets.push(Target {
            what: format!(
                "ratio tracking, constant μmaj, 8-point profile: 2-thread speed-up, {} walks, \
                 identical: {}",
                scaling.walks, scaling.identical
            ),
            target: "≥ 1.8".to_owned(),
            measured: scaling.speedup,
            met: scaling.speedup >= 1.8 && scaling.identical,
        });
    }
    targets
}

/// The volume targets beside their figures.
fn volume_targets(figures: &super::volume::VolumeFigures) -> Vec<Target> {
    vec![
        Target {
            what: "volume: load a 256³ float .vol grid (64 MiB), seconds".to_owned(),
            target: "< 1".to_owned(),
            measured: figures.load_seconds,
            met: figures.load_seconds < 1.0,
        },
        Target {
            what: "volume: the exact profile of one ray through the 256³ grid, milliseconds"
                .to_owned(),
            target: "< 1".to_owned(),
            measured: figures.ray_profile_milliseconds,
            met: figures.ray_profile_milliseconds < 1.0,
        },
        Target {
            what: format!(
                "volume: cost map of 256² rays under a 16³ majorant grid on {} thread(s), seconds",
                figures.threads
            ),
            target: "< 1".to_owned(),
            measured: figures.cost_map_seconds,
            met: figures.cost_map_seconds < 1.0,
        },
    ]
}

/// The human-readable form of a bench report.
pub fn report_text(report: &BenchReport) -> String {
    let mut text = String::new();
    text.push_str(&format!(
        "nullscope bench: tentative collisions per second on one core (median of repetitions \
         interleaved in rounds, {:.2} s per figure; ratios are medians of ratios within a round; \
         timed by {}; scaling by wall-clock time)\n\n",
        report.seconds_per_figure, report.clock
    ));
    text.push_str(&format!(
        "{:<42} {:>10} {:>8} {:>10} {:>11}\n",
        "scenario", "M tent/s", "× limit", "tent/walk", "M walks/s"
    ));
    text.push_str(&format!(
        "{:<42} {:>10.1} {:>8.2} {:>10} {:>11}\n",
        "limit: bare loop (u, −ln(1−u), add)",
        report.limit_per_second / 1e6,
        1.0,
        "—",
        "—"
    ));
    text.push_str(&format!(
        "{:<42} {:>10.1} {:>8.2} {:>10} {:>11}\n",
        "  (the same loop with std f64::ln)",
        report.std_ln_limit_per_second / 1e6,
        report.std_ln_limit_per_second / report.limit_per_second,
        "—",
        "—"
    ));
    for figure in &report.figures {
        text.push_str(&format!(
            "{:<42} {:>10.1} {:>8.2} {:>10.3} {:>11.2}\n",
            figure.name,
            figure.tentative_per_second / 1e6,
            figure.ratio_to_limit,
            figure.tentative_per_walk,
            figure.walks_per_second / 1e6
        ));
    }
    if let Some(scaling) = &report.scaling {
        text.push_str(&format!(
            "\nparallel scaling, {} walks of {}: 1 thread {:.3} s, 2 threads {:.3} s, speed-up \
             {:.2}×, results identical: {}\n",
            scaling.walks,
            scaling.scenario,
            scaling.seconds_1_thread,
            scaling.seconds_2_threads,
            scaling.speedup,
            scaling.identical
        ));
    }
    if let Some(volume) = &report.volume {
        text.push_str(&super::volume::volume_text(volume));
    }
    if let Some(bytes) = report.peak_rss_bytes {
        text.push_str(&format!(
            "peak resident memory of this run: {:.1} MB\n",
            bytes as f64 / 1e6
        ));
    }
    text.push_str("\ntargets:\n");
    for target in &report.targets {
        text.push_str(&format!(
            "  {:<4} {:<96} target {:<6} measured {:.3}\n",
            if target.met { "met" } else { "MISS" },
            target.what,
            target.target,
            target.measured
        ));
    }
    text
}
