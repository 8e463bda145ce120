#![forbid(unsafe_code)]
//! The state the panels share: the scene under edit (a [`Document`]), the method, the animated
//! walk and the accumulation; and what opening, importing, saving and exporting do to them. The
//! model draws nothing: the panels read it and change it through its methods.

use std::collections::VecDeque;
use std::path::Path;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use web_time::Instant;

use super::animation::Animation;
use super::document::{self, Analysis, Document};
use super::engine::{self, Engine};
use super::io;
use nullscope_core::{Method, RunOptions, SceneFile};

/// What is restored on the next start.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Saved {
    /// The last scene.
    pub scene: SceneFile,
    /// The method.
    pub method: Method,
    /// Animation speed, events per second.
    pub speed: f64,
    /// Whether the high-contrast look is on (states saved before it existed read as off).
    #[serde(default)]
    pub high_contrast: bool,
}

/// A message for the user: what a load did, or why it failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    /// The text.
    pub text: String,
    /// Whether it reports a failure.
    pub error: bool,
}

impl Notice {
    /// A failure.
    pub fn error(text: impl Into<String>) -> Self {
        Self {
            text: text.into(),
            error: true,
        }
    }

    /// News.
    pub fn info(text: impl Into<String>) -> Self {
        Self {
            text: text.into(),
            error: false,
        }
    }
}

/// Frame timing, for the status bar and the log.
#[derive(Default)]
pub struct FrameClock {
    /// Milliseconds spent in the app's `ui` per frame, the latest last.
    pub ui_ms: VecDeque<f64>,
    /// Milliseconds of CPU per frame as eframe measures it (ui, tessellation and rendering).
    pub cpu_ms: VecDeque<f64>,
    /// When the log last printed.
    last_log: Option<Instant>,
    /// Frames drawn since the log last printed.
    frames_since_log: u32,
}

impl FrameClock {
    /// Frames a window holds.
    pub const WINDOW: usize = 120;

    /// Adds `value` to a window, dropping the oldest beyond [`Self::WINDOW`].
    pub fn push(queue: &mut VecDeque<f64>, value: f64) {
        queue.push_back(value);
        while queue.len() > Self::WINDOW {
            queue.pop_front();
        }
    }

    /// Mean and maximum of a window.
    pub fn mean_max(queue: &VecDeque<f64>) -> (f64, f64) {
        if queue.is_empty() {
            return (0.0, 0.0);
        }
        let mean = queue.iter().sum::<f64>() / queue.len() as f64;
        let max = queue.iter().copied().fold(0.0, f64::max);
        (mean, max)
    }
}

/// Whether the gesture of a widget ended this frame: its drag stopped or it lost focus.
pub fn gesture_ended(response: &egui::Response) -> bool {
    response.drag_stopped() || response.lost_focus()
}

/// What the widgets that edit one part of the scene did this frame: whether they changed it, and
/// whether the gesture that changes it (dragging a value, typing in a field) ended.
#[derive(Clone, Copy, Debug, Default)]
pub struct WidgetEdit {
    /// A widget changed the value.
    pub changed: bool,
    /// A widget's drag stopped or it lost focus.
    pub ended: bool,
}

impl WidgetEdit {
    /// What one widget did.
    pub fn of(response: &egui::Response) -> Self {
        let mut widgets = Self::default();
        widgets.add(response);
        widgets
    }

    /// Adds what one more widget did.
    pub fn add(&mut self, response: &egui::Response) {
        self.changed |= response.changed();
        self.ended |= gesture_ended(response);
    }
}

