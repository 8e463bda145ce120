#![forbid(unsafe_code)]
//! The central plot: distance `t` against extinction, with the majorant, the control, the
//! non-bounding shading and the animated walk; and above it the strip of real and fictitious
//! particles. Profile points and majorant levels are dragged here.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use egui_plot::{
    Line, LineStyle, MarkerShape, Plot, PlotBounds, PlotPoint, PlotTransform, Points, Polygon,
    Text, VLine,
};

use super::animation::Animation;
use super::palette::{self, MAJ};
use super::{Model, Notice, edit};
use nullscope_core::{ComponentSpec, Event, EventKind, MajorantSpec, MethodInfo, SceneFile, Setup};

/// Pixels within which a handle is grabbed.
const GRAB_RADIUS: f32 = 10.0;

/// Height of the particle strip, in points.
const STRIP_HEIGHT: f32 = 74.0;

/// Height of the strip's legend row.
const STRIP_LEGEND: f32 = 20.0;

/// Samples of the curves across the ray.
const CURVE_SAMPLES: usize = 400;

/// Something in the plot that can be dragged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handle {
    /// A point of a piecewise-linear component.
    Point {
        /// The component.
        component: usize,
        /// The point.
        index: usize,
    },
    /// The level of a homogeneous component.
    Level {
        /// The component.
        component: usize,
    },
    /// A constant majorant.
    MajorantConstant,
    /// One cell of a grid or explicit-cell majorant.
    MajorantCell(usize),
}

/// The central plot's own state.
#[derive(Default)]
pub struct PlotPanel {
    /// Freehand mode: a drag paints the active component's profile.
    pub paint: bool,
    /// What is being dragged.
    pub drag: Option<Handle>,
    /// What the pointer is over.
    pub hovered: Option<Handle>,
    /// The point that Delete removes.
    pub selected: Option<Handle>,
    /// The freehand stroke being painted, in plot coordinates.
    pub stroke: Vec<[f64; 2]>,
    /// Whether a stroke is being painted.
    pub painting: bool,
    /// The plot's transform on the last frame (screen from plot).
    pub last_transform: Option<PlotTransform>,
    /// The top of the view, frozen while a drag lasts so the view does not move under it.
    frozen_top: Option<f64>,
}

