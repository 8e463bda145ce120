#![forbid(unsafe_code)]
//! The central plot: distance `t` against extinction, with the majorant, the control, the
//! non-bounding shading and the animated walk; and above it the strip of real and fictitious
//! particles. Profile points and majorant levels are dragged here.
//!
//! The panel orchestrates; each part is a module of its own: the handles and what dragging them
//! edits, the axes, the scene and walk layers of the plot, the legend, the caption and the strip.

mod axes;
mod caption;
mod cell_strip;
mod gauge;
mod handles;
mod labels;
mod legend;
mod scene_layer;
mod sketch;
mod strip;
mod walk_layer;
mod weight_strip;

use egui::{Sense, Vec2};
use egui_plot::{Line, PlotBounds, PlotTransform};

use super::edit;
use super::glossary::{self, Term};
use super::model::{Model, Notice};
use super::palette;

pub(crate) use axes::{
    DENSITY_SAMPLES, T_MARGIN, axis_label, density_plot, nice_grid_spacer, one_tick,
    probability_plot, round_tick_label, still_plot, zero_and_round,
};
pub use gauge::{GaugeParts, GaugeSpan, gauge_parts};
pub use handles::Handle;
pub(crate) use legend::{Glyph, legend_rows_ui};
pub use scene_layer::{CHANNEL_WORDS, shown_handles};
pub(crate) use sketch::{sketch_top, walk_sketch_ui};

use caption::{caption_ui, weights_row_ui};
use handles::{add_point, drag_edit, find_handle, remove_point};
use legend::legend_ui;
use scene_layer::{scene_layer_ui, spike_cut, view_top};
use strip::{light_from_screen, light_screen_position, strip_inner, strip_ui};
use walk_layer::{PlotLabel, plot_labels_ui, walk_layer_ui};

/// Height of the particle strip, in points.
const STRIP_HEIGHT: f32 = 62.0;

/// The central plot's own state.
#[derive(Default)]
pub struct PlotPanel {
    /// Freehand mode: a drag paints the active component's profile.
    pub paint: bool,
    /// What is being dragged.
    pub drag: Option<Handle>,
    /// What the pointer is over.
    pub hovered: Option<Handle>,
    /// The point that Delete removes.
    pub selected: Option<Handle>,
    /// The freehand stroke being painted, in plot coordinates.
    pub stroke: Vec<[f64; 2]>,
    /// Whether a stroke is being painted.
    pub painting: bool,
    /// The plot's transform on the last frame, from plot coordinates to screen points.
    pub last_screen_from_plot: Option<PlotTransform>,
    /// The top of the view, frozen while a drag lasts so the view does not move under it.
    frozen_top: Option<f64>,
    /// Whether the light is being dragged in the strip.
    dragging_light: bool,
    /// Where the strip was on the last frame.
    pub last_strip_rect: Option<egui::Rect>,
    /// Whether the μt axis shows a thin spike whole, squashing the rest (by default it zooms
    /// past it, and says so).
    pub full_height: bool,
    /// The spike cut of the scene revision it was found for: sampling `μt` across the ray is
    /// not redone every frame.
    spike: Option<(u64, Option<(f64, f64)>)>,
    /// Whether the cell strip shows under the plot: `None` leaves it to the scene (shown for a
    /// majorant given as a renderer's segments).
    pub show_cells: Option<bool>,
    /// The cells' figures of the scene revision they were computed for (`None` inside when the
    /// majorant has too many cells to draw).
    cells: Option<(u64, Option<Vec<nullscope_core::cells::CellFigure>>)>,
    /// The curves the walk's labels keep off, for the scene revision and method (whether it
    /// walks the majorant) they were sampled for.
    label_curves: Option<(u64, bool, Polylines)>,
    /// The height of the panel's rows above the plot (controls, caption, strip, legend) on the
    /// last frame: the shell leaves the plot room under them.
    pub rows_height: f32,
    /// Whether the strip of particles was drawn on the last frame (a compact screen with the
    /// statistics shown drops it before it squeezes the plot).
    strip_drawn: bool,
    /// The rows the legend took on the last frame.
    legend_rows: usize,
}

