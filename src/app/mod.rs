#![forbid(unsafe_code)]
//! The egui explorer: draw an extinction profile, pick a majorant and a method, and watch the
//! tentative, null and real collisions of one walk at a time, or accumulate millions of walks.
//!
//! Every number on screen comes from the tracker core ([`nullscope_core`]); the app only edits
//! scene descriptions, asks the core, and draws. Each panel is a module with a plain state struct
//! and a `ui` function; the state they share is the [`Model`].

pub mod animation;
pub mod background;
pub mod compare_panel;
pub mod convergence_panel;
pub mod document;
pub mod edit;
pub mod engine;
pub mod estimate_view;
pub mod glossary;
pub mod histogram_panel;
pub mod io;
pub mod lesson_panel;
pub mod majorant_panel;
pub mod method_panel;
pub mod palette;
pub mod persist;
pub mod plot;
pub mod scene_panel;
pub mod status_bar;
pub mod sweep_panel;
#[cfg(target_arch = "wasm32")]
pub mod web;

use std::collections::VecDeque;
use std::path::Path;
use std::time::Duration;

use web_time::Instant;

use serde::{Deserialize, Serialize};

use animation::Animation;
use document::{Analysis, Document};
use engine::Engine;
use nullscope_core::{Method, RunOptions, SceneFile};

/// The default zoom: text readable on a projector from the back of a room.
pub const DEFAULT_ZOOM: f32 = 1.25;

/// The scene that `nullscope open` starts the app on.
#[derive(Clone, Debug, PartialEq)]
pub enum StartScene {
    /// A preset, by name.
    Preset(String),
    /// A scene the command line has already read and checked, with where it came from.
    File {
        /// The scene.
        file: SceneFile,
        /// Its source, for the notice ("loaded …").
        source: String,
    },
}

/// How the app starts: on the restored state, or on what the command line asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Startup {
    /// The scene to load over the restored one.
    pub scene: Option<StartScene>,
    /// The method to start with.
    pub method: Option<Method>,
    /// Whether to start accumulating walks.
    pub run_many: bool,
    /// A lesson to follow.
    pub lesson: Option<nullscope_core::lesson::Lesson>,
    /// The lesson's step to open first, from 0.
    pub lesson_step: usize,
    /// Whether to open the comparison window and run every method.
    pub compare: bool,
    /// Whether to open the majorant sweep window.
    pub sweep: bool,
    /// A shared link to restore (scene, method, settings and view), over `scene` and `method`.
    pub link: Option<nullscope_core::link::SceneLink>,
    /// Write a PNG of the plot and the histogram here after `export_after` seconds, then close.
    pub export_png: Option<std::path::PathBuf>,
    /// Seconds to wait before the PNG of `export_png`.
    pub export_after: f64,
    /// The projector's settings to start with.
    pub view: StartView,
    /// Worker threads for run-many (`nullscope open --workers`); `None`: one per core.
    pub workers: Option<usize>,
}

/// The projector's settings the app starts with (`nullscope open --presenter --high-contrast
/// --zoom 1.5`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StartView {
    /// The presenter layout.
    pub presenter: bool,
    /// The high-contrast look.
    pub high_contrast: bool,
    /// The zoom of every text and line, when not the default.
    pub zoom: Option<f32>,
}

/// Opens the app window on the default or restored scene.
#[cfg(not(target_arch = "wasm32"))]
pub fn run() -> anyhow::Result<()> {
    run_with(Startup::default())
}

/// Opens the app window, then applies `startup`.
#[cfg(not(target_arch = "wasm32"))]
pub fn run_with(startup: Startup) -> anyhow::Result<()> {
    if cfg!(all(unix, not(target_os = "macos"))) && !display_available() {
        anyhow::bail!(
            "no display to open the window on: neither DISPLAY nor WAYLAND_DISPLAY is set \
             (`nullscope run` needs none)"
        );
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("nullscope: distance sampling along a ray")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([900.0, 600.0]),
        ..Default::default()
    };
    eframe::run_native(
        "nullscope",
        options,
        Box::new(|cc| {
            let mut app = NullscopeApp::new(cc, startup.workers);
            app.start(&startup);
            Ok(Box::new(app))
        }),
    )
    .map_err(|error| anyhow::anyhow!("the window could not open: {error}"))
}