impl PlotPanel {
    /// Draws the strip and the plot, and handles edits made in them.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {
            paint,
            drag,
            hovered,
            selected,
            stroke,
            painting,
            last_transform,
            frozen_top,
        } = self;

        ui.horizontal(|ui| {
            ui.checkbox(paint, "Freehand paint")
                .on_hover_text("Drag across the plot to draw the selected component's profile");
            caption_ui(ui, model, *paint);
        });
        let (strip_rect, _) = ui.allocate_exact_size(
            Vec2::new(ui.available_width(), STRIP_HEIGHT),
            Sense::hover(),
        );

        let setup = std::sync::Arc::clone(model.doc.setup());
        let file = model.doc.file().clone();
        let length = file.length;
        let active = model.active_component;
        let info = model.method.info();
        let top = frozen_top.unwrap_or_else(|| view_top(&setup, info.uses_control));
        let bottom = -0.06 * top;

        // Decide on the press frame, with last frame's transform: grab a handle, or start a
        // stroke.
        let (pressed, pointer, primary_down) = ui.input(|input| {
            (
                input.pointer.primary_pressed(),
                input.pointer.interact_pos(),
                input.pointer.primary_down(),
            )
        });
        *hovered = None;
        if let (Some(transform), Some(pointer)) = (last_transform.as_ref(), pointer)
            && transform.frame().contains(pointer)
        {
            *hovered = find_handle(transform, &file, &setup, active, pointer);
            if pressed && drag.is_none() && !*painting {
                if *paint {
                    *painting = true;
                    stroke.clear();
                    *frozen_top = Some(top);
                } else if let Some(handle) = *hovered {
                    *drag = Some(handle);
                    *frozen_top = Some(top);
                    if matches!(handle, Handle::Point { .. }) {
                        *selected = Some(handle);
                    }
                }
            }
        }

        // The legend is a row of its own: inside a plot of this height it would hide the
        // collisions near L.
        legend_ui(ui, model, &setup);
        let response = Plot::new("extinction")
            .y_grid_spacer(nice_grid_spacer())
            .y_axis_formatter(axis_label)
            .x_grid_spacer(nice_grid_spacer())
            .x_axis_formatter(axis_label)
            .x_axis_label("distance t along the ray")
            .y_axis_label("extinction (1/length)")
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .show_grid(true)
            .show(ui, |plot_ui| {
                plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                    [-0.02 * length, bottom],
                    [1.02 * length, top],
                ));
                scene_items(plot_ui, model, &setup, info.uses_control, active, *hovered);
                if *painting && stroke.len() > 1 {
                    plot_ui.line(
                        Line::new("", stroke.clone())
                            .color(palette::STROKE)
                            .width(2.0)
                            .style(LineStyle::dashed_dense()),
                    );
                }
                walk_items(plot_ui, &model.animation, info, &setup, top);
            });
        let transform = response.transform;
        let plot_response = &response.response;

        // Drags and strokes, mapped with this frame's transform.
        let position = ui
            .input(|input| input.pointer.latest_pos())
            .map(|pos| transform.value_from_position(pos));
        if let Some(handle) = *drag {
            if let Some(position) = position {
                let edited = drag_edit(&file, &setup, handle, position.x, position.y.min(top));
                if let Err(error) = model.edit_in_gesture(edited, "plot drag") {
                    model.notice = Some(Notice::error(error));
                }
            }
            if !primary_down {
                *drag = None;
                *frozen_top = None;
                model.doc.end_gesture();
            }
        }
        if *painting {
            if let Some(position) = position {
                stroke.push([position.x, position.y.max(0.0)]);
            }
            if !primary_down {
                *painting = false;
                *frozen_top = None;
                let painted = edit::paint(&file, &model.doc.derived().scene.medium, active, stroke);
                stroke.clear();
                if let Err(error) = model.edit(painted) {
                    model.notice = Some(Notice::error(error));
                }
            }
        }

        if plot_response.double_clicked()
            && !*paint
            && let Some(position) = plot_response
                .interact_pointer_pos()
                .or_else(|| ui.input(|input| input.pointer.latest_pos()))
                .map(|pos| transform.value_from_position(pos))
        {
            let at_handle = matches!(*hovered, Some(Handle::Point { .. }));
            if !at_handle {
                add_point(model, active, position.x, position.y.max(0.0), selected);
            }
        }
        if plot_response.secondary_clicked()
            && let Some(handle @ Handle::Point { .. }) = *hovered
        {
            *selected = Some(handle);
            remove_point(model, handle, selected);
        }

        // The cursor says what a press would do.
        if drag.is_some() {
            ui.set_cursor_icon(egui::CursorIcon::Grabbing);
        } else if *paint && transform.frame().contains(pointer.unwrap_or_default()) {
            ui.set_cursor_icon(egui::CursorIcon::Crosshair);
        } else if hovered.is_some() {
            ui.set_cursor_icon(egui::CursorIcon::Grab);
        }

        strip_ui(ui, strip_rect, &transform, model, &setup);
        *last_transform = Some(transform);
    }

    /// Removes the selected point (the Delete key).
    pub fn delete_selected(&mut self, model: &mut Model) {
        if let Some(handle @ Handle::Point { .. }) = self.selected {
            remove_point(model, handle, &mut self.selected);
        }
    }
}

fn add_point(model: &mut Model, component: usize, t: f64, mu: f64, selected: &mut Option<Handle>) {
    let mut file = model.doc.file().clone();
    if edit::points(&file, component).is_none() {
        file = edit::to_points(&file, &model.doc.derived().scene.medium, component);
        model.notice = Some(Notice::info(format!(
            "component {component} became points, so that it can be edited"
        )));
    }
    if let Some((edited, index)) = edit::add_point(&file, component, t, mu) {
        match model.edit(edited) {
            Ok(()) => *selected = Some(Handle::Point { component, index }),
            Err(error) => model.notice = Some(Notice::error(error)),
        }
    }
}

fn remove_point(model: &mut Model, handle: Handle, selected: &mut Option<Handle>) {
    let Handle::Point { component, index } = handle else {
        return;
    };
    match edit::remove_point(model.doc.file(), component, index) {
        Some(edited) => {
            if let Err(error) = model.edit(edited) {
                model.notice = Some(Notice::error(error));
            }
            *selected = None;
        }
        None => {
            model.notice = Some(Notice::error("a profile keeps at least two points"));
        }
    }
}

/// The scene edited by dragging `handle` to `(t, y)`.
fn drag_edit(file: &SceneFile, setup: &Setup, handle: Handle, t: f64, y: f64) -> SceneFile {
    match handle {
        Handle::Point { component, index } => edit::move_point(file, component, index, t, y),
        Handle::Level { component } => edit::set_level(file, component, y),
        Handle::MajorantConstant => edit::set_majorant_constant(file, y),
        Handle::MajorantCell(cell) => {
            edit::set_majorant_cell(file, setup.majorant.values(), cell, y)
        }
    }
}

