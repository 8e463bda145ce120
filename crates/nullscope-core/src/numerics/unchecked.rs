// The one module of the library code with unsafe code (every other module file of both crates
// starts with `#![forbid(unsafe_code)]`; the only other `unsafe` is the counting allocator of the
// test `tests/alloc.rs`). Every block says why it is sound (`clippy::undocumented_unsafe_blocks`
// is denied), and this module's tests run under Miri in CI (`.ci/run`). Why: the segment lookup of a piecewise-linear profile runs once
// per tentative collision, and with bounds-checked indexing and a saturating float-to-integer
// conversion ratio tracking ran 8-10 % slower (`nullscope bench`, best of 10 alternating runs
// each on a shared 2-vCPU machine: homogeneous, 8-point, 100 000-point and graded scenarios
// alike; checked indexing with the unchecked conversion alone was no faster than all checked).
// What it guarantees: every access made
// without a check is in bounds for any `t` (NaN and ±∞ included), because `SegmentIndex::new`
// (and `SegmentIndex::with_replicas`, for the replicas) checks, once, every invariant those
// accesses rely on, and panics when one fails.
// The same holds for `DepthGuide`, the cell lookup of a grid majorant in the lane kernel, which
// runs once per tentative collision too: with bounds checks, a saturating conversion and the cell
// spread over four arrays, the 64-cell grid scenario of `nullscope bench` ran at 34.4 M tentative
// collisions/s, against 40.8 without (three interleaved runs each); `DepthGuide::new` builds every
// array it reads and checks their invariants once.
// And the prefetch of a long profile's line ahead of its lookup (`SegmentIndex::prefetch_as`), an
// intrinsic of a target feature (`sse`), which takes `unsafe` to call though it reads nothing and
// never faults: with it, ratio tracking on the 100 000-point bench profile ran at 78.2-79.2 M
// tentative collisions/s, against 67.5-69.3 without (three interleaved runs each, on a 2-vCPU
// AMD EPYC).
#![allow(unsafe_code)]
//! [`SegmentIndex`]: how [`LinearProfile`](crate::media::profile::LinearProfile) finds the segment of
//! `t` in O(1), and [`DepthGuide`]: how a grid majorant finds the cell where its cumulative
//! optical depth reaches a value, with the bounds checks of both hot lookups proved once, at
//! construction.

/// A segment's line `μ = mu0 + slope (t − t0)` and the start `t_next` of the segment after it,
/// 32 bytes aligned to 32, so that a line never straddles two cache lines and a lookup that stays
/// in its bucket's segment reads one.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct Line {
    pub(crate) t0: f64,
    pub(crate) mu0: f64,
    pub(crate) slope: f64,
    pub(crate) t_next: f64,
}

impl Line {
    /// The line's value at `t`.
    #[inline(always)]
    fn eval(&self, t: f64) -> f64 {
        self.mu0 + self.slope * (t - self.t0)
    }
}

/// How [`SegmentIndex::locate`] finds the segment of `t`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Index {
    /// A bucket word per bucket (four buckets a segment): the bucket's first segment, or a binary
    /// search where the bucket holds a cluster of breaks. A profile of few segments also has
    /// replicas in front of the words ([`SegmentIndex::with_replicas`]): many more buckets, each
    /// a copy of the line of the segment where it starts, of which [`SegmentIndex::eval`] tries
    /// `t`'s first, behind a branch that is foreseen (only the few replicas that hold a break
    /// miss), so that the value waits on one read from a table small enough to stay in the
    /// cache; the words settle the rest.
    Buckets = 0,
    /// Points spread evenly enough (as sampled data are) for one bucket per segment and no
    /// bucket words: the segment of bucket `b` is `b − 1`, `b` or `b + 1`, decided by line `b`
    /// alone.
    Direct = 1,
    /// [`Index::Direct`], where bucket `b` also lies within segment `b` but for a sliver (points
    /// on a grid, whose breaks rounding moves by an ulp): [`SegmentIndex::eval`] then tries
    /// line `b` first, behind a branch that is foreseen.
    DirectOnGrid = 2,
    /// Points spread unevenly but smoothly (their density changes little from one point to the
    /// next), too many for bucket words to stay in the cache: the segment of `t` is guessed
    /// from the points' cumulative count, interpolated between knots spread evenly along the ray
    /// (a table a small part of the lines' size), to within one segment. [`SegmentIndex::eval`]
    /// tries the guess's line first, as for [`Index::DirectOnGrid`], and the line of the guess
    /// decides the rest as for [`Index::Direct`]: one read that misses the cache, not two.
    Warped = 3,
}

/// The size of a profile's lines above which the lane kernel prefetches each lookup's line
/// ([`OfKind::prefetch`]): a core's second-level cache on the machines this was measured on
/// (512 KiB to 1 MiB), below which the lines mostly stay in the cache and a prefetch is work for
/// little. On a 2-vCPU AMD EPYC, prefetching took ratio tracking on an evenly spread profile of
/// 2 000 points (64 KB of lines) from 93.9 to 85.2-87.8 M tentative collisions/s, on one of
/// 10 000 (320 KB) from 85.7-87.2 to 82.1-85.3, and on one of 100 000 (3.2 MB) from 67.5-69.3
/// to 78.2-79.2 (three interleaved runs each).
pub(crate) const PREFETCHED_BYTES: usize = 1 << 20;

/// The flag of a bucket word whose bucket holds more than one break (a dense cluster of points),
/// which a binary search then resolves.
pub(crate) const CLUSTER: u32 = 1 << 31;

