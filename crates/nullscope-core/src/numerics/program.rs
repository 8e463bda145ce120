#![forbid(unsafe_code)]
//! An expression compiled for the lane kernel: a list of operations run over lane vectors, with
//! `exp`, `ln`, `sin` and `cos` of bounded error written so that the compiler can run them in
//! vector registers.
//!
//! exmex stays the parser of record: it checks every expression and gives the errors, and the
//! exact references evaluate through it. [`Program::compile`] reads the same text into operations
//! and is kept only if it agrees with exmex at every one of the expression's check samples within
//! [`PROGRAM_TOLERANCE`]; anything it does not read (a function it does not know, a form exmex
//! reads differently) leaves the expression on exmex's scalar path, correct and slower.

/// The largest relative difference from exmex's value that a compiled program may show at any
/// check sample (against `max(|exmex|, PROGRAM_FLOOR)`): far below any Monte Carlo error, and
/// far above the few units in the last place that the operations below differ by.
pub const PROGRAM_TOLERANCE: f64 = 1e-10;

/// The floor of the scale [`PROGRAM_TOLERANCE`] is relative to, so that a value that crosses 0
/// (where a relative error means nothing) is compared absolutely.
pub const PROGRAM_FLOOR: f64 = 1e-12;

/// A bound on the relative error of [`exp_approx`] against `f64::exp`, checked by the tests over
/// millions of arguments and at the ends of the range.
#[cfg(test)]
pub const EXP_RELATIVE_ERROR: f64 = 4.0 * f64::EPSILON;

/// A bound on the absolute error of [`sin_approx`] and [`cos_approx`] against `f64::sin` and
/// `f64::cos` for `|x| ≤` [`TRIG_REDUCTION_LIMIT`], checked by the tests.
#[cfg(test)]
pub const TRIG_ABSOLUTE_ERROR: f64 = 4.0 * f64::EPSILON;

/// Past this `|x|`, `sin` and `cos` take the standard library's (the three-part reduction by
/// `π/2` below is exact only while `x · 2/π` has 20 bits).
pub const TRIG_REDUCTION_LIMIT: f64 = 1.0e5;

/// The deepest operand stack a program may need (deeper ones stay with exmex): the stack is
/// cleared at every evaluation, so it is kept small.
const MAX_STACK: usize = 8;

/// The most operations a program may hold.
const MAX_OPS: usize = 256;

/// One operation of a [`Program`], on a stack of lane vectors.
#[derive(Clone, Copy, Debug)]
enum Op {
    /// Push a constant.
    Const(f64),
    /// Push `t`.
    T,
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    /// `x^n` for a small integer `n`, by repeated products.
    PowInt(i32),
    /// `x^y`, by the standard library's `powf` (as exmex computes it).
    Pow,
    Exp,
    Ln,
    Sin,
    Cos,
    Sqrt,
    Abs,
    /// A function of one argument taken from the standard library, as exmex takes it.
    Std(fn(f64) -> f64),
    /// `x ∘ c` with a constant right operand (`∘` one of `+ − × ÷`): one pass, no constant vector.
    AddConst(f64),
    SubConst(f64),
    MulConst(f64),
    DivConst(f64),
}

/// An expression in `t` compiled to operations on lane vectors.
#[derive(Clone, Debug)]
pub struct Program {
    ops: Vec<Op>,
    /// The deepest the operand stack gets, at most [`MAX_STACK`].
    max_depth: usize,
}

impl Program {
    /// Reads `text` into a program, or `None` when it holds what the compiler does not read.
    /// The caller keeps it only after [`Program::agrees_with`] its exmex value.
    pub fn compile(text: &str) -> Option<Self> {
        let mut parser = Parser {
            chars: text.chars().collect(),
            at: 0,
            ops: Vec::new(),
        };
        parser.expression(0)?;
        parser.skip_spaces();
        let max_depth = stack_depth(&parser.ops);
        if parser.at != parser.chars.len() || parser.ops.len() > MAX_OPS || max_depth > MAX_STACK {
            return None;
        }
        Some(Self {
            ops: parser.ops,
            max_depth,
        })
    }

