//! Variances and costs against their closed forms (docs/theory.md §5). Each tolerance is derived from
//! the exact higher moments, or from the sample spread, and stated where it is used.

mod common;

use common::{WALKS, prepare, preset, run_detailed, scene_from_json, setup};
use nullscope_core::exact::Reference;
use nullscope_core::methods::{Method, Residual, Setup};
use nullscope_core::quadrature::integrate;
use nullscope_core::stats::Welford;

/// `|s² − σ²| ≤ 4 sqrt((μ₄ − σ⁴)/N)`: the sampling standard deviation of the sample variance,
/// with `μ₄` the exact fourth central moment.
fn assert_variance(what: &str, statistics: &Welford, variance: f64, fourth_central: f64) {
    let n = statistics.count as f64;
    let tolerance = 4.0 * ((fourth_central - variance * variance).max(0.0) / n).sqrt();
    let deviation = (statistics.variance() - variance).abs();
    assert!(
        deviation <= tolerance,
        "{what}: sample variance {} vs exact {variance} differs by {deviation:.3e} > {tolerance:.3e}",
        statistics.variance()
    );
}

/// The fourth central moment from the raw moments `m[k] = E[X^k]`, `k = 1..4`.
fn fourth_central(m: [f64; 5]) -> f64 {
    m[4] - 4.0 * m[3] * m[1] + 6.0 * m[2] * m[1] * m[1] - 3.0 * m[1].powi(4)
}

/// `|mean − expected| ≤ 4 s/√N`, with `s` the sample standard deviation of the per-walk count.
fn assert_cost(what: &str, statistics: &Welford, expected: f64) {
    common::assert_within_4_sigma(what, statistics, expected);
}

/// Ratio tracking's raw moments for a Poisson process of rate `μ̄`:
/// `E[Π(1 − f)^k] = exp(−∫ μ̄ (1 − (1 − μt/μ̄)^k))`, integrated exactly on every smooth piece.
fn ratio_raw_moments(
    setup: &Setup,
    sigma: impl Fn(f64) -> f64,
    majorant_of: impl Fn(f64) -> f64,
) -> [f64; 5] {
    let mut breaks: Vec<f64> = setup
        .media()
        .grey()
        .expect("a grey setup")
        .linear_part()
        .segments()
        .iter()
        .map(|s| s.t0)
        .chain(setup.majorant.edges().iter().copied())
        .chain(Residual::new(setup).majorant.edges().iter().copied())
        .collect();
    breaks.push(setup.media().grey().expect("a grey setup").length());
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let mut moments = [1.0; 5];
    for (k, moment) in moments.iter_mut().enumerate().skip(1) {
        let depth: f64 = breaks
            .windows(2)
            .map(|pair| {
                integrate(
                    |t| {
                        let sigma_maj = majorant_of(t);
                        if sigma_maj > 0.0 {
                            sigma_maj * (1.0 - (1.0 - sigma(t) / sigma_maj).powi(k as i32))
                        } else {
                            0.0
                        }
                    },
                    pair[0],
                    pair[1],
                    1e-13,
                )
                .value
            })
            .sum();
        *moment = (-depth).exp();
    }
    moments
}

#[test]
fn delta_tracking_variance_is_t_times_one_minus_t() {
    for (index, id) in ["homogeneous", "step", "smooth-cloud", "thin-spike"]
        .into_iter()
        .enumerate()
    {
        let setup = setup(&preset(id));
        let reference = Reference::new(&setup).expect("a grey setup");
        let expected =
            prepare(Method::Delta, &setup).expected(&nullscope_core::References::Grey(reference));
        let p = reference.transmittance;
        assert_eq!(expected.variance, Some(p * (1.0 - p)));
        let detailed = run_detailed(Method::Delta, &setup, 40 + index as u64, WALKS);
        // Bernoulli(p): μ₄ = p(1−p)((1−p)³ + p³).
        let fourth = p * (1.0 - p) * ((1.0 - p).powi(3) + p.powi(3));
        assert_variance(
            &format!("delta on {id}"),
            &detailed.estimate,
            p * (1.0 - p),
            fourth,
        );
    }
}

