#![forbid(unsafe_code)]
//! The scene layer of the plot: the extinction and its components, the majorant, the control,
//! the non-bounding shading, and the handles of the active component and the majorant.

use egui::{Color32, Stroke};
use egui_plot::{Line, MarkerShape, Points, Polygon, VLine};

use super::handles::Handle;
use crate::app::document;
use crate::app::edit;
use crate::app::model::Model;
use crate::app::palette::{self, MAJ};
use nullscope_core::scene::SceneFile;
use nullscope_core::{CHANNEL_NAMES, Media, Medium, PiecewiseConstant, Setup};

/// The top of the view: room above the highest curve for the legend.
pub(super) fn view_top(setup: &Setup, shows_control: bool) -> f64 {
    let length = setup.length();
    let mut top = setup.majorant.values().iter().copied().fold(0.0, f64::max);
    for medium in channel_media(setup) {
        for i in 0..=document::CURVE_SAMPLES {
            let t = length * i as f64 / document::CURVE_SAMPLES as f64;
            top = top.max(medium.sigma_t(t));
        }
    }
    if shows_control {
        top = top.max(setup.control.values().iter().copied().fold(0.0, f64::max));
    }
    if top <= 0.0 { 1.0 } else { top * 1.45 }
}

/// The top of a view that zooms past a thin spike: when the highest value of μt is more than
/// [`SPIKE_RATIO`] times the 95th percentile of its samples (a peak over less than a twentieth
/// of the ray), the view is cut at twice that
/// percentile (so that the rest of the profile is not a few pixels high), and `Some` gives the
/// top and the peak it cuts. `None` when nothing stands out so.
pub(super) fn spike_cut(setup: &Setup, file: &SceneFile) -> Option<(f64, f64)> {
    let ts = document::curve_ts(file);
    let mut samples: Vec<f64> = Vec::with_capacity(3 * ts.len());
    for medium in channel_media(setup) {
        samples.extend(ts.iter().map(|&t| medium.sigma_t(t)));
    }
    samples.retain(|value| value.is_finite());
    samples.sort_by(f64::total_cmp);
    let peak = *samples.last()?;
    let bulk = samples[(samples.len() - 1) * 19 / 20];
    (bulk > 0.0 && peak > SPIKE_RATIO * bulk).then_some((2.0 * bulk * 1.45, peak))
}

/// How far a peak must stand above the bulk of μt to be cut from the view.
const SPIKE_RATIO: f64 = 5.0;

/// The media drawn: the one medium of a grey setup, or each channel's.
fn channel_media(setup: &Setup) -> &[Medium] {
    setup.media().as_slice()
}

/// The legend's name of channel `channel`'s extinction curve.
pub(super) fn channel_curve_name(channel: usize) -> String {
    format!(
        "μt,{}: extinction in {}",
        CHANNEL_NAMES[channel], CHANNEL_WORDS[channel]
    )
}

/// The channels' names in words.
pub const CHANNEL_WORDS: [&str; 3] = ["red", "green", "blue"];

/// `(t, f(t))` across the ray.
fn curve(ts: &[f64], f: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
    ts.iter().map(|&t| [t, f(t)]).collect()
}

/// The majorant: one thick segment per cell, thin risers between them.
fn majorant_lines_ui(plot_ui: &mut egui_plot::PlotUi<'_>, edges: &[f64], values: &[f64]) {
    let look = palette::Look::of(plot_ui.ctx());
    let name = format!("{MAJ}: majorant");
    let color = palette::MAJORANT;
    if values.len() > 256 {
        plot_ui.line(
            Line::new(name, steps(edges, values))
                .color(color)
                .width(look.line(2.0))
                .allow_band(false),
        );
        return;
    }
    for (cell, (pair, value)) in edges.windows(2).zip(values).enumerate() {
        plot_ui.line(
            Line::new(name.clone(), vec![[pair[0], *value], [pair[1], *value]])
                .color(color)
                .width(look.line(4.5)),
        );
        if let Some(next) = values.get(cell + 1) {
            plot_ui.line(
                Line::new(name.clone(), vec![[pair[1], *value], [pair[1], *next]])
                    .color(color)
                    .width(look.line(1.0)),
            );
        }
    }
}

