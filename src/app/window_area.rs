#![forbid(unsafe_code)]
//! Where the app's windows (compare, sweep, A/B, glossary) may lie: the screen between the
//! toolbar and the status bar, so that a window never covers their texts.

/// The key under which the frame's window area is kept in egui's memory.
fn key() -> egui::Id {
    egui::Id::unique("nullscope window area")
}

/// The key under which the status bar's top, as the last frame laid it out, is kept.
fn status_key() -> egui::Id {
    egui::Id::unique("nullscope status bar top")
}

/// Keeps `area` as this frame's window area, above the status bar of the last frame.
pub fn set(ctx: &egui::Context, mut area: egui::Rect) {
    if let Some(top) = ctx.data(|data| data.get_temp::<f32>(status_key())) {
        area.max.y = area.max.y.min(top).max(area.min.y + 100.0);
    }
    ctx.data_mut(|data| data.insert_temp(key(), area));
}

/// Keeps the status bar's top, for the next frame's window area.
pub fn set_status_top(ctx: &egui::Context, top: f32) {
    ctx.data_mut(|data| data.insert_temp(status_key(), top));
}

/// This frame's window area: under the toolbar, or the whole screen before one was drawn.
pub fn get(ctx: &egui::Context) -> egui::Rect {
    ctx.data(|data| data.get_temp(key()))
        .unwrap_or_else(|| ctx.content_rect())
}
