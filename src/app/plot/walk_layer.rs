#![forbid(unsafe_code)]
//! The walk layer of the plot: the walk being animated and the fading past ones; and the one style
//! table of events, shared with the legend and the strip.

use egui::Color32;
use egui_plot::{MarkerShape, PlotPoint, Points, VLine};

use crate::app::animation::Animation;
use crate::app::palette;
use nullscope_core::{Event, EventKind, MethodInfo, Setup};

/// The walk being animated and the fading past walks, in the rejection picture: each
/// tentative collision at `(t, u·μ̄(t))`.
pub(super) fn walk_layer_ui(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    animation: &Animation,
    info: &MethodInfo,
    setup: &Setup,
    top: f64,
    show_past: bool,
) -> Vec<PlotLabel> {
    let look = palette::Look::of(plot_ui.ctx());
    let length = setup.length();
    let weighted = info.weights_shown();
    let position = |event: &Event| event_position(event, length, top);

    let past = animation.past.iter().filter(|_| show_past);
    for (age, trace) in past.enumerate() {
        // Faint and small: told apart at a glance from the walk being shown.
        let fade = 0.3 / (age as f32 + 1.0);
        // Each kind with the fill it has in the walk shown: hollow nulls, filled term points.
        for (kind, filled) in [(EventKind::Null, false), (EventKind::Evaluation, true)] {
            let points: Vec<[f64; 2]> = trace
                .iter()
                .filter(|event| event.kind == kind)
                .map(position)
                .collect();
            plot_ui.points(
                Points::new("", points)
                    .filled(filled)
                    .radius(look.marker(3.5))
                    .color(look.null().gamma_multiply(fade)),
            );
        }
        for event in trace.iter().filter(|event| event.kind.is_real()) {
            plot_ui.points(
                Points::new("", vec![position(event)])
                    .filled(true)
                    .radius(look.marker(5.0))
                    .shape(event_style(event.kind).shape)
                    .color(kind_color(event).gamma_multiply(fade)),
            );
        }
    }

    // The photon, at the axis (at t = 0 before the walk's first event), under the events: a
    // collision drawn near the axis stays visible on top of it.
    // A method that only reads μt at points it picks has no photon in flight.
    if animation.result.is_some() && info.flies() {
        plot_ui.points(
            // Low in the margin under μ = 0, where no event is drawn, and small: clear of the
            // markers of events drawn near the axis.
            Points::new(
                "",
                vec![[animation.photon_t(), 0.72 * plot_ui.plot_bounds().min()[1]]],
            )
            .shape(MarkerShape::Up)
            .filled(true)
            .radius(look.marker(6.0))
            .color(Color32::BLACK),
        );
    }
    let mut labels = Vec::new();
    let visible = animation.visible();
    let current = animation.current();
    let testing = current.is_some_and(|(_, testing)| testing);
    let count = visible.len();
    // A method of one channel walks red, then green, then blue: the channels walked before the
    // current one's are faded, as past walks are, so that a red scattering does not read as part
    // of the green walk that escaped.
    let current_channel = visible.last().and_then(|event| event.channel);
    for (index, event) in visible.iter().enumerate() {
        let is_current = index + 1 == count;
        let earlier_channel = event.channel.is_some() && event.channel != current_channel;
        let point = position(event);
        if is_current && testing {
            // Being tested: the outcome is not shown yet.
            plot_ui.points(
                Points::new("being tested", vec![point])
                    .filled(true)
                    .radius(look.marker(7.0))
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
                    .radius(look.marker(style.radius))
                    .shape(style.shape)
                    .color(if earlier_channel {
                        kind_color(event).gamma_multiply(0.3)
                    } else {
                        kind_color(event)
                    }),
            );
        }
        if is_current {
            for radius in [11.0, 12.0, 13.0] {
                plot_ui.points(
                    Points::new("", vec![point])
                        .filled(false)
                        .radius(look.marker(radius))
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
                    .width(look.line(1.5))
                    .style(crate::app::palette::dashed()),
            );
            // Beside its line, not across it.
            let right = event.t > 0.75 * setup.length();
            labels.push(PlotLabel {
                // Under the row of the end L label at the top.
                at: [event.t, 0.88 * top],
                offset: egui::vec2(if right { -6.0 } else { 6.0 }, 0.0),
                text: format!(
                    "{}: the walk ends here unless μr = μt − μc collides before",
                    label.split(" (").next().unwrap_or(label)
                ),
                color: palette::CONTROL,
                anchor: if right {
                    egui::Align2::RIGHT_TOP
                } else {
                    egui::Align2::LEFT_TOP
                },
            });
        }
        // Named once its test is over (before, the outcome is not shown), above the marker and
        // clear of the ring around the current event (about 13 points).
        if event.kind == EventKind::Candidate && !(is_current && testing) {
            labels.push(PlotLabel {
                at: point,
                offset: egui::vec2(0.0, -15.0),
                text: format!("component {} candidate", event.component.unwrap_or(0)),
                color: kind_color(event),
                anchor: label_anchor(event.t, setup.length()).with_y(egui::Align::Max),
            });
        }
        if event.weights.is_some() {
            // A chromatic walk: the row under the caption shows the weight per channel.
            continue;
        }
        // One label, on the current event: the weight strip under the plot shows every step,
        // and labels on neighbouring collisions would overlap.
        let show_weight = weighted && is_current && !testing;
        if show_weight {
            // Toward the ray's inside near its end, clear of the plot's edge and of `L`, and
            // of the ring around the current event (about 13 points).
            let right = point[0] > 0.75 * setup.length();
            labels.push(PlotLabel {
                at: point,
                offset: egui::vec2(if right { -14.0 } else { 14.0 }, -6.0),
                // A light method's sample at y adds its score; before it, its weight w is the
                // caption's.
                text: if event.kind == EventKind::LightSample {
                    format!("score {}", nullscope_core::describe::number(event.estimate))
                } else {
                    format!("w={}", nullscope_core::describe::number(event.weight))
                },
                color: Color32::from_gray(50),
                anchor: if right {
                    egui::Align2::RIGHT_BOTTOM
                } else {
                    egui::Align2::LEFT_BOTTOM
                },
            });
        }
    }
    // A replayed walk's events that the scene contradicts: a red cross on each, once shown, over
    // its marker.
    if let Some(flags) = animation.flags() {
        let crossed: Vec<[f64; 2]> = visible
            .iter()
            .zip(flags)
            .enumerate()
            .filter(|&(index, (_, flag))| flag.is_some() && !(index + 1 == count && testing))
            .map(|(_, (event, _))| position(event))
            .collect();
        plot_ui.points(
            Points::new("contradicted by the scene", crossed)
                .shape(MarkerShape::Cross)
                .radius(look.marker(10.0))
                .color(palette::WARNING),
        );
    }
    labels
}

/// A label of the plot, painted over it after the plot (on a patch of the background, so that
/// no curve crosses it): at `at` in plot coordinates, moved by `offset` screen points.
pub(super) struct PlotLabel {
    /// Where, in plot coordinates.
    pub(super) at: [f64; 2],
    /// How far from there, in screen points.
    pub(super) offset: egui::Vec2,
    /// What it says.
    pub(super) text: String,
    /// Its colour.
    pub(super) color: Color32,
    /// How it hangs from its place.
    pub(super) anchor: egui::Align2,
}

/// Paints `labels` over the plot whose frame is `frame` and whose transform is `transform`,
/// each on a patch of the window's background, none over another.
pub(super) fn plot_labels_ui(
    ui: &egui::Ui,
    frame: egui::Rect,
    transform: &egui_plot::PlotTransform,
    labels: &[PlotLabel],
    curves: &[Vec<[f64; 2]>],
    markers: &[([f64; 2], f32)],
) {
    let painter = ui.painter_at(frame);
    // Opaque: a curve under a label (a spike through the zoom note) must not strike it out.
    let backdrop = ui.visuals().extreme_bg_color;
    let on_screen = curves
        .iter()
        .map(|curve| {
            curve
                .iter()
                .map(|point| transform.position_from_point(&PlotPoint::new(point[0], point[1])))
                .collect()
        })
        .collect();
    let mut placed = super::labels::Labels::new(&painter, frame)
        .with_backdrop(backdrop)
        .avoiding(on_screen);
    // The markers (each with its radius, in points) stay uncovered: a label moves off them.
    for (at, radius) in markers {
        let centre = transform.position_from_point(&PlotPoint::new(at[0], at[1]));
        placed.reserve(egui::Rect::from_center_size(
            centre,
            egui::Vec2::splat(2.0 * radius),
        ));
    }
    for label in labels {
        let pos = transform.position_from_point(&PlotPoint::new(label.at[0], label.at[1]));
        placed.paint(
            pos + label.offset,
            label.anchor,
            &label.text,
            egui::FontId::proportional(14.0),
            label.color,
        );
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
pub(super) struct EventStyle {
    /// The marker.
    pub(super) shape: MarkerShape,
    /// Its radius, in points.
    pub(super) radius: f32,
    /// Filled (an outcome) or hollow (the walk goes on).
    pub(super) filled: bool,
}

/// Where an event is drawn in the rejection picture of a ray of `length` whose plot reaches
/// `top`: at `(t, u·μ̄(t))`, or on `μt` where no number decided; an escape at `L`, just above 0.
pub(super) fn event_position(event: &Event, length: f64, top: f64) -> [f64; 2] {
    match event.kind {
        EventKind::Escape => [length, 0.04 * top],
        _ => [
            event.t,
            event.height.or(event.sigma_t).unwrap_or(0.0).max(0.0),
        ],
    }
}

/// The marker of an event of role `kind`.
pub(super) fn event_style(kind: EventKind) -> EventStyle {
    let (shape, radius, filled) = match kind {
        EventKind::Null => (MarkerShape::Circle, 5.0, false),
        EventKind::Absorption => (MarkerShape::Square, 8.0, true),
        EventKind::Scattering => (MarkerShape::Diamond, 8.0, true),
        EventKind::Escape => (MarkerShape::Right, 10.0, true),
        // Small: the marks of short steps stay apart rather than join into a line over μt.
        EventKind::Step => (MarkerShape::Plus, 5.0, false),
        EventKind::ControlSample => (MarkerShape::Diamond, 8.0, true),
        // Hollow and larger: the winner's real collision, drawn at the same point, shows inside.
        EventKind::Candidate => (MarkerShape::Up, 11.0, false),
        EventKind::LightSample => (MarkerShape::Down, 11.0, true),
        EventKind::Evaluation => (MarkerShape::Circle, 5.0, true),
    };
    EventStyle {
        shape,
        radius,
        filled,
    }
}

/// The colour of a role, before an event's component tints it.
pub(super) fn role_color(kind: EventKind) -> Color32 {
    match kind {
        EventKind::Null | EventKind::Step | EventKind::Evaluation => palette::NULL,
        EventKind::Absorption => palette::ABSORPTION,
        EventKind::Scattering => palette::SCATTERING,
        EventKind::Escape => palette::ESCAPE,
        EventKind::ControlSample => palette::CONTROL,
        EventKind::Candidate => palette::component(0),
        EventKind::LightSample => palette::LIGHT,
    }
}

/// The colour of an event: its role's, tinted by its component; the null collisions of a walk
/// that carries one channel, or is decided in one (hero-channel tracking), in that channel's.
pub(super) fn kind_color(event: &Event) -> Color32 {
    if let (EventKind::Null, Some(channel)) = (event.kind, event.channel) {
        return palette::channel(usize::from(channel)).gamma_multiply(0.8);
    }
    match (event.kind, event.component) {
        (EventKind::Null | EventKind::Step, Some(component)) => {
            palette::component(component as usize).gamma_multiply(0.7)
        }
        (EventKind::Candidate, Some(component)) => palette::component(component as usize),
        (kind, _) => role_color(kind),
    }
}
