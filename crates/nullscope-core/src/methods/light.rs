#![forbid(unsafe_code)]
//! Estimators of the radiance singly scattered from a point light beside the ray,
//! `L_ss = ∫_0^L T μs f` (docs/theory.md §7): the distance pdf as a degree of freedom.
//!
//! - free-path sampling (delta and weighted delta tracking), scoring `w (μs/μt) f` at the real
//!   collision;
//! - equiangular sampling, with `T(y)` by ratio tracking;
//! - the weighted-tracking form of the course, `T_μ̄(x, y)/p(y)` times the collision weights, with
//!   the distance pdf `p` the majorant's, equiangular or drawn;
//! - one-sample MIS of free-path and equiangular sampling.

use std::ops::ControlFlow;

use super::delta::delta_walk;
use super::info::MethodInfo;
use super::result::WalkResult;
use super::setup::Setup;
use super::tracker::{Prepare, Tracker, common_check};
use super::weighted_delta::weighted_delta_walk;
use crate::describe::{EventSpec, NULL, OptionKind, OptionSpec, WEIGHTED};
use crate::error::MethodError;
use crate::light::{Equiangular as EquiangularPdf, Light};
use crate::majorant::PiecewiseConstant;
use crate::medium::Medium;
use crate::trace::{Event, EventKind, Recorder};
use crate::walker::{WalkEnd, WalkRng, uniform, unit_exponential, walk_majorant};

/// The distance at which a walk scores the light.
const LIGHT_SAMPLE: EventSpec = EventSpec::new(
    EventKind::LightSample,
    "y: scored toward the light",
    "the light's contribution scored at y",
);

/// The events of free-path sampling toward the light: null collisions, then the score at the
/// real collision.
const FREE_PATH_LIGHT_EVENTS: &[EventSpec] = &[NULL, LIGHT_SAMPLE];

/// The events of an estimator that draws `y` and estimates `T(y)` by ratio tracking.
const RATIO_LIGHT_EVENTS: &[EventSpec] = &[WEIGHTED, LIGHT_SAMPLE];

/// The checks of every light method: a light, a grey medium, then the common checks.
fn light_check(info: &MethodInfo, setup: &Setup) -> Result<Vec<String>, MethodError> {
    if setup.light.is_none() {
        return Err(MethodError::NotApplicable {
            method: info.name,
            requirement:
                "needs a point light in the scene: \"light\": {\"at\": t_l, \"distance\": \
                          D} (the preset point-light has one)"
                    .into(),
        });
    }
    if setup.is_chromatic() {
        return Err(MethodError::NotApplicable {
            method: info.name,
            requirement: "estimates single scattering in a grey medium, and this scene is \
                          chromatic (docs/theory.md §7 gives the per-channel form)"
                .into(),
        });
    }
    let mut warnings = common_check(info, setup)?;
    if setup.medium.albedo() == &crate::medium::Albedo::Constant(0.0) {
        warnings.push("the albedo is 0: nothing scatters, so L_ss = 0".into());
    }
    Ok(warnings)
}

/// The light of a checked setup.
#[inline(always)]
fn light_of(setup: &Setup) -> Option<&Light> {
    setup.light.as_ref()
}

/// `μs(t)` from `μt(t)`.
#[inline(always)]
fn sigma_s(medium: &Medium, t: f64, sigma_t: f64) -> f64 {
    medium.scattering_probability(t, sigma_t) * sigma_t
}

/// The last event of a light walk: the score at `y`.
#[inline(always)]
fn record_score<R: Recorder>(
    recorder: &mut R,
    y: f64,
    lookups: u32,
    sigma_t: f64,
    sigma_maj: f64,
    weight: f64,
    score: f64,
) {
    if R::ENABLED {
        recorder.record(
            Event::new(EventKind::LightSample, y, lookups)
                .looked_up(sigma_t, sigma_maj)
                .weighted(weight, score),
        );
    }
}

/// A walk that scored nothing (escape, or no light).
#[inline(always)]
fn no_score(tentative: u32, lookups: u32, capped: bool) -> WalkResult {
    WalkResult {
        estimate: 0.0,
        sample: None,
        tentative,
        lookups,
        capped,
    }
}

/// Free-path sampling by delta tracking: score `(μs/μt) f` at the real collision.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightDelta;

impl super::tracker::Stateless for LightDelta {}

impl Tracker for LightDelta {
    const INFO: MethodInfo = MethodInfo::light(
        "light-delta",
        "single scattering by free-path sampling: delta tracking, scoring (μs/μt)·f at the real \
         collision (needs a bounding majorant)",
    )
    .needing_bound()
    .on_majorant()
    .with_events(FREE_PATH_LIGHT_EVENTS);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        free_path_toward(setup, rng, recorder, |_, _| 1.0)
    }
}