/// Whether an X11 or Wayland display is named in the environment.
#[cfg(not(target_arch = "wasm32"))]
fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"]
        .iter()
        .any(|name| std::env::var_os(name).is_some_and(|value| !value.is_empty()))
}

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
    const WINDOW: usize = 120;

    fn push(queue: &mut VecDeque<f64>, value: f64) {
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
    /// "Copy link" was pressed: the link is made and copied at the end of the frame.
    pub link_request: bool,
    /// The presenter layout: the editing panels and the histogram hidden, the plot, its caption
    /// and the status line left, for a projector.
    pub presenter: bool,
    /// The high-contrast look for a projector ([`palette::Look`]): thick lines, large markers,
    /// black text.
    pub high_contrast: bool,
    analysis: Analysis,
    analysis_key: (u64, Method),
    engine_key: Option<(u64, Method)>,
}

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
            link_request: false,
            presenter: false,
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

    fn load_file(&mut self, file: Result<SceneFile, String>, what: &str) -> bool {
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
            &self.doc.derived().reference,
            &self.analysis.expected,
            &self.doc.setup().medium,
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
            &plot::curve_ts(file),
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

/// The app: a [`Model`] and one state struct per panel.
pub struct NullscopeApp {
    /// The shared state.
    pub model: Model,
    /// The side panel's scene section.
    pub scene_panel: scene_panel::ScenePanel,
    /// The side panel's majorant section.
    pub majorant_panel: majorant_panel::MajorantPanel,
    /// The side panel's method and walk section.
    pub method_panel: method_panel::MethodPanel,
    /// The central plot and the particle strip.
    pub plot_panel: plot::PlotPanel,
    /// The histogram.
    pub histogram_panel: histogram_panel::HistogramPanel,
    /// The status bar.
    pub status_bar: status_bar::StatusBar,
    /// The lesson bar, when a lesson is open.
    pub lesson_panel: lesson_panel::LessonPanel,
    /// The glossary window.
    pub glossary: glossary::GlossaryWindow,
    /// The comparison window.
    pub compare_panel: compare_panel::ComparePanel,
    /// The majorant sweep window.
    pub sweep_panel: sweep_panel::SweepPanel,
    /// Whether frame times are logged to stderr (`NULLSCOPE_FRAME_LOG=1`).
    log_frames: bool,
    /// Where the state is saved for the next start (none in tests).
    state_file: Option<persist::StateFile>,
    /// The last link copied.
    pub last_link: Option<String>,
    /// Where the plot and the histogram were on the last frame, in points (for the PNG export).
    central_rect: Option<egui::Rect>,
    /// A PNG to write once this many seconds have passed, and then to close (`open
    /// --export-png`).
    scripted_png: Option<(std::path::PathBuf, f64)>,
    /// A zoom to set on the first frame (`nullscope open --zoom`).
    start_zoom: Option<f32>,
    /// The outcome of a PNG export, written by the screenshot's callback.
    png_result: std::sync::Arc<std::sync::Mutex<Option<Result<String, String>>>>,
    /// The browser build's own state: the picked file, the page's fragment and title.
    #[cfg(target_arch = "wasm32")]
    web: WebPage,
}

/// What the browser build tracks of its page.
#[cfg(target_arch = "wasm32")]
#[derive(Default)]
struct WebPage {
    /// A file the browser's picker read, waiting to be loaded.
    picked: web::PickedSlot,
    /// The page's fragment as last seen: a new one (a link pasted into the address bar) is
    /// opened.
    fragment: String,
    /// The page's title as last set.
    title: String,
}

/// The key of the saved state in the browser's local storage.
#[cfg(target_arch = "wasm32")]
const WEB_STATE_KEY: &str = "nullscope-state";

impl NullscopeApp {
    /// The app as eframe creates it: the saved state if there is a readable one, else the
    /// default scene; run-many on `workers` threads (`None`: one per core).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(cc: &eframe::CreationContext<'_>, workers: Option<usize>) -> Self {
        setup_context(&cc.egui_ctx);
        let engine = workers.map_or_else(Engine::threaded, Engine::with_workers);
        Self::with_state_file(persist::StateFile::default_location(), engine)
    }

    /// The app as the browser starts it: the state saved in the page's local storage, if any,
    /// else the default scene. Walks accumulate on the UI thread, in slices within the frame.
    #[cfg(target_arch = "wasm32")]
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        setup_context(&cc.egui_ctx);
        let saved = cc
            .storage
            .and_then(|storage| eframe::get_value::<Saved>(storage, WEB_STATE_KEY));
        Self::with_saved(saved, Engine::time_sliced())
    }

    /// The app on the state in `state_file` (saved there again on exit), with `engine`. A state
    /// that cannot be read is kept aside and the notice says so.
    pub fn with_state_file(state_file: Option<persist::StateFile>, engine: Engine) -> Self {
        let restored = state_file
            .as_ref()
            .map_or(persist::Restored::Missing, persist::StateFile::load);
        let (saved, notice) = match restored {
            persist::Restored::Missing => (None, None),
            persist::Restored::State(saved) => (Some(saved), None),
            persist::Restored::Corrupt { error, kept } => {
                let kept = kept.map_or_else(
                    || "it could not be moved aside".to_owned(),
                    |kept| format!("it is kept as {}", kept.display()),
                );
                let text = format!(
                    "the saved state could not be read ({error}); {kept}, and the default scene \
                     is open"
                );
                (None, Some(Notice::error(text)))
            }
        };
        let mut app = Self::with_saved(saved, engine);
        app.state_file = state_file;
        if notice.is_some() {
            app.model.notice = notice;
        }
        app
    }

    /// The app on a saved state (or the default scene), with `engine`.
    pub fn with_saved(saved: Option<Saved>, engine: Engine) -> Self {
        let mut notice = None;
        let high_contrast = saved.as_ref().is_some_and(|saved| saved.high_contrast);
        let (doc, method, speed) = match saved {
            Some(saved) => match Document::new(saved.scene) {
                Ok(doc) => (doc, saved.method, saved.speed),
                Err(error) => {
                    notice = Some(Notice::error(format!(
                        "the saved scene is not valid ({error}); the default scene is open"
                    )));
                    (Document::default(), saved.method, saved.speed)
                }
            },
            None => (Document::default(), Method::default(), 4.0),
        };
        let mut model = Model::new(doc, method, engine);
        model.high_contrast = high_contrast;
        model.notice = notice;
        model.animation.speed = speed.clamp(0.1, animation::MAX_SPEED);
        Self {
            model,
            scene_panel: Default::default(),
            majorant_panel: Default::default(),
            method_panel: Default::default(),
            plot_panel: Default::default(),
            histogram_panel: Default::default(),
            status_bar: Default::default(),
            lesson_panel: Default::default(),
            glossary: Default::default(),
            compare_panel: Default::default(),
            sweep_panel: Default::default(),
            log_frames: std::env::var_os("NULLSCOPE_FRAME_LOG").is_some(),
            state_file: None,
            last_link: None,
            central_rect: None,
            scripted_png: None,
            start_zoom: None,
            png_result: Default::default(),
            #[cfg(target_arch = "wasm32")]
            web: WebPage::default(),
        }
    }

    /// Applies what the command line asked for: a scene (one that fails to load keeps the
    /// restored scene and says why), a method, and "run many".
    pub fn start(&mut self, startup: &Startup) {
        let model = &mut self.model;
        match &startup.scene {
            Some(StartScene::Preset(name)) => model.load_preset(name),
            Some(StartScene::File { file, source }) => {
                model.load_file(Ok(file.clone()), source);
            }
            None => {}
        }
        if let Some(link) = &startup.link
            && let Err(error) = self.apply_link(link)
        {
            self.model.notice = Some(Notice::error(error));
        }
        let model = &mut self.model;
        // A method given beside a link wins over the link's.
        if let Some(method) = startup.method {
            model.set_method(method);
        }
        if startup.run_many {
            model.set_accumulate(true);
        }
        if startup.compare {
            self.compare_panel.open = true;
            self.compare_panel.start(&self.model);
        }
        self.sweep_panel.open |= startup.sweep;
        self.model.presenter |= startup.view.presenter;
        self.model.high_contrast |= startup.view.high_contrast;
        self.start_zoom = startup.view.zoom;
        if let Some(path) = &startup.export_png {
            self.scripted_png = Some((path.clone(), startup.export_after.max(0.0)));
        }
        if let Some(lesson) = &startup.lesson {
            self.lesson_panel.start(lesson.clone());
            self.lesson_panel.go_to(startup.lesson_step);
        }
    }

    /// The default app with walks accumulated on the UI thread: deterministic, for tests.
    pub fn time_sliced() -> Self {
        Self::with_saved(None, Engine::time_sliced())
    }

    /// Draws the whole app into `ui` and advances its clocks.
    pub fn ui_root(&mut self, ui: &mut egui::Ui) {
        if std::mem::take(&mut self.model.link_request) {
            self.copy_link(ui.ctx());
        }
        let start = Instant::now();
        let Self {
            model,
            scene_panel,
            majorant_panel,
            method_panel,
            plot_panel,
            histogram_panel,
            status_bar,
            lesson_panel,
            glossary,
            compare_panel,
            sweep_panel,
            log_frames,
            state_file: _,
            last_link: _,
            central_rect,
            scripted_png,
            start_zoom,
            png_result,
            #[cfg(target_arch = "wasm32")]
                web: _,
        } = self;
        if let Some(result) = png_result.lock().ok().and_then(|mut result| result.take()) {
            if scripted_png.is_some() {
                // `open --export-png`: done; the outcome goes to stderr and the window closes.
                match &result {
                    Ok(path) => eprintln!("nullscope: exported {path}"),
                    Err(error) => eprintln!("nullscope: {error}"),
                }
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
            model.notice = Some(match result {
                Ok(path) => Notice::info(format!("exported {path}")),
                Err(error) => Notice::error(error),
            });
        }
        if scripted_png.is_some() {
            // A figure for slides: no tooltip where the pointer happens to rest.
            ui.ctx()
                .all_styles_mut(|style| style.interaction.tooltip_delay = f32::INFINITY);
        }
        let png_due = scripted_png.as_mut().and_then(|(path, wait)| {
            *wait -= f64::from(ui.input(|input| input.stable_dt));
            (*wait <= 0.0 && *wait > -1e9).then(|| {
                *wait = -1e10;
                path.clone()
            })
        });
        if let Some(zoom) = start_zoom.take() {
            ui.ctx().set_zoom_factor(zoom);
        }
        let look = palette::Look {
            high_contrast: model.high_contrast,
        };
        if palette::Look::of(ui.ctx()) != look {
            look.set(ui.ctx());
        }
        let dt = f64::from(ui.input(|input| input.stable_dt)).min(0.25);
        shortcuts_ui(ui, model, plot_panel);
        model.tick(dt);

        egui::Panel::top("toolbar").show(ui, |ui| {
            toolbar_ui(
                ui,
                model,
                [
                    &mut compare_panel.open,
                    &mut sweep_panel.open,
                    &mut glossary.open,
                ],
            );
        });
        glossary.ui(ui.ctx());
        compare_panel.ui(ui.ctx(), model);
        sweep_panel.ui(ui.ctx(), model);
        model.accumulation_held = compare_panel.is_running() || sweep_panel.is_running();
        egui::Panel::bottom("status").show(ui, |ui| status_bar.ui(ui, model));
        let presenter = model.presenter;
        if !presenter {
            egui::Panel::left("controls")
                .resizable(true)
                .default_size(350.0)
                .min_size(280.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        // A lesson leads the side panel: its text, then the controls it names, and
                        // the plot keeps the whole width and height of the window's centre.
                        if lesson_panel.is_open() {
                            lesson_panel.ui(ui, model);
                            ui.separator();
                        }
                        scene_panel::preset_ui(ui, model);
                        ui.separator();
                        method_panel.ui(ui, model);
                        ui.separator();
                        majorant_panel.ui(ui, model);
                        ui.separator();
                        scene_panel.ui(ui, model);
                    });
                });
        }
        let central = egui::CentralPanel::default().show(ui, |ui| {
            if !presenter {
                let histogram_height = (ui.available_height() * 0.3).clamp(120.0, 215.0);
                egui::Panel::bottom("histogram")
                    .resizable(true)
                    .default_size(histogram_height)
                    .min_size(110.0)
                    .show(ui, |ui| histogram_panel.ui(ui, model));
            }
            plot_panel.ui(ui, model);
        });
        *central_rect = Some(central.response.rect);
        if let Some(path) = png_due {
            request_png(ui.ctx(), *central_rect, png_result, move |bytes| {
                write_png(&path, bytes)
            });
            ui.ctx().request_repaint();
        } else if scripted_png.is_some() {
            ui.ctx().request_repaint();
        }

        model.sync();
        if model.animating() {
            ui.request_repaint();
        }
        let ui_ms = start.elapsed().as_secs_f64() * 1000.0;
        FrameClock::push(&mut model.frame.ui_ms, ui_ms);
        if *log_frames {
            log_frame(model);
        }
    }
}

