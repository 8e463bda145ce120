#![forbid(unsafe_code)]
//! Majorants `μ̄(t)` and control media `μc(t)`: piecewise-constant functions along the ray, how a
//! scene describes them, how they are fitted, and the diagnostics a user debugging one wants
//! (docs/theory.md §3.4).

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::media::medium::Medium;
use crate::numerics::unchecked::{DepthGuide, GuidedCells};

/// The default number of cells of a fitted grid majorant.
pub const DEFAULT_GRID_CELLS: usize = 32;

/// The most cells a grid may have.
pub const MAX_CELLS: usize = 1 << 20;

/// A piecewise-constant function on `[0, L]`: `values[i]` on `[edges[i], edges[i + 1])`.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant {
    edges: Vec<f64>,
    values: Vec<f64>,
    /// `1 / values[i]` (0 where the value is not positive), so that the walker multiplies where
    /// it would divide.
    inverse_values: Vec<f64>,
    /// `prefix[i] = ∫_0^{edges[i]}`; one entry per edge.
    prefix: Vec<f64>,
    /// Set when the edges are equally spaced: cells per unit length, for O(1) lookups.
    uniform_cells_per_length: Option<f64>,
    /// The lane kernel's lookup of the cell at a depth, for grids of at most [`GUIDED_CELLS`]
    /// cells with a positive, finite depth (empty otherwise).
    depth_guide: DepthGuide,
}

/// Grids of at most this many cells get a depth guide: the lane kernel walks them by
/// inverting their optical depth. Larger grids take the walker.
pub const GUIDED_CELLS: usize = 4096;

/// Samples of an expression per cell, at most `most`, for a function of `cells` cells: about a
/// million samples in all (at least 2 per cell), so that fitting or checking a grid of 2²⁰
/// cells takes seconds rather than minutes.
pub fn samples_per_cell(cells: usize, most: usize) -> usize {
    (most * 4096 / cells.max(1)).clamp(2, most)
}

/// Edge `i` of `count` equal cells over `[0, length]`. `length · i / count` where that is finite
/// (the long-standing rounding); for rays so long that `length · i` overflows, `length · (i /
/// count)`, which does not.
fn cell_edge(length: f64, i: usize, count: usize) -> f64 {
    let edge = length * i as f64 / count as f64;
    if edge.is_finite() {
        edge
    } else {
        length * (i as f64 / count as f64)
    }
}

impl PiecewiseConstant {
    /// `values.len()` equal cells over `[0, length]`.
    pub fn uniform(length: f64, values: Vec<f64>) -> Self {
        let count = values.len();
        let edges = (0..=count)
            .map(|i| {
                if i == count {
                    length
                } else {
                    cell_edge(length, i, count)
                }
            })
            .collect();
        let mut function = Self::with_edges(edges, values);
        function.uniform_cells_per_length = Some(count as f64 / length);
        function
    }

    /// Cells with the given edges (sorted, one more than `values`).
    ///
    /// # Panics
    ///
    /// When there is not one edge more than values (a bug in the caller).
    pub fn with_edges(edges: Vec<f64>, values: Vec<f64>) -> Self {
        debug_assert_eq!(edges.len(), values.len() + 1);
        let mut prefix = Vec::with_capacity(edges.len());
        let mut integral = 0.0;
        prefix.push(0.0);
        for (value, pair) in values.iter().zip(edges.windows(2)) {
            integral += value * (pair[1] - pair[0]);
            prefix.push(integral);
        }
        let inverse_values: Vec<f64> = values
            .iter()
            .map(|&value| if value > 0.0 { 1.0 / value } else { 0.0 })
            .collect();
        let depth_guide = DepthGuide::new(&edges, &values, &inverse_values, &prefix, GUIDED_CELLS);
        Self {
            edges,
            values,
            inverse_values,
            prefix,
            uniform_cells_per_length: None,
            depth_guide,
        }
    }

    /// Whether [`PiecewiseConstant::segment_at_depth`] answers: a grid of at most
    /// [`GUIDED_CELLS`] cells with a positive, finite `∫μ̄`.
    pub fn is_guided(&self) -> bool {
        self.depth_guide.guided().is_some()
    }

    /// The cell where the cumulative optical depth reaches `depth`, for `0 ≤ depth < ∫μ̄`: the
    /// cell `i` with `prefix[i] ≤ depth < prefix[i + 1]` (never a cell of zero majorant, whose
    /// range is empty). Depths at or past `∫μ̄` give the last cell (whatever its majorant), and
    /// a negative or NaN depth the cell of depth 0 (the first of positive majorant). `None` for
    /// a grid that is not guided ([`PiecewiseConstant::is_guided`]).
    pub fn segment_at_depth(&self, depth: f64) -> Option<usize> {
        Some(self.guided_cells()?.locate(depth).0)
    }

