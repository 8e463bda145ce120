#![forbid(unsafe_code)]
//! The browser build's bench (`wasm32`, the page opened at `#bench`): the scenarios of
//! `nullscope bench` that [`WEB_SCENARIOS`] names, run in the page's Web Workers as the app runs
//! its walks (chunks of `chunk_walks` walks, a queue of them in every worker). For each scenario:
//! a warm-up, then [`MEASURE_SECONDS`] of chunks, and two figures: millions of walks per second
//! per worker (the walks over the workers' own running time) and in all (over the page's clock,
//! from the first chunk sent to the last answer). The page shows them in a table, and its title
//! gives them once every scenario has run, where the browser test reads them.

use std::time::Duration;

use web_time::Instant;

use nullscope_core::Accumulator;
use nullscope_core::link::{LinkView, SceneLink};
use nullscope_core::stats::chunk_walks;

use crate::bench::{ScenarioSpec, WEB_SCENARIOS, scenario_specs};

use super::walk_worker::ChunkRequest;
use super::web_workers::Pool;

/// The page's fragment that opens the bench instead of the app.
pub const BENCH_FRAGMENT: &str = "#bench";

/// Seconds of chunks before the measurement (the engine compiles the module's hot code).
const WARMUP_SECONDS: f64 = 0.5;

/// Seconds of chunks measured per scenario.
pub const MEASURE_SECONDS: f64 = 3.0;

/// Histogram bins of the chunks' accumulators (as in the app).
const BINS: usize = super::engine::HISTOGRAM_BINS;

/// How often the page draws while the bench runs, and how much work each worker has queued: a
/// page drawn by a software WebGL (no GPU) takes most of a core to draw at 30 frames a second,
/// from the workers' cores.
const REPAINT: Duration = Duration::from_millis(500);
const QUEUED_MS: f64 = 1500.0;

/// One scenario's figures.
#[derive(Clone, Debug)]
struct Row {
    name: &'static str,
    description: &'static str,
    walks: u64,
    seconds: f64,
    per_worker: f64,
    in_all: f64,
}

/// Where a scenario's run is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage {
    /// Chunks go out and are not counted.
    WarmingUp,
    /// No chunk goes out until the warm-up's are all back.
    Settling,
    /// Chunks go out and are counted.
    Measuring,
    /// No chunk goes out; the counted ones come back.
    Finishing,
}

/// The run of one scenario.
struct Run {
    spec: ScenarioSpec,
    generation: u64,
    recipe: String,
    chunk_walks: u64,
    next_chunk: u64,
    in_flight: usize,
    stage: Stage,
    stage_started: Instant,
    /// The measured chunks start at this one.
    first_measured: u64,
    walks: u64,
    worker_ms: f64,
    last_answer: Option<Instant>,
}

impl Run {
    fn new(spec: ScenarioSpec, generation: u64) -> Self {
        let prepared = spec.prepare().prepared;
        let recipe = SceneLink {
            scene: spec.scene.clone(),
            method: Some(spec.method.name().to_owned()),
            settings: Default::default(),
            view: LinkView::default(),
        };
        Self {
            generation,
            recipe: serde_json::to_string(&recipe).unwrap_or_default(),
            chunk_walks: chunk_walks(&prepared),
            spec,
            next_chunk: 0,
            in_flight: 0,
            stage: Stage::WarmingUp,
            stage_started: Instant::now(),
            first_measured: u64::MAX,
            walks: 0,
            worker_ms: 0.0,
            last_answer: None,
        }
    }
}

/// The bench page: its workers, the scenarios run and to run.
pub struct BenchApp {
    pool: Option<Pool>,
    queue: Vec<ScenarioSpec>,
    total: usize,
    run: Option<Run>,
    rows: Vec<Row>,
    failure: Option<String>,
    title: String,
    /// Milliseconds from the page's start (its navigation) to the bench's first frame.
    first_frame_ms: f64,
}

impl BenchApp {
    /// The bench with a worker per core; it says so on the page if none starts.
    pub fn new(_cc: &eframe::CreationContext<'_>) -> Self {
        let mut queue: Vec<ScenarioSpec> = scenario_specs()
            .into_iter()
            .filter(|spec| WEB_SCENARIOS.contains(&spec.name))
            .collect();
        queue.reverse();
        let mut pool = Pool::start();
        if let Some(pool) = &mut pool {
            pool.set_queued_ms(QUEUED_MS);
        }
        let failure = pool
            .is_none()
            .then(|| "no Web Worker started: the bench needs them".to_owned());
        Self {
            total: queue.len(),
            pool,
            queue,
            run: None,
            rows: Vec::new(),
            failure,
            title: String::new(),
            first_frame_ms: eframe::web_sys::window()
                .and_then(|window| window.performance())
                .map_or(f64::NAN, |performance| performance.now()),
        }
    }