/// The handle under `pointer`: profile points first, then levels, then the majorant.
fn find_handle(
    transform: &PlotTransform,
    file: &SceneFile,
    setup: &Setup,
    active: usize,
    pointer: Pos2,
) -> Option<Handle> {
    if let Some(points) = edit::points(file, active) {
        let nearest = points
            .iter()
            .enumerate()
            .map(|(index, point)| {
                let screen = transform.position_from_point(&PlotPoint::new(point[0], point[1]));
                (index, screen.distance(pointer))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((index, distance)) = nearest
            && distance < GRAB_RADIUS
        {
            return Some(Handle::Point {
                component: active,
                index,
            });
        }
    }
    if let Some(ComponentSpec::Homogeneous(level)) = file.extinction.get(active) {
        let y = transform.position_from_point_y(*level);
        if (y - pointer.y).abs() < GRAB_RADIUS * 0.7 {
            return Some(Handle::Level { component: active });
        }
    }
    let t = transform.value_from_position(pointer).x;
    let majorant = &setup.majorant;
    let cell = majorant.segment_at(t.clamp(0.0, majorant.length()));
    let level = majorant.values().get(cell).copied()?;
    let y = transform.position_from_point_y(level);
    if (y - pointer.y).abs() < GRAB_RADIUS * 0.7 {
        return Some(match file.majorant {
            MajorantSpec::Constant(_) => Handle::MajorantConstant,
            _ => Handle::MajorantCell(cell),
        });
    }
    None
}

/// The top of the view: room above the highest curve for the legend.
fn view_top(setup: &Setup, shows_control: bool) -> f64 {
    let length = setup.medium.length();
    let mut top = setup.majorant.values().iter().copied().fold(0.0, f64::max);
    for i in 0..=CURVE_SAMPLES {
        let t = length * i as f64 / CURVE_SAMPLES as f64;
        top = top.max(setup.medium.sigma_t(t));
    }
    if shows_control {
        top = top.max(setup.control.values().iter().copied().fold(0.0, f64::max));
    }
    if top <= 0.0 { 1.0 } else { top * 1.45 }
}

/// Grid steps from the 1–2–5 series, about four labelled steps over the axis, so that a short
/// plot of a tall profile still has numbers on its axis (egui_plot's default steps are powers of
/// ten only).
pub(crate) fn nice_grid_spacer() -> impl Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    egui_plot::uniform_grid_spacer(|input| {
        let range = (input.bounds.1 - input.bounds.0).abs();
        let large = nice_step(range / 4.0).max(input.base_step_size);
        [large / 10.0, large / 2.0, large]
    })
}

/// A tick label with as many decimals as its step needs (`0.5` has one, `0.25` two), which
/// egui_plot's default, made for powers of ten, gets wrong on the 1–2–5 steps.
pub(crate) fn axis_label(
    mark: egui_plot::GridMark,
    _range: &std::ops::RangeInclusive<f64>,
) -> String {
    let step = mark.step_size.abs();
    let decimals = (0..=9)
        .find(|&decimals| {
            let scaled = step * 10f64.powi(decimals);
            (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(9) as usize;
    format!("{:.*}", decimals, mark.value)
}

/// The member of the 1–2–5 series nearest above `raw` (1 for a zero or non-finite `raw`).
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let power = 10f64.powf(raw.log10().floor());
    let mantissa = raw / power;
    let lead = if mantissa <= 1.0 {
        1.0
    } else if mantissa <= 2.0 {
        2.0
    } else if mantissa <= 5.0 {
        5.0
    } else {
        10.0
    };
    lead * power
}

/// `(t, f(t))` across the ray.
fn curve(length: f64, f: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
    (0..=CURVE_SAMPLES)
        .map(|i| {
            let t = length * i as f64 / CURVE_SAMPLES as f64;
            [t, f(t)]
        })
        .collect()
}

/// The majorant: one thick segment per cell, thin risers between them.
fn majorant_lines(plot_ui: &mut egui_plot::PlotUi<'_>, edges: &[f64], values: &[f64]) {
    let name = format!("{MAJ}: majorant");
    if values.len() > 256 {
        plot_ui.line(
            Line::new(name, steps(edges, values))
                .color(palette::MAJORANT)
                .width(2.0),
        );
        return;
    }
    for (cell, (pair, value)) in edges.windows(2).zip(values).enumerate() {
        plot_ui.line(
            Line::new(name.clone(), vec![[pair[0], *value], [pair[1], *value]])
                .color(palette::MAJORANT)
                .width(2.5),
        );
        if let Some(next) = values.get(cell + 1) {
            plot_ui.line(
                Line::new(name.clone(), vec![[pair[1], *value], [pair[1], *next]])
                    .color(palette::MAJORANT)
                    .width(1.0),
            );
        }
    }
}

/// The steps of a piecewise-constant function.
fn steps(edges: &[f64], values: &[f64]) -> Vec<[f64; 2]> {
    let mut points = Vec::with_capacity(2 * values.len());
    for (pair, value) in edges.windows(2).zip(values) {
        points.push([pair[0], *value]);
        points.push([pair[1], *value]);
    }
    points
}

fn scene_items(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    model: &Model,
    setup: &Setup,
    show_control: bool,
    active: usize,
    hovered: Option<Handle>,
) {
    let medium = &setup.medium;
    let length = medium.length();
    let components = medium.components();

    // Red where the majorant does not bound: thin quads between μ̄ and μt.
    for violation in &setup.diagnostics.bound.violations {
        let samples = 48;
        let ts: Vec<f64> = (0..=samples)
            .map(|k| {
                violation.t_min + (violation.t_max - violation.t_min) * k as f64 / samples as f64
            })
            .collect();
        for pair in ts.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let (ma, mb) = (setup.majorant.eval(a), setup.majorant.eval(b.min(length)));
            let (sa, sb) = (medium.sigma_t(a), medium.sigma_t(b));
            if sa <= ma && sb <= mb {
                continue;
            }
            plot_ui.polygon(
                Polygon::new(
                    format!("{MAJ} < μt: not bounding"),
                    vec![[a, ma.min(sa)], [a, sa], [b, sb], [b, mb.min(sb)]],
                )
                .fill_color(palette::NOT_BOUNDING)
                .stroke(Stroke::new(0.0, palette::NOT_BOUNDING)),
            );
        }
    }

    if components.len() > 1 {
        for (index, component) in components.iter().enumerate() {
            let color = palette::component(index);
            let width = if index == active { 2.0 } else { 1.2 };
            plot_ui.line(
                Line::new(
                    format!("component {index}"),
                    curve(length, |t| component.sigma_t(t)),
                )
                .color(color.gamma_multiply(0.8))
                .width(width)
                .style(LineStyle::dashed_loose()),
            );
        }
    }
    plot_ui.line(
        Line::new("μt: extinction", curve(length, |t| medium.sigma_t(t)))
            .color(palette::SIGMA_T)
            .width(3.0),
    );
    // Each cell's level as its own segment: a thick polyline with right-angle corners draws
    // wedges between them.
    majorant_lines(plot_ui, setup.majorant.edges(), setup.majorant.values());
    if show_control {
        plot_ui.line(
            Line::new(
                "μc: control",
                steps(setup.control.edges(), setup.control.values()),
            )
            .color(palette::CONTROL)
            .width(2.0)
            .style(LineStyle::dashed_dense()),
        );
    }
    plot_ui.vline(
        VLine::new("", length)
            .color(Color32::from_gray(90))
            .width(1.5)
            .style(LineStyle::dashed_loose()),
    );
    plot_ui.text(
        Text::new("", PlotPoint::new(length, 0.0), "L")
            .color(Color32::from_gray(60))
            .anchor(egui::Align2::LEFT_BOTTOM),
    );

    // Handles of the active component and the majorant.
    let file = model.doc.file();
    if let Some(points) = edit::points(file, active) {
        let color = if components.len() > 1 {
            palette::component(active)
        } else {
            palette::SIGMA_T
        };
        plot_ui.points(
            Points::new("", points.to_vec())
                .shape(MarkerShape::Circle)
                .filled(true)
                .radius(5.0)
                .color(color),
        );
        if let Some(Handle::Point { index, .. }) = hovered
            && let Some(point) = points.get(index)
        {
            plot_ui.points(
                Points::new("", vec![*point])
                    .shape(MarkerShape::Circle)
                    .filled(false)
                    .radius(9.0)
                    .color(color),
            );
        }
    }
    let majorant_handles: Vec<[f64; 2]> = setup
        .majorant
        .edges()
        .windows(2)
        .zip(setup.majorant.values())
        .map(|(pair, value)| [0.5 * (pair[0] + pair[1]), *value])
        .collect();
    if majorant_handles.len() <= 32 {
        plot_ui.points(
            Points::new("", majorant_handles)
                .shape(MarkerShape::Square)
                .filled(true)
                .radius(4.0)
                .color(palette::MAJORANT),
        );
    }
}

/// The walk being animated and the fading past walks, in the rejection picture: each
/// tentative collision at `(t, u·μ̄(t))`.
fn walk_items(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    animation: &Animation,
    info: &MethodInfo,
    setup: &Setup,
    top: f64,
) {
    let length = setup.medium.length();
    let weighted = info.weights_shown();
    let position = |event: &Event| -> [f64; 2] {
        match event.kind {
            EventKind::Escape => [length, 0.04 * top],
            _ => [
                event.t,
                event.height.or(event.sigma_t).unwrap_or(0.0).max(0.0),
            ],
        }
    };

    for (age, trace) in animation.past.iter().enumerate() {
        let fade = 0.45 / (age as f32 + 1.0);
        let nulls: Vec<[f64; 2]> = trace
            .iter()
            .filter(|event| event.kind == EventKind::Null)
            .map(position)
            .collect();
        plot_ui.points(
            Points::new("", nulls)
                .filled(false)
                .radius(4.0)
                .color(palette::NULL.gamma_multiply(fade)),
        );
        for event in trace.iter().filter(|event| event.kind.is_real()) {
            plot_ui.points(
                Points::new("", vec![position(event)])
                    .filled(true)
                    .radius(5.0)
                    .shape(event_style(event.kind).shape)
                    .color(kind_color(event).gamma_multiply(fade)),
            );
        }
    }

    let visible = animation.visible();
    let current = animation.current();
    let testing = current.is_some_and(|(_, testing)| testing);
    let count = visible.len();
    for (index, event) in visible.iter().enumerate() {
        let is_current = index + 1 == count;
        let point = position(event);
        if is_current && testing {
            // Being tested: the outcome is not shown yet.
            plot_ui.points(
                Points::new("being tested", vec![point])
                    .filled(true)
                    .radius(7.0)
                    .color(Color32::from_rgb(255, 225, 120)),
            );
        } else {
            let style = event_style(event.kind);
            let name = info
                .event(event.kind)
                .map_or(event.kind.name(), |spec| spec.label);
            plot_ui.points(
                Points::new(name, vec![point])
                    .filled(style.filled)
                    .radius(style.radius)
                    .shape(style.shape)
                    .color(kind_color(event)),
            );
        }
        if is_current {
            for radius in [11.0, 12.0, 13.0] {
                plot_ui.points(
                    Points::new("", vec![point])
                        .filled(false)
                        .radius(radius)
                        .color(palette::TESTING),
                );
            }
        }
        if event.kind == EventKind::ControlSample {
            let label = info
                .event(event.kind)
                .map_or("control sample", |spec| spec.label);
            plot_ui.vline(
                VLine::new("", event.t)
                    .color(palette::CONTROL)
                    .width(1.5)
                    .style(LineStyle::dashed_dense()),
            );
            plot_ui.text(
                Text::new(
                    "",
                    PlotPoint::new(event.t, 0.97 * top),
                    format!("{label}: the shorter wins"),
                )
                .color(palette::CONTROL)
                .anchor(label_anchor(event.t, setup.medium.length())),
            );
        }
        if event.kind == EventKind::Candidate {
            plot_ui.text(
                Text::new(
                    "",
                    PlotPoint::new(point[0], point[1]),
                    format!("  component {} candidate", event.component.unwrap_or(0)),
                )
                .color(kind_color(event))
                .anchor(egui::Align2::LEFT_CENTER),
            );
        }
        let show_weight = weighted && !(is_current && testing) && count - index <= 4;
        if show_weight {
            plot_ui.text(
                Text::new(
                    "",
                    PlotPoint::new(point[0], point[1]),
                    format!("w={}", nullscope_core::describe::number(event.weight)),
                )
                .color(Color32::from_gray(50))
                .anchor(egui::Align2::CENTER_BOTTOM),
            );
        }
    }
    // The photon, on the axis.
    if !visible.is_empty() {
        plot_ui.points(
            Points::new("", vec![[animation.photon_t(), 0.0]])
                .shape(MarkerShape::Up)
                .filled(true)
                .radius(8.0)
                .color(Color32::BLACK),
        );
    }
}

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug)]
enum Glyph {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// A shaded band.
    Band,
    /// A filled marker.
    Filled(MarkerShape),
    /// A hollow marker.
    Hollow(MarkerShape),
}

