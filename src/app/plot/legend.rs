#![forbid(unsafe_code)]
//! The legend of the plot, laid out by hand on wrapped rows above it.

use egui::{Color32, Pos2, Sense, Stroke, Vec2};
use egui_plot::MarkerShape;

use super::scene_layer::channel_curve_name;
use super::walk_layer::{event_style, role_color};
use crate::app::glossary::{Term, explain_rect};
use crate::app::model::Model;
use crate::app::palette::{self, MAJ};
use nullscope_core::Setup;

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Glyph {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// A shaded band.
    Band,
    /// A histogram's bar, as egui_plot draws one of `color`: a pale fill inside a line of it.
    Bar,
    /// A filled marker.
    Filled(MarkerShape),
    /// A hollow marker.
    Hollow(MarkerShape),
}

/// The legend of the plot, on one wrapped row above it: the curves, then every kind of event the
/// method can record (shown before the first one appears, so that a student knows what to expect).
///
/// With `rows`, it takes exactly that many rows (the rows it had when a drag began: an entry that
/// the drag adds waits for the release, so that the plot never moves under the pointer); it
/// returns how many it took.
pub(super) fn legend_ui(
    ui: &mut egui::Ui,
    model: &Model,
    setup: &Setup,
    points_drawn: bool,
    rows: Option<usize>,
) -> usize {
    let info = model.method.info();
    let components = model.doc().file().extinction.len();
    let mut entries: Vec<(String, Color32, Glyph, Term)> = Vec::new();
    if setup.is_chromatic() {
        for channel in 0..3 {
            entries.push((
                channel_curve_name(channel),
                palette::channel(channel),
                Glyph::Line,
                Term::SigmaT,
            ));
        }
    } else {
        entries.push((
            if components > 1 && !setup.is_chromatic() {
                // The sum written out: it names each component's symbol.
                let terms = (0..components)
                    .map(|index| format!("μt,{index}"))
                    .collect::<Vec<_>>()
                    .join(" + ");
                format!("μt = {terms}: extinction, the sum of the {components} dashed components")
            } else {
                "μt: extinction".to_owned()
            },
            palette::SIGMA_T,
            Glyph::Line,
            Term::SigmaT,
        ));
    }
    if components > 1 && !setup.is_chromatic() {
        for index in 0..components {
            entries.push((
                format!(
                    "μt,{index}: component {index}, {}",
                    component_kind(&model.doc().file().extinction[index])
                ),
                palette::component(index),
                Glyph::Dashed,
                Term::Component,
            ));
        }
    }
    let own_majorants = super::scene_layer::component_majorants(model).len();
    for index in 0..own_majorants {
        entries.push((
            super::scene_layer::component_majorant_name(index),
            palette::component(index),
            Glyph::Line,
            Term::Majorant,
        ));
    }
    // Through a chromatic medium the one majorant bounds every channel's μt; where it does not
    // bound, the legend does not say that it does.
    let bounded = if setup.is_chromatic() {
        "μt,r, μt,g and μt,b"
    } else {
        "μt"
    };
    let bounds = if setup.diagnostics().bound.violations.is_empty() {
        "a bound above"
    } else {
        "meant as a bound above"
    };
    // A method that walks no majorant of the scene's is drawn without it (see the scene layer).
    if info.uses_majorant {
        entries.push((
            if setup.majorant.values().len() > 1 {
                format!(
                    "{MAJ}: majorant, {bounds} {bounded}, one constant per cell (a stretch of t)"
                )
            } else {
                format!("{MAJ}: majorant, {bounds} {bounded}")
            },
            palette::MAJORANT,
            Glyph::Line,
            Term::Majorant,
        ));
    }
    if info.uses_control {
        entries.push((
            if model.method == nullscope_core::Method::UnbiasedRayMarching {
                // The comb's size, as the method chose it on this scene.
                let note = model
                    .analysis()
                    .prepared
                    .as_ref()
                    .and_then(|prepared| prepared.prepared_note())
                    .and_then(|note| note.split(';').next().map(str::to_owned));
                match note {
                    Some(note) => format!("μc: control, whose depth ∫μc sets the comb: {note}"),
                    None => "μc: control (its depth ∫μc sets M, the points per comb)".to_owned(),
                }
            } else {
                // Its level where it is one (the lesson's), which tells it from a component's.
                let values = setup.control.values();
                match values.first() {
                    Some(&first) if values.iter().all(|&value| value == first) => format!(
                        "μc = {}: control, the part of μt handled exactly (not a component)",
                        nullscope_core::describe::number(first)
                    ),
                    _ => "μc: control, the part of μt handled exactly".to_owned(),
                }
            },
            palette::CONTROL,
            Glyph::Dashed,
            Term::Control,
        ));
    }
    if info.uses_majorant && !setup.diagnostics().bound.violations.is_empty() {
        entries.push((
            format!("{MAJ} < μt: not bounding"),
            palette::NOT_BOUNDING,
            Glyph::Band,
            Term::Majorant,
        ));
    }
    // "Tested" only where the method tests its collisions.
    let tests = info.uses_majorant && info.events.iter().any(|spec| spec.kind.is_real());
    entries.push((
        if tests {
            "the current event (ringed; filled pale while tested)".to_owned()
        } else {
            "the current event (ringed)".to_owned()
        },
        palette::TESTING,
        Glyph::Hollow(MarkerShape::Circle),
        Term::Tentative,
    ));
    // Every kind of event the method records, in its own words.
    for spec in info.events {
        let glyph = event_glyph(spec.kind);
        // Walked once per channel (or decided in one, for hero-channel tracking), a null
        // collision takes its channel's colour.
        let by_channel = !model.method.is_spectral()
            || model
                .animation
                .visible()
                .iter()
                .any(|event| event.channel.is_some());
        let label =
            if spec.kind == nullscope_core::EventKind::Null && setup.is_chromatic() && by_channel {
                format!("{} (in its channel's colour)", palette::display(spec.label))
            } else if spec.kind == nullscope_core::EventKind::Null && tests {
                // What it does, and where the plot puts it: at the height drawn, not on μt.
                format!(
                    "{} (flies\u{a0}on); null and real at height {}, u in [0,\u{a0}1)",
                    palette::display(spec.label),
                    // Decomposition's residual majorant written out, as the caption writes it.
                    palette::display(info.decision.height).replace("μmaj,r", "(μmaj − μc)")
                )
            } else if spec.kind == nullscope_core::EventKind::Null
                && info.uses_majorant
                && spec.label == "tentative collision"
            {
                format!(
                    "{}, spaced at rate μmaj, drawn on μt",
                    palette::display(spec.label)
                )
            } else if spec.kind.is_real()
                && !tests
                && !info
                    .events
                    .iter()
                    .any(|spec| spec.kind == nullscope_core::EventKind::Candidate)
            {
                // No height decided it: the plot puts it on μt.
                format!("{} (drawn on μt)", palette::display(spec.label))
            } else {
                palette::display(spec.label)
            };
        entries.push((label, role_color(spec.kind), glyph, event_term(spec.kind)));
    }
    if info.flies() {
        entries.push((
            "the photon".to_owned(),
            Color32::BLACK,
            Glyph::Filled(MarkerShape::Up),
            Term::Photon,
        ));
    }
    // The handles: the points of the selected component of μt (where it is a polyline), and a
    // square on each cell of the majorant.
    if points_drawn {
        entries.push((
            if components > 1 {
                format!("point of μt,{} to drag", model.active_component)
            } else {
                "point of μt to drag".to_owned()
            },
            if components > 1 {
                palette::component(model.active_component)
            } else {
                palette::SIGMA_T
            },
            Glyph::Filled(MarkerShape::Circle),
            Term::Handle,
        ));
    }
    if info.uses_majorant {
        entries.push((
            format!("{MAJ} to drag"),
            palette::MAJORANT,
            Glyph::Filled(MarkerShape::Square),
            Term::Handle,
        ));
    }
    if model.animation.replay.is_some() {
        entries.push((
            "contradicted: the trace's event breaks the scene's μt, μmaj or test".to_owned(),
            palette::WARNING,
            Glyph::Filled(MarkerShape::Cross),
            Term::Contradicted,
        ));
    }
    // A method of one channel through a chromatic medium fades the channels walked before too.
    let by_channel = setup.is_chromatic() && !model.method.is_spectral();
    if model.show_past_walks {
        entries.push((
            if by_channel {
                "earlier walks and channels: the same markers, faded".to_owned()
            } else {
                "earlier animated walks: the same markers, faded".to_owned()
            },
            palette::NULL.gamma_multiply(0.45),
            Glyph::Hollow(MarkerShape::Circle),
            Term::EarlierWalks,
        ));
    }
    legend_rows_fixed_ui(
        ui,
        entries
            .into_iter()
            .map(|(label, color, glyph, term)| (label, color, glyph, Some(term)))
            .collect(),
        rows,
    )
}