/// Writes `bytes` to `path` atomically: what was written, or why not.
fn write_png(path: &Path, bytes: &[u8]) -> Result<String, String> {
    io::write_atomically(path, bytes)
        .map(|()| path.display().to_string())
        .map_err(|error| format!("{}: not exported: {error}", path.display()))
}

/// Asks eframe for a screenshot of the next frame; its callback crops it to `region` (the plot
/// and the histogram), encodes it as PNG, hands the bytes to `write` (a file, or the browser's
/// download), and leaves the outcome in `result` for the next frame's notice.
fn request_png(
    ctx: &egui::Context,
    region: Option<egui::Rect>,
    result: &std::sync::Arc<std::sync::Mutex<Option<Result<String, String>>>>,
    write: impl FnOnce(&[u8]) -> Result<String, String> + Send + 'static,
) {
    let result = std::sync::Arc::clone(result);
    let repaint = ctx.clone();
    let pixels_per_point = ctx.pixels_per_point();
    let callback = egui::ScreenshotCallback::new(move |image| {
        let image = match region {
            Some(rect) => image.region(&rect, Some(pixels_per_point)),
            None => (*image).clone(),
        };
        let outcome = io::png_bytes(&image)
            .map_err(|error| format!("the PNG was not made: {error}"))
            .and_then(|bytes| write(&bytes));
        if let Ok(mut slot) = result.lock() {
            *slot = Some(outcome);
        }
        repaint.request_repaint();
    });
    ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(callback));
}

