#![forbid(unsafe_code)]
//! The lane kernel: [`LANES`] walks side by side, with traces off. The walker's shape is kept:
//! the kernel walks the tentative collisions of a majorant ([`LaneMajorant`]), and a method's
//! [`LaneHandler`] decides at each one whether to go on or stop, then builds the walk's result.
//! Ratio, residual ratio, delta and weighted delta tracking run their batches through it.
//!
//! - Under a **constant** majorant ([`ConstantMajorant`]) each walk draws from its own generator,
//!   takes the same steps and draws the same numbers in the same order as
//!   [`crate::walk::walker::walk_majorant`] does for it, so its result is the same to the bit as the
//!   walk the app animates (`tests/batched.rs`).
//! - Under a **grid** ([`GridMajorant`]) a walk does not cross the cells one by one: it adds each
//!   step to its optical depth along the majorant, and the tentative collision is where the
//!   majorant's cumulative depth reaches it (an index into the depth, then one product). The
//!   tentative collisions are the same Poisson process as the walker's, but not the same to the
//!   bit (each crossing rounds differently), so the grid path is held to the exact answers by the
//!   KS and 4σ suites instead (`tests/batched.rs`).
//!
//! Running walks side by side lets their logarithms share vector registers and one walk's start
//! overlap the others' steps; a lane whose walk ends takes the next walk, and once none is left it
//! idles (it still steps, and nothing of it is used) until every lane has ended.

use super::result::{WalkResult, WalkSink, Walks};
use super::setup::Setup;
use crate::media::majorant::PiecewiseConstant;
use crate::media::medium::SigmaT;
use crate::media::profile::{KindedLookup, LinearProfile};
use crate::numerics::fastmath::neg_ln_lanes;
use crate::numerics::unchecked::GuidedCells;
use crate::walk::walker::{Tentative, WalkEnd, WalkRng, WalkSeed, uniform};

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

    /// A tentative collision, where `μt = sigma_t` (the kernel looks it up): whether the walk
    /// stops here (at a real collision). `rng` is the walk's own generator. Best written without a branch on the outcome (the state updated
    /// either way, the outcome a select): the kernel gathers the lanes that stopped and ends them
    /// after the step, so that a random decision costs no mispredicted branch.
    fn tentative(
        &self,
        state: &mut Self::State,
        tentative: Tentative,
        sigma_t: f64,
        rng: &mut WalkRng,
    ) -> bool;

    /// Whether the kernel ends a walk of this method where it leaves the ray, in its loop over
    /// the lanes, rather than gathering the lanes that ended and ending them after the step: for
    /// a method whose walks are long (ratio tracking), whose end is then rare enough that its
    /// branch costs less than the gathering (`ratio` 0.61–0.62 → 0.63–0.64 of the bare loop;
    /// `delta`, whose walks end after two collisions, is faster gathered).
    const ENDS_IN_PLACE: bool = false;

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

/// How the lane kernel walks a majorant: a walk's position is one number (its `t`, or its optical
/// depth along the majorant), moved on by each unit exponential step.
pub(super) trait LaneMajorant: Copy {
    /// Moves a walk at `at` (0 at its start) on by the optical depth `tau`: whether the tentative
    /// collision there lies before `L`, and the collision.
    fn advance(&self, at: &mut f64, tau: f64) -> (bool, Tentative);

    /// Whether [`LaneMajorant::peek`] tells anything (a constant majorant), so that the kernel
    /// prefetches lookups only where it knows their `t` ahead.
    const PEEKS: bool = false;

    /// The `t` of the tentative collision that [`LaneMajorant::advance`]`(at, tau)` will find,
    /// where it costs little to tell ahead (a constant majorant), for a prefetch of its lookup;
    /// `None` elsewhere.
    #[inline(always)]
    fn peek(&self, _at: f64, _tau: f64) -> Option<f64> {
        None
    }
}

/// A constant majorant: the position is `t`, and a step is the walker's step in one segment.
#[derive(Clone, Copy, Debug)]
pub(super) struct ConstantMajorant {
    sigma_maj: f64,
    inv_sigma_maj: f64,
    length: f64,
}

impl LaneMajorant for ConstantMajorant {
    #[inline(always)]
    fn advance(&self, t: &mut f64, tau: f64) -> (bool, Tentative) {
        // The walker's step in a constant majorant (`Cursor::advance` with one segment).
        *t += tau * self.inv_sigma_maj;
        let tentative = Tentative {
            t: *t,
            sigma_maj: self.sigma_maj,
            inv_sigma_maj: self.inv_sigma_maj,
            segment: 0,
        };
        (*t < self.length, tentative)
    }

