#![forbid(unsafe_code)]
//! The weight strip under the plot, for every method that carries a weight: the animated walk's
//! weight `w` against `t` as a step plot, on the plot's own `t` axis. Ratio tracking's weight
//! falls by `(1 − μt/μmaj)` at each tentative collision; a next-flight estimator's running
//! estimate, where it differs from the weight, is drawn beside it.

use egui_plot::{Line, PlotBounds, Points};

use super::axes::{axis_label, nice_grid_spacer, still_plot};
use super::legend::{Glyph, legend_rows_ui};
use super::walk_layer::kind_color;
use crate::app::glossary::Term;
use crate::app::model::Model;
use crate::app::palette;
use nullscope_core::{Event, EventKind, Setup};

/// The strip's height, in points.
pub(super) const HEIGHT: f32 = 76.0;

/// The steps of one walk's weight (or estimate, by `value`): 1 from `t = 0`, then each event's
/// value from its `t` on. A walk walked once per channel is split where the channel changes.
fn steps(events: &[Event], value: impl Fn(&Event) -> f64) -> Vec<(Option<u8>, Vec<[f64; 2]>)> {
    let mut walks: Vec<(Option<u8>, Vec<[f64; 2]>)> = Vec::new();
    let mut channel = None;
    let mut last = 1.0;
    for event in events {
        if walks.is_empty() || event.channel != channel {
            channel = event.channel;
            last = 1.0;
            walks.push((channel, vec![[0.0, 1.0]]));
        }
        let Some((_, walk)) = walks.last_mut() else {
            continue;
        };
        let now = value(event);
        walk.push([event.t, last]);
        walk.push([event.t, now]);
        last = now;
    }
    walks
}

