#![forbid(unsafe_code)]
//! The volume panel: a density grid as renderers load it, seen along one axis, with the ray
//! drawn through it as a segment whose two ends drag. The rest of the screen (profile,
//! majorant, animation, histograms) is the scene along that ray, exactly, and follows it as it
//! moves. A cost map shows, for one ray per pixel along the view's axis, the efficiency
//! `∫μt / ∫μmaj` of the majorant structure renderers build: where it wastes work.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use nullscope_core::grid::{DVec3, DensityGrid, MajorantGrid, Ray};
use nullscope_core::volume::{
    Axis, CostMap, Fold, VolumeMajorant, cost_map, projection, scene_of_ray, scene_of_ray_with,
};

use super::background::BackgroundJob;
use super::model::{Model, Notice};
use super::palette;

/// The id of the docked panel.
pub const WINDOW_ID: &str = "volume panel";

use nullscope_core::volume::{SHIPPED_CLOUD_NAME, SHIPPED_RAY};

/// The example cloud's name as a source (the scene along a ray through it is
/// [`SHIPPED_CLOUD_NAME`]).
const EXAMPLE_CLOUD_SOURCE: &str = "the example cloud (cloud.vol, 64³)";

/// What the image shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Overlay {
    /// The density folded along the axis.
    #[default]
    Density,
    /// The efficiency of the chosen majorant structure, one ray per pixel.
    CostMap,
}

/// The kind of majorant structure, without its size.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StructureKind {
    /// The grid's largest value.
    Global,
    /// pbrt-v4's majorant grid.
    #[default]
    Grid,
    /// The ray's own fitted cells.
    Fitted,
}

/// A loaded grid and where it came from.
pub struct VolumeSource {
    /// The grid.
    pub grid: Arc<DensityGrid>,
    /// Its name, for the panel's heading and the notice.
    pub name: String,
}

impl VolumeSource {
    /// pbrt's majorant grid of `cells`³ over it, kept from the last call with the same size: a
    /// drag re-derives the ray's profile alone.
    fn majorant_grid(
        &self,
        cache: &mut Option<Arc<MajorantGrid>>,
        cells: usize,
    ) -> Option<Arc<MajorantGrid>> {
        if let Some(grid) = cache
            && grid.resolution() == cells
        {
            return Some(Arc::clone(grid));
        }
        let grid = Arc::new(MajorantGrid::new(&self.grid, cells, None).ok()?);
        *cache = Some(Arc::clone(&grid));
        Some(grid)
    }
}

/// Which end of the ray a drag holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum End {
    From,
    To,
}

/// A cost map being computed, and the rows done so far.
struct CostJob {
    job: Option<BackgroundJob<Option<CostMap>>>,
    done: Arc<AtomicUsize>,
    rows: usize,
}

/// The volume panel's own state.
pub struct VolumePanel {
    /// Whether the panel is open.
    pub open: bool,
    /// The grid, once one is loaded.
    pub source: Option<VolumeSource>,
    /// The ray through it, in the grid's world space.
    pub ray: Ray,
    /// The majorant structure along the ray.
    pub kind: StructureKind,
    /// Cells per axis of the majorant grid, or cells along the ray when fitted.
    pub cells: usize,
    /// A factor on the grid's density.
    pub scale: f64,
    /// The axis the view looks along.
    pub axis: Axis,
    /// How the density view folds each column.
    pub fold: Fold,
    /// What the image shows.
    pub overlay: Overlay,
    /// The distance from the ray's start to the box, and the cells it crosses, of the scene on
    /// screen.
    pub crossing: Option<(f64, usize)>,
    /// The last cost map and what it is of.
    pub cost: Option<(Axis, VolumeMajorant, CostMap)>,
    /// Where the ray's ends A and B were drawn on the last frame, in points.
    pub last_ends: Option<[egui::Pos2; 2]>,
    texture: Option<((Axis, Fold, Overlay, usize), egui::TextureHandle)>,
    /// The largest value the texture shows (the colour bar's bright end).
    texture_max: f32,
    /// pbrt's majorant grid over the grid, as last built.
    majorant_cache: Option<Arc<MajorantGrid>>,
    /// Whether the majorants renderers build are set side by side under the view.
    pub show_majorants: bool,
    /// Those majorants on the ray on screen, and what they are of (the ray, scale and N).
    pub majorants: Option<(String, Vec<nullscope_core::volume::MajorantRow>)>,
    running: Option<CostJob>,
    dragging: Option<End>,
}

