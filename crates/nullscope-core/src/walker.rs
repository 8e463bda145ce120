#![forbid(unsafe_code)]
//! The tentative-collision walker, in the shape of pbrt-v4's `SampleT_maj`: it walks the majorant
//! segments, draws exponential steps against `μ̄`, and hands each tentative collision to a handler
//! that decides whether to go on or stop (docs/theory.md §3.2). Every tracker of the course is a
//! small handler.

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

/// `ln c` of each cell centre `c` of [`LN_TABLE`], as bits: `f64::ln` of the centre (correct to
/// one unit in the last place), written out so that the table is built at compile time and a
/// lookup needs no initialisation check. The test `ln_table_holds_the_logarithms_of_the_centres`
/// checks every entry against `f64::ln`.
const LN_CENTRE_BITS: [u64; 1 << LN_TABLE_BITS] = [
    0xbfd7_cc7f_7db4_6a0e,
    0xbfd7_6fee_cb94_7175,
    0xbfd7_13e3_3a46_a17c,
    0xbfd6_b85b_4cff_a3fd,
    0xbfd6_5d55_8d4c_e00b,
    0xbfd6_02d0_8af0_91ec,
    0xbfd5_a8ca_dbbe_dfa1,
    0xbfd5_4f43_1b7b_e1a9,
    0xbfd4_f637_ebba_9810,
    0xbfd4_9da7_f3bc_c41f,
    0xbfd4_4591_e053_9f49,
    0xbfd3_edf4_63c1_683e,
    0xbfd3_96ce_359b_bf54,
    0xbfd3_401e_12ae_cba1,
    0xbfd2_e9e2_bce1_2286,
    0xbfd2_941a_fb18_6b7c,
    0xbfd2_3ec5_991e_ba49,
    0xbfd1_e9e1_6788_99f4,
    0xbfd1_956d_3b9b_c2fa,
    0xbfd1_4167_ef36_7783,
    0xbfd0_edd0_60b7_8081,
    0xbfd0_9aa5_72e6_c6d4,
    0xbfd0_47e6_0cde_83b8,
    0xbfcf_eb22_33ea_07cd,
    0xbfcf_474b_134d_f229,
    0xbfce_a444_9f04_aaf5,
    0xbfce_020c_c623_5ab5,
    0xbfcd_60a1_7f90_3515,
    0xbfcc_c000_c9db_3c52,
    0xbfcc_2028_ab17_f9b4,
    0xbfcb_8117_30b8_23d2,
    0xbfca_e2ca_6f67_2bd4,
    0xbfca_4540_82e6_ab05,
    0xbfc9_a877_8deb_aa38,
    0xbfc9_0c6d_b9fc_bcd9,
    0xbfc8_7121_3750_e994,
    0xbfc7_d690_3caf_5ad0,
    0xbfc7_3cb9_074f_d14d,
    0xbfc6_a399_dabb_d383,
    0xbfc6_0b31_00b0_9476,
    0xbfc5_737c_c901_8cdd,
    0xbfc4_dc7b_897b_c1c8,
    0xbfc4_462b_9dc9_b3dc,
    0xbfc3_b08b_6757_f2a9,
    0xbfc3_1b99_4d3a_4f85,
    0xbfc2_8753_bc11_aba5,
    0xbfc1_f3b9_25f2_5d41,
    0xbfc1_60c8_024b_27b1,
    0xbfc0_ce7e_cdcc_c28d,
    0xbfc0_3cdc_0a51_ec0d,
    0xbfbf_57bc_7d90_05db,
    0xbfbe_3707_ee30_487b,
    0xbfbd_1797_8821_9364,
    0xbfbb_f968_769f_ca11,
    0xbfba_dc77_ee5a_ea8c,
    0xbfb9_c0c3_2d4d_2548,
    0xbfb8_a647_7a91_dc29,
    0xbfb7_8d02_263d_82d3,
    0xbfb6_74f0_8936_5a7a,
    0xbfb5_5e10_050e_0384,
    0xbfb4_485e_03db_dfad,
    0xbfb3_33d7_f818_3f4b,
    0xbfb2_207b_5c78_549e,
    0xbfb1_0e45_b3ca_e831,
    0xbfaf_fa69_11ab_9301,
    0xbfad_da8a_dc67_ee4e,
    0xbfab_bceb_fc68_f420,
    0xbfa9_a187_b573_de7c,
    0xbfa7_8859_5a35_77ba,
    0xbfa5_715c_4c03_ceef,
    0xbfa3_5c8b_faa1_306b,
    0xbfa1_49e3_e400_5a8d,
    0xbf9e_72bf_2813_ce51,
    0xbf9a_55f5_48c5_c43f,
    0xbf96_3d61_7869_0bd6,
    0xbf92_28fb_1fea_2e28,
    0xbf8c_3173_84c7_5f06,
    0xbf84_1929_f968_32f0,
    0xbf78_1212_1458_6b54,
    0x0000_0000_0000_0000,
    0x0000_0000_0000_0000,
    0x3f87_dc47_5f81_0a77,
    0x3f93_cea4_4346_a575,
    0x3f9b_9fc0_27af_9198,
    0x3fa1_b0d9_8923_d980,
    0x3fa5_8a5b_afc8_e4d5,
    0x3fa9_5c83_0ec8_e3eb,
    0x3fad_276b_8adb_0b52,
    0x3fb0_7598_3598_e471,
    0x3fb2_53f6_2f0a_1417,
    0x3fb4_2edc_bea6_46f0,
    0x3fb6_0658_a937_50c4,
    0x3fb7_da76_6d7b_12cd,
    0x3fb9_ab42_4620_33ad,
    0x3fbb_78c8_2bb0_eda1,
    0x3fbd_4313_d66c_b35d,
    0x3fbf_0a30_c011_62a6,
    0x3fc0_6715_12ca_596e,
    0x3fc1_4785_8467_42ac,
    0x3fc2_266f_190a_5acb,
    0x3fc3_03d7_18e4_7fd3,
    0x3fc3_dfc2_b0ec_c62a,
    0x3fc4_ba36_f39a_55e5,
    0x3fc5_9338_d998_2086,
    0x3fc6_6acd_4272_ad51,
    0x3fc7_40f8_f540_37a5,
    0x3fc8_15c0_a143_57eb,
    0x3fc8_e928_de88_6d41,
    0x3fc9_bb36_2e7d_fb83,
    0x3fca_8bec_fc88_2f19,
    0x3fcb_5b51_9e8f_b5a4,
    0x3fcc_2968_558c_18c1,
    0x3fcc_f635_4e09_c5dc,
    0x3fcd_c1bc_a0ab_ec7d,
    0x3fce_8c02_52aa_5a60,
    0x3fcf_550a_564b_7b37,
    0x3fd0_0e6c_45ad_501d,
    0x3fd0_71b8_5fcd_590d,
    0x3fd0_d46b_579a_b74b,
    0x3fd1_3687_0293_a8b0,
    0x3fd1_980d_2dd4_236f,
    0x3fd1_f8ff_9e48_a2f3,
    0x3fd2_5960_10df_763a,
    0x3fd2_b930_3ab8_9d25,
    0x3fd3_1871_c954_4185,
    0x3fd3_7726_62bf_d85b,
    0x3fd3_d54f_a5c1_f710,
    0x3fd4_32ef_2a04_e814,
];

