#![forbid(unsafe_code)]
//! Piecewise-linear extinction along `[0, L]`, with O(1) lookups, exact optical depth and its
//! exact inverse (docs/theory.md §2 and §6).

use crate::numerics::unchecked::{CLUSTER, Index, Line, OfKind, SegmentIndex};

/// A point `(t, μ)` of a piecewise-linear profile as a user gives it.
pub type ProfilePoint = [f64; 2];

/// One linear piece `μ(t) = mu0 + slope · (t − t0)` on `[t0, t1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSegment {
    /// Start of the piece.
    pub t0: f64,
    /// End of the piece (exclusive).
    pub t1: f64,
    /// Value just right of `t0`.
    pub mu0: f64,
    /// Value just left of `t1`.
    pub mu1: f64,
    /// `(mu1 − mu0) / (t1 − t0)`.
    pub slope: f64,
}

impl LinearSegment {
    /// The value at `t`, extrapolating the piece's line.
    #[inline(always)]
    pub fn eval(&self, t: f64) -> f64 {
        self.mu0 + self.slope * (t - self.t0)
    }

    /// `∫_{t0}^{t} μ`, for `t` inside the piece.
    #[inline]
    pub fn optical_depth_to(&self, t: f64) -> f64 {
        let s = t - self.t0;
        s * (self.mu0 + 0.5 * self.slope * s)
    }

    /// The whole piece's optical depth, `(mu0 + mu1)(t1 − t0)/2`.
    pub fn optical_depth(&self) -> f64 {
        0.5 * (self.mu0 + self.mu1) * (self.t1 - self.t0)
    }

    /// The distance `s` from `t0` at which the optical depth reaches `r`, or `None` when the
    /// piece's whole depth is below `r`. Uses the cancellation-free form of docs/theory.md §2.
    #[inline]
    pub fn solve_depth(&self, r: f64) -> Option<f64> {
        if r <= 0.0 {
            return Some(0.0);
        }
        let discriminant = self.mu0 * self.mu0 + 2.0 * self.slope * r;
        if discriminant < 0.0 {
            return None;
        }
        let denominator = self.mu0 + discriminant.sqrt();
        if denominator <= 0.0 {
            return None;
        }
        let s = 2.0 * r / denominator;
        (s <= self.t1 - self.t0).then_some(s)
    }
}

/// The value of the function through `points` just left (`side_right = false`) or just right of
/// `t`. Outside the points the end values hold. `points` is sorted by `t` and non-empty.
pub fn eval_points(points: &[ProfilePoint], t: f64, side_right: bool) -> f64 {
    let n = points.len();
    if side_right {
        let after = points.partition_point(|p| p[0] <= t);
        if after == 0 {
            return points[0][1];
        }
        if after == n {
            return points[n - 1][1];
        }
        interpolate(points[after - 1], points[after], t)
    } else {
        let at_or_after = points.partition_point(|p| p[0] < t);
        if at_or_after == 0 {
            return points[0][1];
        }
        if at_or_after == n {
            return points[n - 1][1];
        }
        interpolate(points[at_or_after - 1], points[at_or_after], t)
    }
}

fn interpolate(a: ProfilePoint, b: ProfilePoint, t: f64) -> f64 {
    let width = b[0] - a[0];
    if width <= 0.0 {
        return b[1];
    }
    let x = (t - a[0]) / width;
    a[1] + (b[1] - a[1]) * x
}

/// A piecewise-linear function on `[0, L]` made of contiguous [`LinearSegment`]s.
///
/// Lookups go through a bucket index over `t`, so they cost O(1) for any profile whose points are
/// not wildly clustered, and O(log n) in the worst case.
#[derive(Clone, Debug)]
pub struct LinearProfile {
    length: f64,
    segments: Vec<LinearSegment>,
    /// `tau_start[i] = τ(0, segments[i].t0)`; one more entry holds the total.
    tau_start: Vec<f64>,
    /// The lines of the segments, the bucket words and the lookups that read them without
    /// bounds checks (argued once, in [`SegmentIndex::new`] and
    /// [`SegmentIndex::with_replicas`]).
    index: SegmentIndex,
}