    /// The lane kernel's cell lookup, for a guided grid.
    #[inline(always)]
    pub(crate) fn guided_cells(&self) -> Option<GuidedCells<'_>> {
        self.depth_guide.guided()
    }

    /// The cell edges, `values().len() + 1` of them, from 0 to `L`.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }

    /// The value of each cell.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// `1 / value` of each cell, 0 where the value is not positive.
    pub fn inverse_values(&self) -> &[f64] {
        &self.inverse_values
    }

    /// `∫_0^{edges[i]}`, one entry per edge: the cumulative optical depth at each edge.
    pub fn prefix(&self) -> &[f64] {
        &self.prefix
    }

    /// The length of the domain.
    pub fn length(&self) -> f64 {
        self.edges[self.edges.len() - 1]
    }

    /// Whether it has a single cell.
    pub fn is_constant(&self) -> bool {
        self.values.len() == 1
    }

    /// The index of the cell that holds `t` (clamped to the domain).
    #[inline]
    pub fn segment_at(&self, t: f64) -> usize {
        let last = self.values.len() - 1;
        if let Some(cells_per_length) = self.uniform_cells_per_length {
            let mut index = ((t * cells_per_length) as usize).min(last);
            // Rounding of the edges: step to the cell that really holds `t`.
            if index > 0 && t < self.edges[index] {
                index -= 1;
            } else if index < last && t >= self.edges[index + 1] {
                index += 1;
            }
            return index;
        }
        self.edges[1..self.edges.len() - 1]
            .partition_point(|&edge| edge <= t)
            .min(last)
    }

    /// The value at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        self.values[self.segment_at(t)]
    }

    /// `∫_0^t`, for `t` in cell `segment`.
    #[inline(always)]
    pub fn integral_to_in(&self, t: f64, segment: usize) -> f64 {
        self.prefix[segment] + self.values[segment] * (t - self.edges[segment])
    }

    /// `∫_0^t`.
    pub fn integral_to(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.length());
        self.integral_to_in(t, self.segment_at(t))
    }

    /// `∫_0^L`.
    pub fn integral(&self) -> f64 {
        self.prefix[self.prefix.len() - 1]
    }

    /// The `t` where `∫_0^t` reaches `r`, or `None` when `r ≥ ∫_0^L` (analytic free-path sampling
    /// in a piecewise-constant medium).
    #[inline]
    pub fn invert_integral(&self, r: f64) -> Option<f64> {
        self.invert_integral_in(r).map(|(t, _)| t)
    }

    /// [`PiecewiseConstant::invert_integral`] with the cell that holds the answer (where `t`
    /// rounds onto a cell's end, the cell it came from, whose value is not 0).
    #[inline]
    pub fn invert_integral_in(&self, r: f64) -> Option<(f64, usize)> {
        if r.is_nan() || r >= self.integral() {
            return None;
        }
        let r = r.max(0.0);
        let mut segment = if self.values.len() == 1 {
            0
        } else {
            self.prefix[1..self.prefix.len() - 1].partition_point(|&depth| depth <= r)
        };
        // Skip empty cells (a zero value adds no depth).
        while self.values[segment] <= 0.0 && segment + 1 < self.values.len() {
            segment += 1;
        }
        let value = self.values[segment];
        let t = self.edges[segment] + (r - self.prefix[segment]) / value;
        Some((t.min(self.edges[segment + 1]), segment))
    }

    /// The smallest cell value.
    pub fn min_value(&self) -> f64 {
        self.values.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// `self − other`, on the union of both edge sets, each difference clamped at 0.
    pub fn clamped_difference(&self, other: &Self) -> Self {
        let mut edges: Vec<f64> = self.edges.iter().chain(&other.edges).copied().collect();
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        let values = edges
            .windows(2)
            .map(|pair| {
                let mid = 0.5 * (pair[0] + pair[1]);
                (self.eval(mid) - other.eval(mid)).max(0.0)
            })
            .collect();
        Self::with_edges(edges, values)
    }

    /// This function resampled onto other edges (each new cell takes the value at its middle).
    pub fn on_edges(&self, edges: &[f64]) -> Vec<f64> {
        edges
            .windows(2)
            .map(|pair| self.eval(0.5 * (pair[0] + pair[1])))
            .collect()
    }
}

