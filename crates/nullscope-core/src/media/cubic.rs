#![forbid(unsafe_code)]
//! Piecewise-cubic extinction along `[0, L]`: the density a trilinear lookup gives along a
//! straight ray through a grid (docs/theory.md §10), with its exact optical depth (a quartic per
//! piece), its inverse, and its exact extrema.

use crate::media::profile::LinearProfile;

/// One cubic piece `μ(t) = c₀ + c₁·s + c₂·s² + c₃·s³`, `s = t − t0`, on `[t0, t1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicPiece {
    /// Start of the piece.
    pub t0: f64,
    /// End of the piece (exclusive).
    pub t1: f64,
    /// The coefficients `[c₀, c₁, c₂, c₃]` in `s = t − t0`.
    pub coefficients: [f64; 4],
}

impl CubicPiece {
    /// The value at distance `s` from `t0` (the cubic itself, not clamped).
    #[inline(always)]
    pub fn eval_local(&self, s: f64) -> f64 {
        let [c0, c1, c2, c3] = self.coefficients;
        c0 + s * (c1 + s * (c2 + s * c3))
    }

    /// The value at `t`.
    #[inline(always)]
    pub fn eval(&self, t: f64) -> f64 {
        self.eval_local(t - self.t0)
    }

    /// `∫_{t0}^{t0+s} μ`.
    #[inline]
    pub fn depth_local(&self, s: f64) -> f64 {
        let [c0, c1, c2, c3] = self.coefficients;
        s * (c0 + s * (0.5 * c1 + s * (c2 / 3.0 + s * (0.25 * c3))))
    }

    /// The piece's width `t1 − t0`.
    pub fn width(&self) -> f64 {
        self.t1 - self.t0
    }

    /// The whole piece's optical depth.
    pub fn optical_depth(&self) -> f64 {
        self.depth_local(self.width())
    }

    /// The distance `s ∈ [0, width]` from `t0` at which the piece's optical depth reaches `r`,
    /// or `None` when its whole depth is below `r`. The depth is non-decreasing (`μ ≥ 0`), so
    /// Newton's steps are kept inside a shrinking bracket; the answer is good to rounding.
    pub fn solve_depth(&self, r: f64) -> Option<f64> {
        let width = self.width();
        if r <= 0.0 {
            return Some(0.0);
        }
        if self.optical_depth() < r {
            return None;
        }
        let (mut lo, mut hi) = (0.0, width);
        // A first guess as if μ were its mean over the piece.
        let mean = self.optical_depth() / width;
        let mut s = if mean > 0.0 {
            (r / mean).clamp(0.0, width)
        } else {
            0.5 * width
        };
        for _ in 0..100 {
            let residual = self.depth_local(s) - r;
            if residual > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            if residual == 0.0 || hi - lo <= 4.0 * f64::EPSILON * width.max(self.t1.abs()) {
                return Some(s);
            }
            let slope = self.eval_local(s);
            let newton = s - residual / slope;
            let next = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if next == s {
                return Some(s);
            }
            s = next;
        }
        Some(s)
    }

    /// The largest and smallest values on `[t0 + a, t0 + b]` (local `0 ≤ a ≤ b ≤ width`): at the
    /// ends, or where the derivative `c₁ + 2c₂s + 3c₃s²` vanishes between them.
    pub fn extrema_local(&self, a: f64, b: f64) -> (f64, f64) {
        let [_, c1, c2, c3] = self.coefficients;
        let mut max = self.eval_local(a).max(self.eval_local(b));
        let mut min = self.eval_local(a).min(self.eval_local(b));
        let mut consider = |s: f64| {
            if s > a && s < b {
                let value = self.eval_local(s);
                max = max.max(value);
                min = min.min(value);
            }
        };
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
        if qa == 0.0 {
            if qb != 0.0 {
                consider(-qc / qb);
            }
        } else {
            let discriminant = qb * qb - 4.0 * qa * qc;
            if discriminant >= 0.0 {
                // The cancellation-free pair of roots.
                let q = -0.5 * (qb + qb.signum() * discriminant.sqrt());
                if q != 0.0 {
                    consider(q / qa);
                    consider(qc / q);
                } else {
                    consider(0.0);
                }
            }
        }
        (max, min)
    }

