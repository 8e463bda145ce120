#![forbid(unsafe_code)]
//! The egui explorer: draw an extinction profile, pick a majorant and a method, and watch the
//! tentative, null and real collisions of one walk at a time, or accumulate millions of walks.
//!
//! Every number on screen comes from the tracker core ([`nullscope_core`]); the app only edits
//! scene descriptions, asks the core, and draws. Each panel is a module with a plain state struct
//! and a `ui` function; the state they share is the [`Model`] (`model.rs`). This file is the
//! shell: it starts the app, lays the panels out, and hands files, links and saves to the modules
//! that do them (`files.rs`, `share.rs`, `persist.rs`); the toolbar and the shortcuts are
//! `toolbar.rs`'s, the start-up settings `startup.rs`'s.

pub mod animation;
pub mod background;
pub mod compare_panel;
pub mod convergence_panel;
pub mod document;
pub mod edit;
pub mod engine;
pub mod estimate_view;
pub mod files;
pub mod glossary;
pub mod histogram_panel;
pub mod io;
pub mod lesson_panel;
pub mod light_panel;
pub mod majorant_panel;
pub mod method_panel;
pub mod model;
pub mod palette;
pub mod persist;
pub mod plot;
pub mod scene_panel;
pub mod scroll_note;
pub mod share;
pub mod side_by_side;
pub mod startup;
pub mod status_bar;
pub mod sweep_panel;
pub mod toolbar;
pub mod volume_panel;
pub mod walk_worker;
#[cfg(target_arch = "wasm32")]
pub mod web;
#[cfg(target_arch = "wasm32")]
pub mod web_bench;
#[cfg(target_arch = "wasm32")]
pub mod web_workers;
pub mod window_area;

use web_time::Instant;

use document::Document;
use engine::Engine;
use nullscope_core::Method;

pub use model::{
    FileRequest, FrameClock, Model, Notice, Saved, WidgetEdit, gesture_ended, log_frame,
};
pub use share::LINK_BASE;
pub use startup::{DEFAULT_ZOOM, StartScene, StartView, StartVolume, Startup, setup_context};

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
    /// The side-by-side window (A/B).
    pub side_by_side: side_by_side::SideBySidePanel,
    /// The volume panel: a density grid and the ray through it.
    pub volume_panel: volume_panel::VolumePanel,
    /// Whether frame times are logged to stderr (`NULLSCOPE_FRAME_LOG=1`).
    log_frames: bool,
    /// Where the state is saved for the next start (none in tests).
    state_file: Option<persist::StateFile>,
    /// The last link copied.
    pub last_link: Option<String>,
    /// The PNG export: where the plot and the histogram were on the last frame, and the last
    /// export's outcome.
    png: files::PngExport,
    /// A PNG to write once this many seconds have passed, and then to close (`open
    /// --export-png`).
    scripted_png: Option<(std::path::PathBuf, f64)>,
    /// A zoom to set on the first frame (`nullscope open --zoom`).
    start_zoom: Option<f32>,
    /// Whether the window is to fit its screen on the first frame that knows the screen's size
    /// (a first start; later ones restore the size it was closed at).
    fit_screen: bool,
    /// The browser build's own state: the picked file, the page's fragment and title.
    #[cfg(target_arch = "wasm32")]
    web: WebPage,
}

/// What the browser build tracks of its page.
#[cfg(target_arch = "wasm32")]
#[derive(Default)]
struct WebPage {
    /// A file the browser's picker read, waiting to be loaded.
    picked: files::PickedSlot,
    /// The page's fragment as last seen: a new one (a link pasted into the address bar) is
    /// opened.
    fragment: String,
    /// The page's title as last set.
    title: String,
    /// A link's fixed number of walks (`&walks=N`): its frames and its pace, from its start.
    fixed_run: Option<FixedRun>,
}

/// The frames drawn while a link's fixed number of walks accumulates, and how fast they came: the
/// browser test reads them from the page's title (frames under 16 ms, the walks in all).
#[cfg(target_arch = "wasm32")]
struct FixedRun {
    started: Instant,
    frames: u32,
    ms_sum: f64,
    ms_max: f64,
    /// Once every walk is in: ` · frames M ms, at most X (K) · R M walks/s`.
    summary: Option<String>,
}

