//! The tentative-collision walker, in the shape of pbrt-v4's `SampleT_maj`: it walks the majorant
//! segments, draws exponential steps against `μ̄`, and hands each tentative collision to a handler
//! that decides whether to go on or stop. Every tracker of the course is a small handler.

use std::ops::ControlFlow;

use rand::Rng;
use rand_pcg::Pcg64Mcg;

use super::majorant::PiecewiseConstant;

/// The generator every walk draws from.
pub type WalkRng = Pcg64Mcg;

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
    let high = split_mix(seed ^ 0x6a09_e667_f3bc_c909);
    let low = split_mix(high ^ split_mix(walk_index));
    let state = (u128::from(split_mix(high.wrapping_add(walk_index))) << 64) | u128::from(low);
    WalkRng::new(state)
}

/// A uniform sample `u` in `[0, 1)` with 53 random bits.
#[inline(always)]
pub fn uniform(rng: &mut WalkRng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// An exponential sample of unit rate, `−ln(1 − u)`; always finite and ≥ 0.
///
/// The logarithm is [`neg_ln`], inlined: its relative error is below [`NEG_LN_RELATIVE_ERROR`]
/// (a few units in the last place), far below any Monte Carlo error.
#[inline(always)]
pub fn unit_exponential(rng: &mut WalkRng) -> f64 {
    neg_ln(1.0 - uniform(rng))
}

/// A bound on the relative error of [`neg_ln`] against the exact `−ln x`, checked by the test
/// `neg_ln_error_is_bounded` over millions of arguments, the extremes included.
pub const NEG_LN_RELATIVE_ERROR: f64 = 4.0 * f64::EPSILON;

/// Cells of the table of [`neg_ln`]: `log2` of their number.
const LN_TABLE_BITS: u32 = 7;

/// The reduced argument `z` of [`neg_ln`] lies in `[LN_OFFSET, 2 · LN_OFFSET)`, with `1` inside the
/// two cells beside it centred on exactly 1.
const LN_OFFSET_BITS: u64 = 0x3fe6_0000_0000_0000;

/// One cell of the table of [`neg_ln`]: its centre `c`, `1/c` rounded, and `ln c`.
#[derive(Clone, Copy, Debug)]
struct LnCell {
    centre: f64,
    inverse: f64,
    ln_centre: f64,
}

/// The table of [`neg_ln`], built once from `f64::ln` (correct to one unit in the last place).
static LN_TABLE: std::sync::LazyLock<[LnCell; 1 << LN_TABLE_BITS]> =
    std::sync::LazyLock::new(|| {
        std::array::from_fn(|index| {
            // The cell of index `i` holds the z whose bits, less the offset, have `i` in their top
            // mantissa bits: z in [start, start + step), doubled past the exponent change.
            let start_bits = LN_OFFSET_BITS + ((index as u64) << (52 - LN_TABLE_BITS));
            let next_bits = start_bits + (1u64 << (52 - LN_TABLE_BITS));
            let start = f64::from_bits(start_bits);
            let end = f64::from_bits(next_bits);
            // The two cells beside 1 are centred on 1, so that `r = z − 1` exactly there and the
            // result keeps its relative accuracy as `x` tends to 1 from either side.
            let centre = if end == 1.0 || start == 1.0 {
                1.0
            } else {
                0.5 * (start + end)
            };
            LnCell {
                centre,
                inverse: 1.0 / centre,
                ln_centre: centre.ln(),
            }
        })
    });

/// `−ln x` for a positive, normal, finite `x` (every `1 − u` of [`uniform`] is one: the smallest
/// is `2⁻⁵³`), with relative error below [`NEG_LN_RELATIVE_ERROR`].
///
/// `x = 2^k z` with `z` in `[0.6875, 1.375)`; `z` falls in one of 128 cells of centre `c`, and
/// `ln z = ln c + ln(1 + r)` with `r = (z − c)/c`: `z − c` is exact (Sterbenz), so `r` is correct
/// to two roundings and `|r| < 2⁻⁷`; `ln(1 + r)` is its Taylor polynomial of degree 7, whose
/// remainder `r⁸/8` is below `2⁻⁵² |r|`. The cells beside 1 have `c = 1`, so near `x = 1` the result
/// is `ln(1 + r)` itself and keeps its relative accuracy. There is no division and no call into
/// the C library, so the walker keeps its state in registers.
#[inline(always)]
pub fn neg_ln(x: f64) -> f64 {
    // ln 2 split as in fdlibm: the high part ends in 21 zero bits, so `k · LN2_HI` is exact.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let table = &*LN_TABLE;
    let bits = x.to_bits();
    let shifted = bits.wrapping_sub(LN_OFFSET_BITS);
    let index = ((shifted >> (52 - LN_TABLE_BITS)) as usize) & ((1 << LN_TABLE_BITS) - 1);
    let k = ((shifted as i64) >> 52) as f64;
    let z = f64::from_bits(bits.wrapping_sub(shifted & (0xfff << 52)));
    let cell = table[index];
    let r = (z - cell.centre) * cell.inverse;
    let r2 = r * r;
    // ln(1 + r) = r − r²/2 + r³/3 − r⁴/4 + r⁵/5 − r⁶/6 + r⁷/7, in Estrin's form.
    let p01 = -0.5 + r * (1.0 / 3.0);
    let p23 = -0.25 + r * 0.2;
    let p45 = (-1.0 / 6.0) + r * (1.0 / 7.0);
    let tail = p01 + r2 * (p23 + r2 * p45);
    let ln_1p_r = r + r2 * tail;
    -((k * LN2_HI + cell.ln_centre) + (ln_1p_r + k * LN2_LO))
}

/// A tentative collision, as the walker hands it to a handler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tentative {
    /// Where it is along the ray.
    pub t: f64,
    /// The majorant `μ̄(t)` there.
    pub sigma_maj: f64,
    /// Index of the majorant segment that holds `t`.
    pub segment: usize,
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
    mut handler: H,
) -> (WalkEnd, u32)
where
    H: FnMut(Tentative, &mut WalkRng) -> ControlFlow<()>,
{
    let edges = majorant.edges();
    let values = majorant.values();
    let mut segment = majorant.segment_at(t_start);
    let mut t = t_start;
    let mut count: u32 = 0;
    if t >= t_end {
        return (WalkEnd::Reached, 0);
    }
    // The current segment's majorant and end, read again only when the walk leaves it.
    let mut sigma_maj = values[segment];
    let mut segment_end = edges[segment + 1].min(t_end);
    loop {
        let mut tau = unit_exponential(rng);
        // Advance through segments until the step's optical depth is used up.
        loop {
            if sigma_maj > 0.0 {
                let dt = tau / sigma_maj;
                if t + dt < segment_end {
                    t += dt;
                    break;
                }
                tau = (tau - (segment_end - t) * sigma_maj).max(0.0);
            }
            t = segment_end;
            if segment_end >= t_end || segment + 1 >= values.len() {
                return (WalkEnd::Reached, count);
            }
            segment += 1;
            sigma_maj = values[segment];
            segment_end = edges[segment + 1].min(t_end);
        }
        if count >= cap {
            return (WalkEnd::Capped, count);
        }
        count += 1;
        let tentative = Tentative {
            t,
            sigma_maj,
            segment,
        };
        if handler(tentative, rng).is_break() {
            return (WalkEnd::Stopped, count);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// The relative error of `neg_ln(x)` against `−f64::ln(x)`, which is itself correctly rounded
    /// to within one unit in the last place.
    fn neg_ln_relative_error(x: f64) -> f64 {
        let exact = -x.ln();
        let fast = neg_ln(x);
        if exact == 0.0 {
            return if fast == 0.0 { 0.0 } else { f64::INFINITY };
        }
        ((fast - exact) / exact).abs()
    }

    #[test]
    fn neg_ln_error_is_bounded() {
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let error = neg_ln_relative_error(x);
            assert!(
                error <= NEG_LN_RELATIVE_ERROR,
                "x = {x:e}: relative error {error:e}"
            );
            worst = worst.max(error);
        };
        // Every 1 − u that `uniform` can give is (2⁵³ − k) 2⁻⁵³; the extremes near 0 and 1.
        let scale = 1.0 / (1u64 << 53) as f64;
        for k in 0..100_000u64 {
            check((((1u64 << 53) - k) as f64) * scale); // u near 0: 1 − u near 1
            check(((k + 1) as f64) * scale); // u near 1: 1 − u near 2⁻⁵³
        }
        // Around each power of two and around √2 (where the reduction switches), below and above.
        for exponent in -53..=0 {
            let base = 2f64.powi(exponent);
            for centre in [base, base * std::f64::consts::SQRT_2] {
                let mut below = centre;
                let mut above = centre;
                for _ in 0..2_000 {
                    below = f64::from_bits(below.to_bits() - 1);
                    above = f64::from_bits(above.to_bits() + 1);
                    if below >= scale {
                        check(below);
                    }
                    if above <= 1.0 {
                        check(above);
                    }
                }
            }
        }
        // Millions of the arguments the walker really draws.
        let mut rng = walk_rng(11, 0);
        for _ in 0..4_000_000 {
            check(1.0 - uniform(&mut rng));
        }
        // And log-uniformly over the whole range [2⁻⁵³, 1].
        for _ in 0..1_000_000 {
            check(
                (-53.0 * uniform(&mut rng) * std::f64::consts::LN_2)
                    .exp()
                    .max(scale),
            );
        }
        assert_eq!(neg_ln(1.0), 0.0);
        assert!(worst > 0.0, "the test compared nothing");
        eprintln!("neg_ln: largest relative error {worst:e} (bound {NEG_LN_RELATIVE_ERROR:e})");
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
