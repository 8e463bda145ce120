#![forbid(unsafe_code)]
//! The majorant sweep window: the method on screen against the majorant's scale and its cell
//! count, as `nullscope sweep` prints them. Variance, cost and efficiency are each drawn relative
//! to the tight fit's, so that "a loose majorant costs this much, a non-bounding one biases" can
//! be read off; the tight and the best points are marked. It runs on a thread of its own and
//! starts again when the method, the scene or the crossing weight changes.

use std::sync::mpsc;

use egui_plot::{Line, MarkerShape, Points, VLine};
use nullscope_core::Method;
use nullscope_core::sweep::{SweepPoint, SweepSettings, best};

use super::background::BackgroundJob;
use super::glossary::{Term, explained};
use super::model::Model;
use super::palette;
use super::plot::{Glyph, legend_rows_ui};

/// What the sweep thread sends: a point of the scale sweep (`true`) or of the cell sweep.
type Message = (bool, SweepPoint);

/// The id of the window's area ("Majorant sweep"), for the layout check of the tests.
pub const WINDOW_ID: &str = "majorant sweep window";

/// The sweep window's own state.
pub struct SweepPanel {
    /// Whether the window is open.
    pub open: bool,
    /// Walks per point.
    pub walks: u64,
    /// The cost of crossing a cell, in lookups.
    pub crossing_weight: f64,
    /// The scale sweep's points so far.
    pub scales: Vec<SweepPoint>,
    /// The cell sweep's points so far.
    pub cells: Vec<SweepPoint>,
    /// What the points are of: the scene revision, the method and the crossing weight.
    pub key: Option<(u64, Method, u64)>,
    running: Option<BackgroundJob<Message>>,
}

impl Default for SweepPanel {
    fn default() -> Self {
        Self {
            open: false,
            walks: 20_000,
            crossing_weight: 0.0,
            scales: Vec::new(),
            cells: Vec::new(),
            key: None,
            running: None,
        }
    }
}

