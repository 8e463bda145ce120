#![forbid(unsafe_code)]
//! The side panel's method and walk section: the method picker with every method of the core,
//! the walk controls, and the log of the walk being animated.

use super::animation::{self, MAX_SPEED};
use super::model::Model;
use super::palette;
use nullscope_core::{Family, Method, OptionSpec};

/// The method section's own state.
#[derive(Default)]
pub struct MethodPanel {
    /// Whether the event log is shown.
    pub show_log: bool,
}

impl MethodPanel {
    /// Draws the section.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self { show_log } = self;
        method_picker_ui(ui, model);
        method_text_ui(ui, model, show_log);
    }
}

/// What a lesson's step asks of its controls: which leads, and whether "Fit tight" shows.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LessonAsks {
    /// The step asks for a method: the method menu leads.
    pub(crate) method: bool,
    /// The step is about accumulated walks: "Run many walks" leads; else the walk's buttons.
    pub(crate) many_walks: bool,
    /// The step asks for a tightness: "Fit tight" shows, with the tightness.
    pub(crate) tightness: bool,
}

/// A lesson's own controls, where the side panel's are hidden (a compact screen): the method, the
/// walk's buttons and "Fit tight", which the steps' tasks name.
/// The tasks' controls come first, above the fold of a 720-row screen; the method's summary last.
pub(crate) fn lesson_controls_ui(ui: &mut egui::Ui, model: &mut Model, asks: LessonAsks) {
    // "Fit tight" first where the step asks for a tightness (its task); elsewhere not at all:
    // before the lesson defines it, it is a word with no meaning yet.
    if asks.tightness && model.method.info().uses_majorant {
        ui.horizontal_wrapped(|ui| {
            super::majorant_panel::fit_tight_ui(ui, model);
            let text = format!(
                "tightness ∫μt/∫{} = {:.3}",
                palette::MAJ,
                model.doc().setup().diagnostics().efficiency
            );
            super::glossary::explained(ui.label(text), super::glossary::Term::Efficiency);
        });
    }
    // Then what the task names, at the top where the panel shows it without scrolling: the
    // method menu while the step asks for a method, "Run many walks" on a step about many walks,
    // else the walk's own buttons (Step, New walk).
    if !asks.many_walks {
        walk_controls_ui(ui, model, false);
    }
    if asks.method {
        method_picker_ui(ui, model);
    }
    run_many_ui(ui, model);
    // The method's settings (spectral tracking's scheme, ray marching's step), which tasks name,
    // above the method menu where the step does not ask for a method.
    for spec in model.method.info().options {
        option_ui(ui, model, spec);
    }
    if !asks.method {
        method_picker_ui(ui, model);
    }
    if asks.many_walks {
        walk_controls_ui(ui, model, false);
    }
    ui.label(egui::RichText::new(palette::display(model.method.info().summary)).italics());
    // Its symbols, which the side panel's method section gives where it shows.
    method_symbols_ui(ui, model);
}

/// The method's symbols, in one small wrapped paragraph.
fn method_symbols_ui(ui: &mut egui::Ui, model: &Model) {
    ui.add(
        egui::Label::new(
            egui::RichText::new(palette::display(super::glossary::method_symbols(
                model.method,
            )))
            .small(),
        )
        .wrap(),
    );
}

/// The method's heading and menu, one column per family.
fn method_picker_ui(ui: &mut egui::Ui, model: &mut Model) {
    let mut method = model.method;
    {
        ui.horizontal(|ui| {
            let label = ui.heading("Method");
            egui::ComboBox::from_id_salt("method")
                .selected_text(egui::RichText::new(method.name()).strong())
                .width(190.0)
                .height(f32::INFINITY)
                .show_ui(ui, |ui| {
                    // One column per family, so that the list stays short on any screen.
                    ui.horizontal_top(|ui| {
                        for (family, title) in [
                            (Family::FreePath, "free paths"),
                            (Family::Transmittance, "transmittance T(L)"),
                            (Family::Light, "single scattering L_ss"),
                        ] {
                            ui.vertical(|ui| {
                                ui.label(egui::RichText::new(title).small().weak());
                                for &candidate in Method::all()
                                    .iter()
                                    .filter(|candidate| candidate.info().family == family)
                                {
                                    ui.selectable_value(&mut method, candidate, candidate.name())
                                        .on_hover_text(palette::display(candidate.info().summary));
                                }
                            });
                        }
                    });
                })
                .response
                .labelled_by(label.id);
        });
        if method != model.method {
            model.set_method(method);
        }
    }
}

