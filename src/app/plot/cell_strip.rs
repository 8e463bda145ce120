#![forbid(unsafe_code)]
//! The cell strip under the plot, for a majorant of several cells (a renderer's grid above all):
//! each cell drawn on the plot's own `t` axis, green as deep as its local efficiency `∫μt/∫μ̄`
//! (white at 0, full green at 1: tight), red where it fails to bound (a few points wide however
//! thin the cell), with the deficit written in it; a key beside the strip gives its colours from
//! 0 to 1; hovering a cell gives its figures, its share of the tentative collisions of a crossing
//! among them.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use egui_plot::PlotTransform;
use nullscope_core::cells::CellFigure;

use crate::app::palette;

/// The strip's height, in points.
pub(super) const HEIGHT: f32 = 24.0;

/// The least width, in points, of a cell that does not bound: a sliver of a cell (a renderer's
/// grid crossed near a corner) where μt rises above the majorant stays in sight and under the
/// pointer, however thin it is on the `t` axis.
const LEAST_NOT_BOUNDING_WIDTH: f32 = 5.0;

/// The colour key's width at most, in points, in the room beside the strip's right end (under
/// the gauge).
const KEY_WIDTH: f32 = 84.0;

/// The least room beside the strip that takes the key, in points.
const LEAST_KEY_WIDTH: f32 = 40.0;

/// The colour of a cell that does not bound.
const NOT_BOUNDING: Color32 = Color32::from_rgb(215, 60, 60);

/// The colour of a local tightness: white at 0 (every tentative collision null) to full green
/// at 1 (every one real).
fn tightness_color(tightness: f64) -> Color32 {
    let tightness = tightness.clamp(0.0, 1.0) as f32;
    let white = Color32::from_rgb(250, 250, 250);
    let green = palette::ESCAPE;
    let mix = |a: u8, b: u8| (f32::from(a) + (f32::from(b) - f32::from(a)) * tightness) as u8;
    Color32::from_rgb(
        mix(white.r(), green.r()),
        mix(white.g(), green.g()),
        mix(white.b(), green.b()),
    )
}

