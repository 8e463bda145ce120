//! Free-path distances against the exact CDF `F(t) = 1 − T(t)` (Kolmogorov–Smirnov), escape mass
//! against `T(L)`, and the weighted empirical CDF of weighted delta tracking.

mod common;

use common::{
    WALKS, ks_critical, ks_statistic, preset, run_detailed, scene_from_json, setup,
    weighted_ks_statistic,
};
use nullscope_core::exact::{Reference, cdf};
use nullscope_core::methods::{Method, Setup};
use nullscope_core::scene::PRESETS;
use nullscope_core::trace::EventKind;

/// KS and escape-mass checks of one unweighted free-path method on one setup.
fn check_free_path(method: Method, setup: &std::sync::Arc<Setup>, seed: u64, label: &str) {
    let detailed = run_detailed(method, setup, seed, WALKS);
    let n = detailed.samples.len();
    assert_eq!(n as u64, WALKS);
    assert!(detailed.samples.iter().all(|s| s.weight == 1.0));
    let statistic = ks_statistic(&detailed.samples, |t| {
        cdf(setup.media().grey().expect("a grey setup"), t)
    });
    assert!(
        statistic < ks_critical(n),
        "{method} on {label}: KS statistic {statistic:.5} ≥ critical {:.5}",
        ks_critical(n)
    );
    // Escape mass: a binomial proportion, 4σ with σ² = T(1 − T)/N.
    let transmittance = Reference::new(setup).expect("a grey setup").transmittance;
    let escaped = detailed
        .samples
        .iter()
        .filter(|s| s.event == EventKind::Escape)
        .count() as f64
        / n as f64;
    let sigma = (transmittance * (1.0 - transmittance) / n as f64).sqrt();
    assert!(
        (escaped - transmittance).abs() <= 4.0 * sigma.max(1e-300),
        "{method} on {label}: escape mass {escaped} vs T(L) = {transmittance} (σ = {sigma:.2e})"
    );
    // Absorption versus scattering: the albedo-weighted share.
    let real = detailed
        .samples
        .iter()
        .filter(|s| s.event.is_real())
        .count();
    assert!(real > 0 || transmittance > 0.999);
}

#[test]
fn free_path_distances_follow_the_exact_cdf() {
    let methods = [
        Method::Analytic,
        Method::Regular,
        Method::Delta,
        Method::Decomposition,
        Method::Overlapping,
    ];
    let mut checked = 0;
    for (preset_index, entry) in PRESETS.iter().enumerate() {
        let scene = preset(entry.id);
        let setup = setup(&scene);
        for (method_index, &method) in methods.iter().enumerate() {
            if common::prepare(method, &setup).check().is_err() {
                continue;
            }
            let seed = 7000 + 10 * preset_index as u64 + method_index as u64;
            check_free_path(method, &setup, seed, entry.id);
            checked += 1;
        }
    }
    assert!(checked >= 25, "only {checked} pairs checked");
}

#[test]
fn the_ks_test_can_fail() {
    // Samples of the step preset tested against the CDF of another medium must be rejected: the
    // check above is not vacuous.
    let step = setup(&preset("step"));
    let other = setup(&preset("loose-majorant"));
    let detailed = run_detailed(Method::Delta, &step, 1, WALKS);
    let statistic = ks_statistic(&detailed.samples, |t| {
        cdf(other.media().grey().expect("a grey setup"), t)
    });
    assert!(statistic > 10.0 * ks_critical(detailed.samples.len()));
}

/// The weighted empirical CDF `F_w(t) = (1/N) Σ wᵢ 1[xᵢ ≤ t]` against `F(t)`.
///
/// Tolerance: at each `t`, `F_w(t)` is a mean of i.i.d. terms whose variance is at most `E[w²]`.
/// With `w ≡ 1` the supremum is the ordinary KS statistic, whose α = 0.001 critical value is
/// `1.95/√N`; for weights we scale it by `sqrt(E[w²])`, estimated from the samples.
fn check_weighted(setup: &std::sync::Arc<Setup>, seed: u64, label: &str) {
    let detailed = run_detailed(Method::WeightedDelta, setup, seed, WALKS);
    let n = detailed.samples.len();
    let mean_w2 = detailed
        .samples
        .iter()
        .map(|s| s.weight * s.weight)
        .sum::<f64>()
        / n as f64;
    let statistic = weighted_ks_statistic(&detailed.samples, |t| {
        cdf(setup.media().grey().expect("a grey setup"), t)
    });
    let critical = ks_critical(n) * mean_w2.sqrt().max(1.0);
    assert!(
        statistic < critical,
        "weighted-delta on {label}: sup |F_w − F| = {statistic:.5} ≥ {critical:.5}"
    );
    // Escape: the weighted escape mass estimates T(L) (the same 4σ rule on the per-walk values).
    common::assert_within_4_sigma(
        &format!("weighted escape on {label}"),
        &detailed.estimate,
        Reference::new(setup).expect("a grey setup").transmittance,
    );
}

