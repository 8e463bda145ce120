//! The estimators that came after the course (docs/theory.md §8): power-series transmittance and
//! unbiased ray marching. Every preset's mean is checked in `tests/estimators.rs` and
//! pseries-ratio's variance in `tests/closed_forms.rs`; here are the properties of their own.

mod common;

use std::sync::Arc;

use common::{WALKS, assert_within_4_sigma, prepare, preset, run, run_detailed, setup};
use nullscope_core::describe::MethodSettings;
use nullscope_core::exact::Reference;
use nullscope_core::methods::unbiased_ray_marching::{P_ZERO, RATE, TUPLE, tuple_size};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::scene::PRESETS;

/// The post-course estimators that are unbiased.
const UNBIASED: [Method; 4] = [
    Method::PseriesRatio,
    Method::PseriesCumulative,
    Method::PseriesCmf,
    Method::UnbiasedRayMarching,
];

fn setup_with(id: &str, options: &RunOptions) -> Arc<nullscope_core::methods::Setup> {
    Arc::new(preset(id).setup(options).expect("preset"))
}

#[test]
fn every_post_course_estimator_runs_on_every_grey_preset() {
    // tests/estimators.rs holds each to 4σ/√N wherever it runs: here, that it runs everywhere
    // it should, the thin spike and the non-bounding majorant among them.
    for entry in PRESETS {
        let setup = setup(&preset(entry.id));
        for method in UNBIASED {
            let warnings = prepare(method, &setup)
                .check()
                .unwrap_or_else(|error| panic!("{method} on {}: {error}", entry.id));
            if entry.id == "non-bounding" && method != Method::UnbiasedRayMarching {
                assert!(
                    warnings.iter().any(|w| w.contains("stays unbiased")),
                    "{method}: {warnings:?}"
                );
            }
        }
    }
}

#[test]
fn unbiased_ray_marching_has_zero_variance_in_a_homogeneous_medium() {
    let setup = setup(&preset("homogeneous"));
    let reference = Reference::new(&setup).expect("a grey setup");
    // A roulette that always corrects, so that the correction terms are there to vanish.
    let options = RunOptions {
        settings: MethodSettings::default()
            .with(&P_ZERO, 0.0)
            .with(&RATE, 8.0),
        ..RunOptions::default()
    };
    for setup in [setup, setup_with("homogeneous", &options)] {
        let detailed = run_detailed(Method::UnbiasedRayMarching, &setup, 3, WALKS);
        assert!(
            detailed.estimate.variance() < 1e-20,
            "variance {}",
            detailed.estimate.variance()
        );
        assert!(
            (detailed.estimate.mean - reference.transmittance).abs()
                < 1e-12 * reference.transmittance,
            "{} vs {}",
            detailed.estimate.mean,
            reference.transmittance
        );
        // Its closed forms: no variance, and M (1 + Σ P(N ≥ k)) lookups.
        let expected = prepare(Method::UnbiasedRayMarching, &setup)
            .expected(&nullscope_core::References::Grey(reference));
        assert_eq!(expected.variance, Some(0.0));
        common::assert_within_4_sigma(
            "unbiased ray marching's lookups",
            &detailed.lookups,
            expected.lookups.unwrap(),
        );
    }
}

#[test]
fn the_zeroth_order_is_biased_upwards_and_the_correction_removes_it() {
    for (index, id) in ["smooth-cloud", "step", "thin-spike"]
        .into_iter()
        .enumerate()
    {
        let setup = setup(&preset(id));
        let exact = Reference::new(&setup).expect("a grey setup").transmittance;
        let zeroth = run(Method::MarchedExp, &setup, 40 + index as u64, WALKS);
        let bias = zeroth.estimate.mean - exact;
        assert!(
            bias > 5.0 * zeroth.estimate.std_error(),
            "{id}: e^X is {bias:.3e} off, ± {:.3e}: Jensen says it over-estimates",
            zeroth.estimate.std_error()
        );
        let corrected = run(
            Method::UnbiasedRayMarching,
            &setup,
            50 + index as u64,
            WALKS,
        );
        assert_within_4_sigma(
            &format!("unbiased ray marching on {id}"),
            &corrected.estimate,
            exact,
        );
    }
}

#[test]
fn a_finer_comb_is_unbiased_too_and_beats_ratio_tracking_on_the_smooth_cloud() {
    let setup = setup(&preset("smooth-cloud"));
    let exact = Reference::new(&setup).expect("a grey setup").transmittance;
    let fine = setup_with(
        "smooth-cloud",
        &RunOptions {
            settings: MethodSettings::default().with(&TUPLE, 32.0),
            ..RunOptions::default()
        },
    );
    let marched = run_detailed(Method::UnbiasedRayMarching, &fine, 61, WALKS);
    assert_within_4_sigma("unbiased ray marching, M = 32", &marched.estimate, exact);
    let ratio = run_detailed(Method::Ratio, &setup, 62, WALKS);
    // Variance × lookups, the cost of a given error: the paper's claim, by a wide margin here.
    let work = |d: &common::Detailed| d.estimate.variance() * d.lookups.mean;
    assert!(
        work(&marched) * 10.0 < work(&ratio),
        "unbiased ray marching {:.3e} vs ratio tracking {:.3e}",
        work(&marched),
        work(&ratio)
    );
}

