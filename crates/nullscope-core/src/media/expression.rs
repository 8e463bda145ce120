#![forbid(unsafe_code)]
//! Extinction given as an expression in `t`, parsed by the `exmex` crate.

use exmex::prelude::*;

use crate::error::SceneError;
use crate::numerics::quadrature::{MAX_RULES, integrate_within};

/// Number of sample points used to check an expression for NaN and negative values, and to find
/// its maximum per majorant cell.
pub const CHECK_SAMPLES: usize = 4096;

/// Number of pieces in the table of cumulative optical depth.
const DEPTH_TABLE_PIECES: usize = 256;

/// The most 15-point rules one [`ExpressionProfile::optical_depth_to`] may take, within one
/// table piece: the exact references integrate `T(t)` over `t`, so this bounds their work on any
/// expression (a smooth one needs one or two).
const OPTICAL_DEPTH_RULES: usize = 32;

/// The most 15-point rules the whole table of optical depth may take (about half a million
/// evaluations, a fraction of a second): a smooth expression needs one or two per piece.
const DEPTH_TABLE_RULES: usize = 32_768;

/// The largest relative error estimate of `τ(0, L)` accepted: past it the exact references would
/// not be exact, and the expression is refused.
const DEPTH_RELATIVE_ERROR: f64 = 1e-6;

/// The absolute error asked of the quadrature, per unit of optical depth scale, per table piece.
pub const QUADRATURE_TOLERANCE: f64 = 1e-12;

/// Refuses the two spellings whose meaning in `exmex` differs from the usual one in mathematics:
/// a unary minus before a power, `-x^2` (exmex reads `(-x)^2`), and a chain of powers, `a^b^c`
/// (exmex reads `(a^b)^c`). This is a lexical scan for those two patterns, not a parser; the
/// expression itself is parsed by `exmex`.
pub fn check_power_precedence(text: &str) -> Result<(), ExpressionError> {
    let chars: Vec<char> = text.chars().collect();
    let skip_spaces = |mut i: usize| {
        while i < chars.len() && chars[i].is_whitespace() {
            i += 1;
        }
        i
    };
    // The index just past the operand that starts at `i` (a number, a name, a call or a group).
    let operand_end = |i: usize| -> Option<usize> {
        let mut j = skip_spaces(i);
        if j >= chars.len() {
            return None;
        }
        if chars[j].is_ascii_digit() || chars[j] == '.' {
            while j < chars.len() && (chars[j].is_ascii_alphanumeric() || chars[j] == '.') {
                // An exponent sign, as in 1e-3, belongs to the number.
                if (chars[j] == 'e' || chars[j] == 'E')
                    && j + 1 < chars.len()
                    && (chars[j + 1] == '-' || chars[j + 1] == '+')
                {
                    j += 1;
                }
                j += 1;
            }
        } else if chars[j].is_alphabetic() || chars[j] == '_' {
            while j < chars.len() && (chars[j].is_alphanumeric() || chars[j] == '_') {
                j += 1;
            }
        }
        let k = skip_spaces(j);
        if k < chars.len() && chars[k] == '(' {
            let mut depth = 0usize;
            let mut m = k;
            while m < chars.len() {
                match chars[m] {
                    '(' => depth += 1,
                    ')' => {
                        depth -= 1;
                        if depth == 0 {
                            return Some(m + 1);
                        }
                    }
                    _ => {}
                }
                m += 1;
            }
            return None;
        }
        (j > i).then_some(j)
    };
    let mut previous: Option<char> = None;
    for (i, &c) in chars.iter().enumerate() {
        if c.is_whitespace() {
            continue;
        }
        let unary_position = matches!(
            previous,
            None | Some('(' | ',' | '+' | '-' | '*' | '/' | '^')
        );
        if c == '-'
            && unary_position
            && let Some(end) = operand_end(i + 1)
        {
            let next = skip_spaces(end);
            if next < chars.len() && chars[next] == '^' {
                let operand: String = chars[i..end].iter().collect();
                return Err(ExpressionError::MinusBeforePower { operand });
            }
        }
        if c == '^'
            && let Some(end) = operand_end(i + 1)
        {
            let next = skip_spaces(end);
            if next < chars.len() && chars[next] == '^' {
                return Err(ExpressionError::PowerChain);
            }
        }
        previous = Some(c);
    }
    Ok(())
}

