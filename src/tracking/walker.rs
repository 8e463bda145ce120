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
#[inline(always)]
pub fn unit_exponential(rng: &mut WalkRng) -> f64 {
    -(1.0 - uniform(rng)).ln()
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
    loop {
        let mut tau = unit_exponential(rng);
        // Advance through segments until the step's optical depth is used up.
        let sigma_maj = loop {
            let sigma_maj = values[segment];
            let segment_end = edges[segment + 1].min(t_end);
            if sigma_maj > 0.0 {
                let dt = tau / sigma_maj;
                if t + dt < segment_end {
                    t += dt;
                    break sigma_maj;
                }
                tau = (tau - (segment_end - t) * sigma_maj).max(0.0);
            }
            t = segment_end;
            if segment_end >= t_end || segment + 1 >= values.len() {
                return (WalkEnd::Reached, count);
            }
            segment += 1;
        };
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