impl SweepPanel {
    /// Whether a sweep is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    fn key_of(&self, model: &Model) -> (u64, Method, u64) {
        (
            model.doc().revision(),
            model.method,
            self.crossing_weight.to_bits(),
        )
    }

    /// Starts sweeping the model's method on its scene.
    pub fn start(&mut self, model: &Model) {
        let scene = model.doc().derived().scene.clone();
        let method = model.method;
        let settings = SweepSettings {
            options: nullscope_core::methods::RunOptions {
                settings: model.doc().options().settings.clone(),
                ..super::document::app_options()
            },
            walks: self.walks,
            crossing_weight: self.crossing_weight,
        };
        let job = BackgroundJob::spawn("nullscope-sweep", move |control, sender| {
            let _ =
                nullscope_core::sweep::sweep(&scene, method, &settings, control, |scale, point| {
                    let _ = sender.send((scale, point.clone()));
                });
        });
        self.scales.clear();
        self.cells.clear();
        self.key = Some(self.key_of(model));
        self.running = job;
    }

    /// Takes the points the thread sent; starts again when what they are of has changed.
    pub fn pump(&mut self, model: &Model) {
        if self.open && self.key != Some(self.key_of(model)) {
            self.start(model);
        }
        let Some(running) = &self.running else {
            return;
        };
        loop {
            match running.try_recv() {
                Ok((true, point)) => self.scales.push(point),
                Ok((false, point)) => self.cells.push(point),
                Err(mpsc::TryRecvError::Empty) => break,
                Err(mpsc::TryRecvError::Disconnected) => {
                    self.running = None;
                    break;
                }
            }
        }
    }

    /// Draws the window when it is open.
    pub fn ui(&mut self, ctx: &egui::Context, model: &Model) {
        if !self.open {
            self.running = None;
            return;
        }
        self.pump(model);
        if self.is_running() {
            ctx.request_repaint();
        }
        let mut open = self.open;
        // Under the toolbar and from the window's left edge: on a small screen it covers the
        // plot whole, rather than leave a sliver of its axis beside its own.
        // Its top edge on the toolbar's foot, so that it covers the rows under the toolbar whole
        // rather than cut one through its middle.
        let screen = ctx.content_rect().size();
        let area = super::window_area::get(ctx);
        egui::Window::new("Majorant sweep")
            .constrain_to(area)
            .id(egui::Id::unique(WINDOW_ID))
            .open(&mut open)
            .default_pos(area.left_top() + egui::vec2(4.0, 0.0))
            .default_width(1000.0_f32.min(screen.x - 24.0).max(300.0))
            .default_height((area.height() - 30.0).clamp(300.0, 560.0))
            .show(ctx, |ui| self.contents_ui(ui, model));
        self.open = open;
    }

    fn contents_ui(&mut self, ui: &mut egui::Ui, model: &Model) {
        ui.horizontal(|ui| {
            ui.label(format!("method: {}", model.method.name()));
            ui.separator();
            let label = ui.label("cost of crossing one majorant cell, in lookups of μt");
            ui.add(
                egui::DragValue::new(&mut self.crossing_weight)
                    .range(0.0..=100.0)
                    .speed(0.05),
            )
            .labelled_by(label.id)
            .on_hover_text(
                "The cost of stepping into a majorant cell, in lookups: a renderer's DDA pays it \
                 for every cell a walk crosses",
            );
            let label = ui.label("walks per point");
            ui.add(
                egui::DragValue::new(&mut self.walks)
                    .range(1_000..=1_000_000)
                    .speed(500.0),
            )
            .labelled_by(label.id);
            if ui.button("Run again").clicked() {
                self.start(model);
            }
            if self.is_running() {
                ui.label("running...");
            }
        });
        // A line of what the curves are, in the body's size; their definitions fold away.
        ui.add(
            egui::Label::new(
                "Each curve is relative to the tight fit (scale 1), on a log scale: higher \
                 efficiency is better.",
            )
            .wrap(),
        );
        // Why ratio tracking's efficiency rises with the scale, from the core's closed forms
        // at the tight point: read cold, the rising curve looks like a bug. A line says it; the
        // reason in full, with its formulas, folds away with the definitions.
        let tight = self.scales.iter().find(|point| point.scale == 1.0);
        let limit = tight.and_then(|tight| {
            nullscope_core::sweep::loose_limit(
                model.method,
                tight,
                model.doc().derived().exact_transmittance(),
            )
            .map(|limit| (limit, tight))
        });
        if let Some((limit, tight)) = &limit {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!(
                        "Efficiency rises with a looser majorant (the left plot, scale > 1): {}'s variance falls \
                         faster than its lookups grow. As the scale grows past this \
                         range it tends to {:.1}× the tight fit's, never more. A finer grid \
                         (right) is a tighter majorant: the same trade, the other way.",
                        model.method.info().title,
                        limit.efficiency * tight.variance * tight.cost
                    ))
                    .color(palette::ESCAPE),
                )
                .wrap(),
            );
        }
        egui::CollapsingHeader::new("the curves, in full")
            .id_salt("sweep notes")
            .default_open(false)
            .show(ui, |ui| {
                ui.add(
                    egui::Label::new(
                        "Variance is that of one walk; cost is the lookups of μt plus the cost \
                         of a crossing × the cells crossed; efficiency is 1/(variance × cost). \
                         Each is divided by its value at the tight fit (on the right, at one \
                         cell). The status bar speaks of the main screen's walks, not of these.",
                    )
                    .wrap(),
                );
                if let Some((limit, _)) = &limit {
                    ui.add(
                        egui::Label::new(
                            egui::RichText::new(palette::display(&limit.explanation))
                                .color(palette::ESCAPE),
                        )
                        .wrap(),
                    );
                }
            });
        let unreliable = self
            .scales
            .iter()
            .chain(&self.cells)
            .filter(|point| point.efficiency.is_nan())
            .count();
        if unreliable > 0 {
            explained(
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(format!(
                            "{unreliable} point(s) left out of the efficiency curve: their \
                             sample variance is unreliable and there is no closed form"
                        ))
                        .color(palette::WARNING),
                    )
                    .wrap(),
                ),
                Term::VarianceTrust,
            );
        }
        // Below scale 1 the majorant does not bound μt: say what that does to this method.
        let info = model.method.info();
        ui.add(
            egui::Label::new(if info.needs_bound {
                format!(
                    "Below scale 1 the majorant does not bound μt: {} is biased there (red points).",
                    info.name
                )
            } else {
                format!(
                    "Below scale 1 the majorant does not bound μt: {} needs no bound and stays \
                     unbiased there.",
                    info.name
                )
            })
            .wrap(),
        );
        let any_biased = self
            .scales
            .iter()
            .chain(&self.cells)
            .any(|point| point.biased);
        let mut entries = vec![
            ("efficiency".to_owned(), palette::ESCAPE, Glyph::Line, None),
            (
                "variance".to_owned(),
                palette::ABSORPTION,
                Glyph::Line,
                None,
            ),
            ("cost".to_owned(), palette::MAJORANT, Glyph::Line, None),
        ];
        if any_biased {
            entries.push((
                "biased: the majorant does not bound there".to_owned(),
                palette::WARNING,
                Glyph::Filled(MarkerShape::Circle),
                None,
            ));
        }
        entries.push((
            // "Unbiased" only where some points are not.
            if any_biased {
                "the best unbiased point of the range swept".to_owned()
            } else {
                "the best point of the range swept".to_owned()
            },
            palette::EXACT,
            Glyph::Hollow(MarkerShape::Circle),
            None,
        ));
        entries.push((
            "tight (scale 1)".to_owned(),
            palette::EXACT,
            Glyph::Dashed,
            None,
        ));
        entries.push((
            "1: the same as the reference (tight; one cell)".to_owned(),
            palette::REFERENCE_LEVEL,
            Glyph::Line,
            None,
        ));
        legend_rows_ui(ui, entries);
        let width = (ui.available_width() - 12.0) / 2.0;
        let height = (ui.available_height() - 8.0).max(160.0);
        // Each sweep holds the other's variable still: the scales on the scene's grid of cells,
        // the cells at the tight fit.
        let scale_title = match self.scales.first() {
            Some(point) if point.cells == 1 => {
                "majorant scale on the tight fit (one constant)".to_owned()
            }
            Some(point) => format!(
                "majorant scale on the tight fit (a grid of {} cells)",
                point.cells
            ),
            None => "majorant scale on the tight fit".to_owned(),
        };
        ui.horizontal(|ui| {
            sweep_plot_ui(
                ui,
                "sweep scale",
                [width, height],
                &self.scales,
                |point| point.scale,
                &scale_title,
                true,
            );
            sweep_plot_ui(
                ui,
                "sweep cells",
                [width, height],
                &self.cells,
                |point| (point.cells as f64).log2(),
                "cells of the grid, each tight (scale 1; log scale)",
                false,
            );
        });
    }
}