/// The centre of cell `index`: the z whose bits, less the offset, have `index` in their top
/// mantissa bits lie in `[start, start + step)`, doubled past the exponent change. The two cells
/// beside 1 are centred on 1, so that `r = z − 1` exactly there and the result keeps its relative
/// accuracy as `x` tends to 1 from either side.
const fn ln_cell_centre(index: usize) -> f64 {
    let start_bits = LN_OFFSET_BITS + ((index as u64) << (52 - LN_TABLE_BITS));
    let next_bits = start_bits + (1u64 << (52 - LN_TABLE_BITS));
    let start = f64::from_bits(start_bits);
    let end = f64::from_bits(next_bits);
    if end == 1.0 || start == 1.0 {
        1.0
    } else {
        0.5 * (start + end)
    }
}

/// The table of [`neg_ln`], built at compile time.
static LN_TABLE: [LnCell; 1 << LN_TABLE_BITS] = {
    let mut table = [LnCell {
        centre: 0.0,
        inverse: 0.0,
        ln_centre: 0.0,
    }; 1 << LN_TABLE_BITS];
    let mut index = 0;
    while index < table.len() {
        let centre = ln_cell_centre(index);
        table[index] = LnCell {
            centre,
            inverse: 1.0 / centre,
            ln_centre: f64::from_bits(LN_CENTRE_BITS[index]),
        };
        index += 1;
    }
    table
};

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
    neg_ln_finish(neg_ln_reduce(x))
}

