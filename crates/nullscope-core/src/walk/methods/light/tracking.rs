#![forbid(unsafe_code)]
//! The course's weighted tracking of `L_ss` with the distance pdf as a degree of freedom.

use super::common::*;
use crate::error::MethodError;
use crate::media::light::{Equiangular as EquiangularPdf, Light};
use crate::media::majorant::PiecewiseConstant;
use crate::walk::describe::{EventSpec, OptionKind, OptionSpec};
use crate::walk::methods::info::MethodInfo;
use crate::walk::methods::result::WalkResult;
use crate::walk::methods::setup::Setup;
use crate::walk::methods::tracker::{Prepare, Tracker};
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkRng, uniform, unit_exponential};

/// The distance pdf of [`LightTracking`].
pub const PDF: OptionSpec = OptionSpec {
    key: "pdf",
    label: "distance pdf p(y)",
    help: "the pdf of the distance y scored toward the light: majorant (μ̄ T_μ̄, the step's own \
           tentative collision), equiangular (proportional to 1/r² toward the light) or drawn (the \
           scene's light.pdf, uniform by default)",
    kind: OptionKind::Choice {
        default: 1,
        choices: &["majorant", "equiangular", "drawn"],
    },
};

/// How [`LightTracking`] steps from one vertex to the next.
pub const STEPS: OptionSpec = OptionSpec {
    key: "steps",
    label: "steps between vertices",
    help: "majorant: every step is the majorant's free path, and each vertex scores one y from \
           p(y) toward the light (finite variance); pdf: every step's distance is drawn from p(y), \
           the course's one-sample form, whose weight T_μ̄/p grows at each null collision far \
           from the light: its variance is huge or infinite for any p but the majorant's \
           (docs/theory.md §7.3)",
    kind: OptionKind::Choice {
        default: 0,
        choices: &["majorant", "pdf"],
    },
};

/// Which pdf [`LightTracking`] draws its distances toward the light from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DistancePdf {
    Majorant,
    Equiangular,
    Drawn,
}

/// The weighted-tracking form of the course, `L(x) = ∫_x^L T_μ̄(x, y) [μs f + μn L(y)](y) dy`,
/// with the distance pdf `p` as a degree of freedom. Under `--steps majorant` (the default) the
/// two terms are sampled apart: at each vertex `x` (the start and each null collision) one `y`
/// from `p` on `[x, L]` scores `w T_μ̄(x, y) μs f / p`, and the walk steps by the majorant's free
/// path to its next vertex (a null with probability `|μn|/(|μt| + |μn|)`). Under `--steps pdf`,
/// every step's `y` comes from `p`: weight `× T_μ̄(x, y)/p(y)`, then scatter (score `μs f/P_s`,
/// stop) or null (`× μn/P_n`, go on), with `P_s = |μs|/(|μs| + |μn|)`.
#[derive(Clone, Copy, Debug)]
pub struct LightTracking {
    pdf: DistancePdf,
    every_step_from_pdf: bool,
}

impl Prepare for LightTracking {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        let pdf = match PDF.choice_name(setup.setting(&PDF)) {
            Some("majorant") => DistancePdf::Majorant,
            Some("drawn") => DistancePdf::Drawn,
            _ => DistancePdf::Equiangular,
        };
        let every_step_from_pdf = STEPS.choice_name(setup.setting(&STEPS)) == Some("pdf");
        Ok(Self {
            pdf,
            every_step_from_pdf,
        })
    }
}

/// `exp(−∫_x^y μ̄)`.
#[inline(always)]
fn majorant_transmittance(majorant: &PiecewiseConstant, x: f64, y: f64) -> f64 {
    (-(majorant.integral_to(y) - majorant.integral_to(x))).exp()
}

impl LightTracking {
    /// A distance `y` in `[x, L]` from the equiangular or the drawn pdf restricted there, with its
    /// density; `None` where the pdf has no mass there.
    #[inline(always)]
    fn toward_light(&self, light: &Light, x: f64, length: f64, u: f64) -> Option<(f64, f64)> {
        if self.pdf == DistancePdf::Equiangular {
            if x >= length {
                return None;
            }
            let pdf: EquiangularPdf = light.equiangular(x, length);
            let y = pdf.sample(u);
            Some((y, pdf.pdf(y)))
        } else {
            light.sample_drawn(x, u)
        }
    }

