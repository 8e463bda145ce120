//! Every estimator against the exact transmittance on every preset it applies to:
//! `|mean − T(L)| ≤ 4σ/√N` with `N = 10⁵` walks and fixed seeds (docs/theory.md §6).

mod common;

use std::collections::BTreeMap;

use common::{WALKS, assert_within_4_sigma, prepare, preset, run, scene_from_json, setup};
use nullscope_core::describe::MethodSettings;
use nullscope_core::exact::Reference;
use nullscope_core::methods::ray_marching::STEP;
use nullscope_core::methods::{Family, Method};
use nullscope_core::scene::PRESETS;

#[test]
fn every_unbiased_method_matches_the_exact_transmittance_on_every_preset() {
    // The presets each method ran on; a method whose `check` refuses every preset would
    // otherwise drop out unseen.
    let mut checked: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (preset_index, entry) in PRESETS.iter().enumerate() {
        let scene = preset(entry.id);
        let setup = setup(&scene);
        let exact = Reference::new(&setup).expect("a grey setup").transmittance;
        for (method_index, &method) in Method::ALL.iter().enumerate() {
            if !estimates_t(method) || prepare(method, &setup).check().is_err() {
                continue;
            }
            let seed = 1000 + 100 * preset_index as u64 + method_index as u64;
            let accumulator = run(method, &setup, seed, WALKS);
            assert_eq!(accumulator.walks(), WALKS);
            assert_eq!(accumulator.capped, 0, "{} on {}", method, entry.id);
            assert_within_4_sigma(
                &format!("{method} on {}", entry.id),
                &accumulator.estimate,
                exact,
            );
            checked.entry(method.name()).or_default().push(entry.id);
        }
    }
    // The 8 grey presets (the chromatic one is chromatic.rs's): analytic applies to one
    // (homogeneous), regular to all but the expression medium, the methods that need a bounding
    // majorant to all but non-bounding, and every other method to all 8.
    for &method in Method::ALL.iter().filter(|&&method| estimates_t(method)) {
        let presets = checked.get(method.name()).map_or(0, Vec::len);
        assert!(
            presets >= 1,
            "{method} was checked on no preset: its check() refused all of {:?}",
            PRESETS.iter().map(|entry| entry.id).collect::<Vec<_>>()
        );
    }
}

/// Whether the loop over the presets checks `method`: it estimates `T(L)` and is unbiased by
/// construction. Ray marching and marched-exp are biased (the tests below show ray marching's
/// bias); light methods estimate `L_ss`, not `T(L)` (tests/light.rs checks them).
fn estimates_t(method: Method) -> bool {
    let info = method.info();
    !info.biased && info.family != Family::Light
}

#[test]
fn the_methods_that_need_no_bound_stay_unbiased_under_a_non_bounding_grid() {
    // A grid at 0.6 of the tight one fails to bound almost everywhere.
    let scene = scene_from_json(
        r#"{"name": "low grid", "length": 3.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 2.0], [2.0, 0.5], [3.0, 1.0]]},
                           {"expression": "0.3 + 0.2*sin(5*t)"}],
            "albedo": 0.6,
            "majorant": {"grid": {"cells": 8, "scale": 0.6}},
            "control": {"constant": 0.2}}"#,
    );
    let setup = setup(&scene);
    assert!(!setup.diagnostics().bound.bounding);
    let exact = Reference::new(&setup).expect("a grey setup").transmittance;
    for (index, method) in [
        Method::WeightedDelta,
        Method::Ratio,
        Method::ResidualRatio,
        Method::NextFlightRatio,
        Method::PseriesRatio,
        Method::PseriesCumulative,
        Method::PseriesCmf,
    ]
    .into_iter()
    .enumerate()
    {
        let warnings = prepare(method, &setup)
            .check()
            .expect("runs on a non-bounding majorant");
        assert!(
            warnings.iter().any(|w| w.contains("does not bound")),
            "{method}: {warnings:?}"
        );
        let accumulator = run(method, &setup, 77 + index as u64, WALKS);
        assert_within_4_sigma(
            &format!("{method} on a low grid"),
            &accumulator.estimate,
            exact,
        );
    }
}

#[test]
fn per_cell_control_and_an_expression_medium() {
    let scene = scene_from_json(
        r#"{"name": "cells", "length": 2.0,
            "extinction": [{"expression": "1 + 0.8*sin(6*t)"}],
            "albedo": 0.5,
            "majorant": {"cells": [2.0, 2.0, 1.9, 1.9]},
            "control": {"cells": [0.3, 0.19, 0.5, 0.15]}}"#,
    );
    let setup = setup(&scene);
    let reference = Reference::new(&setup).expect("a grey setup");
    for (index, method) in [
        Method::Delta,
        Method::Decomposition,
        Method::ResidualRatio,
        Method::NextFlightDelta,
    ]
    .into_iter()
    .enumerate()
    {
        prepare(method, &setup).check().expect("bounding setup");
        let accumulator = run(method, &setup, 500 + index as u64, WALKS);
        assert_within_4_sigma(
            &format!("{method} with a per-cell control"),
            &accumulator.estimate,
            reference.transmittance,
        );
    }
}