/// The lines of a profile's segments (and one after the last, with `t0 = +∞`), the bucket words
/// of [`Index::Buckets`] and their replicas, and the bucket of `t`: `⌊t · buckets_per_length⌋`,
/// clamped to `[0, last_bucket]`.
///
/// Which segment [`Self::locate`] finds is the business of the profile that built the index
/// (`LinearProfile::from_segments`, checked against a plain search by the profile's tests); that
/// it reads only what is there is this type's, argued once at [`Self::new`] (and, for the
/// replicas, at [`Self::with_replicas`]).
#[derive(Clone, Debug)]
pub(crate) struct SegmentIndex {
    lines: Vec<Line>,
    /// One word per bucket and one at the end for [`Index::Buckets`] (the first segment of the
    /// bucket, with [`CLUSTER`] set where it holds more than one break); empty otherwise.
    buckets: Vec<u32>,
    /// For [`Index::Warped`]: for each knot interval `j` (from knot `j` to knot `j + 1`, and one
    /// past the last knot), the line `a + b x` through the counts of segments before its two
    /// knots, in `x = t · buckets_per_length`; empty otherwise.
    intervals: Vec<[f64; 2]>,
    /// `intervals.len() − 1`, as a float, for the clamp of [`Self::warped_interval`].
    knot_count: f64,
    /// For [`Index::Buckets`] with replicas: for each replica (a bucket of width
    /// `1/replicas_per_length`), a copy of the line of the segment that holds its start, its
    /// `t_next` set to `−∞` where some `t` the replica takes could lie before that segment's
    /// start (see [`Self::with_replicas`]); empty otherwise.
    replicas: Vec<Line>,
    /// Replicas per unit length (0 without replicas).
    replicas_per_length: f64,
    /// `replicas.len() − 1`, as a float, for the clamp of [`Self::replica`].
    last_replica: f64,
    /// Buckets (for [`Index::Warped`], knot intervals) per unit length.
    buckets_per_length: f64,
    /// The index of the last bucket, as a float, for the clamp of [`Self::bucket_of`] (for
    /// [`Index::Warped`], of the last segment, for the clamp of [`Self::warped_guess`]).
    last_bucket: f64,
    kind: Index,
}

impl SegmentIndex {
    /// The index over `lines` with the given bucket words, knots, scale, last bucket and kind.
    ///
    /// # Panics
    ///
    /// When one of the invariants below fails (a bug in the caller, not a user error).
    ///
    /// # Safety argument
    ///
    /// This is the only place where the unchecked accesses of this type are argued, but for
    /// those of the replicas (invariant 5, at [`Self::with_replicas`]). It checks:
    ///
    /// 1. `last_bucket ≤ u32::MAX`, so that `last_bucket as f64` is exact, and for any `t` the
    ///    clamp of [`Self::bucket_of`], `(t · buckets_per_length).max(0.0).min(last_bucket)`, is
    ///    finite and in `[0, last_bucket]` (`max` turns a NaN into 0, `min` a `+∞` into
    ///    `last_bucket`): its conversion to `u32` needs no saturation, and `bucket_of(t) ≤
    ///    last_bucket`.
    /// 2. For [`Index::Direct`] and [`Index::DirectOnGrid`]: `last_bucket + 2 ≤ lines.len()`, so
    ///    that line `bucket_of(t)` exists, and so does line `bucket_of(t) + 1`, the largest that
    ///    [`Self::locate`] returns there.
    /// 3. For [`Index::Buckets`]: `buckets.len() = last_bucket + 2`, so that word
    ///    `bucket_of(t)` exists (and word `bucket_of(t) + 1`); and every word, without its
    ///    [`CLUSTER`] flag, is at most `lines.len() − 2`, so that line `first` exists, and
    ///    [`Self::locate`] returns at most `first + 1 ≤ lines.len() − 1` (its binary search stays
    ///    between two words).
    /// 4. For [`Index::Warped`]: `last_bucket + 2 ≤ lines.len()`, as in 2; at least two knots
    ///    and at most `u32::MAX`, each finite, so that every interval's line is finite (checked).
    ///    In [`Self::warped_interval`] the clamped `x` is then finite and in `[0, knot_count]`
    ///    with `knot_count = intervals.len() − 1` (exact as a float): its conversion to `u32`
    ///    needs no saturation, and interval `⌊x⌋` exists. In [`Self::warped_guess`] the count
    ///    `a + b x` is never a NaN (finite `a`, `b` and `x`), and its clamp by comparisons turns
    ///    whatever it is (an overflow to ±∞ included) into a finite value in `[0, last_bucket]`:
    ///    its conversion to `u32` needs no saturation. Then, as for a direct index,
    ///    [`Self::locate`] returns at most `last_bucket + 1 ≤ lines.len() − 1`.
    ///
    /// Nothing changes these fields after `new` (but for the replicas, set once by
    /// [`Self::with_replicas`]): they are private and have no `&mut` accessor.
    pub(crate) fn new(
        lines: Vec<Line>,
        buckets: Vec<u32>,
        knots: Vec<f64>,
        buckets_per_length: f64,
        last_bucket: usize,
        kind: Index,
    ) -> Self {
        assert!(u32::try_from(last_bucket).is_ok(), "{last_bucket} buckets");
        assert!(
            knots.is_empty() || kind == Index::Warped,
            "knots for a {kind:?} index"
        );
        match kind {
            Index::Direct | Index::DirectOnGrid | Index::Warped => {
                assert!(buckets.is_empty(), "bucket words for a {kind:?} index");
                assert!(
                    last_bucket
                        .checked_add(2)
                        .is_some_and(|needed| needed <= lines.len()),
                    "{} lines for bucket (or segment) {last_bucket}",
                    lines.len()
                );
                assert!(
                    kind != Index::Warped
                        || (knots.len() >= 2 && u32::try_from(knots.len()).is_ok()),
                    "{} knots",
                    knots.len()
                );
            }
            Index::Buckets => {
                assert_eq!(buckets.len(), last_bucket + 2, "bucket words");
                let past = lines.len().checked_sub(2);
                assert!(
                    buckets
                        .iter()
                        .all(|&word| past.is_some_and(|past| (word & !CLUSTER) as usize <= past)),
                    "a bucket word beyond the {} lines",
                    lines.len()
                );
            }
        }
        // Interval `j`'s line through `(j, knots[j])` and `(j + 1, knots[j + 1])`, and one past
        // the last knot, flat.
        let intervals: Vec<[f64; 2]> = knots
            .iter()
            .enumerate()
            .map(|(j, &below)| {
                let slope = knots.get(j + 1).map_or(0.0, |&above| above - below);
                [below - slope * j as f64, slope]
            })
            .collect();
        assert!(
            intervals.iter().flatten().all(|value| value.is_finite()),
            "knots whose lines are not finite"
        );
        let knot_count = intervals.len().saturating_sub(1) as f64;
        Self {
            lines,
            buckets,
            intervals,
            knot_count,
            replicas: Vec::new(),
            replicas_per_length: 0.0,
            last_replica: 0.0,
            buckets_per_length,
            last_bucket: last_bucket as f64,
            kind,
        }
    }