/// Draws the strip, `width` points wide (the plot's width, so that the `t` axes line up).
pub(super) fn weight_strip_ui(
    ui: &mut egui::Ui,
    model: &Model,
    setup: &Setup,
    width: f32,
    height: f32,
) {
    let look = palette::Look::of(ui.ctx());
    let length = setup.length();
    let animation = &model.animation;
    let testing = animation.current().is_some_and(|(_, testing)| testing);
    let visible = animation.visible();
    // The event under test has no outcome yet: its weight is not shown.
    let shown = if testing {
        &visible[..visible.len().saturating_sub(1)]
    } else {
        visible
    };
    if shown
        .iter()
        .any(|event| event.kind == EventKind::Evaluation)
    {
        scattered_strip_ui(ui, model.method, shown, length, width, height);
        return;
    }
    let chromatic = shown.iter().any(|event| event.weights.is_some());
    // Each line with its width: the channels' lines nested, red widest and blue thinnest, so
    // that where weights agree all three show, one inside the other, instead of the last drawn
    // hiding the others.
    let weight_steps: Vec<(String, egui::Color32, Vec<[f64; 2]>, f32)> = if chromatic {
        (0..3)
            .flat_map(|channel| {
                steps(shown, move |event| {
                    event.weights.map_or(event.weight, |w| w[channel])
                })
                .into_iter()
                .map(move |(_, walk)| {
                    (
                        format!("w{}", nullscope_core::CHANNEL_NAMES[channel]),
                        palette::channel(channel),
                        walk,
                        [5.5, 3.5, 1.5][channel],
                    )
                })
            })
            .collect()
    } else {
        steps(shown, |event| event.weight)
            .into_iter()
            .map(|(channel, walk)| {
                let color = channel.map_or(palette::SIGMA_T, |channel| {
                    palette::channel(usize::from(channel))
                });
                (
                    "w, the walk's weight (along t, as in the plot above)".to_owned(),
                    color,
                    walk,
                    2.0,
                )
            })
            .collect()
    };
    // A running estimate that is not the weight (next-flight estimators add to it).
    let estimate_differs = !chromatic
        && shown
            .iter()
            .any(|event| (event.estimate - event.weight).abs() > 1e-12 && event.estimate != 0.0);
    let estimate_steps = if estimate_differs {
        steps(shown, |event| event.estimate)
            .into_iter()
            .map(|(_, walk)| walk)
            .collect()
    } else {
        Vec::new()
    };
    let top = weight_steps
        .iter()
        .map(|(_, _, walk, _)| walk)
        .chain(&estimate_steps)
        .flatten()
        .map(|point| point[1].abs())
        .filter(|value| value.is_finite())
        .fold(1.0, f64::max)
        * 1.15;
    let bottom = weight_steps
        .iter()
        .flat_map(|(_, _, walk, _)| walk)
        .map(|point| point[1])
        .filter(|value| value.is_finite())
        .fold(0.0, f64::min)
        .min(0.0)
        - 0.08 * top;
    // The legend above the strip, each name once: off the steps it names.
    let mut entries: Vec<(String, egui::Color32, Glyph, Option<Term>)> = Vec::new();
    for (name, color, _, _) in &weight_steps {
        if !entries.iter().any(|(shown, ..)| shown == name) {
            entries.push((name.clone(), *color, Glyph::Line, Some(Term::Weight)));
        }
    }
    // Before the walk's first step: what the strip will show, one weight or one per channel.
    // One walk carries every channel only on a chromatic scene: a grey one has the one w.
    let spectral = model.method.is_spectral() && setup.is_chromatic();
    let start_color = if spectral {
        ui.visuals().text_color()
    } else {
        palette::SIGMA_T
    };
    if entries.is_empty() && spectral {
        // One entry per channel, each in its colour.
        for (channel, name) in ["wr", "wg", "wb"].into_iter().enumerate() {
            entries.push((
                if channel == 2 {
                    format!("{name}: the walk's weight in each channel (along t, as above)")
                } else {
                    name.to_owned()
                },
                palette::channel(channel),
                Glyph::Line,
                Some(Term::Weight),
            ));
        }
    } else if entries.is_empty() {
        entries.push((
            "w, the walk's weight (along t, as in the plot above)".to_owned(),
            start_color,
            Glyph::Line,
            Some(Term::Weight),
        ));
    }
    if !estimate_steps.is_empty() {
        entries.push((
            "this walk's estimate so far".to_owned(),
            palette::ESCAPE,
            Glyph::Dashed,
            None,
        ));
    }
    let height = strip_legend_ui(ui, width, height, entries);
    let ui_text_color = ui.visuals().text_color();
    let response = weight_strip_plot(width, height).show(ui, |plot_ui| {
        let mut labels = Vec::new();
        plot_ui.set_plot_bounds(PlotBounds::from_min_max(
            [-super::axes::T_MARGIN * length, bottom],
            [(1.0 + super::axes::T_MARGIN) * length, top],
        ));
        for (name, color, walk, width) in &weight_steps {
            plot_ui.line(
                Line::new(name.clone(), walk.clone())
                    .color(*color)
                    .width(look.line(*width))
                    .allow_band(false),
            );
        }
        for walk in &estimate_steps {
            plot_ui.line(
                Line::new("running estimate", walk.clone())
                    .color(palette::ESCAPE)
                    .width(look.line(1.5))
                    .allow_band(false)
                    .style(crate::app::palette::dashed()),
            );
        }
        // Before the walk's first tentative collision: where its weight starts.
        if weight_steps.is_empty() && !chromatic {
            plot_ui.points(
                Points::new("w = 1 at the start", vec![[0.0, 1.0]])
                    .color(start_color)
                    .radius(look.marker(3.5)),
            );
            let start = if spectral {
                "wr = wg = wb = 1 at t = 0: the whole weight in each channel"
            } else {
                "w = 1 at t = 0: the walk starts with its whole weight"
            };
            // Under the level 1, on a patch of background, so that no grid line crosses it.
            labels.push(super::walk_layer::PlotLabel {
                at: [0.0, 1.0],
                offset: egui::vec2(12.0, 4.0),
                text: start.to_owned(),
                color: ui_text_color,
                anchor: egui::Align2::LEFT_TOP,
            });
        }
        // The current value, ringed as the current event is in the plot above.
        if let Some((_, _, walk, _)) = weight_steps.last()
            && let Some(point) = walk.last()
            && !testing
            && !shown.is_empty()
        {
            testing_ring_ui(plot_ui, *point, look.marker(6.0));
            // Its number beside it: a weight of 0.003 on an axis from 0 to 1 reads as 0. One
            // walk per channel, or one weight for a grey walk.
            if weight_steps.len() == 1 {
                labels.push(super::walk_layer::PlotLabel {
                    at: *point,
                    offset: egui::vec2(10.0, -8.0),
                    text: format!("w = {}", nullscope_core::describe::number(point[1])),
                    color: ui_text_color,
                    anchor: egui::Align2::LEFT_BOTTOM,
                });
            }
        }
        labels
    });
    let curves: Vec<Vec<[f64; 2]>> = weight_steps
        .iter()
        .map(|(_, _, walk, _)| walk.clone())
        .chain(estimate_steps.iter().cloned())
        .collect();
    super::walk_layer::plot_labels_ui(
        ui,
        *response.transform.frame(),
        &response.transform,
        &response.inner,
        &curves,
        &[],
    );
    explain_strip(ui, response.response.rect);
}

