#![forbid(unsafe_code)]
//! The side-by-side window: the scene on screen under two settings, A and B (two majorants, or
//! two methods), walked with the same random numbers. Each side shows one walk's events, what
//! it cost, and the estimate of many walks, so that a loose majorant's extra null collisions, or
//! ratio tracking's lower variance, are seen on the same walks.

use std::sync::Arc;

use nullscope_core::methods::RunOptions;
use nullscope_core::{
    Event, EventKind, Family, MajorantSpec, Method, Prepared, Report, Scene, Setup, walk_rng,
};

use super::background::BackgroundJob;
use super::model::Model;
use super::palette::{self, MAJ};
use super::plot::{sketch_top, walk_sketch_ui};

/// Walks per side, at first.
const DEFAULT_WALKS: u64 = 20_000;

/// The seed both sides draw from: walk `i` of A and walk `i` of B start from the same generator.
const SEED: u64 = 1;

/// The majorant a side walks against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SideMajorant {
    /// The scene's own.
    Scene,
    /// One constant over the ray, `scale` times the largest `μt` (1 is tight, above 1 loose,
    /// below 1 not bounding).
    Constant {
        /// The factor on the largest `μt`.
        scale: f64,
    },
    /// A grid of `cells` equal cells, each `scale` times its largest `μt`.
    Grid {
        /// The number of cells.
        cells: usize,
        /// The factor on each cell's largest `μt`.
        scale: f64,
    },
}

impl SideMajorant {
    /// The majorant of `file`'s scene under this choice.
    fn spec(self, scene: &MajorantSpec) -> MajorantSpec {
        match self {
            Self::Scene => scene.clone(),
            Self::Constant { scale } => MajorantSpec::Grid { cells: 1, scale },
            Self::Grid { cells, scale } => MajorantSpec::Grid { cells, scale },
        }
    }

    /// In words, for the side's heading.
    fn describe(self) -> String {
        let fit = |scale: f64| {
            if scale == 1.0 {
                "tight".to_owned()
            } else if scale > 1.0 {
                format!("loose, {scale:.2}× the max of μt")
            } else {
                format!("{scale:.2}× the max of μt: does not bound")
            }
        };
        match self {
            Self::Scene => "the scene's majorant".to_owned(),
            Self::Constant { scale } => format!("constant {MAJ}, {}", fit(scale)),
            Self::Grid { cells, scale } => format!("{cells}-cell grid, {}", fit(scale)),
        }
    }
}

/// The id of the window's area ("Side by side"), for the layout check of the tests.
pub const WINDOW_ID: &str = "side by side window";

/// One side's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Side {
    /// The method it walks.
    pub method: Method,
    /// The majorant it walks against.
    pub majorant: SideMajorant,
}

/// What a side shows once prepared: its setup, one walk's events, and the many walks' report.
pub struct SideView {
    /// The method prepared on the side's scene, or why it cannot run there.
    pub prepared: Result<Arc<Prepared>, String>,
    /// The events of the walk shown.
    pub events: Vec<Event>,
    /// That walk's tentative collisions and lookups of `μt`.
    pub walk_cost: (u32, u32),
    /// The report of many walks, once it is in.
    pub report: Option<Report>,
}

/// What the thread of many walks sends: a side's report.
type Message = (usize, Result<Report, String>);

/// The window's own state.
pub struct SideBySidePanel {
    /// Whether the window is open.
    pub open: bool,
    /// A and B.
    pub sides: [Side; 2],
    /// The walk shown on both sides (both draw it from the same generator).
    pub walk_index: u64,
    /// Walks per side for the estimates.
    pub walks: u64,
    /// What each side shows, for the key it was made for.
    pub views: Option<[SideView; 2]>,
    /// The scene revision, the sides, the walk and the walk count the views are of.
    key: Option<(u64, [Side; 2], u64, u64)>,
    running: Option<BackgroundJob<Message>>,
}

impl Default for SideBySidePanel {
    fn default() -> Self {
        Self {
            open: false,
            sides: TIGHT_AGAINST_LOOSE,
            walk_index: 0,
            walks: DEFAULT_WALKS,
            views: None,
            key: None,
            running: None,
        }
    }
}

