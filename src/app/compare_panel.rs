#![forbid(unsafe_code)]
//! The comparison window: every method that applies to the scene on screen, side by side, as
//! `nullscope compare` prints them. The runs go on a thread of their own, a row at a time, while
//! the UI stays responsive; each row is exactly that method's `nullscope run`.

use nullscope_core::Family;
use nullscope_core::compare::{CompareRow, Comparison, VarianceSource, set_relative_efficiencies};
use nullscope_core::methods::RunOptions;
use nullscope_core::scene::Scene;

use super::background::BackgroundJob;
use super::convergence_panel::ConvergencePanel;
use super::estimate_view::with_decimals;
use super::glossary::{Term, explained};
use super::model::Model;
use super::palette;

/// Walks per method, at first.
const DEFAULT_WALKS: u64 = 100_000;

/// The few words under a method's name wrap at the table's room less this, in points: about
/// what the columns after the method's take on a narrow window (where the time per walk is left
/// out), with some to spare, so that the table still fits.
const OTHER_COLUMNS: f32 = 780.0;

/// The least and the most width the few words under a method's name wrap at, in points: under
/// the longest name's (which sets the column's least width), and one line for the longest
/// few words.
const GIST_WIDTHS: [f32; 2] = [100.0, 250.0];

/// The room of an efficiency bar, in points, before its figure.
const BAR_ROOM: f32 = 64.0;

/// How to read the table, in full: folded under the window's two lines.
const COMPARE_NOTES: &str = "Each row runs one method on this scene, as the command line's run \
     does (seed 1). σ is the standard error of the estimate, √(variance / walks); variance is \
     that of one walk's estimate; off is |estimate − exact| in σ (the closed-form σ where there \
     is one). Efficiency is 1 / (variance × lookups per walk), lookups being the reads of μt; \
     the bar shows it relative to delta tracking (light-delta for L_ss, the light scattered \
     once toward the eye), its length growing by one step for each doubling. It uses the \
     closed-form variance (in parentheses) where there is one, else the sample's. Free-path \
     samplers also give the distance of a collision, so they are grouped apart from the \
     estimators of T(L) alone. (expected) is the closed form; tentative counts the tentative \
     collisions drawn against the majorant. Every method runs the same seeded walks, so \
     methods that use a walk's random numbers alike give the same digits: regular tracking and \
     ray marching where ray marching's bias is nil or below σ (its row then says so), and \
     delta, weighted delta and spectral tracking on a scene of one colour channel that the \
     majorant bounds. There spectral and hero-channel tracking are delta tracking and rank by \
     its closed form; hero draws one more random number per walk (its channel), so its digits \
     differ. The words under a method's name say what it does; its name's hover and the \
     Glossary say it in full. The status bar speaks of the main screen's walks, not of these.";

/// What the comparison thread sends.
enum Message {
    /// A method's row is done.
    Row(Box<CompareRow>),
    /// Every method ran (or the run was stopped): the whole comparison.
    Done(Box<Comparison>),
}

/// A comparison running in the background, on one scene revision.
struct Running {
    /// The scene revision it runs on.
    revision: u64,
    /// The job; dropping it stops the comparison.
    job: BackgroundJob<Message>,
}

/// The id of the window's area ("Compare methods"), for the layout check of the tests.
pub const WINDOW_ID: &str = "compare methods window";

/// The comparison window's own state.
pub struct ComparePanel {
    /// Whether the window is open.
    pub open: bool,
    /// Walks per method.
    pub walks: u64,
    /// The rows so far.
    pub rows: Vec<CompareRow>,
    /// The methods left out, and why, once the run is done.
    pub skipped: Vec<(String, String)>,
    /// The scene revision the rows are of.
    pub revision: Option<u64>,
    /// Whether the rows are sorted by efficiency (else in the registry's order).
    pub sort_by_efficiency: bool,
    /// The convergence plot, the window's second view.
    pub convergence: ConvergencePanel,
    /// Which of the window's two views is shown.
    pub view: CompareView,
    running: Option<Running>,
}

