#![forbid(unsafe_code)]
//! The side panel's majorant section: kind, level, cells, scale, "fit tight", and the control
//! medium; with the core's diagnostics of the majorant.

use super::edit;
use super::model::{Model, WidgetEdit};
use super::palette::{self, MAJ};
use super::scene_panel::edit_or_notice;
use nullscope_core::cells::{GridFigures, GridSuggestion, suggest_grid};
use nullscope_core::{ControlSpec, MajorantSpec};

/// The majorant section's own state: the grid suggestion's crossing weight and its result.
#[derive(Default)]
pub struct MajorantPanel {
    /// The cost of stepping into a cell, in lookups, that the suggestion weighs.
    pub crossing_weight: f64,
    /// The last suggestion, with the scene revision and the figures of the grid on screen then.
    pub suggestion: Option<Suggestion>,
}

/// A grid suggested for one scene revision.
pub struct Suggestion {
    /// The scene revision.
    pub revision: u64,
    /// The majorant on screen, for the same crossing weight.
    pub current: GridFigures,
    /// The suggestion.
    pub grid: GridSuggestion,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Constant,
    Grid,
    Cells,
    Segments,
}

impl MajorantPanel {
    /// Draws the section.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {
            crossing_weight,
            suggestion,
        } = self;
        ui.heading(format!("Majorant {MAJ}"));
        let info = model.method.info();
        if !info.uses_majorant {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!(
                        "{} does not use this majorant: what follows is for the methods that \
                         do (the tracking methods, ratio tracking, …).",
                        info.name
                    ))
                    .color(ui.visuals().weak_text_color()),
                )
                .wrap(),
            );
        }
        let file = model.doc().file().clone();
        let setup = std::sync::Arc::clone(model.doc().setup());
        let kind = match &file.majorant {
            MajorantSpec::Constant(_) => Kind::Constant,
            MajorantSpec::Grid { .. } => Kind::Grid,
            MajorantSpec::Cells(_) => Kind::Cells,
            MajorantSpec::Segments(_) => Kind::Segments,
        };
        let mut new_kind = kind;
        ui.horizontal_wrapped(|ui| {
            ui.radio_value(&mut new_kind, Kind::Constant, "constant");
            ui.radio_value(&mut new_kind, Kind::Grid, "fitted grid");
            ui.radio_value(&mut new_kind, Kind::Cells, "cells by hand");
            if kind == Kind::Segments {
                ui.radio_value(&mut new_kind, Kind::Segments, "a renderer's segments");
            }
        });
        if new_kind != kind {
            let mut edited = file.clone();
            edited.majorant = match new_kind {
                Kind::Constant => MajorantSpec::Constant(
                    setup
                        .majorant
                        .values()
                        .iter()
                        .copied()
                        .fold(edit::MIN_MAJORANT, f64::max),
                ),
                Kind::Grid => MajorantSpec::Grid {
                    cells: 16,
                    scale: 1.0,
                },
                Kind::Cells => {
                    let fitted =
                        nullscope_core::Majorant::fit_over(setup.media().as_slice(), 16, 1.0);
                    MajorantSpec::Cells(fitted.function.values().to_vec())
                }
                Kind::Segments => file.majorant.clone(),
            };
            edit_or_notice(model, edited);
        }

        let mut edited = file.clone();
        let mut widgets = WidgetEdit::default();
        match &mut edited.majorant {
            MajorantSpec::Constant(value) => {
                ui.horizontal(|ui| {
                    let label = ui.label(format!("{MAJ} ="));
                    let response = ui
                        .add(
                            egui::DragValue::new(value)
                                .clamp_existing_to_range(false)
                                .speed(0.01)
                                .range(edit::MIN_MAJORANT..=10_000.0),
                        )
                        .labelled_by(label.id)
                        .on_hover_text("Or drag the orange line in the plot");
                    widgets.add(&response);
                });
            }
            MajorantSpec::Grid { cells, scale } => {
                ui.horizontal(|ui| {
                    let label = ui.label("cells");
                    let response = ui
                        .add(
                            egui::DragValue::new(cells)
                                .clamp_existing_to_range(false)
                                .speed(0.2)
                                .range(1..=512),
                        )
                        .labelled_by(label.id);
                    widgets.add(&response);
                    let label = ui.label("scale (× max of μt)");
                    let response = ui
                        .add(
                            egui::DragValue::new(scale)
                                .clamp_existing_to_range(false)
                                .speed(0.01)
                                .range(0.05..=20.0)
                                .max_decimals(2),
                        )
                        .labelled_by(label.id)
                        .on_hover_text("1 is tight, above 1 loose, below 1 does not bound");
                    widgets.add(&response);
                });
            }
            MajorantSpec::Segments(segments) => {
                ui.label(
                    egui::RichText::new(format!(
                        "{} segments as the renderer gave them: drag a step in the plot to \
                         change its level",
                        segments.len()
                    ))
                    .small(),
                );
            }
            MajorantSpec::Cells(values) => {
                ui.label(
                    egui::RichText::new(format!(
                        "{} cells: drag each orange step in the plot",
                        values.len()
                    ))
                    .small(),
                );
                ui.horizontal(|ui| {
                    if ui.small_button("scale × 0.9").clicked() {
                        values.iter_mut().for_each(|value| *value *= 0.9);
                        widgets.changed = true;
                    }
                    if ui.small_button("scale × 1.1").clicked() {
                        values.iter_mut().for_each(|value| *value *= 1.1);
                        widgets.changed = true;
                    }
                });
            }
        }
        model.edit_from_widgets(widgets, edited, "majorant");
        fit_tight_ui(ui, model);

        let diagnostics = &model.doc().setup().diagnostics();
        let bound = &diagnostics.bound;
        let integral = diagnostics.integral;
        let efficiency = diagnostics.efficiency;
        ui.horizontal_wrapped(|ui| {
            ui.spacing_mut().item_spacing.x = 0.0;
            super::glossary::term_ui(
                ui,
                format!(
                    "∫{MAJ} = {integral:.3}: the mean tentative collisions of a walk that \
                     crosses the whole ray"
                ),
                super::glossary::Term::PerCrossing,
            );
            ui.label("; ");
            super::glossary::term_ui(
                ui,
                format!(
                    "tightness ∫μt/∫{MAJ} = {efficiency:.3}, the share of them μt would make real"
                ),
                super::glossary::Term::Efficiency,
            );
        });
        if bound.bounding {
            let note = if diagnostics.fit_guaranteed && bound.guaranteed {
                "bounds μt everywhere"
            } else {
                "bounds μt at every sampled point (not guaranteed)"
            };
            ui.label(egui::RichText::new(note).color(palette::ESCAPE));
        } else {
            ui.label(
                egui::RichText::new(format!(
                    "does NOT bound μt on {} (largest deficit {:.3})",
                    bound.intervals_text(),
                    bound.largest_deficit
                ))
                .color(palette::WARNING),
            );
        }

        suggestion_ui(ui, model, crossing_weight, suggestion);

        let uses_control = model.method.info().uses_control;
        let header = egui::CollapsingHeader::new(
            "Control μc, a known part of μt (decomposition, residual ratio)",
        )
        .default_open(uses_control)
        .open(if uses_control { Some(true) } else { None })
        .show(ui, |ui| {
            super::glossary::term_ui(
                ui,
                "μr = μt − μc, the residual, is what these methods walk",
                super::glossary::Term::Residual,
            );
            control_ui(ui, model);
        });
        super::glossary::explained(header.header_response, super::glossary::Term::Control);
    }
}