impl Default for VolumePanel {
    fn default() -> Self {
        Self {
            open: false,
            source: None,
            ray: Ray::parse(SHIPPED_RAY).unwrap_or(Ray {
                from: DVec3::splat(-1.0),
                to: DVec3::splat(1.0),
            }),
            kind: StructureKind::Grid,
            cells: 16,
            scale: 1.0,
            axis: Axis::Z,
            fold: Fold::Max,
            overlay: Overlay::Density,
            crossing: None,
            cost: None,
            last_ends: None,
            texture: None,
            texture_max: 0.0,
            majorant_cache: None,
            show_majorants: false,
            majorants: None,
            running: None,
            dragging: None,
        }
    }
}

impl VolumePanel {
    /// The structure the controls name.
    pub fn structure(&self) -> VolumeMajorant {
        match self.kind {
            StructureKind::Global => VolumeMajorant::Global,
            StructureKind::Grid => VolumeMajorant::Grid(self.cells),
            StructureKind::Fitted => VolumeMajorant::Fitted(self.cells),
        }
    }

    /// Whether a cost map is being computed.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Opens the panel on `grid` and `ray`, and the scene along the ray (one undo step).
    pub fn load(&mut self, model: &mut Model, source: VolumeSource, ray: Ray) {
        self.ray = ray;
        self.show(source);
        self.apply(model, None);
    }

    /// Opens the panel on `source`, with nothing kept of the grid before.
    fn show(&mut self, source: VolumeSource) {
        self.source = Some(source);
        self.majorant_cache = None;
        self.majorants = None;
        self.texture = None;
        self.cost = None;
        self.running = None;
        self.open = true;
    }

    /// Opens the panel on what the command line read (`nullscope open CLOUD.vol --ray …`).
    pub fn start(&mut self, model: &mut Model, start: &super::startup::StartVolume) {
        (self.kind, self.cells) = match start.majorant {
            VolumeMajorant::Global => (StructureKind::Global, self.cells),
            VolumeMajorant::Grid(cells) => (StructureKind::Grid, cells),
            VolumeMajorant::Fitted(cells) => (StructureKind::Fitted, cells),
        };
        self.scale = start.scale;
        if start.cost_map {
            self.overlay = Overlay::CostMap;
        }
        let source = VolumeSource {
            grid: Arc::clone(&start.grid),
            name: start.name.clone(),
        };
        self.load(model, source, start.ray);
    }

    /// Opens the panel on the grid of a volume file, with the ray kept if it hits the new box,
    /// else the box's diagonal. A file that cannot be read changes nothing and says why.
    pub fn open_path(&mut self, model: &mut Model, path: &std::path::Path) {
        let max_bytes = nullscope_core::volume::DEFAULT_MAX_GRID_BYTES;
        // A `.vdb` is read in a child process, so that a damaged file cannot bring the app down.
        #[cfg(not(target_arch = "wasm32"))]
        let loaded = if nullscope_core::volume::is_vdb_path(path) {
            crate::vdb_child::load_vdb_isolated(path, None, max_bytes)
        } else {
            nullscope_core::volume::load_vol(path, max_bytes).map_err(|error| error.to_string())
        };
        #[cfg(target_arch = "wasm32")]
        let loaded = nullscope_core::volume::load_volume(path, None, max_bytes)
            .map_err(|error| error.to_string());
        match loaded {
            Ok(grid) => {
                let ray = if grid.clip(&self.ray).is_ok() {
                    self.ray
                } else {
                    Ray {
                        from: grid.min(),
                        to: grid.max(),
                    }
                };
                let name = path.file_name().map_or_else(
                    || path.display().to_string(),
                    |name| name.to_string_lossy().into_owned(),
                );
                self.load(
                    model,
                    VolumeSource {
                        grid: Arc::new(grid),
                        name,
                    },
                    ray,
                );
            }
            Err(error) => model.notice = Some(Notice::error(error.to_string())),
        }
    }

    /// Opens the panel on the shipped cloud and its preset ray (one undo step).
    pub fn load_shipped_cloud(&mut self, model: &mut Model) {
        if let Some(source) = self.shipped_source(model) {
            let ray = Ray::parse(SHIPPED_RAY).unwrap_or(self.ray);
            self.load(model, source, ray);
        }
    }

    /// Opens the panel on the shipped cloud, its preset ray and pbrt's 16³ grid, leaving the
    /// scene alone: a lesson's step has put that ray's scene on screen.
    pub fn show_shipped_cloud(&mut self, model: &mut Model) {
        let Some(source) = self.shipped_source(model) else {
            return;
        };
        self.ray = Ray::parse(SHIPPED_RAY).unwrap_or(self.ray);
        (self.kind, self.cells, self.scale) = (StructureKind::Grid, 16, 1.0);
        let base = model.doc().file().clone();
        self.crossing = scene_of_ray(&source.grid, &self.ray, 1.0, self.structure(), &base)
            .ok()
            .map(|volume| (volume.t_entry, volume.cells_crossed));
        self.show(source);
    }

