#![forbid(unsafe_code)]
//! Colours and symbols shared by every panel, chosen to stay distinct on a projector (light
//! background, saturated strokes) and for the common forms of colour blindness (shape as well as
//! colour tells the kinds of collision apart).

use egui::Color32;

/// The summed extinction `μt`.
pub const SIGMA_T: Color32 = Color32::from_rgb(31, 100, 190);
/// One component of `μt`, drawn faintly.
pub const COMPONENT: Color32 = Color32::from_rgb(120, 160, 220);
/// The majorant `μ̄`.
pub const MAJORANT: Color32 = Color32::from_rgb(230, 110, 0);
/// The control medium `μc`.
pub const CONTROL: Color32 = Color32::from_rgb(0, 150, 140);
/// Shading where the majorant does not bound `μt`.
pub const NOT_BOUNDING: Color32 = Color32::from_rgba_premultiplied(150, 20, 20, 70);
/// Text of warnings and errors.
pub const WARNING: Color32 = Color32::from_rgb(190, 30, 30);
/// A null (fictitious) collision.
pub const NULL: Color32 = Color32::from_rgb(130, 130, 130);
/// A real collision that absorbs.
pub const ABSORPTION: Color32 = Color32::from_rgb(200, 0, 90);
/// A real collision that scatters.
pub const SCATTERING: Color32 = Color32::from_rgb(110, 50, 200);
/// The photon leaving the medium at `L`.
pub const ESCAPE: Color32 = Color32::from_rgb(20, 140, 50);
/// The point light, and the distance `y` scored toward it.
pub const LIGHT: Color32 = Color32::from_rgb(215, 140, 0);
/// The ring around the collision being tested.
pub const TESTING: Color32 = Color32::from_rgb(240, 180, 0);
/// The free-path histogram.
pub const HISTOGRAM: Color32 = Color32::from_rgb(31, 100, 190);
/// The exact density `μt T`.
pub const EXACT: Color32 = Color32::from_rgb(20, 20, 20);
/// A plot's reference level (a ratio of 1, the sweep's reference point).
pub const REFERENCE_LEVEL: Color32 = Color32::from_gray(110);
/// A painted stroke being drawn.
pub const STROKE: Color32 = Color32::from_rgb(40, 40, 40);

/// Colours of the components of an overlapping medium, in order: none μt's blue or the
/// majorant's orange, so that a component's curve and its own majorant read as its own.
pub const COMPONENTS: [Color32; 4] = [
    Color32::from_rgb(150, 90, 30),
    Color32::from_rgb(110, 125, 0),
    Color32::from_rgb(0, 150, 90),
    Color32::from_rgb(150, 0, 150),
];

/// The colour of component `index`.
pub fn component(index: usize) -> Color32 {
    COMPONENTS[index % COMPONENTS.len()]
}

/// The channels of a chromatic medium: red, green and blue, dark enough to read on a light
/// background.
pub const CHANNELS: [Color32; 3] = [
    Color32::from_rgb(215, 40, 40),
    Color32::from_rgb(30, 150, 50),
    Color32::from_rgb(40, 80, 220),
];

/// The colour of channel `channel`.
pub fn channel(channel: usize) -> Color32 {
    CHANNELS[channel % CHANNELS.len()]
}

/// How the majorant is written in labels. The course writes `μ̄`, but egui draws no combining
/// macron, so the app writes it as pbrt does (`sigma_maj`).
pub const MAJ: &str = "μmaj";

/// Text from the core, made drawable: `μ̄` becomes [`MAJ`], and the majorant's optical depth
/// `τ̄ = ∫μ̄` becomes `τmaj`.
pub fn display(text: &str) -> String {
    text.replace("μ\u{304}r", "μmaj,r")
        .replace("μ\u{304}", MAJ)
        .replace("τ\u{304}", "τmaj")
}

/// How thick lines and how large markers are drawn: as usual, or in the high-contrast look for
/// the back of a room (lines twice as thick, markers half again as large, black text, no light
/// grey on grey). It lives in the egui context, so that every panel reads the same.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Look {
    /// Whether the high-contrast look is on.
    pub high_contrast: bool,
}

impl Look {
    fn id() -> egui::Id {
        egui::Id::unique("nullscope-look")
    }

    /// The look in `ctx`.
    pub fn of(ctx: &egui::Context) -> Self {
        Self {
            high_contrast: ctx.data(|data| data.get_temp::<bool>(Self::id()).unwrap_or(false)),
        }
    }

    /// Sets the look of `ctx`: its own flag, and egui's visuals (text, strokes) to match.
    pub fn set(self, ctx: &egui::Context) {
        ctx.data_mut(|data| data.insert_temp(Self::id(), self.high_contrast));
        let high_contrast = self.high_contrast;
        ctx.all_styles_mut(|style| {
            let mut visuals = egui::Visuals::light();
            if high_contrast {
                visuals.override_text_color = Some(Color32::BLACK);
                visuals.weak_text_color = Some(Color32::from_gray(45));
                let widgets = &mut visuals.widgets;
                for widget in [
                    &mut widgets.noninteractive,
                    &mut widgets.inactive,
                    &mut widgets.hovered,
                    &mut widgets.active,
                    &mut widgets.open,
                ] {
                    widget.fg_stroke.width = widget.fg_stroke.width.max(2.0);
                    widget.bg_stroke.width = widget.bg_stroke.width.max(1.5);
                    widget.bg_stroke.color = Color32::from_gray(40);
                }
                widgets.noninteractive.fg_stroke.color = Color32::BLACK;
                widgets.inactive.bg_fill = Color32::from_gray(225);
                widgets.inactive.weak_bg_fill = Color32::from_gray(225);
                visuals.selection.stroke.width = 2.5;
                visuals.window_stroke = egui::Stroke::new(2.0, Color32::BLACK);
                visuals.panel_fill = Color32::WHITE;
                visuals.window_fill = Color32::WHITE;
                visuals.extreme_bg_color = Color32::WHITE;
            }
            style.visuals = visuals;
        });
    }

    /// A line of `width` points in this look.
    pub fn line(self, width: f32) -> f32 {
        if self.high_contrast {
            2.0 * width
        } else {
            width
        }
    }

    /// A marker of `radius` points in this look.
    pub fn marker(self, radius: f32) -> f32 {
        if self.high_contrast {
            1.5 * radius
        } else {
            radius
        }
    }

    /// The colour of a null collision (and of other events with no outcome): mid grey, or dark
    /// grey on the high-contrast white.
    pub fn null(self) -> Color32 {
        if self.high_contrast {
            Color32::from_gray(70)
        } else {
            NULL
        }
    }
}

/// The dash of every dashed line in a plot: dashes of 12 points, gaps of 7. Shorter ones (egui's
/// 5-point "dense" dash) read as a dotted line on a projector.
pub fn dashed() -> egui_plot::LineStyle {
    egui_plot::LineStyle::Dashed { length: DASH }
}

/// The dash of [`dashed`] lines, in points (egui_plot leaves a gap of 0.618 of it after each). A
/// legend's glyph, narrower than one such dash, draws three short dashes instead.
pub const DASH: f32 = 12.0;
