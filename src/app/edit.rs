#![forbid(unsafe_code)]
//! Edits of a scene description, as the plot and the side panel make them. Each returns the
//! edited [`SceneFile`]; the core then decides whether it is valid.

use nullscope_core::{ComponentSpec, MajorantSpec, Media, Medium, SceneFile};

/// Points a converted component is sampled at.
pub const CONVERSION_POINTS: usize = 33;

/// Samples component `index` of `medium` into a piecewise-linear profile.
pub fn sampled_points(medium: &Medium, index: usize, points: usize) -> Vec<[f64; 2]> {
    let length = medium.length();
    let Some(component) = medium.components().get(index) else {
        return Vec::new();
    };
    let points = points.max(2);
    (0..points)
        .map(|i| {
            let t = length * i as f64 / (points - 1) as f64;
            [t, component.sigma_t(t).max(0.0)]
        })
        .collect()
}

/// `file` with component `index` turned into points, sampled from `media` (a no-op for a
/// component that is already piecewise linear, and for a chromatic one, which has no grey points
/// to become).
pub fn to_points(file: &SceneFile, media: &Media, index: usize) -> SceneFile {
    let mut file = file.clone();
    if let Some(component) = file.extinction.get_mut(index)
        && !matches!(component, ComponentSpec::PiecewiseLinear(_))
        && !component.is_chromatic()
    {
        // A grey component is the same in every channel: any channel samples it.
        let points = sampled_points(media.channel(0), index, CONVERSION_POINTS);
        *component = ComponentSpec::PiecewiseLinear(points);
    }
    file
}

/// The points of component `index`, if it is piecewise linear.
pub fn points(file: &SceneFile, index: usize) -> Option<&[[f64; 2]]> {
    match file.extinction.get(index) {
        Some(ComponentSpec::PiecewiseLinear(points)) => Some(points),
        _ => None,
    }
}

fn points_mut(file: &mut SceneFile, index: usize) -> Option<&mut Vec<[f64; 2]>> {
    match file.extinction.get_mut(index) {
        Some(ComponentSpec::PiecewiseLinear(points)) => Some(points),
        _ => None,
    }
}

/// Moves point `point` of component `index` to `(t, μ)`, kept between its neighbours (so the
/// points stay sorted), inside `[0, L]` and at `μ ≥ 0`.
pub fn move_point(file: &SceneFile, index: usize, point: usize, t: f64, mu: f64) -> SceneFile {
    let mut file = file.clone();
    let length = file.length;
    if let Some(points) = points_mut(&mut file, index)
        && point < points.len()
    {
        let low = if point == 0 {
            0.0
        } else {
            points[point - 1][0]
        };
        let high = points.get(point + 1).map_or(length, |next| next[0]);
        let t = if t.is_finite() { t } else { points[point][0] };
        let mu = if mu.is_finite() { mu } else { points[point][1] };
        points[point] = [t.clamp(low.min(high), high.max(low)), mu.max(0.0)];
    }
    file
}

/// Adds a point `(t, μ)` to component `index`, in order. Returns the edit and the new point's
/// index.
pub fn add_point(file: &SceneFile, index: usize, t: f64, mu: f64) -> Option<(SceneFile, usize)> {
    let mut file = file.clone();
    let length = file.length;
    let points = points_mut(&mut file, index)?;
    let t = t.clamp(0.0, length);
    let position = points.partition_point(|point| point[0] <= t);
    points.insert(position, [t, mu.max(0.0)]);
    Some((file, position))
}

/// Removes point `point` of component `index` (a profile keeps at least two points).
pub fn remove_point(file: &SceneFile, index: usize, point: usize) -> Option<SceneFile> {
    let mut file = file.clone();
    let points = points_mut(&mut file, index)?;
    if points.len() <= 2 || point >= points.len() {
        return None;
    }
    points.remove(point);
    Some(file)
}

/// Sets a homogeneous component's level.
pub fn set_level(file: &SceneFile, index: usize, mu: f64) -> SceneFile {
    let mut file = file.clone();
    if let Some(ComponentSpec::Homogeneous(level)) = file.extinction.get_mut(index)
        && mu.is_finite()
    {
        *level = mu.max(0.0);
    }
    file
}

/// The smallest majorant the app lets a drag set: zero samples no collision at all.
pub const MIN_MAJORANT: f64 = 1e-3;

/// Sets a constant majorant.
pub fn set_majorant_constant(file: &SceneFile, value: f64) -> SceneFile {
    let mut file = file.clone();
    if value.is_finite() {
        file.majorant = MajorantSpec::Constant(value.max(MIN_MAJORANT));
    }
    file
}