/// The same method under a tight and a loose majorant.
pub const TIGHT_AGAINST_LOOSE: [Side; 2] = [
    Side {
        method: Method::Delta,
        majorant: SideMajorant::Constant { scale: 1.0 },
    },
    Side {
        method: Method::Delta,
        majorant: SideMajorant::Constant { scale: 3.0 },
    },
];

/// Two methods under the same majorant.
pub const DELTA_AGAINST_RATIO: [Side; 2] = [
    Side {
        method: Method::Delta,
        majorant: SideMajorant::Constant { scale: 1.0 },
    },
    Side {
        method: Method::Ratio,
        majorant: SideMajorant::Constant { scale: 1.0 },
    },
];

impl SideBySidePanel {
    /// Whether the many walks are running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Makes the views for the model's scene and the sides as they are now, and starts their
    /// many walks; nothing when they are up to date.
    pub fn refresh(&mut self, model: &Model) {
        let key = (
            model.doc().revision(),
            self.sides,
            self.walk_index,
            self.walks,
        );
        if self.key == Some(key) {
            return;
        }
        let walks_changed = self
            .key
            .is_none_or(|old| old.0 != key.0 || old.1 != key.1 || old.3 != key.3);
        self.key = Some(key);
        // A side that is biased (a majorant that does not bound) still runs, and says so.
        let options = nullscope_core::compare::compare_options(&RunOptions {
            settings: model.doc().options().settings.clone(),
            ..super::document::app_options()
        });
        let scenes = self.sides.map(|side| side_scene(model, side));
        let old = self.views.take();
        let mut views = [0, 1].map(|index| {
            let side = self.sides[index];
            let prepared = scenes[index]
                .as_ref()
                .map_err(Clone::clone)
                .and_then(|scene| {
                    scene
                        .prepare(side.method, &options)
                        .map(Arc::new)
                        .map_err(|error| error.to_string())
                });
            let (events, walk_cost) = match &prepared {
                Ok(prepared) => {
                    let mut rng = walk_rng(SEED, self.walk_index);
                    let mut events = Vec::new();
                    let result = prepared.walk(&mut rng, &mut events);
                    (events, (result.tentative, result.lookups))
                }
                Err(_) => (Vec::new(), (0, 0)),
            };
            SideView {
                prepared,
                events,
                walk_cost,
                report: None,
            }
        });
        if !walks_changed && let Some(old) = old {
            // Another walk shown: the estimates stand.
            for (view, old) in views.iter_mut().zip(old) {
                view.report = old.report;
            }
            self.views = Some(views);
            return;
        }
        self.views = Some(views);
        let walks = self.walks;
        let sides = self.sides;
        self.running = BackgroundJob::spawn("nullscope-side-by-side", move |control, sender| {
            for (index, scene) in scenes.into_iter().enumerate() {
                let result = scene.and_then(|scene| {
                    nullscope_core::run_report(
                        &scene,
                        sides[index].method,
                        &options,
                        walks,
                        SEED,
                        None,
                        control,
                    )
                    .map(|(report, _)| report)
                    .map_err(|error| error.to_string())
                });
                if sender.send((index, result)).is_err() {
                    return;
                }
            }
        });
    }

    /// Takes the reports that came in.
    fn pump(&mut self) {
        let Some(job) = &self.running else {
            return;
        };
        let mut done = false;
        loop {
            match job.try_recv() {
                Ok((index, result)) => {
                    if let Some(views) = &mut self.views {
                        match result {
                            Ok(report) => views[index].report = Some(report),
                            Err(error) => views[index].prepared = Err(error),
                        }
                    }
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => break,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    done = true;
                    break;
                }
            }
        }
        if done {
            self.running = None;
        }
    }

    /// Draws the window when it is open.
    pub fn ui(&mut self, ctx: &egui::Context, model: &Model) {
        if !self.open {
            // A closed window walks nothing: its job stops (it would hold run-many back), and
            // its views are made again when it opens.
            if self.running.take().is_some() {
                self.key = None;
            }
            return;
        }
        self.refresh(model);
        self.pump();
        if self.is_running() {
            ctx.request_repaint();
        }
        let mut open = self.open;
        // The whole room between the toolbar and the status bar, at any zoom: a view of its
        // own, with no strip of the screen behind it showing under it (a window sized by its
        // content left one). What does not fit scrolls.
        let area = super::window_area::get(ctx);
        egui::Window::new("Side by side")
            .id(egui::Id::unique(WINDOW_ID))
            .open(&mut open)
            .collapsible(false)
            .fixed_rect(area.shrink(2.0))
            .show(ctx, |ui| {
                let room = ui.available_height();
                let scroll = egui::ScrollArea::vertical().id_salt("side by side");
                super::scroll_note::scroll_with_note_ui(ui, scroll, room, |ui| {
                    self.contents_ui(ui, model);
                });
            });
        self.open = open;
    }