/// The method's summary, symbols, settings and walk controls, under its menu.
fn method_text_ui(ui: &mut egui::Ui, model: &mut Model, show_log: &mut bool) {
    {
        let info = model.method.info();
        ui.label(egui::RichText::new(palette::display(info.summary)).italics());
        ui.label(egui::RichText::new(super::glossary::method_tags(info).join(" · ")).small());
        method_symbols_ui(ui, model);
        if let Err(error) = &model.analysis().check {
            ui.label(
                egui::RichText::new(palette::display(&format!("cannot run: {error}")))
                    .color(palette::WARNING),
            );
        }
        for spec in info.options {
            option_ui(ui, model, spec);
        }
        if let Some(note) = model
            .analysis()
            .prepared
            .as_ref()
            .and_then(|prepared| prepared.prepared_note())
        {
            ui.label(egui::RichText::new(palette::display(&note)).small());
        }

        ui.separator();
        ui.heading("Walks");
        walk_controls_ui(ui, model, true);
        ui.checkbox(show_log, "show the events of this walk");
        if *show_log {
            super::glossary::term_ui(
                ui,
                egui::RichText::new(
                    "one row per event: where (t), the uniform number u and its test u·μmaj \
                     against μt, what happened, and the weight w after it",
                )
                .small(),
                super::glossary::Term::U,
            );
            event_log_ui(ui, model);
        }
    }
}

/// The run-many button and the count of walks accumulated, with its reset.
fn run_many_ui(ui: &mut egui::Ui, model: &mut Model) {
    let runnable = model.runnable();
    let label = if model.accumulate {
        "Stop running many"
    } else {
        "Run many walks"
    };
    let button = egui::Button::new(egui::RichText::new(label).strong())
        .selected(model.accumulate)
        .min_size(egui::vec2(160.0, 0.0));
    if ui
        .add_enabled(runnable, button)
        .on_hover_text("Accumulate thousands of walks per frame into the histogram and estimates")
        .clicked()
    {
        model.set_accumulate(!model.accumulate);
    }
    let walks = model
        .engine
        .total()
        .map_or(0, nullscope_core::Accumulator::walks);
    ui.horizontal(|ui| {
        ui.label(format!("{walks} walks accumulated"));
        if ui.small_button("reset").clicked() {
            model.reset_walks();
        }
    });
}

/// The animation's controls, then (with `with_run_many`) the run-many button and the count, then
/// what the animated walk is.
fn walk_controls_ui(ui: &mut egui::Ui, model: &mut Model, with_run_many: bool) {
    let runnable = model.runnable();
    ui.horizontal_wrapped(|ui| {
        let play = if model.animation.playing {
            "Pause (Space)"
        } else {
            "Play (Space)"
        };
        if ui.add_enabled(runnable, egui::Button::new(play)).clicked() {
            model.animation.playing = !model.animation.playing;
        }
        if ui
            .add_enabled(runnable, egui::Button::new("Step (Right)"))
            .on_hover_text("Show the next event (right arrow key)")
            .clicked()
        {
            model.animation.playing = false;
            if !model.animation.step() {
                model.new_walk();
            }
        }
        if ui
            .add_enabled(runnable, egui::Button::new("New walk (N)"))
            .clicked()
        {
            model.new_walk();
        }
    });
    ui.add(
        egui::Slider::new(&mut model.animation.speed, 0.25..=MAX_SPEED)
            .logarithmic(true)
            .text("events/s")
            .max_decimals(2),
    );
    if with_run_many {
        run_many_ui(ui, model);
    }
    let mut back_to_method = false;
    if let Some(replay) = &model.animation.replay {
        let count = replay.walk_count();
        if !replay.is_playing() {
            ui.label(
                egui::RichText::new(format!(
                    "{} is not replayed on a chromatic scene (its μt differs by channel): the \
                     animation shows the method's own walks.",
                    replay.source
                ))
                .color(crate::app::palette::WARNING),
            );
        } else {
            ui.label(
                egui::RichText::new(format!(
                    "Replaying {}: walk {} of its {count}. The scene contradicts {} event(s) in {} \
                 walk(s) (a red cross on each, as its walk plays).",
                    replay.source,
                    model.animation.walk_index % count as u64 + 1,
                    replay.contradictions,
                    replay.contradicted_walks,
                ))
                .color(if replay.contradictions > 0 {
                    crate::app::palette::WARNING
                } else {
                    ui.visuals().text_color()
                }),
            );
        }
        back_to_method = ui
            .button("Back to the method's own walks")
            .on_hover_text("Stop replaying the trace; the animation draws the method's walks again")
            .clicked();
    }
    if back_to_method {
        model.animation.set_replay(None);
        model.notice = Some(crate::app::model::Notice::info(
            "the trace's replay ended: the animation shows the method's own walks",
        ));
    }
    ui.label(
        egui::RichText::new(format!(
            "animated walk #{}: {} of its {} event(s) shown{}; the animation's walks are not \
             among the walks accumulated",
            model.animation.walk_index + 1,
            model.animation.revealed.min(model.animation.trace.len()),
            model.animation.trace.len(),
            if model.show_past_walks {
                " (earlier walks faded)"
            } else {
                ""
            }
        ))
        .small(),
    );
}