/// The legend of the plot, on one wrapped row above it: the curves, then every kind of event the
/// method can record (shown before the first one appears, so that a student knows what to expect).
fn legend_ui(ui: &mut egui::Ui, model: &Model, setup: &Setup) {
    let info = model.method.info();
    let components = setup.medium.components().len();
    let mut entries: Vec<(String, Color32, Glyph)> =
        vec![("μt: extinction".to_owned(), palette::SIGMA_T, Glyph::Line)];
    if components > 1 {
        for index in 0..components {
            entries.push((
                format!("component {index}"),
                palette::component(index),
                Glyph::Dashed,
            ));
        }
    }
    entries.push((format!("{MAJ}: majorant"), palette::MAJORANT, Glyph::Line));
    if info.uses_control {
        entries.push(("μc: control".to_owned(), palette::CONTROL, Glyph::Dashed));
    }
    if !setup.diagnostics.bound.violations.is_empty() {
        entries.push((
            format!("{MAJ} < μt: not bounding"),
            palette::NOT_BOUNDING,
            Glyph::Band,
        ));
    }
    entries.push((
        "being tested".to_owned(),
        palette::TESTING,
        Glyph::Filled(MarkerShape::Circle),
    ));
    // Every kind of event the method records, in its own words.
    for spec in info.events {
        let style = event_style(spec.kind);
        let glyph = if style.filled {
            Glyph::Filled(style.shape)
        } else {
            Glyph::Hollow(style.shape)
        };
        entries.push((palette::display(spec.label), role_color(spec.kind), glyph));
    }
    // Laid out by hand: each entry (glyph and label) stays whole, and rows break between them.
    let font = egui::TextStyle::Small.resolve(ui.style());
    let text_color = ui.visuals().text_color();
    let glyph_width = 22.0;
    let gap = 14.0;
    let row_height = 18.0;
    let width = ui.available_width();
    let galleys: Vec<_> = entries
        .into_iter()
        .map(|(label, color, glyph)| {
            let galley = ui.painter().layout_no_wrap(label, font.clone(), text_color);
            (galley, color, glyph)
        })
        .collect();
    let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut x = 0.0;
    for (index, (galley, _, _)) in galleys.iter().enumerate() {
        let entry_width = glyph_width + 4.0 + galley.size().x;
        if x > 0.0 && x + entry_width > width {
            rows.push(Vec::new());
            x = 0.0;
        }
        if let Some(row) = rows.last_mut() {
            row.push(index);
        }
        x += entry_width + gap;
    }
    for row in rows {
        let (rect, _) = ui.allocate_exact_size(Vec2::new(width, row_height), Sense::hover());
        let painter = ui.painter_at(rect);
        let mut x = rect.left();
        for index in row {
            let (galley, color, glyph) = &galleys[index];
            let glyph_rect = egui::Rect::from_min_size(
                Pos2::new(x, rect.center().y - 7.0),
                Vec2::new(glyph_width, 14.0),
            );
            glyph_ui(&painter, glyph_rect, *color, *glyph);
            let text_at = Pos2::new(
                glyph_rect.right() + 4.0,
                rect.center().y - 0.5 * galley.size().y,
            );
            painter.galley(text_at, galley.clone(), text_color);
            x = text_at.x + galley.size().x + gap;
        }
    }
}