#[test]
fn ratio_tracking_variance_in_a_homogeneous_medium_falls_as_the_majorant_grows() {
    let (mu, length): (f64, f64) = (0.8, 2.0);
    let transmittance = (-mu * length).exp();
    let mut previous_variance = f64::INFINITY;
    let mut previous_cost = 0.0;
    for (index, factor) in [1.0, 1.5, 3.0, 10.0].into_iter().enumerate() {
        let sigma_maj = mu * factor;
        let scene = scene_from_json(&format!(
            r#"{{"length": {length}, "extinction": [{{"homogeneous": {mu}}}],
                "majorant": {{"constant": {sigma_maj}}}}}"#
        ));
        let setup = setup(&scene);
        let reference = Reference::new(&setup).expect("a grey setup");
        let expected =
            prepare(Method::Ratio, &setup).expected(&nullscope_core::References::Grey(reference));
        // docs/theory.md §5: Var = T²(exp(μ²L/μ̄) − 1).
        let variance = transmittance * transmittance * ((mu * mu * length / sigma_maj).exp() - 1.0);
        let closed = expected.variance.expect("closed form");
        assert!(
            (closed - variance).abs() <= 1e-12 * variance.max(1e-300),
            "{closed} vs {variance}"
        );
        let detailed = run_detailed(Method::Ratio, &setup, 60 + index as u64, WALKS);
        let m = |k: i32| (-sigma_maj * length * (1.0 - (1.0 - mu / sigma_maj).powi(k))).exp();
        let fourth = fourth_central([1.0, m(1), m(2), m(3), m(4)]);
        assert_variance(
            &format!("ratio, μ̄ = {factor}μ"),
            &detailed.estimate,
            variance,
            fourth,
        );
        // Tentative collisions are Poisson(μ̄L): mean μ̄L, variance μ̄L.
        let cost = sigma_maj * length;
        assert_eq!(expected.tentative, Some(cost));
        assert_cost(
            &format!("ratio cost, μ̄ = {factor}μ"),
            &detailed.tentative,
            cost,
        );
        assert!(variance < previous_variance && cost > previous_cost);
        previous_variance = variance;
        previous_cost = cost;
    }
}

#[test]
fn ratio_and_residual_ratio_variances_match_the_general_closed_form() {
    for (index, id) in ["step", "loose-majorant", "non-bounding", "smooth-cloud"]
        .into_iter()
        .enumerate()
    {
        let setup = setup(&preset(id));
        let reference = Reference::new(&setup).expect("a grey setup");

        let medium = setup.media().grey().expect("a grey setup");
        let m = ratio_raw_moments(&setup, |t| medium.sigma_t(t), |t| setup.majorant.eval(t));
        let variance = prepare(Method::Ratio, &setup)
            .expected(&nullscope_core::References::Grey(reference))
            .variance
            .expect("closed form");
        assert!((variance - (m[2] - m[1] * m[1])).abs() < 1e-10 * m[2]);
        assert!((m[1] - reference.transmittance).abs() < 1e-10 * m[1]);
        let detailed = run_detailed(Method::Ratio, &setup, 80 + index as u64, WALKS);
        assert_variance(
            &format!("ratio on {id}"),
            &detailed.estimate,
            variance,
            fourth_central(m),
        );
        // Power-series ratio tracking (K ~ Poisson(∫μ̄) points drawn from μ̄) is ratio tracking in
        // distribution: the same moments, under a constant majorant (smooth-cloud) or a grid.
        let series = run_detailed(Method::PseriesRatio, &setup, 180 + index as u64, WALKS);
        let pseries_variance = prepare(Method::PseriesRatio, &setup)
            .expected(&nullscope_core::References::Grey(reference))
            .variance
            .expect("closed form");
        assert_eq!(pseries_variance, variance);
        common::assert_within_4_sigma(
            &format!("pseries-ratio on {id}"),
            &series.estimate,
            reference.transmittance,
        );
        assert_variance(
            &format!("pseries-ratio on {id}"),
            &series.estimate,
            variance,
            fourth_central(m),
        );
        assert_cost(
            &format!("pseries-ratio cost on {id}"),
            &series.lookups,
            setup.majorant_depth(),
        );

        // Residual ratio: X = exp(−∫μc) Π(1 − μr/μ̄r), so E[X^k] = exp(−k∫μc) · (ratio moments of μr).
        let r = ratio_raw_moments(
            &setup,
            |t| medium.sigma_t(t) - setup.control.eval(t),
            |t| Residual::new(&setup).majorant.eval(t),
        );
        let mut m = [1.0; 5];
        for k in 1..5 {
            m[k] = (-(k as f64) * setup.control_depth()).exp() * r[k];
        }
        let variance = prepare(Method::ResidualRatio, &setup)
            .expected(&nullscope_core::References::Grey(reference))
            .variance
            .expect("closed form");
        assert!(
            (variance - (m[2] - m[1] * m[1])).abs() < 1e-10 * m[2],
            "{id}: {variance} vs {}",
            m[2] - m[1] * m[1]
        );
        let detailed = run_detailed(Method::ResidualRatio, &setup, 90 + index as u64, WALKS);
        assert_variance(
            &format!("residual ratio on {id}"),
            &detailed.estimate,
            variance,
            fourth_central(m),
        );
        // Its cost is Poisson(∫μ̄r).
        let cost = Residual::new(&setup).majorant.integral();
        assert_cost(
            &format!("residual ratio cost on {id}"),
            &detailed.tentative,
            cost,
        );
    }
}