/// Sets one cell's level; a fitted grid becomes explicit cells (`current` holds the values it
/// fitted).
pub fn set_majorant_cell(file: &SceneFile, current: &[f64], cell: usize, value: f64) -> SceneFile {
    let mut file = file.clone();
    // A renderer's segments keep their edges: only the level changes.
    if let MajorantSpec::Segments(segments) = &mut file.majorant {
        if let Some(segment) = segments.get_mut(cell)
            && value.is_finite()
        {
            segment[2] = value.max(0.0);
        }
        return file;
    }
    let mut values = match &file.majorant {
        MajorantSpec::Cells(values) => values.clone(),
        _ => current.to_vec(),
    };
    if let Some(slot) = values.get_mut(cell)
        && value.is_finite()
    {
        *slot = value.max(0.0);
    }
    file.majorant = MajorantSpec::Cells(values);
    file
}

/// Resamples a freehand stroke of `(t, μ)` positions to profile points about `spacing` apart,
/// sorted by `t`, with `μ ≥ 0` and `t` in `[0, length]`. Repeated or backward positions are
/// averaged: the stroke is a function of `t`.
pub fn resample_stroke(stroke: &[[f64; 2]], length: f64, spacing: f64) -> Vec<[f64; 2]> {
    let mut sorted: Vec<[f64; 2]> = stroke
        .iter()
        .filter(|point| point[0].is_finite() && point[1].is_finite())
        .map(|point| [point[0].clamp(0.0, length), point[1].max(0.0)])
        .collect();
    sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let (Some(first), Some(last)) = (sorted.first(), sorted.last()) else {
        return Vec::new();
    };
    let (t0, t1) = (first[0], last[0]);
    if t1 - t0 <= 0.0 || spacing <= 0.0 {
        return Vec::new();
    }
    let count = (((t1 - t0) / spacing).ceil() as usize).clamp(1, 4096) + 1;
    (0..count)
        .map(|k| {
            let t = t0 + (t1 - t0) * k as f64 / (count - 1) as f64;
            [t, stroke_value(&sorted, t, 0.5 * spacing)]
        })
        .collect()
}

/// The stroke's value at `t`: the mean of the positions within `radius`, else the linear
/// interpolation of the two around it.
fn stroke_value(sorted: &[[f64; 2]], t: f64, radius: f64) -> f64 {
    let near: Vec<f64> = sorted
        .iter()
        .filter(|point| (point[0] - t).abs() <= radius)
        .map(|point| point[1])
        .collect();
    if !near.is_empty() {
        return near.iter().sum::<f64>() / near.len() as f64;
    }
    let after = sorted.partition_point(|point| point[0] < t);
    match (after.checked_sub(1).map(|i| sorted[i]), sorted.get(after)) {
        (Some(a), Some(b)) if b[0] > a[0] => a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0]),
        (Some(a), _) => a[1],
        (None, Some(b)) => b[1],
        (None, None) => 0.0,
    }
}

/// Paints `stroke` into component `index` (converted to points first if need be): the points
/// under the stroke's span are replaced by the resampled stroke.
pub fn paint(file: &SceneFile, media: &Media, index: usize, stroke: &[[f64; 2]]) -> SceneFile {
    let length = file.length;
    let painted = resample_stroke(stroke, length, length / 64.0);
    let (Some(first), Some(last)) = (painted.first(), painted.last()) else {
        return file.clone();
    };
    let (t0, t1) = (first[0], last[0]);
    let mut file = to_points(file, media, index);
    if let Some(points) = points_mut(&mut file, index) {
        let mut merged: Vec<[f64; 2]> = points
            .iter()
            .copied()
            .filter(|point| point[0] < t0 || point[0] > t1)
            .collect();
        merged.extend(painted);
        merged.sort_by(|a, b| a[0].total_cmp(&b[0]));
        *points = merged;
    }
    file
}

/// The majorant made tight over every channel of `media`, keeping its kind and cell count.
pub fn fit_tight(file: &SceneFile, media: &Media) -> SceneFile {
    let channels = media.as_slice();
    let mut file = file.clone();
    file.majorant = match &file.majorant {
        MajorantSpec::Constant(_) => {
            let fitted = nullscope_core::Majorant::fit_over(channels, 1, 1.0);
            MajorantSpec::Constant(
                fitted
                    .function
                    .values()
                    .first()
                    .copied()
                    .unwrap_or(1.0)
                    .max(MIN_MAJORANT),
            )
        }
        MajorantSpec::Grid { cells, .. } => MajorantSpec::Grid {
            cells: *cells,
            scale: 1.0,
        },
        MajorantSpec::Cells(values) => {
            let fitted = nullscope_core::Majorant::fit_over(channels, values.len().max(1), 1.0);
            MajorantSpec::Cells(fitted.function.values().to_vec())
        }
        // Each segment fitted to the maximum of μt in it, on its own edges.
        MajorantSpec::Segments(segments) => MajorantSpec::Segments(
            segments
                .iter()
                .map(|&[t_min, t_max, _]| {
                    let top = channels
                        .iter()
                        .map(|medium| medium.max_on(t_min, t_max).0)
                        .fold(0.0, f64::max);
                    [t_min, t_max, top]
                })
                .collect(),
        ),
    };
    file
}