    /// The next distance from `x` under `--steps pdf` and the factor `T_μ̄(x, y)/p(y)`; `None`
    /// when the walk leaves the ray. Equiangular and drawn steps leave with the majorant's
    /// probability `T_μ̄(x, L)` and otherwise land in `[x, L]` with `(1 − T_μ̄(x, L))` times their
    /// pdf restricted there: every walk ends, and a step never crowds toward `L` without end.
    #[inline(always)]
    fn step(&self, setup: &Setup, light: &Light, x: f64, rng: &mut WalkRng) -> Option<(f64, f64)> {
        let majorant = &setup.majorant;
        let length = setup.length();
        match self.pdf {
            DistancePdf::Majorant => majorant_step(majorant, length, x, rng),
            DistancePdf::Equiangular | DistancePdf::Drawn => {
                let leave = majorant_transmittance(majorant, x, length);
                if uniform(rng) < leave {
                    return None;
                }
                let (y, density) = self.toward_light(light, x, length, uniform(rng))?;
                let density = (1.0 - leave) * density;
                (density > 0.0).then(|| (y, majorant_transmittance(majorant, x, y) / density))
            }
        }
    }

    /// `--steps pdf`: the course's one-sample form, every step's distance from `p`.
    #[inline(always)]
    fn walk_every_step_from_pdf<R: Recorder>(
        &self,
        setup: &Setup,
        light: &Light,
        rng: &mut WalkRng,
        recorder: &mut R,
    ) -> WalkResult {
        let medium = setup.medium();
        let mut x = 0.0;
        let mut weight = 1.0;
        let mut steps: u32 = 0;
        loop {
            if steps >= setup.cap {
                return no_score(steps, steps, true);
            }
            let Some((y, factor)) = self.step(setup, light, x, rng) else {
                return no_score(steps, steps, false);
            };
            steps += 1;
            let sigma_t = medium.sigma_t(y);
            let sigma_maj = setup.majorant.eval(y);
            let sigma_s = sigma_s(medium, y, sigma_t);
            let sigma_n = sigma_maj - sigma_t;
            let total = sigma_s.abs() + sigma_n.abs();
            if total.is_nan() || total <= 0.0 {
                return no_score(steps, steps, false);
            }
            weight *= factor;
            if uniform(rng) * total < sigma_s.abs() {
                // P_s = |μs|/total: the score is w μs f / P_s.
                let weight = weight * total.copysign(sigma_s);
                let score = weight * light.radiance_factor(y);
                record_score(recorder, y, steps, sigma_t, sigma_maj, weight, score);
                return WalkResult {
                    estimate: score,
                    sample: None,
                    tentative: steps,
                    lookups: steps,
                    capped: false,
                };
            }
            weight *= total.copysign(sigma_n);
            if R::ENABLED {
                recorder.record(
                    Event::new(EventKind::Null, y, steps)
                        .looked_up(sigma_t, sigma_maj)
                        .weighted(weight, 0.0),
                );
            }
            x = y;
        }
    }

    /// `--steps majorant`: majorant steps, and at each vertex one distance toward the light.
    #[inline(always)]
    fn walk_majorant_steps<R: Recorder>(
        &self,
        setup: &Setup,
        light: &Light,
        rng: &mut WalkRng,
        recorder: &mut R,
    ) -> WalkResult {
        let medium = setup.medium();
        let majorant = &setup.majorant;
        let length = medium.length();
        let mut x = 0.0;
        let mut weight = 1.0;
        let mut score = 0.0;
        let mut tentative: u32 = 0;
        let mut lookups: u32 = 0;
        let result = |score, tentative, lookups, capped| WalkResult {
            estimate: score,
            sample: None,
            tentative,
            lookups,
            capped,
        };
        loop {
            // The cap counts tentative collisions, as every method's does.
            if tentative >= setup.cap {
                return result(score, tentative, lookups, true);
            }
            // The scattering term ∫_x^L T_μ̄(x, y) μs f dy, by one y from p on [x, L].
            if self.pdf != DistancePdf::Majorant
                && let Some((y, density)) = self.toward_light(light, x, length, uniform(rng))
                && density > 0.0
            {
                let sigma_t = medium.sigma_t(y);
                lookups += 1;
                let factor = weight * majorant_transmittance(majorant, x, y) / density;
                let added = factor * sigma_s(medium, y, sigma_t) * light.radiance_factor(y);
                score += added;
                record_score(
                    recorder,
                    y,
                    lookups,
                    sigma_t,
                    majorant.eval(y),
                    factor,
                    score,
                );
            }
            // The null term ∫_x^L T_μ̄(x, y) μn L(y) dy, by the majorant's free path.
            let Some((y, inv_sigma_maj)) = majorant_step(majorant, length, x, rng) else {
                return result(score, tentative, lookups, false);
            };
            tentative += 1;
            lookups += 1;
            let sigma_t = medium.sigma_t(y);
            let sigma_maj = 1.0 / inv_sigma_maj;
            if self.pdf == DistancePdf::Majorant {
                // p is the majorant's own μ̄ T_μ̄: the step scores the scattering term too.
                let factor = weight * inv_sigma_maj;
                score += factor * sigma_s(medium, y, sigma_t) * light.radiance_factor(y);
                record_score(recorder, y, lookups, sigma_t, sigma_maj, factor, score);
            }
            let sigma_n = sigma_maj - sigma_t;
            let total = sigma_t.abs() + sigma_n.abs();
            // A real collision (with probability |μt|/total) ends the walk: its scattering
            // was scored at the vertex before it.
            if total.is_nan() || total <= 0.0 || uniform(rng) * total >= sigma_n.abs() {
                return result(score, tentative, lookups, false);
            }
            weight *= total.copysign(sigma_n) * inv_sigma_maj;
            if R::ENABLED {
                recorder.record(
                    Event::new(EventKind::Null, y, lookups)
                        .looked_up(sigma_t, sigma_maj)
                        .weighted(weight, score),
                );
            }
            x = y;
        }
    }
}