/// One legend glyph in `rect`.
fn glyph_ui(painter: &egui::Painter, rect: egui::Rect, color: Color32, glyph: Glyph) {
    let centre = rect.center();
    let left = Pos2::new(rect.left() + 1.0, centre.y);
    let right = Pos2::new(rect.right() - 1.0, centre.y);
    let radius = 5.0;
    match glyph {
        Glyph::Line => {
            painter.line_segment([left, right], Stroke::new(3.0, color));
        }
        Glyph::Dashed => {
            painter.add(egui::Shape::dashed_line(
                &[left, right],
                Stroke::new(2.0, color),
                4.0,
                3.0,
            ));
        }
        Glyph::Band => {
            painter.rect_filled(rect.shrink(1.0), 2.0, color.gamma_multiply(2.0));
        }
        Glyph::Filled(shape) | Glyph::Hollow(shape) => {
            let filled = matches!(glyph, Glyph::Filled(_));
            let points: Vec<Pos2> = match shape {
                MarkerShape::Square => vec![
                    centre + Vec2::new(-radius, -radius),
                    centre + Vec2::new(radius, -radius),
                    centre + Vec2::new(radius, radius),
                    centre + Vec2::new(-radius, radius),
                ],
                MarkerShape::Diamond => vec![
                    centre + Vec2::new(0.0, -radius - 1.0),
                    centre + Vec2::new(radius + 1.0, 0.0),
                    centre + Vec2::new(0.0, radius + 1.0),
                    centre + Vec2::new(-radius - 1.0, 0.0),
                ],
                MarkerShape::Right => vec![
                    centre + Vec2::new(-radius, -radius),
                    centre + Vec2::new(radius, 0.0),
                    centre + Vec2::new(-radius, radius),
                ],
                MarkerShape::Up => vec![
                    centre + Vec2::new(0.0, -radius),
                    centre + Vec2::new(radius, radius),
                    centre + Vec2::new(-radius, radius),
                ],
                MarkerShape::Plus => {
                    let stroke = Stroke::new(2.0, color);
                    painter.line_segment(
                        [
                            centre - Vec2::new(radius, 0.0),
                            centre + Vec2::new(radius, 0.0),
                        ],
                        stroke,
                    );
                    painter.line_segment(
                        [
                            centre - Vec2::new(0.0, radius),
                            centre + Vec2::new(0.0, radius),
                        ],
                        stroke,
                    );
                    return;
                }
                _ => {
                    if filled {
                        painter.circle_filled(centre, radius, color);
                    } else {
                        painter.circle_stroke(centre, radius - 0.5, Stroke::new(1.5, color));
                    }
                    return;
                }
            };
            if filled {
                painter.add(egui::Shape::convex_polygon(points, color, Stroke::NONE));
            } else {
                painter.add(egui::Shape::closed_line(points, Stroke::new(1.5, color)));
            }
        }
    }
}