#[test]
fn weighted_delta_matches_the_exact_cdf_with_a_bounding_majorant() {
    let setup = setup(&preset("step"));
    check_weighted(&setup, 31, "step");
    let detailed = run_detailed(Method::WeightedDelta, &setup, 32, 1000);
    assert!(
        detailed.samples.iter().all(|s| s.weight == 1.0),
        "with a bounding majorant the weights are all 1"
    );
}

#[test]
fn weighted_delta_matches_the_exact_cdf_under_a_non_bounding_majorant() {
    let scene = preset("non-bounding");
    let setup = setup(&scene);
    assert!(!setup.diagnostics().bound.bounding);
    check_weighted(&setup, 33, "non-bounding");
    // The unweighted samples of the same walks do not follow F: weights really matter.
    let detailed = run_detailed(Method::WeightedDelta, &setup, 33, WALKS);
    let unweighted = ks_statistic(&detailed.samples, |t| {
        cdf(setup.media().grey().expect("a grey setup"), t)
    });
    assert!(unweighted > ks_critical(detailed.samples.len()));
    assert!(detailed.samples.iter().any(|s| s.weight < 0.0));

    let low_grid = scene_from_json(
        r#"{"length": 2.0, "extinction": [{"expression": "1 + 0.8*sin(6*t)"}],
            "majorant": {"grid": {"cells": 4, "scale": 0.7}}}"#,
    );
    check_weighted(&self::setup(&low_grid), 34, "low grid over an expression");
}

#[test]
fn a_fine_grid_walked_by_searching_its_prefix_sums_keeps_the_exact_distribution() {
    // 4096 cells over [0, 4]: a step of mean 1/μ̄ crosses hundreds of cells, which the walker
    // finds by a binary search in the majorant's cumulative optical depth instead of stepping
    // through them. Every third cell's majorant is 20× the others', so the search lands in cells
    // of very different depth.
    let cells: Vec<String> = (0..4096)
        .map(|i| if i % 3 == 0 { "20.0" } else { "1.0" }.to_owned())
        .collect();
    let scene = scene_from_json(&format!(
        r#"{{"length": 4, "extinction": [{{"piecewise_linear": [[0, 0.2], [2, 0.9], [4, 0.4]]}}],
            "albedo": 0.5, "majorant": {{"cells": [{}]}}}}"#,
        cells.join(", ")
    ));
    let setup = setup(&scene);
    check_free_path(Method::Delta, &setup, 9101, "a 4096-cell grid");
    // Ratio tracking's T(L) through the same grid: within 4σ.
    let accumulator = common::run(Method::Ratio, &setup, 9102, WALKS);
    common::assert_within_4_sigma(
        "ratio on a 4096-cell grid",
        &accumulator.estimate,
        Reference::new(&setup).expect("a grey setup").transmittance,
    );
}

#[test]
fn a_million_nearly_empty_cells_cost_a_search_not_a_million_steps() {
    // The fuzz's case: 2^20 cells whose majorant underflows to (nearly) nothing. A walk once
    // stepped through every cell; now it searches, and a thousand walks of every method take a
    // moment.
    let scene = scene_from_json(
        r#"{"length": 4, "extinction": [{"homogeneous": 1e-10}],
            "majorant": {"grid": {"cells": 1048576, "scale": 5e-324}}}"#,
    );
    let setup = setup(&scene);
    let start = std::time::Instant::now();
    for method in [Method::Delta, Method::Ratio, Method::WeightedDelta] {
        let prepared = common::prepare(method, &setup);
        for walk_index in 0..1000 {
            let walk = prepared.walk(
                &mut nullscope_core::walker::walk_rng(5, walk_index),
                &mut nullscope_core::trace::NoTrace,
            );
            assert!(walk.tentative <= 2, "{method}: {}", walk.tentative);
        }
    }
    // Stepping cell by cell took about 3 ms a walk (10 s here); a generous bound for a debug
    // build on a busy machine.
    assert!(
        start.elapsed() < std::time::Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
}