/// The majorants of each component that overlapping volumes walk against (each component's own
/// tight grid, as the prepared method fitted it), or none for every other method or a single
/// component.
pub(super) fn component_majorants(model: &Model) -> Vec<&PiecewiseConstant> {
    model
        .analysis()
        .prepared
        .as_deref()
        .and_then(nullscope_core::Prepared::component_majorants)
        .filter(|majorants| majorants.len() > 1)
        .unwrap_or_default()
}

/// The legend's and the plot's name of component `index`'s own majorant.
pub(super) fn component_majorant_name(index: usize) -> String {
    format!("{MAJ},{index}: component {index}'s own majorant")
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

/// The scene: the curves, the majorant, the control, the shading where the majorant does not
/// bound, and the handles.
pub(super) fn scene_layer_ui(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    model: &Model,
    setup: &Setup,
    show_control: bool,
    active: usize,
    hovered: Option<Handle>,
) {
    let look = palette::Look::of(plot_ui.ctx());
    let length = setup.length();
    // Every channel has the scene's components.
    let components = model.doc().file().extinction.len();
    let ts = document::curve_ts(model.doc().file());

    // Red where the majorant does not bound: thin quads between μ̄ and μt (of each channel);
    // not for a method that does not walk against it, which the majorant cannot bias.
    let uses_majorant = model.method.info().uses_majorant;
    for medium in channel_media(setup).iter().filter(|_| uses_majorant) {
        for violation in &setup.diagnostics().bound.violations {
            let samples = 48;
            let ts: Vec<f64> = (0..=samples)
                .map(|k| {
                    violation.t_min
                        + (violation.t_max - violation.t_min) * k as f64 / samples as f64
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
    }

    // Each cell's level as its own segment: a thick polyline with right-angle corners draws
    // wedges between them. Under μt and thicker than it: where the majorant is tight, both show.
    // Only where the method walks it: a faded, unused majorant read as part of the walk.
    if uses_majorant {
        majorant_lines_ui(plot_ui, setup.majorant.edges(), setup.majorant.values());
    }
    match setup.media() {
        Media::Rgb(channels) => {
            for (channel, medium) in channels.iter().enumerate() {
                plot_ui.line(
                    Line::new(
                        channel_curve_name(channel),
                        curve(&ts, |t| medium.sigma_t(t)),
                    )
                    .color(palette::channel(channel))
                    .width(look.line(2.5)),
                );
            }
        }
        Media::Grey(medium) => {
            if components > 1 {
                for (index, component) in medium.components().iter().enumerate() {
                    let color = palette::component(index);
                    let width = if index == active { 2.0 } else { 1.2 };
                    plot_ui.line(
                        Line::new(
                            format!("component {index}"),
                            curve(&ts, |t| component.sigma_t(t)),
                        )
                        .color(color.gamma_multiply(0.8))
                        .width(look.line(width))
                        .style(crate::app::palette::dashed()),
                    );
                }
            }
            plot_ui.line(
                Line::new("μt: extinction", curve(&ts, |t| medium.sigma_t(t)))
                    .color(palette::SIGMA_T)
                    .width(look.line(3.0)),
            );
        }
    }
    // Overlapping volumes walk each component against its own tight grid: those are the
    // majorants of the walk, drawn in the component's colour (the scene's is not drawn).
    for (index, majorant) in component_majorants(model).iter().enumerate() {
        plot_ui.line(
            Line::new(
                component_majorant_name(index),
                steps(majorant.edges(), majorant.values()),
            )
            .color(palette::component(index))
            .width(look.line(1.5))
            .allow_band(false),
        );
    }
    if show_control {
        plot_ui.line(
            Line::new(
                "μc: control",
                steps(setup.control.edges(), setup.control.values()),
            )
            .color(palette::CONTROL)
            .width(look.line(2.0))
            .allow_band(false)
            .style(crate::app::palette::dashed()),
        );
    }
    plot_ui.vline(
        VLine::new("", length)
            .color(Color32::from_gray(90))
            .width(look.line(1.5))
            .style(crate::app::palette::dashed()),
    );

    // Handles of the active component and the majorant: all of them where they stand apart on
    // screen; where they crowd (a renderer's 200-point profile, a 64-cell grid), only those near
    // the pointer, so that a dense profile reads as a curve.
    let points_per_t = plot_ui.transform().dpos_dvalue_x().abs();
    let points_per_y = plot_ui.transform().dpos_dvalue_y().abs();
    let pointer = plot_ui
        .pointer_coordinate()
        .map(|pointer| [pointer.x, pointer.y]);
    let scale = [points_per_t, points_per_y];
    let file = model.doc().file();
    if let Some(points) = edit::points(file, active) {
        let color = if components > 1 {
            palette::component(active)
        } else {
            palette::SIGMA_T
        };
        plot_ui.points(
            Points::new("", shown_handles(points, scale, pointer))
                .shape(MarkerShape::Circle)
                .filled(true)
                .radius(look.marker(5.0))
                .color(color),
        );
        if let Some(Handle::Point { index, .. }) = hovered
            && let Some(point) = points.get(index)
        {
            plot_ui.points(
                Points::new("", vec![*point])
                    .shape(MarkerShape::Circle)
                    .filled(false)
                    .radius(look.marker(9.0))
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
    // A method that walks no majorant has no use for its handles (nor is the line drawn).
    if !model.method.info().uses_majorant {
        return;
    }
    // A knob with a dark rim: it stands out of the majorant's own thick line without cutting
    // a gap in it (a white rim made the line read as dashed).
    let handles = shown_handles(&majorant_handles, scale, pointer);
    plot_ui.points(
        Points::new("", handles.clone())
            .shape(MarkerShape::Square)
            .filled(true)
            .radius(look.marker(4.5))
            .color(palette::STROKE),
    );
    plot_ui.points(
        Points::new("", handles)
            .shape(MarkerShape::Square)
            .filled(true)
            .radius(look.marker(3.0))
            .color(palette::MAJORANT),
    );
}

/// How near the pointer, in points, a crowded handle shows.
const HANDLE_REACH: f64 = 40.0;

/// The closest two handles may stand, in points, to be all shown.
const HANDLE_SPACING: f64 = 18.0;

/// The handles of `handles` (plot coordinates, sorted by `t`) that are drawn, with `scale` the
/// screen points per unit of `t` and of `μ`: all of them where they stand apart on screen; where
/// they crowd, only those within [`HANDLE_REACH`] of the pointer (none without one).
pub fn shown_handles(
    handles: &[[f64; 2]],
    scale: [f64; 2],
    pointer: Option<[f64; 2]>,
) -> Vec<[f64; 2]> {
    if stand_apart(handles.iter().map(|handle| handle[0]), scale[0]) {
        return handles.to_vec();
    }
    let Some(pointer) = pointer else {
        return Vec::new();
    };
    handles
        .iter()
        .filter(|handle| {
            let dx = (handle[0] - pointer[0]) * scale[0];
            let dy = (handle[1] - pointer[1]) * scale[1];
            dx.hypot(dy) < HANDLE_REACH
        })
        .copied()
        .collect()
}

/// Whether handles at `ts` stand at least [`HANDLE_SPACING`] apart on screen.
fn stand_apart(ts: impl Iterator<Item = f64>, points_per_t: f64) -> bool {
    let mut previous: Option<f64> = None;
    for t in ts {
        if let Some(previous) = previous
            && (t - previous).abs() * points_per_t < HANDLE_SPACING
        {
            return false;
        }
        previous = Some(t);
    }
    true
}
