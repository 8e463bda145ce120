#![forbid(unsafe_code)]
//! Ratio tracking seen as a power series (docs/theory.md §8.1): draw the number of terms
//! `K ~ Poisson(τ̄)` first, then `K` independent points `x_j` with density `μ̄/τ̄`, and multiply
//! `T̂ = Π_{j≤K} (1 − μt(x_j)/μ̄(x_j))`.
//!
//! The points of a Poisson process of rate `μ̄`, given their number, are exactly such
//! independent points, so this is ratio tracking in distribution, under any majorant: the same
//! mean and the same variance `exp(−∫(2μt − μt²/μ̄)) − T²`. The tests hold it to that.

use super::info::MethodInfo;
use super::pseries_cumulative::point_on_majorant;
use super::ratio::check_whole_ray;
use super::result::{Expected, WalkResult};
use super::setup::Setup;
use super::tracker::{Stateless, Tracker};
use crate::error::MethodError;
use crate::walk::describe::{ESCAPE, EventSpec};
use crate::walk::exact::Reference;
use crate::walk::trace::{Event, EventKind, Recorder};
use crate::walk::walker::{WalkRng, uniform};

/// Transmittance as `Π (1 − μt/μ̄)` over a Poisson number of independent points.
#[derive(Clone, Copy, Debug, Default)]
pub struct PseriesRatio;

impl Stateless for PseriesRatio {}

/// The event of one of its points.
const POINT: EventSpec = EventSpec::new(
    EventKind::Evaluation,
    "point x_j, density μ̄/τ̄: μt read there",
    "point j of K ~ Poisson(τ̄), drawn with density μ̄/τ̄: the estimate × (1 − μt/μ̄) there",
);

impl Tracker for PseriesRatio {
    const INFO: MethodInfo = MethodInfo::transmittance(
        "pseries-ratio",
        "power-series ratio tracking: K ~ Poisson(τ̄) points x_j ~ μ̄, T ≈ Π(1 − μt/μ̄)",
    )
    .titled("power-series ratio tracking")
    .on_majorant()
    .with_weights()
    .starting(
        "The walk draws K ~ Poisson(τ̄) points from μ̄, τ̄ = ∫μ̄, reads μt at each and multiplies w \
         by 1 − μt/μ̄: ratio tracking's law, drawn as a series.",
    )
    .with_events(&[POINT, ESCAPE]);

    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        let warnings = check_whole_ray(&Self::INFO, setup, setup.majorant_depth)?;
        let representable = setup.majorant_depth <= super::pseries_cumulative::MAX_SERIES_DEPTH;
        if !representable {
            return Err(MethodError::NotApplicable {
                method: Self::INFO.name,
                requirement: format!(
                    "needs ∫μ̄ ≤ {} (it is {:.4e}): P(K = 0) = e^(−∫μ̄) leaves floating point",
                    super::pseries_cumulative::MAX_SERIES_DEPTH,
                    setup.majorant_depth
                ),
            });
        }
        Ok(warnings)
    }

    #[inline]
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        let length = setup.length();
        let majorant = &setup.majorant;
        let tau_bar = setup.majorant_depth;
        // K by inversion of the Poisson CMF, at most `cap`: one uniform, K products.
        let u = uniform(rng);
        let mut pmf = (-tau_bar).exp();
        let mut cmf = pmf;
        let mut count: u32 = 0;
        let mut capped = false;
        while u >= cmf {
            if count >= setup.cap {
                capped = true;
                break;
            }
            count += 1;
            pmf *= tau_bar / f64::from(count);
            // Rounding can leave the CMF just under 1 past the bulk: no term is left there.
            if pmf == 0.0 || cmf + pmf == cmf && f64::from(count) > tau_bar {
                break;
            }
            cmf += pmf;
        }
        let constant = majorant.is_constant().then(|| majorant.values()[0]);
        let mut estimate = 1.0;
        for j in 1..=count {
            let (x, sigma_maj) = point_on_majorant(majorant, constant, tau_bar, length, rng);
            let sigma_t = setup.medium().sigma_t(x);
            estimate *= 1.0 - sigma_t / sigma_maj;
            if R::ENABLED {
                recorder.record(
                    Event::new(EventKind::Evaluation, x, j)
                        .looked_up(sigma_t, sigma_maj)
                        .weighted(estimate, estimate),
                );
            }
        }
        if R::ENABLED {
            recorder
                .record(Event::new(EventKind::Escape, length, count).weighted(estimate, estimate));
        }
        WalkResult {
            estimate,
            sample: None,
            tentative: count,
            lookups: count,
            capped,
        }
    }

    fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
        let bounded_everywhere = setup.diagnostics.empty_cells.is_empty();
        Expected {
            tentative: Some(setup.majorant_depth),
            lookups: Some(setup.majorant_depth),
            variance: bounded_everywhere.then(|| {
                (-reference.ratio_second_moment_depth).exp()
                    - reference.transmittance * reference.transmittance
            }),
        }
    }
}