    /// The same cubic written from `t0 + d`: the coefficients of its Taylor expansion there.
    pub fn shifted(&self, d: f64, t0: f64, t1: f64) -> Self {
        let [_, c1, c2, c3] = self.coefficients;
        Self {
            t0,
            t1,
            coefficients: [
                self.eval_local(d),
                c1 + d * (2.0 * c2 + 3.0 * c3 * d),
                c2 + 3.0 * c3 * d,
                c3,
            ],
        }
    }
}

/// A piecewise-cubic function on `[0, L]` made of contiguous [`CubicPiece`]s; the end values
/// hold outside `[0, L]`. Lookups are a binary search over the starts.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicProfile {
    length: f64,
    pieces: Vec<CubicPiece>,
    /// `starts[i] = pieces[i].t0`, apart, for the search.
    starts: Vec<f64>,
    /// `tau_start[i] = τ(0, pieces[i].t0)`; one more entry holds the total.
    tau_start: Vec<f64>,
}

/// A piecewise-cubic profile that could not be built: the first piece that is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("piece {index}: {message}")]
pub struct CubicError {
    /// The index of the piece.
    pub index: usize,
    /// What is wrong with it.
    pub message: String,
}

impl CubicProfile {
    /// Builds the profile from contiguous pieces covering `[0, length]`: the first starts at 0,
    /// each starts where the one before ends, the last ends at `length`, and the cubic is ≥ 0 on
    /// each piece (to rounding: a dip below 0 of `1e-12` of the piece's scale is set to 0 by
    /// [`CubicProfile::eval`]).
    pub fn new(length: f64, pieces: Vec<CubicPiece>) -> Result<Self, CubicError> {
        let error = |index: usize, message: String| Err(CubicError { index, message });
        if pieces.is_empty() {
            return error(
                0,
                "a piecewise-cubic profile needs at least one piece".into(),
            );
        }
        let mut expected_start = 0.0;
        for (index, piece) in pieces.iter().enumerate() {
            if !(piece.t0.is_finite() && piece.t1.is_finite())
                || piece.coefficients.iter().any(|c| !c.is_finite())
            {
                return error(index, "t0, t1 and the coefficients must be finite".into());
            }
            if piece.t0 != expected_start {
                return error(
                    index,
                    format!(
                        "starts at t = {}, where the piece before ends at t = {expected_start} \
                         (pieces must be contiguous from t = 0)",
                        piece.t0
                    ),
                );
            }
            if piece.t1 <= piece.t0 {
                return error(
                    index,
                    format!(
                        "ends at t = {} before it starts at t = {}",
                        piece.t1, piece.t0
                    ),
                );
            }
            let (max, min) = piece.extrema_local(0.0, piece.width());
            let scale = piece
                .coefficients
                .iter()
                .fold(max.abs(), |s, c| s.max(c.abs()));
            if min < -1e-12 * scale.max(f64::MIN_POSITIVE) {
                return error(
                    index,
                    format!(
                        "the cubic falls to {min} on [{}, {}]; extinction must be ≥ 0",
                        piece.t0, piece.t1
                    ),
                );
            }
            expected_start = piece.t1;
        }
        if (expected_start - length).abs() > 1e-12 * length.abs().max(1.0) {
            return error(
                pieces.len() - 1,
                format!("the last piece ends at t = {expected_start}, not at L = {length}"),
            );
        }
        Ok(Self::indexed(length, pieces))
    }