/// A majorant as a scene describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MajorantSpec {
    /// One value along the whole ray.
    Constant(f64),
    /// `cells` equal cells, each fitted to the cell's maximum of `μt`, times `scale`.
    Grid {
        /// Number of cells.
        cells: usize,
        /// Factor on the fitted maxima: 1 is tight, above 1 is loose, below 1 does not bound.
        scale: f64,
    },
    /// Explicit per-cell values on equal cells.
    Cells(Vec<f64>),
    /// Segments `[t_min, t_max, sigma_maj]` of any width, as a renderer dumps them (pbrt-v4's
    /// `RayMajorantSegment`): sorted, each starting where the one before ends, from 0 to `L`.
    Segments(Vec<[f64; 3]>),
}

/// What is wrong with segment `index` of a majorant given as segments.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentError {
    /// The segment, counted from 0.
    pub index: usize,
    /// What is wrong with it.
    pub message: String,
}

/// Checks segments `[t_min, t_max, sigma_maj]` for a ray of `length`: finite, non-negative,
/// sorted, without gaps or overlaps, from 0 to `length` (to a relative 1e-9), not all zero, and
/// at most [`MAX_CELLS`] of them. On success, the edges and the values.
pub fn check_segments(
    segments: &[[f64; 3]],
    length: f64,
) -> Result<(Vec<f64>, Vec<f64>), SegmentError> {
    let error = |index: usize, message: String| SegmentError { index, message };
    if segments.is_empty() {
        return Err(error(0, "there are no segments".into()));
    }
    if segments.len() > MAX_CELLS {
        return Err(error(
            MAX_CELLS,
            format!(
                "there are {} segments; at most {MAX_CELLS} are allowed",
                segments.len()
            ),
        ));
    }
    let tolerance = 1e-9 * length.abs().max(f64::MIN_POSITIVE);
    let mut edges = Vec::with_capacity(segments.len() + 1);
    let mut values = Vec::with_capacity(segments.len());
    for (index, &[t_min, t_max, sigma_maj]) in segments.iter().enumerate() {
        if !(t_min.is_finite() && t_max.is_finite() && sigma_maj.is_finite()) {
            return Err(error(
                index,
                "t_min, t_max and sigma_maj must be finite".into(),
            ));
        }
        if sigma_maj < 0.0 {
            return Err(error(index, format!("sigma_maj = {sigma_maj} is negative")));
        }
        if t_max <= t_min {
            return Err(error(
                index,
                format!("t_max = {t_max} is not after t_min = {t_min}"),
            ));
        }
        match edges.last().copied() {
            None => {
                if t_min.abs() > tolerance {
                    return Err(error(
                        index,
                        format!("the first segment starts at {t_min}; it must start at 0"),
                    ));
                }
                edges.push(0.0);
            }
            Some(end) => {
                if t_min + tolerance < end {
                    let what = if t_min < segments[index - 1][0] {
                        format!(
                            "starts at {t_min}, before the segment above it ({}): segments must \
                             be sorted by t_min",
                            segments[index - 1][0]
                        )
                    } else {
                        format!(
                            "starts at {t_min}, inside the segment above it, which ends at {end}: \
                             segments must not overlap"
                        )
                    };
                    return Err(error(index, what));
                }
                if t_min > end + tolerance {
                    return Err(error(
                        index,
                        format!(
                            "starts at {t_min}, leaving a gap [{end}, {t_min}] after the segment \
                             above it: give the gap a segment (sigma_maj 0 where nothing is there)"
                        ),
                    ));
                }
            }
        }
        edges.push(t_max);
        values.push(sigma_maj);
    }
    let last = segments.len() - 1;
    let end = edges[edges.len() - 1];
    if (end - length).abs() > tolerance {
        return Err(error(
            last,
            format!("the last segment ends at {end}; it must end at the ray's length {length}"),
        ));
    }
    let edge_count = edges.len();
    edges[edge_count - 1] = length;
    if values.iter().all(|&value| value == 0.0) {
        return Err(error(
            0,
            "every segment is 0: a zero majorant samples no collision".into(),
        ));
    }
    Ok((edges, values))
}

impl Default for MajorantSpec {
    fn default() -> Self {
        Self::Grid {
            cells: DEFAULT_GRID_CELLS,
            scale: 1.0,
        }
    }
}

/// A control medium (for decomposition and residual ratio tracking) as a scene describes it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlSpec {
    /// The minimum of `μt` along the ray (the default).
    #[default]
    Minimum,
    /// One value along the whole ray.
    Constant(f64),
    /// Explicit per-cell values on equal cells.
    Cells(Vec<f64>),
}

