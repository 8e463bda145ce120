#![forbid(unsafe_code)]
//! The lane kernel: [`LANES`] walks side by side under a constant majorant, with traces off. The
//! walker's shape is kept: the kernel walks the tentative collisions, and a method's
//! [`LaneHandler`] decides at each one whether to go on or stop, then builds the walk's result.
//! Ratio, residual ratio, delta and weighted delta tracking run their batches through it.
//!
//! Each walk draws from its own generator, takes the same steps and draws the same numbers in the
//! same order as [`crate::walker::walk_majorant`] does for it, so its result is the same to the
//! bit as the walk the app animates (`tests/batched.rs`). Running walks side by side lets their
//! logarithms share vector registers and one walk's start overlap the others' steps; a lane whose
//! walk ends takes the next walk, and once none is left it idles (it still steps, and nothing of
//! it is used) until every lane has ended.

use super::{WalkResult, WalkSink, Walks};
use crate::majorant::PiecewiseConstant;
use crate::walker::{WalkEnd, WalkRng, WalkSeed, neg_ln_lanes, uniform, walk_rng};

/// Walks run side by side.
pub(super) const LANES: usize = 12;

/// What a method does in the lane kernel: its state per walk, its decision at each tentative
/// collision, and its result. Every method is `#[inline(always)]`, so that the kernel's loop
/// holds no call.
pub(super) trait LaneHandler {
    /// A walk's own state (its running estimate, its collision).
    type State: Copy;

    /// The state a walk starts from.
    fn start(&self) -> Self::State;

    /// A tentative collision at `t`: whether the walk stops here (at a real collision). `rng` is
    /// the walk's own generator. Best written without a branch on the outcome (the state updated
    /// either way, the outcome a select): the kernel gathers the lanes that stopped and ends them
    /// after the step, so that a random decision costs no mispredicted branch.
    fn tentative(&self, state: &mut Self::State, t: f64, rng: &mut WalkRng) -> bool;

    /// The walk's result, once it ended as `end` after `tentative` tentative collisions (each one
    /// looked `μt` up once).
    fn finish(
        &self,
        state: &Self::State,
        end: WalkEnd,
        tentative: u32,
        rng: &mut WalkRng,
    ) -> WalkResult;
}

/// `majorant` as `(μ̄, 1/μ̄)`, when the lane kernel can walk it over a ray of `length`: one
/// positive value, and a ray of positive length. Anything else takes the walker.
#[inline(always)]
pub(super) fn constant_majorant(majorant: &PiecewiseConstant, length: f64) -> Option<(f64, f64)> {
    let (&sigma_maj, &inv_sigma_maj) = (
        majorant.values().first()?,
        majorant.inverse_values().first()?,
    );
    // A zero (or NaN) majorant or an empty ray takes the walker's own handling of them.
    let walkable = sigma_maj > 0.0 && length > 0.0;
    (majorant.is_constant() && walkable).then_some((sigma_maj, inv_sigma_maj))
}

/// Runs `walks` of `handler` under the constant majorant `1/μ̄ = inv_sigma_maj` over `[0,
/// length)`, at most `cap` tentative collisions each, handing each result to `sink` as the walk
/// ends (not in order).
#[inline(always)]
pub(super) fn run_lanes<H: LaneHandler>(
    handler: &H,
    inv_sigma_maj: f64,
    length: f64,
    cap: u32,
    seed: u64,
    walks: Walks,
    sink: &mut impl WalkSink,
) {
    let mut queue = WalkQueue {
        next: walks.start,
        end: walks.end,
        seed: WalkSeed::new(seed),
    };
    let mut walk_index = [0u64; LANES];
    let mut rng: [WalkRng; LANES] = std::array::from_fn(|_| walk_rng(seed, 0));
    let mut t = [0.0f64; LANES];
    let mut state = [handler.start(); LANES];
    let mut tentative = [0u32; LANES];
    // Lanes that have no walk left to take.
    let mut idle: u32 = 0;
    for lane in 0..LANES {
        if !queue.take(&mut walk_index[lane], &mut rng[lane]) {
            idle |= 1 << lane;
        }
    }
    let all_idle = (1u32 << LANES) - 1;
    while idle != all_idle {
        // One step for every lane, the logarithms side by side.
        let mut x = [0.0; LANES];
        for (x, rng) in x.iter_mut().zip(&mut rng) {
            *x = 1.0 - uniform(rng);
        }
        let steps = neg_ln_lanes(x);
        // Bits of the lanes whose walk ended at this step, and how.
        let mut ended: u32 = 0;
        let mut stopped: u32 = 0;
        let mut capped: u32 = 0;
        for lane in 0..LANES {
            // The walker's step in a constant majorant (`Cursor::advance` with one segment).
            let next_t = t[lane] + steps[lane] * inv_sigma_maj;
            let inside = next_t < length;
            if inside && tentative[lane] < cap {
                t[lane] = next_t;
                tentative[lane] += 1;
                let stop = handler.tentative(&mut state[lane], next_t, &mut rng[lane]);
                ended |= u32::from(stop) << lane;
                stopped |= u32::from(stop) << lane;
            } else {
                ended |= 1 << lane;
                capped |= u32::from(inside) << lane;
            }
        }
        // The walks that ended (the lanes that idle aside) end here, each lane taking the next
        // walk: one loop over the set bits, in place of a branch per lane the processor cannot
        // foresee.
        let mut ending = ended & !idle;
        while ending != 0 {
            let lane = ending.trailing_zeros() as usize;
            ending &= ending - 1;
            let bit = 1 << lane;
            // How it ended, read from the bits without a branch (stopped and capped exclude
            // each other).
            const ENDS: [WalkEnd; 4] = [
                WalkEnd::Reached,
                WalkEnd::Stopped,
                WalkEnd::Capped,
                WalkEnd::Stopped,
            ];
            let end = ENDS[((stopped >> lane) & 1 | ((capped >> lane) & 1) << 1) as usize];
            let result = handler.finish(&state[lane], end, tentative[lane], &mut rng[lane]);
            sink.walk_ended(walk_index[lane], &result);
            if !queue.take(&mut walk_index[lane], &mut rng[lane]) {
                idle |= bit;
            }
            t[lane] = 0.0;
            state[lane] = handler.start();
            tentative[lane] = 0;
        }
    }
}

/// The walks [`run_lanes`] has yet to start.
struct WalkQueue {
    next: u64,
    end: u64,
    seed: WalkSeed,
}

impl WalkQueue {
    /// Puts the next walk's index and generator into a lane's; `false` when none is left.
    #[inline(always)]
    fn take(&mut self, walk_index: &mut u64, rng: &mut WalkRng) -> bool {
        if self.next >= self.end {
            return false;
        }
        *walk_index = self.next;
        *rng = self.seed.rng(self.next);
        self.next += 1;
        true
    }
}