    /// The sum of `linear` and of `cubics` (all on `[0, length]`), as one piecewise-cubic
    /// profile whose breaks are all of theirs.
    pub fn sum(length: f64, linear: &LinearProfile, cubics: &[&CubicProfile]) -> Self {
        let mut breaks: Vec<f64> = linear.segments().iter().map(|s| s.t0).collect();
        for cubic in cubics {
            breaks.extend(cubic.starts.iter().copied());
        }
        breaks.push(length);
        breaks.retain(|t| (0.0..=length).contains(t));
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let mut pieces = Vec::with_capacity(breaks.len().saturating_sub(1));
        for pair in breaks.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let middle = 0.5 * (a + b);
            let segment = &linear.segments()[linear.locate(middle)];
            let mut coefficients = [segment.eval(a), segment.slope, 0.0, 0.0];
            for cubic in cubics {
                let piece = &cubic.pieces[cubic.locate(middle)];
                let shifted = piece.shifted(a - piece.t0, a, b).coefficients;
                for (sum, c) in coefficients.iter_mut().zip(shifted) {
                    *sum += c;
                }
            }
            pieces.push(CubicPiece {
                t0: a,
                t1: b,
                coefficients,
            });
        }
        Self::indexed(length, pieces)
    }

    /// The profile of checked `pieces`, with its starts and optical depths.
    fn indexed(length: f64, pieces: Vec<CubicPiece>) -> Self {
        let starts = pieces.iter().map(|piece| piece.t0).collect();
        let mut tau_start = Vec::with_capacity(pieces.len() + 1);
        let mut tau = 0.0;
        for piece in &pieces {
            tau_start.push(tau);
            tau += piece.optical_depth().max(0.0);
        }
        tau_start.push(tau);
        Self {
            length,
            pieces,
            starts,
            tau_start,
        }
    }

    /// The length `L`.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The pieces, in order.
    pub fn pieces(&self) -> &[CubicPiece] {
        &self.pieces
    }

    /// The index of the piece holding `t` (the first or last one outside `[0, L]`).
    #[inline]
    pub fn locate(&self, t: f64) -> usize {
        self.starts
            .partition_point(|&start| start <= t)
            .saturating_sub(1)
    }

    /// `μ(t)`, never below 0; the end values hold outside `[0, L]`.
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.length);
        let piece = &self.pieces[self.locate(t)];
        piece.eval(t.min(piece.t1)).max(0.0)
    }

    /// `τ(0, t)`, for `t` clamped to `[0, L]`.
    pub fn optical_depth_to(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.length);
        let index = self.locate(t);
        let piece = &self.pieces[index];
        self.tau_start[index]
            + piece
                .depth_local((t - piece.t0).min(piece.width()))
                .max(0.0)
    }

    /// `τ(0, L)`.
    pub fn total_optical_depth(&self) -> f64 {
        self.tau_start[self.pieces.len()]
    }

    /// The `t` at which `τ(0, t)` reaches `r`, or `None` when `r ≥ τ(0, L)`.
    pub fn invert_optical_depth(&self, r: f64) -> Option<f64> {
        if r.is_nan() || r >= self.total_optical_depth() {
            return None;
        }
        let r = r.max(0.0);
        // The last piece whose start depth is ≤ r, and whose own depth reaches past r.
        let mut index = self
            .tau_start
            .partition_point(|&tau| tau <= r)
            .saturating_sub(1)
            .min(self.pieces.len() - 1);
        loop {
            let piece = &self.pieces[index];
            if let Some(s) = piece.solve_depth(r - self.tau_start[index]) {
                return Some(piece.t0 + s);
            }
            if index + 1 == self.pieces.len() {
                return None;
            }
            index += 1;
        }
    }

    /// The largest and the smallest `μ` on `[a, b]`, exactly (to rounding).
    pub fn extrema_on(&self, a: f64, b: f64) -> (f64, f64) {
        let a = a.clamp(0.0, self.length);
        let b = b.clamp(a, self.length);
        let mut max = f64::NEG_INFINITY;
        let mut min = f64::INFINITY;
        for piece in &self.pieces[self.locate(a)..] {
            if piece.t0 > b || (piece.t0 == b && b > a) {
                break;
            }
            let lo = (a.max(piece.t0) - piece.t0).min(piece.width());
            let hi = (b.min(piece.t1) - piece.t0).max(lo);
            let (piece_max, piece_min) = piece.extrema_local(lo, hi);
            max = max.max(piece_max);
            min = min.min(piece_min);
        }
        (max.max(0.0), min.max(0.0))
    }

    /// The largest `μ` on `[a, b]`.
    pub fn max_on(&self, a: f64, b: f64) -> f64 {
        self.extrema_on(a, b).0
    }

    /// The smallest `μ` on `[a, b]`.
    pub fn min_on(&self, a: f64, b: f64) -> f64 {
        self.extrema_on(a, b).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile() -> CubicProfile {
        // μ = 1 + s − s² + s³ on [0, 1), then 2 − (t − 1)² on [1, 2].
        CubicProfile::new(
            2.0,
            vec![
                CubicPiece {
                    t0: 0.0,
                    t1: 1.0,
                    coefficients: [1.0, 1.0, -1.0, 1.0],
                },
                CubicPiece {
                    t0: 1.0,
                    t1: 2.0,
                    coefficients: [2.0, 0.0, -1.0, 0.0],
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn optical_depth_is_the_quartic_and_its_inverse_undoes_it() {
        let profile = profile();
        // ∫₀¹ 1 + s − s² + s³ = 1 + 1/2 − 1/3 + 1/4; ∫₀¹ 2 − s² = 2 − 1/3.
        let first = 1.0 + 0.5 - 1.0 / 3.0 + 0.25;
        assert!((profile.optical_depth_to(1.0) - first).abs() < 1e-15);
        assert!((profile.total_optical_depth() - (first + 2.0 - 1.0 / 3.0)).abs() < 1e-14);
        for k in 0..200 {
            let t = 2.0 * f64::from(k) / 200.0;
            let tau = profile.optical_depth_to(t);
            let back = profile.invert_optical_depth(tau).unwrap_or(2.0);
            assert!((back - t).abs() < 1e-13, "t = {t}: back to {back}");
        }
        assert_eq!(profile.invert_optical_depth(10.0), None);
    }

    #[test]
    fn extrema_find_interior_stationary_points() {
        let profile = profile();
        // On [1, 2], 2 − s² peaks at s = 0 (2) and falls to 1; on [0, 1] the cubic rises.
        let (max, min) = profile.extrema_on(1.0, 2.0);
        assert!((max - 2.0).abs() < 1e-15 && (min - 1.0).abs() < 1e-15);
        // A cubic with an interior maximum: 4s(1 − s) peaks at 1 at s = 1/2.
        let bump = CubicPiece {
            t0: 0.0,
            t1: 1.0,
            coefficients: [0.0, 4.0, -4.0, 0.0],
        };
        let (max, min) = bump.extrema_local(0.0, 1.0);
        assert!((max - 1.0).abs() < 1e-15 && min.abs() < 1e-15);
        // And an interior minimum of a true cubic: (s − 1/2)²(s + 1) ≥ 0, zero at s = 1/2.
        let dip = CubicPiece {
            t0: 0.0,
            t1: 1.0,
            coefficients: [0.25, -0.75, 0.0, 1.0],
        };
        let (_, min) = dip.extrema_local(0.0, 1.0);
        assert!(min.abs() < 1e-15, "min {min}");
    }

    #[test]
    fn a_shifted_piece_is_the_same_cubic() {
        let piece = profile().pieces()[0];
        let shifted = piece.shifted(0.3, 0.3, 1.0);
        for k in 0..=10 {
            let t = 0.3 + 0.07 * f64::from(k);
            assert!((piece.eval(t) - shifted.eval(t)).abs() < 1e-14);
        }
    }

    #[test]
    fn bad_pieces_are_named() {
        let gap = CubicProfile::new(
            2.0,
            vec![
                CubicPiece {
                    t0: 0.0,
                    t1: 1.0,
                    coefficients: [1.0, 0.0, 0.0, 0.0],
                },
                CubicPiece {
                    t0: 1.5,
                    t1: 2.0,
                    coefficients: [1.0, 0.0, 0.0, 0.0],
                },
            ],
        )
        .unwrap_err();
        assert_eq!(gap.index, 1);
        let negative = CubicProfile::new(
            1.0,
            vec![CubicPiece {
                t0: 0.0,
                t1: 1.0,
                coefficients: [0.1, -1.0, 0.0, 0.0],
            }],
        )
        .unwrap_err();
        assert!(negative.message.contains("≥ 0"), "{negative}");
    }
}