/// The text before `#scene=` in a link the native app copies.
pub const LINK_BASE: &str = "nullscope:";

impl NullscopeApp {
    /// The link of what is on screen: the scene, the method, its settings and the view.
    pub fn link(&self) -> Result<nullscope_core::link::SceneLink, nullscope_core::link::LinkError> {
        let model = &self.model;
        let settings = model
            .doc()
            .options()
            .settings
            .iter()
            .map(|(key, value)| (key.to_owned(), value))
            .collect();
        Ok(nullscope_core::link::SceneLink {
            scene: model.doc().file().clone(),
            method: Some(model.method.name().to_owned()),
            settings,
            view: nullscope_core::link::LinkView {
                earlier_walks: Some(model.show_past_walks),
                zoom: Some(!self.plot_panel.full_height),
                cells: self.plot_panel.show_cells,
                speed: Some(model.animation.speed),
            },
        })
    }

    /// Restores a link: its scene (one undoable edit), method, settings and view. A setting
    /// this build does not know is left out, and the notice says so.
    pub fn apply_link(&mut self, link: &nullscope_core::link::SceneLink) -> Result<(), String> {
        let model = &mut self.model;
        if !model.load_file(Ok(link.scene.clone()), "the link") {
            return Err(model.notice.as_ref().map_or_else(
                || "the link's scene did not load".to_owned(),
                |n| n.text.clone(),
            ));
        }
        if let Some(name) = &link.method {
            let method = Method::from_name(name).map_err(|error| format!("the link: {error}"))?;
            model.set_method(method);
        }
        let mut options = model.doc().options().clone();
        let mut unknown = Vec::new();
        for (key, &value) in &link.settings {
            match Method::option_spec(key) {
                Some(spec) => {
                    spec.check(value)
                        .map_err(|error| format!("the link: {error}"))?;
                    options.settings.set(spec, value);
                }
                None => unknown.push(key.as_str()),
            }
        }
        model.set_options(options)?;
        let view = &link.view;
        if let Some(earlier_walks) = view.earlier_walks {
            model.show_past_walks = earlier_walks;
        }
        if let Some(zoom) = view.zoom {
            self.plot_panel.full_height = !zoom;
        }
        if view.cells.is_some() {
            self.plot_panel.show_cells = view.cells;
        }
        if let Some(speed) = view.speed.filter(|speed| speed.is_finite() && *speed > 0.0) {
            model.animation.speed = speed.clamp(0.1, animation::MAX_SPEED);
        }
        model.notice = Some(if unknown.is_empty() {
            Notice::info("opened the link")
        } else {
            Notice::info(format!(
                "opened the link; left out the settings this nullscope does not know: {}",
                unknown.join(", ")
            ))
        });
        Ok(())
    }