fn control_ui(ui: &mut egui::Ui, model: &mut Model) {
    let file = model.doc().file().clone();
    let mut edited = file.clone();
    let mut minimum = matches!(file.control, ControlSpec::Minimum);
    if ui.checkbox(&mut minimum, "the minimum of μt").changed() {
        edited.control = if minimum {
            ControlSpec::Minimum
        } else {
            ControlSpec::Constant(model.doc().setup().control.min_value())
        };
        edit_or_notice(model, edited.clone());
        return;
    }
    let mut widgets = WidgetEdit::default();
    if let ControlSpec::Constant(value) = &mut edited.control {
        ui.horizontal(|ui| {
            let label = ui.label("μc =");
            let response = ui
                .add(
                    egui::DragValue::new(value)
                        .clamp_existing_to_range(false)
                        .speed(0.01)
                        .range(0.0..=10_000.0),
                )
                .labelled_by(label.id);
            widgets.add(&response);
        });
    } else if let ControlSpec::Cells(values) = &edited.control {
        ui.label(format!("{} cells, set in the scene file", values.len()));
    }
    model.edit_from_widgets(widgets, edited, "control");
    let check = &model.doc().setup().control_check();
    if !check.bounding {
        ui.label(
            egui::RichText::new(format!(
                "the control exceeds μt on {}",
                check.intervals_text()
            ))
            .color(palette::WARNING),
        );
    }
}

