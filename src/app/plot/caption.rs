#![forbid(unsafe_code)]
//! The caption above the plot: what the current event is and how it was decided.

use crate::app::{Model, palette};

/// The line above the strip: what the current event is and how it was decided.
pub(super) fn caption_ui(ui: &mut egui::Ui, model: &Model, paint: bool) {
    let text = if paint {
        "Paint mode: drag across the plot to draw the profile of the selected component.".to_owned()
    } else if let Some((event, testing)) = model.animation.current() {
        let index = model.animation.revealed;
        if testing {
            format!(
                "Tentative collision {index} at t = {:.3}: testing...",
                event.t
            )
        } else {
            palette::display(&model.method.info().caption(index, event))
        }
    } else if model.runnable() {
        "The photon starts at t = 0. Space plays or pauses, the right arrow steps, N starts a new walk."
            .to_owned()
    } else {
        "This method cannot run on this scene (see the side panel).".to_owned()
    };
    ui.add(egui::Label::new(egui::RichText::new(text).size(16.0)).truncate());
}
