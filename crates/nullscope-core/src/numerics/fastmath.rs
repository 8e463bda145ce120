#![forbid(unsafe_code)]
//! The fast math of the hot loops, below everything that walks: `−ln x` by a table and a
//! polynomial, to a few units in the last place, with no division and no call into the C library,
//! one value at a time ([`neg_ln`]) or a lane vector at a time ([`neg_ln_lanes`]), to the bit the
//! same. The walker's exponential steps and the expressions' lane programs both use it.

/// A bound on the relative error of [`neg_ln`] against the exact `−ln x`, checked by the test
/// `neg_ln_error_is_bounded` over millions of arguments, the extremes included.
#[cfg(test)]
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

/// `−ln x` for a positive, normal, finite `x` (every `1 − u` of [`uniform`](crate::walk::walker::uniform) is one: the smallest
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walk::walker::{uniform, walk_rng};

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
}