/// `−ln x` for each lane, to the bit as [`neg_ln`] of each: the reductions run lane by lane and
/// the polynomials side by side, so that the compiler can run them in vector registers.
#[inline(always)]
pub fn neg_ln_lanes<const LANES: usize>(x: [f64; LANES]) -> [f64; LANES] {
    // Plain loops over arrays (not `array::from_fn`, which is not always inlined).
    let mut r = [0.0; LANES];
    let mut k = [0.0; LANES];
    let mut ln_centre = [0.0; LANES];
    for lane in 0..LANES {
        let reduced = neg_ln_reduce(x[lane]);
        r[lane] = reduced.r;
        k[lane] = reduced.k;
        ln_centre[lane] = reduced.ln_centre;
    }
    let mut result = [0.0; LANES];
    for lane in 0..LANES {
        result[lane] = neg_ln_finish(Reduced {
            r: r[lane],
            k: k[lane],
            ln_centre: ln_centre[lane],
        });
    }
    result
}

/// The reduced argument of [`neg_ln`]: `x = 2^k · c · (1 + r)` for a cell centre `c`.
#[derive(Clone, Copy, Debug)]
struct Reduced {
    r: f64,
    k: f64,
    ln_centre: f64,
}

/// The reduction of [`neg_ln`]: the exponent, the table cell and `r = (z − c)/c`.
#[inline(always)]
fn neg_ln_reduce(x: f64) -> Reduced {
    let table = &LN_TABLE;
    let bits = x.to_bits();
    let shifted = bits.wrapping_sub(LN_OFFSET_BITS);
    let index = ((shifted >> (52 - LN_TABLE_BITS)) as usize) & ((1 << LN_TABLE_BITS) - 1);
    let k = ((shifted as i64) >> 52) as f64;
    let z = f64::from_bits(bits.wrapping_sub(shifted & (0xfff << 52)));
    let cell = table[index];
    Reduced {
        r: (z - cell.centre) * cell.inverse,
        k,
        ln_centre: cell.ln_centre,
    }
}

/// The polynomial and reconstruction of [`neg_ln`]: `−(k ln 2 + ln c + ln(1 + r))`.
#[inline(always)]
fn neg_ln_finish(Reduced { r, k, ln_centre }: Reduced) -> f64 {
    // ln 2 split as in fdlibm: the high part ends in 21 zero bits, so `k · LN2_HI` is exact.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let r2 = r * r;
    // ln(1 + r) = r − r²/2 + r³/3 − r⁴/4 + r⁵/5 − r⁶/6 + r⁷/7, in Estrin's form.
    let p01 = -0.5 + r * (1.0 / 3.0);
    let p23 = -0.25 + r * 0.2;
    let p45 = (-1.0 / 6.0) + r * (1.0 / 7.0);
    let tail = p01 + r2 * (p23 + r2 * p45);
    let ln_1p_r = r + r2 * tail;
    -((k * LN2_HI + ln_centre) + (ln_1p_r + k * LN2_LO))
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
    fn neg_ln_lanes_match_neg_ln_to_the_bit() {
        let mut rng = walk_rng(5, 0);
        let scale = 1.0 / (1u64 << 53) as f64;
        for round in 0..20_000 {
            let mut x = [0.0; 12];
            for (lane, x) in x.iter_mut().enumerate() {
                *x = match (round + lane) % 4 {
                    0 => 1.0,
                    1 => scale * (1 + round % 1000) as f64,
                    _ => 1.0 - uniform(&mut rng),
                };
            }
            let lanes = neg_ln_lanes(x);
            for (x, y) in x.iter().zip(lanes) {
                assert_eq!(y.to_bits(), neg_ln(*x).to_bits(), "x = {x:e}");
            }
        }
    }

    #[test]
    fn ln_table_holds_the_logarithms_of_the_centres() {
        for (index, cell) in LN_TABLE.iter().enumerate() {
            let exact = cell.centre.ln();
            // Within one unit in the last place of the platform's `ln` (equal on glibc).
            let distance = (cell.ln_centre.to_bits() as i64 - exact.to_bits() as i64).abs();
            assert!(
                distance <= 1,
                "cell {index}: {} against {exact}",
                cell.ln_centre
            );
            assert_eq!(cell.inverse, 1.0 / cell.centre);
        }
        assert_eq!(LN_TABLE[0].centre, 0.6875 + 0.5 * (1.0 / 128.0) * 0.5);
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
