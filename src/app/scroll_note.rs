#![forbid(unsafe_code)]
//! A scroll area that says, under it, when more of its content lies below: a row that its bottom
//! edge cuts then reads as the top of more, not as a clipped widget.

/// The height of the note's row, in points.
const NOTE_HEIGHT: f32 = 16.0;

/// `scroll` in `room` points of height: the area in all but a row, then the row, which says
/// "more below: scroll" while content lies under the area's bottom edge. Returns what
/// `add_contents` returns.
pub fn scroll_with_note_ui<R>(
    ui: &mut egui::Ui,
    scroll: egui::ScrollArea,
    room: f32,
    add_contents: impl FnOnce(&mut egui::Ui) -> R,
) -> R {
    let output = scroll
        .max_height((room - NOTE_HEIGHT).max(NOTE_HEIGHT))
        .show(ui, add_contents);
    let hidden_below =
        output.content_size.y - output.state.clamped_offset().y - output.inner_rect.height();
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