    /// Whether the program agrees with `reference` (exmex's value) at every `t` of `ts`, within
    /// [`PROGRAM_TOLERANCE`].
    pub fn agrees_with(
        &self,
        ts: impl Iterator<Item = f64>,
        reference: impl Fn(f64) -> f64,
    ) -> bool {
        ts.into_iter().all(|t| {
            let [fast] = self.eval_lanes(&[t]);
            let exact = reference(t);
            if exact.is_nan() || fast.is_nan() {
                return exact.is_nan() && fast.is_nan();
            }
            if exact.is_infinite() || fast.is_infinite() {
                return exact == fast;
            }
            (fast - exact).abs() <= PROGRAM_TOLERANCE * exact.abs().max(PROGRAM_FLOOR)
        })
    }

    /// The expression at every `t` of `ts`, lane by lane (each lane's value does not depend on
    /// the others', nor on `N`).
    #[inline]
    pub fn eval_lanes<const N: usize>(&self, ts: &[f64; N]) -> [f64; N] {
        // A shallow program (most are a chain of functions and constant operations) clears a
        // stack of two vectors, not of the deepest a program may need, at each evaluation.
        if self.max_depth <= SHALLOW + 1 {
            self.eval_lanes_on::<N, SHALLOW>(ts)
        } else {
            self.eval_lanes_on::<N, MAX_STACK>(ts)
        }
    }

    /// [`Self::eval_lanes`] on a stack of `DEPTH + 1` vectors (at least the program's depth):
    /// the top of the stack is a vector of its own, `below` holds the `DEPTH` under it.
    #[inline(always)]
    fn eval_lanes_on<const N: usize, const DEPTH: usize>(&self, ts: &[f64; N]) -> [f64; N] {
        let mut below = [[0.0f64; N]; DEPTH];
        let mut top = [0.0f64; N];
        // Vectors in `below`.
        let mut depth = 0usize;
        // Whether `top` holds one (false only before the first push).
        let mut pushed = false;
        for op in &self.ops {
            match *op {
                Op::Const(_) | Op::T => {
                    if pushed {
                        below[depth] = top;
                        depth += 1;
                    }
                    pushed = true;
                    top = match *op {
                        Op::Const(value) => [value; N],
                        _ => *ts,
                    };
                }
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow => {
                    depth -= 1;
                    let mut a = below[depth];
                    binary(*op, &mut a, &top);
                    top = a;
                }
                unary_op => unary(unary_op, &mut top),
            }
        }
        top
    }
}