/// A relative value's tick label on a log10 axis: 0.1, 0.5, 1, 2, 5, 10, 100.
fn relative_tick(mark: egui_plot::GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let value = 10f64.powf(mark.value);
    let leading = value / 10f64.powf(mark.value.floor());
    // Only the 1–2–5 marks of each decade, so that the labels never crowd.
    if [1.0, 2.0, 5.0]
        .iter()
        .any(|nice| (leading - nice).abs() < 1e-6 * nice)
    {
        // As many decimals as the mark needs: 0.05, 0.5, 2, 50, 200.
        let decimals = if value >= 1.0 {
            0
        } else {
            (-value.log10()).ceil().clamp(0.0, 12.0) as usize
        };
        format!("{value:.decimals$}")
    } else {
        String::new()
    }
}

/// Marks at the 1–2–5 values of every decade, on a log10 axis.
fn relative_marks(input: egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let (low, high) = input.bounds;
    let mut marks = Vec::new();
    let mut decade = low.floor() as i32 - 1;
    while f64::from(decade) <= high + 1.0 && marks.len() < 64 {
        for (nice, step) in [(1.0f64, 1.0), (2.0, 0.1), (5.0, 0.1)] {
            let value = f64::from(decade) + nice.log10();
            if value >= low && value <= high {
                marks.push(egui_plot::GridMark {
                    value,
                    step_size: step,
                });
            }
        }
        decade += 1;
    }
    marks
}