/// The state the panels share.
pub struct Model {
    /// The scene under edit: read through [`Model::doc`], changed only through `Model`'s methods,
    /// which bring everything derived up to date.
    doc: Document,
    /// The method walked.
    pub method: Method,
    /// Whether walks are accumulated ("run many").
    pub accumulate: bool,
    /// Whether the plot shows the faded collisions of earlier walks.
    pub show_past_walks: bool,
    /// Whether the accumulation is held while the comparison or the sweep runs: on two cores,
    /// all three at once would slow every frame past 16 ms.
    pub accumulation_held: bool,
    /// The single-walk animation.
    pub animation: Animation,
    /// The accumulation.
    pub engine: Engine,
    /// The component that the plot edits.
    pub active_component: usize,
    /// The last load's outcome.
    pub notice: Option<Notice>,
    /// Frame timing.
    pub frame: FrameClock,
    /// A file dialog to open after this frame (never opened by tests).
    pub file_request: Option<FileRequest>,
    /// A density grid for the volume panel to open on the next frame.
    pub volume_request: Option<VolumeRequest>,
    /// "Copy link" was pressed: the link is made and copied at the end of the frame.
    pub link_request: bool,
    /// The presenter layout: the editing panels and the histogram hidden, the plot, its caption
    /// and the status line left, for a projector.
    pub presenter: bool,
    /// The compact layout, on a window under [`COMPACT_SIZE`] points (a small screen, or a
    /// projector's zoom): the side panel and the statistics shown only on demand, so that the plot
    /// keeps the room it needs. Set by the window's size each frame.
    pub compact: bool,
    /// In the compact layout: whether the side panel (scene, method, majorant) is shown.
    pub show_controls: bool,
    /// In the compact layout: whether the statistics under the plot are shown.
    pub show_statistics: bool,
    /// The high-contrast look for a projector ([`super::palette::Look`]): thick lines, large markers,
    /// black text.
    pub high_contrast: bool,
    analysis: Analysis,
    analysis_key: (u64, Method),
    engine_key: Option<(u64, Method)>,
}

/// The window size, in points, under which the layout is compact: the full layout needs about
/// 1100 × 640 (the side panel's 280 beside a plot of 800, and the plot's rows over a histogram).
pub const COMPACT_SIZE: egui::Vec2 = egui::Vec2::new(1100.0, 640.0);

impl Model {
    /// A model on `doc` with `engine`.
    pub fn new(doc: Document, method: Method, engine: Engine) -> Self {
        let analysis = doc.analyse(method);
        let analysis_key = (doc.revision(), method);
        let mut model = Self {
            doc,
            method,
            accumulate: false,
            show_past_walks: true,
            accumulation_held: false,
            animation: Animation::default(),
            engine,
            active_component: 0,
            notice: None,
            frame: FrameClock::default(),
            file_request: None,
            volume_request: None,
            link_request: false,
            presenter: false,
            compact: false,
            show_controls: false,
            show_statistics: false,
            high_contrast: false,
            analysis,
            analysis_key,
            engine_key: None,
        };
        model.sync();
        model
    }

    /// The scene under edit, its undo history and what the core derives from it.
    pub fn doc(&self) -> &Document {
        &self.doc
    }

    /// What the core says of the method on the scene.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// Whether the method can run on the scene.
    pub fn runnable(&self) -> bool {
        self.analysis.runnable().is_some()
    }

    /// Brings everything derived up to date with the scene and the method: any edit resets the
    /// statistics and the animated walk.
    pub fn sync(&mut self) {
        let key = (self.doc.revision(), self.method);
        if self.analysis_key != key {
            self.analysis = self.doc.analyse(self.method);
            self.analysis_key = key;
        }
        if self.active_component >= self.doc.file().extinction.len() {
            self.active_component = 0;
        }
        let runnable = self.analysis.runnable();
        self.animation.sync(key.0, self.method, runnable);
        if self.engine_key != Some(key) {
            self.engine_key = Some(key);
            self.engine.reset();
        }
        match runnable.filter(|_| self.accumulate && !self.accumulation_held) {
            Some(prepared) if !self.engine.is_running() => {
                if self.engine.wants_recipe() {
                    self.engine
                        .set_recipe(super::walk_worker::recipe(&self.doc, self.method));
                }
                self.engine.resume(std::sync::Arc::clone(prepared));
            }
            None if self.engine.is_running() => self.engine.pause(),
            _ => {}
        }
    }

