#![forbid(unsafe_code)]
//! A density grid as renderers load it, and a straight ray through it (docs/theory.md §10).
//!
//! The grid holds values at voxel centres and is looked up trilinearly, clamped at the faces, as
//! Mitsuba 3's `gridvolume` and pbrt-v4's `SampledGrid` do: a world point `p` maps to
//! `g = (p − min)/(max − min)·res − 0.5` in each axis. Along a ray each `g` is linear in the
//! distance `t`, so between two crossings of voxel-centre planes the lookup is a product of three
//! linear weights: a cubic in `t` ([`DensityGrid::ray_profile`]), whose optical depth is exact.
//!
//! The majorants renderers build along such a ray are here too: the grid's global maximum
//! (Mitsuba 3) and pbrt-v4's majorant grid of `N³` cells, each the largest sample that its
//! region's lookups can reach, walked by a 3D DDA ([`MajorantGrid::segments`]).

pub use glam::DVec3;
use glam::IVec3;

use crate::media::cubic::{CubicError, CubicPiece, CubicProfile};

/// The most voxels a grid may hold (2³¹ values, 8 GiB of `f32`): far past what fits in memory
/// here, so that a size read from a file cannot overflow an index.
pub const MAX_VOXELS: usize = 1 << 31;

/// The most cells per axis of a majorant grid.
pub const MAX_MAJORANT_RESOLUTION: usize = 1024;

/// What is wrong with a grid, a ray or a majorant grid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// A resolution of 0, or one whose product is too large.
    #[error("resolution {x}×{y}×{z} with {channels} channel(s): {reason}")]
    Resolution {
        /// Voxels along x.
        x: usize,
        /// Voxels along y.
        y: usize,
        /// Voxels along z.
        z: usize,
        /// Values per voxel.
        channels: usize,
        /// Why it is refused.
        reason: String,
    },
    /// The data does not have one value per voxel and channel.
    #[error("the grid has {found} values where its resolution needs {expected}")]
    DataLength {
        /// Values needed.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A value that is not a density.
    #[error("voxel ({x}, {y}, {z}) channel {channel}: density {value} {reason}")]
    Value {
        /// Its x index.
        x: usize,
        /// Its y index.
        y: usize,
        /// Its z index.
        z: usize,
        /// Its channel.
        channel: usize,
        /// The value.
        value: f32,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A bounding box that is empty, inverted or not finite.
    #[error("the bounding box {min:?} to {max:?} {reason}")]
    Bounds {
        /// Its least corner.
        min: [f64; 3],
        /// Its greatest corner.
        max: [f64; 3],
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A ray that cannot be taken through the grid.
    #[error("the ray {reason}")]
    Ray {
        /// What is wrong with it.
        reason: String,
    },
    /// A majorant grid's resolution out of range.
    #[error("a majorant grid of {resolution}³ cells: give 1 to {MAX_MAJORANT_RESOLUTION} per axis")]
    MajorantResolution {
        /// The resolution asked for.
        resolution: usize,
    },
    /// The profile along the ray could not be built (a bug if it happens: the pieces come from
    /// the grid).
    #[error("the profile along the ray: {0}")]
    Profile(#[from] CubicError),
}

/// A density grid: `res_x × res_y × res_z` voxels of `channels` values each (1 grey, 3 for
/// r, g, b), over an axis-aligned box in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct DensityGrid {
    resolution: [usize; 3],
    channels: usize,
    min: DVec3,
    max: DVec3,
    /// `data[((z·res_y + y)·res_x + x)·channels + c]`, x fastest, as Mitsuba's `.vol` stores it.
    data: Vec<f32>,
}

/// A straight ray from one world point to another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where it starts.
    pub from: DVec3,
    /// Where it ends.
    pub to: DVec3,
}

/// The part of a [`Ray`] inside a grid's box: `t` along the profile counts world distance from
/// `entry`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClippedRay {
    /// The first point inside the box.
    pub entry: DVec3,
    /// The unit direction.
    pub direction: DVec3,
    /// The distance from the ray's start to `entry`.
    pub t_entry: f64,
    /// The length inside the box, `L` of the profile.
    pub length: f64,
}

impl ClippedRay {
    /// The world point at distance `t` from the entry.
    pub fn point(&self, t: f64) -> DVec3 {
        self.entry + self.direction * t
    }
}