/// The comparison window's two views: each gets the whole window, so that no row of the table
/// hides under the plot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CompareView {
    /// The table, a row per method.
    #[default]
    Table,
    /// The convergence of the picked methods' estimates.
    Convergence,
}

impl Default for ComparePanel {
    fn default() -> Self {
        Self {
            open: false,
            walks: DEFAULT_WALKS,
            rows: Vec::new(),
            skipped: Vec::new(),
            revision: None,
            sort_by_efficiency: false,
            convergence: ConvergencePanel::default(),
            view: CompareView::default(),
            running: None,
        }
    }
}

impl ComparePanel {
    /// The order the rows are shown in: grouped by family (free-path samplers, then the T(L)
    /// estimators, then L_ss), each group in the registry's order or by relative efficiency,
    /// the most efficient first.
    pub fn order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        let sort = self.sort_by_efficiency;
        // A stable sort: unsorted, each group keeps the registry's order.
        order.sort_by(|&a, &b| {
            let (a, b) = (&self.rows[a], &self.rows[b]);
            let by_family = family_rank(a.family).cmp(&family_rank(b.family));
            if sort {
                by_family.then(rank_key(b).total_cmp(&rank_key(a)))
            } else {
                by_family
            }
        });
        order
    }

    /// Whether a comparison is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Starts comparing every method on the model's scene (dropping a run in progress).
    pub fn start(&mut self, model: &Model) {
        let scene: Scene = model.doc().derived().scene.clone();
        let options = RunOptions {
            settings: model.doc().options().settings.clone(),
            ..super::document::app_options()
        };
        let walks = self.walks;
        let job = BackgroundJob::spawn("nullscope-compare", move |control, sender| {
            let comparison =
                nullscope_core::compare::compare(&scene, &options, walks, 1, control, |row| {
                    let _ = sender.send(Message::Row(Box::new(row.clone())));
                });
            let _ = sender.send(Message::Done(Box::new(comparison)));
        });
        self.rows.clear();
        self.skipped.clear();
        self.convergence.clear();
        self.revision = Some(model.doc().revision());
        self.running = job.map(|job| Running {
            revision: model.doc().revision(),
            job,
        });
    }

    /// Takes what the thread sent; stops a run whose scene has changed since.
    pub fn pump(&mut self, model: &Model) {
        // The curves come in whichever view is shown.
        self.convergence.pump(model);
        let Some(running) = &self.running else {
            return;
        };
        if running.revision != model.doc().revision() {
            self.running = None;
            return;
        }
        let mut done = false;
        while let Ok(message) = running.job.try_recv() {
            match message {
                Message::Row(row) => {
                    self.rows.push(*row);
                    set_relative_efficiencies(&mut self.rows);
                }
                Message::Done(comparison) => {
                    self.rows = comparison.rows;
                    self.skipped = comparison
                        .skipped
                        .into_iter()
                        .map(|skip| (skip.method.to_owned(), skip.reason))
                        .collect();
                    done = true;
                }
            }
        }
        if done {
            self.running = None;
            // The curves of the picked methods follow the table on the background thread.
            self.convergence.pick_defaults(&self.rows);
            self.convergence.start(model, &self.rows, self.walks);
        }
    }

    /// Draws the window when it is open.
    pub fn ui(&mut self, ctx: &egui::Context, model: &Model) {
        self.pump(model);
        if self.is_running() || self.convergence.is_running() {
            ctx.request_repaint();
        }
        let mut open = self.open;
        // Most of the screen: the table's every row and column at 1920 × 1080, scrolled below.
        let screen = ctx.content_rect().size();
        egui::Window::new("Compare methods")
            .constrain_to(super::window_area::get(ctx))
            .id(egui::Id::unique(WINDOW_ID))
            .open(&mut open)
            .default_width((screen.x - 60.0).clamp(400.0, 1560.0))
            .default_height((super::window_area::get(ctx).height() - 40.0).clamp(300.0, 900.0))
            .show(ctx, |ui| self.contents_ui(ui, model));
        self.open = open;
    }

    fn contents_ui(&mut self, ui: &mut egui::Ui, model: &Model) {
        let stale = self
            .revision
            .is_some_and(|revision| revision != model.doc().revision());
        ui.horizontal(|ui| {
            let label = ui.label("walks per method");
            ui.add(
                egui::DragValue::new(&mut self.walks)
                    .range(1_000..=10_000_000)
                    .speed(1000.0),
            )
            .labelled_by(label.id);
            let run = if self.is_running() {
                "Running..."
            } else if self.rows.is_empty() || stale {
                "Run every method"
            } else {
                "Run again"
            };
            if ui
                .add_enabled(!self.is_running(), egui::Button::new(run))
                .on_hover_text(
                    "Run every method that applies to the scene on screen, one after another",
                )
                .clicked()
            {
                self.start(model);
            }
            if self.is_running() && ui.button("Stop").clicked() {
                self.running = None;
            }
            ui.checkbox(&mut self.sort_by_efficiency, "sort by efficiency");
            ui.separator();
            ui.selectable_value(&mut self.view, CompareView::Table, "Table");
            ui.selectable_value(&mut self.view, CompareView::Convergence, "Convergence plot")
                .on_hover_text("how each picked method's error falls with the walks");
        });
        if stale && !self.rows.is_empty() {
            ui.label(
                egui::RichText::new("The scene changed since this table: run again.")
                    .color(palette::WARNING),
            );
        }
        if self.view == CompareView::Convergence {
            let Self {
                convergence,
                rows,
                walks,
                ..
            } = self;
            convergence.ui(ui, model, rows, *walks);
            return;
        }
        // Two lines always, in the body's size; the rest folds away, so that the rows keep the
        // window.
        ui.add(
            egui::Label::new(
                "Each row runs one method on this scene, every row on the same random numbers \
                 (seed 1). The bar is its efficiency, 1/(variance × lookups of μt per walk), \
                 relative to delta tracking: longer is better. σ is the standard error; off is how far the estimate lies from the \
                 exact value, in σ.",
            )
            .wrap(),
        );
        egui::CollapsingHeader::new("how to read the table, in full")
            .id_salt("compare notes")
            .default_open(false)
            .show(ui, |ui| {
                ui.add(egui::Label::new(COMPARE_NOTES).wrap());
            });
        let order = self.order();
        // The exact values, once: every row of a quantity has the same.
        let mut exacts: Vec<(&str, f64)> = Vec::new();
        for row in &self.rows {
            if !exacts.iter().any(|(name, _)| *name == row.quantity.name()) {
                exacts.push((row.quantity.name(), row.exact));
            }
        }
        if !exacts.is_empty() {
            let text = exacts
                .iter()
                .map(|(name, exact)| format!("exact {name} = {exact:.6}"))
                .collect::<Vec<_>>()
                .join(", ");
            let scene = &model.doc().file().name;
            ui.label(egui::RichText::new(format!("{text} on \"{scene}\"")).strong());
        }
        // A narrow window (a compact screen) leaves out the time per walk (it is on the
        // method's hover) and writes the variances in three digits: the table then fits.
        let narrow = ui.available_width() < 1150.0;
        // The method column as wide as the table's room leaves it, between a name's width and
        // one line of the longest few words.
        let gist_width =
            (ui.available_width() - OTHER_COLUMNS).clamp(GIST_WIDTHS[0], GIST_WIDTHS[1]);
        let room = ui.available_height();
        crate::app::scroll_note::scroll_with_note_ui(
            ui,
            egui::ScrollArea::both().auto_shrink([false, false]),
            room,
            |ui| {
                egui::Grid::new("comparison")
                    .striped(true)
                    .spacing([8.0, 4.0])
                    .show(ui, |ui| {
                        // Headers of two lines, so that the columns are as narrow as their
                        // figures and the table fits a 1280-pixel screen.
                        let headers = [
                            "method",
                            "efficiency,\nrelative (log)",
                            "estimate ± σ",
                            "off",
                            "variance: sample\n(closed form)",
                            "lookups/walk\n(expected)",
                            "tentative/walk\n(expected)",
                            "ns/walk",
                        ];
                        for header in &headers[..if narrow { 7 } else { 8 }] {
                            ui.label(egui::RichText::new(*header).strong());
                        }
                        ui.end_row();
                        let mut family = None;
                        for &index in &order {
                            let row = &self.rows[index];
                            if family != Some(row.family) {
                                family = Some(row.family);
                                // The group's name in the method column, what it estimates
                                // beside it: the method column stays as narrow as its names.
                                let (name, what) = family_heading(row.family);
                                // What it estimates under the estimates (the widest figures),
                                // not under the bars, which stay as narrow as a bar.
                                // Both in the method column, the second under the first: a
                                // heading in a data column read as a figure.
                                ui.vertical(|ui| {
                                    ui.spacing_mut().item_spacing.y = 0.0;
                                    ui.label(
                                        egui::RichText::new(name).strong().color(palette::SIGMA_T),
                                    );
                                    ui.label(
                                        egui::RichText::new(format!("({what})"))
                                            .color(palette::SIGMA_T),
                                    );
                                });
                                ui.end_row();
                            }
                            row_ui(ui, row, narrow, gist_width);
                            ui.end_row();
                            // Where ray marching's row reads as regular tracking's, a note says
                            // why, right under it.
                            if let Some(note) = ray_marching_note(row, &self.rows)
                                .or_else(|| same_walks_note(row, &self.rows))
                            {
                                // Green where it is unbiased here; in the text's colour where
                                // its bias is too small to see (the row itself is red).
                                let color = if row.biased {
                                    ui.visuals().text_color()
                                } else {
                                    palette::ESCAPE
                                };
                                row_note_ui(ui, &note, color);
                                ui.end_row();
                            }
                        }
                    });
                notes_ui(ui, &self.rows, &order, &self.skipped);
            },
        );
    }
}