/// The strip of an estimator that looks `μt` up at points of its choosing, in no order along the
/// ray (the power series' terms, the combs of unbiased ray marching): each point's `w` (a term's
/// contribution, a comb's `e^X` so far) as a dot at its `t`, in the colour the plot gives it, and
/// the running estimate as a line across. A step plot would zigzag back and forth along `t`.
fn scattered_strip_ui(
    ui: &mut egui::Ui,
    method: nullscope_core::Method,
    shown: &[Event],
    length: f64,
    width: f32,
    height: f32,
) {
    let look = palette::Look::of(ui.ctx());
    let points: Vec<&Event> = shown
        .iter()
        .filter(|event| event.kind == EventKind::Evaluation)
        .collect();
    let estimate = shown.last().map_or(0.0, |event| event.estimate);
    let values = points
        .iter()
        .map(|event| event.weight)
        .chain([estimate, 0.0])
        .filter(|value| value.is_finite());
    let (low, high) = values.fold((0.0f64, f64::MIN_POSITIVE), |(low, high), v| {
        (low.min(v), high.max(v))
    });
    let span = (high - low).max(1e-12);
    let height = strip_legend_ui(
        ui,
        width,
        height,
        vec![
            (
                points_legend(method).to_owned(),
                palette::NULL,
                Glyph::Filled(egui_plot::MarkerShape::Circle),
                Some(Term::Evaluation),
            ),
            (
                // The points come in no order along t: the estimate is a level, not a curve.
                "this walk's estimate so far (a level, not a curve in t)".to_owned(),
                palette::ESCAPE,
                Glyph::Dashed,
                None,
            ),
        ],
    );
    // Its values: 0 and a round one near the highest (the 1–2–5 steps left only its 0 where
    // the weights stay under 1).
    let mut plot = weight_strip_plot(width, height);
    // (Where 0 and that value lie far apart on the axis: a walk far below 0 keeps the 1–2–5
    // steps.)
    if high > 1e-3 && high / span >= 0.3 {
        plot = plot
            .y_grid_spacer(super::axes::zero_and_round(high))
            .y_axis_formatter(super::axes::round_tick_label);
    }
    let response = plot.show(ui, |plot_ui| {
        plot_ui.set_plot_bounds(PlotBounds::from_min_max(
            [-super::axes::T_MARGIN * length, low - 0.08 * span],
            [(1.0 + super::axes::T_MARGIN) * length, high + 0.15 * span],
        ));
        plot_ui.line(
            Line::new(
                "running estimate",
                vec![[0.0, estimate], [length, estimate]],
            )
            .color(palette::ESCAPE)
            .width(look.line(1.5))
            .allow_band(false)
            .style(crate::app::palette::dashed()),
        );
        let count = points.len();
        for (index, event) in points.iter().enumerate() {
            let name = if index + 1 == count {
                "w at each point where μt is read"
            } else {
                ""
            };
            plot_ui.points(
                Points::new(name, vec![[event.t, event.weight]])
                    .radius(look.marker(if index + 1 == count { 5.0 } else { 3.5 }))
                    .filled(true)
                    .color(kind_color(event)),
            );
        }
        if let Some(event) = points.last() {
            testing_ring_ui(plot_ui, [event.t, event.weight], look.marker(8.0));
        }
    });
    explain_strip(ui, response.response.rect);
}

/// The strip's plot under the central one: `w` on the y axis, and the t axis's numbers (without
/// its name, which the plot above gives); its legend is a row above it.
fn weight_strip_plot(width: f32, height: f32) -> egui_plot::Plot<'static> {
    still_plot("weight strip")
        .width(width)
        .height(height)
        .x_grid_spacer(nice_grid_spacer())
        .x_axis_formatter(axis_label)
        .y_grid_spacer(nice_grid_spacer())
        .y_axis_formatter(super::axes::compact_axis_label)
        .y_axis_label("w")
        .y_axis_min_width(super::axes::T_AXIS_ALIGNED_WIDTH)
}

/// The height the plot leaves for the strip's legend row, above the strip's own `height`.
pub(super) const LEGEND_HEIGHT: f32 = 20.0;

/// The strip's legend row, `width` wide, over the strip; returns the height of the strip's plot
/// (`height`, less what a legend of more than one row takes past [`LEGEND_HEIGHT`]).
fn strip_legend_ui(
    ui: &mut egui::Ui,
    width: f32,
    height: f32,
    entries: Vec<(String, egui::Color32, Glyph, Option<Term>)>,
) -> f32 {
    let top = ui.cursor().top();
    ui.scope(|ui| {
        ui.set_max_width(width);
        legend_rows_ui(ui, entries);
    });
    let legend = ui.cursor().top() - top;
    (height - (legend - LEGEND_HEIGHT).max(0.0)).max(36.0)
}

/// The ring around the point under test.
fn testing_ring_ui(plot_ui: &mut egui_plot::PlotUi<'_>, point: [f64; 2], radius: f32) {
    plot_ui.points(
        Points::new("", vec![point])
            .radius(radius)
            .filled(false)
            .color(palette::TESTING),
    );
}

/// The glossary's explanation of the weight strip, on hover over `rect`.
fn explain_strip(ui: &egui::Ui, rect: egui::Rect) {
    crate::app::glossary::explain_rect(
        ui,
        rect,
        "weight strip",
        crate::app::glossary::Term::Weight,
    );
}

/// What the dots of a strip of points stand for, by the method that drew them: each defines its
/// words where a student reads them.
fn points_legend(method: nullscope_core::Method) -> &'static str {
    use nullscope_core::Method;
    match method {
        Method::UnbiasedRayMarching | Method::MarchedExp => {
            "w at each comb point: e^X so far, X = −(L/M)·Σμt over a comb of M even points"
        }
        Method::PseriesRatio => "w at each point x_j: the product of (1 − μt/μmaj) so far",
        _ => "w at each term point x_k: what the k-th term of T's power series adds",
    }
}
