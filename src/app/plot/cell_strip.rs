#![forbid(unsafe_code)]
//! The cell strip under the plot, for a majorant of several cells (a renderer's grid above all):
//! each cell drawn on the plot's own `t` axis, green as deep as its local efficiency `∫μt/∫μ̄`
//! (full green is tight), red where it fails to bound, with the deficit written in it; hovering a
//! cell gives its figures, its share of the tentative collisions of a crossing among them.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use egui_plot::PlotTransform;
use nullscope_core::cells::CellFigure;

use crate::app::palette;

/// The strip's height, in points.
pub(super) const HEIGHT: f32 = 24.0;

/// The colour of a cell: white to green with its efficiency, red where it does not bound.
fn cell_color(cell: &CellFigure) -> Color32 {
    if cell.deficit > 0.0 {
        return Color32::from_rgb(215, 60, 60);
    }
    let efficiency = cell.efficiency.unwrap_or(0.0).clamp(0.0, 1.0) as f32;
    let white = Color32::from_rgb(250, 250, 250);
    let green = palette::ESCAPE;
    let mix = |a: u8, b: u8| (f32::from(a) + (f32::from(b) - f32::from(a)) * efficiency) as u8;
    Color32::from_rgb(
        mix(white.r(), green.r()),
        mix(white.g(), green.g()),
        mix(white.b(), green.b()),
    )
}

/// One cell's figures, as its hover text says them.
pub fn cell_text(index: usize, cell: &CellFigure) -> String {
    let efficiency = cell
        .efficiency
        .map_or("none (μmaj = 0)".to_owned(), |e| format!("{e:.3}"));
    let bound = if cell.deficit > 0.0 {
        format!(
            "does NOT bound: μt exceeds μmaj by up to {:.4}",
            cell.deficit
        )
    } else {
        "bounds μt".to_owned()
    };
    format!(
        "cell {index}: t in [{:.4}, {:.4}), μmaj = {:.4}\nlocal tightness ∫μt/∫μmaj = {efficiency}\n\
         share of a crossing's tentative collisions: {:.1}%\n{bound}",
        cell.t_min,
        cell.t_max,
        cell.sigma_maj,
        100.0 * cell.share
    )
}

/// Draws the strip, as wide as the plot whose transform is `screen_from_plot`.
pub(super) fn cell_strip_ui(
    ui: &mut egui::Ui,
    cells: &[CellFigure],
    screen_from_plot: &PlotTransform,
    width: f32,
) {
    let (rect, response) = ui.allocate_exact_size(Vec2::new(width, HEIGHT), Sense::hover());
    let painter = ui.painter_at(rect);
    let frame = screen_from_plot.frame();
    let inner = Rect::from_x_y_ranges(frame.x_range(), rect.y_range().shrink(2.0));
    let x_of = |t: f64| screen_from_plot.position_from_point_x(t);
    let font = egui::FontId::proportional(11.0);
    let mut hovered = None;
    let pointer = response.hover_pos();
    for (index, cell) in cells.iter().enumerate() {
        let cell_rect = Rect::from_x_y_ranges(x_of(cell.t_min)..=x_of(cell.t_max), inner.y_range());
        painter.rect_filled(cell_rect, 0.0, cell_color(cell));
        if cell_rect.width() > 3.0 {
            painter.line_segment(
                [cell_rect.left_top(), cell_rect.left_bottom()],
                Stroke::new(0.5, Color32::from_gray(150)),
            );
        }
        // Its efficiency (or how far μt rises above the majorant) and its share of the lookups,
        // in the longest form that fits the cell: every cell that has room for a share shows it,
        // so that the shares shown add up.
        let share = 100.0 * cell.share;
        let (texts, color) = if cell.deficit > 0.0 {
            let deficit = cell.deficit;
            (
                vec![
                    format!("μt above μmaj by {deficit:.3} per length · {share:.0}% of lookups"),
                    format!("μt > μmaj by {deficit:.3} · {share:.0}% of lookups"),
                    format!("μt > μmaj · {share:.0}% of lookups"),
                    format!("μt > μmaj · {share:.0}%"),
                    "μt > μmaj".to_owned(),
                ],
                Color32::WHITE,
            )
        } else if let Some(efficiency) = cell.efficiency {
            (
                vec![
                    format!("tightness {efficiency:.2} · {share:.0}% of lookups"),
                    format!("{efficiency:.2} · {share:.0}% of lookups"),
                    format!("{efficiency:.2} · {share:.0}%"),
                    format!("{efficiency:.2}"),
                ],
                if efficiency > 0.55 {
                    Color32::WHITE
                } else {
                    Color32::from_gray(40)
                },
            )
        } else {
            (Vec::new(), Color32::WHITE)
        };
        let text = texts.into_iter().find(|text| {
            painter
                .layout_no_wrap(text.clone(), font.clone(), color)
                .size()
                .x
                + 8.0
                <= cell_rect.width()
        });
        if let Some(text) = text {
            painter.text(
                cell_rect.center(),
                egui::Align2::CENTER_CENTER,
                text,
                font.clone(),
                color,
            );
        }
        if pointer.is_some_and(|at| cell_rect.contains(at)) {
            hovered = Some((index, cell_rect));
        }
    }
    painter.rect_stroke(
        inner,
        0.0,
        Stroke::new(1.0, Color32::from_gray(160)),
        egui::StrokeKind::Inside,
    );
    // What the strip is, in the axis margin on its left: the cells, and what their figures are.
    painter.text(
        Pos2::new(inner.left() - 6.0, inner.center().y),
        egui::Align2::RIGHT_CENTER,
        "cells:\ntightness",
        egui::FontId::proportional(10.0),
        Color32::from_gray(60),
    );
    if let Some((index, cell_rect)) = hovered {
        painter.rect_stroke(
            cell_rect,
            0.0,
            Stroke::new(2.0, palette::TESTING),
            egui::StrokeKind::Inside,
        );
        response
            .clone()
            .on_hover_text(cell_text(index, &cells[index]));
    }
    let label = "cell strip: each cell's local tightness ∫μt/∫μmaj (green is tight, white \
                 wasteful) and its share of the lookups of a crossing, red where the \
                 majorant does not bound, with its deficit −(max μt − μmaj)";
    response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Label, true, "cell strip")
    });
    if hovered.is_none() {
        response.on_hover_text(label);
    }
}