/// Where a family's group stands in the table.
fn family_rank(family: Family) -> u8 {
    match family {
        Family::FreePath => 0,
        Family::Transmittance => 1,
        Family::Light => 2,
    }
}

/// The heading of a family's group of rows: its name, and what its rows estimate.
fn family_heading(family: Family) -> (&'static str, &'static str) {
    match family {
        Family::FreePath => ("free-path samplers", "T(L) from escapes"),
        Family::Transmittance => ("T(L) estimators", "T(L) alone"),
        Family::Light => ("light estimators", "L_ss toward the light"),
    }
}

/// Under the table, in words and in the body's size: why each red row is biased, why a variance
/// is not trusted, and what was not run.
fn notes_ui(ui: &mut egui::Ui, rows: &[CompareRow], order: &[usize], skipped: &[(String, String)]) {
    let weak = ui.visuals().weak_text_color();
    let mut any = false;
    for &index in order {
        let row = &rows[index];
        if let Some(why) = &row.why_biased {
            any = true;
            note_ui(
                ui,
                &palette::display(
                    // The reason may say it already ("marched-exp is biased: …").
                    &match why.strip_prefix(&format!("{} is biased", row.method)) {
                        Some(rest) => format!("{}, in red, is biased{rest}", row.method),
                        None => format!("{} in red: biased here, {why}", row.method),
                    },
                ),
                palette::WARNING,
            );
        }
        if let Some(why) = &row.variance_unreliable {
            any = true;
            note_ui(
                ui,
                &palette::display(&format!(
                    "{}: sample variance marked ?, not trusted: {why}",
                    row.method
                )),
                palette::WARNING,
            );
        }
    }
    for (method, reason) in skipped {
        any = true;
        note_ui(
            ui,
            &format!("not run: {method}: {}", reason.replace('`', "")),
            weak,
        );
    }
    if !any && !rows.is_empty() {
        note_ui(
            ui,
            "every method ran, and none is biased on this scene",
            weak,
        );
    }
}