    /// This [`Index::Buckets`] index with `count` replicas in front of its bucket words over
    /// `[0, length]`: replica `r` holds a copy of line [`Self::locate`]`(r / replicas_per_length)`
    /// with `replicas_per_length = count / length`, both rounded as the code rounds them.
    ///
    /// A lookup through a replica then compares `t` with the copy's `t_next` alone. Every `t`
    /// the replica takes lies at or after the copy's `t0`, by construction: the replica of a
    /// `t` is `⌊t · replicas_per_length⌋`, clamped, which is monotone in `t`, so where the float
    /// just below `t0` goes to an earlier replica, so does every `t` before `t0`. Replica 0
    /// also takes every negative and NaN `t`, which lie in segment 0, so its copy must be of
    /// line 0 (as it always is for a `LinearProfile`, whose first segment starts at 0 and has
    /// width, but the index does not rely on it). A replica that fails
    /// this (a break on its start, within rounding) has its copy's `t_next` set to `−∞`, so
    /// that every lookup there goes on to the bucket words.
    ///
    /// # Panics
    ///
    /// When the index is not of [`Index::Buckets`] or has replicas already, `count` is 0 or
    /// above `u32::MAX`, or `length` is not positive and finite (a bug in the caller).
    ///
    /// # Safety argument
    ///
    /// 5. For [`Index::Buckets`] with replicas, on top of invariant 3: `1 ≤ replicas.len() ≤
    ///    u32::MAX` (checked) with `last_replica = replicas.len() − 1` exactly as a float, so
    ///    that the clamp of [`Self::replica`] is finite and in `[0, last_replica]` for any `t`:
    ///    its conversion to `u32` needs no saturation, and indexes `replicas`. Every replica is
    ///    a copy of one of the lines, made here (with at most its `t_next` lowered to `−∞`), so
    ///    that a lookup that takes it gives that line's value.
    pub(crate) fn with_replicas(mut self, length: f64, count: usize) -> Self {
        assert!(
            self.kind == Index::Buckets && self.replicas.is_empty(),
            "replicas in front of a {:?} index with {} replicas",
            self.kind,
            self.replicas.len()
        );
        assert!(
            count >= 1 && u32::try_from(count).is_ok(),
            "{count} replicas"
        );
        assert!(
            length > 0.0 && length.is_finite(),
            "replicas over a length of {length}"
        );
        let replicas_per_length = count as f64 / length;
        self.replicas = (0..count)
            .map(|replica| {
                let index = self.locate(replica as f64 / replicas_per_length);
                let mut line = self.lines[index];
                // Segment 0 holds every `t` before its end (negative and NaN ones included);
                // another segment, only the `t` from its start, which the float just below it
                // must not reach this replica for (see above).
                let takes_only_from_start = index == 0
                    || (replica > 0
                        && line.t0 > 0.0
                        && f64::from_bits(line.t0.to_bits() - 1) * replicas_per_length
                            < replica as f64);
                if !takes_only_from_start {
                    line.t_next = f64::NEG_INFINITY;
                }
                line
            })
            .collect();
        self.replicas_per_length = replicas_per_length;
        self.last_replica = (count - 1) as f64;
        self
    }

    /// Whether the index has replicas (for the profile's tests).
    #[cfg(test)]
    pub(crate) fn has_replicas(&self) -> bool {
        !self.replicas.is_empty()
    }

    /// The number of replicas (for the profile's tests).
    #[cfg(test)]
    pub(crate) fn replica_count(&self) -> usize {
        self.replicas.len()
    }

    /// Where each replica starts, `r / replicas_per_length` (for the profile's tests).
    #[cfg(test)]
    pub(crate) fn replica_starts(&self) -> Vec<f64> {
        (0..self.replicas.len())
            .map(|replica| replica as f64 / self.replicas_per_length)
            .collect()
    }

    /// How many replicas hold the middle of their own bucket, so that a lookup there takes the
    /// replica (for the profile's tests).
    #[cfg(test)]
    pub(crate) fn replica_hits(&self) -> usize {
        (0..self.replicas.len())
            .filter(|&replica| {
                let t = (replica as f64 + 0.5) / self.replicas_per_length;
                let line = &self.replicas[replica];
                t >= line.t0 && t < line.t_next
            })
            .count()
    }

    /// The replica of `t` for an index with replicas: `⌊t · replicas_per_length⌋`, clamped as
    /// [`Self::bucket_of`] clamps.
    #[inline(always)]
    fn replica(&self, t: f64) -> &Line {
        debug_assert!(self.kind == Index::Buckets && !self.replicas.is_empty());
        let clamped = (t * self.replicas_per_length)
            .max(0.0)
            .min(self.last_replica);
        debug_assert!((0.0..=self.last_replica).contains(&clamped));
        // SAFETY: invariant 5 of `Self::with_replicas`.
        let replica = (unsafe { clamped.to_int_unchecked::<u32>() }) as usize;
        debug_assert!(replica < self.replicas.len());
        // SAFETY: as above.
        unsafe { self.replicas.get_unchecked(replica) }
    }

