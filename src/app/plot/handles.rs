#![forbid(unsafe_code)]
//! What can be dragged in the plot, what dragging it edits, and adding and removing points.

use egui::Pos2;
use egui_plot::{PlotPoint, PlotTransform};

use crate::app::edit;
use crate::app::model::{Model, Notice};
use nullscope_core::{ComponentSpec, MajorantSpec, SceneFile, Setup};

/// Pixels within which a handle is grabbed.
const GRAB_RADIUS: f32 = 10.0;

/// Something in the plot that can be dragged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handle {
    /// A point of a piecewise-linear component.
    Point {
        /// The component.
        component: usize,
        /// The point.
        index: usize,
    },
    /// The level of a homogeneous component.
    Level {
        /// The component.
        component: usize,
    },
    /// A constant majorant.
    MajorantConstant,
    /// One cell of a grid or explicit-cell majorant.
    MajorantCell(usize),
}

/// Adds a point at `(t, mu)` to `component`, turning it into points first if it is not, and
/// selects it.
pub(super) fn add_point(
    model: &mut Model,
    component: usize,
    t: f64,
    mu: f64,
    selected: &mut Option<Handle>,
) {
    let mut file = model.doc().file().clone();
    if edit::points(&file, component).is_none() {
        file = edit::to_points(&file, &model.doc().derived().scene.media, component);
        if edit::points(&file, component).is_none() {
            model.notice = Some(Notice::info(format!(
                "component {component} gives a value per channel: edit it in the scene panel"
            )));
            return;
        }
        model.notice = Some(Notice::info(format!(
            "component {component} became points, so that it can be edited"
        )));
    }
    if let Some((edited, index)) = edit::add_point(&file, component, t, mu) {
        match model.edit(edited) {
            Ok(()) => *selected = Some(Handle::Point { component, index }),
            Err(error) => model.notice = Some(Notice::error(error)),
        }
    }
}

/// Removes the point `handle`; a profile keeps at least two.
pub(super) fn remove_point(model: &mut Model, handle: Handle, selected: &mut Option<Handle>) {
    let Handle::Point { component, index } = handle else {
        return;
    };
    match edit::remove_point(model.doc().file(), component, index) {
        Some(edited) => {
            if let Err(error) = model.edit(edited) {
                model.notice = Some(Notice::error(error));
            }
            *selected = None;
        }
        None => {
            model.notice = Some(Notice::error("a profile keeps at least two points"));
        }
    }
}

/// The scene edited by dragging `handle` to `(t, y)`.
pub(super) fn drag_edit(
    file: &SceneFile,
    setup: &Setup,
    handle: Handle,
    t: f64,
    y: f64,
) -> SceneFile {
    match handle {
        Handle::Point { component, index } => edit::move_point(file, component, index, t, y),
        Handle::Level { component } => edit::set_level(file, component, y),
        Handle::MajorantConstant => edit::set_majorant_constant(file, y),
        Handle::MajorantCell(cell) => {
            edit::set_majorant_cell(file, setup.majorant.values(), cell, y)
        }
    }
}

/// The handle under `pointer`: profile points first, then levels, then the majorant.
pub(super) fn find_handle(
    screen_from_plot: &PlotTransform,
    file: &SceneFile,
    setup: &Setup,
    active: usize,
    pointer: Pos2,
) -> Option<Handle> {
    if let Some(points) = edit::points(file, active) {
        let nearest = points
            .iter()
            .enumerate()
            .map(|(index, point)| {
                let screen =
                    screen_from_plot.position_from_point(&PlotPoint::new(point[0], point[1]));
                (index, screen.distance(pointer))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((index, distance)) = nearest
            && distance < GRAB_RADIUS
        {
            return Some(Handle::Point {
                component: active,
                index,
            });
        }
    }
    if let Some(ComponentSpec::Homogeneous(level)) = file.extinction.get(active) {
        let y = screen_from_plot.position_from_point_y(*level);
        if (y - pointer.y).abs() < GRAB_RADIUS * 0.7 {
            return Some(Handle::Level { component: active });
        }
    }
    let t = screen_from_plot.value_from_position(pointer).x;
    let majorant = &setup.majorant;
    let cell = majorant.segment_at(t.clamp(0.0, majorant.length()));
    let level = majorant.values().get(cell).copied()?;
    let y = screen_from_plot.position_from_point_y(level);
    if (y - pointer.y).abs() < GRAB_RADIUS * 0.7 {
        return Some(match file.majorant {
            MajorantSpec::Constant(_) => Handle::MajorantConstant,
            _ => Handle::MajorantCell(cell),
        });
    }
    None
}
