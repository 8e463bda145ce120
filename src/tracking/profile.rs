//! Piecewise-linear extinction along `[0, L]`, with O(1) lookups, exact optical depth and its
//! exact inverse (THEORY.md §2 and §6).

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
    /// piece's whole depth is below `r`. Uses the cancellation-free form of THEORY.md §2.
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
    /// One word per bucket of `t`, and one more at the end: the segment that holds the smallest
    /// `t` of the bucket, with [`CLUSTER`] set when the bucket holds more than one break.
    buckets: Vec<u32>,
    /// The line of each segment, `(t0, mu0, slope)`, and a last one with `t0 = +∞`: a lookup
    /// reads the line of its bucket's first segment and the `t0` of the next.
    lines: Vec<[f64; 3]>,
    buckets_per_length: f64,
    /// The index of the last bucket, as a float, for the clamp of [`Self::bucket_of`].
    last_bucket: f64,
    /// Whether the points are spread evenly enough (as sampled data are) for a direct index: one
    /// bucket per segment, no bucket words, and the segment of bucket `b` is `b − 1`, `b` or
    /// `b + 1`, decided by the starts of lines `b` and `b + 1` (one memory access, not two in a
    /// row).
    evenly_spaced: bool,
    /// For a long, evenly spread profile: one aligned record per segment, its line and the next
    /// segment's start, so that a lookup reads one cache line (see [`DirectRecord`]); empty
    /// otherwise.
    records: Vec<DirectRecord>,
}

/// A segment's line `(t0, mu0, slope)` and the start `t_next` of the segment after it (`+∞` for
/// the last), 32 bytes aligned to 32 so that a record never straddles two cache lines.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
struct DirectRecord {
    t0: f64,
    mu0: f64,
    slope: f64,
    t_next: f64,
}

/// Evenly spread profiles of at least this many segments get [`DirectRecord`]s: from there on
/// the lines (24 bytes each, so that a lookup often reads two cache lines) outgrow a core's L2.
const RECORDS_FROM_SEGMENTS: usize = 8192;