    /// Whether the guess of this warped index is within one segment of the right one for every
    /// `t` of every segment, given as its ends `(t0, t1)` in order (the `position`-th pair is
    /// segment `position`); `false` for an index of another kind.
    ///
    /// Within a knot interval the guess is monotone in `x` (rounding keeps `a + b x` monotone,
    /// whatever the sign of `b`), and `x` is monotone in `t`: so
    /// checking it at both ends of each piece where a segment and an interval overlap covers
    /// every `t` of the piece, and [`Self::locate`]'s step of one, by the guess's line, is exact.
    pub(crate) fn warped_within_one(&self, segments: impl Iterator<Item = (f64, f64)>) -> bool {
        if self.kind != Index::Warped {
            return false;
        }
        segments.enumerate().all(|(position, (t0, t1))| {
            let (first, x0) = self.warped_interval(t0);
            let (last, x1) = self.warped_interval(t1);
            (first..=last).all(|interval| {
                let left = if interval == first {
                    x0
                } else {
                    interval as f64
                };
                let right = if interval == last {
                    x1
                } else {
                    (interval + 1) as f64
                };
                // `interval` lies between two results of `warped_interval`: below
                // `intervals.len()`. Both ends against both bounds, so that the check holds
                // whichever way the guess runs.
                let (at_left, at_right) = (
                    self.warped_guess(interval, left),
                    self.warped_guess(interval, right),
                );
                at_left.min(at_right) + 1 >= position && at_left.max(at_right) <= position + 1
            })
        })
    }

    /// The lines, the index given up (for a profile that tries another kind).
    pub(crate) fn into_lines(self) -> Vec<Line> {
        self.lines
    }

    /// How lookups find the segment of `t` (for the profile's tests).
    #[cfg(test)]
    pub(crate) fn kind(&self) -> Index {
        self.kind
    }

    /// The bucket of `t`: `⌊t · buckets_per_length⌋`, clamped to the buckets (a negative or NaN
    /// `t` goes to bucket 0). The clamp is done in floating point, which makes the conversion to
    /// an integer cheap. At most `last_bucket`.
    #[inline(always)]
    fn bucket_of(&self, t: f64) -> usize {
        let clamped = (t * self.buckets_per_length).max(0.0).min(self.last_bucket);
        debug_assert!((0.0..=self.last_bucket).contains(&clamped));
        // SAFETY: invariant 1 of `Self::new`.
        (unsafe { clamped.to_int_unchecked::<u32>() }) as usize
    }

    /// Where `t` falls among the knots of [`Index::Warped`]: `x = t · buckets_per_length`,
    /// clamped to `[0, knot_count]` (a NaN to 0), and the knot interval `⌊x⌋`, at most
    /// `knot_count` (the interval past the last knot, where `x = knot_count`, holds a copy of
    /// the last knot at both ends).
    #[inline(always)]
    fn warped_interval(&self, t: f64) -> (usize, f64) {
        debug_assert!(self.kind == Index::Warped);
        let x = t * self.buckets_per_length;
        // Comparisons rather than `f64::max` and `f64::min`, so that each is one instruction
        // (a NaN fails the first and becomes 0).
        let x = if x > 0.0 { x } else { 0.0 };
        let x = if x < self.knot_count {
            x
        } else {
            self.knot_count
        };
        debug_assert!((0.0..=self.knot_count).contains(&x));
        // SAFETY: invariant 4 of `Self::new` (this is only called for a warped index).
        let interval = unsafe { x.to_int_unchecked::<u32>() };
        (interval as usize, x)
    }

    /// The guess of [`Index::Warped`] at `x` in knot interval `interval` (as
    /// [`Self::warped_interval`] gives them, or `x` at either end of the interval, finite): the
    /// count of segments before it, interpolated between the interval's two knots and rounded
    /// down, clamped to `[0, last_bucket]`. Monotone in `x` within an interval of
    /// non-decreasing knots.
    ///
    /// Private, because its read is unchecked: `interval` must be below `intervals.len()`,
    /// which [`Self::warped_interval`] ensures on a warped index (invariant 4 of `Self::new`),
    /// and which every caller here takes from it or from between two of its results.
    #[inline(always)]
    fn warped_guess(&self, interval: usize, x: f64) -> usize {
        debug_assert!(self.kind == Index::Warped && interval < self.intervals.len());
        // SAFETY: the caller's `interval` is below `intervals.len()` (see above).
        let [a, b] = unsafe { *self.intervals.get_unchecked(interval) };
        let count = a + b * x;
        // Comparisons, one instruction each; a count below 0 (by rounding) becomes 0.
        let count = if count > 0.0 { count } else { 0.0 };
        let count = if count < self.last_bucket {
            count
        } else {
            self.last_bucket
        };
        debug_assert!((0.0..=self.last_bucket).contains(&count));
        // SAFETY: invariant 4 of `Self::new`.
        (unsafe { count.to_int_unchecked::<u32>() }) as usize
    }

    /// The line of `t`'s bucket (for [`Index::Warped`], of its guess), with the bucket, for a
    /// direct or warped index.
    #[inline(always)]
    fn direct_line(&self, kind: Index, t: f64) -> (usize, &Line) {
        debug_assert!(kind == self.kind && kind != Index::Buckets);
        let bucket = if kind == Index::Warped {
            let (interval, x) = self.warped_interval(t);
            self.warped_guess(interval, x)
        } else {
            self.bucket_of(t)
        };
        debug_assert!(bucket < self.lines.len());
        // SAFETY: invariants 2 and 4 of `Self::new` (this is only called for a direct or warped
        // index).
        (bucket, unsafe { self.lines.get_unchecked(bucket) })
    }

    /// The index of the segment that holds `t` (the right one at a jump), below `lines.len()`;
    /// for `t = +∞`, past every segment, the line after the last (`lines.len() − 1`), whatever
    /// the kind.
    ///
    /// One bucket word and one comparison with the next segment's start, with no branch on the
    /// data unless the bucket holds more than one break (dense clusters of points), which a
    /// binary search over the bucket's segments then resolves. No call: a walker's loop that
    /// looks `μt` up keeps its state in registers.
    #[inline(always)]
    pub(crate) fn locate(&self, t: f64) -> usize {
        self.locate_as(self.kind, t)
    }