    /// Makes the link and copies it, saying so (or why not). In a browser the link is the page's
    /// address, and the address bar shows it too.
    fn copy_link(&mut self, ctx: &egui::Context) {
        #[cfg(not(target_arch = "wasm32"))]
        let base = LINK_BASE.to_owned();
        #[cfg(target_arch = "wasm32")]
        let base = web::page_base();
        match self.link().and_then(|link| link.to_link(&base)) {
            Ok(text) => {
                #[cfg(target_arch = "wasm32")]
                if let Some(at) = text.find('#') {
                    self.web.fragment = text[at..].to_owned();
                    web::set_page_fragment(&self.web.fragment);
                }
                self.model.notice = Some(Notice::info(format!(
                    "link copied ({} characters): nullscope open 'LINK' opens it",
                    text.len()
                )));
                ctx.copy_text(text.clone());
                self.last_link = Some(text);
            }
            Err(error) => self.model.notice = Some(Notice::error(error.to_string())),
        }
    }
}

impl eframe::App for NullscopeApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if let Some(cpu) = frame.info().cpu_usage {
            FrameClock::push(&mut self.model.frame.cpu_ms, f64::from(cpu) * 1000.0);
        }
        #[cfg(target_arch = "wasm32")]
        self.web_frame();
        self.ui_root(ui);
        if let Some(request) = self.model.file_request.take() {
            self.file_dialog(request, ui.ctx());
        }
    }

    /// In a browser the state is saved every 10 s (eframe's default is 30 s): a closed tab does
    /// not always say so before it goes.
    #[cfg(target_arch = "wasm32")]
    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(10)
    }

    /// eframe keeps the window's geometry in its own storage; the state goes to the state file,
    /// written atomically (in a browser, to the page's local storage).
    fn save(&mut self, _storage: &mut dyn eframe::Storage) {
        #[cfg(target_arch = "wasm32")]
        eframe::set_value(_storage, WEB_STATE_KEY, &self.model.saved());
        if let Some(state_file) = &self.state_file
            && let Err(error) = state_file.save(&self.model.saved())
        {
            self.model.notice = Some(Notice::error(format!("the state was not saved: {error}")));
        }
    }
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
}