/// A profile's lookup by the kind of its index ([`LinearProfile::kinded`]).
#[derive(Clone, Copy, Debug)]
pub(crate) enum KindedLookup<'a> {
    /// [`Index::Buckets`].
    Buckets(OfKind<'a, { Index::Buckets as u8 }>),
    /// [`Index::Direct`].
    Direct(OfKind<'a, { Index::Direct as u8 }>),
    /// [`Index::DirectOnGrid`].
    DirectOnGrid(OfKind<'a, { Index::DirectOnGrid as u8 }>),
    /// [`Index::Warped`].
    Warped(OfKind<'a, { Index::Warped as u8 }>),
}

/// The share of the ray, at most, over which [`LinearProfile::eval`]'s first guess (the bucket's
/// own segment) may miss, for it to be tried first: a branch taken this rarely is foreseen.
const BUCKET_MISS_SHARE: f64 = 1e-3;

/// The most segments of a profile whose [`Index::Buckets`] index has replicas in front of its
/// bucket words (`SegmentIndex::with_replicas`).
const REPLICATED_SEGMENTS: usize = 16;

/// Replicas for each break, at least: at most one replica in this many holds a break, so that
/// the first guess misses at most that share of the ray (16, 64 and 128 ran the 8-point bench
/// profile at the same speed).
const REPLICAS_PER_BREAK: usize = 64;

/// The most replicas: 32 KiB of lines.
const MOST_REPLICAS: usize = 1024;

/// The segments from which a profile whose points are not evenly spread is tried with an
/// [`Index::Warped`] index: its bucket words and lines (48 bytes a segment) then take 384 KiB or
/// more, most of a core's second-level cache (512 KiB on the machines this was measured on),
/// and the warped index reads the lines alone, with a table of knot intervals an eighth of their
/// size or less. Under Miri, whose interpreter takes minutes over a profile of 8 192 points, the
/// same index is built from 64 segments (the unchecked module's tests; the threshold is tuning,
/// not a condition of its accesses).
#[cfg(not(miri))]
pub(crate) const WARPED_SEGMENTS: usize = 8192;
/// See above: the threshold under Miri.
#[cfg(miri)]
pub(crate) const WARPED_SEGMENTS: usize = 64;

/// Segments per knot of the [`Index::Warped`] indices tried, in order: 32 (for 100 000 points,
/// 50 KB of knot intervals, 16 bytes each), then 4 for points whose density changes faster.
const WARPED_SEGMENTS_PER_KNOT: [usize; 2] = [32, 4];

// A `t` belongs to bucket `⌊t · buckets_per_length⌋` (clamped), the very expression a lookup
// evaluates, so records and lookups agree even where rounding moves a break across a bucket edge.
// The words are 4 bytes and the lines 32, so that a long profile's lookups touch a small part of
// the cache: 3.2 MB for 100 000 evenly spread points, the same and 50 KB of knot intervals for
// unevenly but smoothly spread ones, 4.8 MB with bucket words for clustered ones.

impl LinearProfile {
    /// The constant `mu` on `[0, length]`.
    pub fn constant(length: f64, mu: f64) -> Self {
        Self::from_breaks(length, &[0.0, length], |_, _| (mu, mu))
    }

    /// The sum over `components` of the functions through each one's points, on `[0, length]`.
    /// Each `components[k]` is sorted by `t` and non-empty; `offset` is added everywhere.
    pub fn sum_of_points(length: f64, components: &[&[ProfilePoint]], offset: f64) -> Self {
        let mut breaks: Vec<f64> = vec![0.0, length];
        for points in components {
            breaks.extend(
                points
                    .iter()
                    .map(|p| p[0])
                    .filter(|&t| t > 0.0 && t < length),
            );
        }
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        Self::from_breaks(length, &breaks, |a, b| {
            let mut mu_a = offset;
            let mut mu_b = offset;
            for points in components {
                mu_a += eval_points(points, a, true);
                mu_b += eval_points(points, b, false);
            }
            (mu_a, mu_b)
        })
    }

    /// Builds the profile from sorted, distinct break points `0 = b0 < … < bn = length`, with
    /// `values(a, b)` giving the value just right of `a` and just left of `b`.
    fn from_breaks(length: f64, breaks: &[f64], values: impl Fn(f64, f64) -> (f64, f64)) -> Self {
        let mut segments = Vec::with_capacity(breaks.len().saturating_sub(1));
        for pair in breaks.windows(2) {
            let (t0, t1) = (pair[0], pair[1]);
            if t1 <= t0 {
                continue;
            }
            let (mu0, mu1) = values(t0, t1);
            segments.push(LinearSegment {
                t0,
                t1,
                mu0,
                mu1,
                slope: (mu1 - mu0) / (t1 - t0),
            });
        }
        Self::from_segments(length, segments)
    }

    fn from_segments(length: f64, segments: Vec<LinearSegment>) -> Self {
        debug_assert!(!segments.is_empty());
        let mut tau_start = Vec::with_capacity(segments.len() + 1);
        let mut tau = 0.0;
        tau_start.push(0.0);
        for segment in &segments {
            tau += segment.optical_depth();
            tau_start.push(tau);
        }
        // The last segment has no next one (`t` is never past it), and the line after it is
        // reached by `t = +∞` alone.
        let lines: Vec<Line> = segments
            .iter()
            .enumerate()
            .map(|(index, segment)| Line {
                t0: segment.t0,
                mu0: segment.mu0,
                slope: segment.slope,
                t_next: segments
                    .get(index + 1)
                    .map_or(f64::INFINITY, |next| next.t0),
            })
            .chain(std::iter::once(Line {
                t0: f64::INFINITY,
                mu0: 0.0,
                slope: 0.0,
                t_next: f64::INFINITY,
            }))
            .collect();
        // Few segments take replicas in front of the bucket words, unless their points lie on
        // a grid (whose direct index tries the bucket's segment first as well).
        let replicas = Self::replica_count(length, &segments);
        let direct =
            Self::evenly_spaced_buckets(length, &segments).and_then(|buckets_per_length| {
                let on_grid =
                    Self::bucket_miss_share(length, &lines[..segments.len()]) <= BUCKET_MISS_SHARE;
                match (on_grid, replicas) {
                    (true, _) => Some((buckets_per_length, Index::DirectOnGrid)),
                    (false, None) => Some((buckets_per_length, Index::Direct)),
                    (false, Some(_)) => None,
                }
            });
        if let Some((buckets_per_length, kind)) = direct {
            let last_bucket = segments.len() - 1;
            return Self {
                index: SegmentIndex::new(
                    lines,
                    Vec::new(),
                    Vec::new(),
                    buckets_per_length,
                    last_bucket,
                    kind,
                ),
                length,
                segments,
                tau_start,
            };
        }
        let lines = if segments.len() >= WARPED_SEGMENTS {
            match Self::warped_index(length, &segments, lines) {
                Ok(index) => {
                    return Self {
                        index,
                        length,
                        segments,
                        tau_start,
                    };
                }
                Err(lines) => lines,
            }
        } else {
            lines
        };
        // Four buckets a segment: evenly spread points then put at most one break in each
        // bucket, and unevenly spread ones leave fewer buckets with a cluster to search (the
        // graded 100 000-point bench profile, before it took the warped index, ran 5 % faster
        // than with two; eight gained 1 % more for twice the words).
        let bucket_count = (4 * segments.len()).clamp(1, 1 << 22);
        let buckets_per_length = bucket_count as f64 / length;
        // The same expression as `SegmentIndex::bucket_of`.
        let bucket_of = |t: f64| {
            let last = bucket_count - 1;
            ((t * buckets_per_length).max(0.0).min(last as f64) as u32 as usize).min(last)
        };
        let mut first = vec![0u32; bucket_count + 1];
        let mut breaks = vec![0u32; bucket_count];
        // Break `i` (the end of segment `i`, start of `i + 1`) lies in the bucket of its `t`.
        let mut next_bucket = 0usize;
        for (index, segment) in segments[..segments.len() - 1].iter().enumerate() {
            let bucket = bucket_of(segment.t1);
            // Buckets before this one that no break reached begin in segment `index`.
            while next_bucket <= bucket {
                first[next_bucket] = index as u32;
                next_bucket += 1;
            }
            breaks[bucket] += 1;
        }
        for word in &mut first[next_bucket..] {
            *word = (segments.len() - 1) as u32;
        }
        let buckets = first
            .iter()
            .enumerate()
            .map(|(bucket, &word)| {
                if breaks.get(bucket).is_some_and(|&count| count > 1) {
                    word | CLUSTER
                } else {
                    word
                }
            })
            .collect();
        let index = SegmentIndex::new(
            lines,
            buckets,
            Vec::new(),
            buckets_per_length,
            bucket_count - 1,
            Index::Buckets,
        );
        Self {
            index: match replicas {
                Some(count) => index.with_replicas(length, count),
                None => index,
            },
            length,
            segments,
            tau_start,
        }
    }

    /// The replicas in front of the bucket words for a profile of few segments (at most
    /// [`REPLICATED_SEGMENTS`]) over a positive, finite `length`: [`REPLICAS_PER_BREAK`] for
    /// each break, a power of two from 64 (a profile of one segment has 64 copies of its line)
    /// to [`MOST_REPLICAS`]; `None` for more segments or another length.
    fn replica_count(length: f64, segments: &[LinearSegment]) -> Option<usize> {
        let breaks = segments.len() - 1;
        let fits = segments.len() <= REPLICATED_SEGMENTS && length > 0.0 && length.is_finite();
        fits.then(|| {
            (breaks * REPLICAS_PER_BREAK)
                .next_power_of_two()
                .clamp(64, MOST_REPLICAS)
        })
    }

    /// An [`Index::Warped`] index over `lines`, when the guess of the segment from the knots is
    /// within one segment everywhere: tried with a knot every [`WARPED_SEGMENTS_PER_KNOT`]
    /// segments on average, then with more knots; `None` when the points are too unevenly
    /// spread for any (the bucket words then find them): `Err(lines)`, the lines handed back.
    ///
    /// Knot `j` lies at `t_j = j / knots_per_length` and holds the count of segments before
    /// `t_j`, fractional within the segment that holds it (non-decreasing), and the index checks
    /// its guess against every segment ([`SegmentIndex::warped_within_one`]).
    fn warped_index(
        length: f64,
        segments: &[LinearSegment],
        mut lines: Vec<Line>,
    ) -> Result<SegmentIndex, Vec<Line>> {
        let count = segments.len();
        if !((2..=1 << 22).contains(&count) && length > 0.0 && length.is_finite()) {
            return Err(lines);
        }
        for per_knot in WARPED_SEGMENTS_PER_KNOT {
            let knot_count = (count / per_knot).max(1);
            let knots_per_length = knot_count as f64 / length;
            let mut segment = 0;
            let mut previous: f64 = 0.0;
            let knots: Vec<f64> = (0..=knot_count)
                .map(|knot| {
                    let t = knot as f64 / knots_per_length;
                    while segment + 1 < count && segments[segment + 1].t0 <= t {
                        segment += 1;
                    }
                    let piece = &segments[segment];
                    let within = ((t - piece.t0) / (piece.t1 - piece.t0)).clamp(0.0, 1.0);
                    previous = previous.max(segment as f64 + within);
                    previous
                })
                .collect();
            let index = SegmentIndex::new(
                lines,
                Vec::new(),
                knots,
                knots_per_length,
                count - 1,
                Index::Warped,
            );
            if index.warped_within_one(segments.iter().map(|segment| (segment.t0, segment.t1))) {
                return Ok(index);
            }
            lines = index.into_lines();
        }
        Err(lines)
    }

    /// The share of `[0, length]` in one-bucket-per-segment buckets that lies outside the
    /// bucket's own segment (`lines` holds one line per segment, so bucket `b` is `[b w, (b+1) w)`
    /// with `w = length / lines.len()`).
    fn bucket_miss_share(length: f64, lines: &[Line]) -> f64 {
        let width = length / lines.len() as f64;
        let outside: f64 = lines
            .iter()
            .enumerate()
            .map(|(bucket, line)| {
                let (start, end) = (bucket as f64 * width, (bucket + 1) as f64 * width);
                let below = (line.t0.min(end) - start).max(0.0);
                let above = (end - line.t_next.max(start)).max(0.0);
                below + above
            })
            .sum();
        outside / length
    }

    /// `buckets_per_length` of a one-bucket-per-segment index, when every segment `s` lies in
    /// buckets `s − 1` to `s + 1` (so that [`Self::locate`] needs no bucket words); `None` when
    /// the points are not that evenly spread.
    ///
    /// The bucket of `t` is the expression of `SegmentIndex::bucket_of`, which is monotone in `t`, so
    /// checking each segment's two ends covers every `t` inside it.
    fn evenly_spaced_buckets(length: f64, segments: &[LinearSegment]) -> Option<f64> {
        let count = segments.len();
        if !(2..=1 << 22).contains(&count) {
            return None;
        }
        let buckets_per_length = count as f64 / length;
        let last = (count - 1) as f64;
        let bucket_of = |t: f64| (t * buckets_per_length).max(0.0).min(last) as u32 as usize;
        segments
            .iter()
            .enumerate()
            .all(|(index, segment)| {
                bucket_of(segment.t0) + 1 >= index && bucket_of(segment.t1) <= index + 1
            })
            .then_some(buckets_per_length)
    }

    /// The length `L` of the domain `[0, L]`.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The pieces, in order, covering `[0, L]`.
    pub fn segments(&self) -> &[LinearSegment] {
        &self.segments
    }

    /// The index of the piece that holds `t` (the right one at a jump), in O(1) for any profile
    /// whose points are not wildly clustered (see `SegmentIndex::locate` in the audited `unchecked` module); `segments().len()`
    /// for `t = +∞`, which lies past every piece.
    #[inline(always)]
    pub fn locate(&self, t: f64) -> usize {
        self.index.locate(t)
    }

    /// `μ(t)`; right-continuous at jumps. The same value, to the bit, as
    /// `segments()[locate(t)].eval(t)`.
    #[inline(always)]
    pub fn eval(&self, t: f64) -> f64 {
        self.index.eval(t)
    }

    /// The profile's lookup with the kind of its index known ahead, for a loop of many (the
    /// lane kernel), so that the loop holds no branch on the kind. Each lookup is
    /// [`Self::eval`]'s, to the bit.
    pub(crate) fn kinded(&self) -> KindedLookup<'_> {
        const BUCKETS: u8 = Index::Buckets as u8;
        const DIRECT: u8 = Index::Direct as u8;
        const ON_GRID: u8 = Index::DirectOnGrid as u8;
        const WARPED: u8 = Index::Warped as u8;
        if let Some(lookup) = self.index.of_kind::<DIRECT>() {
            KindedLookup::Direct(lookup)
        } else if let Some(lookup) = self.index.of_kind::<ON_GRID>() {
            KindedLookup::DirectOnGrid(lookup)
        } else if let Some(lookup) = self.index.of_kind::<BUCKETS>() {
            KindedLookup::Buckets(lookup)
        } else if let Some(lookup) = self.index.of_kind::<WARPED>() {
            KindedLookup::Warped(lookup)
        } else {
            unreachable!("an index of no kind")
        }
    }

    /// `τ(0, t)`, exactly; `t` is clamped to `[0, L]`.
    pub fn optical_depth_to(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.length);
        let index = self.locate(t);
        self.tau_start[index] + self.segments[index].optical_depth_to(t)
    }

    /// `τ(0, L)`.
    pub fn total_optical_depth(&self) -> f64 {
        self.tau_start[self.segments.len()]
    }

    /// The exact inverse of `τ(0, ·)`: the `t` at which the optical depth reaches `r`, or `None`
    /// when `r ≥ τ(0, L)`.
    pub fn invert_optical_depth(&self, r: f64) -> Option<f64> {
        if r.is_nan() || r >= self.total_optical_depth() {
            return None;
        }
        let r = r.max(0.0);
        // Last segment whose start depth is ≤ r.
        let index = self.tau_start[..self.segments.len()]
            .partition_point(|&tau| tau <= r)
            .saturating_sub(1);
        for segment_index in index..self.segments.len() {
            let segment = &self.segments[segment_index];
            let remaining = r - self.tau_start[segment_index];
            if let Some(s) = segment.solve_depth(remaining) {
                return Some(segment.t0 + s);
            }
        }
        // Rounding left `r` a hair above the last piece: the end of the medium.
        Some(self.length)
    }

    /// The largest value on `[a, b]`, exactly (the maximum of a piecewise-linear function is at a
    /// break point or an end).
    pub fn max_on(&self, a: f64, b: f64) -> f64 {
        self.fold_on(a, b, f64::NEG_INFINITY, f64::max)
    }

    /// The smallest value on `[a, b]`, exactly.
    pub fn min_on(&self, a: f64, b: f64) -> f64 {
        self.fold_on(a, b, f64::INFINITY, f64::min)
    }

    fn fold_on(&self, a: f64, b: f64, init: f64, fold: impl Fn(f64, f64) -> f64) -> f64 {
        let mut value = init;
        let first = self.locate(a);
        for segment in &self.segments[first..] {
            if segment.t0 >= b && segment.t0 > a {
                break;
            }
            let start = a.max(segment.t0);
            let end = b.min(segment.t1);
            value = fold(value, segment.eval(start));
            // The left limit at the end of the piece, unless the interval stops inside it.
            let end_value = if end >= segment.t1 {
                segment.mu1
            } else {
                segment.eval(end)
            };
            value = fold(value, end_value);
        }
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step() -> LinearProfile {
        let points = [
            [0.0, 0.5],
            [1.0, 0.5],
            [1.0, 3.0],
            [2.5, 3.0],
            [2.5, 0.2],
            [4.0, 0.2],
        ];
        LinearProfile::sum_of_points(4.0, &[&points], 0.1)
    }

    #[test]
    fn jumps_are_right_continuous() {
        let profile = step();
        assert!((profile.eval(0.999) - 0.6).abs() < 1e-12);
        assert!((profile.eval(1.0) - 3.1).abs() < 1e-12);
        assert!((profile.eval(2.5) - 0.3).abs() < 1e-12);
        assert!((profile.eval(3.99) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn optical_depth_is_exact_for_the_step() {
        let profile = step();
        let exact = 0.6 * 1.0 + 3.1 * 1.5 + 0.3 * 1.5;
        assert!((profile.total_optical_depth() - exact).abs() < 1e-12);
        assert!((profile.optical_depth_to(2.0) - (0.6 + 3.1)).abs() < 1e-12);
    }

    #[test]
    fn inverse_round_trips_on_a_ramp() {
        let points = [[0.0, 0.0], [2.0, 4.0]];
        let profile = LinearProfile::sum_of_points(2.0, &[&points], 0.0);
        for &t in &[0.01, 0.5, 1.3, 1.99] {
            let r = profile.optical_depth_to(t);
            let back = profile.invert_optical_depth(r).unwrap();
            assert!((back - t).abs() < 1e-12, "{t} -> {r} -> {back}");
        }
        assert_eq!(profile.invert_optical_depth(4.0), None);
    }

    #[test]
    fn points_outside_the_ray_are_clipped_and_ends_extend() {
        let points = [[-1.0, 0.0], [1.0, 2.0], [5.0, 2.0]];
        let profile = LinearProfile::sum_of_points(2.0, &[&points], 0.0);
        assert!((profile.eval(0.0) - 1.0).abs() < 1e-12);
        assert!((profile.eval(1.5) - 2.0).abs() < 1e-12);
        assert!((profile.max_on(0.0, 0.5) - 1.5).abs() < 1e-12);
        assert!((profile.min_on(0.0, 2.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn max_sees_both_sides_of_a_jump() {
        let profile = step();
        // Cells are half open: a jump at the end of [a, b) belongs to the next cell.
        assert!((profile.max_on(0.0, 1.0) - 0.6).abs() < 1e-12);
        assert!((profile.max_on(0.0, 1.5) - 3.1).abs() < 1e-12);
        assert!((profile.max_on(0.0, 0.9) - 0.6).abs() < 1e-12);
        assert!((profile.max_on(2.5, 4.0) - 0.3).abs() < 1e-12);
        assert!((profile.max_on(2.0, 2.5) - 3.1).abs() < 1e-12);
    }

    #[test]
    fn only_long_direct_and_warped_profiles_prefetch_their_lookups() {
        // `count` points on `[0, 4]`: evenly spread, graded (spacing varying smoothly by a
        // factor of 1.9) or clustered towards 0.
        let points = |count: usize, spread: fn(f64) -> f64| -> LinearProfile {
            let points: Vec<ProfilePoint> = (0..count)
                .map(|i| {
                    let x = i as f64 / (count - 1) as f64;
                    [4.0 * spread(x), 1.0 + (i as f64 * 0.618).fract()]
                })
                .collect();
            LinearProfile::sum_of_points(4.0, &[&points], 0.0)
        };
        let even = |x: f64| x;
        let graded = |x: f64| x + 0.3 * (std::f64::consts::TAU * x).sin() / std::f64::consts::TAU;
        let clustered = |x: f64| x.powi(6);
        // 32 bytes a line: 100 000 and 40 000 segments take more than `PREFETCHED_BYTES`, 2 000
        // and 20 000 less (the 40 000 even and graded ones are the sizes of `tests/batched.rs`'s
        // long scenes).
        let cases = [
            (points(100_000, even), Index::DirectOnGrid, true),
            (points(40_000, graded), Index::Warped, true),
            (points(40_000, even), Index::DirectOnGrid, true),
            (points(40_000, clustered), Index::Buckets, false),
            (points(20_000, even), Index::DirectOnGrid, false),
            (points(2_000, graded), Index::Buckets, false),
        ];
        for (profile, kind, prefetches) in &cases {
            let segments = profile.segments().len();
            assert_eq!(profile.index.kind(), *kind, "{segments} segments");
            match profile.kinded() {
                KindedLookup::Buckets(lookup) => check_prefetch(profile, lookup, *prefetches),
                KindedLookup::Direct(lookup) => check_prefetch(profile, lookup, *prefetches),
                KindedLookup::DirectOnGrid(lookup) => check_prefetch(profile, lookup, *prefetches),
                KindedLookup::Warped(lookup) => check_prefetch(profile, lookup, *prefetches),
            }
        }
    }

    /// What the lane kernel calls on `lookup`, the kinded lookup of `profile`: whether it
    /// prefetches (as `prefetches` says), the prefetch (which returns a guess) and the lookup
    /// from a guess.
    fn check_prefetch<const KIND: u8>(
        profile: &LinearProfile,
        lookup: OfKind<'_, KIND>,
        prefetches: bool,
    ) {
        let segments = profile.segments().len();
        assert_eq!(lookup.prefetches(), prefetches, "{segments} segments");
        // A prefetch reads nothing out of bounds for any `t` and changes no value; the lookup
        // from its guess, or from any other, is the lookup's to the bit.
        let mut probes = vec![
            f64::NAN,
            f64::NEG_INFINITY,
            -1.0,
            0.0,
            4.0,
            8.0,
            f64::INFINITY,
        ];
        let ulps = |t: f64, by: i64| f64::from_bits((t.to_bits() as i64 + by) as u64);
        for segment in profile.segments().iter().step_by(97) {
            let t = segment.t0;
            probes.extend([t, ulps(t, -1), ulps(t, 1), 0.5 * (t + segment.t1)]);
        }
        for t in probes {
            let before = profile.eval(t);
            let guess = lookup.prefetch(t);
            assert_eq!(profile.eval(t).to_bits(), before.to_bits(), "t = {t:e}");
            for guess in [guess, guess.wrapping_sub(1), guess + 1, 0, usize::MAX] {
                assert_eq!(
                    lookup.eval_guessed(guess, t).to_bits(),
                    before.to_bits(),
                    "t = {t:e}, guess {guess}"
                );
            }
        }
        // For a prefetching profile the guess is the segment of `t`, but for a sliver.
        if prefetches {
            let right = (0..10_000)
                .map(|k| 4.0 * k as f64 / 10_000.0)
                .filter(|&t| lookup.prefetch(t) == profile.locate(t))
                .count();
            assert!(right >= 9_900, "{right} right guesses of 10 000");
        }
    }

    /// The segment that holds `t` by a plain search: the number of breaks at or before `t`.
    fn locate_by_search(profile: &LinearProfile, t: f64) -> usize {
        let segments = profile.segments();
        segments[..segments.len() - 1].partition_point(|segment| segment.t1 <= t)
    }

    #[test]
    fn bucket_lookup_agrees_with_search_at_and_around_every_break() {
        let uniform: Vec<ProfilePoint> = (0..1001)
            .map(|i| [i as f64 * 0.003, 1.0 + (i % 7) as f64])
            .collect();
        let clustered: Vec<ProfilePoint> = (0..2000)
            .map(|i| [(i as f64 / 1999.0).powi(6) * 5.0, (i % 3) as f64])
            .collect();
        // Evenly spread points over awkward lengths, as sampled data come: `t = L i/(n − 1)`.
        let sampled = |length: f64, count: usize| -> LinearProfile {
            let points: Vec<ProfilePoint> = (0..count)
                .map(|i| {
                    let t = length * i as f64 / (count - 1) as f64;
                    [t, 1.0 + (i as f64 * 0.618).fract()]
                })
                .collect();
            LinearProfile::sum_of_points(length, &[&points], 0.0)
        };
        let evenly = [
            LinearProfile::sum_of_points(3.0, &[&uniform], 0.0),
            sampled(0.7, 7),
            sampled(3.7, 1234),
            sampled(1e-3, 3),
            sampled(4.0, 100_000),
            sampled(1e3, 4097),
            sampled(0.37, 20_001),
        ];
        // No bucket words to read first: a direct index, or replicas in front of the words.
        for profile in &evenly {
            assert!(
                profile.index.kind() != Index::Buckets || profile.index.has_replicas(),
                "{} segments",
                profile.segments().len()
            );
        }
        // Unevenly but smoothly spread points, many: the spacing changes by a factor of 1.9 or
        // of 19 along the ray (`t = L (x + a sin(2πx)/(2π))` for evenly spread `x`).
        let graded = |count: usize, a: f64| -> LinearProfile {
            let tau = std::f64::consts::TAU;
            let points: Vec<ProfilePoint> = (0..count)
                .map(|i| {
                    let x = i as f64 / (count - 1) as f64;
                    [
                        4.0 * (x + a * (tau * x).sin() / tau),
                        1.0 + (i as f64 * 0.618).fract(),
                    ]
                })
                .collect();
            LinearProfile::sum_of_points(4.0, &[&points], 0.0)
        };
        let smooth = [graded(20_000, 0.3), graded(9000, 0.9)];
        for profile in &smooth {
            assert_eq!(
                profile.index.kind(),
                Index::Warped,
                "{} segments",
                profile.segments().len()
            );
        }
        // Clustered points, many: no knots guess them, and the bucket words find them.
        let long_clustered: Vec<ProfilePoint> = (0..10_000)
            .map(|i| [(i as f64 / 9999.0).powi(6) * 5.0, (i % 3) as f64])
            .collect();
        let uneven = [
            LinearProfile::sum_of_points(5.0, &[&clustered], 0.0),
            LinearProfile::sum_of_points(5.0, &[&long_clustered], 0.0),
        ];
        for profile in &uneven {
            assert!(
                profile.index.kind() == Index::Buckets && !profile.index.has_replicas(),
                "{} segments",
                profile.segments().len()
            );
        }
        // Few segments, off any grid: replicas in front of the bucket words, also where
        // segments are slivers far narrower than a replica, a jump included, and where a break
        // lies on a replica's start (1 of 1024 replicas over 4, for the sixteen-point profile).
        let slivers: Vec<ProfilePoint> = vec![
            [0.0, 1.0],
            [1e-9, 2.0],
            [2e-9, 0.5],
            [1.0, 0.5],
            [1.0, 3.0],
            [1.0 + 1e-12, 1.0],
            // A jump strictly inside a replica (1/128 wide here).
            [1.01, 1.0],
            [1.01, 2.5],
            [3.5, 2.0],
        ];
        // Sixteen segments take replicas, seventeen do not (evenly spread enough, they take
        // the direct index).
        let off_grid = |count: usize| -> LinearProfile {
            let points: Vec<ProfilePoint> = (0..count)
                .map(|i| [4.0 * (i as f64 + 0.3) / count as f64, 1.0 + (i % 4) as f64])
                .collect();
            LinearProfile::sum_of_points(4.0, &[&points], 0.0)
        };
        assert_eq!(off_grid(15).segments().len(), 16);
        assert_eq!(off_grid(16).segments().len(), 17);
        assert!(off_grid(16).index.kind() != Index::Buckets);
        let sixteen: Vec<ProfilePoint> = (0..16)
            .map(|i| {
                [
                    0.25 * i as f64 + 0.01 * (i % 3) as f64,
                    1.0 + (i % 5) as f64,
                ]
            })
            .collect();
        // Breaks on a replica's start and an ulp either side of it, over a length that
        // makes the replicas' width inexact, so that rounding decides which replica takes a
        // `t` next to a start: there the one comparison of a lookup through the replica must
        // not be trusted. Four breaks take 256 replicas; the points are placed at the starts
        // that a first profile of as many breaks has.
        let ulps = |t: f64, by: i64| f64::from_bits((t.to_bits() as i64 + by) as u64);
        let at_breaks = |breaks: [f64; 4]| -> LinearProfile {
            // Jumps at the breaks, so that a lookup in the wrong segment gives another value.
            let mut points: Vec<ProfilePoint> = vec![[0.0, 1.0]];
            for (k, t) in breaks.into_iter().enumerate() {
                points.push([t, 1.0 + k as f64]);
                points.push([t, 2.5 + k as f64]);
            }
            points.push([5.0, 1.0]);
            LinearProfile::sum_of_points(5.0, &[&points], 0.0)
        };
        let starts = at_breaks([0.5, 1.0, 1.5, 2.0]).index.replica_starts();
        // (Over 5, the float just below the start of replicas 3, 10 and 20 goes to them.)
        let on_replica_starts = at_breaks([
            starts[3],
            starts[10],
            ulps(starts[20], -1),
            ulps(starts[101], 1),
        ]);
        // A jump at 0: the profile starts at the value after it (its first segment still
        // starts at 0 and has width, so replica 0 holds line 0), and negative `t`, which
        // replica 0 takes, are in segment 0.
        let jump_at_zero: Vec<ProfilePoint> = vec![[0.0, 3.0], [0.0, 1.0], [1.3, 2.0], [3.0, 1.0]];
        let few = [
            on_replica_starts,
            LinearProfile::sum_of_points(3.0, &[&jump_at_zero], 0.0),
            LinearProfile::constant(2.0, 1.5),
            LinearProfile::sum_of_points(4.0, &[&slivers], 0.0),
            LinearProfile::sum_of_points(4.0, &[&sixteen], 0.0),
            step(),
            off_grid(15),
            // A subnormal length (infinitely many replicas per unit length) and a huge one.
            LinearProfile::sum_of_points(5e-324, &[&[[0.0, 1.0], [5e-324, 2.0]]], 0.0),
            LinearProfile::sum_of_points(1e300, &[&[[0.0, 1.0], [3e299, 2.0], [1e300, 0.5]]], 0.0),
        ];
        for profile in &few {
            assert!(
                profile.index.kind() == Index::Buckets && profile.index.has_replicas(),
                "{} segments",
                profile.segments().len()
            );
        }
        // The replicas are what a lookup reads first: the middle of every replica that holds
        // no break is found there (of a profile of finite replicas' width).
        assert_eq!(few[0].index.replica_count(), 256);
        for profile in &few[..7] {
            let hits = profile.index.replica_hits();
            let breaks = profile.segments().len() - 1;
            assert!(
                hits + breaks >= profile.index.replica_count(),
                "{hits} hits of {} replicas with {breaks} breaks",
                profile.index.replica_count()
            );
        }
        // Infinite rays take no replicas (nor does a scene have one).
        assert!(
            !LinearProfile::constant(f64::INFINITY, 1.0)
                .index
                .has_replicas()
        );
        // Points on a grid: each bucket is its own segment but for rounding, so `eval` tries
        // that segment first. Not so where rounding left a sliver of a segment before `L` (the
        // seven points over 0.7 end in one of 2e-16, which shifts every bucket): a profile of
        // so few segments then takes replicas, and one of more the direct index. The step's
        // three segments are even enough for the direct index too, but do not line up with its
        // buckets, and take replicas (above).
        for (index, profile) in evenly.iter().enumerate() {
            assert_eq!(
                profile.index.kind() == Index::DirectOnGrid,
                index != 1,
                "{} segments",
                profile.segments().len()
            );
        }
        assert_eq!(evenly[1].segments().len(), 7);
        assert!(evenly[1].index.kind() == Index::Buckets && evenly[1].index.has_replicas());
        // Whichever way, every lookup must agree with the search.
        for profile in evenly.iter().chain(&uneven).chain(&smooth).chain(&few) {
            let mut probes: Vec<f64> = vec![
                -1.0,
                -0.0,
                -5e-324,
                0.0,
                profile.length(),
                2.0 * profile.length(),
                f64::NAN,
                f64::NEG_INFINITY,
            ];
            for segment in profile.segments() {
                for t in [segment.t0, segment.t1, 0.5 * (segment.t0 + segment.t1)] {
                    probes.push(t);
                    probes.push(f64::from_bits(t.to_bits().saturating_sub(1)));
                    probes.push(f64::from_bits(t.to_bits() + 1));
                }
            }
            for k in 0..10_000 {
                probes.push(profile.length() * k as f64 / 10_000.0);
            }
            // Around every replica's start, where rounding decides which replica takes `t` (at
            // the start 0, the floats below are NaNs here; `-5e-324` is probed above).
            if profile.index.has_replicas() {
                for start in profile.index.replica_starts() {
                    for by in -2..=2 {
                        probes.push(ulps(start, by));
                    }
                }
            }
            // `t = +∞` is past every segment's end, the last one's included: it finds the line
            // after the last (whose value is no number), and reads nothing beyond it, whichever
            // way it is looked up.
            assert_eq!(profile.locate(f64::INFINITY), profile.segments().len());
            assert!(profile.eval(f64::INFINITY).is_nan());
            let kinded = match profile.kinded() {
                KindedLookup::Buckets(lookup) => lookup.eval(f64::INFINITY),
                KindedLookup::Direct(lookup) => lookup.eval(f64::INFINITY),
                KindedLookup::DirectOnGrid(lookup) => lookup.eval(f64::INFINITY),
                KindedLookup::Warped(lookup) => lookup.eval(f64::INFINITY),
            };
            assert!(kinded.is_nan());
            for t in probes {
                // A NaN `t` is in segment 0, as a negative one.
                let index = if t.is_nan() {
                    0
                } else {
                    locate_by_search(profile, t)
                };
                assert_eq!(profile.locate(t), index, "t = {t:e}");
                let exact = profile.segments()[index].eval(t);
                assert!(
                    profile.eval(t).to_bits() == exact.to_bits(),
                    "t = {t:e}: {} != {exact}",
                    profile.eval(t)
                );
                // The lane kernel's lookup, of the kind known ahead, is the same to the bit.
                let kinded = match profile.kinded() {
                    KindedLookup::Buckets(lookup) => lookup.eval(t),
                    KindedLookup::Direct(lookup) => lookup.eval(t),
                    KindedLookup::DirectOnGrid(lookup) => lookup.eval(t),
                    KindedLookup::Warped(lookup) => lookup.eval(t),
                };
                assert_eq!(kinded.to_bits(), exact.to_bits(), "t = {t:e}");
            }
        }
    }

    #[test]
    fn dense_profiles_locate_correctly() {
        let points: Vec<ProfilePoint> = (0..10_000)
            .map(|i| {
                let t = (i as f64 / 9_999.0).powi(4) * 3.0;
                [t, (t * 7.0).sin() + 1.5]
            })
            .collect();
        let profile = LinearProfile::sum_of_points(3.0, &[&points], 0.0);
        for k in 0..1000 {
            let t = k as f64 * 0.003;
            let index = profile.locate(t);
            let segment = profile.segments()[index];
            assert!(segment.t0 <= t && (t < segment.t1 || index + 1 == profile.segments().len()));
            assert!((profile.eval(t) - eval_points(&points, t, true)).abs() < 1e-9);
        }
    }
}