/// The flag of a bucket word whose bucket holds more than one break (a dense cluster of points),
/// which a binary search then resolves.
///
/// A `t` belongs to bucket `⌊t · buckets_per_length⌋` (clamped), the very expression a lookup
/// evaluates, so records and lookups agree even where rounding moves a break across a bucket
/// edge. The words are 4 bytes and the lines 24, so that a long profile's lookups touch a small
/// part of the cache: 3.2 MB for 100 000 points.
const CLUSTER: u32 = 1 << 31;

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
        let lines: Vec<[f64; 3]> = segments
            .iter()
            .map(|segment| [segment.t0, segment.mu0, segment.slope])
            .chain(std::iter::once([f64::INFINITY, 0.0, 0.0]))
            .collect();
        if let Some(buckets_per_length) = Self::evenly_spaced_buckets(length, &segments) {
            let records = if segments.len() >= RECORDS_FROM_SEGMENTS {
                lines
                    .windows(2)
                    .map(|pair| DirectRecord {
                        t0: pair[0][0],
                        mu0: pair[0][1],
                        slope: pair[0][2],
                        t_next: pair[1][0],
                    })
                    .collect()
            } else {
                Vec::new()
            };
            return Self {
                records,
                length,
                last_bucket: (segments.len() - 1) as f64,
                segments,
                tau_start,
                buckets: Vec::new(),
                lines,
                buckets_per_length,
                evenly_spaced: true,
            };
        }
        // Twice as many buckets as segments: evenly spread points then put at most one break in
        // each bucket.
        let bucket_count = (2 * segments.len()).clamp(1, 1 << 22);
        let buckets_per_length = bucket_count as f64 / length;
        // The same expression as `Self::bucket_of`.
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
        Self {
            length,
            segments,
            tau_start,
            buckets,
            lines,
            buckets_per_length,
            last_bucket: (bucket_count - 1) as f64,
            evenly_spaced: false,
            records: Vec::new(),
        }
    }

    /// `buckets_per_length` of a one-bucket-per-segment index, when every segment `s` lies in
    /// buckets `s − 1` to `s + 1` (so that [`Self::locate`] needs no bucket words); `None` when
    /// the points are not that evenly spread.
    ///
    /// The bucket of `t` is the expression of [`Self::bucket_of`], which is monotone in `t`, so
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

    /// The bucket of `t`: `⌊t · buckets_per_length⌋`, clamped to the buckets (a negative or NaN
    /// `t` goes to bucket 0). The clamp is done in floating point, which makes the conversion to
    /// an integer cheap.
    #[inline(always)]
    #[allow(unsafe_code)]
    fn bucket_of(&self, t: f64) -> usize {
        let clamped = (t * self.buckets_per_length).max(0.0).min(self.last_bucket);
        // SAFETY: `clamped` is finite and in `[0, last_bucket]` (`max` turns a NaN into 0), and
        // `last_bucket < 2²²` fits a `u32`: the conversion needs no saturation.
        (unsafe { clamped.to_int_unchecked::<u32>() }) as usize
    }

    /// The index of the piece that holds `t` (the right one at a jump).
    ///
    /// One bucket word and one comparison with the next segment's start, with no branch on the
    /// data unless the bucket holds more than one break (dense clusters of points), which a
    /// binary search over the bucket's segments then resolves. No call: a walker's loop that
    /// looks `μt` up keeps its state in registers.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn locate(&self, t: f64) -> usize {
        let bucket = self.bucket_of(t);
        if self.evenly_spaced {
            debug_assert!(bucket + 1 < self.lines.len());
            // SAFETY: `bucket_of` clamps to `last_bucket = segments.len() − 1`, and `lines`
            // holds `segments.len() + 1` lines.
            let (here, next) = unsafe {
                (
                    self.lines.get_unchecked(bucket)[0],
                    self.lines.get_unchecked(bucket + 1)[0],
                )
            };
            // Segment `bucket − 1`, `bucket` or `bucket + 1` (see `evenly_spaced_buckets`); a
            // negative or NaN `t` is in segment 0, as below.
            return (bucket + usize::from(t >= next)).saturating_sub(usize::from(t < here));
        }
        debug_assert!(bucket + 1 < self.buckets.len());
        // SAFETY: `bucket_of` clamps to `last_bucket`, and `buckets` holds `last_bucket + 2`
        // words (one per bucket and one at the end).
        let word = unsafe { *self.buckets.get_unchecked(bucket) };
        let first = (word & !CLUSTER) as usize;
        if word & CLUSTER != 0 {
            // The bucket's segments run from `first` to the next bucket's first.
            // A binary search for the last of them whose start is at or before `t`, written out
            // so that it inlines without a call.
            let (mut low, mut high) = (first, (self.buckets[bucket + 1] & !CLUSTER) as usize);
            while low < high {
                let middle = low + (high - low).div_ceil(2);
                if self.lines[middle][0] <= t {
                    low = middle;
                } else {
                    high = middle - 1;
                }
            }
            return low;
        }
        debug_assert!(first + 1 < self.lines.len());
        // SAFETY: every bucket word holds a segment index below `segments.len()` (it is built
        // from `0..segments.len()`), and `lines` holds `segments.len() + 1` lines.
        let next_start = unsafe { self.lines.get_unchecked(first + 1)[0] };
        first + usize::from(t >= next_start)
    }

    /// `μ(t)`; right-continuous at jumps. The same value, to the bit, as
    /// `segments()[locate(t)].eval(t)`.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn eval(&self, t: f64) -> f64 {
        if !self.records.is_empty() {
            return self.eval_by_record(t);
        }
        let index = self.locate(t);
        debug_assert!(index < self.lines.len());
        // SAFETY: `locate` returns a segment index, below `segments.len() < lines.len()`.
        let [t0, mu0, slope] = unsafe { *self.lines.get_unchecked(index) };
        mu0 + slope * (t - t0)
    }

    /// [`Self::eval`] through the [`DirectRecord`]s: the record of `t`'s bucket holds its
    /// segment unless rounding put `t` in a neighbour (see `evenly_spaced_buckets`), which is rare
    /// for evenly spread points, so the branches are foreseen.
    #[inline(always)]
    #[allow(unsafe_code)]
    fn eval_by_record(&self, t: f64) -> f64 {
        let bucket = self.bucket_of(t);
        debug_assert!(bucket < self.records.len());
        // SAFETY: `bucket_of` clamps to `last_bucket = segments.len() − 1`, and there is one
        // record per segment.
        let record = unsafe { *self.records.get_unchecked(bucket) };
        let index = if t >= record.t0 {
            if t < record.t_next {
                return record.mu0 + record.slope * (t - record.t0);
            }
            // Past the bucket's segment: the next one (the last record's `t_next` is `+∞`, so
            // only `t = +∞` gets here from it, and stays in the last segment).
            (bucket + 1).min(self.records.len() - 1)
        } else {
            // Below the bucket's segment; a negative or NaN `t` is in segment 0, as in `locate`.
            bucket.saturating_sub(1)
        };
        debug_assert!(index < self.records.len());
        // SAFETY: `index` is `bucket − 1 ≥ 0`, or `bucket + 1` clamped to the last record.
        let record = unsafe { *self.records.get_unchecked(index) };
        record.mu0 + record.slope * (t - record.t0)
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
        for profile in &evenly {
            // Long ones look up through their aligned records.
            let long = profile.segments().len() >= RECORDS_FROM_SEGMENTS;
            assert_eq!(!profile.records.is_empty(), long);
            assert!(
                profile.evenly_spaced,
                "{} segments",
                profile.segments().len()
            );
        }
        let uneven = [
            LinearProfile::sum_of_points(5.0, &[&clustered], 0.0),
            LinearProfile::constant(2.0, 1.5),
        ];
        for profile in &uneven {
            assert!(
                !profile.evenly_spaced,
                "{} segments",
                profile.segments().len()
            );
        }
        // The step's three segments are even enough for the direct index; either way it must
        // agree with the search.
        for profile in evenly.iter().chain(&uneven).chain([&step()]) {
            let mut probes: Vec<f64> = vec![
                -1.0,
                0.0,
                profile.length(),
                2.0 * profile.length(),
                f64::NAN,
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