#[cfg(target_arch = "wasm32")]
impl FixedRun {
    fn new() -> Self {
        Self {
            started: Instant::now(),
            frames: 0,
            ms_sum: 0.0,
            ms_max: 0.0,
            summary: None,
        }
    }

    /// One frame, `frame_ms` of the page's time (eframe's measure of the last frame), until the
    /// run is `done` after `walks` walks.
    fn frame(&mut self, frame_ms: Option<f64>, done: bool, walks: u64) {
        if self.summary.is_some() {
            return;
        }
        if done {
            let seconds = self.started.elapsed().as_secs_f64();
            let mean = self.ms_sum / f64::from(self.frames.max(1));
            self.summary = Some(format!(
                " · frames {mean:.1} ms, at most {:.1} ({}) · {:.2} M walks/s",
                self.ms_max,
                self.frames,
                walks as f64 / seconds / 1e6
            ));
        } else if let Some(ms) = frame_ms {
            self.frames += 1;
            self.ms_sum += ms;
            self.ms_max = self.ms_max.max(ms);
        }
    }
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
        let mut app = Self::with_state_file(persist::StateFile::default_location(), engine);
        // eframe keeps the window's place under this key once it has closed once; before that,
        // the window fits the screen it opens on.
        app.fit_screen = cc
            .storage
            .is_none_or(|storage| storage.get_string("window").is_none());
        app
    }

    /// The app as the browser starts it: the state saved in the page's local storage, if any,
    /// else the default scene. Walks accumulate in Web Workers, one per core (on the page's
    /// thread, in slices within the frame, where none starts).
    #[cfg(target_arch = "wasm32")]
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        setup_context(&cc.egui_ctx);
        let saved = cc
            .storage
            .and_then(|storage| eframe::get_value::<Saved>(storage, WEB_STATE_KEY));
        Self::with_saved(saved, Engine::web_workers())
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
            side_by_side: Default::default(),
            volume_panel: Default::default(),
            log_frames: std::env::var_os("NULLSCOPE_FRAME_LOG").is_some(),
            state_file: None,
            last_link: None,
            png: files::PngExport::default(),
            scripted_png: None,
            start_zoom: None,
            fit_screen: false,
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
        if let Some(volume) = &startup.volume {
            self.volume_panel.start(&mut self.model, volume);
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
        if let Some((trace, source)) = &startup.replay {
            model
                .animation
                .set_replay(Some(animation::Replay::new(trace.clone(), source.clone())));
            model.notice = Some(Notice::info(format!(
                "replaying {source} ({} walks)",
                trace.walks.len()
            )));
        }
        if startup.compare {
            self.compare_panel.open = true;
            self.compare_panel.start(&self.model);
        }
        self.sweep_panel.open |= startup.sweep;
        if let Some(sides) = startup.side_by_side {
            self.side_by_side.open = true;
            self.side_by_side.sides = sides;
        }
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
            side_by_side,
            volume_panel,
            log_frames,
            state_file: _,
            last_link: _,
            png,
            scripted_png,
            start_zoom,
            fit_screen,
            #[cfg(target_arch = "wasm32")]
                web: _,
        } = self;
        if *fit_screen && let Some(monitor) = ui.ctx().input(|input| input.viewport().monitor_size)
        {
            *fit_screen = false;
            // Maximised where a window manager does it; the screen's size where none does (the
            // monitor's size is in unzoomed points, the window's in zoomed ones).
            let ctx = ui.ctx();
            ctx.send_viewport_cmd(egui::ViewportCommand::OuterPosition(egui::Pos2::ZERO));
            ctx.send_viewport_cmd(egui::ViewportCommand::InnerSize(
                monitor / ctx.zoom_factor(),
            ));
            ctx.send_viewport_cmd(egui::ViewportCommand::Maximized(true));
        }
        if let Some(result) = png.take_outcome() {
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
        toolbar::shortcuts_ui(ui, model, plot_panel);
        model.tick(dt);

        let toolbar = egui::Panel::top("toolbar").show(ui, |ui| {
            toolbar::toolbar_ui(
                ui,
                model,
                [
                    &mut compare_panel.open,
                    &mut sweep_panel.open,
                    &mut side_by_side.open,
                    &mut glossary.open,
                    &mut volume_panel.open,
                ],
            );
        });
        let mut area = ui.ctx().content_rect();
        area.min.y = toolbar.response.rect.bottom();
        window_area::set(ui.ctx(), area);
        glossary.ui(ui.ctx());
        compare_panel.ui(ui.ctx(), model);
        sweep_panel.ui(ui.ctx(), model);
        side_by_side.ui(ui.ctx(), model);
        match model.volume_request.take() {
            Some(model::VolumeRequest::File(path)) => volume_panel.open_path(model, &path),
            Some(model::VolumeRequest::ShippedCloud) => volume_panel.show_shipped_cloud(model),
            None => {}
        }
        model.accumulation_held =
            compare_panel.is_running() || sweep_panel.is_running() || side_by_side.is_running();
        let status = egui::Panel::bottom("status").show(ui, |ui| status_bar.ui(ui, model));
        window_area::set_status_top(ui.ctx(), status.response.rect.top());
        let presenter = model.presenter;
        let screen = ui.ctx().content_rect().size();
        model.compact = screen.x < model::COMPACT_SIZE.x || screen.y < model::COMPACT_SIZE.y;
        // Docked at the right, between the toolbar and the status bar.
        volume_panel.ui(ui, model);
        let (show_controls, show_statistics) = match (presenter, model.compact) {
            (true, _) => (false, false),
            (false, true) => (model.show_controls, model.show_statistics),
            (false, false) => (true, true),
        };
        // A lesson keeps its place in the side panel in every layout but the presenter's.
        let show_lesson = !presenter && lesson_panel.is_open();
        if show_controls || show_lesson {
            // A compact screen keeps the side panel to a third of its width, the rest for the
            // plot: its texts wrap, and the panel does not grow to a wide one.
            let side = if model.compact && volume_panel.open {
                // Beside the docked volume panel, narrower: the plot between them keeps half
                // the screen.
                egui::Panel::left("controls")
                    .resizable(true)
                    .default_size(270.0)
                    .size_range(250.0..=290.0)
            } else if model.compact {
                egui::Panel::left("controls")
                    .resizable(true)
                    .default_size(330.0)
                    .size_range(280.0..=(screen.x * 0.34).max(300.0))
            } else {
                egui::Panel::left("controls")
                    .resizable(true)
                    .default_size(350.0)
                    .min_size(280.0)
            };
            side.show(ui, |ui| {
                // The bar always drawn: a panel cut by the window's bottom must say it
                // scrolls.
                let room = ui.available_height();
                scroll_note::scroll_with_note_ui(
                    ui,
                    egui::ScrollArea::vertical().scroll_bar_visibility(
                        egui::scroll_area::ScrollBarVisibility::AlwaysVisible,
                    ),
                    room,
                    |ui| {
                        // A lesson leads the side panel: its text, then the controls it names, and
                        // the plot keeps the whole width and height of the window's centre.
                        if show_lesson {
                            // The controls the step's task names, under it, where the side
                            // panel's are hidden.
                            let asks = method_panel::LessonAsks {
                                method: lesson_panel.asks_for_a_method(model),
                                many_walks: lesson_panel.is_about_many_walks(),
                                tightness: lesson_panel.asks_for_tightness(),
                            };
                            lesson_panel.ui(ui, model, |ui, model| {
                                if !show_controls {
                                    ui.separator();
                                    method_panel::lesson_controls_ui(ui, model, asks);
                                    ui.separator();
                                }
                            });
                            if !show_controls {
                                return;
                            }
                            ui.separator();
                        }
                        scene_panel::preset_ui(ui, model);
                        ui.separator();
                        method_panel.ui(ui, model);
                        ui.separator();
                        majorant_panel.ui(ui, model);
                        ui.separator();
                        scene_panel.ui(ui, model);
                    },
                );
            });
        }
        let central = egui::CentralPanel::default().show(ui, |ui| {
            if show_statistics {
                let central_bottom = ui.available_rect_before_wrap().max.y;
                // The histogram takes what the plot, under its rows, can spare. A light method's
                // pdfs panel takes more: its curves are the lesson, and its method draws no
                // weight strip under the plot.
                let light = model.method.info().family == nullscope_core::Family::Light;
                let (least_plot, share, most) = if light {
                    (plot::LEAST_PLOT_WITHOUT_STRIP - 40.0, 0.5, 300.0)
                } else {
                    (plot::LEAST_PLOT_HEIGHT, 0.3, 215.0)
                };
                let spare = ui.available_height() - plot_panel.rows_height - least_plot;
                let largest = spare.clamp(130.0, 400.0);
                let histogram_height = (ui.available_height() * share).clamp(130.0, most);
                // Each its own panel, so that each keeps the height it was given or dragged to.
                let histogram = egui::Panel::bottom(if light { "light pdfs" } else { "histogram" })
                    .resizable(true)
                    .default_size(histogram_height.min(largest))
                    .size_range(130.0..=largest)
                    .show(ui, |ui| histogram_panel.ui(ui, model));
                // The plot's rows lay out in what the histogram leaves above it, and no further
                // (the panel's own rect, when its content ran past it, is shifted downward).
                let mut above = ui.available_rect_before_wrap();
                above.max.y = above
                    .max
                    .y
                    .min(central_bottom - histogram.response.rect.height());
                ui.scope_builder(egui::UiBuilder::new().max_rect(above), |ui| {
                    plot_panel.ui(ui, model);
                });
            } else {
                plot_panel.ui(ui, model);
            }
        });
        png.region = Some(central.response.rect);
        if let Some(path) = png_due {
            png.request(ui.ctx(), move |bytes| files::write_png(&path, bytes));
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

impl NullscopeApp {
    /// The link of what is on screen: the scene, the method, its settings and the view.
    pub fn link(&self) -> Result<nullscope_core::link::SceneLink, nullscope_core::link::LinkError> {
        share::link_of(&self.model, &self.plot_panel)
    }

    /// Restores a link: its scene (one undoable edit), method, settings and view. A setting
    /// this build does not know is left out, and the notice says so.
    pub fn apply_link(&mut self, link: &nullscope_core::link::SceneLink) -> Result<(), String> {
        share::apply_link(&mut self.model, &mut self.plot_panel, link)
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
            #[cfg(not(target_arch = "wasm32"))]
            files::run_dialog(request, &mut self.model, &self.png, ui.ctx());
            #[cfg(target_arch = "wasm32")]
            files::run_dialog(
                request,
                &mut self.model,
                &self.png,
                &self.web.picked,
                ui.ctx(),
            );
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

#[cfg(target_arch = "wasm32")]
impl NullscopeApp {
    /// Opens the link in the page's address, if it has one and it is new: a scene's link
    /// (`#scene=…`), or a shipped lesson at one of its steps (`#lesson=course&step=5`), either
    /// with `&walks=N` to run exactly N walks (seed 1, as `nullscope run`).
    pub fn follow_page_link(&mut self) {
        let fragment = web::page_fragment();
        if fragment == self.web.fragment {
            return;
        }
        self.web.fragment = fragment.clone();
        let parameter = |name: &str| {
            fragment
                .trim_start_matches('#')
                .split('&')
                .find_map(|part| part.strip_prefix(name)?.strip_prefix('='))
                .map(str::to_owned)
        };
        let lesson = parameter("lesson");
        if fragment.contains(nullscope_core::link::LINK_KEY) {
            let opened = nullscope_core::link::SceneLink::parse(&fragment)
                .map_err(|error| format!("the page's link: {error}"))
                .and_then(|link| self.apply_link(&link));
            if let Err(error) = opened {
                self.model.notice = Some(Notice::error(error));
                return;
            }
        } else if let Some(name) = &lesson {
            if let Err(error) = self.open_page_lesson(name, parameter("step").as_deref()) {
                self.model.notice = Some(Notice::error(format!("the page's link: {error}")));
                return;
            }
        } else {
            return;
        }
        // `&walks=N`: run exactly N walks (seed 1, as `nullscope run`), and the page's title
        // gives their estimate.
        if let Some(walks) = parameter("walks") {
            match walks.parse::<u64>() {
                Ok(walks) if walks > 0 => {
                    // From the first walk, whatever ran before.
                    self.model.engine.reset();
                    if !self.model.engine.set_walk_limit(Some(walks)) {
                        self.model.notice = Some(Notice::error(
                            "the link's walks= needs the page's Web Workers, which did not start",
                        ));
                    }
                    self.model.set_accumulate(true);
                    self.web.fixed_run = Some(FixedRun::new());
                }
                _ => {
                    self.model.notice = Some(Notice::error(format!(
                        "the link's walks={walks} is not a whole number of walks above 0"
                    )));
                }
            }
        }
    }

    /// Opens the shipped lesson `name` at `step` (from 1; the first when not given), as
    /// `nullscope lesson NAME --step K` does.
    fn open_page_lesson(&mut self, name: &str, step: Option<&str>) -> Result<(), String> {
        let lesson = nullscope_core::lesson::Lesson::find(name)
            .ok_or_else(|| {
                let names: Vec<&str> = nullscope_core::lesson::LESSONS
                    .iter()
                    .map(|(id, _)| *id)
                    .collect();
                format!("no lesson `{name}` (there are: {})", names.join(", "))
            })?
            .map_err(|error| format!("the lesson `{name}`: {error}"))?;
        let steps = lesson.steps.len();
        let step = match step {
            None => 1,
            Some(text) => text
                .parse::<usize>()
                .ok()
                .filter(|step| (1..=steps).contains(step))
                .ok_or_else(|| format!("step={text}: the lesson has steps 1 to {steps}"))?,
        };
        self.lesson_panel.start(lesson);
        self.lesson_panel.go_to(step - 1);
        self.lesson_panel.apply_step(&mut self.model);
        Ok(())
    }

    /// What the browser build does each frame, before the panels: a file the picker read is
    /// loaded, a link pasted into the address bar is opened, and the page's title names the scene
    /// and the method.
    fn web_frame(&mut self) {
        files::load_picked(&mut self.model, &self.web.picked);
        self.follow_page_link();
        let mut title = format!(
            "nullscope: {}, {}",
            self.model.doc().file().name,
            self.model.method.name()
        );
        // The lesson's step, and whether its task is done (the browser test reads it).
        if let Some(lesson) = &self.lesson_panel.lesson {
            title.push_str(&format!(
                " · lesson step {} of {}",
                self.lesson_panel.step + 1,
                lesson.steps.len()
            ));
            if let Some(done) = self.lesson_panel.done(&self.model) {
                title.push_str(if done { ", done" } else { ", to do" });
            }
        }
        // A link's fixed number of walks, done: their estimate, every digit (the browser test
        // compares it with `nullscope run`'s).
        if let Some(run) = &mut self.web.fixed_run {
            let walks = self
                .model
                .engine
                .total()
                .map_or(0, nullscope_core::Accumulator::walks);
            run.frame(
                self.model.frame.cpu_ms.back().copied(),
                self.model.engine.limit_reached(),
                walks,
            );
        }
        if self.model.engine.limit_reached()
            && let Some(total) = self.model.engine.total()
        {
            if let Some(summary) = self
                .web
                .fixed_run
                .as_ref()
                .and_then(|run| run.summary.as_ref())
            {
                title.push_str(summary);
            }
            title.push_str(&format!(
                " · {} walks: {:?}",
                total.walks(),
                total.estimate.mean
            ));
        }
        if title != self.web.title {
            web::set_page_title(&title);
            self.web.title = title;
        }
    }
}

/// Starts the app in the page's canvas (the browser build's `main`), on the link in the page's
/// address when it has one.
#[cfg(target_arch = "wasm32")]
pub fn start_in_page() {
    if web::page_fragment() == web_bench::BENCH_FRAGMENT {
        web::start(|cc| Box::new(web_bench::BenchApp::new(cc)));
        return;
    }
    web::start(|cc| {
        let mut app = NullscopeApp::new(cc);
        app.start(&Startup::default());
        app.follow_page_link();
        Box::new(app)
    });
}