/// A note under the table: wrapped, in the body's size and `color`.
fn note_ui(ui: &mut egui::Ui, text: &str, color: egui::Color32) {
    ui.add(egui::Label::new(egui::RichText::new(text).color(color)).wrap());
}

/// A note across the table, in a row of its own under a method's: its first cell takes no
/// width, so that the note wraps at the table's visible width instead of widening the method
/// column. The note is laid out in a child `Ui` that the grid does not measure; the cell keeps
/// only its height.
fn row_note_ui(ui: &mut egui::Ui, text: &str, color: egui::Color32) {
    let top_left = ui.available_rect_before_wrap().left_top();
    let right = ui.clip_rect().right() - ui.spacing().item_spacing.x;
    let width = (right - top_left.x).max(200.0);
    let mut note = ui.new_child(
        egui::UiBuilder::new()
            .max_rect(egui::Rect::from_min_size(
                top_left,
                egui::vec2(width, 10_000.0),
            ))
            .layout(egui::Layout::top_down(egui::Align::Min)),
    );
    note_ui(&mut note, text, color);
    let height = note.min_rect().height();
    ui.allocate_exact_size(egui::vec2(0.0, height), egui::Sense::hover());
}

/// Ray marching's exact bias on the scene, `T_marched − T(L)`, from its row's closed forms: a
/// ray-marching walk collides once or escapes, so its expected collisions per walk are
/// `1 − T_marched`, the probability that the marched depth stops it.
fn ray_marching_bias(row: &CompareRow) -> Option<f64> {
    let collisions = row.expected_tentative_per_walk?;
    let bias = (1.0 - collisions) - row.exact;
    bias.is_finite().then_some(bias)
}