    /// [`Self::locate`] for an index of kind `kind`, which must be its own (so that a caller
    /// that knows the kind ahead, [`OfKind`], has its branches on it folded away).
    #[inline(always)]
    fn locate_as(&self, kind: Index, t: f64) -> usize {
        debug_assert_eq!(kind, self.kind);
        if kind != Index::Buckets {
            let (bucket, line) = self.direct_line(kind, t);
            // Segment `bucket − 1`, `bucket` or `bucket + 1` (see
            // `LinearProfile::evenly_spaced_buckets` and `LinearProfile::warped_index`); a
            // negative or NaN `t` is in segment 0, as below.
            return (bucket + usize::from(t >= line.t_next))
                .saturating_sub(usize::from(t < line.t0));
        }
        if t == f64::INFINITY {
            // Past every segment, the last one's end included: the line after the last, as a
            // direct index finds it (the bucket words would stop at the last segment where the
            // last bucket holds a break).
            return self.lines.len() - 1;
        }
        let bucket = self.bucket_of(t);
        debug_assert!(bucket + 1 < self.buckets.len());
        // SAFETY: invariant 3 of `Self::new`.
        let word = unsafe { *self.buckets.get_unchecked(bucket) };
        let first = (word & !CLUSTER) as usize;
        if word & CLUSTER != 0 {
            // The bucket's segments run from `first` to the next bucket's first.
            // A binary search for the last of them whose start is at or before `t`, written out
            // so that it inlines without a call.
            let (mut low, mut high) = (first, (self.buckets[bucket + 1] & !CLUSTER) as usize);
            while low < high {
                let middle = low + (high - low).div_ceil(2);
                if self.lines[middle].t0 <= t {
                    low = middle;
                } else {
                    high = middle - 1;
                }
            }
            return low;
        }
        debug_assert!(first + 1 < self.lines.len());
        // SAFETY: invariant 3 of `Self::new`.
        let line = unsafe { self.lines.get_unchecked(first) };
        first + usize::from(t >= line.t_next)
    }

    /// The value at `t` of the line of segment [`Self::locate`]`(t)`, to the bit.
    #[inline(always)]
    pub(crate) fn eval(&self, t: f64) -> f64 {
        self.eval_as(self.kind, t)
    }

    /// [`Self::eval`] for an index of kind `kind`, which must be its own (see
    /// [`Self::locate_as`]).
    #[inline(always)]
    fn eval_as(&self, kind: Index, t: f64) -> f64 {
        debug_assert_eq!(kind, self.kind);
        if kind == Index::Buckets && !self.replicas.is_empty() {
            // Nearly every `t` lies in its replica's segment: one read from a table small
            // enough to stay in the cache, and a branch that is foreseen (whether there are
            // replicas is one too). Every `t` a replica takes lies at or after its line's start
            // (`Self::with_replicas`), so one comparison, with the line's end, settles it.
            let line = self.replica(t);
            if t < line.t_next {
                return line.eval(t);
            }
        }
        if kind == Index::DirectOnGrid || kind == Index::Warped {
            // Nearly every `t` lies in its bucket's own segment (its guess's): one line, and a
            // branch that is foreseen, so that the value does not wait on the comparisons;
            // `locate` settles the rest.
            let (_, line) = self.direct_line(kind, t);
            if t >= line.t0 && t < line.t_next {
                return line.eval(t);
            }
        }
        let index = self.locate_as(kind, t);
        debug_assert!(index < self.lines.len());
        // SAFETY: `locate` returns below `lines.len()`, by invariants 2, 3 and 4 of `Self::new`.
        unsafe { self.lines.get_unchecked(index) }.eval(t)
    }

    /// Whether a lookup is worth starting early ([`Self::prefetch_as`]): a direct or warped
    /// index whose lines take more than [`PREFETCHED_BYTES`], more than a core's caches keep
    /// at hand.
    fn prefetches(&self) -> bool {
        self.kind != Index::Buckets
            && std::mem::size_of_val(self.lines.as_slice()) > PREFETCHED_BYTES
    }

    /// Starts bringing into the cache the line that a lookup of `t` reads first, for an index
    /// of kind `kind` (its own), so that the lookup a little later does not wait on memory; a
    /// bucket-word index does nothing (its line waits on its word). Changes no value, for any
    /// `t`. Returns that line's index, the guess for [`Self::eval_guessed_as`] (0 for a
    /// bucket-word index).
    #[inline(always)]
    fn prefetch_as(&self, kind: Index, t: f64) -> usize {
        debug_assert_eq!(kind, self.kind);
        if kind == Index::Buckets {
            return 0;
        }
        let (bucket, line) = self.direct_line(kind, t);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a prefetch reads and writes nothing and never faults, whatever the address
        // (here that of a line, in bounds by invariants 2 and 4 of `Self::new`); `sse`, which it
        // needs, is part of every x86_64 target.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                std::ptr::from_ref(line).cast::<i8>(),
            );
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = line;
        bucket
    }

    /// [`Self::eval_as`]`(kind, t)`, to the bit, tried first at the line of index `guess`
    /// ([`Self::prefetch_as`]`(kind, t)`) for a warped index, so that the guess, its knot
    /// interval read and interpolated, is not made twice; other kinds ignore it (the bucket of a
    /// direct index costs less than the check of a guess). Any `guess` gives the same value: a
    /// line that holds `t` is the line of `t`'s segment, and where line `guess` does not exist
    /// or hold `t` the lookup starts afresh.
    #[inline(always)]
    fn eval_guessed_as(&self, kind: Index, guess: usize, t: f64) -> f64 {
        debug_assert_eq!(kind, self.kind);
        if kind == Index::Warped
            && let Some(line) = self.lines.get(guess)
            && t >= line.t0
            && t < line.t_next
        {
            return line.eval(t);
        }
        self.eval_as(kind, t)
    }

    /// The index as one of kind `KIND` (an [`Index`] as `u8`), or `None` when it is of another.
    #[inline(always)]
    pub(crate) fn of_kind<const KIND: u8>(&self) -> Option<OfKind<'_, KIND>> {
        (self.kind as u8 == KIND).then_some(OfKind { index: self })
    }
}