impl Ray {
    /// The ray of `--ray X0,Y0,Z0:X1,Y1,Z1`.
    pub fn parse(text: &str) -> Result<Self, GridError> {
        let bad = |reason: String| GridError::Ray { reason };
        let (from, to) = text.split_once(':').ok_or_else(|| {
            bad(format!(
                "`{text}`: give two points as X0,Y0,Z0:X1,Y1,Z1 (the ray runs from the first to \
                 the second)"
            ))
        })?;
        let point = |part: &str, which: &str| -> Result<DVec3, GridError> {
            let numbers: Result<Vec<f64>, _> =
                part.split(',').map(|n| n.trim().parse::<f64>()).collect();
            match numbers {
                Ok(values) if values.len() == 3 && values.iter().all(|v| v.is_finite()) => {
                    Ok(DVec3::new(values[0], values[1], values[2]))
                }
                _ => Err(bad(format!(
                    "`{text}`: its {which} point `{part}` is not three finite numbers X,Y,Z"
                ))),
            }
        };
        Ok(Self {
            from: point(from, "first")?,
            to: point(to, "second")?,
        })
    }

    /// The text [`Ray::parse`] reads.
    pub fn to_text(&self) -> String {
        let point = |p: DVec3| format!("{},{},{}", p.x, p.y, p.z);
        format!("{}:{}", point(self.from), point(self.to))
    }
}

impl DensityGrid {
    /// A grid of `resolution` voxels with `channels` values each over the box `min`–`max`.
    /// Values must be finite and ≥ 0.
    pub fn new(
        resolution: [usize; 3],
        channels: usize,
        min: DVec3,
        max: DVec3,
        data: Vec<f32>,
    ) -> Result<Self, GridError> {
        let expected = Self::value_count(resolution, channels)?;
        if data.len() != expected {
            return Err(GridError::DataLength {
                expected,
                found: data.len(),
            });
        }
        let bounds_error = |reason| GridError::Bounds {
            min: min.to_array(),
            max: max.to_array(),
            reason,
        };
        if !min.is_finite() || !max.is_finite() {
            return Err(bounds_error("is not finite"));
        }
        if !(max.cmpgt(min).all()) {
            return Err(bounds_error(
                "is empty or inverted: each max must exceed its min",
            ));
        }
        if let Some(index) = data.iter().position(|v| !v.is_finite() || *v < 0.0) {
            let value = data[index];
            let voxel = index / channels;
            let [nx, ny, _] = resolution;
            return Err(GridError::Value {
                x: voxel % nx,
                y: (voxel / nx) % ny,
                z: voxel / (nx * ny),
                channel: index % channels,
                value,
                reason: if value.is_nan() {
                    "is NaN"
                } else if value.is_infinite() {
                    "is infinite"
                } else {
                    "is negative (densities are ≥ 0)"
                },
            });
        }
        Ok(Self {
            resolution,
            channels,
            min,
            max,
            data,
        })
    }

    /// The number of values of a grid, checked: no axis is 0, the channels are 1 or 3, and the
    /// product neither overflows nor passes [`MAX_VOXELS`].
    pub fn value_count(resolution: [usize; 3], channels: usize) -> Result<usize, GridError> {
        let [x, y, z] = resolution;
        let refuse = |reason: String| GridError::Resolution {
            x,
            y,
            z,
            channels,
            reason,
        };
        if x == 0 || y == 0 || z == 0 {
            return Err(refuse("the grid is empty".into()));
        }
        if channels != 1 && channels != 3 {
            return Err(refuse(
                "give 1 channel (grey) or 3 (r, g, b) per voxel".into(),
            ));
        }
        x.checked_mul(y)
            .and_then(|n| n.checked_mul(z))
            .filter(|&voxels| voxels <= MAX_VOXELS)
            .and_then(|voxels| voxels.checked_mul(channels))
            .ok_or_else(|| refuse(format!("more than {MAX_VOXELS} voxels")))
    }

    /// Voxels per axis.
    pub fn resolution(&self) -> [usize; 3] {
        self.resolution
    }

    /// Values per voxel: 1 (grey) or 3 (r, g, b).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The box's least corner.
    pub fn min(&self) -> DVec3 {
        self.min
    }

    /// The box's greatest corner.
    pub fn max(&self) -> DVec3 {
        self.max
    }

    /// The values, x fastest, then y, then z, channels innermost.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The sample at voxel `(x, y, z)`, channel `channel`, with indices clamped into the grid.
    #[inline]
    pub fn sample(&self, x: i64, y: i64, z: i64, channel: usize) -> f64 {
        let [nx, ny, nz] = self.resolution;
        let clamp = |i: i64, n: usize| i.clamp(0, n as i64 - 1) as usize;
        let (x, y, z) = (clamp(x, nx), clamp(y, ny), clamp(z, nz));
        f64::from(self.data[((z * ny + y) * nx + x) * self.channels + channel])
    }

    /// The grid coordinates `g = (p − min)/(max − min)·res − 0.5` of a world point: voxel
    /// `(i, j, k)`'s centre is at `g = (i, j, k)`.
    pub fn grid_coordinates(&self, p: DVec3) -> DVec3 {
        let res = self.resolution_vector();
        (p - self.min) / (self.max - self.min) * res - DVec3::splat(0.5)
    }