    const PEEKS: bool = true;

    #[inline(always)]
    fn peek(&self, t: f64, tau: f64) -> Option<f64> {
        // `advance`'s expression: the same `t` to the bit.
        Some(t + tau * self.inv_sigma_maj)
    }
}

/// A grid of at most [`crate::media::majorant::GUIDED_CELLS`] cells: the position is the optical depth
/// along the majorant, and the tentative collision is where the cumulative depth reaches it.
#[derive(Clone, Copy, Debug)]
pub(super) struct GridMajorant<'a> {
    cells: GuidedCells<'a>,
    /// `∫_0^L μ̄`.
    depth: f64,
    length: f64,
}

impl LaneMajorant for GridMajorant<'_> {
    #[inline(always)]
    fn advance(&self, depth: &mut f64, tau: f64) -> (bool, Tentative) {
        *depth += tau;
        let (segment, cell) = self.cells.locate(*depth);
        let t = cell.t0 + (*depth - cell.depth0) * cell.inv_sigma_maj;
        // Inside the cell (a rounding could put it on the next cell's edge): `t.min(cell.t_end)`
        // for the finite `t_end`, a NaN `t` included (a subnormal majorant's `1/μ̄ = ∞` times a
        // zero step), in one instruction.
        let t = if t < cell.t_end { t } else { cell.t_end };
        let tentative = Tentative {
            t,
            sigma_maj: cell.sigma_maj,
            inv_sigma_maj: cell.inv_sigma_maj,
            segment,
        };
        (*depth < self.depth && t < self.length, tentative)
    }
}

/// The majorants the lane kernel walks.
#[derive(Clone, Copy, Debug)]
pub(super) enum LaneMajorants<'a> {
    /// One positive value.
    Constant(ConstantMajorant),
    /// A guided grid.
    Grid(GridMajorant<'a>),
}

/// How the lane kernel walks `majorant` over a ray of `length`, or `None` when it cannot and the
/// walker must: a constant majorant of one positive value, or a guided grid
/// ([`PiecewiseConstant::is_guided`]) of positive, finite depth. A zero (or NaN) majorant or an
/// empty ray takes the walker's own handling of them.
#[inline(always)]
pub(super) fn lane_majorant(
    majorant: &PiecewiseConstant,
    length: f64,
) -> Option<LaneMajorants<'_>> {
    if length.is_nan() || length <= 0.0 {
        return None;
    }
    if majorant.is_constant() {
        let (&sigma_maj, &inv_sigma_maj) = (
            majorant.values().first()?,
            majorant.inverse_values().first()?,
        );
        return (sigma_maj > 0.0).then_some(LaneMajorants::Constant(ConstantMajorant {
            sigma_maj,
            inv_sigma_maj,
            length,
        }));
    }
    let depth = majorant.integral();
    let cells = majorant.guided_cells()?;
    (depth > 0.0 && depth.is_finite()).then_some(LaneMajorants::Grid(GridMajorant {
        cells,
        depth,
        length,
    }))
}

/// A tentative collision before any step (a placeholder in the kernel's arrays).
const NO_TENTATIVE: Tentative = Tentative {
    t: 0.0,
    sigma_maj: 0.0,
    inv_sigma_maj: 0.0,
    segment: 0,
};

