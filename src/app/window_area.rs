#![forbid(unsafe_code)]
//! Where the app's windows (compare, sweep, A/B, glossary) may lie: the screen under the
//! toolbar, so that a window never covers the toolbar's buttons.

/// The key under which the frame's window area is kept in egui's memory.
fn key() -> egui::Id {
    egui::Id::unique("nullscope window area")
}

/// Keeps `area` as this frame's window area.
pub fn set(ctx: &egui::Context, area: egui::Rect) {
    ctx.data_mut(|data| data.insert_temp(key(), area));
}

/// This frame's window area: under the toolbar, or the whole screen before one was drawn.
pub fn get(ctx: &egui::Context) -> egui::Rect {
    ctx.data(|data| data.get_temp(key()))
        .unwrap_or_else(|| ctx.content_rect())
}
