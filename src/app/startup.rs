#![forbid(unsafe_code)]
//! How the app starts: what the command line asks for (a scene, a method, a lesson, a link, the
//! projector's view, a PNG to write), and the look every frame starts from.

use nullscope_core::{Method, SceneFile};

/// The default zoom: text readable on a projector from the back of a room.
pub const DEFAULT_ZOOM: f32 = 1.25;

/// The scene that `nullscope open` starts the app on.
#[derive(Clone, Debug, PartialEq)]
pub enum StartScene {
    /// A preset, by name.
    Preset(String),
    /// A scene the command line has already read and checked, with where it came from.
    File {
        /// The scene.
        file: SceneFile,
        /// Its source, for the notice ("loaded …").
        source: String,
    },
}

/// How the app starts: on the restored state, or on what the command line asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Startup {
    /// The scene to load over the restored one.
    pub scene: Option<StartScene>,
    /// The method to start with.
    pub method: Option<Method>,
    /// Whether to start accumulating walks.
    pub run_many: bool,
    /// A lesson to follow.
    pub lesson: Option<nullscope_core::lesson::Lesson>,
    /// The lesson's step to open first, from 0.
    pub lesson_step: usize,
    /// Whether to open the comparison window and run every method.
    pub compare: bool,
    /// Whether to open the majorant sweep window.
    pub sweep: bool,
    /// The two sides to open the A/B window with, if it opens.
    pub side_by_side: Option<[super::side_by_side::Side; 2]>,
    /// A shared link to restore (scene, method, settings and view), over `scene` and `method`.
    pub link: Option<nullscope_core::link::SceneLink>,
    /// Write a PNG of the plot and the histogram here after `export_after` seconds, then close.
    pub export_png: Option<std::path::PathBuf>,
    /// Seconds to wait before the PNG of `export_png`.
    pub export_after: f64,
    /// The projector's settings to start with.
    pub view: StartView,
    /// Worker threads for run-many (`nullscope open --workers`); `None`: one per core.
    pub workers: Option<usize>,
    /// A user's trace to replay in the animation (`nullscope open SCENE --trace`), with where it
    /// came from.
    pub replay: Option<(nullscope_core::check::Trace, String)>,
    /// A density grid and a ray through it (`nullscope open CLOUD.vol --ray …`): the volume
    /// window opens on them, and the scene is the ray's.
    pub volume: Option<StartVolume>,
}

/// A density grid the command line read, and the ray and majorant to open it with.
#[derive(Clone, Debug, PartialEq)]
pub struct StartVolume {
    /// The grid.
    pub grid: std::sync::Arc<nullscope_core::grid::DensityGrid>,
    /// Its file's name.
    pub name: String,
    /// The ray through it.
    pub ray: nullscope_core::grid::Ray,
    /// The majorant along the ray.
    pub majorant: nullscope_core::volume::VolumeMajorant,
    /// A factor on the density.
    pub scale: f64,
    /// Whether the view starts on the cost map.
    pub cost_map: bool,
}

/// The projector's settings the app starts with (`nullscope open --presenter --high-contrast
/// --zoom 1.5`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StartView {
    /// The presenter layout.
    pub presenter: bool,
    /// The high-contrast look.
    pub high_contrast: bool,
    /// The zoom of every text and line, when not the default.
    pub zoom: Option<f32>,
}

/// The font sizes and theme: light, high contrast, large.
pub fn setup_context(ctx: &egui::Context) {
    ctx.set_theme(egui::Theme::Light);
    ctx.set_zoom_factor(DEFAULT_ZOOM);
    ctx.all_styles_mut(|style| {
        use egui::{FontFamily, FontId, TextStyle};
        style
            .text_styles
            .insert(TextStyle::Body, FontId::new(15.0, FontFamily::Proportional));
        style.text_styles.insert(
            TextStyle::Button,
            FontId::new(15.0, FontFamily::Proportional),
        );
        style.text_styles.insert(
            TextStyle::Heading,
            FontId::new(19.0, FontFamily::Proportional),
        );
        style.text_styles.insert(
            TextStyle::Small,
            FontId::new(12.0, FontFamily::Proportional),
        );
        style.text_styles.insert(
            TextStyle::Monospace,
            FontId::new(14.0, FontFamily::Monospace),
        );
        style.spacing.item_spacing = egui::vec2(8.0, 5.0);
        // Solid scroll bars beside the content, not thin ones floating over it: a panel cut by
        // the window's edge must show at a glance that it scrolls.
        style.spacing.scroll = egui::style::ScrollStyle::solid();
        // No fade at a scrolled edge: its bar says that it scrolls, and a faded last row reads
        // as a row greyed out.
        style.spacing.scroll.fade.strength = 0.0;
    });
}