/// A legend on wrapped rows, laid out by hand: each entry (its glyph, drawn as its item is: a line
/// for a line, a band for a band, the marker for a marker, and its label) stays whole, rows break
/// between entries, and an entry with a glossary term explains it on hover. Above or beside a
/// plot, it never covers the data.
pub(crate) fn legend_rows_ui(
    ui: &mut egui::Ui,
    entries: Vec<(String, Color32, Glyph, Option<Term>)>,
) {
    legend_rows_fixed_ui(ui, entries, None);
}

/// [`legend_rows_ui`] on exactly `fixed_rows` rows where given (rows left empty, or entries past
/// the last row left out); returns the rows taken.
pub(crate) fn legend_rows_fixed_ui(
    ui: &mut egui::Ui,
    entries: Vec<(String, Color32, Glyph, Option<Term>)>,
    fixed_rows: Option<usize>,
) -> usize {
    let font = egui::TextStyle::Small.resolve(ui.style());
    let text_color = ui.visuals().text_color();
    // Tight enough that a 1280-point window holds the legend of most methods in two rows.
    let glyph_width = 16.0;
    let gap = 10.0;
    let row_height = 17.0;
    let width = ui.available_width();
    let galleys: Vec<_> = entries
        .into_iter()
        .map(|(label, color, glyph, term)| {
            // An entry wider than the whole row wraps within it, rather than run past the edge.
            let galley = ui.painter().layout(
                label.clone(),
                font.clone(),
                text_color,
                (width - glyph_width - 3.0).max(40.0),
            );
            (galley, color, glyph, term, label)
        })
        .collect();
    let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut x = 0.0;
    for (index, (galley, ..)) in galleys.iter().enumerate() {
        let entry_width = glyph_width + 3.0 + galley.size().x;
        if x > 0.0 && x + entry_width > width {
            rows.push(Vec::new());
            x = 0.0;
        }
        if let Some(row) = rows.last_mut() {
            row.push(index);
        }
        x += entry_width + gap;
    }
    if let Some(fixed) = fixed_rows {
        rows.resize(fixed.max(1), Vec::new());
    }
    let taken = rows.len();
    for row in rows {
        let tallest = row
            .iter()
            // A wrapped entry makes its row taller; a row of one-line entries keeps its height.
            .filter(|&&index| galleys[index].0.rows.len() > 1)
            .map(|&index| galleys[index].0.size().y + 3.0)
            .fold(row_height, f32::max);
        let (rect, _) = ui.allocate_exact_size(Vec2::new(width, tallest), Sense::hover());
        let painter = ui.painter_at(rect);
        let mut x = rect.left();
        for index in row {
            let (galley, color, glyph, term, label) = &galleys[index];
            let glyph_rect = egui::Rect::from_min_size(
                Pos2::new(x, rect.center().y - 6.5),
                Vec2::new(glyph_width, 13.0),
            );
            glyph_ui(&painter, glyph_rect, *color, *glyph);
            let text_at = Pos2::new(
                glyph_rect.right() + 3.0,
                rect.center().y - 0.5 * galley.size().y,
            );
            painter.galley(text_at, galley.clone(), text_color);
            let entry = egui::Rect::from_min_max(
                Pos2::new(x, rect.top()),
                Pos2::new(text_at.x + galley.size().x, rect.bottom()),
            );
            if let Some(term) = term {
                explain_rect(ui, entry, label, *term);
            }
            x = text_at.x + galley.size().x + gap;
        }
    }
    taken
}

