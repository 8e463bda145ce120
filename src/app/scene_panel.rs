#![forbid(unsafe_code)]
//! The side panel's scene section: presets, the extinction components, the albedo and the ray
//! length.

use super::edit;
use super::model::{Model, Notice, WidgetEdit};
use super::palette;
use nullscope_core::light::LightSpec;
use nullscope_core::spectrum::ChannelValue;
use nullscope_core::{AlbedoSpec, CHANNEL_NAMES, ComponentSpec, Preset, SceneFile};

/// A text field being typed into, with the core's verdict on it.
#[derive(Clone, Debug, Default)]
pub struct ExpressionField {
    /// What is typed.
    pub text: String,
    /// Why the scene refuses it, if it does.
    pub error: Option<String>,
}

/// The scene section's own state.
#[derive(Default)]
pub struct ScenePanel {
    /// One field per expression component, by component index.
    pub expressions: Vec<ExpressionField>,
    /// The revision the fields were last filled from.
    synced: Option<u64>,
}

impl ScenePanel {
    /// Draws the section.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {
            expressions,
            synced,
        } = self;
        ui.heading("Profile");

        // Fields follow the scene unless one is being typed into and holds an error.
        let revision = model.doc().revision();
        if *synced != Some(revision) {
            let extinction = &model.doc().file().extinction;
            expressions.resize_with(extinction.len(), ExpressionField::default);
            for (field, component) in expressions.iter_mut().zip(extinction) {
                if let ComponentSpec::Expression(text) = component {
                    if field.error.is_none() {
                        field.text.clone_from(text);
                    }
                } else {
                    *field = ExpressionField::default();
                }
            }
            *synced = Some(revision);
        }

        let mut file = model.doc().file().clone();
        let length = ui.horizontal(|ui| {
            let label = ui.label("Ray length L");
            let response = ui
                .add(
                    egui::DragValue::new(&mut file.length)
                        .clamp_existing_to_range(false)
                        .speed(0.02)
                        .range(0.05..=1000.0)
                        .max_decimals(3),
                )
                .labelled_by(label.id)
                .on_hover_text("Drag or type the length of the ray");
            WidgetEdit::of(&response)
        });
        model.edit_from_widgets(length.inner, file, "length");
        ui.add(
            egui::Label::new(
                egui::RichText::new(
                    "Lengths (t, L) are in one unit of your choice, μ in 1/unit: μ·t, the \
                     optical depth, has none.",
                )
                .small(),
            )
            .wrap(),
        );

        ui.label(egui::RichText::new("Extinction components (μt is their sum)").strong());
        ui.add(
            egui::Label::new(
                egui::RichText::new(
                    "A component is one term of μt: a profile of its own (points, a level, an \
                     expression), and the components add up.",
                )
                .small(),
            )
            .wrap(),
        );
        let count = model.doc().file().extinction.len();
        let mut remove = None;
        let mut convert = None;
        for index in 0..count {
            let selected = model.active_component == index;
            let component = model.doc().file().extinction[index].clone();
            ui.horizontal(|ui| {
                let color = if count > 1 {
                    palette::component(index)
                } else {
                    palette::SIGMA_T
                };
                let title =
                    egui::RichText::new(format!("{index}: {}", component.kind_name())).color(color);
                if ui
                    .selectable_label(selected, title)
                    .on_hover_text("Select it: the plot edits the selected component")
                    .clicked()
                {
                    model.active_component = index;
                }
                // A chromatic component has no grey points to sample it into.
                let convertible = !matches!(component, ComponentSpec::PiecewiseLinear(_))
                    && !component.is_chromatic();
                if convertible
                    && ui
                        .small_button("to points")
                        .on_hover_text("Sample it into draggable points")
                        .clicked()
                {
                    convert = Some(index);
                }
                if count > 1
                    && ui
                        .small_button("remove")
                        .on_hover_text("Remove this component")
                        .clicked()
                {
                    remove = Some(index);
                }
            });
            match component {
                ComponentSpec::Homogeneous(mut level) => {
                    ui.horizontal(|ui| {
                        let label = ui.label("    μ =");
                        let response = ui
                            .add(
                                egui::DragValue::new(&mut level)
                                    .clamp_existing_to_range(false)
                                    .speed(0.01)
                                    .range(0.0..=1000.0),
                            )
                            .labelled_by(label.id);
                        let edited = edit::set_level(model.doc().file(), index, level);
                        model.edit_from_widgets(
                            WidgetEdit::of(&response),
                            edited,
                            "homogeneous level",
                        );
                    });
                }
                ComponentSpec::PiecewiseLinear(points) => {
                    ui.label(
                        egui::RichText::new(format!(
                            "    {} points: drag them, double-click adds, right-click or Delete removes",
                            points.len()
                        ))
                        .small(),
                    );
                }
                ComponentSpec::Expression(_) => {
                    if let Some(field) = expressions.get_mut(index) {
                        expression_ui(ui, model, index, field);
                    }
                }
                ComponentSpec::HomogeneousRgb(levels) => {
                    rgb_level_ui(ui, model, index, levels);
                }
                ComponentSpec::PiecewiseLinearRgb(points) => {
                    ui.label(
                        egui::RichText::new(format!(
                            "    {} points, each μ = [r, g, b]: edit them in the scene file",
                            points.len()
                        ))
                        .small(),
                    );
                }
                ComponentSpec::ExpressionRgb(texts) => {
                    for (name, text) in CHANNEL_NAMES.iter().zip(texts) {
                        ui.label(egui::RichText::new(format!("    μ{name} = {text}")).small());
                    }
                }
                ComponentSpec::PiecewiseCubic(rows) => {
                    ui.label(
                        egui::RichText::new(format!(
                            "    {} cubic pieces: a density grid looked up trilinearly along \
                             the ray (cubic between voxel-centre planes)",
                            rows.len()
                        ))
                        .small(),
                    );
                }
                ComponentSpec::PiecewiseCubicRgb(rows) => {
                    ui.label(
                        egui::RichText::new(format!(
                            "    {} cubic pieces per channel r, g, b: a density grid looked up \
                             trilinearly along the ray",
                            rows.len()
                        ))
                        .small(),
                    );
                }
            }
        }
        if let Some(index) = convert {
            let edited = edit::to_points(
                model.doc().file(),
                &model.doc().derived().scene.media,
                index,
            );
            edit_or_notice(model, edited);
            model.active_component = index;
        }
        if let Some(index) = remove {
            let mut edited = model.doc().file().clone();
            edited.extinction.remove(index);
            if let AlbedoSpec::PerComponentRgb(values) = &mut edited.albedo
                && index < values.len()
            {
                values.remove(index);
            }
            if let AlbedoSpec::PerComponent(values) = &mut edited.albedo
                && index < values.len()
            {
                values.remove(index);
            }
            edit_or_notice(model, edited);
        }
        ui.horizontal(|ui| {
            ui.label("Add:");
            let length = model.doc().file().length;
            if ui.small_button("points").clicked() {
                add_component(
                    model,
                    ComponentSpec::PiecewiseLinear(vec![[0.0, 0.2], [length, 0.2]]),
                );
            }
            if ui.small_button("constant").clicked() {
                add_component(model, ComponentSpec::Homogeneous(0.2));
            }
            if ui.small_button("expression").clicked() {
                add_component(
                    model,
                    ComponentSpec::Expression(format!("0.5 + 0.4*sin(6*t/{length})")),
                );
            }
        });
        albedo_ui(ui, model);
        light_ui(ui, model);
    }
}

