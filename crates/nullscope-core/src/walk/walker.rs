#![forbid(unsafe_code)]
//! The tentative-collision walker, in the shape of pbrt-v4's `SampleT_maj`: it walks the majorant
//! segments, draws exponential steps against `μ̄`, and hands each tentative collision to a handler
//! that decides whether to go on or stop (docs/theory.md §3.2). Every tracker of the course is a
//! small handler.

use std::ops::ControlFlow;

use crate::media::majorant::PiecewiseConstant;
use crate::numerics::fastmath::neg_ln;

/// The generator every walk draws from: PCG's 128-bit multiplicative congruential generator with
/// the XSL RR output, number for number `rand_pcg::Pcg64Mcg` (a test holds them together). It is
/// the core's own so that its 128-bit multiply is written out where the target has no such
/// instruction: on wasm32 the compiler's `u128` multiply is a call (`__multi3`) for every number,
/// and four 32-bit products inline give the same bits in half the time
/// under V8 (docs/web.md).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WalkRng {
    state: u128,
}

/// The multiplier of PCG's 128-bit generators.
const PCG_MULTIPLIER: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

impl WalkRng {
    /// The generator on `state`, made odd as a multiplicative generator needs (as
    /// `Pcg64Mcg::new` does).
    #[inline(always)]
    pub fn new(state: u128) -> Self {
        Self { state: state | 1 }
    }

    /// The next 64 random bits.
    #[inline(always)]
    pub fn next_u64(&mut self) -> u64 {
        self.state = mul_u128(self.state, PCG_MULTIPLIER);
        let rotation = (self.state >> 122) as u32;
        let folded = ((self.state >> 64) as u64) ^ (self.state as u64);
        folded.rotate_right(rotation)
    }
}

/// `a · b` modulo 2^128: the machine's multiply, or on wasm32 [`mul_u128_by_halves`].
#[inline(always)]
fn mul_u128(a: u128, b: u128) -> u128 {
    if cfg!(target_arch = "wasm32") {
        mul_u128_by_halves(a, b)
    } else {
        a.wrapping_mul(b)
    }
}

/// `a · b` modulo 2^128 from 64-bit halves: the low halves' full product (its high half from four
/// 32-bit products), plus the cross products shifted up. The same bits as `a.wrapping_mul(b)`.
#[inline(always)]
fn mul_u128_by_halves(a: u128, b: u128) -> u128 {
    let (a_low, a_high) = (a as u64, (a >> 64) as u64);
    let (b_low, b_high) = (b as u64, (b >> 64) as u64);
    let high = mul_high_u64(a_low, b_low)
        .wrapping_add(a_low.wrapping_mul(b_high))
        .wrapping_add(a_high.wrapping_mul(b_low));
    (u128::from(high) << 64) | u128::from(a_low.wrapping_mul(b_low))
}

/// The high 64 bits of `a · b`, from 32-bit halves (no product overflows 64 bits).
#[inline(always)]
fn mul_high_u64(a: u64, b: u64) -> u64 {
    let (a_low, a_high) = (a & 0xffff_ffff, a >> 32);
    let (b_low, b_high) = (b & 0xffff_ffff, b >> 32);
    let low_low = a_low * b_low;
    let high_low = a_high * b_low;
    let low_high = a_low * b_high;
    let middle = (low_low >> 32) + (high_low & 0xffff_ffff) + low_high;
    a_high * b_high + (high_low >> 32) + (middle >> 32)
}

/// The default cap on tentative collisions (or steps) per walk.
pub const DEFAULT_WALK_CAP: u32 = 10_000_000;

/// SplitMix64's finaliser: a bijective mix of 64 bits.
#[inline]
fn split_mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator of walk `walk_index` under `seed`. Walk `i` always sees the same numbers, so
/// results do not depend on how walks are spread over threads.
#[inline]
pub fn walk_rng(seed: u64, walk_index: u64) -> WalkRng {
    WalkSeed::new(seed).rng(walk_index)
}

/// A seed made ready for [`walk_rng`]: the part of a walk's generator that depends on the seed
/// alone, computed once for many walks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WalkSeed {
    high: u64,
}

impl WalkSeed {
    /// The seed `seed`, made ready.
    #[inline]
    pub fn new(seed: u64) -> Self {
        Self {
            high: split_mix(seed ^ 0x6a09_e667_f3bc_c909),
        }
    }

    /// The generator of walk `walk_index`: [`walk_rng`]`(seed, walk_index)`, to the bit.
    #[inline(always)]
    pub fn rng(self, walk_index: u64) -> WalkRng {
        let high = self.high;
        let low = split_mix(high ^ split_mix(walk_index));
        let state = (u128::from(split_mix(high.wrapping_add(walk_index))) << 64) | u128::from(low);
        WalkRng::new(state)
    }
}