/// A fitted majorant with its provenance.
#[derive(Clone, Debug)]
pub struct Majorant {
    /// The majorant itself.
    pub function: PiecewiseConstant,
    /// Whether a grid fit used exact maxima (piecewise-linear media) rather than sampled ones.
    pub fit_guaranteed: bool,
}

impl Majorant {
    /// Builds the majorant of `spec` for `medium`. `field` names it in errors.
    pub fn new(spec: &MajorantSpec, medium: &Medium, field: &str) -> Result<Self, SceneError> {
        Self::new_over(spec, std::slice::from_ref(medium), field)
    }

    /// Builds the one majorant of `spec` for every medium of `media` (the channels of a chromatic
    /// scene): a fitted grid takes each cell's maximum over all of them.
    pub fn new_over(
        spec: &MajorantSpec,
        media: &[Medium],
        field: &str,
    ) -> Result<Self, SceneError> {
        let length = media[0].length();
        match spec {
            MajorantSpec::Constant(value) => {
                check_positive(*value, &format!("{field}.constant"))?;
                Ok(Self {
                    function: PiecewiseConstant::uniform(length, vec![*value]),
                    fit_guaranteed: true,
                })
            }
            MajorantSpec::Grid { cells, scale } => {
                let field = format!("{field}.grid");
                if *cells == 0 || *cells > MAX_CELLS {
                    return Err(SceneError::invalid(
                        format!("{field}.cells"),
                        format!("must be between 1 and {MAX_CELLS}, got {cells}"),
                    ));
                }
                check_positive(*scale, &format!("{field}.scale"))?;
                Ok(Self::fit_over(media, *cells, *scale))
            }
            MajorantSpec::Segments(segments) => {
                let (edges, values) = check_segments(segments, length).map_err(|error| {
                    SceneError::invalid(format!("{field}.segments[{}]", error.index), error.message)
                })?;
                Ok(Self {
                    function: PiecewiseConstant::with_edges(edges, values),
                    fit_guaranteed: true,
                })
            }
            MajorantSpec::Cells(values) => {
                let function = cells_function(values, length, &format!("{field}.cells"))?;
                if values.iter().all(|&value| value == 0.0) {
                    return Err(SceneError::invalid(
                        format!("{field}.cells"),
                        "every cell is 0: a zero majorant samples no collision",
                    ));
                }
                Ok(Self {
                    function,
                    fit_guaranteed: true,
                })
            }
        }
    }

    /// A grid of `cells` equal cells, each the cell's maximum of `μt` times `scale`.
    pub fn fit(medium: &Medium, cells: usize, scale: f64) -> Self {
        Self::fit_over(std::slice::from_ref(medium), cells, scale)
    }

    /// A grid of `cells` equal cells, each the cell's maximum of `μt` over every medium of
    /// `media`, times `scale`.
    pub fn fit_over(media: &[Medium], cells: usize, scale: f64) -> Self {
        let length = media[0].length();
        let mut guaranteed = true;
        let values = (0..cells)
            .map(|i| {
                let a = cell_edge(length, i, cells);
                let b = cell_edge(length, i + 1, cells);
                let mut largest = 0.0f64;
                for medium in media {
                    let (max, exact) = medium.max_on_sampled(a, b, samples_per_cell(cells, 256));
                    guaranteed &= exact;
                    largest = largest.max(max);
                }
                scale * largest
            })
            .collect();
        Self {
            function: PiecewiseConstant::uniform(length, values),
            fit_guaranteed: guaranteed,
        }
    }
}

/// Builds the control medium of `spec` for `medium`.
pub fn control(
    spec: &ControlSpec,
    medium: &Medium,
    field: &str,
) -> Result<PiecewiseConstant, SceneError> {
    control_over(spec, std::slice::from_ref(medium), field)
}

/// Builds the one control medium of `spec` for every medium of `media`: the default is the
/// minimum over all of them.
pub fn control_over(
    spec: &ControlSpec,
    media: &[Medium],
    field: &str,
) -> Result<PiecewiseConstant, SceneError> {
    let length = media[0].length();
    match spec {
        ControlSpec::Minimum => Ok(PiecewiseConstant::uniform(
            length,
            vec![
                media
                    .iter()
                    .map(|medium| medium.min_on(0.0, length))
                    .fold(f64::INFINITY, f64::min)
                    .max(0.0),
            ],
        )),
        ControlSpec::Constant(value) => {
            let field = format!("{field}.constant");
            check_finite_non_negative(*value, &field)?;
            Ok(PiecewiseConstant::uniform(length, vec![*value]))
        }
        ControlSpec::Cells(values) => cells_function(values, length, &format!("{field}.cells")),
    }
}