    fn resolution_vector(&self) -> DVec3 {
        let [nx, ny, nz] = self.resolution;
        DVec3::new(nx as f64, ny as f64, nz as f64)
    }

    /// The trilinear lookup at world point `p`, clamped at the faces: what a renderer reads.
    pub fn lookup(&self, p: DVec3, channel: usize) -> f64 {
        let g = self.grid_coordinates(p);
        let mut corner = [0i64; 3];
        let mut fraction = [0.0; 3];
        for axis in 0..3 {
            let top = (self.resolution[axis] - 1) as f64;
            let clamped = g[axis].clamp(0.0, top);
            let floor = clamped.floor().min((top - 1.0).max(0.0));
            corner[axis] = floor as i64;
            fraction[axis] = clamped - floor;
        }
        let [x, y, z] = corner;
        let [fx, fy, fz] = fraction;
        let lerp = |a: f64, b: f64, f: f64| a + (b - a) * f;
        let row = |y: i64, z: i64| {
            lerp(
                self.sample(x, y, z, channel),
                self.sample(x + 1, y, z, channel),
                fx,
            )
        };
        let plane = |z: i64| lerp(row(y, z), row(y + 1, z), fy);
        lerp(plane(z), plane(z + 1), fz)
    }

    /// `∫μ` of `channel` along the whole box on the line parallel to `axis` through world point
    /// `p` (its coordinate along `axis` is ignored): the lookup there is piecewise linear, through
    /// the bilinear values at the voxel centres, so its integral is the trapezoid rule over them,
    /// with the clamped half voxels at both ends. The same as [`DensityGrid::ray_profile`]'s
    /// optical depth for that ray, in `O(res)` reads.
    pub fn depth_along_axis(&self, p: DVec3, axis: usize, channel: usize) -> f64 {
        let g = self.grid_coordinates(p);
        let mut corner = [0i64; 3];
        let mut fraction = [0.0; 3];
        for other in (0..3).filter(|&other| other != axis) {
            let top = (self.resolution[other] - 1) as f64;
            let clamped = g[other].clamp(0.0, top);
            let floor = clamped.floor().min((top - 1.0).max(0.0));
            corner[other] = floor as i64;
            fraction[other] = clamped - floor;
        }
        let [a, b] = match axis {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        };
        let bilinear = |k: i64| {
            let at = |da: i64, db: i64| {
                let mut index = corner;
                index[a] += da;
                index[b] += db;
                index[axis] = k;
                self.sample(index[0], index[1], index[2], channel)
            };
            let (fa, fb) = (fraction[a], fraction[b]);
            let low = at(0, 0) + (at(1, 0) - at(0, 0)) * fa;
            let high = at(0, 1) + (at(1, 1) - at(0, 1)) * fa;
            low + (high - low) * fb
        };
        let n = self.resolution[axis] as i64;
        let mut sum = 0.0;
        for k in 0..n {
            // Each centre carries one voxel of length: half toward each neighbour, and the ends'
            // clamped half voxels outside the first and last centres.
            sum += bilinear(k);
        }
        let voxel = (self.max[axis] - self.min[axis]) / n as f64;
        sum * voxel
    }

    /// The largest value of `channel` over the whole grid (or of every channel, with `None`).
    pub fn max_value(&self, channel: Option<usize>) -> f64 {
        let channels = self.channels;
        self.data
            .iter()
            .enumerate()
            .filter(|(index, _)| channel.is_none_or(|c| index % channels == c))
            .map(|(_, v)| f64::from(*v))
            .fold(0.0, f64::max)
    }

    /// The part of `ray` inside the box (faces included), or an error when it has no length or
    /// misses the box.
    pub fn clip(&self, ray: &Ray) -> Result<ClippedRay, GridError> {
        let span = ray.to - ray.from;
        let full = span.length();
        if full.is_nan() || full <= 0.0 || full.is_infinite() {
            return Err(GridError::Ray {
                reason: format!(
                    "{}: its two points are the same, so it has no direction",
                    ray.to_text()
                ),
            });
        }
        let direction = span / full;
        let (mut t_min, mut t_max) = (0.0_f64, full);
        for axis in 0..3 {
            let (origin, d) = (ray.from[axis], direction[axis]);
            let (lo, hi) = (self.min[axis], self.max[axis]);
            if d == 0.0 {
                if origin < lo || origin > hi {
                    t_max = -1.0;
                }
                continue;
            }
            let (mut a, mut b) = ((lo - origin) / d, (hi - origin) / d);
            if a > b {
                std::mem::swap(&mut a, &mut b);
            }
            t_min = t_min.max(a);
            t_max = t_max.min(b);
        }
        if t_max.is_nan() || t_min.is_nan() || t_max <= t_min {
            return Err(GridError::Ray {
                reason: format!(
                    "{} misses the grid's box {:?} to {:?} (or only touches it)",
                    ray.to_text(),
                    self.min.to_array(),
                    self.max.to_array()
                ),
            });
        }
        Ok(ClippedRay {
            entry: ray.from + direction * t_min,
            direction,
            t_entry: t_min,
            length: t_max - t_min,
        })
    }