/// A [`SegmentIndex`] of a kind known where it is used, `KIND` (an [`Index`] as `u8`), so that
/// a loop of lookups holds no branch on the kind. Made by [`SegmentIndex::of_kind`] alone, which
/// checks the kind: the unchecked accesses of a lookup are those its kind argues.
#[derive(Clone, Copy, Debug)]
pub(crate) struct OfKind<'a, const KIND: u8> {
    index: &'a SegmentIndex,
}

impl<const KIND: u8> OfKind<'_, KIND> {
    /// The kind.
    const KIND: Index = match KIND {
        0 => Index::Buckets,
        1 => Index::Direct,
        2 => Index::DirectOnGrid,
        3 => Index::Warped,
        // No `OfKind` of another value can be made (`SegmentIndex::of_kind` compares with the
        // index's own kind); a use of one fails to compile.
        _ => panic!("no index kind has this value"),
    };

    /// [`SegmentIndex::eval`], to the bit.
    #[inline(always)]
    pub(crate) fn eval(self, t: f64) -> f64 {
        self.index.eval_as(Self::KIND, t)
    }

    /// Whether [`Self::prefetch`] is worth calling ahead of lookups (see
    /// [`PREFETCHED_BYTES`]).
    pub(crate) fn prefetches(self) -> bool {
        self.index.prefetches()
    }

    /// Starts bringing into the cache what [`Self::eval`]`(t)` reads first; changes no value.
    /// Returns a guess for [`Self::eval_guessed`]`(_, t)`.
    #[inline(always)]
    pub(crate) fn prefetch(self, t: f64) -> usize {
        self.index.prefetch_as(Self::KIND, t)
    }

    /// [`Self::eval`]`(t)`, to the bit, for any `guess`, sooner for the one that
    /// [`Self::prefetch`]`(t)` returned.
    #[inline(always)]
    pub(crate) fn eval_guessed(self, guess: usize, t: f64) -> f64 {
        self.index.eval_guessed_as(Self::KIND, guess, t)
    }
}

/// Slices of optical depth per cell in a [`DepthGuide`]: enough that a slice rarely holds an
/// edge, so that the step to the next cell is a branch the processor foresees (16 walked the
/// 64-cell bench grid 11 % faster than 4, 32 only 1 % faster than 16).
pub(crate) const GUIDE_SLICES_PER_CELL: usize = 16;

/// One cell of a grid majorant as [`GuidedCells::locate`] reads it, 64 bytes aligned to 64: a
/// lookup reads one cache line.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct GridCell {
    /// Where the cell starts along the ray.
    pub(crate) t0: f64,
    /// Where it ends.
    pub(crate) t_end: f64,
    /// The cumulative optical depth at `t0`.
    pub(crate) depth0: f64,
    /// The cumulative optical depth at `t_end`.
    pub(crate) depth_end: f64,
    /// `μ̄` in the cell.
    pub(crate) sigma_maj: f64,
    /// `1/μ̄` (0 where `μ̄` is not positive).
    pub(crate) inv_sigma_maj: f64,
}

/// An index into the cumulative optical depth of a grid: `∫μ̄` cut into equal slices, and for
/// each slice the cell whose depth range holds the smallest depth that the lookup puts in it. The
/// cell at depth `D` is then the slice's cell, or one of the next few: no binary search.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct DepthGuide {
    /// Slices per unit of optical depth.
    slices_per_depth: f64,
    /// The index of the last slice, as a float, for the clamp of [`GuidedCells::locate`].
    last_slice: f64,
    /// The cell holding the smallest depth of each slice.
    slices: Vec<u32>,
    /// The cells.
    cells: Vec<GridCell>,
}

impl DepthGuide {
    /// The guide of the cells with `edges` (one more than `values`), values `values`, inverse
    /// values `inverse_values` and cumulative depths `prefix` (one per edge), or an empty one
    /// when there are no cells, more than `most_cells`, or no positive, finite depth.
    ///
    /// # Panics
    ///
    /// When the lengths disagree (a bug in the caller).
    ///
    /// # Safety argument
    ///
    /// This is the only place where the unchecked accesses of [`GuidedCells::locate`] are argued. A
    /// non-empty guide has, by construction here:
    ///
    /// 1. `cells.len() ≥ 1` and `slices.len() = cells.len() · GUIDE_SLICES_PER_CELL`, at most
    ///    `u32::MAX` (checked), with `last_slice = slices.len() − 1` exactly as a float, so that
    ///    the clamp `(depth · slices_per_depth).max(0.0).min(last_slice)` is finite and in
    ///    `[0, last_slice]` for any `depth` (NaN and ±∞ included): its conversion to `u32` needs
    ///    no saturation, and indexes `slices`.
    /// 2. Every entry of `slices` is below `cells.len()` (each is a `cell` that the loop
    ///    below keeps below `cells.len()`).
    /// 3. [`GuidedCells::locate`] moves a cell index `c` only to `c + 1` while `c + 1 < cells.len()`,
    ///    so that it stays below `cells.len()`.
    ///
    /// Nothing changes these fields after `new`: they are private and have no `&mut` accessor.
    pub(crate) fn new(
        edges: &[f64],
        values: &[f64],
        inverse_values: &[f64],
        prefix: &[f64],
        most_cells: usize,
    ) -> Self {
        let count = values.len();
        assert!(
            edges.len() == count + 1 && prefix.len() == count + 1 && inverse_values.len() == count,
            "a grid of {count} cells with {} edges, {} depths and {} inverses",
            edges.len(),
            prefix.len(),
            inverse_values.len()
        );
        let total = prefix.last().copied().unwrap_or(0.0);
        if count == 0 || count > most_cells || !(total > 0.0 && total.is_finite()) {
            return Self::default();
        }
        let slice_count = count * GUIDE_SLICES_PER_CELL;
        assert!(u32::try_from(slice_count).is_ok(), "{slice_count} slices");
        let slices_per_depth = slice_count as f64 / total;
        let last_slice = (slice_count - 1) as f64;
        // The slice `GuidedCells::locate` puts a depth in, as a float.
        let slice_of = |depth: f64| clamped_slice(depth, slices_per_depth, last_slice).floor();
        let mut cell = 0usize;
        let slices = (0..slice_count)
            .map(|slice| {
                // The smallest depth that the lookup puts in this slice (`slice / slices_per_depth`,
                // rounded, may lie an ulp or two either side of it; `slice_of` is monotone).
                let mut start = slice as f64 / slices_per_depth;
                let slice = slice as f64;
                while start > 0.0 && slice_of(f64::from_bits(start.to_bits() - 1)) >= slice {
                    start = f64::from_bits(start.to_bits() - 1);
                }
                while slice_of(start) < slice {
                    start = f64::from_bits(start.to_bits() + 1);
                }
                // The last cell whose range [prefix[i], prefix[i + 1]) holds `start`: every
                // depth of the slice lies at or after its start (but the negative and NaN depths
                // of slice 0, which stay in the cell that holds depth 0).
                while cell + 1 < count && prefix[cell + 1] <= start {
                    cell += 1;
                }
                cell as u32
            })
            .collect();
        let cells = (0..count)
            .map(|cell| GridCell {
                t0: edges[cell],
                t_end: edges[cell + 1],
                depth0: prefix[cell],
                depth_end: prefix[cell + 1],
                sigma_maj: values[cell],
                inv_sigma_maj: inverse_values[cell],
            })
            .collect();
        Self {
            slices_per_depth,
            last_slice,
            slices,
            cells,
        }
    }

