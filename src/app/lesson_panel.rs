#![forbid(unsafe_code)]
//! The lesson bar: a lesson's steps one at a time, above the plot. Each step opens its scene and
//! method, says a few sentences, gives one thing to do, and says when it is done.

use super::model::{Model, Notice};
use super::palette;
use nullscope_core::lesson::{Check, Lesson};

/// The lesson being followed, if any, and where in it.
#[derive(Default)]
pub struct LessonPanel {
    /// The lesson.
    pub lesson: Option<Lesson>,
    /// The step shown, from 0.
    pub step: usize,
    /// The step whose scene and method were last applied.
    pub applied: Option<usize>,
    /// The steps whose task was seen done.
    pub done_steps: std::collections::BTreeSet<usize>,
}

impl LessonPanel {
    /// Starts `lesson` at its first step.
    pub fn start(&mut self, lesson: Lesson) {
        self.lesson = Some(lesson);
        self.step = 0;
        self.applied = None;
        self.done_steps.clear();
    }

    /// Whether a lesson is open.
    pub fn is_open(&self) -> bool {
        self.lesson.is_some()
    }

    /// Whether the step shown asks for a method that is not yet picked: the lesson's controls
    /// then put the method menu first, in sight.
    pub fn asks_for_a_method(&self, model: &Model) -> bool {
        self.lesson
            .as_ref()
            .and_then(|lesson| lesson.steps.get(self.step))
            .and_then(|step| step.check.as_ref())
            .is_some_and(|check| matches!(check, Check::Method(_)) && !check_holds(check, model))
    }

    /// Shows step `step`, if the lesson has it.
    pub fn go_to(&mut self, step: usize) {
        if let Some(lesson) = &self.lesson
            && step < lesson.steps.len()
        {
            self.step = step;
        }
    }

    /// Applies the step shown (its scene, method and settings) now, rather than on the bar's next
    /// frame: what is set after it (a link's walks) then holds.
    pub fn apply_step(&mut self, model: &mut Model) {
        if let Some(lesson) = &self.lesson {
            apply(lesson, self.step, model);
            self.applied = Some(self.step);
        }
    }

    /// Whether the current step's check holds (`None` when it has none, or no lesson is open).
    pub fn done(&self, model: &Model) -> Option<bool> {
        let lesson = self.lesson.as_ref()?;
        let check = lesson.steps.get(self.step)?.check.as_ref()?;
        Some(check_holds(check, model))
    }