/// What ray marching's row needs said where its figures would mislead, right after a lesson
/// called it biased: that it is unbiased on this scene (the core's closed form finds its midpoint
/// rule exact here, and the row is not red), or that its exact bias lies below the standard error
/// of these walks. Either way its digits may be regular tracking's, which the note then says.
/// `None` for any other row, and for a bias the walks can see (the red note under the table
/// gives it).
fn ray_marching_note(row: &CompareRow, rows: &[CompareRow]) -> Option<String> {
    if row.method != nullscope_core::Method::RayMarching.name() {
        return None;
    }
    let regular = nullscope_core::Method::Regular.name();
    let same = if rows
        .iter()
        .any(|other| other.method == regular && other.estimate == row.estimate)
    {
        ", so its walks escape exactly when regular tracking's do: the same digits"
    } else {
        ""
    };
    if !row.biased {
        return Some(format!(
            "ray-marching is unbiased here: each step h lies inside one piece of μt, where its \
             midpoint rule is exact{same}."
        ));
    }
    let bias = ray_marching_bias(row)?;
    (bias.abs() < row.std_error).then(|| {
        format!(
            "ray-marching's exact bias here, {bias:+.1e}, is below its σ of {:.1e}: {} walks \
             cannot show it{same}.",
            row.std_error, row.walks
        )
    })
}

/// Under weighted delta's and spectral tracking's rows, where they give delta tracking's digits:
/// why (they draw the same numbers, and where the majorant bounds μt their weights stay 1).
fn same_walks_note(row: &CompareRow, rows: &[CompareRow]) -> Option<String> {
    use nullscope_core::Method;
    let delta = Method::Delta.name();
    if ![Method::WeightedDelta.name(), Method::Spectral.name()].contains(&row.method)
        || !rows
            .iter()
            .any(|other| other.method == delta && other.estimate == row.estimate)
    {
        return None;
    }
    Some(format!(
        "{} gives delta's digits here: it draws the same random numbers, and where the majorant \
         bounds μt its weights stay 1, so its walks are delta's.",
        row.method
    ))
}

/// What a quantity's rows sort by, the largest first: the relative efficiency, else (when the
/// quantity's baseline has none) the efficiency; a biased row after the unbiased ones, and a row
/// whose variance is unreliable (no efficiency) last.
pub fn rank_key(row: &CompareRow) -> f64 {
    let key = row.relative_efficiency.unwrap_or(row.efficiency);
    if key.is_nan() {
        f64::NEG_INFINITY
    } else if row.biased {
        // A biased estimate is not ranked by its variance: after every unbiased row, before the
        // unreliable ones.
        f64::MIN
    } else {
        key
    }
}