/// Runs `walks` of `handler` under `majorant`, `μt` looked up through `lookup`, at most `cap`
/// tentative collisions each, handing each result to `sink` as the walk ends (not in order).
#[inline(always)]
pub(super) fn run_lanes<H: LaneHandler, L: SigmaT, M: LaneMajorant>(
    handler: &H,
    lookup: &L,
    majorant: M,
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
    // Placeholders, each replaced by its walk's generator as the lane takes the walk.
    let mut rng: [WalkRng; LANES] = std::array::from_fn(|_| queue.seed.rng(0));
    // Each walk's position: its `t`, or its optical depth along a grid.
    let mut position = [0.0f64; LANES];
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
    // A long profile's lookups of a step are started together, ahead of the step, so that their
    // reads from memory overlap rather than each waiting at its turn; each lane's lookup then
    // starts from the guess its prefetch made (written over at each step, as below). Only under
    // a majorant that tells each lane's next `t` ahead (a constant one).
    let prefetch = M::PEEKS && lookup.prefetches();
    let mut guesses = [0usize; LANES];
    // Every lane's tentative collision and its `t`, for a lookup of all lanes at once: made once
    // here and written over at each step (made at each step, the kernel cleared them each time).
    let mut at = [NO_TENTATIVE; LANES];
    let mut ts = [0.0f64; LANES];
    // The end of the walk in `$lane` (not an idle one), as `$end`: its result to the sink, and the
    // lane takes the next walk or idles.
    macro_rules! end_walk {
        ($lane:expr, $end:expr) => {{
            let lane = $lane;
            let result = handler.finish(&state[lane], $end, tentative[lane], &mut rng[lane]);
            sink.walk_ended(walk_index[lane], &result);
            if !queue.take(&mut walk_index[lane], &mut rng[lane]) {
                idle |= 1 << lane;
            }
            position[lane] = 0.0;
            state[lane] = handler.start();
            tentative[lane] = 0;
        }};
    }
    while idle != all_idle {
        // One step for every lane, the logarithms side by side.
        let mut x = [0.0; LANES];
        for (x, rng) in x.iter_mut().zip(&mut rng) {
            *x = 1.0 - uniform(rng);
        }
        let steps = neg_ln_lanes(x);
        if prefetch {
            for lane in 0..LANES {
                if let Some(t) = majorant.peek(position[lane], steps[lane]) {
                    let guess = lookup.prefetch(t);
                    if L::KEEPS_GUESSES {
                        guesses[lane] = guess;
                    }
                }
            }
        }
        // Bits of the lanes whose walk ended at this step, and how.
        let mut ended: u32 = 0;
        let mut stopped: u32 = 0;
        let mut capped: u32 = 0;
        if L::LANES_AT_ONCE {
            // Every lane's tentative collision first, then `μt` at all of them at once (an
            // expression over lane vectors), then the decisions.
            let mut counted: u32 = 0;
            for lane in 0..LANES {
                let (inside, tentative_here) = majorant.advance(&mut position[lane], steps[lane]);
                at[lane] = tentative_here;
                ts[lane] = tentative_here.t;
                if inside && tentative[lane] < cap {
                    counted |= 1 << lane;
                } else {
                    ended |= 1 << lane;
                    capped |= u32::from(inside) << lane;
                }
            }
            let sigma_t = lookup.sigma_t_lanes(&ts);
            for lane in 0..LANES {
                if counted & (1 << lane) != 0 {
                    tentative[lane] += 1;
                    let stop = handler.tentative(
                        &mut state[lane],
                        at[lane],
                        sigma_t[lane],
                        &mut rng[lane],
                    );
                    ended |= u32::from(stop) << lane;
                    stopped |= u32::from(stop) << lane;
                }
            }
        } else if H::ENDS_IN_PLACE {
            for lane in 0..LANES {
                let (inside, at) = majorant.advance(&mut position[lane], steps[lane]);
                if inside && tentative[lane] < cap {
                    tentative[lane] += 1;
                    let sigma_t = sigma_t_at(lookup, prefetch, guesses[lane], at.t);
                    if handler.tentative(&mut state[lane], at, sigma_t, &mut rng[lane]) {
                        ended |= 1 << lane;
                        stopped |= 1 << lane;
                    }
                } else if idle & (1 << lane) == 0 {
                    end_walk!(
                        lane,
                        if inside {
                            WalkEnd::Capped
                        } else {
                            WalkEnd::Reached
                        }
                    );
                }
            }
        } else {
            for lane in 0..LANES {
                // The position moves on whatever comes: a lane whose walk ends starts again
                // from 0.
                let (inside, at) = majorant.advance(&mut position[lane], steps[lane]);
                if inside && tentative[lane] < cap {
                    tentative[lane] += 1;
                    let sigma_t = sigma_t_at(lookup, prefetch, guesses[lane], at.t);
                    let stop = handler.tentative(&mut state[lane], at, sigma_t, &mut rng[lane]);
                    ended |= u32::from(stop) << lane;
                    stopped |= u32::from(stop) << lane;
                } else {
                    ended |= 1 << lane;
                    capped |= u32::from(inside) << lane;
                }
            }
        }
        // The walks that ended (the lanes that idle aside) end here, each lane taking the next
        // walk: one loop over the set bits, in place of a branch per lane the processor cannot
        // foresee.
        let mut ending = ended & !idle;
        while ending != 0 {
            let lane = ending.trailing_zeros() as usize;
            ending &= ending - 1;
            // How it ended, read from the bits without a branch (stopped and capped exclude
            // each other).
            const ENDS: [WalkEnd; 4] = [
                WalkEnd::Reached,
                WalkEnd::Stopped,
                WalkEnd::Capped,
                WalkEnd::Stopped,
            ];
            let end = ENDS[((stopped >> lane) & 1 | ((capped >> lane) & 1) << 1) as usize];
            end_walk!(lane, end);
        }
    }
}