/// The legend's glyph of an event of role `kind`: its marker, filled or hollow.
pub(super) fn event_glyph(kind: nullscope_core::EventKind) -> Glyph {
    let style = event_style(kind);
    if style.filled {
        Glyph::Filled(style.shape)
    } else {
        Glyph::Hollow(style.shape)
    }
}

/// The glossary term of an event of role `kind`.
fn event_term(kind: nullscope_core::EventKind) -> Term {
    use nullscope_core::EventKind;
    match kind {
        EventKind::Null => Term::Null,
        EventKind::Absorption | EventKind::Scattering => Term::Real,
        EventKind::Escape => Term::Escape,
        EventKind::Step => Term::Step,
        EventKind::ControlSample => Term::ControlSample,
        EventKind::Candidate => Term::Component,
        EventKind::LightSample => Term::Tentative,
        EventKind::Evaluation => Term::Evaluation,
    }
}

/// One legend glyph in `rect`.
pub(super) fn glyph_ui(painter: &egui::Painter, rect: egui::Rect, color: Color32, glyph: Glyph) {
    let centre = rect.center();
    let left = Pos2::new(rect.left() + 1.0, centre.y);
    let right = Pos2::new(rect.right() - 1.0, centre.y);
    let radius = 5.0;
    match glyph {
        Glyph::Line => {
            painter.line_segment([left, right], Stroke::new(3.0, color));
        }
        Glyph::Dashed => {
            // Three short dashes: a glyph as narrow as the plot's dash would read as a solid line.
            painter.add(egui::Shape::dashed_line(
                &[left, right],
                Stroke::new(2.5, color),
                0.25 * (right.x - left.x),
                0.125 * (right.x - left.x),
            ));
        }
        Glyph::Bar => {
            let bar = rect.shrink(1.0);
            painter.rect_filled(bar, 0.0, color.linear_multiply(0.2));
            painter.rect_stroke(bar, 0.0, Stroke::new(1.0, color), egui::StrokeKind::Inside);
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
                MarkerShape::Down => vec![
                    centre + Vec2::new(-radius, -radius),
                    centre + Vec2::new(radius, -radius),
                    centre + Vec2::new(0.0, radius),
                ],
                MarkerShape::Asterisk => {
                    let stroke = Stroke::new(2.0, color);
                    for angle in [0.0f32, 60.0, 120.0] {
                        let (sin, cos) = angle.to_radians().sin_cos();
                        let arm = Vec2::new(cos, sin) * (radius + 1.0);
                        painter.line_segment([centre - arm, centre + arm], stroke);
                    }
                    return;
                }
                MarkerShape::Cross => {
                    let stroke = Stroke::new(2.5, color);
                    let arm = Vec2::splat(radius);
                    painter.line_segment([centre - arm, centre + arm], stroke);
                    let arm = Vec2::new(radius, -radius);
                    painter.line_segment([centre - arm, centre + arm], stroke);
                    return;
                }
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

/// What a component is, in a few words: which curve of the sum it is.
fn component_kind(spec: &nullscope_core::ComponentSpec) -> String {
    use nullscope_core::ComponentSpec;
    match spec {
        ComponentSpec::Homogeneous(value) => {
            format!("constant {}", nullscope_core::describe::number(*value))
        }
        // Linear pieces that are all flat (jumps between them, as a step) read as steps.
        ComponentSpec::PiecewiseLinear(points)
            if points
                .windows(2)
                .all(|pair| pair[0][0] == pair[1][0] || pair[0][1] == pair[1][1]) =>
        {
            "piecewise constant".to_owned()
        }
        ComponentSpec::PiecewiseLinear(_) => "piecewise linear".to_owned(),
        // A long one in words: the legend is no place for it.
        ComponentSpec::Expression(text) if text.chars().count() <= 24 => text.clone(),
        ComponentSpec::Expression(_) => "an expression in t".to_owned(),
        ComponentSpec::HomogeneousRgb(_) => "constant per channel".to_owned(),
        ComponentSpec::PiecewiseLinearRgb(_) => "piecewise linear".to_owned(),
        ComponentSpec::ExpressionRgb(_) => "an expression per channel".to_owned(),
        ComponentSpec::PiecewiseCubic(_) | ComponentSpec::PiecewiseCubicRgb(_) => {
            "trilinear grid along the ray".to_owned()
        }
    }
}