    fn contents_ui(&mut self, ui: &mut egui::Ui, model: &Model) {
        let Self {
            sides,
            walk_index,
            walks,
            views,
            ..
        } = self;
        ui.horizontal_wrapped(|ui| {
            if ui
                .button("Tight against loose")
                .on_hover_text("delta tracking under a tight and a 3× loose constant majorant")
                .clicked()
            {
                *sides = TIGHT_AGAINST_LOOSE;
            }
            if ui
                .button("Delta against ratio")
                .on_hover_text("delta and ratio tracking under the same tight majorant")
                .clicked()
            {
                *sides = DELTA_AGAINST_RATIO;
            }
            ui.separator();
            if ui.button("Next walk").clicked() {
                *walk_index += 1;
            }
            ui.label(format!("walk #{}", *walk_index + 1));
            ui.separator();
            let label = ui.label("walks per side");
            ui.add(
                egui::DragValue::new(walks)
                    .range(1_000..=1_000_000)
                    .speed(500.0),
            )
            .labelled_by(label.id);
        });
        // What the marks mean depends on the sides' methods: a ratio estimator decides no
        // collision, and each of its tentative collisions (a hollow circle) weighs the walk.
        let ratio_sides: Vec<&str> = ["A", "B"]
            .into_iter()
            .zip(sides.iter())
            .filter(|(_, side)| side.method.info().weight_rule.is_some())
            .map(|(name, _)| name)
            .collect();
        // What the marks mean, in a line of the body's size; how the two sides are walked, at
        // length, folds away.
        let marks = match ratio_sides.as_slice() {
            [] => "Hollow circles are null collisions (the walk flies\u{a0}on), filled marks real \
                   ones."
                .to_owned(),
            [one] => format!(
                "Hollow circles are null collisions (the walk flies\u{a0}on), filled marks real \
                 ones; side {one}'s ratio estimator decides none: at each hollow circle its \
                 weight is multiplied."
            ),
            _ => "Both sides are ratio estimators: they decide no collision; at each tentative \
                  collision (a hollow circle) the walk flies\u{a0}on and its weight is multiplied."
                .to_owned(),
        };
        ui.add(
            egui::Label::new(format!(
                "Both sides use the same random numbers: walk #k of A and of B start alike. \
                 {marks}"
            ))
            .wrap(),
        );
        egui::CollapsingHeader::new("how the two sides are walked")
            .id_salt("side by side notes")
            .default_open(false)
            .show(ui, |ui| {
                ui.add(
                    egui::Label::new(
                        "Walk #k of A and walk #k of B start from the same generator, and so do \
                         the walks behind each side's estimate: what differs between the sides \
                         is the method or the majorant alone. A side's cost is its lookups of \
                         μt, its estimate that of T(L). The status bar speaks of the main \
                         screen, under the scene's own majorant.",
                    )
                    .wrap(),
                );
            });
        let Some(views) = views else {
            return;
        };
        let exact = model.doc().derived().exact_transmittance();
        let width = (ui.available_width() - 16.0) / 2.0;
        // One y scale for both sides, so that a loose majorant looks as tall as it is.
        let top = views
            .iter()
            .filter_map(|view| {
                let prepared = view.prepared.as_ref().ok()?;
                Some(sketch_top(prepared.setup(), &view.events))
            })
            .fold(1e-9, f64::max);
        ui.horizontal_top(|ui| {
            for (index, (side, view)) in sides.iter_mut().zip(views.iter()).enumerate() {
                ui.vertical(|ui| {
                    ui.set_width(width);
                    side_ui(ui, model, index, side, view, [exact, top], width);
                });
            }
        });
        comparison_ui(ui, sides, views);
    }
}

/// The scene on screen with a side's majorant.
fn side_scene(model: &Model, side: Side) -> Result<Scene, String> {
    let mut file = model.doc().file().clone();
    file.majorant = side.majorant.spec(&file.majorant);
    Scene::new(file).map_err(|error| error.to_string())
}