#[cfg(not(target_arch = "wasm32"))]
impl NullscopeApp {
    /// Runs the native file dialog (never from tests: it blocks until the user answers).
    fn file_dialog(&mut self, request: FileRequest, ctx: &egui::Context) {
        match request {
            FileRequest::Open => {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("Scene", &["json", "ron"])
                    .set_title("Open a scene")
                    .pick_file()
                {
                    self.model.open_path(&path);
                }
            }
            FileRequest::ImportCsv => {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("t,μ pairs", &["csv", "txt"])
                    .set_title("Import an extinction profile (CSV of t,μ)")
                    .pick_file()
                {
                    self.model.import_csv_path(&path);
                }
            }
            FileRequest::Save => {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("JSON scene", &["json"])
                    .add_filter("RON scene", &["ron"])
                    .set_title("Save the scene")
                    .set_file_name("scene.json")
                    .save_file()
                {
                    self.model.save_path(&path);
                }
            }
            FileRequest::ExportPng => {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("PNG image", &["png"])
                    .set_title("Export the plot and the histogram")
                    .set_file_name("nullscope.png")
                    .save_file()
                {
                    request_png(ctx, self.central_rect, &self.png_result, move |bytes| {
                        write_png(&path, bytes)
                    });
                }
            }
            FileRequest::ExportCsv => {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("CSV", &["csv"])
                    .set_title("Export the figures and the histogram")
                    .set_file_name("nullscope.csv")
                    .save_file()
                {
                    self.model.export_csv_path(&path);
                }
            }
            FileRequest::ExportPlotCsv => {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("CSV", &["csv"])
                    .set_title("Export the plot's curves and walk")
                    .set_file_name("nullscope-plot.csv")
                    .save_file()
                {
                    self.model.export_plot_csv_path(&path);
                }
            }
        }
    }
}

/// The font sizes and theme: light, high contrast, large.
pub fn setup_context(ctx: &egui::Context) {
    ctx.set_theme(egui::Theme::Light);
    ctx.set_zoom_factor(DEFAULT_ZOOM);
    ctx.all_styles_mut(|style| {
        use egui::{FontFamily, FontId, TextStyle};
        style
            .text_styles
            .insert(TextStyle::Body, FontId::new(15.0, FontFamily::Proportional));
        style.text_styles.insert(
            TextStyle::Button,
            FontId::new(15.0, FontFamily::Proportional),
        );
        style.text_styles.insert(
            TextStyle::Heading,
            FontId::new(19.0, FontFamily::Proportional),
        );
        style.text_styles.insert(
            TextStyle::Small,
            FontId::new(12.0, FontFamily::Proportional),
        );
        style.text_styles.insert(
            TextStyle::Monospace,
            FontId::new(14.0, FontFamily::Monospace),
        );
        style.spacing.item_spacing = egui::vec2(8.0, 5.0);
    });
}

const UNDO: egui::KeyboardShortcut =
    egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Z);
const REDO: egui::KeyboardShortcut = egui::KeyboardShortcut::new(
    egui::Modifiers::COMMAND.plus(egui::Modifiers::SHIFT),
    egui::Key::Z,
);
const REDO_Y: egui::KeyboardShortcut =
    egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Y);

