#![forbid(unsafe_code)]
//! The link of what is on screen (`Share → Copy link`, `nullscope link`): the scene, the method,
//! its settings and the view, and restoring one.

use nullscope_core::Method;
use nullscope_core::link::{LinkError, LinkView, SceneLink};

use super::animation;
use super::model::{Model, Notice};
use super::plot::PlotPanel;

/// The text before `#scene=` in a link the native app copies.
pub const LINK_BASE: &str = "nullscope:";

/// The link of what is on screen: the scene, the method, its settings and the view.
pub fn link_of(model: &Model, plot_panel: &PlotPanel) -> Result<SceneLink, LinkError> {
    let settings = model
        .doc()
        .options()
        .settings
        .iter()
        .map(|(key, value)| (key.to_owned(), value))
        .collect();
    Ok(SceneLink {
        scene: model.doc().file().clone(),
        method: Some(model.method.name().to_owned()),
        settings,
        view: LinkView {
            earlier_walks: Some(model.show_past_walks),
            zoom: Some(!plot_panel.full_height),
            cells: plot_panel.show_cells,
            speed: Some(model.animation.speed),
        },
    })
}

/// Restores a link: its scene (one undoable edit), method, settings and view. A setting
/// this build does not know is left out, and the notice says so.
pub fn apply_link(
    model: &mut Model,
    plot_panel: &mut PlotPanel,
    link: &SceneLink,
) -> Result<(), String> {
    if !model.load_file(Ok(link.scene.clone()), "the link") {
        return Err(model.notice.as_ref().map_or_else(
            || "the link's scene did not load".to_owned(),
            |n| n.text.clone(),
        ));
    }
    if let Some(name) = &link.method {
        let method = Method::from_name(name).map_err(|error| format!("the link: {error}"))?;
        model.set_method(method);
    }
    let mut options = model.doc().options().clone();
    let mut unknown = Vec::new();
    for (key, &value) in &link.settings {
        match Method::option_spec(key) {
            Some(spec) => {
                spec.check(value)
                    .map_err(|error| format!("the link: {error}"))?;
                options.settings.set(spec, value);
            }
            None => unknown.push(key.as_str()),
        }
    }
    model.set_options(options)?;
    let view = &link.view;
    if let Some(earlier_walks) = view.earlier_walks {
        model.show_past_walks = earlier_walks;
    }
    if let Some(zoom) = view.zoom {
        plot_panel.full_height = !zoom;
    }
    if view.cells.is_some() {
        plot_panel.show_cells = view.cells;
    }
    if let Some(speed) = view.speed.filter(|speed| speed.is_finite() && *speed > 0.0) {
        model.animation.speed = speed.clamp(0.1, animation::MAX_SPEED);
    }
    model.notice = Some(if unknown.is_empty() {
        Notice::info("opened the link")
    } else {
        Notice::info(format!(
            "opened the link; left out the settings this nullscope does not know: {}",
            unknown.join(", ")
        ))
    });
    Ok(())
}