    /// The distances along `clipped` (from its entry, inside `(0, L)`) where some grid
    /// coordinate crosses a voxel-centre plane: between two of them the lookup is one cubic.
    pub fn ray_breaks(&self, clipped: &ClippedRay) -> Vec<f64> {
        let length = clipped.length;
        let g0 = self.grid_coordinates(clipped.entry);
        let slope = self.grid_coordinates(clipped.entry + clipped.direction) - g0;
        let mut breaks = vec![0.0, length];
        for axis in 0..3 {
            let k = slope[axis];
            if k == 0.0 {
                continue;
            }
            let top = (self.resolution[axis] - 1) as f64;
            let g_end = g0[axis] + k * length;
            let (lo, hi) = (g0[axis].min(g_end), g0[axis].max(g_end));
            let first = lo.ceil().max(0.0) as i64;
            let last = hi.floor().min(top) as i64;
            for plane in first..=last {
                let t = (plane as f64 - g0[axis]) / k;
                if t > 0.0 && t < length {
                    breaks.push(t);
                }
            }
        }
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        breaks
    }

    /// The density of `channel` along `clipped`, exactly: one cubic between each two crossings
    /// of voxel-centre planes ([`DensityGrid::ray_breaks`]), expanded from the three linear
    /// weights of the trilinear lookup.
    pub fn ray_profile(
        &self,
        clipped: &ClippedRay,
        channel: usize,
    ) -> Result<CubicProfile, GridError> {
        let breaks = self.ray_breaks(clipped);
        Ok(CubicProfile::new(
            clipped.length,
            self.ray_pieces(clipped, &breaks, channel),
        )?)
    }

    /// The cubic pieces of `channel` between consecutive `breaks`.
    pub fn ray_pieces(
        &self,
        clipped: &ClippedRay,
        breaks: &[f64],
        channel: usize,
    ) -> Vec<CubicPiece> {
        let g0 = self.grid_coordinates(clipped.entry);
        let slope = self.grid_coordinates(clipped.entry + clipped.direction) - g0;
        let mut pieces = Vec::with_capacity(breaks.len().saturating_sub(1));
        for pair in breaks.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if b <= a {
                continue;
            }
            let middle = 0.5 * (a + b);
            // Per axis, the voxel below and the weight of the one above, `f(s) = f0 + k·s`.
            let mut corner = IVec3::ZERO;
            let mut weight = [[0.0; 2]; 3];
            for axis in 0..3 {
                let top = (self.resolution[axis] - 1) as f64;
                let g_middle = g0[axis] + slope[axis] * middle;
                let floor = g_middle.clamp(0.0, top).floor().min((top - 1.0).max(0.0));
                corner[axis] = floor as i32;
                weight[axis] = if top == 0.0 || g_middle <= 0.0 {
                    [0.0, 0.0]
                } else if g_middle >= top {
                    [1.0, 0.0]
                } else {
                    [g0[axis] + slope[axis] * a - floor, slope[axis]]
                };
            }
            let [x, y, z] = [
                i64::from(corner.x),
                i64::from(corner.y),
                i64::from(corner.z),
            ];
            // Lerp along x (linear in s), then y (quadratic), then z (cubic).
            let sample = |dx: i64, dy: i64, dz: i64| self.sample(x + dx, y + dy, z + dz, channel);
            let lerp_poly = |low: &[f64; 4], high: &[f64; 4], w: [f64; 2]| {
                // low·(1 − f) + high·f with f = w0 + w1·s.
                let mut out = [0.0; 4];
                for power in 0..4 {
                    let delta = high[power] - low[power];
                    out[power] += low[power] + delta * w[0];
                    if power < 3 {
                        out[power + 1] += delta * w[1];
                    }
                }
                out
            };
            let row = |dy: i64, dz: i64| {
                lerp_poly(
                    &[sample(0, dy, dz), 0.0, 0.0, 0.0],
                    &[sample(1, dy, dz), 0.0, 0.0, 0.0],
                    weight[0],
                )
            };
            let plane = |dz: i64| lerp_poly(&row(0, dz), &row(1, dz), weight[1]);
            let coefficients = lerp_poly(&plane(0), &plane(1), weight[2]);
            pieces.push(CubicPiece {
                t0: a,
                t1: b,
                coefficients,
            });
        }
        pieces
    }
}