/// The preset menu.
pub fn preset_ui(ui: &mut egui::Ui, model: &mut Model) {
    let mut chosen = None;
    // The label above and the menu at the panel's width, its name wrapped rather than elided: a
    // scene's name says what it shows.
    let label = ui.label(egui::RichText::new("Preset").strong());
    {
        let width = ui.available_width();
        egui::ComboBox::from_id_salt("preset")
            .selected_text(model.doc().file().name.clone())
            .wrap()
            .width(width)
            .height(600.0)
            .show_ui(ui, |ui| {
                for preset in Preset::all() {
                    let name = preset
                        .file()
                        .map_or_else(|_| preset.id.to_owned(), |file| file.name);
                    if ui.selectable_label(false, name).clicked() {
                        chosen = Some(preset.id);
                    }
                }
            })
            .response
            .labelled_by(label.id);
    }
    if let Some(id) = chosen {
        model.load_preset(id);
        model.active_component = 0;
    }
}

fn expression_ui(ui: &mut egui::Ui, model: &mut Model, index: usize, field: &mut ExpressionField) {
    let label = ui.label("    μ(t) =");
    let mut edit_box = egui::TextEdit::singleline(&mut field.text)
        .desired_width(f32::INFINITY)
        .font(egui::TextStyle::Monospace);
    if field.error.is_some() {
        edit_box = edit_box.text_color(palette::WARNING);
    }
    let response = ui.add(edit_box).labelled_by(label.id);
    if field.error.is_some() {
        ui.painter().rect_stroke(
            response.rect,
            2.0,
            egui::Stroke::new(1.5, palette::WARNING),
            egui::StrokeKind::Outside,
        );
    }
    if response.changed() {
        let mut edited = model.doc().file().clone();
        if let Some(component) = edited.extinction.get_mut(index) {
            *component = ComponentSpec::Expression(field.text.clone());
        }
        match model.edit_in_gesture(edited, &format!("expression {index}")) {
            Ok(()) => field.error = None,
            Err(error) => field.error = Some(error),
        }
    }
    // Typing is the gesture: a drag in the field only selects text, so only losing focus ends
    // it (not `gesture_ended`, which ends it on a drag too).
    if response.lost_focus() {
        model.end_gesture();
    }
    if let Some(error) = &field.error {
        ui.label(
            egui::RichText::new(format!("not applied: {error}"))
                .color(palette::WARNING)
                .small(),
        );
    }
}