/// The deepest the operand stack of `ops` gets (the top counted).
fn stack_depth(ops: &[Op]) -> usize {
    let (mut depth, mut deepest) = (0usize, 0usize);
    for op in ops {
        match op {
            Op::Const(_) | Op::T => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    deepest
}

/// The vectors under the top that [`Program::eval_lanes`] clears for a program at most one
/// deeper than this (most are), rather than [`MAX_STACK`].
const SHALLOW: usize = 2;

/// `a ∘= b`, lane by lane.
#[inline(always)]
fn binary<const N: usize>(op: Op, a: &mut [f64; N], b: &[f64; N]) {
    match op {
        Op::Add => (0..N).for_each(|lane| a[lane] += b[lane]),
        Op::Sub => (0..N).for_each(|lane| a[lane] -= b[lane]),
        Op::Mul => (0..N).for_each(|lane| a[lane] *= b[lane]),
        Op::Div => (0..N).for_each(|lane| a[lane] /= b[lane]),
        _ => (0..N).for_each(|lane| a[lane] = a[lane].powf(b[lane])),
    }
}

/// `x = f(x)`, lane by lane.
#[inline(always)]
fn unary<const N: usize>(op: Op, x: &mut [f64; N]) {
    match op {
        Op::Neg => x.iter_mut().for_each(|x| *x = -*x),
        Op::PowInt(n) => x.iter_mut().for_each(|x| *x = pow_int(*x, n)),
        Op::Exp => x.iter_mut().for_each(|x| *x = exp_approx(*x)),
        Op::Ln => ln_lanes(x),
        Op::Sin => trig_lanes(x, false),
        Op::Cos => trig_lanes(x, true),
        Op::Sqrt => x.iter_mut().for_each(|x| *x = x.sqrt()),
        Op::Abs => x.iter_mut().for_each(|x| *x = x.abs()),
        Op::Std(f) => x.iter_mut().for_each(|x| *x = f(*x)),
        Op::AddConst(c) => x.iter_mut().for_each(|x| *x += c),
        Op::SubConst(c) => x.iter_mut().for_each(|x| *x -= c),
        Op::MulConst(c) => x.iter_mut().for_each(|x| *x *= c),
        Op::DivConst(c) => x.iter_mut().for_each(|x| *x /= c),
        _ => {}
    }
}

/// `x^n` by squaring (`n` of at most 16 in size; `x^0 = 1`, a negative `n` the inverse).
#[inline(always)]
fn pow_int(x: f64, n: i32) -> f64 {
    let mut base = x;
    let mut exponent = n.unsigned_abs();
    let mut result = 1.0;
    while exponent > 0 {
        if exponent & 1 == 1 {
            result *= base;
        }
        base *= base;
        exponent >>= 1;
    }
    if n < 0 { 1.0 / result } else { result }
}

/// Rounds to the nearest integer (ties to even) by the 1.5 · 2⁵² trick, which vectorises where
/// `round` does not (SSE2 has no rounding instruction); for `|x| < 2⁵¹`.
#[inline(always)]
fn round_to_int(x: f64) -> f64 {
    (x + SHIFTER) - SHIFTER
}

/// `1.5 · 2⁵²`: a sum with it, below `2⁵¹` in size, is rounded to an integer.
const SHIFTER: f64 = 6_755_399_441_055_744.0;

/// `2^k` for an integer `k` in `[−1022, 1023]`, from its bits.
#[inline(always)]
fn pow2(k: i64) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// `e^x` with relative error below [`EXP_RELATIVE_ERROR`]; `+∞` above `ln(f64::MAX)`, 0 below
/// the smallest subnormal's logarithm, NaN for NaN.
///
/// `x = k ln 2 + r` with `|r| ≤ ln 2 / 2` (Cody–Waite: `k · LN2_HI` is exact), `e^r` by its Taylor
/// polynomial of degree 13 (remainder below `2⁻⁵⁸`), and `2^k` in two factors so that subnormal
/// results round once.
#[inline(always)]
pub fn exp_approx(x: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const OVERFLOW: f64 = 709.782_712_893_384;
    const UNDERFLOW: f64 = -745.133_219_101_941_1;
    let clamped = x.clamp(UNDERFLOW, OVERFLOW);
    let k = round_to_int(clamped * LOG2_E);
    let r = (clamped - k * LN2_HI) - k * LN2_LO;
    // Horner, highest degree first: 1/13!, …, 1/2!, 1, 1.
    let mut p = 1.0 / 6_227_020_800.0;
    for coefficient in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + coefficient;
    }
    let k = k as i64;
    let half = k >> 1;
    let result = p * pow2(half) * pow2(k - half);
    if x > OVERFLOW {
        f64::INFINITY
    } else if x < UNDERFLOW {
        0.0
    } else {
        result
    }
}

/// `ln x` for each lane: the table-driven [`crate::numerics::fastmath::neg_ln`] (relative error
/// below 4 ε) for positive normal arguments, the standard library's for the rest (0, negative,
/// subnormal, infinite, NaN).
#[inline(always)]
fn ln_lanes<const N: usize>(x: &mut [f64; N]) {
    let mut normal = [1.0; N];
    let mut any_other = false;
    for lane in 0..N {
        let is_normal = x[lane] >= f64::MIN_POSITIVE && x[lane] < f64::INFINITY;
        normal[lane] = if is_normal { x[lane] } else { 1.0 };
        any_other |= !is_normal;
    }
    let negated = crate::numerics::fastmath::neg_ln_lanes(normal);
    for lane in 0..N {
        let ln = -negated[lane];
        x[lane] = if any_other && !(x[lane] >= f64::MIN_POSITIVE && x[lane] < f64::INFINITY) {
            x[lane].ln()
        } else {
            ln
        };
    }
}

/// `sin x` (or `cos x`) for each lane, by [`sin_approx`] and [`cos_approx`], or the standard
/// library's past [`TRIG_REDUCTION_LIMIT`].
#[inline(always)]
fn trig_lanes<const N: usize>(x: &mut [f64; N], cosine: bool) {
    let mut far = false;
    let mut result = [0.0; N];
    for lane in 0..N {
        far |= x[lane].abs() > TRIG_REDUCTION_LIMIT;
        result[lane] = sin_cos(x[lane], cosine);
    }
    if far {
        for lane in 0..N {
            if x[lane].abs() > TRIG_REDUCTION_LIMIT {
                result[lane] = if cosine { x[lane].cos() } else { x[lane].sin() };
            }
        }
    }
    *x = result;
}

/// `sin x` with absolute error below [`TRIG_ABSOLUTE_ERROR`] for `|x| ≤`
/// [`TRIG_REDUCTION_LIMIT`] (beyond, use `f64::sin`).
#[inline(always)]
#[cfg(test)]
pub fn sin_approx(x: f64) -> f64 {
    sin_cos(x, false)
}

/// `cos x`, as [`sin_approx`].
#[inline(always)]
#[cfg(test)]
pub fn cos_approx(x: f64) -> f64 {
    sin_cos(x, true)
}

/// `sin x` or `cos x`: `x = n π/2 + r` with `|r| ≤ π/4` by a three-part Cody–Waite reduction
/// (fdlibm's constants, each product exact while `|n| < 2²⁰`), then fdlibm's minimax polynomials
/// of `sin r` (degree 13) and `cos r` (degree 14), whose errors are below `2⁻⁵⁸`, chosen and
/// signed by the quadrant `n mod 4`. No branch: both are computed and one is selected.
#[inline(always)]
fn sin_cos(x: f64, cosine: bool) -> f64 {
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
    const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
    const PIO2_3: f64 = f64::from_bits(0x3ba3_198a_2e00_0000);
    const PIO2_3T: f64 = 8.478_427_660_368_9e-32;
    // `n` rounded by the 1.5 · 2⁵² trick (as `round_to_int`), whose sum holds `n mod 4` in its
    // low bits (`2⁵¹ + n` is its significand), read without a conversion to an integer, which
    // SSE2 has only lane by lane.
    let shifted = x * TWO_OVER_PI + SHIFTER;
    let n = shifted - SHIFTER;
    let r = (((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3) - n * PIO2_3T;
    let r2 = r * r;
    // The minimax polynomials of fdlibm's kernels on |r| ≤ π/4 (error below 2⁻⁵⁸): sin r =
    // r + r³ (S1 + r² S2 + … + r¹⁰ S6), cos r = 1 − r²/2 + r⁴ (C1 + r² C2 + … + r¹⁰ C6).
    let mut s = 1.589_690_995_211_55e-10;
    for coefficient in [
        -2.505_076_025_340_686_3e-8,
        2.755_731_370_707_006_8e-6,
        -1.984_126_982_985_795e-4,
        8.333_333_333_322_49e-3,
        -1.666_666_666_666_663_2e-1,
    ] {
        s = s * r2 + coefficient;
    }
    let sin_r = r + r * r2 * s;
    let mut c = -1.135_964_755_778_819_5e-11;
    for coefficient in [
        2.087_572_321_298_175e-9,
        -2.755_731_435_139_066_3e-7,
        2.480_158_728_947_673e-5,
        -1.388_888_888_887_411e-3,
        4.166_666_666_666_66e-2,
    ] {
        c = c * r2 + coefficient;
    }
    let cos_r = 1.0 + r2 * (-0.5 + r2 * c);
    // The quadrant (for cos, one further): odd ones take cos r, the upper two the sign flipped;
    // chosen by bit masks, as the quadrant is random from lane to lane.
    let quadrant = shifted.to_bits().wrapping_add(u64::from(cosine)) & 3;
    let take_cos = 0u64.wrapping_sub(quadrant & 1);
    let bits = (sin_r.to_bits() & !take_cos) | (cos_r.to_bits() & take_cos);
    f64::from_bits(bits ^ ((quadrant & 2) << 62))
}

/// The reader of [`Program::compile`]: recursive descent over exmex's grammar for one variable,
/// with exmex's readings (a unary minus binds tighter than `^`, and `^` chains to the left).
struct Parser {
    chars: Vec<char>,
    at: usize,
    ops: Vec<Op>,
}

impl Parser {
    fn skip_spaces(&mut self) {
        while self.chars.get(self.at).is_some_and(|c| c.is_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_spaces();
        self.chars.get(self.at).copied()
    }

    /// `op` with the constant `c` as its right operand, folded into one operation (`x ∘ c`), for
    /// the four arithmetic operations.
    fn folded(op: Op, c: f64) -> Option<Op> {
        match op {
            Op::Add => Some(Op::AddConst(c)),
            Op::Sub => Some(Op::SubConst(c)),
            Op::Mul => Some(Op::MulConst(c)),
            Op::Div => Some(Op::DivConst(c)),
            _ => None,
        }
    }

    fn push(&mut self, op: Op) {
        // A constant right operand folds into the operation (a constant left one of a sum or a
        // product, in `Self::chain`).
        if let Some(&Op::Const(c)) = self.ops.last()
            && let Some(folded) = Self::folded(op, c)
            && self.ops.len() >= 2
        {
            self.ops.pop();
            self.ops.push(folded);
            return;
        }
        self.ops.push(op);
    }

    /// `term (± term)*`; `nesting` bounds the recursion.
    fn expression(&mut self, nesting: usize) -> Option<()> {
        if nesting > 64 {
            return None;
        }
        self.chain(nesting, Self::term, |c| match c {
            '+' => Some(Op::Add),
            '-' => Some(Op::Sub),
            _ => None,
        })
    }

    /// `power (×÷ power)*`.
    fn term(&mut self, nesting: usize) -> Option<()> {
        self.chain(nesting, Self::power, |c| match c {
            '*' => Some(Op::Mul),
            '/' => Some(Op::Div),
            _ => None,
        })
    }

    /// `operand (∘ operand)*`, to the left, for the operators that `operator` reads.
    fn chain(
        &mut self,
        nesting: usize,
        operand: fn(&mut Self, usize) -> Option<()>,
        operator: fn(char) -> Option<Op>,
    ) -> Option<()> {
        let start = self.ops.len();
        operand(self, nesting)?;
        while let Some(op) = self.peek().and_then(operator) {
            self.at += 1;
            let right = self.ops.len();
            operand(self, nesting)?;
            // A lone constant left operand of a sum or a product moves after the right one and
            // folds into the operation: `c + x` is `x + c` and `c · x` is `x · c`, exactly, and
            // the right operand then runs on a stack one vector shallower (`1 + 0.8*sin(6*t)`
            // needs one vector, not four).
            if matches!(op, Op::Add | Op::Mul)
                && right == start + 1
                && let Op::Const(c) = self.ops[start]
                && let Some(folded) = Self::folded(op, c)
            {
                self.ops.remove(start);
                self.ops.push(folded);
                continue;
            }
            self.push(op);
        }
        Some(())
    }

    /// `signed (^ signed)*`, to the left.
    fn power(&mut self, nesting: usize) -> Option<()> {
        self.signed(nesting)?;
        while self.peek() == Some('^') {
            self.at += 1;
            let start = self.ops.len();
            self.signed(nesting)?;
            // A small integer exponent: repeated products, not powf.
            match self.ops[start..] {
                [Op::Const(n)] if n.fract() == 0.0 && n.abs() <= 16.0 && self.ops.len() > 1 => {
                    self.ops.truncate(start);
                    self.push(Op::PowInt(n as i32));
                }
                _ => self.push(Op::Pow),
            }
        }
        Some(())
    }

    /// `−signed`, `+signed` or an atom.
    fn signed(&mut self, nesting: usize) -> Option<()> {
        if nesting > 64 {
            return None;
        }
        match self.peek() {
            Some('-') => {
                self.at += 1;
                self.signed(nesting + 1)?;
                self.push(Op::Neg);
                Some(())
            }
            Some('+') => {
                self.at += 1;
                self.signed(nesting + 1)
            }
            _ => self.atom(nesting),
        }
    }

    /// A number, `t`, `PI`, a call `f(expression)` or `(expression)`.
    fn atom(&mut self, nesting: usize) -> Option<()> {
        let c = self.peek()?;
        if c == '(' {
            self.at += 1;
            self.expression(nesting + 1)?;
            if self.peek() != Some(')') {
                return None;
            }
            self.at += 1;
            return Some(());
        }
        if c.is_ascii_digit() || c == '.' {
            let start = self.at;
            while self
                .chars
                .get(self.at)
                .is_some_and(|c| c.is_ascii_digit() || *c == '.')
            {
                self.at += 1;
            }
            if self
                .chars
                .get(self.at)
                .is_some_and(|c| *c == 'e' || *c == 'E')
            {
                let mark = self.at;
                self.at += 1;
                if self
                    .chars
                    .get(self.at)
                    .is_some_and(|c| *c == '+' || *c == '-')
                {
                    self.at += 1;
                }
                if self.chars.get(self.at).is_some_and(char::is_ascii_digit) {
                    while self.chars.get(self.at).is_some_and(char::is_ascii_digit) {
                        self.at += 1;
                    }
                } else {
                    self.at = mark;
                }
            }
            let text: String = self.chars[start..self.at].iter().collect();
            self.push(Op::Const(text.parse().ok()?));
            return Some(());
        }
        if c.is_alphabetic() || c == '_' {
            let start = self.at;
            while self
                .chars
                .get(self.at)
                .is_some_and(|c| c.is_alphanumeric() || *c == '_')
            {
                self.at += 1;
            }
            let name: String = self.chars[start..self.at].iter().collect();
            match name.as_str() {
                "t" => {
                    self.push(Op::T);
                    return Some(());
                }
                "PI" | "π" => {
                    self.push(Op::Const(std::f64::consts::PI));
                    return Some(());
                }
                _ => {}
            }
            let op = match name.as_str() {
                "exp" => Op::Exp,
                "ln" => Op::Ln,
                "sin" => Op::Sin,
                "cos" => Op::Cos,
                "sqrt" => Op::Sqrt,
                "abs" => Op::Abs,
                "tan" => Op::Std(f64::tan),
                "tanh" => Op::Std(f64::tanh),
                "sinh" => Op::Std(f64::sinh),
                "cosh" => Op::Std(f64::cosh),
                "atan" => Op::Std(f64::atan),
                "log10" => Op::Std(f64::log10),
                "log2" => Op::Std(f64::log2),
                "cbrt" => Op::Std(f64::cbrt),
                "floor" => Op::Std(f64::floor),
                "ceil" => Op::Std(f64::ceil),
                _ => return None,
            };
            if self.peek() != Some('(') {
                return None;
            }
            self.at += 1;
            self.expression(nesting + 1)?;
            if self.peek() != Some(')') {
                return None;
            }
            self.at += 1;
            self.push(op);
            return Some(());
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walk::walker::{uniform, walk_rng};

    #[test]
    fn exp_error_is_bounded_over_the_whole_range() {
        let mut rng = walk_rng(21, 0);
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let exact = x.exp();
            let fast = exp_approx(x);
            if exact == 0.0 || exact.is_infinite() {
                assert_eq!(fast, exact, "x = {x}");
                return;
            }
            // Subnormal results are compared absolutely: within one of their spacing.
            if exact < f64::MIN_POSITIVE {
                assert!(
                    (fast - exact).abs() <= f64::from_bits(1),
                    "x = {x}: {fast} against {exact}"
                );
                return;
            }
            let error = ((fast - exact) / exact).abs();
            assert!(
                error <= EXP_RELATIVE_ERROR,
                "x = {x}: relative error {error:e}"
            );
            worst = worst.max(error);
        };
        for _ in 0..2_000_000 {
            check(-745.0 + 1455.0 * uniform(&mut rng));
        }
        for _ in 0..1_000_000 {
            check(-2.0 + 4.0 * uniform(&mut rng));
        }
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            709.78,
            709.782_712_893_384,
            -708.3,
            -745.1,
            1e-300,
            -1e-300,
        ] {
            check(x);
        }
        assert_eq!(exp_approx(710.0), f64::INFINITY);
        assert_eq!(exp_approx(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp_approx(-746.0), 0.0);
        assert_eq!(exp_approx(f64::NEG_INFINITY), 0.0);
        assert!(exp_approx(f64::NAN).is_nan());
        assert!(worst > 0.0, "compared nothing");
    }

    #[test]
    fn sin_and_cos_errors_are_bounded_up_to_the_reduction_limit() {
        let mut rng = walk_rng(22, 0);
        for round in 0..3_000_000 {
            let scale = [1.0, 10.0, 1e3, TRIG_REDUCTION_LIMIT][round % 4];
            let x = scale * (2.0 * uniform(&mut rng) - 1.0);
            let (sin, cos) = (sin_approx(x), cos_approx(x));
            assert!(
                (sin - x.sin()).abs() <= TRIG_ABSOLUTE_ERROR,
                "sin {x}: {sin} against {}",
                x.sin()
            );
            assert!(
                (cos - x.cos()).abs() <= TRIG_ABSOLUTE_ERROR,
                "cos {x}: {cos} against {}",
                x.cos()
            );
        }
        // Near 0, sin keeps its relative accuracy.
        for x in [1e-300, 1e-10, -1e-5, 0.1] {
            assert!(((sin_approx(x) - x.sin()) / x.sin()).abs() <= 2.0 * f64::EPSILON);
        }
        // Past the limit, and for infinities and NaN, the standard library's values.
        let mut far = [2e5, -3e9, f64::INFINITY, f64::NAN, 0.5, 1.0];
        let expected: Vec<f64> = far.iter().map(|x| x.sin()).collect();
        trig_lanes(&mut far, false);
        for (got, want) in far.iter().zip(&expected) {
            assert!(
                got == want
                    || (got.is_nan() && want.is_nan())
                    || (got - want).abs() <= TRIG_ABSOLUTE_ERROR
            );
        }
    }

    #[test]
    fn ln_lanes_take_the_table_for_normal_arguments_and_the_library_for_the_rest() {
        let mut x = [
            0.5,
            2.0,
            0.0,
            -1.0,
            1e-310,
            f64::INFINITY,
            f64::NAN,
            1.0,
            1e300,
            3.0,
            7.0,
            0.1,
        ];
        let exact: Vec<f64> = x.iter().map(|x| x.ln()).collect();
        ln_lanes(&mut x);
        for (got, want) in x.iter().zip(&exact) {
            if want.is_nan() {
                assert!(got.is_nan());
            } else if want.is_infinite() || *want == 0.0 {
                assert_eq!(got, want);
            } else {
                assert!(
                    ((got - want) / want).abs() <= 4.0 * f64::EPSILON,
                    "{got} against {want}"
                );
            }
        }
    }

    /// exmex's value of `text` at `t`.
    fn exmex(text: &str, t: f64) -> f64 {
        use exmex::prelude::*;
        let expression =
            exmex::parse::<f64>(text).unwrap_or_else(|error| panic!("{text}: {error}"));
        expression.eval_relaxed(&[t]).unwrap_or(f64::NAN)
    }

    #[test]
    fn programs_agree_with_exmex_and_lanes_do_not_depend_on_each_other() {
        let texts = [
            "0.2 + 1.2*exp(-(((t - 2)/0.6)^2))",
            "1 + 0.8*sin(6*t)",
            "1 + 0.8 * cos(6 * t) - 0.1*t",
            "2^t",
            "(t - 1)^3 + 5",
            "sqrt(t + 1) * abs(t - 2)",
            "ln(t + 1) + 2*tanh(t)",
            "0.3 + .5*t^(-2)",
            "-t + 10",
            "PI * t",
            "exp(-t) * (1 + sin(t)^2)",
            // Four vectors deep: the deep stack's path.
            "t * (t + 1) * (t * (t - 1) + t^2 / (t + 3))",
        ];
        for text in texts {
            let program = Program::compile(text).unwrap_or_else(|| panic!("{text}: not compiled"));
            let ts = (1..=4096).map(|i| 4.0 * i as f64 / 4096.0);
            assert!(program.agrees_with(ts, |t| exmex(text, t)), "{text}");
            // Twelve lanes give each lane what one lane gives.
            let lanes: [f64; 12] = std::array::from_fn(|lane| 0.3 * lane as f64 + 0.01);
            let together = program.eval_lanes(&lanes);
            for (lane, t) in lanes.iter().enumerate() {
                assert_eq!(
                    together[lane].to_bits(),
                    program.eval_lanes(&[*t])[0].to_bits(),
                    "{text}"
                );
            }
        }
        let deep = Program::compile(texts[texts.len() - 1]).expect("compiled");
        assert!(deep.max_depth > SHALLOW + 1, "depth {}", deep.max_depth);
        // A lone constant left operand of a sum or a product runs after the right one, to the
        // bit the same (sums and products commute exactly): one vector deep, not four.
        let folded = Program::compile("1 + 0.8*sin(6*t)").expect("compiled");
        assert_eq!(folded.max_depth, 1);
        for (text, depth) in [
            ("2 - 3*t", 2),
            ("(1 + t)*(2 + t)", 2),
            ("2*3*t", 2),
            ("2^t", 2),
        ] {
            let program = Program::compile(text).unwrap_or_else(|| panic!("{text}"));
            assert_eq!(program.max_depth, depth, "{text}");
        }
        for k in 0..4096 {
            let t = 4.0 * k as f64 / 4096.0;
            let [value] = folded.eval_lanes(&[t]);
            assert_eq!(
                value.to_bits(),
                (1.0 + 0.8 * sin_approx(6.0 * t)).to_bits(),
                "t = {t}"
            );
        }
    }

    #[test]
    fn what_the_compiler_does_not_read_is_left_to_exmex() {
        for text in [
            "t + y", "sin t", "foo(t)", "t +", "(t", "1 + 2)", "t ** 2", "",
        ] {
            assert!(Program::compile(text).is_none(), "{text}");
        }
        // Deep nesting, of parentheses or of signs, is refused at once, not recursed into.
        let deep = format!("{}t{}", "(".repeat(20_000), ")".repeat(20_000));
        assert!(Program::compile(&deep).is_none());
        assert!(Program::compile(&format!("{}t", "-".repeat(20_000))).is_none());
        // So is a program whose operand stack would be deeper than the evaluator's.
        let shallow = (0..12).fold("t".to_owned(), |text, k| format!("({text})*t + {k}"));
        assert!(Program::compile(&shallow).is_some(), "{shallow}");
        let deep_stack = (0..12).fold("t".to_owned(), |text, k| format!("(t*{k} + {text})"));
        assert!(Program::compile(&deep_stack).is_none(), "{deep_stack}");
        // A program that disagrees with its reference is not kept by the caller.
        let program = Program::compile("t").expect("compiles");
        assert!(!program.agrees_with([1.0, 2.0].into_iter(), |t| t + 1e-6));
        assert!(program.agrees_with([1.0, 2.0].into_iter(), |t| t));
    }
}