/// `value (expected)`, or the value alone.
fn with_expected(value: f64, expected: Option<f64>) -> String {
    match expected {
        Some(expected) => format!("{value:.3} ({expected:.3})"),
        None => format!("{value:.3}"),
    }
}

/// A few words on what `method` does, under its name in the table, for a student who never
/// met the name; its summary (on the name's hover, and in the Glossary) says it in full.
pub fn method_gist(method: nullscope_core::Method) -> &'static str {
    use nullscope_core::Method;
    match method {
        Method::Analytic => "exact formula, constant μt",
        Method::Regular => "exact, piece by piece of μt",
        Method::RayMarching => "fixed steps h: approximate",
        Method::Delta => "real or null; stops when real",
        Method::WeightedDelta => "weighted: any majorant works",
        Method::Decomposition => "control μc exact, rest tracked",
        Method::Overlapping => "a delta walk per component",
        Method::Ratio => "weights instead of stopping",
        Method::ResidualRatio => "ratio tracking of μt − μc only",
        Method::NextFlightDelta => "delta; each collision scores T to L",
        Method::NextFlightRatio => "ratio; each collision scores T to L",
        Method::PseriesRatio => "ratio tracking as a series",
        Method::PseriesCumulative => "series ended by a roulette",
        Method::PseriesCmf => "first terms, then a roulette",
        Method::UnbiasedRayMarching => "random combs of μt, unbiased",
        Method::MarchedExp => "e^X of one comb: biased",
        Method::Spectral => "one walk for all channels",
        Method::Hero => "a random channel leads",
        Method::LightDelta => "delta, scoring at the collision",
        Method::LightWeightedDelta => "weighted delta, scoring there",
        Method::Equiangular => "points drawn toward the light",
        Method::LightTracking => "weighted steps, points from p",
        Method::LightMis => "free path or toward the light",
    }
}

