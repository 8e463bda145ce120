#![forbid(unsafe_code)]
//! The lesson panel: a lesson's steps one at a time, at the top of the side panel. Each step opens
//! its scene and method, says a few sentences, gives one thing to do with the controls it names
//! right under it (in sight without scrolling), and says when it is done.

use super::model::{Model, Notice};
use super::palette;
use nullscope_core::lesson::{Check, Lesson, Step};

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
        self.shown_step()
            .and_then(|step| step.check.as_ref())
            .is_some_and(|check| matches!(check, Check::Method(_)) && !check_holds(check, model))
    }

    /// Whether the step shown is about accumulated walks (its controls then lead with "Run many
    /// walks"; else with the walk's own buttons).
    pub fn is_about_many_walks(&self) -> bool {
        self.shown_step().is_some_and(is_about_many_walks)
    }

    /// Whether the step shown asks for a tightness (its controls then have "Fit tight").
    pub fn asks_for_tightness(&self) -> bool {
        self.shown_step()
            .is_some_and(|step| matches!(step.check, Some(Check::EfficiencyAtLeast(_))))
    }

    /// The step shown, if any.
    fn shown_step(&self) -> Option<&Step> {
        self.lesson
            .as_ref()
            .and_then(|lesson| lesson.steps.get(self.step))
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

    /// Applies the step shown when it changed, then draws the panel. `controls` draws the
    /// controls the step's task names (where the side panel's own are hidden), right under its
    /// task, in sight without scrolling.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &mut Model,
        controls: impl FnOnce(&mut egui::Ui, &mut Model),
    ) {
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
        });
        if let Some(index) = step_numbers_ui(ui, current, *step, done_steps) {
            go = Some(index);
        }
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
        controls(ui, model);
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
        // Below the steps' list, out of the way of the step's own rows.
        if ui.small_button("close the lesson").clicked() {
            close = true;
        }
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
    model.show_statistics = is_about_many_walks(step);
}

/// Whether `step` is about accumulated walks: it runs them when it opens, reads their statistics,
/// or checks their count. Its controls then have "Run many walks".
fn is_about_many_walks(step: &Step) -> bool {
    step.run_many || step.statistics || matches!(step.check, Some(Check::WalksAtLeast(_)))
}

/// The row of the steps' numbers (green once a step's task was done); returns the step clicked.
/// The numbers stay on one row where they fit, else on as few even rows as fit: never one left
/// alone on a row.
fn step_numbers_ui(
    ui: &mut egui::Ui,
    lesson: &Lesson,
    shown: usize,
    done_steps: &std::collections::BTreeSet<usize>,
) -> Option<usize> {
    let mut go = None;
    ui.scope(|ui| {
        // Close together, so that a narrow panel keeps all the numbers on one row.
        ui.spacing_mut().item_spacing.x = 2.0;
        ui.spacing_mut().button_padding.x = 4.0;
        let labels: Vec<egui::RichText> = (0..lesson.steps.len())
            .map(|index| {
                let label = egui::RichText::new(format!("{}", index + 1)).small();
                if done_steps.contains(&index) {
                    label.color(palette::ESCAPE).strong()
                } else {
                    label
                }
            })
            .collect();
        let widths: Vec<f32> = labels
            .iter()
            .map(|label| {
                egui::WidgetText::from(label.clone())
                    .into_galley(
                        ui,
                        Some(egui::TextWrapMode::Extend),
                        f32::INFINITY,
                        egui::TextStyle::Button,
                    )
                    .size()
                    .x
                    + 2.0 * ui.spacing().button_padding.x
            })
            // Whole points, and a little room to spare: the buttons' rects are rounded to pixels.
            .map(f32::ceil)
            .collect();
        let room = ui.available_width() - 2.0;
        let per_row = numbers_per_row(&widths, ui.spacing().item_spacing.x, room);
        let indices: Vec<usize> = (0..labels.len()).collect();
        for row in indices.chunks(per_row) {
            ui.horizontal(|ui| {
                for &index in row {
                    let title = &lesson.steps[index].title;
                    let hover = if done_steps.contains(&index) {
                        format!("{title} (done)")
                    } else {
                        title.clone()
                    };
                    if ui
                        .selectable_label(index == shown, labels[index].clone())
                        .on_hover_text(hover)
                        .clicked()
                    {
                        go = Some(index);
                    }
                }
            });
        }
    });
    go
}

/// How many of the buttons `widths` wide go on a row `room` wide, `spacing` apart: all of them
/// where they fit, else as many as an even split into the fewest rows that fit allows (at least
/// one).
fn numbers_per_row(widths: &[f32], spacing: f32, room: f32) -> usize {
    let fits = |per_row: usize| {
        widths.chunks(per_row).all(|row| {
            row.iter().sum::<f32>() + spacing * row.len().saturating_sub(1) as f32 <= room
        })
    };
    (1..=widths.len())
        .map(|rows| widths.len().div_ceil(rows))
        .find(|&per_row| fits(per_row))
        .unwrap_or(1)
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

#[cfg(test)]
mod tests {
    use super::numbers_per_row;

    #[test]
    fn the_step_numbers_split_into_even_rows_only_where_one_row_does_not_fit() {
        // Nine one-digit numbers and three two-digit ones, as the course's twelve steps.
        let widths: Vec<f32> = [[15.0; 9].as_slice(), [22.0; 3].as_slice()].concat();
        // 9 × 15 + 3 × 22 + 11 × 2 = 223: one row where that fits.
        assert_eq!(numbers_per_row(&widths, 2.0, 223.0), 12);
        // Else two rows of six, never eleven and one left alone.
        assert_eq!(numbers_per_row(&widths, 2.0, 200.0), 6);
        // Three rows of four where two do not fit either (15 × 3 + 22 × 3 + 2 × 5 = 121 > 100).
        assert_eq!(numbers_per_row(&widths, 2.0, 100.0), 4);
        // One a row at the narrowest.
        assert_eq!(numbers_per_row(&widths, 2.0, 10.0), 1);
        assert_eq!(numbers_per_row(&[], 2.0, 100.0), 1);
    }
}