/// `μt` at `t` through `lookup`: from `guess`, the guess of its prefetch, where the kernel keeps
/// them (`prefetched`, and a lookup that [`SigmaT::KEEPS_GUESSES`]), else afresh; the same value
/// to the bit either way.
#[inline(always)]
fn sigma_t_at<L: SigmaT>(lookup: &L, prefetched: bool, guess: usize, t: f64) -> f64 {
    if L::KEEPS_GUESSES && prefetched {
        lookup.sigma_t_guessed(guess, t)
    } else {
        lookup.sigma_t(t)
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

/// Runs `walks` of `handler` over `majorant` on `setup`'s medium in the lane kernel, each
/// result to `sink`; `μt` is looked up through the medium's profile alone when it has no
/// expression (so that the loop holds no call), else through the whole medium, whose expressions
/// are evaluated over lane vectors. Returns `false`, having run nothing, when the kernel cannot
/// walk `majorant` ([`lane_majorant`]).
#[inline(always)]
pub(super) fn run_method<H: LaneHandler>(
    handler: &H,
    setup: &Setup,
    majorant: &PiecewiseConstant,
    seed: u64,
    walks: Walks,
    sink: &mut impl WalkSink,
) -> bool {
    let Some(lane_majorant) = lane_majorant(majorant, setup.length()) else {
        return false;
    };
    let cap = setup.cap;
    let run = Run {
        majorant: lane_majorant,
        cap,
        seed,
        walks,
    };
    match setup.medium().linear_only().map(LinearProfile::kinded) {
        Some(KindedLookup::Buckets(lookup)) => run.with(handler, &lookup, sink),
        Some(KindedLookup::Direct(lookup)) => run.with(handler, &lookup, sink),
        Some(KindedLookup::DirectOnGrid(lookup)) => run.with(handler, &lookup, sink),
        Some(KindedLookup::Warped(lookup)) => run.with(handler, &lookup, sink),
        None => run.with(handler, setup.medium(), sink),
    }
    true
}

/// What [`run_method`] runs, but for the lookup: the majorant, the cap, the seed and the walks.
struct Run<'a> {
    majorant: LaneMajorants<'a>,
    cap: u32,
    seed: u64,
    walks: Walks,
}

impl Run<'_> {
    /// Runs the walks of `handler` with `μt` looked up through `lookup`.
    #[inline(always)]
    fn with<H: LaneHandler, L: SigmaT>(self, handler: &H, lookup: &L, sink: &mut impl WalkSink) {
        let Self {
            majorant,
            cap,
            seed,
            walks,
        } = self;
        match majorant {
            LaneMajorants::Constant(constant) => {
                run_lanes(handler, lookup, constant, cap, seed, walks, sink);
            }
            LaneMajorants::Grid(grid) => run_lanes(handler, lookup, grid, cap, seed, walks, sink),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel prefetches the lookup at the `t` that `peek` tells, and looks up the one that
    /// `advance` finds: they must be the same to the bit, or every prefetch and guess misses.
    #[test]
    fn a_constant_majorant_peeks_the_t_it_advances_to_and_a_grid_peeks_nothing() {
        let Some(LaneMajorants::Constant(constant)) =
            lane_majorant(&PiecewiseConstant::uniform(4.0, vec![2.7]), 4.0)
        else {
            panic!("a constant majorant walks as one in the kernel");
        };
        let mut rng = crate::walk::walker::walk_rng(5, 0);
        for _ in 0..10_000 {
            let mut at = 4.0 * uniform(&mut rng);
            let tau = -(1.0 - uniform(&mut rng)).ln();
            let peeked = constant.peek(at, tau);
            let (_, tentative) = constant.advance(&mut at, tau);
            assert_eq!(peeked.map(f64::to_bits), Some(tentative.t.to_bits()));
        }
        let cells = PiecewiseConstant::uniform(4.0, vec![1.0, 2.5, 0.5]);
        let Some(LaneMajorants::Grid(grid)) = lane_majorant(&cells, 4.0) else {
            panic!("a grid of three cells walks as a grid in the kernel");
        };
        const { assert!(ConstantMajorant::PEEKS && !<GridMajorant<'_> as LaneMajorant>::PEEKS) };
        assert_eq!(grid.peek(0.5, 1.0), None);
    }
}