#[test]
fn expected_costs_of_the_free_path_methods() {
    for (index, id) in [
        "homogeneous",
        "step",
        "smooth-cloud",
        "loose-majorant",
        "overlapping",
    ]
    .into_iter()
    .enumerate()
    {
        let setup = setup(&preset(id));
        let reference = Reference::new(&setup).expect("a grey setup");
        for (offset, method) in [
            Method::Delta,
            Method::Decomposition,
            Method::Regular,
            Method::Analytic,
            Method::NextFlightDelta,
        ]
        .into_iter()
        .enumerate()
        {
            if prepare(method, &setup).check().is_err() {
                continue;
            }
            let expected =
                prepare(method, &setup).expected(&nullscope_core::References::Grey(reference));
            let detailed = run_detailed(
                method,
                &setup,
                200 + 10 * index as u64 + offset as u64,
                WALKS,
            );
            assert_cost(
                &format!("{method} tentative collisions on {id}"),
                &detailed.tentative,
                expected.tentative.expect("closed form"),
            );
            assert_cost(
                &format!("{method} lookups on {id}"),
                &detailed.lookups,
                expected.lookups.expect("closed form"),
            );
        }
    }
}

#[test]
fn decomposition_saves_the_control_share_of_lookups() {
    // Delta tracking looks up ∫μ̄T on average; decomposition ∫μ̄r T, with μ̄r = μ̄ − μc.
    let setup = setup(&preset("loose-majorant"));
    let reference = Reference::new(&setup).expect("a grey setup");
    let delta = prepare(Method::Delta, &setup)
        .expected(&nullscope_core::References::Grey(reference))
        .lookups
        .expect("closed form");
    let decomposition = prepare(Method::Decomposition, &setup)
        .expected(&nullscope_core::References::Grey(reference))
        .lookups
        .expect("closed form");
    let saved = reference.control_times_transmittance;
    assert!((delta - decomposition - saved).abs() < 1e-9 * delta);
    assert!(decomposition < delta);
}

#[test]
fn delta_trackers_give_no_closed_forms_under_a_majorant_that_does_not_bound() {
    // With --allow-bias, delta tracking follows min(μt, μ̄): ∫μ̄T and T(1 − T) are not its cost
    // and variance, so none are claimed.
    let options = nullscope_core::methods::RunOptions {
        allow_bias: true,
        ..Default::default()
    };
    let setup = std::sync::Arc::new(preset("non-bounding").setup(&options).expect("setup"));
    assert!(!setup.diagnostics().bound.bounding);
    let reference = Reference::new(&setup).expect("a grey setup");
    for method in [
        Method::Delta,
        Method::WeightedDelta,
        Method::NextFlightDelta,
    ] {
        let expected =
            prepare(method, &setup).expected(&nullscope_core::References::Grey(reference));
        assert_eq!(expected.tentative, None, "{method}");
        assert_eq!(expected.variance, None, "{method}");
    }
    // Under the bounding loose majorant the same methods do claim them.
    let bounding = setup_of("loose-majorant");
    let reference = Reference::new(&bounding).expect("a grey setup");
    assert!(
        prepare(Method::Delta, &bounding)
            .expected(&nullscope_core::References::Grey(reference))
            .tentative
            .is_some()
    );
}

fn setup_of(id: &str) -> std::sync::Arc<Setup> {
    setup(&preset(id))
}

/// A homogeneous medium of `sigma_t` over `length` under the constant majorant `sigma_maj`.
fn homogeneous(sigma_t: f64, length: f64, sigma_maj: f64) -> std::sync::Arc<Setup> {
    setup(&scene_from_json(&format!(
        r#"{{"length": {length}, "extinction": [{{"homogeneous": {sigma_t}}}],
            "albedo": 0.5, "majorant": {{"constant": {sigma_maj}}}}}"#
    )))
}