    /// One step: the answers in, the next chunks out, the next scenario when one is done.
    fn step(&mut self) -> Result<(), String> {
        let Self {
            pool,
            queue,
            run,
            rows,
            ..
        } = self;
        let Some(pool) = pool else {
            return Ok(());
        };
        if let Some(failure) = pool.take_failures().into_iter().next() {
            return Err(failure);
        }
        if run.is_none() {
            let Some(spec) = queue.pop() else {
                return Ok(());
            };
            *run = Some(Run::new(spec, rows.len() as u64 + 1));
        }
        let Some(current) = run.as_mut() else {
            return Ok(());
        };
        for answer in pool.take_answers() {
            if answer.header.generation != current.generation {
                continue;
            }
            if let Some(error) = answer.header.error {
                return Err(format!("{}: {error}", current.spec.name));
            }
            current.in_flight = current.in_flight.saturating_sub(1);
            if answer.header.chunk >= current.first_measured {
                let walks = Accumulator::from_bytes(&answer.bytes)
                    .ok_or("a worker's accumulator did not read back")?
                    .walks();
                current.walks += walks;
                current.worker_ms += answer.header.elapsed_ms;
                current.last_answer = Some(answer.arrived);
            }
        }
        let now = Instant::now();
        let in_stage = now.duration_since(current.stage_started).as_secs_f64();
        match current.stage {
            Stage::WarmingUp if in_stage >= WARMUP_SECONDS => {
                current.stage = Stage::Settling;
            }
            Stage::Settling if current.in_flight == 0 => {
                current.stage = Stage::Measuring;
                current.stage_started = now;
                current.first_measured = current.next_chunk;
            }
            Stage::Measuring if in_stage >= MEASURE_SECONDS => {
                current.stage = Stage::Finishing;
            }
            Stage::Finishing if current.in_flight == 0 => {
                let seconds = current.last_answer.map_or(0.0, |last| {
                    last.duration_since(current.stage_started).as_secs_f64()
                });
                let walks = current.walks as f64;
                rows.push(Row {
                    name: current.spec.name,
                    description: current.spec.description,
                    walks: current.walks,
                    seconds,
                    per_worker: walks / (current.worker_ms / 1000.0) / 1e6,
                    in_all: walks / seconds / 1e6,
                });
                *run = None;
                return Ok(());
            }
            _ => {}
        }
        if matches!(current.stage, Stage::WarmingUp | Stage::Measuring) {
            for index in pool.room() {
                let request = ChunkRequest {
                    generation: current.generation,
                    chunk: current.next_chunk,
                    first: current.next_chunk * current.chunk_walks,
                    count: current.chunk_walks,
                    seed: crate::bench::BENCH_SEED,
                    bins: BINS,
                    recipe: (!pool.has_recipe(index, current.generation))
                        .then(|| current.recipe.clone()),
                };
                if !pool.send(index, &request) {
                    return Err(format!("worker {index} refused a chunk"));
                }
                current.next_chunk += 1;
                current.in_flight += 1;
            }
        }
        Ok(())
    }

    /// The page's title: progress, then every figure (`name per-worker in-all`, M walks/s).
    fn title(&self) -> String {
        let workers = self.pool.as_ref().map_or(0, Pool::len);
        if let Some(failure) = &self.failure {
            return format!("nullscope bench: failed: {failure}");
        }
        if self.rows.len() < self.total {
            return format!(
                "nullscope bench: running {} of {}",
                self.rows.len() + 1,
                self.total
            );
        }
        let figures: Vec<String> = self
            .rows
            .iter()
            .map(|row| format!("{} {:.3} {:.3}", row.name, row.per_worker, row.in_all))
            .collect();
        // Plain ASCII: the browser test reads it through X's window name.
        format!(
            "nullscope bench: done | {workers} workers | first frame {:.0} ms | {}",
            self.first_frame_ms,
            figures.join(" | ")
        )
    }

    fn table_ui(&self, ui: &mut egui::Ui) {
        egui::Grid::new("web_bench_table")
            .striped(true)
            .spacing([24.0, 6.0])
            .show(ui, |ui| {
                ui.strong("scenario");
                ui.strong("M walks/s per worker");
                ui.strong("M walks/s in all");
                ui.strong("walks");
                ui.strong("seconds");
                ui.end_row();
                for row in &self.rows {
                    ui.label(row.name).on_hover_text(row.description);
                    ui.label(format!("{:.3}", row.per_worker));
                    ui.label(format!("{:.3}", row.in_all));
                    ui.label(row.walks.to_string());
                    ui.label(format!("{:.2}", row.seconds));
                    ui.end_row();
                }
            });
    }
}

impl eframe::App for BenchApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        if self.failure.is_none()
            && let Err(error) = self.step()
        {
            self.failure = Some(error);
        }
        let title = self.title();
        if title != self.title {
            log::warn!("{title}");
            super::web::set_page_title(&title);
            self.title = title;
        }
        let workers = self.pool.as_ref().map_or(0, Pool::len);
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("nullscope bench, in the browser");
            ui.label(format!(
                "The scenarios of `nullscope bench` run in {workers} Web Workers (one per core the \
                 browser reports), in chunks of walks as the app runs them: {WARMUP_SECONDS} s of \
                 warm-up, then {MEASURE_SECONDS} s measured. Per worker: the walks over the \
                 workers' own running time. In all: over the page's clock. The page draws twice \
                 a second meanwhile."
            ));
            ui.label(format!(
                "The first frame came {:.0} ms after the page started loading.",
                self.first_frame_ms
            ));
            ui.add_space(8.0);
            self.table_ui(ui);
            ui.add_space(8.0);
            if let Some(failure) = &self.failure {
                ui.colored_label(ui.visuals().error_fg_color, format!("failed: {failure}"));
            } else if let Some(run) = &self.run {
                ui.label(format!(
                    "running {} ({} of {})…",
                    run.spec.name,
                    self.rows.len() + 1,
                    self.total
                ));
            } else if self.rows.len() == self.total {
                ui.label("done");
            }
        });
        if self.failure.is_none() && self.rows.len() < self.total {
            ui.ctx().request_repaint_after(REPAINT);
        }
    }
}