/// pbrt-v4's majorant grid: `N³` cells over the grid's box, each holding the largest sample that
/// a trilinear lookup anywhere in the cell can reach (so that it bounds the lookup there).
#[derive(Clone, Debug, PartialEq)]
pub struct MajorantGrid {
    resolution: usize,
    min: DVec3,
    max: DVec3,
    /// `values[(z·N + y)·N + x]`.
    values: Vec<f64>,
}

/// One cell of a [`MajorantGrid`] that a ray crosses: `[t_min, t_max)` along the clipped ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MajorantCrossing {
    /// Where the ray enters the cell, from the clipped ray's entry.
    pub t_min: f64,
    /// Where it leaves.
    pub t_max: f64,
    /// The cell's value.
    pub sigma_maj: f64,
    /// The cell's indices.
    pub cell: [usize; 3],
}

impl MajorantGrid {
    /// The majorant grid of `resolution³` cells over `grid`, for `channel` (or the largest over
    /// channels, with `None`: one majorant for every channel of a chromatic medium).
    pub fn new(
        grid: &DensityGrid,
        resolution: usize,
        channel: Option<usize>,
    ) -> Result<Self, GridError> {
        if !(1..=MAX_MAJORANT_RESOLUTION).contains(&resolution) {
            return Err(GridError::MajorantResolution { resolution });
        }
        let n = resolution;
        let mut values = vec![0.0; n * n * n];
        let channels: Vec<usize> = match channel {
            Some(c) => vec![c],
            None => (0..grid.channels()).collect(),
        };
        // Per axis, the sample index range each cell's lookups reach: pbrt-v4's
        // `SampledGrid::MaxValue`, from ⌊g(cell min)⌋ to ⌊g(cell max)⌋ + 1, clamped.
        let ranges: Vec<Vec<(usize, usize)>> = (0..3)
            .map(|axis| {
                let res = grid.resolution()[axis];
                (0..n)
                    .map(|i| {
                        let lo = i as f64 / n as f64 * res as f64 - 0.5;
                        let hi = (i + 1) as f64 / n as f64 * res as f64 - 0.5;
                        let first = (lo.floor().max(0.0) as usize).min(res - 1);
                        let last = ((hi.floor() + 1.0).max(0.0) as usize).min(res - 1);
                        (first, last)
                    })
                    .collect()
            })
            .collect();
        // The largest over x of each (y, z) row first, then over y and z per cell.
        let [_, ny, nz] = grid.resolution();
        let mut row_max = vec![0.0_f64; n * ny * nz];
        for z in 0..nz {
            for y in 0..ny {
                for (cx, &(first, last)) in ranges[0].iter().enumerate() {
                    let mut max = 0.0_f64;
                    for x in first..=last {
                        for &c in &channels {
                            max = max.max(grid.sample(x as i64, y as i64, z as i64, c));
                        }
                    }
                    row_max[(z * ny + y) * n + cx] = max;
                }
            }
        }
        for cz in 0..n {
            let (z_first, z_last) = ranges[2][cz];
            for cy in 0..n {
                let (y_first, y_last) = ranges[1][cy];
                for cx in 0..n {
                    let mut max = 0.0_f64;
                    for z in z_first..=z_last {
                        for y in y_first..=y_last {
                            max = max.max(row_max[(z * ny + y) * n + cx]);
                        }
                    }
                    values[(cz * n + cy) * n + cx] = max;
                }
            }
        }
        Ok(Self {
            resolution,
            min: grid.min(),
            max: grid.max(),
            values,
        })
    }

    /// Cells per axis.
    pub fn resolution(&self) -> usize {
        self.resolution
    }

    /// The value of cell `(x, y, z)`.
    pub fn value(&self, cell: [usize; 3]) -> f64 {
        let n = self.resolution;
        self.values[(cell[2] * n + cell[1]) * n + cell[0]]
    }