/// A uniform sample `u` in `[0, 1)` with 53 random bits.
#[inline(always)]
pub fn uniform(rng: &mut WalkRng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// An exponential sample of unit rate, `−ln(1 − u)`; always finite and ≥ 0.
///
/// The logarithm is the core's table-driven `−ln`, inlined: its relative error is below
/// `4ε` (a few units in the last place, bounded by its tests), far below any Monte Carlo error.
#[inline(always)]
pub fn unit_exponential(rng: &mut WalkRng) -> f64 {
    neg_ln(1.0 - uniform(rng))
}

/// A tentative collision, as the walker hands it to a handler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tentative {
    /// Where it is along the ray.
    pub t: f64,
    /// The majorant `μ̄(t)` there.
    pub sigma_maj: f64,
    /// `1/μ̄(t)`, so that a handler multiplies where it would divide.
    pub inv_sigma_maj: f64,
    /// Index of the majorant segment that holds `t`.
    pub segment: usize,
}

/// What the walker calls at each tentative collision: go on or stop. Every
/// `FnMut(Tentative, &mut WalkRng) -> ControlFlow<()>` closure is one; a method whose hot loop
/// must not hold a call implements it on a type of its own, whose `#[inline(always)]` method the
/// walker's loop then always inlines.
pub trait Handler {
    /// Whether [`Handler::tentative`] draws from the generator. A handler that never does (ratio
    /// tracking) says `false`, and the walker then draws each step before it calls the handler
    /// for the collision before: the sequence of numbers is the same, and the step's logarithm
    /// overlaps the handler's lookup instead of waiting for it. A handler that says `false` and
    /// stops a walk leaves one more number drawn than it would otherwise.
    const DRAWS_FROM_RNG: bool = true;

    /// Decides at one tentative collision.
    fn tentative(&mut self, tentative: Tentative, rng: &mut WalkRng) -> ControlFlow<()>;
}

impl<F> Handler for F
where
    F: FnMut(Tentative, &mut WalkRng) -> ControlFlow<()>,
{
    #[inline(always)]
    fn tentative(&mut self, tentative: Tentative, rng: &mut WalkRng) -> ControlFlow<()> {
        self(tentative, rng)
    }
}

/// How a walk over the majorant ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WalkEnd {
    /// The handler stopped it.
    Stopped,
    /// It passed `t_end` (for a walk to `L`: the photon escaped).
    Reached,
    /// It hit the cap on tentative collisions.
    Capped,
}

/// Walks tentative collisions against `majorant` from `t_start` up to `t_end`, calling `handler`
/// at each one. Zero-majorant segments are skipped. Returns how the walk ended and how many
/// tentative collisions it produced.
///
/// Steps carry their leftover optical depth across segment boundaries (regular tracking through
/// the majorant), which needs one exponential sample per tentative collision.
#[inline(always)]
pub fn sample_t_maj<H>(
    majorant: &PiecewiseConstant,
    t_start: f64,
    t_end: f64,
    rng: &mut WalkRng,
    cap: u32,
    handler: H,
) -> (WalkEnd, u32)
where
    H: FnMut(Tentative, &mut WalkRng) -> ControlFlow<()>,
{
    walk_majorant(majorant, t_start, t_end, rng, cap, handler)
}

/// [`sample_t_maj`] with any [`Handler`].
#[inline(always)]
pub fn walk_majorant<H: Handler>(
    majorant: &PiecewiseConstant,
    t_start: f64,
    t_end: f64,
    rng: &mut WalkRng,
    cap: u32,
    mut handler: H,
) -> (WalkEnd, u32) {
    // The walk draws from a copy held in registers, handed back however the walk ends (a
    // generator behind a reference would be stored to memory at every draw).
    let mut local_rng = rng.clone();
    let result = walk_majorant_with(majorant, t_start, t_end, &mut local_rng, cap, &mut handler);
    *rng = local_rng;
    result
}

/// The body of [`walk_majorant`], on the walk's own generator.
#[inline(always)]
fn walk_majorant_with<H: Handler>(
    majorant: &PiecewiseConstant,
    t_start: f64,
    t_end: f64,
    rng: &mut WalkRng,
    cap: u32,
    handler: &mut H,
) -> (WalkEnd, u32) {
    let Some(mut cursor) = Cursor::new(majorant, t_start, t_end) else {
        return (WalkEnd::Reached, 0);
    };
    let mut count: u32 = 0;
    let mut tau = unit_exponential(rng);
    loop {
        if !cursor.advance(tau) {
            return (WalkEnd::Reached, count);
        }
        if count >= cap {
            return (WalkEnd::Capped, count);
        }
        count += 1;
        // A handler that leaves the generator alone has the next step drawn before its call,
        // so that the step's logarithm overlaps its lookup; the numbers drawn are the same.
        if !H::DRAWS_FROM_RNG {
            tau = unit_exponential(rng);
        }
        if handler.tentative(cursor.tentative(), rng).is_break() {
            return (WalkEnd::Stopped, count);
        }
        if H::DRAWS_FROM_RNG {
            tau = unit_exponential(rng);
        }
    }
}