    /// Replaces the scene (one undo step); an invalid scene changes nothing.
    pub fn edit(&mut self, file: SceneFile) -> Result<(), String> {
        let result = self.doc.edit(file);
        self.sync();
        result
    }

    /// Replaces the scene within a gesture (a drag, typing in one field): one undo step for all.
    pub fn edit_in_gesture(&mut self, file: SceneFile, gesture: &str) -> Result<(), String> {
        let result = self.doc.edit_in_gesture(file, Some(gesture));
        self.sync();
        result
    }

    /// The edit that `widgets` made: `file` replaces the scene within `gesture` when they changed
    /// it (a refused edit changes nothing and the notice says why), and the gesture ends when
    /// their drag stopped or they lost focus.
    pub fn edit_from_widgets(&mut self, widgets: WidgetEdit, file: SceneFile, gesture: &str) {
        if widgets.changed
            && let Err(error) = self.edit_in_gesture(file, gesture)
        {
            self.notice = Some(Notice::error(error));
        }
        if widgets.ended {
            self.end_gesture();
        }
    }

    /// Ends the current gesture: the next edit is a new undo step.
    pub fn end_gesture(&mut self) {
        self.doc.end_gesture();
        self.sync();
    }

    /// Changes the run options (not an undo step); options the core refuses change nothing.
    pub fn set_options(&mut self, options: RunOptions) -> Result<(), String> {
        let result = self.doc.set_options(options);
        self.sync();
        result
    }

    /// Undoes one edit.
    pub fn undo(&mut self) {
        self.doc.undo();
        self.sync();
    }

    /// Redoes one edit.
    pub fn redo(&mut self) {
        self.doc.redo();
        self.sync();
    }

    /// Picks a method.
    pub fn set_method(&mut self, method: Method) {
        self.method = method;
        self.sync();
    }

    /// Loads a preset.
    pub fn load_preset(&mut self, id: &str) {
        let file = nullscope_core::Preset::find(id)
            .ok_or_else(|| format!("no preset `{id}`"))
            .and_then(|preset| preset.file().map_err(|error| error.to_string()));
        let what = match &file {
            Ok(file) => format!("the preset \"{}\"", file.name),
            Err(_) => format!("the preset `{id}`"),
        };
        self.load_file(file, &what);
    }

    /// Loads a scene file from disk; a failed load changes nothing and says why.
    pub fn open_path(&mut self, path: &Path) -> bool {
        let file = nullscope_core::load_scene(path)
            .map(|scene| scene.file)
            .map_err(|error| error.to_string());
        self.load_file(file, &path.display().to_string())
    }

    /// Loads a scene from `text`, a file named `name` (JSON or RON by its extension), as the
    /// browser's file picker reads it; a failed load changes nothing and says why.
    pub fn open_text(&mut self, name: &str, text: &str) -> bool {
        let file = nullscope_core::SceneFormat::from_path(Path::new(name))
            .ok_or_else(|| format!("{name}: unknown scene format; use a .json or .ron file"))
            .and_then(|format| {
                nullscope_core::scene::Scene::parse(text, format)
                    .map(|scene| scene.file)
                    .map_err(|error| format!("{name}: {error}"))
            });
        self.load_file(file, name)
    }

