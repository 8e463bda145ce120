#![forbid(unsafe_code)]
//! A majorant cell by cell, for debugging a renderer's grid: each cell's local efficiency
//! `∫μt/∫μ̄`, its share of the tentative collisions of a crossing, and where it fails to bound,
//! by how much; and the grid that a crossing weight makes best.
//!
//! A walk that crosses the whole ray makes `∫μ̄` tentative collisions (one lookup each) and steps
//! into every cell, as a renderer's DDA does; with a crossing weight `w` per cell, one crossing of
//! a grid of `n` cells costs `∫μ̄ + w n`. Its efficiency is `∫μt/∫μ̄`, the share of tentative
//! collisions that are real. The suggestion minimises the cost per unit of efficiency,
//! `(∫μ̄ + w n) · ∫μ̄ / ∫μt`, over tight fits of `n` equal cells.
//!
//! Over chromatic media, one majorant bounds every channel: `∫μt` is the densest channel's, and
//! a cell fails to bound where it fails for any channel.

use serde::Serialize;

use crate::media::majorant::{Majorant, PiecewiseConstant, check_bound_over};
use crate::media::medium::{Media, Medium};

/// The most cells [`cell_figures`] describes: a strip of more would be finer than a pixel.
pub const MAX_DESCRIBED_CELLS: usize = 4096;

/// One cell of a majorant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CellFigure {
    /// Where it starts.
    pub t_min: f64,
    /// Where it ends.
    pub t_max: f64,
    /// Its majorant `μ̄`.
    pub sigma_maj: f64,
    /// `∫μt` over it.
    pub depth: f64,
    /// `∫μ̄` over it: its tentative collisions in a crossing.
    pub majorant_depth: f64,
    /// `∫μt/∫μ̄`: 1 where tight; above 1 where it does not bound; `None` where `μ̄ = 0`.
    pub efficiency: Option<f64>,
    /// Its share of the tentative collisions of a crossing, `∫μ̄` over the cell / `∫μ̄`.
    pub share: f64,
    /// The largest `μt − μ̄` in it where the bound check finds `μt` above `μ̄` (0 where it bounds).
    pub deficit: f64,
}

/// Every cell of `majorant` over `media`, or `None` when it has more than
/// [`MAX_DESCRIBED_CELLS`].
pub fn cell_figures(media: &Media, majorant: &PiecewiseConstant) -> Option<Vec<CellFigure>> {
    let values = majorant.values();
    if values.len() > MAX_DESCRIBED_CELLS {
        return None;
    }
    let edges = majorant.edges();
    let total = majorant.integral();
    // Where it fails to bound, as the bound check finds it (its tolerance, unpadded maxima).
    let bound = check_bound_over(media.as_slice(), majorant, false);
    Some(
        values
            .iter()
            .enumerate()
            .map(|(cell, &sigma_maj)| {
                let (t_min, t_max) = (edges[cell], edges[cell + 1]);
                let depth = largest(media, |medium| medium.optical_depth(t_min, t_max));
                let majorant_depth = sigma_maj * (t_max - t_min);
                let deficit = bound
                    .violations
                    .iter()
                    .filter(|violation| violation.t_min < t_max && violation.t_max > t_min)
                    .map(|violation| violation.deficit)
                    .fold(0.0, f64::max);
                CellFigure {
                    t_min,
                    t_max,
                    sigma_maj,
                    depth,
                    majorant_depth,
                    efficiency: (majorant_depth > 0.0).then(|| depth / majorant_depth),
                    share: if total > 0.0 {
                        majorant_depth / total
                    } else {
                        0.0
                    },
                    deficit,
                }
            })
            .collect(),
    )
}

/// A grid's figures for one crossing of the ray.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridFigures {
    /// Its cell count.
    pub cells: usize,
    /// `∫μ̄`: tentative collisions (lookups) of a crossing.
    pub majorant_integral: f64,
    /// `∫μt/∫μ̄`.
    pub efficiency: f64,
    /// `∫μ̄ + w × cells`.
    pub cost: f64,
    /// `cost / efficiency`: what the suggestion minimises.
    pub cost_per_efficiency: f64,
    /// Whether it bounds `μt` (a suggestion is a tight fit, so it does, up to a sampled fit).
    pub bounding: bool,
}

impl GridFigures {
    /// The figures of `majorant` over `media` with crossing weight `crossing_weight`.
    pub fn of(
        media: &Media,
        majorant: &PiecewiseConstant,
        bounding: bool,
        crossing_weight: f64,
    ) -> Self {
        let cells = majorant.values().len();
        let majorant_integral = majorant.integral();
        let depth = media.max_optical_depth();
        let efficiency = if majorant_integral > 0.0 {
            depth / majorant_integral
        } else {
            0.0
        };
        let cost = majorant_integral + crossing_weight * cells as f64;
        Self {
            cells,
            majorant_integral,
            efficiency,
            cost,
            cost_per_efficiency: if efficiency > 0.0 {
                cost / efficiency
            } else {
                f64::INFINITY
            },
            bounding,
        }
    }
}

/// The cell counts a suggestion tries.
pub const SUGGESTED_CELLS: [usize; 16] =
    [1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256];

/// The suggested grid: the tight fit of equal cells that minimises the cost per unit of
/// efficiency for `crossing_weight`, with its cell values, and the figures of every count tried.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridSuggestion {
    /// The crossing weight it is best for.
    pub crossing_weight: f64,
    /// The best grid's figures.
    pub best: GridFigures,
    /// Its fitted cell values.
    pub values: Vec<f64>,
    /// Every count tried, in [`SUGGESTED_CELLS`] order.
    pub tried: Vec<GridFigures>,
}

/// Suggests a grid for `medium` and a crossing weight (`≥ 0`).
pub fn suggest_grid(media: &Media, crossing_weight: f64) -> GridSuggestion {
    let mut best: Option<(GridFigures, Vec<f64>)> = None;
    let mut tried = Vec::with_capacity(SUGGESTED_CELLS.len());
    for cells in SUGGESTED_CELLS {
        let fit = Majorant::fit_over(media.as_slice(), cells, 1.0);
        let figures = GridFigures::of(media, &fit.function, true, crossing_weight);
        let better = best
            .as_ref()
            .is_none_or(|(old, _)| figures.cost_per_efficiency < old.cost_per_efficiency);
        if better {
            best = Some((figures.clone(), fit.function.values().to_vec()));
        }
        tried.push(figures);
    }
    let (best, values) = best.unwrap_or_else(|| {
        let fit = Majorant::fit_over(media.as_slice(), 1, 1.0);
        (
            GridFigures::of(media, &fit.function, true, crossing_weight),
            fit.function.values().to_vec(),
        )
    });
    GridSuggestion {
        crossing_weight,
        best,
        values,
        tried,
    }
}

/// The largest of `quantity` over the channels of `media`.
fn largest(media: &Media, quantity: impl Fn(&Medium) -> f64) -> f64 {
    media.as_slice().iter().map(quantity).fold(0.0, f64::max)
}