/// An extinction component `μ(t) = f(t)`, with `f` an expression such as `1 + 0.8*sin(6*t)`.
///
/// The constants `PI` and `E` and the functions of `exmex` (`sin`, `cos`, `exp`, `sqrt`, `abs`,
/// `ln`, `log10`, `min`, `max`, `^`, …) are available. A unary minus before a power, `-x^2`, and a
/// chain of powers, `a^b^c`, are refused as ambiguous (see [`check_power_precedence`]).
#[derive(Clone, Debug)]
pub struct ExpressionProfile {
    text: String,
    expression: FlatEx<f64>,
    length: f64,
    /// `depth_table[i] = τ(0, i · L / DEPTH_TABLE_PIECES)`.
    depth_table: Vec<f64>,
    /// The estimated absolute error of `depth_table`'s last entry.
    depth_error: f64,
    /// The expression compiled for lane vectors, where it compiles and agrees with exmex at
    /// every check sample ([`crate::numerics::program`]).
    program: Option<crate::numerics::program::Program>,
}

/// The deepest nesting of parentheses an expression may have.
pub const MAX_NESTING: usize = 256;

/// The longest expression, in bytes.
pub const MAX_EXPRESSION_BYTES: usize = 10_000;

/// Why the text of an expression is refused before it is parsed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ExpressionError {
    /// Longer than [`MAX_EXPRESSION_BYTES`].
    #[error(
        "the expression is {bytes} characters long; at most {MAX_EXPRESSION_BYTES} are allowed"
    )]
    TooLong {
        /// Its length in bytes.
        bytes: usize,
    },
    /// Parentheses nested deeper than [`MAX_NESTING`].
    #[error("parentheses are nested {deepest} deep; at most {MAX_NESTING} are allowed")]
    TooDeep {
        /// The deepest nesting.
        deepest: usize,
    },
    /// A unary minus before a power, `-x^2`.
    #[error(
        "`{operand}^…` is ambiguous: write `-({}^…)` for minus a power, or `({operand})^…` for a \
         power of a negative",
        operand.trim_start_matches('-').trim()
    )]
    MinusBeforePower {
        /// The operand with its minus, as written.
        operand: String,
    },
    /// A chain of powers, `a^b^c`.
    #[error("`a^b^c` is ambiguous: write `a^(b^c)` or `(a^b)^c`")]
    PowerChain,
}

