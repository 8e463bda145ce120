#![forbid(unsafe_code)]
//! The toolbar (files, sharing, the view, undo and the windows) and the keyboard shortcuts.

use super::model::{FileRequest, Model};
use super::plot::PlotPanel;

const UNDO: egui::KeyboardShortcut =
    egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Z);
const REDO: egui::KeyboardShortcut = egui::KeyboardShortcut::new(
    egui::Modifiers::COMMAND.plus(egui::Modifiers::SHIFT),
    egui::Key::Z,
);
const REDO_Y: egui::KeyboardShortcut =
    egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Y);

/// The keyboard shortcuts: undo and redo, Space (play or pause), → (the next event), N (a new
/// walk), Delete (the selected point) and F5 (the presenter layout).
pub fn shortcuts_ui(ui: &mut egui::Ui, model: &mut Model, plot_panel: &mut PlotPanel) {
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

/// The toolbar's "method on scene" in `room` points: the scene's `name` in full after the
/// method's `title`, else after its command-line name (`method`); then the same with the name up
/// to its first comma or parenthesis, then with that part's first three words; else the title
/// alone, or the method's name (the full text is on hover).
fn scene_label(ui: &egui::Ui, title: &str, method: &str, name: &str, room: f32) -> String {
    // Measured as the label lays it out (its font and style), with its spacing to the next item.
    let fits = |text: &str| {
        egui::WidgetText::from(egui::RichText::new(text).strong())
            .into_galley(
                ui,
                Some(egui::TextWrapMode::Extend),
                f32::INFINITY,
                egui::TextStyle::Body,
            )
            .size()
            .x
            + ui.spacing().item_spacing.x
            <= room
    };
    // A name's first part: before its first comma, colon or parenthesis (a preset's name says what it
    // is first, then its detail).
    let first_part = name.split([',', '(', ':']).next().unwrap_or(name).trim();
    let words: Vec<&str> = first_part.split_whitespace().take(3).collect();
    let three_words = words.join(" ");
    // The scene's whole name with either name of the method before any cut of it: a name cut
    // to three words ("the ray through") reads as cut off.
    [name, first_part, three_words.as_str()]
        .iter()
        .flat_map(|scene| {
            [
                format!("{title} on {scene}"),
                format!("{method} on {scene}"),
            ]
        })
        .chain([title.to_owned()])
        .find(|text| fits(text))
        .unwrap_or_else(|| method.to_owned())
}

/// The width, in points, of the toolbar's commands after the method and scene's name (File,
/// View, Undo and Redo unless `compact`, Compare, Sweep, Side by side, Glossary and their separators), as
/// this style lays them out, with a few points to spare.
fn commands_width(ui: &egui::Ui, compact: bool) -> f32 {
    let font = egui::TextStyle::Button.resolve(ui.style());
    let spacing = ui.spacing();
    // A compact row keeps Undo and Redo in its File menu (and Ctrl+Z), and has one separator less.
    let (buttons, separators): (&[&str], f32) = if compact {
        (
            &[
                "File",
                "View",
                "Compare",
                "Sweep",
                "Side by side",
                "Glossary",
            ],
            2.0,
        )
    } else {
        (
            &[
                "File",
                "View",
                "Undo",
                "Redo",
                "Compare",
                "Sweep",
                "Side by side",
                "Glossary",
            ],
            3.0,
        )
    };
    let buttons: f32 = buttons
        .iter()
        .map(|text| {
            ui.painter()
                .layout_no_wrap((*text).to_owned(), font.clone(), egui::Color32::BLACK)
                .size()
                .x
                + 2.0 * spacing.button_padding.x
                + spacing.item_spacing.x
        })
        .sum();
    // The separators (each its own width and the spacing on either side).
    let separators = separators * (2.0 * spacing.item_spacing.x + 6.0);
    buttons + separators + 12.0
}

/// The toolbar; `windows` are the open flags of the comparison, the sweep, the A/B view, the
/// glossary and the volume panel.
pub fn toolbar_ui(ui: &mut egui::Ui, model: &mut Model, windows: [&mut bool; 5]) {
    let [compare, sweep, side_by_side, glossary, volume] = windows;
    // One row at the default zoom on a 1280-point-wide window (the notice is in the status bar);
    // wrapped at a projector's zoom rather than run off the window.
    ui.horizontal_wrapped(|ui| {
        // The app's name where the row has room; a compact row gives it to the scene's name
        // (the window's title has the app's).
        if !model.compact {
            ui.heading("nullscope");
        }
        // A small window (or a projector's zoom) shows the side panel and the statistics on
        // demand.
        if model.compact && !model.presenter {
            ui.toggle_value(&mut model.show_controls, "Controls")
                .on_hover_text("Show the scene, method and majorant panel beside the plot");
            ui.toggle_value(&mut model.show_statistics, "Statistics")
                .on_hover_text("Show the histogram and the running estimate under the plot");
            ui.separator();
        }
        // Without the side panel, the room reads the method and the scene here, in full.
        // Otherwise the side panel's preset box and method menu carry them.
        if model.presenter || (model.compact && !model.show_controls) {
            // Cut (in full on hover) to what the row's other commands leave,
            // so that the toolbar stays one row.
            let method = model.method.name();
            let title = model.method.info().title;
            let name = &model.doc().file().name;
            let text = format!("{title} ({method}) on {name}");
            // What is left of this row (a wrapping row's available width is the whole row's),
            // less the commands after the label and a margin for their rounding to pixels.
            let room =
                (ui.available_size_before_wrap().x - commands_width(ui, model.compact) - 16.0)
                    .max(160.0);
            let shown = scene_label(ui, title, method, name, room);
            ui.scope(|ui| {
                ui.set_max_width(room);
                ui.add(egui::Label::new(egui::RichText::new(&shown).strong()).truncate())
                    .on_hover_text(text.as_str());
            });
        }
        ui.separator();
        // On a compact screen the file commands share one menu, so that the toolbar stays a row.
        if model.compact {
            ui.menu_button("File", |ui| file_ui(ui, model, true));
        } else {
            file_ui(ui, model, false);
        }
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
            ui.checkbox(volume, "Volume: a ray through a density grid")
                .on_hover_text(
                    "A density grid as renderers load it (Mitsuba's .vol, OpenVDB's .vdb, or the \
                     example cloud, cloud.vol), the ray through it drawn with ends that drag, and the cost \
                     map of the majorants renderers build",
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
        ui.separator();
        if !model.compact {
            undo_redo_ui(ui, model, false);
            ui.separator();
        }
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
            .selectable_label(*side_by_side, "Side by side")
            .on_hover_text(
                "The scene under two majorants, or with two methods, side by side on the same \
                 walks: each side's events, cost and estimate",
            )
            .clicked()
        {
            *side_by_side = !*side_by_side;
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

/// Undo and Redo: toolbar buttons, or the compact toolbar's "File" menu items (`in_menu`), which
/// name their keys.
fn undo_redo_ui(ui: &mut egui::Ui, model: &mut Model, in_menu: bool) {
    let [undo, redo] = if in_menu {
        ["Undo (Ctrl+Z)", "Redo (Ctrl+Shift+Z)"]
    } else {
        ["Undo", "Redo"]
    };
    if ui
        .add_enabled(model.doc().can_undo(), egui::Button::new(undo))
        .on_hover_text("Ctrl+Z")
        .clicked()
    {
        model.undo();
        if in_menu {
            ui.close();
        }
    }
    if ui
        .add_enabled(model.doc().can_redo(), egui::Button::new(redo))
        .on_hover_text("Ctrl+Shift+Z")
        .clicked()
    {
        model.redo();
        if in_menu {
            ui.close();
        }
    }
}

/// The file commands: open, save, share and import. `in_menu`: they sit in the compact
/// toolbar's "File" menu, which a click closes, with Undo and Redo.
fn file_ui(ui: &mut egui::Ui, model: &mut Model, in_menu: bool) {
    let close = |ui: &mut egui::Ui| {
        if in_menu {
            ui.close();
        }
    };
    if ui
        .button("Open...")
        .on_hover_text("Open a JSON or RON scene file")
        .clicked()
    {
        model.file_request = Some(FileRequest::Open);
        close(ui);
    }
    if ui
        .button("Save...")
        .on_hover_text("Save the scene as JSON or RON")
        .clicked()
    {
        model.file_request = Some(FileRequest::Save);
        close(ui);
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
    if ui
        .button("Import CSV...")
        .on_hover_text("Load an extinction profile from a CSV of t,μ rows, as a renderer dumps it")
        .clicked()
    {
        model.file_request = Some(FileRequest::ImportCsv);
        close(ui);
    }
    if in_menu {
        ui.separator();
        undo_redo_ui(ui, model, true);
    }
}