fn cells_function(
    values: &[f64],
    length: f64,
    field: &str,
) -> Result<PiecewiseConstant, SceneError> {
    if values.is_empty() {
        return Err(SceneError::invalid(field, "needs at least one cell"));
    }
    if values.len() > MAX_CELLS {
        return Err(SceneError::invalid(
            field,
            format!(
                "has {} cells; at most {MAX_CELLS} are allowed",
                values.len()
            ),
        ));
    }
    for (index, value) in values.iter().enumerate() {
        check_finite_non_negative(*value, &format!("{field}[{index}]"))?;
    }
    Ok(PiecewiseConstant::uniform(length, values.to_vec()))
}

fn check_positive(value: f64, field: &str) -> Result<(), SceneError> {
    check_finite_non_negative(value, field)?;
    if value == 0.0 {
        return Err(SceneError::invalid(
            field,
            "must be greater than 0: a zero majorant samples no collision",
        ));
    }
    Ok(())
}

fn check_finite_non_negative(value: f64, field: &str) -> Result<(), SceneError> {
    if value.is_nan() {
        return Err(SceneError::invalid(field, "is NaN"));
    }
    if value.is_infinite() {
        return Err(SceneError::invalid(
            field,
            "is infinite: no step could be sampled",
        ));
    }
    if value < 0.0 {
        return Err(SceneError::invalid(
            field,
            format!("must be ≥ 0, got {value}"),
        ));
    }
    Ok(())
}

/// An interval where a piecewise-constant bound lies below `μt`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// Start of the interval.
    pub t_min: f64,
    /// End of the interval.
    pub t_max: f64,
    /// The largest `μt − μ̄` on it.
    pub deficit: f64,
}

/// Where a piecewise-constant function fails to bound `μt` from above (or, with
/// `from_below`, where it exceeds `μt`, as a control must not).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundCheck {
    /// Whether it bounds everywhere.
    pub bounding: bool,
    /// Whether the check is exact (piecewise-linear medium) rather than sampled.
    pub guaranteed: bool,
    /// The intervals where it fails, merged, in order.
    pub violations: Vec<Violation>,
    /// The largest deficit over all violations (0 when bounding).
    pub largest_deficit: f64,
}

impl BoundCheck {
    /// The violations formatted as `[1.000, 1.400], [2.000, 2.500]` (at most 4, then "…").
    pub fn intervals_text(&self) -> String {
        let mut parts: Vec<String> = self
            .violations
            .iter()
            .take(4)
            .map(|v| format!("[{:.3}, {:.3}]", v.t_min, v.t_max))
            .collect();
        if self.violations.len() > 4 {
            parts.push(format!("and {} more", self.violations.len() - 4));
        }
        parts.join(", ")
    }
}