fn shortcuts_ui(ui: &mut egui::Ui, model: &mut Model, plot_panel: &mut plot::PlotPanel) {
    if ui.egui_wants_keyboard_input() {
        return;
    }
    // The more specific shortcut first: Ctrl+Z also matches Ctrl+Shift+Z.
    if ui.input_mut(|input| input.consume_shortcut(&REDO) || input.consume_shortcut(&REDO_Y)) {
        model.redo();
    }
    if ui.input_mut(|input| input.consume_shortcut(&UNDO)) {
        model.undo();
    }
    // Consumed here, before any widget sees them: a focused button would otherwise take Space
    // as a click too, and toggle the animation back.
    let (space, right, new_walk, delete) = ui.input_mut(|input| {
        let none = egui::Modifiers::NONE;
        (
            input.consume_key(none, egui::Key::Space),
            input.consume_key(none, egui::Key::ArrowRight),
            input.consume_key(none, egui::Key::N),
            input.consume_key(none, egui::Key::Delete)
                || input.consume_key(none, egui::Key::Backspace),
        )
    });
    if ui.input_mut(|input| input.consume_key(egui::Modifiers::NONE, egui::Key::F5)) {
        model.presenter = !model.presenter;
    }
    if space {
        model.animation.playing = !model.animation.playing;
    }
    if right {
        model.animation.playing = false;
        if !model.animation.step() {
            model.new_walk();
        }
    }
    if new_walk {
        model.new_walk();
    }
    if delete {
        plot_panel.delete_selected(model);
    }
}

/// The toolbar; `windows` are the open flags of the comparison, the sweep and the glossary.
fn toolbar_ui(ui: &mut egui::Ui, model: &mut Model, windows: [&mut bool; 3]) {
    let [compare, sweep, glossary] = windows;
    // One row at the default zoom on a 1280-point-wide window (the notice is in the status bar);
    // wrapped at a projector's zoom rather than run off the window.
    ui.horizontal_wrapped(|ui| {
        ui.heading("nullscope");
        // The scene's name, cut to a width: the preset box and the window's title carry it too.
        let name = &model.doc().file().name;
        ui.scope(|ui| {
            ui.set_max_width(150.0);
            ui.add(egui::Label::new(egui::RichText::new(name).strong()).truncate())
                .on_hover_text(name.as_str());
        });
        ui.separator();
        if ui
            .button("Open...")
            .on_hover_text("Open a JSON or RON scene file")
            .clicked()
        {
            model.file_request = Some(FileRequest::Open);
        }
        if ui
            .button("Save...")
            .on_hover_text("Save the scene as JSON or RON")
            .clicked()
        {
            model.file_request = Some(FileRequest::Save);
        }
        ui.menu_button("Share", |ui| {
            if ui
                .button("Copy link")
                .on_hover_text(
                    "Copy a link that restores this scene, method, settings and view: `nullscope \
                     open 'LINK'` opens it, and so will the web build",
                )
                .clicked()
            {
                model.link_request = true;
                ui.close();
            }
            if ui
                .button("Export PNG...")
                .on_hover_text("The plot and the histogram as they are on screen, as a PNG image")
                .clicked()
            {
                model.file_request = Some(FileRequest::ExportPng);
                ui.close();
            }
            if ui
                .button("Export plot data (CSV)...")
                .on_hover_text(
                    "The plot's curves (μt, μmaj and μc as drawn) and the events of the walk on \
                     screen, as CSV rows curve,t,value,weight: for pgfplots, gnuplot or pandas",
                )
                .clicked()
            {
                model.file_request = Some(FileRequest::ExportPlotCsv);
                ui.close();
            }
            if ui
                .button("Export CSV...")
                .on_hover_text(
                    "The accumulated figures (T(L) ± σ, lookups and tentative collisions per walk, \
                     with their exact values) and the histogram against its exact density, as CSV",
                )
                .clicked()
            {
                model.file_request = Some(FileRequest::ExportCsv);
                ui.close();
            }
        });
        ui.menu_button("View", |ui| {
            ui.checkbox(&mut model.presenter, "Presenter layout")
                .on_hover_text(
                    "Hide the editing panels and the histogram: the plot, its caption and the \
                     status line fill the screen (F5)",
                );
            ui.checkbox(&mut model.high_contrast, "High contrast")
                .on_hover_text(
                    "For a projector: lines twice as thick, markers half again as large, black \
                     text on white",
                );
            ui.horizontal(|ui| {
                let mut zoom = ui.ctx().zoom_factor();
                let label = ui.label("zoom");
                let response = ui
                    .add(
                        egui::DragValue::new(&mut zoom)
                            .range(0.5..=3.0)
                            .speed(0.01)
                            .custom_formatter(|value, _| format!("{:.0}%", 100.0 * value)),
                    )
                    .labelled_by(label.id)
                    .on_hover_text("Every text and line, larger or smaller (Ctrl + and Ctrl −)");
                if response.changed() {
                    ui.ctx().set_zoom_factor(zoom);
                }
            });
        });
        if ui
            .button("Import CSV...")
            .on_hover_text(
                "Load an extinction profile from a CSV of t,μ rows, as a renderer dumps it",
            )
            .clicked()
        {
            model.file_request = Some(FileRequest::ImportCsv);
        }
        ui.separator();
        if ui
            .add_enabled(model.doc().can_undo(), egui::Button::new("Undo"))
            .on_hover_text("Ctrl+Z")
            .clicked()
        {
            model.undo();
        }
        if ui
            .add_enabled(model.doc().can_redo(), egui::Button::new("Redo"))
            .on_hover_text("Ctrl+Shift+Z")
            .clicked()
        {
            model.redo();
        }
        ui.separator();
        if ui
            .selectable_label(*compare, "Compare")
            .on_hover_text(
                "Every method on this scene side by side: estimate, variance, cost, efficiency",
            )
            .clicked()
        {
            *compare = !*compare;
        }
        if ui
            .selectable_label(*sweep, "Sweep")
            .on_hover_text(
                "The method's variance, cost and efficiency against the majorant's scale and cells",
            )
            .clicked()
        {
            *sweep = !*sweep;
        }
        if ui
            .selectable_label(*glossary, "Glossary")
            .on_hover_text("Every symbol and term on the screen, in one sentence each")
            .clicked()
        {
            *glossary = !*glossary;
        }
    });
}