/// Segments a step of [`Cursor::advance`] crosses one at a time before it searches for the rest.
const STEPPED_CROSSINGS: u32 = 16;

/// Where a walk is on the majorant: its `t`, and the segment that holds it with that segment's
/// majorant and end, read again only when the walk leaves it.
struct Cursor<'a> {
    edges: &'a [f64],
    values: &'a [f64],
    inverse_values: &'a [f64],
    prefix: &'a [f64],
    t_end: f64,
    t: f64,
    segment: usize,
    sigma_maj: f64,
    inv_sigma_maj: f64,
    segment_end: f64,
}

impl<'a> Cursor<'a> {
    /// A cursor at `t_start`, or `None` when there is nothing to walk (`t_start ≥ t_end`).
    #[inline(always)]
    fn new(majorant: &'a PiecewiseConstant, t_start: f64, t_end: f64) -> Option<Self> {
        if t_start >= t_end {
            return None;
        }
        let edges = majorant.edges();
        let values = majorant.values();
        let inverse_values = majorant.inverse_values();
        // Most walks start in the first segment: no search, and no call in the walk's prologue.
        let segment = if t_start < edges[1] {
            0
        } else {
            majorant.segment_at(t_start)
        };
        Some(Self {
            edges,
            values,
            inverse_values,
            prefix: majorant.prefix(),
            t_end,
            t: t_start,
            segment,
            sigma_maj: values[segment],
            inv_sigma_maj: inverse_values[segment],
            segment_end: edges[segment + 1].min(t_end),
        })
    }

    /// Advances by the optical depth `tau` against the majorant, through as many segments as it
    /// takes: `true` at a tentative collision, `false` when the walk passed `t_end`.
    ///
    /// A step that crosses more than [`STEPPED_CROSSINGS`] segments finds the rest by inverting
    /// the majorant's cumulative optical depth (a binary search in its prefix sums) instead of
    /// crossing them one at a time: a walk through a million nearly empty cells costs a search,
    /// not a million steps. Short steps, the usual case, are stepped as before, to the bit.
    #[inline(always)]
    fn advance(&mut self, mut tau: f64) -> bool {
        let mut crossings = 0u32;
        loop {
            if crossings == STEPPED_CROSSINGS {
                return self.jump(tau);
            }
            crossings += 1;
            if self.sigma_maj > 0.0 {
                let dt = tau * self.inv_sigma_maj;
                if self.t + dt < self.segment_end {
                    self.t += dt;
                    return true;
                }
                tau = (tau - (self.segment_end - self.t) * self.sigma_maj).max(0.0);
            }
            self.t = self.segment_end;
            if self.segment_end >= self.t_end || self.segment + 1 >= self.values.len() {
                return false;
            }
            self.segment += 1;
            self.sigma_maj = self.values[self.segment];
            self.inv_sigma_maj = self.inverse_values[self.segment];
            self.segment_end = self.edges[self.segment + 1].min(self.t_end);
        }
    }

    /// The rest of [`Cursor::advance`] from the start of the current segment (`self.t`), with
    /// `tau` of optical depth left: the segment where the cumulative depth reaches its target,
    /// by binary search.
    #[cold]
    #[inline(never)]
    fn jump(&mut self, tau: f64) -> bool {
        let depth_here = self.prefix[self.segment]
            + (self.t - self.edges[self.segment]).max(0.0) * self.sigma_maj;
        let target = depth_here + tau;
        let cells = self.values.len();
        // The last segment whose start lies at or below the target depth.
        let segment = (self.prefix[..cells].partition_point(|&depth| depth <= target))
            .saturating_sub(1)
            .max(self.segment);
        let sigma_maj = self.values[segment];
        let segment_end = self.edges[segment + 1].min(self.t_end);
        if sigma_maj <= 0.0 || self.edges[segment] >= self.t_end {
            self.t = self.t_end;
            return false;
        }
        let t =
            self.edges[segment] + (target - self.prefix[segment]) * self.inverse_values[segment];
        // A NaN (from a depth that overflowed) ends the walk too.
        if t >= segment_end || t.is_nan() {
            self.t = segment_end;
            return false;
        }
        self.t = t.max(self.edges[segment]);
        self.segment = segment;
        self.sigma_maj = sigma_maj;
        self.inv_sigma_maj = self.inverse_values[segment];
        self.segment_end = segment_end;
        true
    }