    /// The shipped cloud (the example cloud, to the user), or a notice of why it could not be
    /// read.
    fn shipped_source(&self, model: &mut Model) -> Option<VolumeSource> {
        match nullscope_core::volume::shipped_cloud() {
            Ok(grid) => Some(VolumeSource {
                grid: Arc::new(grid),
                name: EXAMPLE_CLOUD_SOURCE.to_owned(),
            }),
            Err(error) => {
                model.notice = Some(Notice::error(format!("the example cloud: {error}")));
                None
            }
        }
    }

    /// Puts the scene along the current ray on screen: a new undo step, or one within the
    /// `gesture` of a drag. A ray that misses the box changes nothing and says why.
    fn apply(&mut self, model: &mut Model, gesture: Option<&str>) {
        let Some(source) = &self.source else {
            return;
        };
        let base = model.doc().file().clone();
        let cells = match self.structure() {
            VolumeMajorant::Grid(cells) => source.majorant_grid(&mut self.majorant_cache, cells),
            _ => None,
        };
        let scene = scene_of_ray_with(
            &source.grid,
            cells.as_deref(),
            &self.ray,
            self.scale,
            self.structure(),
            &base,
        );
        match scene {
            Ok(volume) => {
                self.crossing = Some((volume.t_entry, volume.cells_crossed));
                let mut file = volume.file;
                file.name = if source.name == EXAMPLE_CLOUD_SOURCE {
                    SHIPPED_CLOUD_NAME.to_owned()
                } else {
                    format!("the ray through {}", source.name)
                };
                let result = match gesture {
                    Some(gesture) => model.edit_in_gesture(file, gesture),
                    None => model.edit(file),
                };
                if let Err(error) = result {
                    model.notice = Some(Notice::error(error));
                }
            }
            Err(error) => model.notice = Some(Notice::error(format!("the ray {error}"))),
        }
    }