/// "Suggest a grid": the tight fit of equal cells that costs least per unit of efficiency for a
/// crossing weight, beside the majorant on screen, and a button that uses it.
fn suggestion_ui(
    ui: &mut egui::Ui,
    model: &mut Model,
    crossing_weight: &mut f64,
    suggestion: &mut Option<Suggestion>,
) {
    let revision = model.doc().revision();
    egui::CollapsingHeader::new("Suggest a grid")
        .default_open(false)
        .show(ui, |ui| {
            ui.label(
                egui::RichText::new(format!(
                    "One crossing of the ray costs ∫{MAJ} lookups plus w per cell stepped into, as \
                     a renderer's DDA pays; the suggestion is the tight grid of equal cells with \
                     the least cost / efficiency."
                ))
                .small(),
            );
            ui.horizontal(|ui| {
                let label = ui.label("crossing weight w");
                ui.add(
                    egui::DragValue::new(crossing_weight)
                        .range(0.0..=100.0)
                        .speed(0.01),
                )
                .labelled_by(label.id)
                .on_hover_text("lookups that stepping into one cell costs (0: cells are free)");
                if ui.button("Suggest").clicked() {
                    let setup = model.doc().setup();
                    let bounding = setup.diagnostics().bound.bounding;
                    *suggestion = Some(Suggestion {
                        revision,
                        current: GridFigures::of(
                            setup.media(),
                            &setup.majorant,
                            bounding,
                            *crossing_weight,
                        ),
                        grid: suggest_grid(setup.media(), *crossing_weight),
                    });
                }
            });
            let Some(found) = suggestion.as_ref() else {
                return;
            };
            if found.revision != revision {
                ui.label(
                    egui::RichText::new("The scene changed: suggest again.")
                        .color(palette::WARNING),
                );
                return;
            }
            egui::Grid::new("grid suggestion")
                .striped(true)
                .show(ui, |ui| {
                    for header in [
                        "",
                        "cells",
                        &format!("∫{MAJ}"),
                        "tightness",
                        "cost / tightness",
                    ] {
                        ui.label(egui::RichText::new(header).strong());
                    }
                    ui.end_row();
                    for (name, figures) in [
                        ("on screen", &found.current),
                        ("suggested", &found.grid.best),
                    ] {
                        ui.label(name);
                        ui.label(figures.cells.to_string());
                        ui.label(format!("{:.3}", figures.majorant_integral));
                        ui.label(format!("{:.3}", figures.efficiency));
                        ui.label(format!("{:.3}", figures.cost_per_efficiency));
                        ui.end_row();
                    }
                });
            if !found.current.bounding {
                ui.label(
                    egui::RichText::new(
                        "The grid on screen does not bound μt: its figures hide a bias.",
                    )
                    .small()
                    .color(palette::WARNING),
                );
            }
            let cells = found.grid.best.cells;
            if ui
                .button(format!("Use the suggested {cells}-cell grid"))
                .on_hover_text("Make the majorant this tight fit (Undo brings the old one back)")
                .clicked()
            {
                let mut edited = model.doc().file().clone();
                edited.majorant = MajorantSpec::Grid { cells, scale: 1.0 };
                edit_or_notice(model, edited);
            }
        });
}

/// "Fit tight": the majorant becomes the maximum of μt (here, and among a lesson's controls).
pub(crate) fn fit_tight_ui(ui: &mut egui::Ui, model: &mut Model) {
    if ui
        .button("Fit tight")
        .on_hover_text("Make the majorant the maximum of μt: as few null collisions as it can")
        .clicked()
    {
        let setup = std::sync::Arc::clone(model.doc().setup());
        let fitted = edit::fit_tight(model.doc().file(), setup.media());
        edit_or_notice(model, fitted);
    }
}