fn log_frame(model: &mut Model) {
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

#[cfg(target_arch = "wasm32")]
impl NullscopeApp {
    /// Opens the link in the page's address, if it has one and it is new.
    pub fn follow_page_link(&mut self) {
        let fragment = web::page_fragment();
        if fragment == self.web.fragment {
            return;
        }
        self.web.fragment = fragment.clone();
        if !fragment.contains(nullscope_core::link::LINK_KEY) {
            return;
        }
        let opened = nullscope_core::link::SceneLink::parse(&fragment)
            .map_err(|error| format!("the page's link: {error}"))
            .and_then(|link| self.apply_link(&link));
        if let Err(error) = opened {
            self.model.notice = Some(Notice::error(error));
        }
    }

    /// What the browser build does each frame, before the panels: a file the picker read is
    /// loaded, a link pasted into the address bar is opened, and the page's title names the scene
    /// and the method.
    fn web_frame(&mut self) {
        let picked = self.web.picked.lock().ok().and_then(|mut slot| slot.take());
        if let Some(picked) = picked {
            let model = &mut self.model;
            match (&picked.text, picked.request) {
                (Err(error), _) => model.notice = Some(Notice::error(error.clone())),
                (Ok(text), FileRequest::ImportCsv) => {
                    model.import_csv_text(&picked.name, text);
                }
                (Ok(text), _) => {
                    model.open_text(&picked.name, text);
                }
            }
        }
        self.follow_page_link();
        let title = format!(
            "nullscope: {}, {}",
            self.model.doc().file().name,
            self.model.method.name()
        );
        if title != self.web.title {
            web::set_page_title(&title);
            self.web.title = title;
        }
    }

    /// The browser's equivalents of the file dialogs: its file picker to open, a download to
    /// save and export.
    fn file_dialog(&mut self, request: FileRequest, ctx: &egui::Context) {
        let downloaded = |name: &str, outcome: Result<(), String>| match outcome {
            Ok(()) => Notice::info(format!("downloaded {name}")),
            Err(error) => Notice::error(error),
        };
        match request {
            FileRequest::Open | FileRequest::ImportCsv => {
                web::pick_file(request, &self.web.picked, ctx);
            }
            FileRequest::Save => {
                let name = format!("{}.json", file_stem(&self.model.doc().file().name));
                let text = self
                    .model
                    .doc()
                    .file()
                    .to_text(nullscope_core::SceneFormat::Json);
                let outcome = web::download(&name, "application/json", text.as_bytes());
                self.model.notice = Some(downloaded(&name, outcome));
            }
            FileRequest::ExportCsv => {
                if let Some(text) = self.model.accumulation_csv() {
                    let name = "nullscope.csv";
                    let outcome = web::download(name, "text/csv", text.as_bytes());
                    self.model.notice = Some(downloaded(name, outcome));
                }
            }
            FileRequest::ExportPlotCsv => {
                let name = "nullscope-plot.csv";
                let text = self.model.plot_csv();
                let outcome = web::download(name, "text/csv", text.as_bytes());
                self.model.notice = Some(downloaded(name, outcome));
            }
            FileRequest::ExportPng => {
                request_png(ctx, self.central_rect, &self.png_result, |bytes| {
                    web::download("nullscope.png", "image/png", bytes)
                        .map(|()| "nullscope.png (downloaded)".to_owned())
                });
            }
        }
    }
}

/// A file name made of a scene's name: letters, digits, `-` and `_` kept, the rest `-`.
#[cfg(target_arch = "wasm32")]
fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    let stem = stem.trim_matches('-');
    if stem.is_empty() {
        "scene".to_owned()
    } else {
        stem.to_owned()
    }
}