/// One side: its settings, the walk, its cost and its estimate.
fn side_ui(
    ui: &mut egui::Ui,
    model: &Model,
    index: usize,
    side: &mut Side,
    view: &SideView,
    [exact, top]: [f64; 2],
    width: f32,
) {
    let name = ["A", "B"][index];
    ui.label(
        egui::RichText::new(format!(
            "{name}: {} · {}",
            side.method.name(),
            side.majorant.describe()
        ))
        .strong(),
    );
    ui.horizontal_wrapped(|ui| {
        ui.label("method");
        egui::ComboBox::from_id_salt(("side method", index))
            .selected_text(side.method.name())
            .show_ui(ui, |ui| {
                let light = model.doc().file().light.is_some();
                for &method in Method::all() {
                    if method.info().family == Family::Light && !light {
                        continue;
                    }
                    ui.selectable_value(&mut side.method, method, method.name())
                        .on_hover_text(method.info().summary);
                }
            });
        let mut kind = match side.majorant {
            SideMajorant::Scene => 0,
            SideMajorant::Constant { .. } => 1,
            SideMajorant::Grid { .. } => 2,
        };
        let scale = match side.majorant {
            SideMajorant::Scene => 1.0,
            SideMajorant::Constant { scale } | SideMajorant::Grid { scale, .. } => scale,
        };
        // A row of its own for the majorant's kinds, and one for its height: the choices read
        // as one group, not as the label of the field after them.
        ui.end_row();
        let before = kind;
        ui.label("majorant");
        ui.radio_value(&mut kind, 0, "the scene's")
            .on_hover_text("The majorant the scene has, as the main window shows it");
        ui.radio_value(&mut kind, 1, "one constant")
            .on_hover_text("One value over the whole ray: the maximum of μt, times the factor");
        ui.radio_value(&mut kind, 2, "a grid")
            .on_hover_text("Cells of equal length, each at its maximum of μt times the factor");
        if kind != before {
            side.majorant = match kind {
                0 => SideMajorant::Scene,
                1 => SideMajorant::Constant { scale },
                _ => SideMajorant::Grid { cells: 16, scale },
            };
        }
        if let SideMajorant::Constant { scale } | SideMajorant::Grid { scale, .. } =
            &mut side.majorant
        {
            ui.end_row();
            let label = ui.label("height: max of μt ×");
            ui.add(
                egui::DragValue::new(scale)
                    .range(0.25..=20.0)
                    .speed(0.05)
                    .max_decimals(2),
            )
            .labelled_by(label.id)
            .on_hover_text(
                "The factor on the fitted maxima of μt: 1 is tight, above 1 loose (more null \
                 collisions), below 1 the majorant does not bound μt",
            );
        }
        if let SideMajorant::Grid { cells, .. } = &mut side.majorant {
            let label = ui.label("cells");
            ui.add(egui::DragValue::new(cells).range(1..=256))
                .labelled_by(label.id)
                .on_hover_text("How many cells of equal length the grid has");
        }
    });
    let prepared = match &view.prepared {
        Ok(prepared) => prepared,
        Err(error) => {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!("{name} cannot run: {error}"))
                        .color(palette::WARNING),
                )
                .wrap(),
            );
            return;
        }
    };
    let setup: &Setup = prepared.setup();
    walk_sketch_ui(
        ui,
        ("side sketch", index),
        setup,
        prepared.info(),
        &view.events,
        // Shorter where the room between the toolbar and the status bar is short, so that the
        // lines under it show without scrolling.
        [
            width,
            (0.3 * super::window_area::get(ui.ctx()).height()).clamp(110.0, 190.0),
        ],
        top,
    );
    let count = |kind: EventKind| view.events.iter().filter(|e| e.kind == kind).count();
    let end = view
        .events
        .iter()
        .rev()
        .find(|event| event.kind.is_real() || event.kind == EventKind::Escape)
        .map_or("no end recorded".to_owned(), |event| match event.kind {
            EventKind::Escape => "escaped at L".to_owned(),
            kind => format!("{} at t = {:.3}", kind.name(), event.t),
        });
    let (tentative, lookups) = view.walk_cost;
    let info = prepared.info();
    // A ratio estimator decides no collision: each one multiplies the walk's estimate.
    let text = match info.weight_rule {
        Some(rule) => {
            let estimate = view.events.last().map_or(0.0, |event| event.estimate);
            // Where μt reaches the majorant, a collision weighs 1 − μt/μmaj = 0.
            let zero = if estimate == 0.0 {
                ": one of them had μt = μmaj, which weighs 0"
            } else {
                ""
            };
            format!(
                "this walk: {tentative} tentative collisions, {lookups} lookups of μt; at each, \
                 the weight becomes {}; its estimate is {}{zero}.",
                palette::display(rule.split(" with ").next().unwrap_or(rule)),
                nullscope_core::describe::number(estimate)
            )
        }
        None => format!(
            "this walk: {tentative} tentative collisions ({} null; {end}), {lookups} lookups of μt",
            count(EventKind::Null)
        ),
    };
    line_ui(ui, text, ui.visuals().text_color());
    match &view.report {
        None => line_ui(
            ui,
            "walking the estimate...".to_owned(),
            ui.visuals().weak_text_color(),
        ),
        Some(report) => {
            let (estimate, error) = match &report.single_scattering {
                Some(single) => (single.estimate, single.std_error),
                None => (
                    report.transmittance.estimate,
                    report.transmittance.std_error,
                ),
            };
            let quantity = if report.single_scattering.is_some() {
                "L_ss"
            } else {
                "T(L)"
            };
            let exact = report
                .single_scattering
                .as_ref()
                .map_or(exact, |single| single.exact);
            line_ui(
                ui,
                format!(
                    "{} walks: {quantity} ≈ {} ± {} (σ, the standard error; exact {})",
                    report.walks,
                    nullscope_core::describe::number(estimate),
                    nullscope_core::describe::number(error),
                    nullscope_core::describe::number(exact),
                ),
                ui.visuals().text_color(),
            );
            let exact_variance = report.variance.exact.map_or(String::new(), |exact| {
                format!(" (closed form {})", nullscope_core::describe::number(exact))
            });
            line_ui(
                ui,
                format!(
                    "cost: {:.3} lookups of μt and {:.3} tentative collisions per walk; \
                     variance of one walk {}{exact_variance}",
                    report.cost.lookups_per_walk,
                    report.cost.tentative_per_walk,
                    nullscope_core::describe::number(report.variance.estimate),
                ),
                ui.visuals().text_color(),
            );
            if let Some(warning) = report.warnings.iter().find(|w| w.contains(" is biased")) {
                line_ui(ui, palette::display(warning), palette::WARNING);
            }
        }
    }
}