/// Checks `bound ≥ μt` (or, with `from_below`, `bound ≤ μt`) along the ray.
pub fn check_bound(medium: &Medium, bound: &PiecewiseConstant, from_below: bool) -> BoundCheck {
    let sign = if from_below { -1.0 } else { 1.0 };
    let mut violations: Vec<Violation> = Vec::new();
    let mut push = |t_min: f64, t_max: f64, deficit: f64| {
        if let Some(last) = violations.last_mut()
            && (t_min - last.t_max).abs() <= 1e-12 * medium.length()
        {
            last.t_max = t_max;
            last.deficit = last.deficit.max(deficit);
            return;
        }
        violations.push(Violation {
            t_min,
            t_max,
            deficit,
        });
    };
    let guaranteed = medium.is_exact();
    let edges = bound.edges();
    for (cell, pair) in edges.windows(2).enumerate() {
        let (a, b) = (pair[0], pair[1]);
        let level = bound.values()[cell];
        let tolerance = 1e-9 * level.abs().max(1.0);
        if medium.is_piecewise_linear() {
            let profile = medium.linear_part();
            let first = profile.locate(a);
            for segment in &profile.segments()[first..] {
                if segment.t0 >= b {
                    break;
                }
                let start = a.max(segment.t0);
                let end = b.min(segment.t1);
                if end <= start {
                    continue;
                }
                let d_start = sign * (segment.eval(start) - level);
                let d_end = sign
                    * (if end >= segment.t1 {
                        segment.mu1
                    } else {
                        segment.eval(end)
                    } - level);
                match (d_start > tolerance, d_end > tolerance) {
                    (true, true) => push(start, end, d_start.max(d_end)),
                    (true, false) => {
                        let cross = start + (end - start) * d_start / (d_start - d_end);
                        push(start, cross, d_start);
                    }
                    (false, true) => {
                        let cross = start + (end - start) * (-d_start) / (d_end - d_start);
                        push(cross, end, d_end);
                    }
                    (false, false) => {}
                }
            }
        } else if let Some(cubic) = medium.cubic_profile() {
            // Each piece's extreme on the cell is exact; a violation spans the piece's overlap.
            for piece in &cubic.pieces()[cubic.locate(a)..] {
                if piece.t0 >= b {
                    break;
                }
                let start = a.max(piece.t0);
                let end = b.min(piece.t1);
                if end <= start {
                    continue;
                }
                let (max, min) = piece.extrema_local(start - piece.t0, end - piece.t0);
                let deficit = if from_below {
                    -(min - level)
                } else {
                    max - level
                };
                if deficit > tolerance {
                    push(start, end, deficit);
                }
            }
        } else {
            let samples = samples_per_cell(edges.len() - 1, 64);
            let step = (b - a) / samples as f64;
            for i in 0..samples {
                let t0 = a + step * i as f64;
                let mid = t0 + 0.5 * step;
                let d = [t0, mid, t0 + step * 0.999_999]
                    .iter()
                    .map(|&t| sign * (medium.sigma_t(t) - level))
                    .fold(f64::NEG_INFINITY, f64::max);
                if d > tolerance {
                    push(t0, t0 + step, d);
                }
            }
        }
    }
    let largest_deficit = violations.iter().map(|v| v.deficit).fold(0.0, f64::max);
    BoundCheck {
        bounding: violations.is_empty(),
        guaranteed,
        violations,
        largest_deficit,
    }
}

/// [`check_bound`] over every medium of `media` (the channels of a chromatic scene): it bounds
/// only if it bounds each, and the intervals are those where it fails for any.
pub fn check_bound_over(
    media: &[Medium],
    bound: &PiecewiseConstant,
    from_below: bool,
) -> BoundCheck {
    let (first, rest) = match media {
        [medium] => return check_bound(medium, bound, from_below),
        [first, rest @ ..] => (first, rest),
        // No medium: nothing to bound.
        [] => {
            return BoundCheck {
                bounding: true,
                guaranteed: true,
                violations: Vec::new(),
                largest_deficit: 0.0,
            };
        }
    };
    let mut merged = check_bound(first, bound, from_below);
    let checks = rest
        .iter()
        .map(|medium| check_bound(medium, bound, from_below));
    for check in checks {
        merged.bounding &= check.bounding;
        merged.guaranteed &= check.guaranteed;
        merged.largest_deficit = merged.largest_deficit.max(check.largest_deficit);
        merged.violations.extend(check.violations);
    }
    merged
        .violations
        .sort_by(|a, b| a.t_min.total_cmp(&b.t_min));
    let mut violations: Vec<Violation> = Vec::with_capacity(merged.violations.len());
    for violation in merged.violations.drain(..) {
        match violations.last_mut() {
            Some(last) if violation.t_min <= last.t_max => {
                last.t_max = last.t_max.max(violation.t_max);
                last.deficit = last.deficit.max(violation.deficit);
            }
            _ => violations.push(violation),
        }
    }
    merged.violations = violations;
    merged
}

/// What the app and the command line show about a majorant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MajorantDiagnostics {
    /// Whether `μ̄ ≥ μt` everywhere, with the intervals where it is not.
    pub bound: BoundCheck,
    /// Cells whose majorant is zero while `μt > 0` somewhere in them: no collision can be sampled
    /// there, which biases every estimator.
    pub empty_cells: Vec<usize>,
    /// `∫μ̄`: the expected number of tentative collisions of a walk over the whole ray.
    pub integral: f64,
    /// `∫μt / ∫μ̄`: the share of tentative collisions that are real in ratio tracking.
    pub efficiency: f64,
    /// Whether a grid fit used exact maxima.
    pub fit_guaranteed: bool,
}

impl MajorantDiagnostics {
    /// Computes the diagnostics of `majorant` over `medium`.
    pub fn new(medium: &Medium, majorant: &Majorant) -> Self {
        Self::over(std::slice::from_ref(medium), majorant)
    }