#[test]
fn ray_marching_misses_the_thin_spike_while_delta_tracking_does_not() {
    let scene = preset("thin-spike");
    let setup = setup(&scene);
    let exact = Reference::new(&setup).expect("a grey setup").transmittance;
    let marching = run(Method::RayMarching, &setup, 11, WALKS);
    let deviation = (marching.estimate.mean - exact).abs() / marching.estimate.std_error();
    assert!(
        deviation > 10.0,
        "ray marching is only {deviation:.1}σ from the exact T(L) = {exact}"
    );
    let delta = run(Method::Delta, &setup, 12, WALKS);
    assert_within_4_sigma("delta on the thin spike", &delta.estimate, exact);
}

/// Ray marching's mean is its own escape probability, `exp(−Σ μt(midpoint)·h)`, which its
/// closed forms give: on the thin spike its walks agree with it, to 4σ of its exact variance,
/// and not with T(L); its lookups agree with their closed form too.
#[test]
fn ray_marching_has_the_mean_and_cost_of_its_closed_forms() {
    let scene = preset("thin-spike");
    let setup = setup(&scene);
    let reference = Reference::new(&setup).expect("a grey setup");
    let prepared = prepare(Method::RayMarching, &setup);
    let expected = prepared.expected(&nullscope_core::References::Grey(reference));
    let marched = 1.0 - expected.tentative.expect("a closed form");
    let variance = expected.variance.expect("a closed form");
    assert!((variance - marched * (1.0 - marched)).abs() < 1e-15);
    let accumulator = run(Method::RayMarching, &setup, 11, WALKS);
    let sigma = (variance / WALKS as f64).sqrt();
    let mean = accumulator.estimate.mean;
    assert!(
        (mean - marched).abs() <= 4.0 * sigma,
        "{mean} against the marched {marched} ± {sigma}"
    );
    assert!(
        (marched - reference.transmittance).abs() > 10.0 * sigma,
        "the bias {} is visible",
        marched - reference.transmittance
    );
    let lookups = accumulator.lookups as f64 / WALKS as f64;
    let expected_lookups = expected.lookups.expect("a closed form");
    assert!(
        (lookups / expected_lookups - 1.0).abs() < 0.01,
        "{lookups} lookups per walk against {expected_lookups}"
    );
    // Its warning says by how much it is biased, and its note what its mean is.
    let warnings = prepared.check().expect("runs");
    assert!(
        warnings
            .iter()
            .any(|warning| warning.starts_with("ray marching's T(L) is biased by")),
        "{warnings:?}"
    );
    assert!(
        prepared
            .prepared_note()
            .is_some_and(|note| note.contains(&format!("{marched:.6}"))),
        "{:?}",
        prepared.prepared_note()
    );
    // The value the app marks on its T(L) line before any walk: the walks' own mean, checked
    // above within 4σ.
    let limit = prepared
        .converges_to()
        .expect("ray marching is biased here");
    assert!(
        (limit - marched).abs() <= 1e-14 * marched,
        "{limit} against {marched}"
    );
    // An unbiased method converges to the exact answer: it names no other value.
    assert_eq!(prepare(Method::Delta, &setup).converges_to(), None);
}

/// On a piecewise-linear profile whose kinks fall on the steps' edges, the midpoint rule is exact:
/// ray marching says so rather than call itself biased.
#[test]
fn ray_marching_says_when_its_midpoints_are_exact() {
    let scene = preset("step");
    let setup = setup(&scene);
    let prepared = prepare(Method::RayMarching, &setup);
    let warnings = prepared.check().expect("runs");
    assert!(
        warnings
            .iter()
            .any(|warning| warning.starts_with("ray marching is exact here")),
        "{warnings:?}"
    );
    // Exact here: no other value to converge to, or a value within rounding of the exact one.
    let exact = Reference::new(&setup).expect("a grey setup").transmittance;
    assert!(
        prepared
            .converges_to()
            .is_none_or(|limit| (limit - exact).abs() <= 1e-12 * exact),
        "{:?} against {exact}",
        prepared.converges_to()
    );
}

#[test]
fn ray_marching_with_a_fine_step_converges_on_a_smooth_medium() {
    // The midpoint rule has error O(h²) in τ: with h = L/4096 on a smooth cloud the bias is far
    // below the 4σ band of 10⁵ walks.
    let scene = preset("smooth-cloud");
    let options = nullscope_core::methods::RunOptions {
        settings: MethodSettings::default().with(&STEP, 4.0 / 4096.0),
        ..Default::default()
    };
    let setup = std::sync::Arc::new(scene.setup(&options).expect("setup"));
    let exact = Reference::new(&setup).expect("a grey setup").transmittance;
    let accumulator = run(Method::RayMarching, &setup, 13, WALKS);
    assert_within_4_sigma("ray marching, fine step", &accumulator.estimate, exact);
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let scene = preset("step");
    let setup = setup(&scene);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| run(Method::WeightedDelta, &setup, 5, 50_000))
    };
    let one = on(1);
    let two = on(2);
    assert_eq!(one, two);
    assert_eq!(one.estimate.mean.to_bits(), two.estimate.mean.to_bits());
}