/// The least height of the plot alone, for which a weight strip gives way.
pub const LEAST_PLOT_WITHOUT_STRIP: f32 = 150.0;

/// The least height of the plot and its weight strip: the shell shrinks the histogram below it
/// before the plot.
pub const LEAST_PLOT_HEIGHT: f32 = 240.0;

/// Curves in plot coordinates, each a polyline.
type Polylines = Vec<Vec<[f64; 2]>>;

impl PlotPanel {
    /// Draws the strip and the plot, and handles edits made in them.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {
            paint,
            drag,
            hovered,
            selected,
            stroke,
            painting,
            last_screen_from_plot,
            frozen_top,
            dragging_light,
            last_strip_rect,
            full_height,
            spike,
            show_cells,
            cells,
            label_curves: curves_cache,
            rows_height,
            strip_drawn,
            legend_rows,
        } = self;
        let panel_top = ui.cursor().top();
        // The rows above the plot without the strip, as laid out on the last frame: where they
        // and the strip leave the plot less than its least height (a compact screen with the
        // statistics under it), the strip is the row left out. A scene with a light keeps it:
        // the light is dragged there.
        let rows_without_strip = *rows_height
            - if *strip_drawn {
                STRIP_HEIGHT + ui.spacing().item_spacing.y
            } else {
                0.0
            };
        let show_strip = model.doc().file().light.is_some()
            || ui.available_height() - rows_without_strip - STRIP_HEIGHT >= LEAST_PLOT_HEIGHT;

        let revision = model.doc().revision();
        if spike.is_none_or(|(cached, _)| cached != revision) {
            *spike = Some((revision, spike_cut(model.doc().setup(), model.doc().file())));
        }
        let spike = spike.and_then(|(_, cut)| cut);
        // The cells' tightness, where the method walks the majorant's cells (the legend then
        // says what a cell is).
        let several_cells =
            model.doc().setup().majorant.values().len() > 1 && model.method.info().uses_majorant;
        if several_cells && cells.as_ref().is_none_or(|(cached, _)| *cached != revision) {
            let setup = model.doc().setup();
            *cells = Some((
                revision,
                nullscope_core::cells::cell_figures(setup.media(), &setup.majorant),
            ));
        }
        let segments = matches!(
            model.doc().file().majorant,
            nullscope_core::MajorantSpec::Segments(_)
        );
        let mut cells_shown = several_cells && show_cells.unwrap_or(segments);
        // The view's settings in a column on the left, the caption beside them (two lines); on a
        // narrow plot (beside the docked volume panel) the caption under them, whole width.
        let narrow = ui.available_width() < 560.0;
        // Returns whether paint mode is on, as the caption says.
        let mut settings_ui = |ui: &mut egui::Ui, model: &mut Model| {
            ui.vertical(|ui| {
                ui.spacing_mut().item_spacing.y = 0.0;
                glossary::explained(ui.checkbox(paint, "paint μt freehand"), Term::Paint);
                // Wrapped: beside a docked panel, the plot can be narrower than the row.
                ui.horizontal_wrapped(|ui| {
                    glossary::explained(
                        ui.checkbox(&mut model.show_past_walks, "earlier walks"),
                        Term::EarlierWalks,
                    );
                    if spike.is_some() {
                        let mut zoom = !*full_height;
                        ui.checkbox(&mut zoom, "zoom").on_hover_text(
                            "Zoom past the spike: a thin spike far above the rest of μt is cut at \
                             the top of the view, so that the rest is not squashed to a few \
                             pixels; untick to see it whole",
                        );
                        *full_height = !zoom;
                    }
                    if several_cells {
                        let response = ui
                            .checkbox(&mut cells_shown, "cell strip: ∫μt/∫μmaj")
                            .on_hover_text(
                                "The cell strip under the plot: for each cell of the majorant (a \
                             stretch where μmaj is one constant), its local efficiency ∫μt/∫μmaj, \
                             red where it does not bound",
                            );
                        if response.changed() {
                            *show_cells = Some(cells_shown);
                        }
                    }
                });
            });
            *paint
        };
        if narrow {
            let painting = settings_ui(ui, model);
            caption_ui(ui, model, painting);
        } else {
            ui.horizontal(|ui| {
                let painting = settings_ui(ui, model);
                ui.separator();
                caption_ui(ui, model, painting);
            });
        }
        if model.doc().setup().is_chromatic() {
            weights_row_ui(ui, model);
        }
        let (strip_rect, _) = ui.allocate_exact_size(
            Vec2::new(
                ui.available_width(),
                if show_strip { STRIP_HEIGHT } else { 0.0 },
            ),
            Sense::hover(),
        );
        *strip_drawn = show_strip;

        let setup = std::sync::Arc::clone(model.doc().setup());
        let file = model.doc().file().clone();
        let length = file.length;
        let active = model.active_component;
        let info = model.method.info();
        let cut = spike.filter(|_| !*full_height);
        let top = frozen_top.unwrap_or_else(|| match cut {
            Some((top, _)) => top,
            None => view_top(&setup, info.uses_control),
        });

        // Decide on the press frame, with last frame's screen_from_plot: grab a handle, or start a
        // stroke.
        let (pressed, pointer, primary_down) = ui.input(|input| {
            (
                input.pointer.primary_pressed(),
                input.pointer.interact_pos(),
                input.pointer.primary_down(),
            )
        });
        *hovered = None;
        // A press on the light in the strip grabs it.
        if pressed
            && let (Some(screen_from_plot), Some(pointer), Some(light)) =
                (last_screen_from_plot.as_ref(), pointer, &file.light)
        {
            let inner = strip_inner(strip_rect, screen_from_plot);
            let at =
                light_screen_position(inner, screen_from_plot, light.at, light.distance, length);
            if at.distance(pointer) < 14.0 {
                *dragging_light = true;
            }
        }
        if let (Some(screen_from_plot), Some(pointer)) = (last_screen_from_plot.as_ref(), pointer)
            && screen_from_plot.frame().contains(pointer)
            && !*dragging_light
        {
            *hovered = find_handle(screen_from_plot, &file, &setup, active, pointer);
            if pressed && drag.is_none() && !*painting {
                if *paint {
                    *painting = true;
                    stroke.clear();
                    *frozen_top = Some(top);
                } else if let Some(handle) = *hovered {
                    *drag = Some(handle);
                    *frozen_top = Some(top);
                    if matches!(handle, Handle::Point { .. }) {
                        *selected = Some(handle);
                    }
                }
            }
        }

        // The legend is a row of its own: inside a plot of this height it would hide the
        // collisions near L.
        // Whether the selected component's points are drawn with no pointer near (last frame's
        // mapping; they stand apart on screen): the legend names only what is drawn.
        let points_drawn = last_screen_from_plot.as_ref().is_some_and(|transform| {
            edit::points(model.doc().file(), active).is_some_and(|points| {
                let scale = [
                    transform.dpos_dvalue_x().abs(),
                    transform.dpos_dvalue_y().abs(),
                ];
                !shown_handles(points, scale, None).is_empty()
            })
        });
        // While a handle is dragged or a stroke painted, the legend keeps the rows it had.
        if drag.is_some() || *painting {
            legend_ui(ui, model, &setup, points_drawn, Some(*legend_rows));
        } else {
            *legend_rows = legend_ui(ui, model, &setup, points_drawn, None);
        }
        *rows_height = ui.cursor().top() - panel_top;
        // The decision gauge sits beside the plot, so that the eye goes from the point to the rule.
        // Narrower beside the docked volume panel, where the plot needs the room.
        let gauge_width = if ui.available_width() < 520.0 {
            100.0
        } else {
            118.0
        };
        let plot_width = (ui.available_width() - gauge_width - 4.0).max(200.0);
        // A method that carries a weight gets the weight strip under the plot, on the same t axis.
        // Not where it would leave the plot too little (a compact screen with the statistics
        // under it): the running estimate there says more than one walk's weight.
        let weighted = info.weights_shown()
            && model.runnable()
            && ui.available_height() - 36.0 - weight_strip::LEGEND_HEIGHT - 12.0
                >= LEAST_PLOT_WITHOUT_STRIP;
        // The strip takes what the plot can spare below its 100 points, up to its full height,
        // leaving room for the rows' spacing.
        let spacing = 2.0 * ui.spacing().item_spacing.y + 2.0;
        let cell_figures = cells
            .as_ref()
            .and_then(|(_, figures)| figures.as_deref())
            .filter(|_| cells_shown);
        let cell_height = if cell_figures.is_some() {
            cell_strip::HEIGHT + spacing
        } else {
            0.0
        };
        // The plot keeps at least two thirds of what is left.
        let strip_height = if weighted {
            ((ui.available_height() - cell_height - spacing) / 3.0)
                .clamp(36.0, weight_strip::HEIGHT)
        } else {
            0.0
        };
        let strip_legend = if weighted {
            weight_strip::LEGEND_HEIGHT
        } else {
            0.0
        };
        let plot_height =
            (ui.available_height() - strip_height - strip_legend - cell_height - spacing)
                .max(100.0);
        // Room under μ = 0 for the ring around an event there (14 points) whatever the plot's
        // height: its frame is the plot's height less the t axis (about 45 points).
        let frame_height = (plot_height - 45.0).max(20.0);
        let bottom = -(0.06 * top).max(14.0 * top / f64::from((frame_height - 14.0).max(6.0)));
        let (response, gauge_rect) = ui
            .horizontal(|ui| {
                let response = still_plot("extinction")
                    .width(plot_width)
                    .height(plot_height)
                    .y_grid_spacer(nice_grid_spacer())
                    .y_axis_formatter(axis_label)
                    .y_axis_min_width(axes::T_AXIS_ALIGNED_WIDTH)
                    .x_grid_spacer(nice_grid_spacer())
                    .x_axis_formatter(axis_label)
                    // A narrow plot (beside a docked panel) keeps the title whole, shorter.
                    // Lengths have no unit of their own: the scene's, whatever it is.
                    .x_axis_label(if plot_width < 600.0 {
                        "distance t, 0 to L (scene units)"
                    } else {
                        "distance t along the ray (in scene units), from 0 to its end L"
                    })
                    // μt, μmaj and μc share the axis: one name for it, at every height (its
                    // symbol alone on a plot shorter than the name, which ran into the legend).
                    .y_axis_label(if frame_height < 60.0 {
                        "μ"
                    } else if frame_height < 90.0 {
                        "μ (1/len)"
                    } else {
                        "μ (1/length)"
                    })
                    .show_grid(true)
                    .show(ui, |plot_ui| {
                        plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                            [-T_MARGIN * length, bottom],
                            [(1.0 + T_MARGIN) * length, top],
                        ));
                        scene_layer_ui(plot_ui, model, &setup, info.uses_control, active, *hovered);
                        if *painting && stroke.len() > 1 {
                            plot_ui.line(
                                Line::new("", stroke.clone())
                                    .color(palette::STROKE)
                                    .width(2.0)
                                    .style(crate::app::palette::dashed()),
                            );
                        }
                        // The ray's end, named at the top of its line, just left of it (clear
                        // of the frame and of the line), placed first: the walk's labels keep
                        // off it. The x axis's title says what L is.
                        let mut labels = vec![PlotLabel {
                            at: [length, top],
                            offset: Vec2::new(-6.0, 6.0),
                            text: "end L".to_owned(),
                            color: egui::Color32::from_gray(60),
                            anchor: egui::Align2::RIGHT_TOP,
                        }];
                        labels.extend(walk_layer_ui(
                            plot_ui,
                            &model.animation,
                            info,
                            &setup,
                            top,
                            model.show_past_walks,
                        ));
                        if let Some((_, peak)) = cut {
                            labels.push(PlotLabel {
                                // In a corner, on its own patch: the spike may cross it.
                                at: [0.0, top],
                                offset: Vec2::new(4.0, 4.0),
                                text: format!(
                                    "zoomed: a spike of μt up to {} (1/length) is cut at the top",
                                    // 60, not 60.000: three decimals read as thousands.
                                    format!("{peak:.3}")
                                        .trim_end_matches('0')
                                        .trim_end_matches('.')
                                ),
                                // Grey: in μt's blue it read as a legend entry.
                                color: egui::Color32::from_gray(70),
                                anchor: egui::Align2::LEFT_TOP,
                            });
                        }
                        labels
                    });
                plot_labels_ui(
                    ui,
                    *response.transform.frame(),
                    &response.transform,
                    &response.inner,
                    {
                        let fresh = curves_cache.as_ref().is_none_or(|(made, uses, _)| {
                            (*made, *uses) != (revision, info.uses_majorant)
                        });
                        if fresh {
                            *curves_cache = Some((
                                revision,
                                info.uses_majorant,
                                label_curves(&setup, info.uses_majorant),
                            ));
                        }
                        curves_cache
                            .as_ref()
                            .map_or(&[][..], |(_, _, curves)| curves)
                    },
                    &label_markers(model, length, top),
                );
                let (gauge_rect, _) = ui.allocate_exact_size(
                    Vec2::new(gauge_width, response.response.rect.height()),
                    Sense::hover(),
                );
                (response, gauge_rect)
            })
            .inner;
        let transform = response.transform;
        gauge::gauge_ui(ui, gauge_rect, model, |mu| {
            transform
                .position_from_point(&egui_plot::PlotPoint::new(0.0, mu))
                .y
        });
        if weighted {
            weight_strip::weight_strip_ui(ui, model, &setup, plot_width, strip_height);
        }
        if let Some(figures) = cell_figures {
            cell_strip::cell_strip_ui(ui, figures, &response.transform, plot_width);
        }
        let screen_from_plot = response.transform;
        let plot_response = &response.response;

        // Drags and strokes, mapped with this frame's screen_from_plot.
        let position = ui
            .input(|input| input.pointer.latest_pos())
            .map(|pos| screen_from_plot.value_from_position(pos));
        if let Some(handle) = *drag {
            if let Some(position) = position {
                let edited = drag_edit(&file, &setup, handle, position.x, position.y.min(top));
                if let Err(error) = model.edit_in_gesture(edited, "plot drag") {
                    model.notice = Some(Notice::error(error));
                }
            }
            if !primary_down {
                *drag = None;
                *frozen_top = None;
                model.end_gesture();
            }
        }
        if *dragging_light {
            let pointer = ui.input(|input| input.pointer.latest_pos());
            if let (Some(pointer), Some(light)) = (pointer, &file.light) {
                let inner = strip_inner(strip_rect, &screen_from_plot);
                let (at, distance) = light_from_screen(inner, &screen_from_plot, pointer, length);
                let mut edited = file.clone();
                if let Some(moved) = &mut edited.light {
                    moved.at = at;
                    // A light drawn at the strip's top may be farther: keep it unless dragged down.
                    moved.distance = if distance >= 0.25 * length && light.distance > distance {
                        light.distance
                    } else {
                        distance
                    };
                }
                if let Err(error) = model.edit_in_gesture(edited, "light drag") {
                    model.notice = Some(Notice::error(error));
                }
            }
            if !primary_down {
                *dragging_light = false;
                model.end_gesture();
            }
            ui.set_cursor_icon(egui::CursorIcon::Grabbing);
        }
        if *painting {
            if let Some(position) = position {
                stroke.push([position.x, position.y.max(0.0)]);
            }
            if !primary_down {
                *painting = false;
                *frozen_top = None;
                let painted =
                    edit::paint(&file, &model.doc().derived().scene.media, active, stroke);
                stroke.clear();
                if let Err(error) = model.edit(painted) {
                    model.notice = Some(Notice::error(error));
                }
            }
        }

        if plot_response.double_clicked()
            && !*paint
            && let Some(position) = plot_response
                .interact_pointer_pos()
                .or_else(|| ui.input(|input| input.pointer.latest_pos()))
                .map(|pos| screen_from_plot.value_from_position(pos))
        {
            let at_handle = matches!(*hovered, Some(Handle::Point { .. }));
            if !at_handle {
                add_point(model, active, position.x, position.y.max(0.0), selected);
            }
        }
        if plot_response.secondary_clicked()
            && let Some(handle @ Handle::Point { .. }) = *hovered
        {
            *selected = Some(handle);
            remove_point(model, handle, selected);
        }

        // The cursor says what a press would do.
        if drag.is_some() {
            ui.set_cursor_icon(egui::CursorIcon::Grabbing);
        } else if *paint
            && screen_from_plot
                .frame()
                .contains(pointer.unwrap_or_default())
        {
            ui.set_cursor_icon(egui::CursorIcon::Crosshair);
        } else if hovered.is_some() {
            ui.set_cursor_icon(egui::CursorIcon::Grab);
        }

        if show_strip {
            // The density's samples of the labels' curves (this revision's), for the tint.
            let samples = curves_cache
                .as_ref()
                .and_then(|(made, _, curves)| (*made == revision).then(|| curves.first()))
                .flatten()
                .map(Vec::as_slice);
            strip_ui(ui, strip_rect, &screen_from_plot, model, &setup, samples);
        }
        *last_screen_from_plot = Some(screen_from_plot);
        *last_strip_rect = show_strip.then_some(strip_rect);
    }

    /// Where the scene's light was drawn on the last frame, if it has one.
    pub fn light_position(&self, model: &Model) -> Option<egui::Pos2> {
        let light = model.doc().file().light.as_ref()?;
        let screen_from_plot = self.last_screen_from_plot.as_ref()?;
        let inner = strip_inner(self.last_strip_rect?, screen_from_plot);
        Some(light_screen_position(
            inner,
            screen_from_plot,
            light.at,
            light.distance,
            model.doc().file().length,
        ))
    }

    /// Removes the selected point (the Delete key).
    pub fn delete_selected(&mut self, model: &mut Model) {
        if let Some(handle @ Handle::Point { .. }) = self.selected {
            remove_point(model, handle, &mut self.selected);
        }
    }
}

/// The curves a plot label keeps off: each channel's μt, sampled across the ray, and the
/// majorant's steps where the method walks it.
fn label_curves(setup: &nullscope_core::Setup, uses_majorant: bool) -> Polylines {
    // Fine enough for a thin spike (a few samples across one of a hundredth of L).
    let mut curves = sketch::sigma_t_curves(setup, 2048);
    if uses_majorant {
        curves.push(sketch::majorant_steps(setup));
    }
    curves
}

/// The markers a plot label keeps off: the current event's ring (about 12 points round it).
fn label_markers(model: &Model, length: f64, top: f64) -> Vec<([f64; 2], f32)> {
    model
        .animation
        .current()
        .map(|(event, _)| (walk_layer::event_position(event, length, top), 12.0))
        .into_iter()
        .collect()
}