/// B against A, once both reports are in: the ratio of their costs, variances and efficiencies.
fn comparison_ui(ui: &mut egui::Ui, sides: &[Side; 2], views: &[SideView; 2]) {
    let (Some(a), Some(b)) = (&views[0].report, &views[1].report) else {
        return;
    };
    // Each side as the comparison table's row of it: the same variance (the closed form where
    // there is one, else the sample's, none when it cannot be trusted) and efficiency.
    let [a, b] = [(sides[0], a), (sides[1], b)]
        .map(|(side, report)| nullscope_core::compare::row_from_report(side.method, report, None));
    let ratio = |b: f64, a: f64| {
        if a > 0.0 && a.is_finite() && b.is_finite() {
            format!("{:.2}×", b / a)
        } else {
            "—".to_owned()
        }
    };
    let variance =
        |row: &nullscope_core::compare::CompareRow| row.exact_variance.unwrap_or(row.variance);
    ui.separator();
    let text = format!(
        "B against A, on the same walks: {} the lookups, {} the variance, {} the efficiency \
         1/(variance × lookups)",
        ratio(b.lookups_per_walk, a.lookups_per_walk),
        ratio(variance(&b), variance(&a)),
        ratio(b.efficiency, a.efficiency),
    );
    let color = ui.visuals().strong_text_color();
    // Which variance, on hover: the line stays short.
    let which = "The variance is the closed form where there is one, else the sample's; the \
                 efficiency is made of the same";
    ui.add(egui::Label::new(egui::RichText::new(text).color(color)).wrap())
        .on_hover_text(which);
}

/// A line of text in the body's size and `color`, wrapped.
fn line_ui(ui: &mut egui::Ui, text: String, color: egui::Color32) {
    ui.add(egui::Label::new(egui::RichText::new(text).color(color)).wrap());
}