    /// The diagnostics of one `majorant` over every medium of `media` (the channels of a
    /// chromatic scene); the efficiency is that of the densest channel.
    pub fn over(media: &[Medium], majorant: &Majorant) -> Self {
        let function = &majorant.function;
        let bound = check_bound_over(media, function, false);
        // Samples per cell as a fit takes them: a grid of 2^20 empty cells is checked in bounded
        // time (256 samples in each took minutes).
        let samples = samples_per_cell(function.values().len(), 256);
        let empty_cells = function
            .values()
            .iter()
            .enumerate()
            .filter(|&(cell, &value)| {
                let edges = function.edges();
                value == 0.0
                    && media.iter().any(|medium| {
                        medium
                            .max_on_sampled(edges[cell], edges[cell + 1], samples)
                            .0
                            > 0.0
                    })
            })
            .map(|(cell, _)| cell)
            .collect();
        let integral = function.integral();
        let depth = media
            .iter()
            .map(Medium::total_optical_depth)
            .fold(0.0, f64::max);
        let efficiency = if integral > 0.0 {
            depth / integral
        } else {
            0.0
        };
        Self {
            bound,
            empty_cells,
            integral,
            efficiency,
            fit_guaranteed: majorant.fit_guaranteed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::media::medium::{AlbedoSpec, ComponentSpec};

    #[test]
    fn the_depth_guide_finds_the_cell_of_every_depth_skipping_empty_cells() {
        // Uneven cells, empty ones among them (first, inner and last), and a single cell.
        let grids = [
            PiecewiseConstant::with_edges(
                vec![0.0, 0.3, 0.5, 1.7, 2.0, 2.1, 3.5, 4.0],
                vec![0.0, 2.0, 0.4, 0.0, 9.0, 0.05, 0.0],
            ),
            PiecewiseConstant::uniform(2.0, vec![1.0, 0.0, 0.0, 3.0, 0.5]),
            PiecewiseConstant::uniform(1.0, vec![2.5]),
            // Equal cells: every 16th slice starts on an edge, but for rounding, which here puts
            // a slice's smallest depth in the cell before the one that holds its rounded start
            // (at slice 48 of each, and 96 of the third: a guide built from the rounded starts
            // fails on these).
            PiecewiseConstant::uniform(3.0, vec![1.7; 4]),
            PiecewiseConstant::uniform(1.7, vec![2.3; 6]),
            PiecewiseConstant::uniform(3.0, vec![0.7; 7]),
        ];
        let mut rng = crate::walk::walker::walk_rng(3, 0);
        for grid in &grids {
            assert!(grid.is_guided());
            let prefix = grid.prefix();
            let total = grid.integral();
            let brute = |depth: f64| {
                (0..grid.values().len())
                    .find(|&cell| prefix[cell] <= depth && depth < prefix[cell + 1])
                    .expect("a cell holds every depth below the total")
            };
            // Random depths, every edge's depth, and the depths just below each edge.
            let mut depths: Vec<f64> = (0..20_000)
                .map(|_| crate::walk::walker::uniform(&mut rng) * total)
                .collect();
            for &edge_depth in &prefix[..prefix.len() - 1] {
                depths.push(edge_depth);
                if edge_depth > 0.0 {
                    depths.push(f64::from_bits(edge_depth.to_bits() - 1));
                }
            }
            // And two ulps either side of every slice's start, where rounding decides which
            // slice the lookup puts a depth in (`unchecked::DepthGuide::new`).
            let slices = grid.values().len() * crate::numerics::unchecked::GUIDE_SLICES_PER_CELL;
            let slices_per_depth = slices as f64 / total;
            for slice in 1..slices {
                let start = slice as f64 / slices_per_depth;
                for by in -2i64..=2 {
                    depths.push(f64::from_bits((start.to_bits() as i64 + by) as u64));
                }
            }
            for depth in depths.into_iter().filter(|&depth| depth < total) {
                let cell = grid.segment_at_depth(depth).expect("a guided grid");
                assert_eq!(cell, brute(depth), "depth {depth} of {total}");
                assert!(grid.values()[cell] > 0.0);
            }
        }
        // Any depth at all reads a cell that is there: NaN, the infinities and depths outside
        // `[0, ∫μ̄)` (the lookup's accesses are unchecked, see `unchecked::DepthGuide::new`); a
        // negative or NaN depth gives the cell of depth 0.
        for grid in &grids {
            let total = grid.integral();
            let at_zero = grid.segment_at_depth(0.0);
            for depth in [-1.0, -5e-324, f64::NEG_INFINITY, f64::NAN] {
                assert_eq!(grid.segment_at_depth(depth), at_zero, "depth {depth}");
            }
            for depth in [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                -1.0,
                total,
                2.0 * total,
            ] {
                let cell = grid.segment_at_depth(depth).expect("a guided grid");
                assert!(cell < grid.values().len(), "cell {cell} at depth {depth}");
            }
        }
        // Too many cells, or no depth at all: no guide, and the walker walks them.
        assert!(!PiecewiseConstant::uniform(1.0, vec![1.0; GUIDED_CELLS + 1]).is_guided());
        assert!(!PiecewiseConstant::uniform(1.0, vec![0.0; 4]).is_guided());
        assert_eq!(
            PiecewiseConstant::uniform(1.0, vec![0.0; 4]).segment_at_depth(0.5),
            None
        );
    }

    fn step_medium() -> Medium {
        Medium::new(
            4.0,
            &[ComponentSpec::PiecewiseLinear(vec![
                [0.0, 0.5],
                [1.0, 0.5],
                [1.0, 3.0],
                [2.5, 3.0],
                [2.5, 0.2],
                [4.0, 0.2],
            ])],
            &AlbedoSpec::Constant(1.0),
        )
        .unwrap()
    }

    #[test]
    fn tight_grid_bounds_exactly() {
        let medium = step_medium();
        let majorant = Majorant::fit(&medium, 8, 1.0);
        assert!(majorant.fit_guaranteed);
        assert_eq!(
            majorant.function.values(),
            &[0.5, 0.5, 3.0, 3.0, 3.0, 0.2, 0.2, 0.2]
        );
        let check = check_bound(&medium, &majorant.function, false);
        assert!(check.bounding, "{check:?}");
    }

    #[test]
    fn a_low_constant_reports_the_interval() {
        let medium = step_medium();
        let majorant = PiecewiseConstant::uniform(4.0, vec![2.0]);
        let check = check_bound(&medium, &majorant, false);
        assert!(!check.bounding);
        assert_eq!(check.violations.len(), 1);
        let v = check.violations[0];
        assert!((v.t_min - 1.0).abs() < 1e-12 && (v.t_max - 2.5).abs() < 1e-12);
        assert!((v.deficit - 1.0).abs() < 1e-12);
        assert_eq!(check.intervals_text(), "[1.000, 2.500]");
    }

    #[test]
    fn a_ramp_crossing_is_located_exactly() {
        let medium = Medium::new(
            2.0,
            &[ComponentSpec::PiecewiseLinear(vec![[0.0, 0.0], [2.0, 2.0]])],
            &AlbedoSpec::Constant(1.0),
        )
        .unwrap();
        let check = check_bound(&medium, &PiecewiseConstant::uniform(2.0, vec![1.5]), false);
        assert!((check.violations[0].t_min - 1.5).abs() < 1e-12);
        assert!((check.largest_deficit - 0.5).abs() < 1e-12);
    }

    #[test]
    fn zero_cells_and_bad_values() {
        let medium = step_medium();
        let spec = MajorantSpec::Cells(vec![1.0, 0.0, 4.0, 4.0]);
        let majorant = Majorant::new(&spec, &medium, "majorant").unwrap();
        let diagnostics = MajorantDiagnostics::new(&medium, &majorant);
        assert_eq!(diagnostics.empty_cells, vec![1]);
        assert!(!diagnostics.bound.bounding);
        for (spec, expected) in [
            (
                MajorantSpec::Constant(0.0),
                "majorant.constant: must be greater than 0",
            ),
            (
                MajorantSpec::Constant(f64::INFINITY),
                "majorant.constant: is infinite",
            ),
            (
                MajorantSpec::Cells(vec![0.0, 0.0]),
                "majorant.cells: every cell is 0",
            ),
            (
                MajorantSpec::Cells(vec![1.0, f64::NAN]),
                "majorant.cells[1]: is NaN",
            ),
            (
                MajorantSpec::Grid {
                    cells: 0,
                    scale: 1.0,
                },
                "majorant.grid.cells: must be between 1",
            ),
        ] {
            let message = Majorant::new(&spec, &medium, "majorant")
                .unwrap_err()
                .to_string();
            assert!(message.starts_with(expected), "{message}");
        }
    }

    #[test]
    fn uniform_lookup_agrees_with_search() {
        let function = PiecewiseConstant::uniform(3.0, vec![1.0; 7]);
        let general = PiecewiseConstant::with_edges(function.edges().to_vec(), vec![1.0; 7]);
        for k in 0..=3000 {
            let t = k as f64 * 0.001;
            assert_eq!(function.segment_at(t), general.segment_at(t), "t = {t}");
        }
    }
}