/// Free-path sampling by weighted delta tracking: score `w (μs/μt) f` at the real collision.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightWeightedDelta;

impl super::tracker::Stateless for LightWeightedDelta {}

impl Tracker for LightWeightedDelta {
    const INFO: MethodInfo = MethodInfo::light(
        "light-weighted-delta",
        "single scattering by weighted delta tracking: score w·(μs/μt)·f at the real collision; \
         unbiased under any positive majorant",
    )
    .on_majorant()
    .with_weights()
    .with_events(FREE_PATH_LIGHT_EVENTS);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let walk = weighted_delta_walk(setup, rng, recorder);
        let capped = walk.end == WalkEnd::Capped;
        let (Some(collision), Some(light)) = (walk.collision, light_of(setup)) else {
            return no_score(walk.tentative, walk.lookups, capped);
        };
        let t = collision.t;
        let score = walk.weight
            * setup.medium.scattering_probability(t, collision.sigma_t)
            * light.radiance_factor(t);
        record_score(
            recorder,
            t,
            walk.lookups,
            collision.sigma_t,
            collision.sigma_maj,
            walk.weight,
            score,
        );
        WalkResult {
            estimate: score,
            sample: None,
            tentative: walk.tentative,
            lookups: walk.lookups,
            capped,
        }
    }
}

/// Ratio tracking of `T(y)` over `[0, y)`: the estimate, tentative collisions, lookups and how
/// the walk ended. Each tentative collision is recorded with the running estimate.
#[inline(always)]
fn ratio_to<R: Recorder>(
    setup: &Setup,
    y: f64,
    rng: &mut WalkRng,
    recorder: &mut R,
) -> (f64, u32, u32, WalkEnd) {
    let medium = &setup.medium;
    let mut estimate = 1.0;
    let mut lookups: u32 = 0;
    let (end, tentative) = walk_majorant(
        &setup.majorant,
        0.0,
        y,
        rng,
        setup.cap,
        |tentative: crate::walker::Tentative, _: &mut WalkRng| {
            let sigma_t = medium.sigma_t(tentative.t);
            lookups += 1;
            estimate *= 1.0 - sigma_t * tentative.inv_sigma_maj;
            if R::ENABLED {
                recorder.record(
                    Event::new(EventKind::Null, tentative.t, lookups)
                        .looked_up(sigma_t, tentative.sigma_maj)
                        .weighted(estimate, 0.0),
                );
            }
            ControlFlow::Continue(())
        },
    );
    (estimate, tentative, lookups, end)
}

/// Free-path sampling toward the light: delta tracking to the real collision at `y`, scoring
/// `factor(y, μt(y)) · (μs/μt)(y) · f(y)`; an escape scores 0.
#[inline(always)]
fn free_path_toward<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
    factor: impl FnOnce(f64, f64) -> f64,
) -> WalkResult {
    let outcome = delta_walk(
        &setup.medium,
        &setup.majorant,
        setup.medium.length(),
        setup.cap,
        None,
        rng,
        recorder,
    );
    let (Some(collision), Some(light)) = (outcome.collision, light_of(setup)) else {
        return no_score(outcome.tentative, outcome.lookups, outcome.capped);
    };
    let y = collision.t;
    let weight = factor(y, collision.sigma_t);
    let score = weight
        * setup.medium.scattering_probability(y, collision.sigma_t)
        * light.radiance_factor(y);
    record_score(
        recorder,
        y,
        outcome.lookups,
        collision.sigma_t,
        collision.sigma_maj,
        weight,
        score,
    );
    WalkResult {
        estimate: score,
        sample: None,
        tentative: outcome.tentative,
        lookups: outcome.lookups,
        capped: outcome.capped,
    }
}

/// Equiangular sampling toward the light: `y` from the equiangular pdf `p` on `[0, L]`, `T(y)`
/// by ratio tracking, scoring `T̂(y) · factor(y, μt(y), p(y)) · μs(y) · f(y)`.
#[inline(always)]
fn equiangular_toward<R: Recorder>(
    setup: &Setup,
    rng: &mut WalkRng,
    recorder: &mut R,
    factor: impl FnOnce(f64, f64, f64) -> f64,
) -> WalkResult {
    let Some(light) = light_of(setup) else {
        return no_score(0, 0, false);
    };
    let pdf = light.equiangular(0.0, setup.medium.length());
    let y = pdf.sample(uniform(rng));
    let (transmittance, tentative, lookups, end) = ratio_to(setup, y, rng, recorder);
    let sigma_t = setup.medium.sigma_t(y);
    let lookups = lookups + 1;
    let weight = transmittance * factor(y, sigma_t, pdf.pdf(y));
    let score = weight * sigma_s(&setup.medium, y, sigma_t) * light.radiance_factor(y);
    record_score(
        recorder,
        y,
        lookups,
        sigma_t,
        setup.majorant.eval(y),
        weight,
        score,
    );
    WalkResult {
        estimate: score,
        sample: None,
        tentative,
        lookups,
        capped: end == WalkEnd::Capped,
    }
}