    /// The guide's lookup, or `None` when it is empty (the grid is not guided).
    #[inline(always)]
    pub(crate) fn guided(&self) -> Option<GuidedCells<'_>> {
        // (`then`, not `then_some`: the last cell exists only in a guide that is not empty.)
        (!self.cells.is_empty()).then(|| GuidedCells {
            slices_per_depth: self.slices_per_depth,
            last_slice: self.last_slice,
            last_cell: self.cells.len() - 1,
            slices: &self.slices,
            cells: &self.cells,
        })
    }
}

/// `depth · slices_per_depth`, clamped to `[0, last_slice]` (`max` turns a NaN into 0, `min` a
/// `+∞` into `last_slice`): the slice of `depth`, once rounded down. One expression for
/// [`GuidedCells::locate`] and for [`DepthGuide::new`], which must put every depth in the same
/// slice.
#[inline(always)]
fn clamped_slice(depth: f64, slices_per_depth: f64, last_slice: f64) -> f64 {
    (depth * slices_per_depth).max(0.0).min(last_slice)
}

/// The lookup of a non-empty [`DepthGuide`] (made by [`DepthGuide::guided`] alone, so that its
/// fields hold the invariants argued at [`DepthGuide::new`]), small enough to live in registers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GuidedCells<'a> {
    slices_per_depth: f64,
    last_slice: f64,
    /// `cells.len() − 1`.
    last_cell: usize,
    slices: &'a [u32],
    cells: &'a [GridCell],
}

impl<'a> GuidedCells<'a> {
    /// The cell where the cumulative optical depth reaches `depth`, with its index, for
    /// `0 ≤ depth < ∫μ̄`: the cell `i` with `depth0 ≤ depth < depth_end` (never a cell of zero
    /// majorant, whose range is empty). Depths at or past `∫μ̄` give the last cell (whatever its
    /// majorant). Any `depth` reads only what is there.
    #[inline(always)]
    pub(crate) fn locate(self, depth: f64) -> (usize, &'a GridCell) {
        let clamped = clamped_slice(depth, self.slices_per_depth, self.last_slice);
        debug_assert!((0.0..=self.last_slice).contains(&clamped));
        // SAFETY: invariant 1 of `DepthGuide::new`.
        let slice = (unsafe { clamped.to_int_unchecked::<u32>() }) as usize;
        debug_assert!(slice < self.slices.len());
        // SAFETY: invariant 1 of `DepthGuide::new`.
        let mut cell = (unsafe { *self.slices.get_unchecked(slice) }) as usize;
        let last = self.last_cell;
        // The step to the next cell, taken where the slice holds an edge (the slice's cell
        // holds the smallest depth of the slice, so that no step goes back).
        while cell < last {
            // SAFETY: `cell < last`, and `last` indexes `cells`, by invariants 2 and 3 of
            // `DepthGuide::new`.
            let depth_end = unsafe { self.cells.get_unchecked(cell) }.depth_end;
            // A NaN depth stays in the slice's cell, as no comparison with it holds.
            if depth_end <= depth {
                cell += 1;
            } else {
                break;
            }
        }
        debug_assert!(cell <= last);
        // SAFETY: as above.
        (cell, unsafe { self.cells.get_unchecked(cell) })
    }
}

/// Every unchecked access of this module, driven through the types that use it, on inputs small
/// enough for Miri (`cargo +nightly miri test -p nullscope-core --lib unchecked`, which `.ci/run`
/// runs): each kind of segment index, replicas, the prefetch and the lookup from any guess, and
/// the depth guide of a grid, at hostile `t` (NaN, ±∞, ±0, the ends, every break and the floats
/// beside it). Each lookup is checked against a plain search.
#[cfg(test)]
mod tests {
    use super::Index;
    use crate::media::majorant::PiecewiseConstant;
    use crate::media::profile::{KindedLookup, LinearProfile, ProfilePoint, WARPED_SEGMENTS};

    /// `count` points on `[0, 4]`, placed by `spread` on `[0, 1]`, with values that jump about.
    fn profile(count: usize, spread: impl Fn(f64) -> f64) -> LinearProfile {
        let points: Vec<ProfilePoint> = (0..count)
            .map(|i| {
                let x = i as f64 / (count - 1) as f64;
                [4.0 * spread(x), 1.0 + (i as f64 * 0.618).fract()]
            })
            .collect();
        LinearProfile::sum_of_points(4.0, &[&points], 0.0)
    }