    /// Loads a CSV of `t,μ` rows as the extinction profile; a failed import changes nothing.
    pub fn import_csv_path(&mut self, path: &Path) -> bool {
        let name = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(text) => self.import_csv_text(&name, &text),
            Err(error) => self.load_file(Err(format!("{name}: {error}")), &name),
        }
    }

    /// Loads `text`, a CSV of `t,μ` rows from a file named `name`, as the extinction profile;
    /// a failed import changes nothing.
    pub fn import_csv_text(&mut self, name: &str, text: &str) -> bool {
        let file = nullscope_core::csv::scene_from_csv(text, self.doc.file())
            .map_err(|error| format!("{name}: {error}"));
        self.load_file(file, name)
    }

    /// Loads `file` (or says why it could not be read) as one undoable edit; `what` names where
    /// it came from in the notice. A failed load changes nothing.
    pub fn load_file(&mut self, file: Result<SceneFile, String>, what: &str) -> bool {
        let result = file.and_then(|file| {
            self.doc
                .load(file)
                .map_err(|error| format!("{what}: {error}"))
        });
        self.sync();
        match result {
            Ok(()) => {
                self.notice = Some(Notice::info(format!("loaded {what}")));
                true
            }
            Err(error) => {
                self.notice = Some(Notice::error(format!(
                    "nothing changed, the load failed: {error}"
                )));
                false
            }
        }
    }

    /// Writes the scene to `path` (JSON or RON by extension).
    pub fn save_path(&mut self, path: &Path) -> bool {
        match io::save_scene(self.doc.file(), path) {
            Ok(()) => {
                self.notice = Some(Notice::info(format!("saved {}", path.display())));
                true
            }
            Err(error) => {
                self.notice = Some(Notice::error(error));
                false
            }
        }
    }

    /// Writes the accumulated figures and histogram as CSV to `path`, atomically
    /// ([`nullscope_core::report::accumulation_csv`]); says so, or why not.
    pub fn export_csv_path(&mut self, path: &Path) -> bool {
        let Some(text) = self.accumulation_csv() else {
            return false;
        };
        self.write_export(path, &text)
    }

    /// The accumulated figures and histogram as CSV
    /// ([`nullscope_core::report::accumulation_csv`]); `None`, and the notice says why, before
    /// any walk was accumulated.
    pub fn accumulation_csv(&mut self) -> Option<String> {
        let Some(total) = self.engine.total() else {
            self.notice = Some(Notice::error(
                "nothing to export yet: press \"Run many walks\" first",
            ));
            return None;
        };
        let title = format!("{}, method {}", self.doc.file().name, self.method.name());
        Some(nullscope_core::report::accumulation_csv(
            &title,
            total,
            &self.doc.derived().references,
            &self.analysis.expected,
            self.doc.setup().media(),
        ))
    }

    /// The plot's data as CSV ([`nullscope_core::report::plot_csv`]): `μt`, `μ̄` and `μc` as
    /// drawn, and the events of the walk on screen.
    pub fn plot_csv(&self) -> String {
        let file = self.doc.file();
        let title = format!(
            "{}, method {}, walk {}",
            file.name,
            self.method.name(),
            self.animation.walk_index
        );
        nullscope_core::report::plot_csv(
            &title,
            self.doc.setup(),
            &document::curve_ts(file),
            self.animation.visible(),
        )
    }

    /// Writes [`Model::plot_csv`] to `path`, atomically; says so, or why not.
    pub fn export_plot_csv_path(&mut self, path: &Path) -> bool {
        let text = self.plot_csv();
        self.write_export(path, &text)
    }

    /// Writes an export to `path` atomically, and the notice says so, or why not.
    fn write_export(&mut self, path: &Path, text: &str) -> bool {
        match io::write_atomically(path, text.as_bytes()) {
            Ok(()) => {
                self.notice = Some(Notice::info(format!("exported {}", path.display())));
                true
            }
            Err(error) => {
                self.notice = Some(Notice::error(format!(
                    "{}: not exported: {error}",
                    path.display()
                )));
                false
            }
        }
    }

    /// Starts or stops accumulating walks ("run many").
    pub fn set_accumulate(&mut self, accumulate: bool) {
        self.accumulate = accumulate;
        // Walks that run many go to the histogram and the estimates: a compact layout, which
        // shows them on demand, shows them now.
        if accumulate {
            self.show_statistics = true;
        }
        self.sync();
    }

    /// Forgets the accumulated walks; accumulation, if on, starts again from none.
    pub fn reset_walks(&mut self) {
        self.engine.reset();
        self.sync();
    }

    /// Starts the next animated walk.
    pub fn new_walk(&mut self) {
        if let Some(prepared) = self.analysis.runnable() {
            self.animation.new_walk(prepared);
        }
    }

    /// One frame of work: the animation's clock and the accumulation's slice.
    pub fn tick(&mut self, dt: f64) {
        self.sync();
        if let Some(prepared) = self.analysis.runnable() {
            self.animation.advance(dt, prepared);
        }
        self.engine.pump(engine::UI_SLICE);
        // A fixed number of walks (a link's `walks=`) is in: "Run many walks" is over.
        if self.accumulate && self.engine.limit_reached() {
            self.accumulate = false;
            self.sync();
        }
    }

    /// Whether the app moves on its own and must repaint (slices that the workers finish after
    /// a pause count too).
    pub fn animating(&self) -> bool {
        (self.animation.playing && self.runnable())
            || self.engine.is_running()
            || self.engine.has_slices_in_flight()
    }

    /// What to save.
    pub fn saved(&self) -> Saved {
        Saved {
            scene: self.doc.file().clone(),
            method: self.method,
            speed: self.animation.speed,
            high_contrast: self.high_contrast,
        }
    }
}

