#![forbid(unsafe_code)]
//! Labels painted so that none lies over another: the one place that knows the rectangles
//! already taken in a region, moves a label along its side to the nearest free place, and drops
//! it rather than draw it over another or past the region's edge.

use egui::{Align2, Color32, FontId, Pos2, Rect, Vec2};

/// The labels of one region (a gauge, a strip), painted through `painter`.
pub struct Labels<'a> {
    painter: &'a egui::Painter,
    bounds: Rect,
    taken: Vec<Rect>,
    backdrop: Option<Color32>,
    /// Curves (screen polylines) a label keeps off where a free place nearby allows.
    curves: Vec<Vec<Pos2>>,
}

/// How far apart two labels stay, in points.
const GAP: f32 = 1.0;

impl<'a> Labels<'a> {
    /// Labels inside `bounds`, none there yet.
    pub fn new(painter: &'a egui::Painter, bounds: Rect) -> Self {
        Self {
            painter,
            bounds,
            taken: Vec::new(),
            backdrop: None,
            curves: Vec::new(),
        }
    }

    /// Labels that keep off `curves` (a plot's μt and majorant, in screen points) where a place
    /// up to two and a half rows away is clear of them; else they may cross a curve, on their
    /// backdrop, rather than be dropped.
    pub fn avoiding(self, curves: Vec<Vec<Pos2>>) -> Self {
        Self { curves, ..self }
    }

    /// Labels painted on a patch of `fill` (over a plot's curves, which would cross the text).
    pub fn with_backdrop(self, fill: Color32) -> Self {
        Self {
            backdrop: Some(fill),
            ..self
        }
    }

    /// Keeps `rect` free (a title, a bar that a label must not cover).
    pub fn reserve(&mut self, rect: Rect) {
        self.taken.push(rect);
    }

    /// Paints `text` at `pos` by `anchor` or, where that is taken, at the nearest free place
    /// above or below it; returns where, or `None` (nothing painted) where no place in the
    /// region is free.
    pub fn paint(
        &mut self,
        pos: Pos2,
        anchor: Align2,
        text: impl ToString,
        font: FontId,
        color: Color32,
    ) -> Option<Rect> {
        let galley = self.painter.layout_no_wrap(text.to_string(), font, color);
        let wanted = anchor.anchor_size(pos, galley.size());
        let step = galley.size().y * 0.5;
        let place = |rows: usize| {
            (0..rows)
                .flat_map(|k| [k as f32 * step, -(k as f32) * step])
                .map(|dy| wanted.translate(Vec2::new(0.0, dy)))
        };
        // Clear of the curves within two and a half rows; else at most a row and a half from
        // where it was asked for (further, it would name something else).
        let rect = place(6)
            .find(|rect| self.free(*rect) && !self.crosses_a_curve(*rect))
            .or_else(|| place(4).find(|rect| self.free(*rect)))?;
        self.taken.push(rect);
        if let Some(fill) = self.backdrop {
            self.painter.rect_filled(rect.expand(2.0), 3.0, fill);
        }
        self.painter.galley(rect.min, galley, color);
        Some(rect)
    }

    /// Whether a curve passes through `rect` or within a few points of it, where a label would
    /// read as the curve's (each segment tested at points a point apart).
    fn crosses_a_curve(&self, rect: Rect) -> bool {
        let rect = rect.expand(5.0);
        self.curves.iter().any(|curve| {
            curve.windows(2).any(|pair| {
                let (a, b) = (pair[0], pair[1]);
                if !Rect::from_two_pos(a, b).intersects(rect) {
                    return false;
                }
                let steps = (a.distance(b).ceil() as usize).clamp(1, 4096);
                (0..=steps).any(|k| rect.contains(a.lerp(b, k as f32 / steps as f32)))
            })
        })
    }

    /// Whether `rect` lies in the region and clear of every label and reserved rectangle.
    fn free(&self, rect: Rect) -> bool {
        self.bounds.contains_rect(rect)
            && self
                .taken
                .iter()
                .all(|taken| !taken.expand(GAP).intersects(rect))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_label_moves_off_another_and_is_dropped_where_nothing_is_free() {
        let ctx = egui::Context::default();
        let mut output = ctx.run_ui(egui::RawInput::default(), |ui| {
            let bounds = Rect::from_min_size(Pos2::ZERO, Vec2::new(100.0, 60.0));
            let painter = ui.painter_at(bounds);
            let mut labels = Labels::new(&painter, bounds);
            let font = FontId::proportional(12.0);
            let at = Pos2::new(10.0, 30.0);
            let first = labels
                .paint(
                    at,
                    Align2::LEFT_CENTER,
                    "first",
                    font.clone(),
                    Color32::BLACK,
                )
                .expect("free");
            let second = labels
                .paint(
                    at,
                    Align2::LEFT_CENTER,
                    "second",
                    font.clone(),
                    Color32::BLACK,
                )
                .expect("moved");
            assert!(!first.intersects(second), "{first:?} {second:?}");
            assert!(bounds.contains_rect(second));
            // The whole region reserved: nothing more fits.
            labels.reserve(bounds);
            assert!(
                labels
                    .paint(at, Align2::LEFT_CENTER, "third", font, Color32::BLACK)
                    .is_none()
            );
        });
        // The font atlas's upload, which no renderer takes here.
        output.textures_delta.clear();
    }
}