/// Equiangular sampling (Kulla and Fajardo 2012): `y` from `p(y) ∝ 1/(D² + (y − t_l)²)`, `T(y)`
/// by ratio tracking, score `T̂(y) μs(y) f(y) / p(y)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Equiangular;

impl super::tracker::Stateless for Equiangular {}

impl Tracker for Equiangular {
    const INFO: MethodInfo = MethodInfo::light(
        "equiangular",
        "single scattering by equiangular sampling: y with p(y) proportional to 1/d², T(y) by ratio \
         tracking, score T_est(y)·μs(y)·f(y)/p(y)",
    )
    .on_majorant()
    .with_weights()
    .with_events(RATIO_LIGHT_EVENTS)
    .with_weight_rule("T_est × (1 − μt/μ̄) with μ̄");

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        equiangular_toward(setup, rng, recorder, |_, _, pdf| 1.0 / pdf)
    }
}

/// The distance pdf of [`LightTracking`].
pub const PDF: OptionSpec = OptionSpec {
    key: "pdf",
    label: "distance pdf p(y)",
    help: "the pdf of the distance y scored toward the light: majorant (μ̄ T_μ̄, the step's own \
           tentative collision), equiangular (proportional to 1/d² toward the light) or drawn (the \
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
        let length = setup.medium.length();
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
        let medium = &setup.medium;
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
        let medium = &setup.medium;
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
    let medium = &setup.medium;
    let drawn = &light.drawn;
    let samples = crate::majorant::samples_per_cell(drawn.values().len(), 256);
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

/// The MIS heuristic of [`LightMis`].
pub const HEURISTIC: OptionSpec = OptionSpec {
    key: "heuristic",
    label: "MIS heuristic",
    help: "how light-mis weighs its two techniques: balance (p_k / Σp) or power (p_k² / Σp²)",
    kind: OptionKind::Choice {
        default: 0,
        choices: &["balance", "power"],
    },
};

/// One-sample MIS of free-path (delta tracking) and equiangular sampling.
#[derive(Clone, Copy, Debug)]
pub struct LightMis {
    power: bool,
}

impl Prepare for LightMis {
    fn prepare(setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self {
            power: HEURISTIC.choice_name(setup.setting(&HEURISTIC)) == Some("power"),
        })
    }
}

impl LightMis {
    /// The weight of the technique of density `mine` against the other's `other`.
    #[inline(always)]
    fn weight(&self, mine: f64, other: f64) -> f64 {
        let (mine, other) = if self.power {
            (mine * mine, other * other)
        } else {
            (mine, other)
        };
        if mine + other > 0.0 {
            mine / (mine + other)
        } else {
            0.0
        }
    }
}

impl Tracker for LightMis {
    const INFO: MethodInfo = MethodInfo::light(
        "light-mis",
        "single scattering by one-sample MIS: free path or equiangular, each with probability ½, \
         weighted by the balance (or power) heuristic of their densities (needs a bounding \
         majorant)",
    )
    .needing_bound()
    .on_majorant()
    .with_weights()
    .with_events(&[WEIGHTED, LIGHT_SAMPLE])
    .with_options(&[HEURISTIC]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        light_check(&Self::INFO, setup)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let Some(light) = light_of(setup) else {
            return no_score(0, 0, false);
        };
        let medium = &setup.medium;
        let equiangular = light.equiangular(0.0, medium.length());
        // The free-path density μt T at y, exact in one dimension (a renderer would estimate it).
        let free_path_pdf = |y: f64, sigma_t: f64| sigma_t * (-medium.optical_depth_to(y)).exp();
        // Each technique is picked with probability ½: its weight is 2 × its MIS weight.
        if uniform(rng) < 0.5 {
            free_path_toward(setup, rng, recorder, |y, sigma_t| {
                2.0 * self.weight(free_path_pdf(y, sigma_t), equiangular.pdf(y))
            })
        } else {
            equiangular_toward(setup, rng, recorder, |y, sigma_t, pdf| {
                2.0 * self.weight(pdf, free_path_pdf(y, sigma_t)) / pdf
            })
        }
    }
}