/// Three levels of a chromatic homogeneous component, one per channel.
fn rgb_level_ui(ui: &mut egui::Ui, model: &mut Model, index: usize, mut levels: [f64; 3]) {
    let mut widgets = WidgetEdit::default();
    ui.horizontal(|ui| {
        for (channel, level) in levels.iter_mut().enumerate() {
            let label = ui.colored_label(
                palette::channel(channel),
                format!("    μ{} =", CHANNEL_NAMES[channel]),
            );
            let response = ui
                .add(
                    egui::DragValue::new(level)
                        .clamp_existing_to_range(false)
                        .speed(0.01)
                        .range(0.0..=1000.0),
                )
                .labelled_by(label.id);
            widgets.add(&response);
        }
    });
    let mut edited = model.doc().file().clone();
    if let Some(component) = edited.extinction.get_mut(index) {
        *component = ComponentSpec::HomogeneousRgb(levels);
    }
    model.edit_from_widgets(widgets, edited, "homogeneous levels");
}

/// The point light beside the ray: on or off, its foot `t_l`, distance `D` and intensity `I`.
fn light_ui(ui: &mut egui::Ui, model: &mut Model) {
    let mut file = model.doc().file().clone();
    let length = file.length;
    let mut widgets = WidgetEdit::default();
    ui.horizontal(|ui| {
        let mut on = file.light.is_some();
        let response = ui
            .checkbox(&mut on, egui::RichText::new("Point light").strong())
            .on_hover_text(
                "A point light beside the ray: the light methods estimate L_ss, the light it \
                 scatters toward the eye once",
            );
        if response.changed() {
            file.light = on.then_some(LightSpec {
                at: 0.5 * length,
                distance: 0.1 * length,
                intensity: 1.0,
                pdf: None,
            });
            widgets.changed = true;
        }
    });
    if let Some(light) = &mut file.light {
        ui.horizontal(|ui| {
            for (name, value, speed, range, help) in [
                (
                    "t_l",
                    &mut light.at,
                    0.01,
                    -10.0 * length..=11.0 * length,
                    "where the light's foot is on the ray's line",
                ),
                (
                    "D",
                    &mut light.distance,
                    0.002,
                    1e-4 * length..=10.0 * length,
                    "the light's distance from the ray",
                ),
                (
                    "I",
                    &mut light.intensity,
                    0.01,
                    0.0..=1000.0,
                    "the light's intensity",
                ),
            ] {
                let label = ui.label(name).on_hover_text(help);
                let response = ui
                    .add(
                        egui::DragValue::new(value)
                            .clamp_existing_to_range(false)
                            .speed(speed)
                            .range(range)
                            .max_decimals(4),
                    )
                    .labelled_by(label.id)
                    .on_hover_text(help);
                widgets.add(&response);
            }
        });
        ui.label(egui::RichText::new("    drag the light in the strip above the plot").small());
    }
    model.edit_from_widgets(widgets, file, "light");
}

