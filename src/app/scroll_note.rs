#![forbid(unsafe_code)]
//! A scroll area that says, under it, when more of its content lies below, and that shows no row
//! cut in half at its bottom edge: a row that the edge would cut is hidden until it fits (the
//! note then says that more lies below), so that what shows reads as whole.

/// The height of the note's row, in points.
const NOTE_HEIGHT: f32 = 16.0;

/// The tallest widget that counts as a row, in rows of the interaction size: a taller one (a
/// plot, a group of rows) is covered only where its texts' rows are cut.
const ROW_SIZES: f32 = 2.5;

/// `scroll` in `room` points of height: the area in all but a row, then the row, which says
/// "more below: scroll" while content lies under the area's bottom edge. What the bottom edge
/// cuts in half is covered in the background's colour. Returns what `add_contents` returns.
pub fn scroll_with_note_ui<R>(
    ui: &mut egui::Ui,
    scroll: egui::ScrollArea,
    room: f32,
    add_contents: impl FnOnce(&mut egui::Ui) -> R,
) -> R {
    let layer = ui.layer_id();
    let first_shape = ui
        .ctx()
        .graphics(|graphics| graphics.get(layer).map_or(0, |list| list.next_idx().0));
    // The note's row and the spacing above it fit in `room` with the area.
    let note_room = NOTE_HEIGHT + ui.spacing().item_spacing.y;
    // Never taller than that: egui's least scrolled height (64 points) would push the note
    // past `room` in a short panel.
    let height = (room - note_room).max(NOTE_HEIGHT);
    let output = scroll
        .min_scrolled_height(height.min(64.0))
        .max_height(height)
        .show(ui, add_contents);
    let hidden_below =
        output.content_size.y - output.state.clamped_offset().y - output.inner_rect.height();
    if hidden_below > 1.0 {
        cover_cut_row(ui, output.inner_rect, first_shape);
    }
    let (rect, _) = ui.allocate_exact_size(
        egui::vec2(ui.available_width(), NOTE_HEIGHT),
        egui::Sense::hover(),
    );
    if hidden_below > 1.0 {
        ui.put(
            rect,
            egui::Label::new(
                egui::RichText::new("more below: scroll, or drag the bar")
                    .small()
                    .weak(),
            ),
        );
    }
    output.inner
}

/// Covers, in the background's colour, what the bottom edge of the scroll area at `inner` cuts
/// in half: the rows of text painted since shape `first_shape` of the layer (a wrapped paragraph
/// keeps its whole rows), and the widgets of a row's height (a button keeps no sliver of its
/// frame).
fn cover_cut_row(ui: &egui::Ui, inner: egui::Rect, first_shape: usize) {
    let edge = inner.bottom();
    // What shows in the area, by rows: each row of text, and each widget of a row's height.
    let inside = |rect: &egui::Rect| {
        rect.top() > inner.top() + 0.5
            && rect.top() < edge - 0.5
            && rect.right() > inner.left()
            && rect.left() < inner.right()
    };
    let mut rows: Vec<egui::Rect> = Vec::new();
    let layer = ui.layer_id();
    ui.ctx().graphics(|graphics| {
        let Some(list) = graphics.get(layer) else {
            return;
        };
        for clipped in list.all_entries().skip(first_shape) {
            text_rows(&clipped.shape, &mut |row| {
                if inside(&row) {
                    rows.push(row);
                }
            });
        }
    });
    let tallest_row = ROW_SIZES * ui.spacing().interact_size.y;
    ui.ctx().viewport(|viewport| {
        rows.extend(
            viewport
                .this_pass
                .widgets
                .get_layer(layer)
                .map(|widget| widget.rect)
                .filter(|rect| rect.height() <= tallest_row && inside(rect)),
        );
    });
    // Each row that the edge cuts, covered from its top to the edge over its own width: a
    // column beside it, whose rows lie at other heights, keeps its rows whole.
    let covers: Vec<egui::Rect> = rows
        .iter()
        .filter(|row| row.bottom() > edge + 0.5)
        .map(|row| egui::Rect::from_min_max(row.min, egui::pos2(row.right() + 1.0, edge)))
        .collect();
    // A panel is drawn on the background layer, a window above it.
    let fill = if layer.order == egui::Order::Background {
        ui.visuals().panel_fill
    } else {
        ui.visuals().window_fill
    };
    let painter = ui.painter().with_clip_rect(inner);
    for cover in &covers {
        painter.rect_filled(*cover, 0.0, fill);
    }
}

/// Calls `row` with the rectangle, on screen, of each row of text in `shape`.
fn text_rows(shape: &egui::Shape, row: &mut impl FnMut(egui::Rect)) {
    match shape {
        egui::Shape::Vec(shapes) => {
            for shape in shapes {
                text_rows(shape, row);
            }
        }
        egui::Shape::Text(text) if text.angle == 0.0 => {
            for placed in &text.galley.rows {
                row(placed.rect().translate(text.pos.to_vec2()));
            }
        }
        _ => {}
    }
}