/// Refuses an expression nested deeper than [`MAX_NESTING`], or longer than 10 000 characters:
/// a parser or evaluator that recurses on it could overflow the stack, and no profile needs it.
fn check_depth(text: &str) -> Result<(), ExpressionError> {
    if text.len() > MAX_EXPRESSION_BYTES {
        return Err(ExpressionError::TooLong { bytes: text.len() });
    }
    let mut depth: usize = 0;
    let mut deepest = 0;
    for c in text.chars() {
        match c {
            '(' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            ')' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    if deepest > MAX_NESTING {
        return Err(ExpressionError::TooDeep { deepest });
    }
    Ok(())
}

impl ExpressionProfile {
    /// Parses `text` and checks it on `[0, length]`: it must use no variable but `t`, and it must
    /// be finite and non-negative at every check point. `field` names it in errors.
    pub fn new(text: &str, length: f64, field: &str) -> Result<Self, SceneError> {
        check_depth(text).map_err(|error| SceneError::invalid(field, error.to_string()))?;
        check_power_precedence(text)
            .map_err(|error| SceneError::invalid(field, error.to_string()))?;
        let expression = exmex::parse::<f64>(text).map_err(|error| {
            SceneError::invalid(field, format!("`{text}` does not parse: {error}"))
        })?;
        if let Some(name) = expression.var_names().iter().find(|name| *name != "t") {
            return Err(SceneError::invalid(
                field,
                format!("`{text}` uses the variable `{name}`; the only variable is `t`"),
            ));
        }
        let mut profile = Self {
            text: text.to_owned(),
            expression,
            length,
            depth_table: Vec::new(),
            depth_error: 0.0,
            program: None,
        };
        for i in 0..=CHECK_SAMPLES {
            let t = length * (i as f64 / CHECK_SAMPLES as f64);
            let mu = profile.eval(t);
            if mu.is_nan() {
                return Err(SceneError::invalid(
                    field,
                    format!("`{text}` yields NaN at t = {t:.4}"),
                ));
            }
            if mu.is_infinite() {
                return Err(SceneError::invalid(
                    field,
                    format!("`{text}` is infinite at t = {t:.4}"),
                ));
            }
            if mu < 0.0 {
                return Err(SceneError::invalid(
                    field,
                    format!("`{text}` is negative ({mu:.4}) at t = {t:.4}; extinction must be ≥ 0"),
                ));
            }
        }
        profile.program = crate::numerics::program::Program::compile(text).filter(|program| {
            let samples = (0..=CHECK_SAMPLES).map(|i| length * (i as f64 / CHECK_SAMPLES as f64));
            program.agrees_with(samples, |t| profile.eval(t))
        });
        profile.build_depth_table();
        let tau = profile.total_optical_depth();
        if !tau.is_finite() {
            return Err(SceneError::invalid(
                field,
                format!("`{text}` has an infinite optical depth on [0, {length}]"),
            ));
        }
        if profile.depth_error > DEPTH_RELATIVE_ERROR * tau.max(1.0) {
            return Err(SceneError::invalid(
                field,
                format!(
                    "`{text}` varies too fast to integrate on [0, {length}]: its optical depth \
                     {tau:.6e} is known only to ± {:.1e}; shorten the ray or smooth the expression",
                    profile.depth_error
                ),
            ));
        }
        Ok(profile)
    }

    fn build_depth_table(&mut self) {
        let piece = self.length / DEPTH_TABLE_PIECES as f64;
        let mut table = Vec::with_capacity(DEPTH_TABLE_PIECES + 1);
        let mut tau = 0.0;
        let mut error = 0.0;
        let mut rules = 0;
        table.push(0.0);
        for i in 0..DEPTH_TABLE_PIECES {
            let a = piece * i as f64;
            let b = if i + 1 == DEPTH_TABLE_PIECES {
                self.length
            } else {
                piece * (i + 1) as f64
            };
            // Each piece may take what the pieces before it left, up to an even share of the
            // table's budget and no more than MAX_RULES: an expression that oscillates
            // thousands of times per piece (sin(6t) on a ray of 1e10) costs a bounded time and
            // ends with a large error estimate instead of minutes of bisection.
            let left = DEPTH_TABLE_RULES.saturating_sub(rules);
            let max_rules = left.clamp(1, MAX_RULES);
            let q = integrate_within(|t| self.eval(t), a, b, QUADRATURE_TOLERANCE, max_rules);
            rules += q.rules;
            tau += q.value;
            error += q.error;
            table.push(tau);
        }
        self.depth_table = table;
        self.depth_error = error;
    }

    /// The text it was parsed from.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// `μ(t)`; NaN if the expression fails to evaluate.
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        self.expression.eval_relaxed(&[t]).unwrap_or(f64::NAN)
    }

    /// `μ` at every `t` of `ts`: through the compiled program where there is one (within a
    /// relative tolerance of a few ulps of [`ExpressionProfile::eval`], which its tests bound),
    /// else by `eval`.
    #[inline]
    pub fn eval_lanes<const N: usize>(&self, ts: &[f64; N]) -> [f64; N] {
        match &self.program {
            Some(program) => program.eval_lanes(ts),
            None => ts.map(|t| self.eval(t)),
        }
    }

    /// Whether it evaluates over lane vectors through a compiled program.
    pub fn is_compiled(&self) -> bool {
        self.program.is_some()
    }

    /// `τ(0, t)` by adaptive Gauss–Kronrod quadrature from the nearest table entry.
    pub fn optical_depth_to(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.length);
        let piece = self.length / DEPTH_TABLE_PIECES as f64;
        let index = ((t / piece) as usize).min(DEPTH_TABLE_PIECES - 1);
        let start = piece * index as f64;
        let rest = integrate_within(
            |s| self.eval(s),
            start,
            t,
            QUADRATURE_TOLERANCE,
            OPTICAL_DEPTH_RULES,
        );
        self.depth_table[index] + rest.value
    }

    /// `τ(0, L)`.
    pub fn total_optical_depth(&self) -> f64 {
        self.depth_table[DEPTH_TABLE_PIECES]
    }

    /// The quadrature's error estimate for `τ(0, L)`.
    pub fn optical_depth_error(&self) -> f64 {
        self.depth_error
    }

    /// The largest of `samples + 1` equally spaced values on `[a, b]`, and the largest change
    /// between neighbours (how much the function may rise between samples).
    pub fn sampled_max_on(&self, a: f64, b: f64, samples: usize) -> (f64, f64) {
        let mut max = f64::NEG_INFINITY;
        let mut largest_step: f64 = 0.0;
        let mut previous = self.eval(a);
        max = max.max(previous);
        for i in 1..=samples {
            let t = a + (b - a) * i as f64 / samples as f64;
            let mu = self.eval(t);
            max = max.max(mu);
            largest_step = largest_step.max((mu - previous).abs());
            previous = mu;
        }
        (max, largest_step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ambiguous_powers_are_refused_with_a_fix() {
        for text in [
            "-t^2",
            "exp(-((t - 2)/0.6)^2)",
            "1 + -2 ^ 2",
            "2^3^2",
            "-sin(t)^2",
        ] {
            assert!(check_power_precedence(text).is_err(), "{text}");
        }
        let message = check_power_precedence("exp(-((t-2)/0.6)^2)").unwrap_err();
        let message = message.to_string();
        assert!(message.contains("-(((t-2)/0.6)^…)"), "{message}");
        for text in [
            "-(t^2)",
            "(-t)^2",
            "1 - t^2",
            "t^-1",
            "2^(3^2)",
            "exp(-(((t - 2)/0.6)^2))",
            "1e-3*t^2",
            "-t",
            "1 + 0.8*sin(6*t)",
        ] {
            assert!(check_power_precedence(text).is_ok(), "{text}");
        }
    }

    #[test]
    fn parses_evaluates_and_integrates() {
        let profile = ExpressionProfile::new("1 + 0.8*sin(6*t)", 3.0, "e").unwrap();
        assert!((profile.eval(0.5) - (1.0 + 0.8 * 3.0_f64.sin())).abs() < 1e-15);
        let exact = 3.0 + 0.8 * (1.0 - 18.0_f64.cos()) / 6.0;
        assert!((profile.total_optical_depth() - exact).abs() < 1e-11);
        let partial = 1.3 + 0.8 * (1.0 - 7.8_f64.cos()) / 6.0;
        assert!((profile.optical_depth_to(1.3) - partial).abs() < 1e-11);
    }

    #[test]
    fn bad_expressions_name_the_problem() {
        let cases = [
            ("1 + ", "does not parse"),
            ("x + t", "uses the variable `x`"),
            ("sqrt(t - 1)", "yields NaN at t = 0.0000"),
            ("t - 1", "is negative"),
            ("1/t", "is infinite at t = 0.0000"),
        ];
        for (text, expected) in cases {
            let message = ExpressionProfile::new(text, 2.0, "extinction[0].expression")
                .unwrap_err()
                .to_string();
            assert!(
                message.starts_with("extinction[0].expression: "),
                "{message}"
            );
            assert!(message.contains(expected), "{text}: {message}");
        }
    }
}