    /// The cells `clipped` crosses, in order, by a 3D DDA (Amanatides and Woo; pbrt-v4's
    /// `DDAMajorantIterator`): each step goes to the nearest next cell face.
    pub fn segments(&self, clipped: &ClippedRay) -> Vec<MajorantCrossing> {
        let n = self.resolution;
        let extent = self.max - self.min;
        // Cell coordinates `c = (p − min)/(max − min)·N`, linear in t.
        let c0 = (clipped.entry - self.min) / extent * n as f64;
        let dc = clipped.direction / extent * n as f64;
        let length = clipped.length;
        let mut cell = [0usize; 3];
        let mut next = [f64::INFINITY; 3];
        let mut delta = [f64::INFINITY; 3];
        let mut step = [0i64; 3];
        for axis in 0..3 {
            // The entry lies on the box, so a coordinate may round to just outside it.
            let index = (c0[axis].floor().max(0.0) as usize).min(n - 1);
            cell[axis] = index;
            let d = dc[axis];
            if d > 0.0 {
                step[axis] = 1;
                next[axis] = ((index + 1) as f64 - c0[axis]) / d;
                delta[axis] = 1.0 / d;
            } else if d < 0.0 {
                step[axis] = -1;
                next[axis] = (index as f64 - c0[axis]) / d;
                delta[axis] = -1.0 / d;
            }
        }
        let mut crossings = Vec::new();
        let mut t = 0.0;
        loop {
            let axis = (0..3)
                .min_by(|&a, &b| next[a].total_cmp(&next[b]))
                .unwrap_or(0);
            let t_exit = next[axis].min(length);
            if t_exit > t {
                crossings.push(MajorantCrossing {
                    t_min: t,
                    t_max: t_exit,
                    sigma_maj: self.value(cell),
                    cell,
                });
                t = t_exit;
            }
            if t >= length {
                break;
            }
            let moved = cell[axis] as i64 + step[axis];
            if moved < 0 || moved >= n as i64 {
                break;
            }
            cell[axis] = moved as usize;
            next[axis] += delta[axis];
        }
        if let Some(last) = crossings.last_mut() {
            last.t_max = length;
        }
        crossings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small grid of scattered values from 0.2 to 3.2, on a box that is not the unit cube.
    pub(crate) fn grid(resolution: [usize; 3]) -> DensityGrid {
        let [nx, ny, nz] = resolution;
        let mut data = Vec::with_capacity(nx * ny * nz);
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let h = ((x * 7 + y * 13 + z * 29) % 11) as f32;
                    data.push(0.2 + h * 0.3);
                }
            }
        }
        DensityGrid::new(
            resolution,
            1,
            DVec3::new(-1.0, 0.0, 2.0),
            DVec3::new(1.0, 3.0, 3.0),
            data,
        )
        .unwrap()
    }

    #[test]
    fn the_profile_is_the_lookup_along_the_ray() {
        let grid = grid([5, 4, 6]);
        let rays = [
            // Oblique, from outside to outside.
            Ray::parse("-2,-0.5,1.5:2,3.2,3.4").unwrap(),
            // Starting inside.
            Ray::parse("0.1,1.2,2.5:3,2,2.1").unwrap(),
            // Along an axis, through voxel centres' planes.
            Ray::parse("-1.5,1.5,2.5:1.5,1.5,2.5").unwrap(),
            // In a face.
            Ray::parse("-1,0,2:1,3,2").unwrap(),
        ];
        for ray in rays {
            let clipped = grid.clip(&ray).unwrap();
            let profile = grid.ray_profile(&clipped, 0).unwrap();
            for k in 0..=1000 {
                let t = clipped.length * f64::from(k) / 1000.0;
                let exact = grid.lookup(clipped.point(t), 0);
                let cubic = profile.eval(t);
                assert!(
                    (exact - cubic).abs() <= 1e-12 * exact.max(1.0),
                    "{}: t = {t}: lookup {exact}, profile {cubic}",
                    ray.to_text()
                );
            }
        }
    }

    #[test]
    fn the_depth_along_an_axis_is_the_profile_depth_of_that_ray() {
        for resolution in [[5, 4, 6], [1, 3, 2], [4, 1, 1]] {
            let grid = grid(resolution);
            for (axis, p) in [
                (0, DVec3::new(0.0, 0.37, 2.61)),
                (1, DVec3::new(-0.93, 0.0, 2.02)),
                (2, DVec3::new(0.41, 2.95, 0.0)),
            ] {
                let mut from = p;
                let mut to = p;
                from[axis] = grid.min()[axis] - 1.0;
                to[axis] = grid.max()[axis] + 1.0;
                let clipped = grid.clip(&Ray { from, to }).unwrap();
                let exact = grid.ray_profile(&clipped, 0).unwrap().total_optical_depth();
                let fast = grid.depth_along_axis(p, axis, 0);
                assert!(
                    (exact - fast).abs() <= 1e-12 * exact,
                    "{resolution:?} axis {axis}: {fast} against {exact}"
                );
            }
        }
    }

    #[test]
    fn rays_that_miss_or_have_no_length_are_named() {
        let grid = grid([2, 2, 2]);
        let miss = grid.clip(&Ray::parse("5,5,5:6,6,6").unwrap()).unwrap_err();
        assert!(miss.to_string().contains("misses"), "{miss}");
        let point = grid
            .clip(&Ray::parse("0,1,2.5:0,1,2.5").unwrap())
            .unwrap_err();
        assert!(point.to_string().contains("same"), "{point}");
        let bad = Ray::parse("0,1:2,3,4").unwrap_err();
        assert!(bad.to_string().contains("first point"), "{bad}");
    }

    #[test]
    fn the_majorant_grid_bounds_every_lookup_in_its_cell() {
        let grid = grid([7, 5, 9]);
        for n in [1, 2, 3, 4, 16] {
            let majorant = MajorantGrid::new(&grid, n, Some(0)).unwrap();
            // The largest lookup at 9³ points of each cell (its corners among them), which the
            // cell's value must bound.
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let value = majorant.value([cx, cy, cz]);
                        let mut seen = 0.0_f64;
                        for k in 0..=8 {
                            for j in 0..=8 {
                                for i in 0..=8 {
                                    let local = DVec3::new(
                                        (cx as f64 + f64::from(i) / 8.0) / n as f64,
                                        (cy as f64 + f64::from(j) / 8.0) / n as f64,
                                        (cz as f64 + f64::from(k) / 8.0) / n as f64,
                                    );
                                    let p = grid.min() + local * (grid.max() - grid.min());
                                    seen = seen.max(grid.lookup(p, 0));
                                }
                            }
                        }
                        assert!(
                            seen <= value + 1e-12,
                            "cell {cx},{cy},{cz}: {seen} > {value}"
                        );
                    }
                }
            }
        }
    }

    /// `∫ f` on `[a, b]` by adaptive Simpson, knowing nothing of where `f` has kinks.
    fn adaptive_simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tolerance: f64) -> f64 {
        /// One interval `[a, b]` with `f` at its ends and middle, and its Simpson estimate.
        struct Interval {
            a: f64,
            b: f64,
            values: [f64; 3],
            whole: f64,
        }
        fn step(f: &dyn Fn(f64) -> f64, interval: Interval, tolerance: f64, depth: u32) -> f64 {
            let Interval {
                a,
                b,
                values,
                whole,
            } = interval;
            let [fa, fm, fb] = values;
            let m = 0.5 * (a + b);
            let (flm, frm) = (f(0.5 * (a + m)), f(0.5 * (m + b)));
            let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
            let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
            if depth == 0 || (left + right - whole).abs() <= 15.0 * tolerance {
                return left + right + (left + right - whole) / 15.0;
            }
            let half = |a, b, values, whole| Interval {
                a,
                b,
                values,
                whole,
            };
            step(
                f,
                half(a, m, [fa, flm, fm], left),
                0.5 * tolerance,
                depth - 1,
            ) + step(
                f,
                half(m, b, [fm, frm, fb], right),
                0.5 * tolerance,
                depth - 1,
            )
        }
        let values = [f(a), f(0.5 * (a + b)), f(b)];
        let whole = (b - a) / 6.0 * (values[0] + 4.0 * values[1] + values[2]);
        step(
            f,
            Interval {
                a,
                b,
                values,
                whole,
            },
            tolerance,
            60,
        )
    }

    #[test]
    fn the_exact_transmittance_is_an_independent_quadrature_of_the_lookup() {
        let grid = grid([6, 5, 7]);
        let rays = [
            ("oblique", "-2,-0.5,1.5:2,3.2,3.4"),
            ("starts inside", "0.1,1.2,2.5:3,2,2.1"),
            ("along x", "-1.5,1.5,2.5:1.5,1.5,2.5"),
            (
                "along z, through voxel centres",
                "0.1666666666666667,0.3,1:0.1666666666666667,0.3,4",
            ),
            ("grazing the y = 0 face", "-1.2,0,1.9:1.3,0,3.1"),
            ("nearly parallel to a face", "-1.5,1e-7,2.2:1.5,2e-7,2.9"),
        ];
        for (name, text) in rays {
            let ray = Ray::parse(text).unwrap();
            let clipped = grid.clip(&ray).unwrap();
            let profile = grid.ray_profile(&clipped, 0).unwrap();
            let lookup = |t: f64| grid.lookup(clipped.point(t), 0);
            let tau = adaptive_simpson(&lookup, 0.0, clipped.length, 1e-14);
            let exact = profile.total_optical_depth();
            let (t_exact, t_quadrature) = ((-exact).exp(), (-tau).exp());
            assert!(
                (t_exact - t_quadrature).abs() <= 1e-9 * t_quadrature,
                "{name}: T exact {t_exact}, quadrature {t_quadrature}"
            );
            assert!(
                (exact - tau).abs() <= 1e-9 * tau,
                "{name}: τ {exact} against {tau}"
            );
        }
    }

    #[test]
    fn the_majorant_grid_is_the_brute_force_maximum_over_the_voxels_each_cell_reaches() {
        let grid = grid([7, 5, 9]);
        for n in [1, 2, 3, 4, 16] {
            let majorant = MajorantGrid::new(&grid, n, Some(0)).unwrap();
            let [nx, ny, nz] = grid.resolution();
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let cell = [cx, cy, cz];
                        // The cell's range of grid coordinates along `axis`.
                        let range = |axis: usize| {
                            let res = grid.resolution()[axis] as f64;
                            let lo = cell[axis] as f64 / n as f64 * res - 0.5;
                            let hi = (cell[axis] + 1) as f64 / n as f64 * res - 0.5;
                            (lo, hi, res - 1.0)
                        };
                        // pbrt-v4's rule, voxel by voxel: ⌊lo⌋ ≤ i ≤ ⌊hi⌋ + 1.
                        let listed = |axis: usize, i: usize| {
                            let (lo, hi, _) = range(axis);
                            let i = i as f64;
                            i >= lo.floor() && i <= hi.floor() + 1.0
                        };
                        // The samples a lookup in the cell gives a weight above 0: the clamped
                        // coordinate comes within less than one voxel of them.
                        let weighted = |axis: usize, i: usize| {
                            let (lo, hi, top) = range(axis);
                            let (lo, hi) = (lo.clamp(0.0, top), hi.clamp(0.0, top));
                            let i = i as f64;
                            i - 1.0 < hi && i + 1.0 > lo
                        };
                        let (mut brute, mut reached) = (0.0_f64, 0.0_f64);
                        for z in 0..nz {
                            for y in 0..ny {
                                for x in 0..nx {
                                    let value = grid.sample(x as i64, y as i64, z as i64, 0);
                                    if listed(0, x) && listed(1, y) && listed(2, z) {
                                        brute = brute.max(value);
                                    }
                                    if weighted(0, x) && weighted(1, y) && weighted(2, z) {
                                        reached = reached.max(value);
                                    }
                                }
                            }
                        }
                        assert_eq!(majorant.value(cell), brute, "cell {cell:?} of {n}³");
                        assert!(reached <= brute, "cell {cell:?} of {n}³ misses a sample");
                    }
                }
            }
        }
    }

    #[test]
    fn the_dda_crosses_the_cells_a_brute_force_walk_finds() {
        let grid = grid([7, 5, 9]);
        let majorant = MajorantGrid::new(&grid, 16, None).unwrap();
        let n = 16.0;
        let mut rng_state = 12345_u64;
        let mut uniform = || {
            rng_state = rng_state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng_state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut rays: Vec<Ray> = vec![
            Ray::parse("-1.5,1.5,2.5:1.5,1.5,2.5").unwrap(),
            Ray::parse("1.5,0.2,2.9:-1.5,2.9,2.1").unwrap(),
            Ray::parse("0.25,-1,2.5:0.25,4,2.5").unwrap(),
        ];
        for _ in 0..200 {
            let mut point = || {
                DVec3::new(
                    -2.0 + 4.0 * uniform(),
                    -1.0 + 5.0 * uniform(),
                    1.5 + 2.0 * uniform(),
                )
            };
            rays.push(Ray {
                from: point(),
                to: point(),
            });
        }
        let mut checked = 0;
        for ray in rays {
            let Ok(clipped) = grid.clip(&ray) else {
                continue;
            };
            checked += 1;
            let crossings = majorant.segments(&clipped);
            // Brute force: every t where a cell coordinate is a whole number, sorted; the cell of
            // each gap's middle.
            let extent = grid.max() - grid.min();
            let cell_of = |t: f64| {
                let c = (clipped.point(t) - grid.min()) / extent * n;
                [0, 1, 2].map(|a| (c[a].floor().max(0.0) as usize).min(15))
            };
            let mut breaks = vec![0.0, clipped.length];
            for axis in 0..3 {
                let c0 = (clipped.entry[axis] - grid.min()[axis]) / extent[axis] * n;
                let k = clipped.direction[axis] / extent[axis] * n;
                if k == 0.0 {
                    continue;
                }
                for plane in 1..16 {
                    let t = (f64::from(plane) - c0) / k;
                    if t > 1e-12 && t < clipped.length - 1e-12 {
                        breaks.push(t);
                    }
                }
            }
            breaks.sort_by(f64::total_cmp);
            breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-12);
            let brute: Vec<[usize; 3]> = breaks
                .windows(2)
                .map(|pair| cell_of(0.5 * (pair[0] + pair[1])))
                .collect();
            let walked: Vec<[usize; 3]> = crossings
                .iter()
                .filter(|crossing| crossing.t_max - crossing.t_min > 1e-12)
                .map(|crossing| crossing.cell)
                .collect();
            assert_eq!(walked, brute, "{}", ray.to_text());
            assert_eq!(crossings[0].t_min, 0.0);
            assert_eq!(crossings[crossings.len() - 1].t_max, clipped.length);
            for pair in crossings.windows(2) {
                assert_eq!(pair[0].t_max, pair[1].t_min);
            }
            for crossing in &crossings {
                assert_eq!(crossing.sigma_maj, majorant.value(crossing.cell));
            }
        }
        assert!(checked > 50, "only {checked} rays hit the box");
    }
}