#[test]
fn pseries_cumulative_moments_match_their_closed_form_in_a_homogeneous_medium() {
    use nullscope_core::methods::pseries_cumulative::homogeneous_moments;
    // The preset, a loose majorant, one that does not bound (a < 0: the terms alternate), and a
    // thick medium.
    for (what, sigma_t, length, sigma_maj) in [
        ("homogeneous preset", 0.8, 2.0, 1.5),
        ("loose", 0.8, 2.0, 8.0),
        ("not bounding", 0.8, 2.0, 0.5),
        ("thick", 5.0, 4.0, 6.0),
    ] {
        let setup = homogeneous(sigma_t, length, sigma_maj);
        let moments = homogeneous_moments(&setup).expect("a homogeneous medium");
        let exact_t = (-sigma_t * length).exp();
        // The sum over stopping points is the series itself: its mean is T(L).
        assert!(
            (moments.raw[0] - 1.0).abs() < 1e-12,
            "{what}: {:?}",
            moments.raw
        );
        assert!(
            (moments.raw[1] - exact_t).abs() < 1e-12 * exact_t,
            "{what}: E = {} against T = {exact_t}",
            moments.raw[1]
        );
        let variance = moments.central[2];
        let detailed = run_detailed(Method::PseriesCumulative, &setup, 41, WALKS);
        common::assert_within_4_sigma(what, &detailed.estimate, exact_t);
        assert_variance(
            &format!("pseries-cumulative, {what}"),
            &detailed.estimate,
            variance,
            moments.central[4],
        );
        assert_cost(
            &format!("pseries-cumulative lookups, {what}"),
            &detailed.lookups,
            moments.lookups,
        );
        // The method reports the closed form.
        let reference = Reference::new(&setup).expect("a grey setup");
        let expected = prepare(Method::PseriesCumulative, &setup)
            .expected(&nullscope_core::References::Grey(reference));
        assert_eq!(expected.variance, Some(variance), "{what}");
    }
    // Anything but one constant μt under one constant μ̄ has no closed form.
    assert!(homogeneous_moments(&setup_of("step")).is_none());
    assert!(homogeneous_moments(&setup_of("smooth-cloud")).is_none());
}

/// One walk of the cumulative series with the roulette of the first version, `q_k = min(1,
/// |W_k|)`, in a homogeneous medium where every `w_k = a/k`: the estimator whose variance is
/// infinite (docs/theory.md §8.3), kept as a fixture.
fn raw_roulette_walk(a: f64, scale: f64, rng: &mut nullscope_core::walker::WalkRng) -> f64 {
    let (mut term, mut reach, mut estimate) = (1.0_f64, 1.0_f64, scale);
    for k in 1..10_000 {
        term *= a / f64::from(k);
        let q = term.abs().min(1.0);
        if q < 1.0 && nullscope_core::walker::uniform(rng) >= q {
            break;
        }
        reach *= q;
        estimate += scale * term / reach;
        if term == 0.0 {
            break;
        }
    }
    estimate
}

#[test]
fn the_raw_roulette_has_a_variance_no_sample_agrees_on_and_the_diagnostic_says_so() {
    use nullscope_core::stats::VarianceCheck;
    let setup = homogeneous(0.8, 2.0, 1.5);
    let tau_bar = setup.majorant_depth();
    let a = tau_bar * (1.0 - 0.8 / 1.5);
    let exact_t = (-1.6f64).exp();
    let walks = 20_000;
    let (mut raw_variances, mut raw_fired) = (Vec::new(), 0);
    let (mut variances, mut fired) = (Vec::new(), 0);
    for seed in 0..20 {
        let mut raw = Welford::default();
        for walk in 0..walks {
            let mut rng = nullscope_core::walker::walk_rng(500 + seed, walk);
            raw.push(raw_roulette_walk(a, (-tau_bar).exp(), &mut rng));
        }
        raw_variances.push(raw.variance());
        raw_fired += usize::from(!VarianceCheck::of(&raw, Some(exact_t), None).reliable);
        let fixed = common::run(Method::PseriesCumulative, &setup, 500 + seed, walks).estimate;
        variances.push(fixed.variance());
        fired += usize::from(!VarianceCheck::of(&fixed, Some(exact_t), None).reliable);
    }
    let spread = |v: &[f64]| {
        v.iter().copied().fold(0.0, f64::max) / v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    // The raw roulette: sample variances a factor of many apart, and the diagnostic fires in
    // a good share of the seeds; the fixed one: within a few per cent, and quiet.
    assert!(spread(&raw_variances) > 5.0, "{raw_variances:?}");
    assert!(raw_fired >= 5, "fired in {raw_fired} of 20");
    assert!(spread(&variances) < 1.2, "{variances:?}");
    assert_eq!(fired, 0);
}
