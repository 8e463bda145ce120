#![forbid(unsafe_code)]
//! A small still plot of one walk: the extinction, the majorant and the walk's events, drawn in
//! the main plot's styles (the side-by-side window's two sides).

use egui_plot::{Line, PlotBounds, Points};
use nullscope_core::{Event, EventKind, MethodInfo, Setup};

use super::axes::{axis_label, nice_grid_spacer, still_plot};
use super::legend::{Glyph, event_glyph, legend_rows_ui};
use super::walk_layer::{event_position, event_style, kind_color, role_color};
use crate::app::palette::{self, MAJ};

/// Samples of the extinction across the ray.
const SAMPLES: usize = 400;

/// Each channel's `μt` at `samples + 1` equally spaced points from 0 to L.
pub(super) fn sigma_t_curves(setup: &Setup, samples: usize) -> Vec<Vec<[f64; 2]>> {
    let length = setup.length();
    setup
        .media()
        .as_slice()
        .iter()
        .map(|medium| {
            (0..=samples)
                .map(|k| {
                    let t = length * k as f64 / samples as f64;
                    [t, medium.sigma_t(t)]
                })
                .collect()
        })
        .collect()
}

/// The majorant as a polyline of its cells' levels, two points per cell.
pub(super) fn majorant_steps(setup: &Setup) -> Vec<[f64; 2]> {
    setup
        .majorant
        .edges()
        .windows(2)
        .zip(setup.majorant.values())
        .flat_map(|(pair, value)| [[pair[0], *value], [pair[1], *value]])
        .collect()
}

/// The top of a sketch's y axis that holds the extinction, the majorant and the events' heights
/// of `setup` and `events`: sides drawn together share the largest.
pub(crate) fn sketch_top(setup: &Setup, events: &[Event]) -> f64 {
    let length = setup.length();
    setup
        .media()
        .as_slice()
        .iter()
        .flat_map(|medium| {
            (0..=SAMPLES).map(move |k| medium.sigma_t(length * k as f64 / SAMPLES as f64))
        })
        .chain(setup.majorant.values().iter().copied())
        .chain(events.iter().filter_map(|event| event.height))
        .filter(|value| value.is_finite())
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.12
}

/// One walk's `events` over the scene of `setup`, `size` points, its y axis up to `top`, with its
/// legend above it.
pub(crate) fn walk_sketch_ui(
    ui: &mut egui::Ui,
    id: impl egui::AsIdSalt,
    setup: &Setup,
    info: &MethodInfo,
    events: &[Event],
    size: [f32; 2],
    top: f64,
) {
    let length = setup.length();
    let media = setup.media().as_slice();
    let curves = sigma_t_curves(setup, SAMPLES);
    let steps = majorant_steps(setup);
    let mut entries = vec![(
        "μt: extinction".to_owned(),
        palette::SIGMA_T,
        Glyph::Line,
        None,
    )];
    // A method that walks no majorant is drawn without one.
    if info.uses_majorant {
        entries.push((
            format!("{MAJ}: majorant"),
            palette::MAJORANT,
            Glyph::Line,
            None,
        ));
    }
    let kinds: Vec<EventKind> = info.events.iter().map(|spec| spec.kind).collect();
    for spec in info.events {
        entries.push((
            spec.label.to_owned(),
            role_color(spec.kind),
            event_glyph(spec.kind),
            None,
        ));
    }
    legend_rows_ui(ui, entries);
    let position = |event: &Event| event_position(event, length, top);
    still_plot(id)
        .width(size[0])
        .height(size[1])
        .show_x(false)
        .show_y(false)
        .x_grid_spacer(nice_grid_spacer())
        .x_axis_formatter(axis_label)
        .y_grid_spacer(nice_grid_spacer())
        .y_axis_formatter(axis_label)
        .x_axis_label("distance t along the ray, 0 to L")
        .y_axis_label("μ (1/length)")
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                [-super::axes::T_MARGIN * length, 0.0],
                [1.04 * length, top],
            ));
            // The majorant under μt and thicker: where it is tight, both show.
            if info.uses_majorant {
                plot_ui.line(Line::new("", steps).color(palette::MAJORANT).width(4.0));
            }
            for (channel, curve) in curves.into_iter().enumerate() {
                let color = if media.len() > 1 {
                    palette::channel(channel)
                } else {
                    palette::SIGMA_T
                };
                plot_ui.line(Line::new("", curve).color(color).width(2.0));
            }
            for event in events {
                if !kinds.contains(&event.kind) {
                    continue;
                }
                let style = event_style(event.kind);
                plot_ui.points(
                    Points::new("", vec![position(event)])
                        .shape(style.shape)
                        .filled(style.filled)
                        .radius(style.radius * 0.8)
                        .color(kind_color(event)),
                );
            }
        });
}