    /// Applies the step shown when it changed, then draws the bar.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {
            lesson,
            step,
            applied,
            done_steps,
        } = self;
        let Some(current) = lesson.as_ref() else {
            return;
        };
        let count = current.steps.len();
        *step = (*step).min(count - 1);
        if *applied != Some(*step) {
            apply(current, *step, model);
            *applied = Some(*step);
        }
        let Some(shown) = current.steps.get(*step) else {
            return;
        };
        if let Some(check) = &shown.check
            && check_holds(check, model)
        {
            done_steps.insert(*step);
        }
        let mut go = None;
        let mut close = false;
        // The lesson's name small, over its controls: a narrow panel keeps both on a row each.
        ui.label(
            egui::RichText::new(format!("Lesson: {}", current.name))
                .small()
                .strong(),
        );
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(*step > 0, egui::Button::new("< Back"))
                .clicked()
            {
                go = Some(*step - 1);
            }
            ui.label(format!("step {} of {count}", *step + 1));
            if ui
                .add_enabled(*step + 1 < count, egui::Button::new("Next >"))
                .clicked()
            {
                go = Some(*step + 1);
            }
            if ui.small_button("close the lesson").clicked() {
                close = true;
            }
        });
        // Each step's number on a row of its own (green once its task was done), so that the
        // numbers wrap together, not one left behind after "Next >".
        ui.horizontal_wrapped(|ui| {
            // Close together, so that the eleven numbers keep to one row of a narrow panel.
            ui.spacing_mut().item_spacing.x = 2.0;
            ui.spacing_mut().button_padding.x = 5.0;
            ui.label(egui::RichText::new("steps:").small());
            for index in 0..count {
                let done = done_steps.contains(&index);
                let label = egui::RichText::new(format!("{}", index + 1)).small();
                let label = if done {
                    label.color(palette::ESCAPE).strong()
                } else {
                    label
                };
                let title = &current.steps[index].title;
                if ui
                    .selectable_label(index == *step, label)
                    .on_hover_text(if done {
                        format!("{title} (done)")
                    } else {
                        title.clone()
                    })
                    .clicked()
                {
                    go = Some(index);
                }
            }
        });
        ui.label(egui::RichText::new(format!("{}. {}", *step + 1, shown.title)).heading());
        // An equation stays on one line: no row breaks at its "=".
        let glued = |text: &str| palette::display(text).replace(" = ", "\u{a0}=\u{a0}");
        ui.add(egui::Label::new(glued(&shown.text)).wrap());
        ui.horizontal_wrapped(|ui| {
            ui.label(egui::RichText::new("Try:").strong());
            ui.add(egui::Label::new(glued(&shown.task)).wrap());
        });
        if let Some(check) = &shown.check {
            let (mark, color) = if check_holds(check, model) {
                ("done:", palette::ESCAPE)
            } else {
                ("to do:", ui.visuals().weak_text_color())
            };
            ui.label(
                egui::RichText::new(format!("{mark} {}", palette::display(&check.description())))
                    .color(color),
            );
        }
        egui::CollapsingHeader::new(format!("all {count} steps"))
            .id_salt("lesson steps")
            .show(ui, |ui| {
                for (index, listed) in current.steps.iter().enumerate() {
                    let mark = if done_steps.contains(&index) {
                        "done"
                    } else if listed.check.is_some() {
                        "to do"
                    } else {
                        "read"
                    };
                    let text = format!("{}. {} ({mark})", index + 1, listed.title);
                    let text = egui::RichText::new(text).small();
                    let text = if done_steps.contains(&index) {
                        text.color(palette::ESCAPE)
                    } else {
                        text
                    };
                    if ui.selectable_label(index == *step, text).clicked() {
                        go = Some(index);
                    }
                }
            });
        if let Some(index) = go {
            *step = index;
        }
        if close {
            *lesson = None;
            *applied = None;
        }
    }
}

/// Opens step `index` of `lesson`: its scene (one undo step), its method and settings, and its
/// walks.
fn apply(lesson: &Lesson, index: usize, model: &mut Model) {
    let Some(step) = lesson.steps.get(index) else {
        return;
    };
    model.load_file(
        Ok(step.scene.clone()),
        &format!("lesson step {} ({})", index + 1, step.scene.name),
    );
    let mut options = model.doc().options().clone();
    options.settings = step.settings.clone();
    if let Err(error) = model.set_options(options) {
        model.notice = Some(Notice::error(error));
    }
    model.set_method(step.method);
    model.set_accumulate(step.run_many);
    if step.volume {
        model.volume_request = Some(super::model::VolumeRequest::ShippedCloud);
    }
    // A step about accumulated walks shows where they go, the histogram and the estimates (which
    // the compact layout shows only on demand); any other step gives the room to the plot and
    // its strip, until its walks run.
    model.show_statistics =
        step.run_many || step.statistics || matches!(step.check, Some(Check::WalksAtLeast(_)));
}

/// Whether `check` holds on the model as it is.
pub fn check_holds(check: &Check, model: &Model) -> bool {
    let setup = model.doc().setup();
    match check {
        Check::Bounding(bounding) => setup.diagnostics().bound.bounding == *bounding,
        Check::WalksAtLeast(walks) => {
            model
                .engine
                .total()
                .map_or(0, nullscope_core::Accumulator::walks)
                >= *walks
        }
        Check::Method(name) => model.method.name() == name.as_str(),
        Check::EfficiencyAtLeast(value) => setup.diagnostics().efficiency >= *value,
    }
}