    /// The kind of `profile`'s index.
    fn kind_of(profile: &LinearProfile) -> Index {
        match profile.kinded() {
            KindedLookup::Buckets(_) => Index::Buckets,
            KindedLookup::Direct(_) => Index::Direct,
            KindedLookup::DirectOnGrid(_) => Index::DirectOnGrid,
            KindedLookup::Warped(_) => Index::Warped,
        }
    }

    /// The float `by` ulps from `t`.
    fn ulps(t: f64, by: i64) -> f64 {
        f64::from_bits((t.to_bits() as i64 + by) as u64)
    }

    /// Hostile `t`s, and for every `stride`-th segment its start, the floats beside it and its
    /// middle.
    fn probes(profile: &LinearProfile, stride: usize) -> Vec<f64> {
        let mut probes = vec![
            f64::NAN,
            -f64::NAN,
            f64::NEG_INFINITY,
            f64::MIN,
            -1.0,
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            4.0,
            ulps(4.0, -1),
            8.0,
            f64::MAX,
            f64::INFINITY,
        ];
        for segment in profile.segments().iter().step_by(stride) {
            let t = segment.t0;
            probes.extend([t, ulps(t, -1), ulps(t, 1), 0.5 * (t + segment.t1)]);
        }
        probes
    }

    /// Whether two lookups agree: to the bit, or both NaN (Miri, as IEEE 754 allows, gives a NaN
    /// result any sign and payload).
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Checks `profile`'s lookups at `probes`: the segment and the value of a plain search for
    /// every finite `t`, and for any `t` the prefetch changes nothing and the lookup from any
    /// guess is the lookup's, to the bit.
    fn check(profile: &LinearProfile, probes: &[f64]) {
        let segments = profile.segments();
        for &t in probes {
            let value = profile.eval(t);
            if t.is_finite() {
                let searched = segments[..segments.len() - 1].partition_point(|s| s.t1 <= t);
                assert_eq!(profile.locate(t), searched, "t = {t:e}");
                let segment = &segments[searched];
                let expected = segment.mu0 + segment.slope * (t - segment.t0);
                assert_eq!(value.to_bits(), expected.to_bits(), "t = {t:e}");
            }
            let guessed = match profile.kinded() {
                KindedLookup::Buckets(lookup) => guesses(lookup, t),
                KindedLookup::Direct(lookup) => guesses(lookup, t),
                KindedLookup::DirectOnGrid(lookup) => guesses(lookup, t),
                KindedLookup::Warped(lookup) => guesses(lookup, t),
            };
            for (guess, guessed) in guessed {
                assert!(same(guessed, value), "t = {t:e}, guess {guess}");
            }
            assert!(same(profile.eval(t), value), "t = {t:e}");
        }
    }

    /// The lookup of `t` from its prefetch's guess and from guesses out of every range.
    fn guesses<const KIND: u8>(lookup: super::OfKind<'_, KIND>, t: f64) -> Vec<(usize, f64)> {
        let guess = lookup.prefetch(t);
        [guess, guess.wrapping_sub(1), guess + 1, 0, usize::MAX]
            .into_iter()
            .map(|guess| (guess, lookup.eval_guessed(guess, t)))
            .collect()
    }

    #[test]
    fn every_kind_of_segment_index_reads_in_bounds_at_any_t() {
        let even = |x: f64| x;
        let clustered = |x: f64| x.powi(6);
        let graded = |x: f64| x + 0.3 * (std::f64::consts::TAU * x).sin() / std::f64::consts::TAU;
        // 65 points evenly spaced but for a jitter of up to 0.3 of the spacing: each segment stays
        // within one bucket of its own (the direct index), but the bucket's segment misses too
        // often for the index on a grid.
        let jittered = |x: f64| x + 0.3 / 64.0 * (x * 64.0 * 2.399).sin();
        let cases = [
            (profile(2, even), Index::Buckets, 1),
            (profile(9, even), Index::DirectOnGrid, 1),
            (profile(9, clustered), Index::Buckets, 1),
            (profile(3, clustered), Index::Buckets, 1),
            (profile(200, clustered), Index::Buckets, 7),
            (profile(65, jittered), Index::Direct, 3),
            // Past the warped index's threshold (8 192 segments, 64 under Miri).
            (
                profile(WARPED_SEGMENTS + 8, graded),
                Index::Warped,
                WARPED_SEGMENTS / 8 + 1,
            ),
        ];
        for (profile, kind, stride) in &cases {
            let segments = profile.segments().len();
            assert_eq!(kind_of(profile), *kind, "{segments} segments");
            check(profile, &probes(profile, *stride));
        }
    }

    #[test]
    fn the_depth_guide_reads_in_bounds_at_any_depth() {
        let grids = [
            PiecewiseConstant::with_edges(
                vec![0.0, 0.3, 0.5, 1.7, 2.0, 2.1, 3.5, 4.0],
                vec![0.0, 2.0, 0.4, 0.0, 9.0, 0.05, 0.0],
            ),
            PiecewiseConstant::uniform(1.0, vec![2.5]),
        ];
        for grid in &grids {
            assert!(grid.is_guided());
            let total = grid.integral();
            let mut depths = vec![
                f64::NAN,
                f64::NEG_INFINITY,
                -1.0,
                -0.0,
                0.0,
                total,
                ulps(total, -1),
                ulps(total, 1),
                2.0 * total,
                f64::MAX,
                f64::INFINITY,
            ];
            for &depth in grid.prefix() {
                depths.extend([depth, ulps(depth, -1), ulps(depth, 1)]);
            }
            for depth in depths {
                let segment = grid.segment_at_depth(depth);
                if (0.0..total).contains(&depth) {
                    // The cell that holds the depth, never an empty one.
                    let cell = segment.expect("a depth on the ray has a cell");
                    let prefix = grid.prefix();
                    assert!(
                        prefix[cell] <= depth && depth < prefix[cell + 1],
                        "depth {depth:e} in cell {cell} of depths [{:e}, {:e})",
                        prefix[cell],
                        prefix[cell + 1]
                    );
                }
            }
        }
    }
}