    /// Draws the panel, docked at the screen's right, when it is open: the plot beside it keeps
    /// the profile that follows the ray in sight, with nothing drawn over it.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        if !self.open {
            self.running = None;
            return;
        }
        self.pump();
        if self.is_running() {
            ui.ctx().request_repaint();
        }
        let screen = ui.ctx().content_rect().size();
        // A third of the screen on a wide one; on a compact one, what the plot can spare.
        let (width, most) = if model.compact {
            ((screen.x * 0.26).max(250.0), (screen.x * 0.4).max(300.0))
        } else {
            (
                (screen.x * 0.3).clamp(300.0, 520.0),
                (screen.x * 0.45).max(320.0),
            )
        };
        egui::Panel::right(WINDOW_ID)
            .resizable(true)
            .default_size(width)
            .size_range(250.0..=most)
            .show(ui, |ui| {
                // The close button at the right, the title wrapping in what it leaves.
                egui::containers::Sides::new()
                    .shrink_left()
                    .wrap_mode(egui::TextWrapMode::Wrap)
                    .show(
                        ui,
                        |ui| {
                            ui.label(
                                egui::RichText::new("A ray through a density grid")
                                    .heading()
                                    .size(18.0),
                            );
                        },
                        |ui| {
                            if ui
                                .button("close")
                                .on_hover_text(
                                    "Close the volume panel (View, Volume opens it again)",
                                )
                                .clicked()
                            {
                                self.open = false;
                            }
                        },
                    );
                ui.separator();
                // A panel too small for the view and its figures scrolls, and says so.
                let room = ui.available_height();
                // Its bar inside the panel's width: a bar beside the content grew the panel
                // by its width each frame.
                let bar = ui.spacing().scroll.allocated_width();
                let scroll = egui::ScrollArea::vertical()
                    .id_salt("volume panel")
                    .max_width(ui.available_width() - bar);
                super::scroll_note::scroll_with_note_ui(ui, scroll, room, |ui| {
                    self.contents_ui(ui, model);
                });
            });
    }

    /// Takes a finished cost map.
    fn pump(&mut self) {
        let Some(running) = &self.running else {
            return;
        };
        let Some(job) = &running.job else {
            self.running = None;
            return;
        };
        match job.try_recv() {
            Ok(Some(map)) => {
                self.cost = Some((self.axis, self.structure(), map));
                self.texture = None;
                self.running = None;
            }
            Ok(None) | Err(std::sync::mpsc::TryRecvError::Disconnected) => self.running = None,
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
        }
    }

    /// Starts the cost map of the current axis and structure.
    fn start_cost_map(&mut self) {
        let Some(source) = &self.source else {
            return;
        };
        let grid = Arc::clone(&source.grid);
        let (axis, structure) = (self.axis, self.structure());
        let [u, v] = axis.others();
        let size = [grid.resolution()[u], grid.resolution()[v]];
        let done = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&done);
        let job = BackgroundJob::spawn("nullscope-cost-map", move |control, sender| {
            let map = cost_map(&grid, axis, structure, size, &counter, control.stop);
            let _ = sender.send(map.ok().flatten());
        });
        self.running = Some(CostJob {
            job,
            done,
            rows: size[1],
        });
    }

    fn contents_ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        if self.source.is_none() {
            ui.label(
                "No density grid is loaded. Open a Mitsuba .vol or an OpenVDB .vdb file from \
                 the command line (nullscope open CLOUD.vol --ray X0,Y0,Z0:X1,Y1,Z1), or take \
                 the example cloud that comes with nullscope (cloud.vol, 64³):",
            );
            ui.horizontal_wrapped(|ui| {
                if ui.button("Open the example cloud").clicked() {
                    self.load_shipped_cloud(model);
                }
                if ui.button("Open a .vol or .vdb file...").clicked() {
                    model.file_request = Some(super::model::FileRequest::OpenVolume);
                }
            });
            return;
        }
        self.controls_ui(ui, model);
        // The texts under the view laid out first, so that the view takes the room they leave.
        let width = ui.available_width();
        let galley_at =
            |ui: &egui::Ui, text: String, style: egui::TextStyle, width: f32| {
                egui::WidgetText::from(egui::RichText::new(text).text_style(style.clone()))
                    .into_galley(ui, Some(egui::TextWrapMode::Wrap), width, style)
            };
        let spacing = ui.spacing().item_spacing.y;
        let indent = ui.spacing().indent;
        let legend = galley_at(ui, self.legend_text(), egui::TextStyle::Small, width);
        // The ray's figures at the body's size, for a projector: a few short lines, and their
        // detail folded under them. Each as wide as its header's indented body.
        let figures = galley_at(
            ui,
            self.figures_text(model),
            egui::TextStyle::Body,
            (width - indent).max(80.0),
        );
        let detail = galley_at(
            ui,
            self.figures_detail(model),
            egui::TextStyle::Body,
            (width - 2.0 * indent).max(80.0),
        );
        let table = self.show_majorants.then(|| {
            galley_at(
                ui,
                self.majorants_text(model),
                egui::TextStyle::Small,
                width,
            )
        });
        // The ray's figures fold away, folded at first on a compact screen: the view then keeps
        // the room. Their detail is folded at first everywhere.
        let figures_state = egui::collapsing_header::CollapsingState::load_with_default_open(
            ui.ctx(),
            ui.make_persistent_id("volume figures"),
            !model.compact,
        );
        let detail_state = egui::collapsing_header::CollapsingState::load_with_default_open(
            ui.ctx(),
            ui.make_persistent_id("volume figures detail"),
            false,
        );
        // A header, and a body where open, each with the spacing after it.
        let header = ui.spacing().interact_size.y + spacing;
        let figures_height = if figures_state.is_open() {
            let detail_height = if detail_state.is_open() {
                detail.size().y + spacing
            } else {
                0.0
            };
            header + figures.size().y + spacing + header + detail_height + spacing
        } else {
            header
        };
        let below = legend.size().y
            + figures_height
            + table.as_ref().map_or(0.0, |table| table.size().y + spacing)
            + COLOUR_BAR
            + ui.text_style_height(&egui::TextStyle::Small)
            + 3.0 * spacing;
        self.view_ui(ui, model, below);
        // Both bars dark at the left and bright at the right: the density map's brightest is
        // the densest, the cost map's the most wasted work (tightness 0), as its ends say.
        let ends = match self.overlay {
            Overlay::Density => [
                "0".to_owned(),
                nullscope_core::describe::number(f64::from(self.texture_max)),
            ],
            Overlay::CostMap => ["tight (1)".to_owned(), "wasted work (0)".to_owned()],
        };
        colour_bar_ui(ui, &ends);
        ui.label(legend);
        figures_state
            .show_header(ui, |ui| {
                ui.label("the ray's figures");
            })
            .body(|ui| {
                ui.label(figures);
                detail_state
                    .show_header(ui, |ui| {
                        ui.label("more detail");
                    })
                    .body(|ui| ui.label(detail));
            });
        if let Some(table) = table {
            ui.label(table);
        }
    }

    fn controls_ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let before = (self.kind, self.cells, self.scale.to_bits());
        let axis_name = self.axis.name();
        ui.horizontal(|ui| {
            ui.label("look along");
            for axis in [Axis::X, Axis::Y, Axis::Z] {
                ui.selectable_value(&mut self.axis, axis, axis.name());
            }
        });
        ui.horizontal(|ui| {
            ui.label("show");
            ui.selectable_value(&mut self.overlay, Overlay::Density, "density")
                .on_hover_text(
                    "The grid's density: μt per unit length (times the factor below), seen \
                     along the axis",
                );
            ui.selectable_value(&mut self.overlay, Overlay::CostMap, "cost map")
                .on_hover_text(
                    "For one ray per pixel along the axis: ∫μt / ∫μmaj, the share of tentative \
                     collisions that are real under the majorant below",
                );
        });
        if self.overlay == Overlay::Density {
            ui.horizontal(|ui| {
                ui.label("each pixel:").on_hover_text(format!(
                    "What each pixel shows of its column of voxels along {axis_name}"
                ));
                ui.selectable_value(&mut self.fold, Fold::Max, "largest μt")
                    .on_hover_text(format!(
                        "The largest density along the pixel's column along {axis_name}"
                    ));
                ui.selectable_value(&mut self.fold, Fold::Sum, "∫μt")
                    .on_hover_text(format!(
                        "The optical depth through the pixel's column, ∫μt along {axis_name}"
                    ));
            });
        }
        ui.horizontal(|ui| {
            ui.label("majorant μmaj");
            egui::ComboBox::from_id_salt("volume majorant")
                .selected_text(match self.kind {
                    StructureKind::Global => "global maximum",
                    StructureKind::Grid => "majorant grid",
                    StructureKind::Fitted => "fitted along the ray",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut self.kind, StructureKind::Global, "global maximum")
                        .on_hover_text("The grid's largest value everywhere (Mitsuba 3)");
                    ui.selectable_value(&mut self.kind, StructureKind::Grid, "majorant grid")
                        .on_hover_text(
                            "pbrt-v4's grid of N³ cells over the box, each the largest density \
                             its lookups reach, walked along the ray by a 3D DDA",
                        );
                    ui.selectable_value(
                        &mut self.kind,
                        StructureKind::Fitted,
                        "fitted along the ray",
                    )
                    .on_hover_text("N equal cells along this ray, each its largest μt");
                });
        });
        ui.horizontal(|ui| {
            if self.kind != StructureKind::Global {
                let label = ui.label(if self.kind == StructureKind::Grid {
                    "N³ cells, N"
                } else {
                    "N cells, N"
                });
                ui.add(egui::DragValue::new(&mut self.cells).range(1..=256))
                    .labelled_by(label.id)
                    .on_hover_text("The majorant's cells: N per axis for the grid");
                ui.separator();
            }
            let label = ui.label("density ×");
            ui.add(
                egui::DragValue::new(&mut self.scale)
                    .range(0.01..=100.0)
                    .speed(0.02),
            )
            .labelled_by(label.id)
            .on_hover_text("A factor on the grid's density, as a renderer's `scale`");
        });
        ui.checkbox(
            &mut self.show_majorants,
            "compare four majorants on this ray",
        )
        .on_hover_text(
            "The majorants renderers build on this ray, side by side by the closed forms: \
                 ∫μmaj, tightness, cells crossed, and each estimator's variance × lookups",
        );
        if before != (self.kind, self.cells, self.scale.to_bits()) {
            self.apply(model, None);
            self.cost = None;
            self.texture = None;
        }
        let wanted = self.overlay == Overlay::CostMap
            && !self.is_running()
            && self.cost.as_ref().is_none_or(|(axis, structure, _)| {
                (*axis, *structure) != (self.axis, self.structure())
            });
        if wanted {
            self.start_cost_map();
        }
    }

    /// The image with the ray on it; its two ends drag.
    fn view_ui(&mut self, ui: &mut egui::Ui, model: &mut Model, below: f32) {
        let Some(source) = &self.source else {
            return;
        };
        let grid = Arc::clone(&source.grid);
        let [u, v] = self.axis.others();
        let (min, max) = (grid.min(), grid.max());
        let extent = max - min;
        // The box with a margin, so that the ray's ends can lie outside it.
        // A margin round the box, room for the axes' names and for the ray's ends outside it.
        let small_height = ui.text_style_height(&egui::TextStyle::Small);
        let margin = (small_height + 6.0).max(16.0);
        let room = ui.available_size() - egui::vec2(0.0, below);
        let aspect = (extent[u] / extent[v]) as f32;
        let image_height = ((room.x - 2.0 * margin) / aspect)
            .min(room.y - 2.0 * margin)
            .max(60.0);
        let size = egui::vec2(
            image_height * aspect + 2.0 * margin,
            image_height + 2.0 * margin,
        );
        let (response, painter) = ui.allocate_painter(size, egui::Sense::click_and_drag());
        let outer = response.rect;
        let image_rect = outer.shrink(margin);
        let to_screen = |p: DVec3| {
            egui::pos2(
                image_rect.left() + ((p[u] - min[u]) / extent[u]) as f32 * image_rect.width(),
                image_rect.bottom() - ((p[v] - min[v]) / extent[v]) as f32 * image_rect.height(),
            )
        };
        let to_world = |screen: egui::Pos2, keep: DVec3| {
            let mut p = keep;
            p[u] =
                min[u] + f64::from((screen.x - image_rect.left()) / image_rect.width()) * extent[u];
            p[v] = min[v]
                + f64::from((image_rect.bottom() - screen.y) / image_rect.height()) * extent[v];
            p
        };
        painter.rect_filled(outer, 0.0, ui.visuals().extreme_bg_color);
        let texture = self.texture_for(ui.ctx(), &grid);
        if let Some(texture) = texture {
            painter.image(
                texture.id(),
                image_rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
        painter.rect_stroke(
            image_rect,
            0.0,
            egui::Stroke::new(1.0, palette::STROKE),
            egui::StrokeKind::Outside,
        );
        // Axis names at the box's corners.
        let small = egui::TextStyle::Small.resolve(ui.style());
        painter.text(
            image_rect.right_bottom() + egui::vec2(0.0, 2.0),
            egui::Align2::RIGHT_TOP,
            ["x", "y", "z"][u],
            small.clone(),
            palette::STROKE,
        );
        painter.text(
            image_rect.left_top() - egui::vec2(0.0, 2.0),
            egui::Align2::LEFT_BOTTOM,
            ["x", "y", "z"][v],
            small.clone(),
            palette::STROKE,
        );
        // The ray, and its ends A (start) and B (end).
        let (a, b) = (to_screen(self.ray.from), to_screen(self.ray.to));
        self.last_ends = Some([a, b]);
        // Black under white: seen on the colour map's dark and bright ends alike.
        painter.line_segment([a, b], egui::Stroke::new(4.0, egui::Color32::BLACK));
        painter.line_segment([a, b], egui::Stroke::new(2.0, egui::Color32::WHITE));
        let handle = 7.0;
        for (point, name) in [(a, "A"), (b, "B")] {
            painter.circle(
                point,
                handle,
                egui::Color32::WHITE,
                egui::Stroke::new(2.0, egui::Color32::BLACK),
            );
            // The end's name on a white patch, off the line, on the side of the view's middle
            // so that it stays inside the view.
            let label = painter.layout_no_wrap(
                name.to_owned(),
                egui::TextStyle::Body.resolve(ui.style()),
                egui::Color32::BLACK,
            );
            let size = label.size();
            let dx = if point.x > outer.center().x {
                -handle - 2.0 - size.x
            } else {
                handle + 2.0
            };
            let dy = if point.y > outer.center().y {
                -handle - 2.0 - size.y
            } else {
                handle + 2.0
            };
            let at = egui::Rect::from_min_size(point + egui::vec2(dx, dy), size);
            let at = at.translate(egui::vec2(
                (outer.left() - at.left()).max(0.0) + (outer.right() - at.right()).min(0.0),
                (outer.top() - at.top()).max(0.0) + (outer.bottom() - at.bottom()).min(0.0),
            ));
            painter.rect_filled(at.expand(1.5), 2.0, egui::Color32::WHITE);
            painter.galley(at.min, label, egui::Color32::BLACK);
        }
        // Where the press began: a drag starts only once the pointer has moved some way.
        let pressed_at = ui.input(|input| input.pointer.press_origin());
        if response.drag_started()
            && let Some(pointer) = pressed_at.or(response.interact_pointer_pos())
        {
            let (da, db) = (pointer.distance(a), pointer.distance(b));
            self.dragging = if da.min(db) <= 3.0 * handle {
                Some(if da <= db { End::From } else { End::To })
            } else {
                None
            };
        }
        if let (Some(end), Some(pointer)) = (self.dragging, response.interact_pointer_pos())
            && response.dragged()
        {
            let pointer = pointer.clamp(outer.min, outer.max);
            let moved = match end {
                End::From => to_world(pointer, self.ray.from),
                End::To => to_world(pointer, self.ray.to),
            };
            let previous = self.ray;
            match end {
                End::From => self.ray.from = moved,
                End::To => self.ray.to = moved,
            }
            if self.ray != previous {
                if grid.clip(&self.ray).is_ok() {
                    self.apply(model, Some("move the ray"));
                } else {
                    // A ray that leaves the box is not taken: the end stays where it last hit.
                    self.ray = previous;
                }
            }
        }
        if response.drag_stopped() {
            self.dragging = None;
            model.end_gesture();
        }
        let hovered_end = response
            .hover_pos()
            .is_some_and(|pointer| pointer.distance(a).min(pointer.distance(b)) <= 3.0 * handle);
        if hovered_end || self.dragging.is_some() {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
        }
        response.on_hover_text(
            "Drag A (where the ray starts) or B (where it ends) to move the ray; the plot and \
             the walks follow it",
        );
    }

    /// The image's texture, made again when what it shows has changed.
    fn texture_for(
        &mut self,
        ctx: &egui::Context,
        grid: &DensityGrid,
    ) -> Option<egui::TextureHandle> {
        let cost_id = self
            .cost
            .as_ref()
            .map_or(0, |(_, _, map)| map.efficiency.len());
        let key = (self.axis, self.fold, self.overlay, cost_id);
        if let Some((made, texture)) = &self.texture
            && *made == key
        {
            return Some(texture.clone());
        }
        let image = match self.overlay {
            Overlay::Density => {
                let folded = projection(grid, self.axis, self.fold);
                self.texture_max = folded.max;
                let scale = if folded.max > 0.0 {
                    1.0 / folded.max
                } else {
                    0.0
                };
                colour_image(folded.width, folded.height, &folded.values, |value| {
                    viridis(value * scale)
                })
            }
            Overlay::CostMap => {
                let (axis, _, map) = self.cost.as_ref()?;
                if *axis != self.axis {
                    return None;
                }
                self.texture_max = 1.0;
                // A cost map: bright where work is wasted (tightness 0), dark where none is.
                colour_image(map.width, map.height, &map.efficiency, |value| {
                    if value.is_nan() {
                        egui::Color32::from_gray(235)
                    } else {
                        viridis(1.0 - value)
                    }
                })
            }
        };
        let texture = ctx.load_texture("volume view", image, egui::TextureOptions::NEAREST);
        self.texture = Some((key, texture.clone()));
        Some(texture)
    }

    /// What the colours of the view mean, or how far the cost map has come.
    fn legend_text(&self) -> String {
        let axis = self.axis.name();
        let max = nullscope_core::describe::number(f64::from(self.texture_max));
        match self.overlay {
            Overlay::Density => match self.fold {
                Fold::Max => format!(
                    "colour: the largest density μt along {axis}, from 0 (dark) to {max} \
                     (bright), per unit length"
                ),
                Fold::Sum => format!(
                    "colour: the optical depth ∫μt along {axis} through the box, from 0 (dark) \
                     to {max} (bright)"
                ),
            },
            Overlay::CostMap => match (&self.running, &self.cost) {
                (Some(running), _) => format!(
                    "computing the cost map: {} of {} rows",
                    running.done.load(Ordering::Relaxed),
                    running.rows
                ),
                (None, Some((_, structure, map))) => format!(
                    "colour: the tightness ∫μt / ∫μmaj of each pixel's own ray, straight along \
                     {axis} (not the ray A to B), under the {}: bright where work is wasted \
                     (0: every tentative collision null), dark where it is tight (1: every one \
                     real); all these rays together {:.2}; grey: no density on the ray",
                    structure.name(),
                    map.overall
                ),
                (None, None) => "the cost map could not be computed".to_owned(),
            },
        }
    }

    /// The majorants renderers build on the ray on screen, side by side (made again once the ray
    /// rests, not while it is dragged).
    fn majorants_text(&mut self, model: &Model) -> String {
        let Some(source) = &self.source else {
            return String::new();
        };
        let key = format!("{} {} {}", self.ray.to_text(), self.scale, self.cells);
        let stale = self.majorants.as_ref().is_none_or(|(made, _)| *made != key);
        if stale && self.dragging.is_none() {
            let cells = self.cells.max(1);
            let finer = (cells * 4).min(nullscope_core::grid::MAX_MAJORANT_RESOLUTION);
            let structures = [
                VolumeMajorant::Global,
                VolumeMajorant::Grid(cells),
                VolumeMajorant::Grid(finer),
                VolumeMajorant::Fitted(cells.max(2) * 2),
            ];
            let rows = nullscope_core::volume::compare_majorants(
                &source.grid,
                &self.ray,
                self.scale,
                &structures,
                model.doc().file(),
            )
            .unwrap_or_default();
            self.majorants = Some((key, rows));
        }
        let Some((_, rows)) = &self.majorants else {
            return String::new();
        };
        let mut text = String::from(
            "On this ray, by the closed forms (variance of one walk × its lookups of μt: lower is \
             better):",
        );
        for row in rows {
            text.push_str(&format!(
                "\n{}: ∫μmaj = {:.2}, tightness {:.2}, {} cell(s) crossed",
                row.majorant, row.integral, row.efficiency, row.cells_crossed
            ));
            for method in &row.methods {
                text.push_str(&format!(
                    "; {} {:.3}",
                    method.method, method.variance_times_cost
                ));
            }
        }
        text
    }

    /// The ray's main figures, one short line each: its length in the box, its transmittance
    /// and optical depth, its majorant's tightness and integral ([`Self::figures_detail`] says
    /// what they are).
    fn figures_text(&self, model: &Model) -> String {
        let number = nullscope_core::describe::number;
        let derived = model.doc().derived();
        let diagnostics = model.doc().setup().diagnostics();
        format!(
            "L = {} inside the box\nT(L) = {} (τ = {})\ntightness {:.2} (∫μmaj = {})",
            number(derived.scene.file.length),
            number(derived.exact_transmittance()),
            optical_depths(model),
            diagnostics.efficiency,
            number(diagnostics.integral),
        )
    }

    /// The detail of the ray's figures, folded under them: what the view shows of the box and
    /// the ray, and what each figure is.
    fn figures_detail(&self, model: &Model) -> String {
        let number = nullscope_core::describe::number;
        let derived = model.doc().derived();
        let (t_entry, cells) = self.crossing.unwrap_or((0.0, 0));
        let axis = self.axis.name();
        let [u, v] = self.axis.others();
        let names = ["x", "y", "z"];
        let view = self.source.as_ref().map_or(String::new(), |source| {
            let (min, max) = (source.grid.min(), source.grid.max());
            format!(
                "The view looks along {axis}: {} from {} to {} to the right, {} from {} to {} \
                 upward. ",
                names[u],
                short_number(min[u]),
                short_number(max[u]),
                names[v],
                short_number(min[v]),
                short_number(max[v])
            )
        });
        let transmittance = if derived.scene.media.is_chromatic() {
            "T(L) is the mean of e^(−τ) over r, g and b (τ for each, in that order)"
        } else {
            "T(L) = e^(−τ)"
        };
        format!(
            "{view}The ray from A to B is in 3D: the view does not show its part along {axis}. \
             In world units, it enters the box {} after A, and L is its length inside the box. \
             τ = ∫μt along it, and {transmittance}. The majorant μmaj is the {}, {cells} \
             cell(s) crossed; the tightness is ∫μt/∫μmaj, the share of tentative collisions \
             that are real.",
            number(t_entry),
            self.structure().name(),
        )
    }
}

/// The height of the colour bar.
const COLOUR_BAR: f32 = 8.0;

/// τ of each channel's medium of the scene on screen, from the core (one for a grey grid), as
/// `2.09 / 2.1 / 2.2`.
fn optical_depths(model: &Model) -> String {
    model
        .doc()
        .derived()
        .scene
        .media
        .as_slice()
        .iter()
        .map(|medium| nullscope_core::describe::number(medium.total_optical_depth()))
        .collect::<Vec<_>>()
        .join(" / ")
}

/// A coordinate in a few characters: `-1`, `0.25`, `1.333`.
fn short_number(value: f64) -> String {
    let text = format!("{value:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

/// A horizontal bar of the colour map, dark at the left to bright at the right (for either
/// map: the density's 0 to its largest, the cost map's tight to wasted work), with what its
/// two ends mean under them.
fn colour_bar_ui(ui: &mut egui::Ui, ends: &[String; 2]) {
    let small = egui::TextStyle::Small.resolve(ui.style());
    let text_height = ui.text_style_height(&egui::TextStyle::Small);
    let (whole, _) = ui.allocate_exact_size(
        egui::vec2(ui.available_width().min(240.0), COLOUR_BAR + text_height),
        egui::Sense::hover(),
    );
    let rect = egui::Rect::from_min_size(whole.min, egui::vec2(whole.width(), COLOUR_BAR));
    // The values at its two ends, under them.
    let color = ui.visuals().text_color();
    ui.painter().text(
        rect.left_bottom(),
        egui::Align2::LEFT_TOP,
        &ends[0],
        small.clone(),
        color,
    );
    ui.painter().text(
        rect.right_bottom(),
        egui::Align2::RIGHT_TOP,
        &ends[1],
        small,
        color,
    );
    let steps = 48;
    for k in 0..steps {
        let x0 = rect.left() + rect.width() * k as f32 / steps as f32;
        let x1 = rect.left() + rect.width() * (k + 1) as f32 / steps as f32;
        ui.painter().rect_filled(
            egui::Rect::from_x_y_ranges(x0..=x1, rect.y_range()),
            0.0,
            viridis(k as f32 / (steps - 1) as f32),
        );
    }
}

/// An image of `width × height` values, row 0 at the bottom (the least coordinate).
fn colour_image(
    width: usize,
    height: usize,
    values: &[f32],
    colour: impl Fn(f32) -> egui::Color32,
) -> egui::ColorImage {
    let mut pixels = Vec::with_capacity(width * height);
    for row in (0..height).rev() {
        for column in 0..width {
            pixels.push(colour(values[row * width + column]));
        }
    }
    egui::ColorImage::new([width, height], pixels)
}

/// A perceptually even colour map from dark violet (0) to yellow (1), viridis's five stops.
pub fn viridis(value: f32) -> egui::Color32 {
    const STOPS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = value.clamp(0.0, 1.0) * 4.0;
    let index = (x.floor() as usize).min(3);
    let f = x - index as f32;
    let [a, b] = [STOPS[index], STOPS[index + 1]];
    let channel = |k: usize| (a[k] + (b[k] - a[k]) * f).round() as u8;
    egui::Color32::from_rgb(channel(0), channel(1), channel(2))
}