/// Where a label above a point at `t` hangs, so that it stays inside the plot near either end.
fn label_anchor(t: f64, length: f64) -> egui::Align2 {
    if t < 0.25 * length {
        egui::Align2::LEFT_TOP
    } else if t > 0.75 * length {
        egui::Align2::RIGHT_TOP
    } else {
        egui::Align2::CENTER_TOP
    }
}

/// How an event of one role is drawn: the one style table of the walk layer and the legend.
#[derive(Clone, Copy, Debug)]
struct EventStyle {
    /// The marker.
    shape: MarkerShape,
    /// Its radius, in points.
    radius: f32,
    /// Filled (an outcome) or hollow (the walk goes on).
    filled: bool,
}

fn event_style(kind: EventKind) -> EventStyle {
    let (shape, radius, filled) = match kind {
        EventKind::Null => (MarkerShape::Circle, 5.0, false),
        EventKind::Absorption => (MarkerShape::Square, 8.0, true),
        EventKind::Scattering => (MarkerShape::Diamond, 8.0, true),
        EventKind::Escape => (MarkerShape::Right, 10.0, true),
        EventKind::Step => (MarkerShape::Plus, 6.0, false),
        EventKind::ControlSample => (MarkerShape::Diamond, 8.0, true),
        EventKind::Candidate => (MarkerShape::Up, 8.0, true),
    };
    EventStyle {
        shape,
        radius,
        filled,
    }
}