/// Marks at every whole power of two of the cell count (x is log2 of the cells); the even
/// powers count as a coarser step, so that their labels (1, 4, 16, 64, 256) show where the odd
/// ones have no room.
fn cell_marks(input: egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let (low, high) = input.bounds;
    // Every power labelled where they stand 30 points apart or more (egui_plot fades closer
    // labels); else the even ones.
    let points_per_unit = 8.0 / input.base_step_size.max(f64::MIN_POSITIVE);
    let all = points_per_unit >= 30.0;
    (low.ceil() as i32..=high.floor() as i32)
        .take(64)
        .map(|power| egui_plot::GridMark {
            value: f64::from(power),
            step_size: if all || power % 2 == 0 { 2.0 } else { 1.0 },
        })
        .collect()
}

/// The cell count at a mark: 1, 2, 4, … 256.
fn cell_tick(mark: egui_plot::GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    format!("{}", 2f64.powf(mark.value).round())
}

/// One sweep's plot: variance, cost and efficiency relative to the tight point's (for the cell
/// sweep, the one-cell grid's), against `x`.
fn sweep_plot_ui(
    ui: &mut egui::Ui,
    id: &str,
    size: [f32; 2],
    points: &[SweepPoint],
    x: impl Fn(&SweepPoint) -> f64,
    x_label: &str,
    tight_line: bool,
) {
    // The tight point, or the first with a trusted variance (a NaN reference would draw every
    // curve at 0).
    let reference = points
        .iter()
        .find(|point| point.scale == 1.0 && !point.biased && !point.efficiency.is_nan())
        .or(points.iter().find(|point| !point.efficiency.is_nan()));
    let best_index = best(points);
    let plot = super::plot::still_plot(id.to_owned())
        .width(size[0])
        .height(size[1])
        .x_axis_label(x_label.to_owned())
        .y_grid_spacer(relative_marks)
        .y_axis_formatter(relative_tick)
        .y_axis_label(if tight_line {
            "relative to tight (log scale)"
        } else {
            "relative to 1 cell (log scale)"
        });
    let plot = if tight_line {
        plot.x_grid_spacer(super::plot::nice_grid_spacer())
            .x_axis_formatter(super::plot::axis_label)
    } else {
        plot.x_grid_spacer(cell_marks).x_axis_formatter(cell_tick)
    };
    plot.show(ui, |plot_ui| {
        let Some(reference) = reference else {
            return;
        };
        // On a log10 axis; a value of 0 (no variance) has no place on it and is left out.
        let relative = |value: f64, base: f64| {
            if base > 0.0 && base.is_finite() && value > 0.0 {
                (value / base).log10()
            } else {
                f64::NAN
            }
        };
        for (name, color, value, base) in [
            (
                "efficiency",
                palette::ESCAPE,
                (|point: &SweepPoint| point.efficiency) as fn(&SweepPoint) -> f64,
                reference.efficiency,
            ),
            (
                "variance",
                palette::ABSORPTION,
                |point| point.variance,
                reference.variance,
            ),
            (
                "cost",
                palette::MAJORANT,
                |point| point.cost,
                reference.cost,
            ),
        ] {
            // A point whose variance cannot be trusted has no efficiency (NaN): left out.
            let line: Vec<[f64; 2]> = points
                .iter()
                .map(|point| [x(point), relative(value(point), base)])
                .filter(|xy| !xy[1].is_nan())
                .collect();
            plot_ui.line(Line::new(name, line.clone()).color(color).width(2.0));
            let biased: Vec<[f64; 2]> = points
                .iter()
                .filter(|point| point.biased)
                .map(|point| [x(point), relative(value(point), base)])
                .filter(|xy| !xy[1].is_nan())
                .collect();
            plot_ui.points(
                Points::new("", biased)
                    .radius(4.0)
                    .color(palette::WARNING)
                    .shape(MarkerShape::Circle),
            );
            if name == "efficiency"
                && let Some(best) = best_index
            {
                let point = &points[best];
                plot_ui.points(
                    Points::new("best", vec![[x(point), relative(value(point), base)]])
                        .radius(9.0)
                        .filled(false)
                        .color(palette::EXACT),
                );
            }
        }
        // The reference's level, 1 (0 on the log axis), named in the legend.
        plot_ui.hline(
            egui_plot::HLine::new("", 0.0)
                .color(palette::REFERENCE_LEVEL)
                .width(1.0),
        );
        if tight_line {
            plot_ui.vline(
                VLine::new("tight (scale 1)", x(reference))
                    .color(palette::EXACT)
                    .style(crate::app::palette::dashed()),
            );
        }
    });
}