/// A density grid for the volume panel to open.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum VolumeRequest {
    /// A file the dialog picked.
    File(std::path::PathBuf),
    /// The shipped cloud, on the scene of its preset ray already on screen (a lesson's step).
    ShippedCloud,
}

/// A file operation the toolbar asked for; the native dialog runs outside the panels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileRequest {
    /// Open a JSON or RON scene.
    Open,
    /// Import a CSV of `t,μ` rows.
    ImportCsv,
    /// Save as JSON or RON.
    Save,
    /// Export the accumulated figures and histogram as CSV.
    ExportCsv,
    /// Export the plot's curves and the walk on screen as CSV.
    ExportPlotCsv,
    /// Export the plot and the histogram as a PNG screenshot.
    ExportPng,
    /// Open a density grid (`.vol`, `.vdb`) in the volume panel.
    OpenVolume,
}

/// Prints the frame timing and the accumulation's rate to stderr, once a second
/// (`NULLSCOPE_FRAME_LOG=1`).
pub fn log_frame(model: &mut Model) {
    let now = Instant::now();
    let due = model
        .frame
        .last_log
        .is_none_or(|last| now.duration_since(last) >= Duration::from_secs(1));
    model.frame.frames_since_log += 1;
    if !due {
        return;
    }
    let frames_per_second = match model.frame.last_log {
        Some(last) => {
            f64::from(model.frame.frames_since_log) / now.duration_since(last).as_secs_f64()
        }
        None => 0.0,
    };
    model.frame.frames_since_log = 0;
    model.frame.last_log = Some(now);
    let (ui_mean, ui_max) = FrameClock::mean_max(&model.frame.ui_ms);
    let (cpu_mean, cpu_max) = FrameClock::mean_max(&model.frame.cpu_ms);
    let walks = model
        .engine
        .total()
        .map_or(0, nullscope_core::Accumulator::walks);
    eprintln!(
        "nullscope frame: {frames_per_second:.0} frames/s, ui {ui_mean:.2} ms (max {ui_max:.2}), cpu {cpu_mean:.2} ms (max {cpu_max:.2}), \
         accumulation {:.3} ms; walks {walks}, {:.3e} walks/s, {:.3e} per core, workers {}, \
         method {}, threaded {}",
        model.engine.pump_ms(),
        model.engine.walks_per_second(),
        model.engine.walks_per_second_per_core(),
        model.engine.workers(),
        model.method,
        model.engine.is_threaded()
    );
}