/// The colour of a role, before an event's component tints it.
fn role_color(kind: EventKind) -> Color32 {
    match kind {
        EventKind::Null | EventKind::Step => palette::NULL,
        EventKind::Absorption => palette::ABSORPTION,
        EventKind::Scattering => palette::SCATTERING,
        EventKind::Escape => palette::ESCAPE,
        EventKind::ControlSample => palette::CONTROL,
        EventKind::Candidate => palette::component(0),
    }
}

fn kind_color(event: &Event) -> Color32 {
    match (event.kind, event.component) {
        (EventKind::Null | EventKind::Step, Some(component)) => {
            palette::component(component as usize).gamma_multiply(0.7)
        }
        (EventKind::Candidate, Some(component)) => palette::component(component as usize),
        (kind, _) => role_color(kind),
    }
}

/// The line above the strip: what the current event is and how it was decided.
fn caption_ui(ui: &mut egui::Ui, model: &Model, paint: bool) {
    let text = if paint {
        "Paint mode: drag across the plot to draw the profile of the selected component.".to_owned()
    } else if let Some((event, testing)) = model.animation.current() {
        let index = model.animation.revealed;
        if testing {
            format!(
                "Tentative collision {index} at t = {:.3}: testing...",
                event.t
            )
        } else {
            palette::display(&model.method.info().caption(index, event))
        }
    } else if model.runnable() {
        "The photon starts at t = 0. Space plays or pauses, the right arrow steps, N starts a new walk."
            .to_owned()
    } else {
        "This method cannot run on this scene (see the side panel).".to_owned()
    };
    ui.add(egui::Label::new(egui::RichText::new(text).size(16.0)).truncate());
}