/// One of the method's settings, as its spec describes it.
fn option_ui(ui: &mut egui::Ui, model: &mut Model, spec: &OptionSpec) {
    let length = model.doc().file().length;
    let mut value = model.doc().setup().setting(spec);
    ui.horizontal_wrapped(|ui| {
        let label = ui.label(spec.label).on_hover_text(spec.help);
        if !spec.choices().is_empty() {
            // A choice: one button per name.
            let mut chosen = None;
            for (index, name) in spec.choices().iter().enumerate() {
                let selected = value == index as f64;
                if ui
                    .selectable_label(selected, *name)
                    .on_hover_text(spec.help)
                    .clicked()
                    && !selected
                {
                    chosen = Some(index as f64);
                }
            }
            if let Some(value) = chosen {
                let mut options = model.doc().options().clone();
                options.settings.set(spec, value);
                if let Err(error) = model.set_options(options) {
                    model.notice = Some(super::model::Notice::error(error));
                }
            }
            return;
        }
        let drag = egui::DragValue::new(&mut value)
            .clamp_existing_to_range(false)
            .range(spec.slider_range(length));
        let drag = if spec.is_count() {
            drag.speed(0.25).fixed_decimals(0)
        } else {
            drag.speed(0.001)
        };
        let response = ui.add(drag).labelled_by(label.id);
        if response.changed() {
            let mut options = model.doc().options().clone();
            options.settings.set(spec, value);
            if let Err(error) = model.set_options(options) {
                model.notice = Some(super::model::Notice::error(error));
            }
        }
    });
}

/// The walk's events, one row each, in full: where, the uniform number's height `u·μmaj` against
/// `μt` and `μmaj`, what happened and the weight after it. The current row is highlighted; a
/// click on a row steps the animation there (and pauses it).
fn event_log_ui(ui: &mut egui::Ui, model: &mut Model) {
    let current = model.animation.revealed;
    let mut jump = None;
    egui::ScrollArea::vertical()
        .max_height(260.0)
        .id_salt("event log")
        .show(ui, |ui| {
            let visible = model.animation.visible();
            let testing = model
                .animation
                .current()
                .is_some_and(|(_, testing)| testing);
            for (index, event) in visible.iter().enumerate() {
                // The event under test keeps its outcome to itself until the plot shows it.
                let line = if testing && index + 1 == current {
                    format!(
                        "{}. tentative collision at t = {:.3}: being tested",
                        index + 1,
                        event.t
                    )
                } else {
                    animation::log_line(model.method, index, event)
                };
                let text = egui::RichText::new(line).monospace().size(12.0);
                let row = ui
                    .add(egui::Button::selectable(index + 1 == current, text).wrap())
                    .on_hover_text("Step the animation back to this event");
                if row.clicked() {
                    jump = Some(index + 1);
                }
            }
        });
    if let Some(revealed) = jump {
        model.animation.playing = false;
        model.animation.revealed = revealed;
    }
}
