#![forbid(unsafe_code)]
//! The convergence plot of the comparison window: the absolute error of several methods'
//! running estimates against the number of walks, on log–log axes, each beside its `σ/√N` line
//! (the closed-form σ where one exists). An unbiased method's error follows its line down at
//! slope −1/2; a biased one levels off at its bias. The curves run on the background thread.

use egui_plot::{Line, PlotBounds};
use nullscope_core::compare::{CompareRow, ConvergencePoint, compare_options, convergence};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::scene::Scene;

use super::background::BackgroundJob;
use super::glossary::Term;
use super::model::Model;
use super::palette;
use super::plot::{Glyph, legend_rows_ui};

/// The colours of the curves, in the order the methods are picked.
const COLORS: [egui::Color32; 6] = [
    egui::Color32::from_rgb(0, 110, 200),
    egui::Color32::from_rgb(210, 90, 0),
    egui::Color32::from_rgb(0, 150, 80),
    egui::Color32::from_rgb(160, 0, 160),
    egui::Color32::from_rgb(120, 90, 20),
    egui::Color32::from_rgb(0, 150, 160),
];

/// The most curves at once: one colour each.
pub const MAX_CURVES: usize = COLORS.len();

/// The methods plotted at first, those of them that the table has.
const DEFAULT_PICKS: [Method; 5] = [
    Method::Delta,
    Method::Ratio,
    Method::ResidualRatio,
    Method::UnbiasedRayMarching,
    Method::LightDelta,
];

/// One method's curve.
#[derive(Clone, Debug)]
pub struct Curve {
    /// The method.
    pub method: &'static str,
    /// Its points, 16, 32, 64, … walks.
    pub points: Vec<ConvergencePoint>,
}

/// The curves' job: one message per method done.
struct Running {
    revision: u64,
    job: BackgroundJob<Curve>,
}

/// The convergence plot's state.
#[derive(Default)]
pub struct ConvergencePanel {
    /// The methods plotted, in pick order (at most [`MAX_CURVES`]).
    pub picked: Vec<&'static str>,
    /// The curves computed, of the scene revision `revision`.
    pub curves: Vec<Curve>,
    /// The scene revision of the curves.
    pub revision: Option<u64>,
    running: Option<Running>,
}

impl ConvergencePanel {
    /// Whether curves are being computed.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Forgets the curves (a new table is coming), keeping the picks.
    pub fn clear(&mut self) {
        self.curves.clear();
        self.running = None;
        self.revision = None;
    }

    /// Picks the default methods among `rows` when none is picked.
    pub fn pick_defaults(&mut self, rows: &[CompareRow]) {
        if !self.picked.is_empty() {
            return;
        }
        for method in DEFAULT_PICKS {
            if let Some(row) = rows.iter().find(|row| row.method == method.name()) {
                self.picked.push(row.method);
            }
        }
    }

    /// Computes, in the background, the curves of the picked methods that are missing, with
    /// `walks` walks each.
    pub fn start(&mut self, model: &Model, rows: &[CompareRow], walks: u64) {
        let revision = model.doc().revision();
        if self.revision != Some(revision) {
            self.curves.clear();
            self.revision = Some(revision);
        }
        let missing: Vec<(&'static str, f64)> = self
            .picked
            .iter()
            .filter(|name| !self.curves.iter().any(|curve| curve.method == **name))
            .filter_map(|name| rows.iter().find(|row| row.method == *name))
            .map(|row| (row.method, row.exact))
            .collect();
        if missing.is_empty() {
            self.running = None;
            return;
        }
        let scene: Scene = model.doc().derived().scene.clone();
        let options = RunOptions {
            settings: model.doc().options().settings.clone(),
            ..super::document::app_options()
        };
        let job = BackgroundJob::spawn("nullscope-convergence", move |control, sender| {
            let Ok(setup) = scene.setup(&compare_options(&options)) else {
                return;
            };
            let setup = std::sync::Arc::new(setup);
            for (name, exact) in missing {
                let Ok(method) = Method::from_name(name) else {
                    continue;
                };
                let Ok(prepared) = method.prepare(&setup) else {
                    continue;
                };
                let points = convergence(&prepared, exact, walks, 1, control);
                if sender
                    .send(Curve {
                        method: name,
                        points,
                    })
                    .is_err()
                {
                    return;
                }
            }
        });
        self.running = job.map(|job| Running { revision, job });
    }

    /// Takes the curves the job sent; drops a job whose scene changed.
    pub fn pump(&mut self, model: &Model) {
        let Some(running) = &self.running else {
            return;
        };
        if running.revision != model.doc().revision() {
            self.running = None;
            return;
        }
        loop {
            match running.job.try_recv() {
                Ok(curve) => {
                    self.curves.retain(|old| old.method != curve.method);
                    self.curves.push(curve);
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => return,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.running = None;
                    return;
                }
            }
        }
    }

    /// The picks as toggles, one per method of the table, and the plot, `height` points high.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &Model, rows: &[CompareRow], walks: u64) {
        self.pump(model);
        if self.is_running() {
            ui.ctx().request_repaint();
        }
        ui.horizontal_wrapped(|ui| {
            ui.label(egui::RichText::new("Convergence, plot:").strong());
            let mut changed = false;
            for row in rows {
                let index = self.picked.iter().position(|name| *name == row.method);
                let mut on = index.is_some();
                let text = match index {
                    Some(index) => egui::RichText::new(row.method).color(COLORS[index]),
                    None => egui::RichText::new(row.method),
                };
                let full = index.is_none() && self.picked.len() >= MAX_CURVES;
                let sigma = if row.exact_variance.is_some() {
                    "the closed form"
                } else {
                    "measured (no closed form)"
                };
                let response = ui
                    .add_enabled(!full, egui::Checkbox::new(&mut on, text))
                    .on_hover_text(format!(
                        "plot {}'s error; its dashed s/√N line takes s, the standard deviation of one walk, from {sigma}",
                        row.method
                    ))
                    .on_disabled_hover_text(format!("at most {MAX_CURVES} curves at once"));
                if response.changed() {
                    changed = true;
                    if on {
                        self.picked.push(row.method);
                    } else {
                        self.picked.retain(|name| *name != row.method);
                        self.curves.retain(|curve| curve.method != row.method);
                    }
                }
            }
            if changed && !rows.is_empty() {
                self.start(model, rows, walks);
            }
        });
        ui.label(
            egui::RichText::new(
                "|estimate − exact| against the walks N, both on log scales, one solid line per \
                 method; its dashed line is s/√N, s the standard deviation of one walk (the closed form where there is \
                 one). An unbiased method's error follows its dashed line down at slope −1/2; a \
                 biased one levels off at its bias.",
            )
            .small(),
        );
        self.plot_ui(ui, rows, walks);
    }