    /// The tentative collision where the cursor is.
    #[inline(always)]
    fn tentative(&self) -> Tentative {
        Tentative {
            t: self.t,
            sigma_maj: self.sigma_maj,
            inv_sigma_maj: self.inv_sigma_maj,
            segment: self.segment,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Edge values and a SplitMix64 sequence of 128-bit numbers.
    fn test_numbers() -> Vec<u128> {
        let mut numbers = vec![
            0,
            1,
            u128::from(u64::MAX),
            u128::from(u64::MAX) << 64,
            u128::MAX,
            u128::MAX - 1,
            PCG_MULTIPLIER,
            1 << 127,
            (1 << 64) | 1,
        ];
        let mut z = 0x1234_5678_9abc_def0;
        for _ in 0..2000 {
            z = split_mix(z);
            let high = z;
            z = split_mix(z);
            numbers.push((u128::from(high) << 64) | u128::from(z));
        }
        numbers
    }

    #[test]
    fn the_multiply_by_halves_is_the_machines_to_the_bit() {
        let numbers = test_numbers();
        for (index, &a) in numbers.iter().enumerate() {
            for &b in numbers.iter().skip(index % 7).step_by(97) {
                assert_eq!(
                    mul_u128_by_halves(a, b),
                    a.wrapping_mul(b),
                    "{a:#x} · {b:#x}"
                );
            }
            assert_eq!(
                mul_high_u64(a as u64, (a >> 64) as u64),
                ((u128::from(a as u64) * u128::from((a >> 64) as u64)) >> 64) as u64
            );
        }
    }

    #[test]
    fn the_walk_generator_is_rand_pcgs_pcg64mcg_number_for_number() {
        use rand::Rng as _;
        for state in test_numbers().into_iter().step_by(50) {
            let mut ours = WalkRng::new(state);
            let mut theirs = rand_pcg::Pcg64Mcg::new(state);
            for step in 0..5000 {
                assert_eq!(
                    ours.next_u64(),
                    theirs.next_u64(),
                    "state {state:#x}, number {step}"
                );
            }
        }
        // And the generators of walks as the walker seeds them.
        let mut ours = walk_rng(1, 12_345);
        let WalkRng { state } = ours.clone();
        let mut theirs = rand_pcg::Pcg64Mcg::new(state);
        for _ in 0..1000 {
            assert_eq!(ours.next_u64(), theirs.next_u64());
        }
    }

    #[test]
    fn seeds_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4).map(|i| walk_rng(1, i).next_u64()).collect();
        let b: Vec<u64> = (0..4).map(|i| walk_rng(1, i).next_u64()).collect();
        let c: Vec<u64> = (0..4).map(|i| walk_rng(2, i).next_u64()).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.windows(2).all(|pair| pair[0] != pair[1]));
    }

    #[test]
    fn uniform_stays_in_the_half_open_interval() {
        let mut rng = walk_rng(3, 0);
        for _ in 0..10_000 {
            let u = uniform(&mut rng);
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn zero_segments_are_skipped_and_counts_match_the_integral() {
        // Majorant 2 on [0, 1), 0 on [1, 2), 3 on [2, 3): ∫μ̄ = 5.
        let majorant = PiecewiseConstant::uniform(3.0, vec![2.0, 0.0, 3.0]);
        let walks = 40_000;
        let mut total = 0u64;
        for walk_index in 0..walks {
            let mut rng = walk_rng(7, walk_index);
            let (end, count) = sample_t_maj(&majorant, 0.0, 3.0, &mut rng, 1000, |tentative, _| {
                assert!(!(1.0..2.0).contains(&tentative.t));
                assert!(tentative.sigma_maj > 0.0);
                ControlFlow::Continue(())
            });
            assert_eq!(end, WalkEnd::Reached);
            total += u64::from(count);
        }
        // Poisson with mean 5: the mean of 40 000 has σ = sqrt(5/40 000) ≈ 0.0112.
        let mean = total as f64 / walks as f64;
        assert!(
            (mean - 5.0).abs() < 4.0 * (5.0 / walks as f64).sqrt(),
            "{mean}"
        );
    }

    #[test]
    fn the_cap_is_reported() {
        let majorant = PiecewiseConstant::uniform(1.0, vec![1e6]);
        let mut rng = walk_rng(1, 1);
        let (end, count) = sample_t_maj(&majorant, 0.0, 1.0, &mut rng, 100, |_, _| {
            ControlFlow::Continue(())
        });
        assert_eq!(end, WalkEnd::Capped);
        assert_eq!(count, 100);
    }
}