/// One method's row; the few words under its name wrap at `gist_width`.
fn row_ui(ui: &mut egui::Ui, row: &CompareRow, narrow: bool, gist_width: f32) {
    let color = if row.biased {
        palette::WARNING
    } else {
        ui.visuals().text_color()
    };
    let method = nullscope_core::Method::from_name(row.method).ok();
    // The name, and under it, weaker, a few words on what the method does: a student who never
    // met its name reads it there.
    let name = ui
        .vertical(|ui| {
            ui.spacing_mut().item_spacing.y = 0.0;
            ui.set_max_width(gist_width);
            let name = ui.add(
                egui::Label::new(egui::RichText::new(row.method).color(color).strong()).extend(),
            );
            if let Some(method) = method {
                let weak = ui.visuals().weak_text_color();
                ui.add(
                    egui::Label::new(egui::RichText::new(method_gist(method)).color(weak)).wrap(),
                );
            }
            name
        })
        .inner;
    // What the method is in full, on hover (the method menu says it too), and why it is biased
    // here.
    let summary = method.map(|method| palette::display(method.info().summary));
    let time = format!("{:.0} ns per walk", row.nanoseconds_per_walk);
    match (&row.why_biased, summary) {
        (Some(why), Some(summary)) => {
            name.on_hover_text(format!("{summary}\nbiased here: {why}\n{time}"));
        }
        (Some(why), None) => {
            name.on_hover_text(format!("biased here: {why}\n{time}"));
        }
        (None, Some(summary)) => {
            name.on_hover_text(format!("{summary}\n{time}"));
        }
        (None, None) => {
            name.on_hover_text(time);
        }
    }
    if row.efficiency_from == VarianceSource::Unreliable {
        // Not ranked: a sample variance that a few walks carry is no basis for one.
        let label = ui.label(egui::RichText::new("variance unreliable").color(palette::WARNING));
        explained(label, Term::VarianceTrust).on_hover_text(palette::display(
            row.variance_unreliable
                .as_deref()
                .unwrap_or("the sample variance cannot be trusted"),
        ));
    } else if row.biased {
        // Its variance says nothing of its error: no bar to rank it by.
        ui.label(egui::RichText::new("— biased, not ranked").color(palette::WARNING));
    } else {
        efficiency_bar_ui(ui, row.relative_efficiency, row.biased, row.efficiency);
    }
    let estimate = if row.quantity == nullscope_core::compare::Quantity::SingleScattering {
        format!(
            "L_ss {} ± {}",
            with_decimals(row.estimate, row.std_error),
            with_decimals(row.std_error, row.std_error)
        )
    } else {
        format!(
            "{} ± {}",
            with_decimals(row.estimate, row.std_error),
            with_decimals(row.std_error, row.std_error)
        )
    };
    ui.label(egui::RichText::new(estimate).color(color));
    // In the exact σ where the variance has a closed form, else in the sample's.
    let sigmas = row.sigmas_off_exact.unwrap_or(row.sigmas_off);
    let off = ui.label(
        egui::RichText::new(if row.biased {
            format!("{sigmas:.1}σ, biased")
        } else {
            format!("{sigmas:.1}σ")
        })
        .color(color),
    );
    off.on_hover_text(format!(
        "estimate − exact = {:+.3e}{}",
        row.bias,
        row.why_biased
            .as_deref()
            .map_or(String::new(), |why| format!("; biased here: {why}"))
    ));
    let digits = if narrow { 2 } else { 3 };
    let variance = ui.label(match (row.exact_variance, &row.variance_unreliable) {
        (Some(exact), None) => {
            egui::RichText::new(format!("{:.digits$e} ({exact:.digits$e})", row.variance))
        }
        (Some(exact), Some(_)) => {
            egui::RichText::new(format!("{:.digits$e}? ({exact:.digits$e})", row.variance))
                .color(palette::WARNING)
        }
        (None, None) => egui::RichText::new(format!("{:.digits$e} (none)", row.variance)),
        (None, Some(_)) => {
            egui::RichText::new(format!("{:.digits$e}?", row.variance)).color(palette::WARNING)
        }
    });
    if let Some(why) = &row.variance_unreliable {
        variance.on_hover_text(palette::display(&format!(
            "sample variance unreliable: {why}{}",
            if row.exact_variance.is_some() {
                "; the efficiency uses the closed form"
            } else {
                ""
            }
        )));
    }
    ui.label(with_expected(
        row.lookups_per_walk,
        row.expected_lookups_per_walk,
    ));
    // A method with no tentative collision among its events (regular tracking, ray marching)
    // counts its steps there: it has none.
    let tentative = nullscope_core::Method::from_name(row.method).is_ok_and(|method| {
        method
            .info()
            .events
            .iter()
            .any(|spec| spec.kind == nullscope_core::EventKind::Null)
    });
    ui.label(if tentative {
        with_expected(row.tentative_per_walk, row.expected_tentative_per_walk)
    } else {
        "none".to_owned()
    });
    if !narrow {
        ui.label(format!("{:.0}", row.nanoseconds_per_walk));
    }
}

/// The relative efficiency as a bar and a number, in the body's size: 1 (the baseline) is a
/// quarter of the bar's room, and each doubling adds a step.
fn efficiency_bar_ui(ui: &mut egui::Ui, relative: Option<f64>, biased: bool, efficiency: f64) {
    let relative = relative.filter(|value| value.is_finite() && *value > 0.0);
    let font = egui::TextStyle::Body.resolve(ui.style());
    let text_color = ui.visuals().text_color();
    let figure = ui.painter().layout_no_wrap(
        relative.map_or("—".to_owned(), |relative| format!("{relative:.2}×")),
        font,
        text_color,
    );
    // The figure after the bar's room (or alone, with no bar), a point to spare around it so
    // that nothing of its glyphs is clipped.
    let figure_left = if relative.is_some() {
        BAR_ROOM + 5.0
    } else {
        0.0
    };
    let size = egui::vec2(
        figure_left + figure.size().x + 2.0,
        figure.size().y.max(16.0) + 2.0,
    );
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::hover());
    // The efficiency itself, 1/(variance × lookups), on hover: the table has no room for it.
    if efficiency.is_finite() {
        response.on_hover_text(format!(
            "efficiency 1/(variance × lookups) = {efficiency:.3e}"
        ));
    }
    let painter = ui.painter_at(rect);
    let figure_top = rect.center().y - 0.5 * figure.size().y;
    painter.galley(
        egui::pos2(rect.left() + figure_left + 1.0, figure_top),
        figure,
        text_color,
    );
    let Some(relative) = relative else {
        return;
    };
    let steps = (relative.log2() + 2.0).clamp(0.0, 8.0) as f32;
    let width = BAR_ROOM * steps / 8.0;
    let color = if biased {
        palette::WARNING
    } else {
        palette::ESCAPE
    };
    painter.rect_filled(
        egui::Rect::from_min_size(
            egui::pos2(rect.left(), rect.center().y - 5.0),
            egui::vec2(width.max(1.0), 10.0),
        ),
        2.0,
        color.gamma_multiply(0.7),
    );
}