fn albedo_ui(ui: &mut egui::Ui, model: &mut Model) {
    let mut file = model.doc().file().clone();
    let count = file.extinction.len();
    let mut widgets = WidgetEdit::default();
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new("Albedo α").strong())
            .on_hover_text("The probability that a real collision scatters rather than absorbs");
        let mut per_component = matches!(
            file.albedo,
            AlbedoSpec::PerComponent(_) | AlbedoSpec::PerComponentRgb(_)
        );
        if count > 1 && ui.checkbox(&mut per_component, "per component").changed() {
            file.albedo = if per_component {
                let value = first_albedo(&file.albedo);
                AlbedoSpec::PerComponent(vec![value; count])
            } else {
                AlbedoSpec::Constant(first_albedo(&file.albedo))
            };
            widgets.changed = true;
        }
    });
    ui.add(
        egui::Label::new(
            egui::RichText::new(
                "α = μs/μt: a real collision scatters with probability α and is absorbed \
                 otherwise (μs scatters, μa = μt − μs absorbs).",
            )
            .small(),
        )
        .wrap(),
    );
    match &mut file.albedo {
        AlbedoSpec::Constant(value) => {
            widgets.add(&ui.add(egui::Slider::new(value, 0.0..=1.0).text("α")));
        }
        AlbedoSpec::PerComponent(values) => {
            values.resize(count, 1.0);
            for (index, value) in values.iter_mut().enumerate() {
                widgets.add(&ui.add(
                    egui::Slider::new(value, 0.0..=1.0).text(format!("α of component {index}")),
                ));
            }
        }
        AlbedoSpec::PerComponentRgb(values) => {
            values.resize(count, ChannelValue::Grey(1.0));
            for (index, value) in values.iter_mut().enumerate() {
                match value {
                    ChannelValue::Grey(value) => {
                        widgets.add(
                            &ui.add(
                                egui::Slider::new(value, 0.0..=1.0)
                                    .text(format!("α of component {index}")),
                            ),
                        );
                    }
                    ChannelValue::Channels(values) => {
                        for (channel, value) in values.iter_mut().enumerate().take(3) {
                            let name = CHANNEL_NAMES[channel];
                            widgets.add(
                                &ui.add(
                                    egui::Slider::new(value, 0.0..=1.0)
                                        .text(format!("α{name} of component {index}"))
                                        .text_color(palette::channel(channel)),
                                ),
                            );
                        }
                    }
                }
            }
        }
    }
    model.edit_from_widgets(widgets, file, "albedo");
}

/// The first albedo a spec gives (its red channel, if chromatic).
fn first_albedo(albedo: &AlbedoSpec) -> f64 {
    match albedo {
        AlbedoSpec::Constant(value) => *value,
        AlbedoSpec::PerComponent(values) => values.first().copied().unwrap_or(1.0),
        AlbedoSpec::PerComponentRgb(values) => values.first().map_or(1.0, |value| value.channel(0)),
    }
}

fn add_component(model: &mut Model, component: ComponentSpec) {
    let mut file = model.doc().file().clone();
    file.extinction.push(component);
    match &mut file.albedo {
        AlbedoSpec::PerComponent(values) => {
            let last = values.last().copied().unwrap_or(1.0);
            values.push(last);
        }
        AlbedoSpec::PerComponentRgb(values) => {
            let last = values.last().cloned().unwrap_or(ChannelValue::Grey(1.0));
            values.push(last);
        }
        AlbedoSpec::Constant(_) => {}
    }
    let index = file.extinction.len() - 1;
    edit_or_notice(model, file);
    model.active_component = index;
}

/// Applies an edit (one undo step); a refused one leaves the scene as it was and says why.
pub fn edit_or_notice(model: &mut Model, file: SceneFile) {
    if let Err(error) = model.edit(file) {
        model.notice = Some(Notice::error(error));
    }
}