/// The colour of a cell: white to green with its efficiency, red where it does not bound.
fn cell_color(cell: &CellFigure) -> Color32 {
    if cell.deficit > 0.0 {
        NOT_BOUNDING
    } else {
        tightness_color(cell.efficiency.unwrap_or(0.0))
    }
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

/// Where a cell is drawn on the strip `inner`: its stretch of `t`, or, for a cell that does not
/// bound, at least [`LEAST_NOT_BOUNDING_WIDTH`] about its middle.
fn cell_rect_on_strip(cell: &CellFigure, inner: Rect, x_of: impl Fn(f64) -> f32) -> Rect {
    let rect = Rect::from_x_y_ranges(x_of(cell.t_min)..=x_of(cell.t_max), inner.y_range());
    if cell.deficit > 0.0 && rect.width() < LEAST_NOT_BOUNDING_WIDTH {
        let half = 0.5 * LEAST_NOT_BOUNDING_WIDTH;
        // Inside the strip where it can be (min and max rather than a clamp, which would panic
        // on a strip narrower than the least width).
        let middle = rect
            .center()
            .x
            .min(inner.right() - half)
            .max(inner.left() + half);
        Rect::from_x_y_ranges(middle - half..=middle + half, inner.y_range())
    } else {
        rect
    }
}

/// Draws the strip, as wide as the plot whose transform is `screen_from_plot`, and the key of
/// its colours in the room the row has beside it.
pub(super) fn cell_strip_ui(
    ui: &mut egui::Ui,
    cells: &[CellFigure],
    screen_from_plot: &PlotTransform,
    width: f32,
) {
    // The row: the strip under the plot, and the room beside it under the gauge.
    let row_width = ui.available_width().max(width);
    let (rect, response) = ui.allocate_exact_size(Vec2::new(row_width, HEIGHT), Sense::hover());
    let painter = ui.painter_at(rect);
    let frame = screen_from_plot.frame();
    let inner = Rect::from_x_y_ranges(frame.x_range(), rect.y_range().shrink(2.0));
    // The cells clipped to the plot's own `t` range: never over the label or the key.
    let cell_painter = painter.with_clip_rect(inner.intersect(rect));
    let x_of = |t: f64| screen_from_plot.position_from_point_x(t);
    let font = egui::FontId::proportional(11.0);
    let mut hovered = None;
    let pointer = response.hover_pos();
    // The cells that bound first, then those that do not over them: a widened sliver of red
    // stays whole on top of its neighbours, and the pointer finds it first.
    let order = (0..cells.len())
        .filter(|&index| cells[index].deficit <= 0.0)
        .chain((0..cells.len()).filter(|&index| cells[index].deficit > 0.0));
    for index in order {
        let cell = &cells[index];
        let cell_rect = cell_rect_on_strip(cell, inner, x_of);
        cell_painter.rect_filled(cell_rect, 0.0, cell_color(cell));
        if cell_rect.width() > 3.0 {
            cell_painter.line_segment(
                [cell_rect.left_top(), cell_rect.left_bottom()],
                Stroke::new(0.5, Color32::from_gray(150)),
            );
        }
        // What of it shows on the strip: its text stays inside.
        let shown = cell_rect.intersect(inner);
        // Its efficiency (or how far μt rises above the majorant) and its share of the lookups,
        // in the longest form that fits the cell: every cell that has room for a share shows it,
        // so that the shares shown add up.
        let share = 100.0 * cell.share;
        let (texts, color) = if cell.deficit > 0.0 {
            let deficit = cell.deficit;
            (
                vec![
                    format!("μt above μmaj by up to {deficit:.3} · {share:.0}% of lookups"),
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
                <= shown.width()
        });
        if let Some(text) = text {
            painter.text(
                shown.center(),
                egui::Align2::CENTER_CENTER,
                text,
                font.clone(),
                color,
            );
        }
        // The last drawn under the pointer: a cell that does not bound before its neighbours.
        if pointer.is_some_and(|at| shown.contains(at)) {
            hovered = Some((index, shown));
        }
    }
    painter.rect_stroke(
        inner,
        0.0,
        Stroke::new(1.0, Color32::from_gray(160)),
        egui::StrokeKind::Inside,
    );
    // What the strip is, in the axis margin on its left: the cells, and what their colour is,
    // in the longest form the margin holds.
    let label_font = egui::FontId::proportional(10.0);
    let label_color = Color32::from_gray(60);
    let margin = inner.left() - 6.0 - rect.left();
    let label = [
        "cell colour:\ntightness",
        "colour:\ntightness",
        "cells:\ntightness",
    ]
    .into_iter()
    .find(|text| {
        painter
            .layout_no_wrap((*text).to_owned(), label_font.clone(), label_color)
            .size()
            .x
            <= margin
    })
    .unwrap_or("cells:\ntightness");
    painter.text(
        Pos2::new(inner.left() - 6.0, inner.center().y),
        egui::Align2::RIGHT_CENTER,
        label,
        label_font,
        label_color,
    );
    // The key of the colours beside the strip's right end, where the gauge above leaves room.
    let key_left = rect.left() + width + ui.spacing().item_spacing.x;
    let key_width = (rect.right() - 2.0 - key_left).min(KEY_WIDTH);
    if key_width >= LEAST_KEY_WIDTH {
        let key = Rect::from_x_y_ranges(key_left..=key_left + key_width, inner.y_range());
        colour_key_ui(&painter, key);
    }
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
    let label = "cell strip: each cell's local tightness ∫μt/∫μmaj, its colour from white (0: \
                 every tentative collision null, work wasted) to full green (1: every one real), \
                 as the key at its right shows, and its share of the lookups of a crossing; red \
                 where the majorant does not bound (however thin the cell, drawn wide enough to \
                 see), with its deficit −(max μt − μmaj)";
    response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Label, true, "cell strip")
    });
    if hovered.is_none() {
        response.on_hover_text(label);
    }
}

/// Draws the key of the cells' colours in `key`: their gradient from tightness 0 (white) at the
/// left to 1 (full green) at the right, with 0 and 1 at its ends and, where it has room, what
/// the colour is between them.
fn colour_key_ui(painter: &egui::Painter, key: Rect) {
    let bar = key.shrink2(Vec2::new(0.0, 1.0));
    let steps: u16 = 24;
    for k in 0..steps {
        let x0 = bar.left() + bar.width() * k as f32 / steps as f32;
        let x1 = bar.left() + bar.width() * (k + 1) as f32 / steps as f32;
        painter.rect_filled(
            Rect::from_x_y_ranges(x0..=x1, bar.y_range()),
            0.0,
            tightness_color(f64::from(k) / f64::from(steps - 1)),
        );
    }
    painter.rect_stroke(
        bar,
        0.0,
        Stroke::new(1.0, Color32::from_gray(160)),
        egui::StrokeKind::Inside,
    );
    let font = egui::FontId::proportional(11.0);
    let dark = Color32::from_gray(40);
    let zero = painter.layout_no_wrap("0".to_owned(), font.clone(), dark);
    let one = painter.layout_no_wrap("1".to_owned(), font.clone(), Color32::WHITE);
    let (zero_width, one_width) = (zero.size().x, one.size().x);
    let y = bar.center().y;
    painter.galley(
        Pos2::new(bar.left() + 4.0, y - 0.5 * zero.size().y),
        zero,
        dark,
    );
    painter.galley(
        Pos2::new(bar.right() - 4.0 - one_width, y - 0.5 * one.size().y),
        one,
        Color32::WHITE,
    );
    // The name of what the colour is, in the middle (a mid green, under dark text), where it
    // clears both ends.
    let name = painter.layout_no_wrap(
        "tightness".to_owned(),
        egui::FontId::proportional(10.0),
        dark,
    );
    if name.size().x + zero_width + one_width + 4.0 * 4.0 <= bar.width() {
        painter.galley(bar.center() - 0.5 * name.size(), name, dark);
    }
}