#[test]
fn the_power_series_roulettes_stay_unbiased_on_a_loose_majorant() {
    // A loose majorant makes |W_k| ≥ 1 for many terms: the cumulative roulette takes them all.
    let setup = setup(&preset("loose-majorant"));
    let exact = Reference::new(&setup).expect("a grey setup").transmittance;
    for (index, method) in [Method::PseriesCumulative, Method::PseriesCmf]
        .into_iter()
        .enumerate()
    {
        let accumulator = run(method, &setup, 70 + index as u64, WALKS);
        assert_eq!(accumulator.capped, 0);
        assert_within_4_sigma(&format!("{method}"), &accumulator.estimate, exact);
    }
}

#[test]
fn a_roulette_that_runs_long_respects_the_walk_cap_and_reports_it() {
    // p_Z = 0 and c = 8: every walk takes at least 3 correction combs, and the cap allows 3 combs.
    let points = 4.0;
    let options = RunOptions {
        cap: 3 * points as u32,
        settings: MethodSettings::default()
            .with(&P_ZERO, 0.0)
            .with(&RATE, 8.0)
            .with(&TUPLE, points),
        ..RunOptions::default()
    };
    let setup = setup_with("smooth-cloud", &options);
    let accumulator = run(Method::UnbiasedRayMarching, &setup, 5, 1000);
    assert_eq!(accumulator.capped, 1000, "every walk is cut at 3 combs");
    assert!(accumulator.lookups as f64 <= 3.0 * points * 1000.0);

    // The series on a thick loose ray under a cap of 3 terms.
    let options = RunOptions {
        cap: 3,
        ..RunOptions::default()
    };
    let setup = setup_with("loose-majorant", &options);
    for method in [Method::PseriesCumulative, Method::PseriesCmf] {
        let accumulator = run(method, &setup, 6, 1000);
        assert!(accumulator.capped > 0, "{method}: no walk was capped");
        assert!(accumulator.lookups <= 3 * 1000, "{method}");
    }
}

#[test]
fn the_tuple_size_follows_the_control_optical_depth() {
    // ⌈(0.015 · 0.65 · 60.3)^(1/3)⌉ = 1 comb point at τc = 0; it grows like τc.
    assert_eq!(tuple_size(0.0), 1);
    assert_eq!(tuple_size(-1.0), 1);
    // τc = 10: ⌈(10.015 · 10.65 · 70.3)^(1/3)⌉ = ⌈19.9⌉ = 20, 20 / 1.31945 = 15.2.
    assert_eq!(tuple_size(10.0), 15);
    // The method says what it chose, from the scene's control.
    let setup = setup(&preset("smooth-cloud"));
    let note = prepare(Method::UnbiasedRayMarching, &setup)
        .prepared_note()
        .expect("a note");
    let expected = format!(
        "M = {} points per comb (from ∫μc = {:.3})",
        tuple_size(setup.control_depth()),
        setup.control_depth()
    );
    assert!(note.starts_with(&expected), "{note}");
    assert!(note.contains("1.319 combs per walk"), "{note}");
    let mut previous = 0;
    for depth in [0.0, 0.5, 1.0, 2.0, 5.0, 20.0, 100.0] {
        let size = tuple_size(depth);
        assert!(size >= previous);
        previous = size;
    }
}

#[test]
fn bad_settings_of_the_new_methods_are_refused_with_their_names() {
    let scene = preset("smooth-cloud");
    for (spec, value) in [(&P_ZERO, 1.0), (&RATE, 0.0), (&TUPLE, 0.5)] {
        let options = RunOptions {
            settings: MethodSettings::default().with(spec, value),
            ..RunOptions::default()
        };
        let error = scene.setup(&options).expect_err("refused");
        assert!(
            error.to_string().contains(spec.key),
            "{}: {error}",
            spec.key
        );
    }
}

#[test]
fn a_majorant_too_deep_for_a_series_is_refused_at_once() {
    // ∫μ̄ = 4·10²⁹⁹: e^(−τ̄) underflows, and counting the terms would never end.
    let scene = common::scene_from_json(
        r#"{"name": "deep", "length": 4.0, "extinction": [{"homogeneous": 1.0}],
            "majorant": {"constant": 1e299}}"#,
    );
    let setup = setup(&scene);
    let started = std::time::Instant::now();
    for method in [
        Method::PseriesRatio,
        Method::PseriesCumulative,
        Method::PseriesCmf,
    ] {
        let error = prepare(method, &setup).check().expect_err("refused");
        assert!(error.to_string().contains("majorant"), "{method}: {error}");
    }
    assert!(started.elapsed() < std::time::Duration::from_secs(5));
}
