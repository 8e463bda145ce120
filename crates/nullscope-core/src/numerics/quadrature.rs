#![forbid(unsafe_code)]
//! Adaptive Gauss–Kronrod (7, 15) quadrature, for the optical depth of expression components and
//! for the exact reference integrals.

/// Kronrod nodes on `[0, 1]` (the positive half; the rule is symmetric), from QUADPACK's `qk15`.
const KRONROD_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const KRONROD_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights for the odd-indexed Kronrod nodes (1, 3, 5, 7).
const GAUSS_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One 15-point Kronrod estimate and its difference from the embedded 7-point Gauss rule.
fn kronrod_15(f: &mut impl FnMut(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let center = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let f_center = f(center);
    let mut kronrod = KRONROD_WEIGHTS[7] * f_center;
    let mut gauss = GAUSS_WEIGHTS[3] * f_center;
    for (i, (&x, &w)) in KRONROD_NODES
        .iter()
        .zip(&KRONROD_WEIGHTS)
        .take(7)
        .enumerate()
    {
        let f_sum = f(center - half * x) + f(center + half * x);
        kronrod += w * f_sum;
        if i % 2 == 1 {
            gauss += GAUSS_WEIGHTS[i / 2] * f_sum;
        }
    }
    (kronrod * half, (kronrod - gauss).abs() * half)
}

/// The result of an adaptive integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadrature {
    /// The integral.
    pub value: f64,
    /// The estimated absolute error: the sum over the final sub-intervals of `|K15 − G7|`, which
    /// for smooth integrands is a generous bound.
    pub error: f64,
    /// How many 15-point rules were evaluated.
    pub rules: usize,
}

/// The most 15-point rules one integration may evaluate; past it, pieces are accepted as they are
/// (and their error estimates still add up in [`Quadrature::error`]).
pub const MAX_RULES: usize = 20_000;

/// Integrates `f` over `[a, b]`, bisecting until each piece's error estimate is below its share of
/// `abs_tol`, the depth reaches 40 levels, or [`MAX_RULES`] rules have been evaluated.
pub fn integrate(f: impl FnMut(f64) -> f64, a: f64, b: f64, abs_tol: f64) -> Quadrature {
    integrate_within(f, a, b, abs_tol, MAX_RULES)
}

/// [`integrate`] with at most `max_rules` 15-point rules (at least one), for an integration that
/// is itself inside an integrand and must stay cheap whatever `f` is.
pub fn integrate_within(
    mut f: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    abs_tol: f64,
    max_rules: usize,
) -> Quadrature {
    if b <= a {
        return Quadrature {
            value: 0.0,
            error: 0.0,
            rules: 0,
        };
    }
    let mut value = 0.0;
    let mut error = 0.0;
    // An explicit stack: no recursion, bounded depth.
    let mut stack: Vec<(f64, f64, u32)> = vec![(a, b, 0)];
    let width = b - a;
    let mut rules = 0usize;
    while let Some((lo, hi, depth)) = stack.pop() {
        let (piece, piece_error) = kronrod_15(&mut f, lo, hi);
        rules += 1;
        let share = abs_tol * (hi - lo) / width;
        let converged = piece_error <= share.max(f64::EPSILON * piece.abs());
        // A NaN estimate never converges: accept it rather than bisect forever.
        if converged || depth >= 40 || rules >= max_rules || !piece_error.is_finite() {
            value += piece;
            error += piece_error;
        } else {
            let mid = 0.5 * (lo + hi);
            stack.push((mid, hi, depth + 1));
            stack.push((lo, mid, depth + 1));
        }
    }
    Quadrature {
        value,
        error,
        rules,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_exactly() {
        let q = integrate(|x| 3.0 * x * x + 1.0, 0.0, 2.0, 1e-12);
        assert!((q.value - 10.0).abs() < 1e-12);
    }

    #[test]
    fn integrates_a_smooth_oscillation() {
        let q = integrate(|x| 1.0 + 0.8 * (6.0 * x).sin(), 0.0, 3.0, 1e-12);
        let exact = 3.0 + 0.8 * (1.0 - 18.0_f64.cos()) / 6.0;
        assert!((q.value - exact).abs() < 1e-11, "{} vs {exact}", q.value);
        assert!(q.error < 1e-10);
    }

    #[test]
    fn gives_up_gracefully_on_a_singularity() {
        let q = integrate(|x: f64| 1.0 / x.sqrt().max(1e-300), 0.0, 1.0, 1e-15);
        assert!((q.value - 2.0).abs() < 1e-3, "{}", q.value);
        let q = integrate(|_| f64::NAN, 0.0, 1.0, 1e-12);
        assert!(q.value.is_nan());
    }

    #[test]
    fn handles_a_kink() {
        let q = integrate(|x: f64| (x - 0.3).abs(), 0.0, 1.0, 1e-12);
        let exact = 0.5 * 0.3 * 0.3 + 0.5 * 0.7 * 0.7;
        assert!((q.value - exact).abs() < 1e-10);
    }
}