/// A fixed pseudo-random number in `[0, 1)` for particle `k`, coordinate `axis`.
fn hash01(k: u64, axis: u64) -> f64 {
    let mut x = k
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(axis.wrapping_mul(0xBF58_476D_1CE4_E5B9));
    x ^= x >> 30;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// The strip of the "physical interpretation": real particles of density `μt` (filled) and
/// fictitious ones of density `μn = μ̄ − μt` (hollow), so that together they make the
/// homogenised medium `μ̄`; and the photon flying through.
fn strip_ui(ui: &egui::Ui, rect: Rect, transform: &PlotTransform, model: &Model, setup: &Setup) {
    let painter = ui.painter_at(rect);
    let frame = transform.frame();
    let inner = Rect::from_x_y_ranges(
        frame.x_range(),
        (rect.top() + STRIP_LEGEND)..=(rect.bottom() - 3.0),
    );
    painter.rect_filled(inner, 3.0, Color32::from_gray(250));
    painter.rect_stroke(
        inner,
        3.0,
        Stroke::new(1.0, Color32::from_gray(180)),
        egui::StrokeKind::Inside,
    );
    let medium = &setup.medium;
    let length = medium.length();
    let x_of = |t: f64| transform.position_from_point_x(t);
    for violation in &setup.diagnostics.bound.violations {
        let band = Rect::from_x_y_ranges(
            x_of(violation.t_min)..=x_of(violation.t_max),
            inner.y_range(),
        );
        painter.rect_filled(band, 0.0, palette::NOT_BOUNDING);
    }
    let top = setup
        .majorant
        .values()
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(medium.max_on(0.0, length).0)
        .max(1e-9);
    // Candidate sites at a fixed rate; each is real with probability μt/top and fictitious with
    // probability μn/top, as in the course's figure.
    let sites = ((inner.width() * inner.height()) / 40.0).clamp(50.0, 1500.0) as u64;
    let margin = 6.0;
    for k in 0..sites {
        let t = hash01(k, 1) * length;
        let y = inner.top() + margin + hash01(k, 2) as f32 * (inner.height() - 2.0 * margin);
        let u = hash01(k, 3) * top;
        let sigma_t = medium.sigma_t(t);
        let sigma_maj = setup.majorant.eval(t);
        let center = Pos2::new(x_of(t), y);
        if u < sigma_t {
            painter.circle_filled(center, 2.8, palette::SIGMA_T);
        } else if u < sigma_maj {
            painter.circle_stroke(center, 2.8, Stroke::new(1.3, palette::MAJORANT));
        }
    }
    // The photon and its path so far.
    let animation = &model.animation;
    if !animation.visible().is_empty() || animation.result.is_some() {
        let y = inner.center().y;
        let x = x_of(animation.photon_t());
        painter.line_segment(
            [Pos2::new(x_of(0.0), y), Pos2::new(x, y)],
            Stroke::new(2.0, Color32::from_gray(40)),
        );
        for event in animation.visible() {
            let color = kind_color(event);
            let at = Pos2::new(x_of(event.t), y);
            if event.kind.is_real() {
                painter.circle_filled(at, 6.0, color);
            } else if event.kind == EventKind::Null {
                painter.circle_stroke(at, 4.0, Stroke::new(1.5, color));
            }
        }
        painter.circle_filled(Pos2::new(x, y), 6.0, Color32::BLACK);
    }
    // The strip's legend, on a row above it.
    let font = egui::FontId::proportional(14.0);
    let y = rect.top() + STRIP_LEGEND * 0.5;
    let mut x = inner.left();
    let entry = |x: &mut f32, marker: &dyn Fn(Pos2), text: &str, color: Color32| {
        marker(Pos2::new(*x + 5.0, y));
        let drawn = painter.text(
            Pos2::new(*x + 13.0, y),
            egui::Align2::LEFT_CENTER,
            text,
            font.clone(),
            color,
        );
        *x = drawn.right() + 18.0;
    };
    entry(
        &mut x,
        &|at| {
            painter.circle_filled(at, 3.5, palette::SIGMA_T);
        },
        "real particles, density μt",
        palette::SIGMA_T,
    );
    entry(
        &mut x,
        &|at| {
            painter.circle_stroke(at, 3.5, Stroke::new(1.3, palette::MAJORANT));
        },
        &format!("fictitious particles, density μn = {MAJ} − μt"),
        palette::MAJORANT,
    );
    entry(
        &mut x,
        &|at| {
            painter.circle_filled(at, 5.0, Color32::BLACK);
        },
        "the photon",
        Color32::BLACK,
    );
}