    fn plot_ui(&self, ui: &mut egui::Ui, rows: &[CompareRow], walks: u64) {
        let height = 190.0;
        let first = (nullscope_core::compare::CONVERGENCE_FIRST as f64).log10();
        let last = (walks.max(100) as f64).log10();
        let mut lines: Vec<(String, egui::Color32, Vec<[f64; 2]>, bool)> = Vec::new();
        for (index, name) in self.picked.iter().enumerate() {
            let color = COLORS[index % COLORS.len()];
            let Some(row) = rows.iter().find(|row| row.method == *name) else {
                continue;
            };
            if let Some(curve) = self.curves.iter().find(|curve| curve.method == *name) {
                let points: Vec<[f64; 2]> = curve
                    .points
                    .iter()
                    .filter(|point| point.error > 0.0 && point.error.is_finite())
                    .map(|point| [(point.walks as f64).log10(), point.error.log10()])
                    .collect();
                lines.push(((*name).to_owned(), color, points, false));
            }
            let variance = row.exact_variance.unwrap_or(row.variance);
            let sigma = variance.max(0.0).sqrt();
            if sigma > 0.0 && sigma.is_finite() {
                // Unnamed: the legend names the method once; its checkbox says which σ.
                let label = String::new();
                let guide = vec![
                    [first, (sigma / 10f64.powf(first).sqrt()).log10()],
                    [last, (sigma / 10f64.powf(last).sqrt()).log10()],
                ];
                lines.push((label, color, guide, true));
            }
        }
        let (low, high) = lines
            .iter()
            .flat_map(|(_, _, points, _)| points.iter().map(|point| point[1]))
            .filter(|value| value.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), y| {
                (low.min(y), high.max(y))
            });
        let (low, high) = if low.is_finite() {
            (low.floor().max(high - 12.0), high.ceil().max(low + 1.0))
        } else {
            (-6.0, 0.0)
        };
        // The legend, a row above the plot (off the data): each method's line, then what its
        // dashed line is.
        let mut entries: Vec<(String, egui::Color32, Glyph, Option<Term>)> = lines
            .iter()
            .filter(|(name, _, _, dashed)| !dashed && !name.is_empty())
            .map(|(name, color, _, _)| (name.clone(), *color, Glyph::Line, None))
            .collect();
        if lines.iter().any(|(_, _, _, dashed)| *dashed) {
            entries.push((
                "dashed: that method's s/√N".to_owned(),
                palette::NULL,
                Glyph::Dashed,
                Some(Term::Sigma),
            ));
        }
        legend_rows_ui(ui, entries);
        let response = super::plot::still_plot("convergence of the methods")
            .height(height)
            .x_grid_spacer(egui_plot::log_grid_spacer(10))
            .y_grid_spacer(egui_plot::log_grid_spacer(10))
            .x_axis_formatter(|mark, _| super::estimate_view::power_of_ten_label(mark.value))
            .y_axis_formatter(|mark, _| super::estimate_view::power_of_ten_label(mark.value))
            .x_axis_label("walks N (log scale)")
            .y_axis_label("|estimate − exact| (log)")
            .show(ui, |plot_ui| {
                plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                    [first - 0.05, low - 0.1],
                    [last + 0.05, high + 0.1],
                ));
                for (name, color, points, dashed) in lines {
                    let line = Line::new(name, points)
                        .color(color)
                        .width(if dashed { 1.2 } else { 2.2 })
                        .allow_band(false);
                    let line = if dashed {
                        line.style(crate::app::palette::dashed())
                    } else {
                        line
                    };
                    plot_ui.line(line);
                }
            });
        if self.is_running() {
            ui.label(
                egui::RichText::new("computing the curves...")
                    .small()
                    .color(palette::WARNING),
            );
        }
        super::glossary::explain_rect(
            ui,
            response.response.rect,
            "convergence of the methods",
            super::glossary::Term::Sigma,
        );
    }
}