#[cfg(test)]
mod tests {
    use nullscope_core::Family;
    use nullscope_core::compare::{CompareRow, Quantity, VarianceSource};

    use super::{ComparePanel, rank_key};

    /// A row of `quantity` with a relative efficiency (None: its baseline is unranked) and an
    /// efficiency (NaN: its variance cannot be trusted).
    fn row(
        method: &'static str,
        quantity: Quantity,
        relative: Option<f64>,
        efficiency: f64,
    ) -> CompareRow {
        CompareRow {
            method,
            quantity,
            family: match quantity {
                Quantity::Transmittance => Family::Transmittance,
                Quantity::SingleScattering => Family::Light,
            },
            estimate: 0.5,
            std_error: 0.01,
            exact: 0.5,
            bias: 0.0,
            sigmas_off: 0.0,
            sigmas_off_exact: None,
            biased: false,
            why_biased: None,
            variance: 0.1,
            exact_variance: None,
            efficiency_from: if efficiency.is_nan() {
                VarianceSource::Unreliable
            } else {
                VarianceSource::Sample
            },
            variance_unreliable: efficiency.is_nan().then(|| "a heavy tail".to_owned()),
            lookups_per_walk: 1.0,
            expected_lookups_per_walk: None,
            tentative_per_walk: 1.0,
            expected_tentative_per_walk: None,
            efficiency,
            relative_efficiency: relative,
            nanoseconds_per_walk: 1.0,
            walks: 100,
        }
    }

    #[test]
    fn rows_group_by_family_then_sort_by_efficiency_with_the_unranked_last() {
        let mut panel = ComparePanel {
            sort_by_efficiency: true,
            ..ComparePanel::default()
        };
        panel.rows = vec![
            // L_ss rows whose baseline is unranked: no relative efficiency, sorted by their own.
            row("light-a", Quantity::SingleScattering, None, 3.0e-9),
            row("light-unranked", Quantity::SingleScattering, None, f64::NAN),
            row("light-b", Quantity::SingleScattering, None, 9.0e-9),
            row("t-slow", Quantity::Transmittance, Some(0.5), 2.0),
            row("t-unranked", Quantity::Transmittance, None, f64::NAN),
            row("t-fast", Quantity::Transmittance, Some(4.0), 16.0),
            // A free-path sampler, less efficient than t-fast: its group still comes first.
            CompareRow {
                family: Family::FreePath,
                ..row("f-path", Quantity::Transmittance, Some(1.0), 4.0)
            },
        ];
        let names: Vec<&str> = panel
            .order()
            .into_iter()
            .map(|index| panel.rows[index].method)
            .collect();
        assert_eq!(
            names,
            [
                "f-path",
                "t-fast",
                "t-slow",
                "t-unranked",
                "light-b",
                "light-a",
                "light-unranked"
            ]
        );
        assert_eq!(rank_key(&panel.rows[1]), f64::NEG_INFINITY);
        // Unsorted: the groups, each in the registry's order.
        panel.sort_by_efficiency = false;
        assert_eq!(panel.order(), vec![6, 3, 4, 5, 0, 1, 2]);
    }
}