/// The majorant's free path from `x`: the next tentative collision and `1/μ̄` there, `None` past
/// `L`.
#[inline(always)]
fn majorant_step(
    majorant: &PiecewiseConstant,
    length: f64,
    x: f64,
    rng: &mut WalkRng,
) -> Option<(f64, f64)> {
    // The cell the inversion landed in, whose value is not 0 (on a rounded edge beside an
    // empty cell, `eval` could give the empty one's).
    let (y, segment) =
        majorant.invert_integral_in(majorant.integral_to(x) + unit_exponential(rng))?;
    let sigma_maj = majorant.values()[segment];
    (sigma_maj > 0.0 && y <= length).then(|| (y, 1.0 / sigma_maj))
}

impl Tracker for LightTracking {
    const INFO: MethodInfo = MethodInfo::light(
        "light-tracking",
        "single scattering by the course's weighted tracking, the distance pdf p (--pdf) as a \
         degree of freedom: majorant steps, each vertex scoring w·T_μ̄(x, y)·μs·f/p(y) at a y \
         from p; --steps pdf draws every step from p (heavy-tailed)",
    )
    .titled("light tracking")
    .on_majorant()
    .with_weights()
    .with_events(&[
        EventSpec::new(
            EventKind::Null,
            "null collision",
            "null collision: the walk goes on from here, its weight × μn/(μ̄ P_n) (majorant \
             steps) or × μn/P_n (--steps pdf)",
        ),
        LIGHT_SAMPLE,
    ])
    .with_options(&[PDF, STEPS]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        let mut warnings = light_check(&Self::INFO, setup)?;
        if self.pdf == DistancePdf::Drawn
            && let Some(light) = light_of(setup)
        {
            warnings.extend(drawn_pdf_gaps(setup, light));
        }
        if self.every_step_from_pdf && self.pdf != DistancePdf::Majorant {
            warnings.push(
                "--steps pdf draws every step from p, and a null collision far from the light \
                 multiplies the weight by T_μ̄/p: the variance is huge or infinite (docs/theory.md \
                 §7.3); --steps majorant is the same estimate with a finite variance"
                    .into(),
            );
        }
        Ok(warnings)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let Some(light) = light_of(setup) else {
            return no_score(0, 0, false);
        };
        if self.every_step_from_pdf {
            self.walk_every_step_from_pdf(setup, light, rng, recorder)
        } else {
            self.walk_majorant_steps(setup, light, rng, recorder)
        }
    }
}

/// Warnings where the drawn pdf is zero on a cell in which the integrand `T μs f` is not: those
/// cells are never sampled, and the estimate misses their share of `L_ss`.
fn drawn_pdf_gaps(setup: &Setup, light: &Light) -> Option<String> {
    let medium = setup.medium();
    let drawn = &light.drawn;
    let samples = crate::media::majorant::samples_per_cell(drawn.values().len(), 256);
    let gaps: Vec<String> = drawn
        .edges()
        .windows(2)
        .zip(drawn.values())
        .filter(|&(pair, &value)| {
            value == 0.0 && {
                let middle = 0.5 * (pair[0] + pair[1]);
                let sigma_t = medium.max_on_sampled(pair[0], pair[1], samples).0;
                sigma_t > 0.0 && medium.scattering_probability(middle, sigma_t) > 0.0
            }
        })
        .map(|(pair, _)| format!("[{:.3}, {:.3}]", pair[0], pair[1]))
        .collect();
    (!gaps.is_empty()).then(|| {
        let shown: Vec<&str> = gaps.iter().take(4).map(String::as_str).collect();
        format!(
            "the drawn pdf is 0 on {}{} where the integrand T·μs·f is not: light-tracking is \
             biased low there (it never samples those distances)",
            shown.join(", "),
            if gaps.len() > 4 { " and more" } else { "" }
        )
    })
}
