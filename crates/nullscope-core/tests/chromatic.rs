//! Chromatic media (docs/theory.md §4.4): every method's estimate in every channel against that
//! channel's exact value, the weighted free-path CDF of spectral tracking per channel, the
//! variance ordering of its schemes on the `rgb-cloud` preset, bad input, threads and files.

mod common;

use std::sync::Arc;

use common::{WALKS, assert_within_4_sigma, ks_critical, preset, scene_from_json, setup};
use nullscope_core::describe::MethodSettings;
use nullscope_core::exact::{Reference, cdf};
use nullscope_core::methods::spectral::SCHEME;
use nullscope_core::methods::{Family, Method, RunOptions, Setup};
use nullscope_core::methods::{FreePathSample, RgbSample};
use nullscope_core::scene::{Scene, SceneFile, SceneFormat};
use nullscope_core::spectrum::{CHANNEL_NAMES, CHANNELS};
use nullscope_core::stats::{Accumulator, Welford, run_parallel};
use nullscope_core::trace::{EventKind, NoTrace};
use nullscope_core::walker::walk_rng;

/// A chromatic scene with every kind of chromatic value: an RGB homogeneous component, one
/// expression per channel, a grey piecewise-linear component, and an albedo per component that
/// is RGB for one of them.
const MIXED: &str = r#"{
    "name": "mixed chromatic",
    "length": 3.0,
    "extinction": [
        {"homogeneous": [0.1, 0.3, 0.6]},
        {"expression": ["0.2 + 0.1*sin(3*t)", "0.5 + 0.4*sin(3*t)", "1 + 0.9*sin(3*t)"]},
        {"piecewise_linear": [[0, 0.2], [1.5, 0.6], [3, 0.1]]}
    ],
    "albedo": [[0.9, 0.5, 0.2], 0.7, 0.4],
    "majorant": {"grid": {"cells": 24, "scale": 1.1}}
}"#;

/// The schemes of spectral tracking, by name.
fn scheme(name: &str) -> RunOptions {
    RunOptions {
        settings: MethodSettings::default()
            .with(&SCHEME, SCHEME.choice_value(name).expect("a scheme")),
        ..RunOptions::default()
    }
}

/// Runs `walks` walks of `method` through a chromatic setup.
fn run_setup(method: Method, setup: &Arc<Setup>, seed: u64, walks: u64) -> Accumulator {
    let prepared = method
        .prepare(setup)
        .unwrap_or_else(|error| panic!("{method}: {error}"));
    prepared
        .check()
        .unwrap_or_else(|error| panic!("{method}: {error}"));
    run_parallel(&prepared, seed, walks, 64)
}

/// Asserts every channel's `T_λ(L)` and, for a free-path method, its scattering probability
/// `∫μs,λ T_λ`, within 4σ/√N of the exact values.
fn assert_unbiased(label: &str, method: Method, setup: &Arc<Setup>, accumulator: &Accumulator) {
    let references = Reference::channels(setup).expect("a chromatic setup");
    let channels = accumulator
        .channels
        .as_ref()
        .expect("per-channel statistics");
    for channel in 0..CHANNELS {
        let name = CHANNEL_NAMES[channel];
        assert_eq!(channels.estimate[channel].count, accumulator.walks());
        assert_within_4_sigma(
            &format!("{method} on {label}, T(L) in channel {name}"),
            &channels.estimate[channel],
            references[channel].transmittance,
        );
        if method.info().family == Family::FreePath {
            assert_within_4_sigma(
                &format!("{method} on {label}, P(scatter) in channel {name}"),
                &channels.scattering[channel],
                references[channel].scattering,
            );
        }
    }
}

/// The methods every channel must be unbiased for, with their options.
fn chromatic_methods() -> Vec<(String, Method, RunOptions)> {
    let mut methods: Vec<(String, Method, RunOptions)> = ["max", "average", "history"]
        .iter()
        .map(|name| (format!("spectral {name}"), Method::Spectral, scheme(name)))
        .collect();
    for method in [
        Method::Hero,
        Method::Delta,
        Method::Ratio,
        Method::ResidualRatio,
        Method::NextFlightDelta,
        Method::NextFlightRatio,
        Method::WeightedDelta,
        Method::Decomposition,
        Method::Regular,
    ] {
        methods.push((method.name().to_owned(), method, RunOptions::default()));
    }
    methods
}

#[test]
fn every_method_is_unbiased_in_every_channel() {
    let scenes = [
        ("rgb-cloud", preset("rgb-cloud")),
        ("mixed", scene_from_json(MIXED)),
    ];
    let mut checked = 0;
    for (scene_index, (label, scene)) in scenes.iter().enumerate() {
        assert!(scene.is_chromatic(), "{label}");
        for (method_index, (name, method, options)) in chromatic_methods().into_iter().enumerate() {
            let setup = Arc::new(scene.setup(&options).expect("setup"));
            // Regular tracking walks piecewise-linear media only; every other method runs on
            // both scenes.
            if method == Method::Regular && method.prepare(&setup).unwrap().check().is_err() {
                assert_eq!(*label, "mixed");
                continue;
            }
            let seed = 9000 + 100 * scene_index as u64 + method_index as u64;
            let accumulator = run_setup(method, &setup, seed, WALKS);
            assert_unbiased(&format!("{label} ({name})"), method, &setup, &accumulator);
            checked += 1;
        }
    }
    assert_eq!(checked, 2 * chromatic_methods().len() - 1);
}

#[test]
fn spectral_tracking_stays_unbiased_under_a_majorant_that_does_not_bound() {
    // μt,b peaks at 2.4; a constant 1.5 bounds red and green but not blue. Spectral tracking
    // weighs by |μn|, so its weights turn negative there and it stays unbiased.
    let mut file = preset("rgb-cloud").file.clone();
    file.majorant = nullscope_core::MajorantSpec::Constant(1.5);
    let scene = Scene::new(file).expect("valid");
    for (index, name) in ["max", "history"].iter().enumerate() {
        let setup = Arc::new(scene.setup(&scheme(name)).expect("setup"));
        assert!(!setup.diagnostics().bound.bounding);
        let accumulator = run_setup(Method::Spectral, &setup, 9500 + index as u64, WALKS);
        assert_unbiased(
            &format!("a non-bounding majorant ({name})"),
            Method::Spectral,
            &setup,
            &accumulator,
        );
    }
    // Hero-channel tracking needs a bound, and says so.
    let setup = Arc::new(scene.setup(&RunOptions::default()).expect("setup"));
    let error = Method::Hero
        .prepare(&setup)
        .unwrap()
        .check()
        .unwrap_err()
        .to_string();
    assert!(error.contains("hero"), "{error}");
}

/// Spectral tracking's walks, one by one, keeping every sample.
fn spectral_samples(setup: &Arc<Setup>, seed: u64, walks: u64) -> Vec<RgbSample> {
    let prepared = Method::Spectral.prepare(setup).expect("prepares");
    (0..walks)
        .filter_map(|walk_index| {
            let walk = prepared.walk_rgb(&mut walk_rng(seed, walk_index), &mut NoTrace);
            assert!(walk.samples[1].is_none() && walk.samples[2].is_none());
            walk.samples[0]
        })
        .collect()
}

/// `sup_t |F_w,λ(t) − F(t)|`, with `F_w,λ(t) = (1/N) Σ w_λ,i 1[x_i ≤ t]` over the real
/// collisions, and `E[w_λ²]` of the samples.
fn weighted_ks(samples: &[RgbSample], channel: usize, cdf: impl Fn(f64) -> f64) -> (f64, f64) {
    let in_channel: Vec<FreePathSample> = samples
        .iter()
        .map(|sample| FreePathSample {
            distance: sample.distance,
            weight: sample.weights[channel],
            event: sample.event,
        })
        .collect();
    let mean_w2 = in_channel
        .iter()
        .map(|sample| sample.weight.powi(2))
        .sum::<f64>()
        / samples.len() as f64;
    (common::weighted_ks_statistic(&in_channel, cdf), mean_w2)
}

/// The bound on the weighted statistic. At each `t`, `F_w,λ(t)` is a mean of `N` i.i.d. terms
/// `Y(t) = w_λ 1[x ≤ t]`. With weights ≥ 0, `√N (F_w,λ − F)` is, as `N` grows, a centred
/// Gaussian process whose variance at `t` is `E[w_λ² 1[x ≤ t]] − F(t)² ≤ E[w_λ²]` and whose
/// increments over disjoint intervals are uncorrelated up to the same `−F F` term, which only
/// shrinks the spread: it is dominated by a time-changed Brownian motion of final variance
/// `E[w_λ²]`. By the reflection principle `P(sup |B| > c σ) ≤ 4 (1 − Φ(c))`, which for `c = 4.5`
/// is below 1.4·10⁻⁵. So the bound is `4.5 √(E[w_λ²]/N)`; with `w ≡ 1` it is looser than
/// the KS critical value `1.95/√N`, as a bound for any weights must be.
fn weighted_critical(mean_w2: f64, n: usize) -> f64 {
    4.5 * (mean_w2 / n as f64).sqrt()
}

#[test]
fn spectral_free_paths_follow_each_channels_exact_cdf() {
    let scene = preset("rgb-cloud");
    for (index, name) in ["max", "average", "history"].iter().enumerate() {
        let setup = Arc::new(scene.setup(&scheme(name)).expect("setup"));
        let samples = spectral_samples(&setup, 9700 + index as u64, WALKS);
        assert_eq!(samples.len() as u64, WALKS);
        let media = setup.channel_media();
        for channel in 0..CHANNELS {
            let (statistic, mean_w2) = weighted_ks(&samples, channel, |t| cdf(media[channel], t));
            let critical = weighted_critical(mean_w2, samples.len());
            assert!(
                statistic < critical,
                "spectral {name}, channel {}: sup |F_w − F| = {statistic:.5} ≥ {critical:.5}",
                CHANNEL_NAMES[channel]
            );
            // The test can fail: the blue channel's samples against the red CDF (and red
            // against blue) lie far outside the bound.
            let other = if channel == 0 { 2 } else { 0 };
            let (wrong, _) = weighted_ks(&samples, channel, |t| cdf(media[other], t));
            assert!(
                wrong > 3.0 * critical,
                "spectral {name}, channel {} against channel {}: {wrong:.5} ≤ 3 × {critical:.5}",
                CHANNEL_NAMES[channel],
                CHANNEL_NAMES[other]
            );
        }
    }
}

/// The variance of the per-walk `T_λ(L)` estimate of `method` in each channel, in each of
/// `batches` batches of walks: `(mean, standard error, median)` over the batches.
fn batched_variances(
    method: Method,
    setup: &Arc<Setup>,
    seed: u64,
    batches: u64,
    walks_per_batch: u64,
) -> [(f64, f64, f64); CHANNELS] {
    let prepared = method.prepare(setup).expect("prepares");
    let mut per_batch = [Welford::default(); CHANNELS];
    let mut values: [Vec<f64>; CHANNELS] = Default::default();
    for batch in 0..batches {
        let mut estimate = [Welford::default(); CHANNELS];
        for walk_index in batch * walks_per_batch..(batch + 1) * walks_per_batch {
            let walk = prepared.walk_rgb(&mut walk_rng(seed, walk_index), &mut NoTrace);
            for (welford, value) in estimate.iter_mut().zip(walk.estimate) {
                welford.push(value);
            }
        }
        for channel in 0..CHANNELS {
            per_batch[channel].push(estimate[channel].variance());
            values[channel].push(estimate[channel].variance());
        }
    }
    std::array::from_fn(|channel| {
        let mut sorted = values[channel].clone();
        sorted.sort_by(f64::total_cmp);
        (
            per_batch[channel].mean,
            per_batch[channel].std_error(),
            sorted[sorted.len() / 2],
        )
    })
}

#[test]
fn the_history_aware_scheme_has_the_least_variance_on_the_rgb_cloud() {
    // 20 batches of 10⁴ walks: each scheme's variance per channel with a standard error from
    // the spread of the batches.
    let scene = preset("rgb-cloud");
    let variance = |name: &str| {
        let setup = Arc::new(scene.setup(&scheme(name)).expect("setup"));
        batched_variances(Method::Spectral, &setup, 9900, 20, 10_000)
    };
    let max = variance("max");
    let average = variance("average");
    let history = variance("history");
    for channel in 0..CHANNELS {
        eprintln!(
            "channel {}: variance (mean ± s.e., median of 20 batches) max {:.4} ± {:.4}, {:.4}; \
             average {:.4} ± {:.4}, {:.4}; history {:.4} ± {:.4}, {:.4}",
            CHANNEL_NAMES[channel],
            max[channel].0,
            max[channel].1,
            max[channel].2,
            average[channel].0,
            average[channel].1,
            average[channel].2,
            history[channel].0,
            history[channel].1,
            history[channel].2
        );
    }
    // Lower and upper ends of a ±3 standard error interval.
    let low = |(mean, error, _): (f64, f64, f64)| mean - 3.0 * error;
    let high = |(mean, error, _): (f64, f64, f64)| mean + 3.0 * error;
    let median = |(_, _, median): (f64, f64, f64)| median;
    // Red, the thinnest channel, is where the schemes part: max and average draw nulls at the
    // rate of the densest channels, so red's weight is often multiplied up by μn,r/(μ̄ P_n) > 1,
    // now and then by large factors: a heavy tail, whose batch variances spread widely (the
    // median is the robust figure to compare). History follows the weights and keeps them near
    // 1, with batch variances that hardly spread.
    assert!(
        median(max[0]) > 5.0 * high(history[0]),
        "red: max {:?} vs history {:?}",
        max[0],
        history[0]
    );
    assert!(
        median(average[0]) > 3.0 * high(history[0]),
        "red: average {:?} vs history {:?}",
        average[0],
        history[0]
    );
    // Green too, by a smaller factor, with light tails: the intervals do not overlap.
    assert!(
        low(max[1]) > 3.0 * high(history[1]) && low(average[1]) > 2.0 * high(history[1]),
        "green: max {:?}, average {:?} vs history {:?}",
        max[1],
        average[1],
        history[1]
    );
    // Blue, the densest channel, sets the majorant: all three schemes draw much as delta tracking
    // in blue would, and their variances agree within their errors.
    for other in [max[2], average[2]] {
        assert!(
            low(other) <= high(history[2]) && low(history[2]) <= high(other),
            "blue: {other:?} vs history {:?}",
            history[2]
        );
    }
}

#[test]
fn lookups_count_one_per_point_for_all_channels() {
    // Spectral tracking looks each point up once for the three channels; per-channel delta
    // tracking walks three times. Both expected counts are exact integrals.
    let setup = setup(&preset("rgb-cloud"));
    let references = Reference::channels(&setup).unwrap();
    let delta = run_setup(Method::Delta, &setup, 11, WALKS);
    let per_channel: f64 = references
        .iter()
        .map(|reference| reference.majorant_times_transmittance)
        .sum();
    let lookups = delta.lookups_per_walk();
    assert!(
        (lookups - per_channel).abs() < 0.05 * per_channel,
        "per-channel delta: {lookups} lookups per walk, expected Σ∫μ̄T_λ = {per_channel}"
    );
    let ratio = run_setup(Method::Ratio, &setup, 12, WALKS);
    assert!(
        (ratio.lookups_per_walk() - setup.majorant_depth()).abs() < 0.05 * setup.majorant_depth(),
        "ratio: {} lookups per walk against ∫μ̄ = {}",
        ratio.lookups_per_walk(),
        setup.majorant_depth()
    );
}

#[test]
fn a_grey_scene_through_spectral_and_hero_tracking_is_delta_tracking() {
    // With equal channels every weight stays 1 and the free paths follow the exact CDF.
    let setup = setup(&preset("step"));
    for (index, method) in [Method::Spectral, Method::Hero].into_iter().enumerate() {
        let prepared = method.prepare(&setup).unwrap();
        let mut estimate = Welford::default();
        let mut samples = Vec::new();
        for walk_index in 0..WALKS {
            let result = prepared.walk(&mut walk_rng(70 + index as u64, walk_index), &mut NoTrace);
            estimate.push(result.estimate);
            let sample = result.sample.expect("a free-path sample");
            // The probabilities sum to μ̄ up to rounding, so a weight is 1 to a few units.
            assert!(
                (sample.weight - 1.0).abs() < 1e-12,
                "{method}: {}",
                sample.weight
            );
            samples.push(sample);
        }
        assert_within_4_sigma(
            &format!("{method} on a grey scene"),
            &estimate,
            Reference::new(&setup).expect("a grey setup").transmittance,
        );
        let statistic = common::ks_statistic(&samples, |t| {
            cdf(setup.media().grey().expect("a grey setup"), t)
        });
        assert!(
            statistic < ks_critical(samples.len()),
            "{method}: {statistic}"
        );
    }
}

#[test]
fn chromatic_results_do_not_depend_on_the_number_of_threads() {
    let setup = setup(&preset("rgb-cloud"));
    for method in [Method::Spectral, Method::Delta, Method::Ratio] {
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| run_setup(method, &setup, 5, 40_000))
        };
        let (one, two) = (on(1), on(2));
        assert_eq!(one, two, "{method}");
        let channels = one.channels.as_ref().unwrap();
        assert!(channels.estimate.iter().all(|w| w.count == 40_000));
    }
}

#[test]
fn traced_chromatic_walks_show_their_weights_and_probabilities() {
    let setup = setup(&preset("rgb-cloud"));
    let prepared = Method::Spectral.prepare(&setup).unwrap();
    let mut events = Vec::new();
    let walk = prepared.walk_rgb(&mut walk_rng(3, 1), &mut events);
    assert!(!events.is_empty());
    for event in &events {
        assert!(event.weights.is_some(), "{event:?}");
        if event.kind != EventKind::Escape {
            let [p_a, p_s, p_n] = event.probabilities.expect("P(a), P(s), P(n)");
            assert!((p_a + p_s + p_n - 1.0).abs() < 1e-12);
            let caption = Method::Spectral.info().caption(1, event);
            assert!(
                caption.contains("P(s)") && caption.contains("P(n)"),
                "{caption}"
            );
        }
    }
    let last = events.last().unwrap();
    assert_eq!(last.weights.unwrap(), walk.samples[0].unwrap().weights);
    // Per-channel delta tracking: three walks, each event tagged with its channel.
    let delta = Method::Delta.prepare(&setup).unwrap();
    let mut events = Vec::new();
    delta.walk_rgb(&mut walk_rng(3, 1), &mut events);
    let channels: Vec<u8> = events.iter().filter_map(|event| event.channel).collect();
    assert_eq!(channels.len(), events.len());
    assert_eq!(channels.first(), Some(&0));
    assert_eq!(channels.last(), Some(&2));
}

fn error_of(json: &str) -> String {
    match Scene::parse(json, SceneFormat::Json) {
        Ok(_) => panic!("accepted: {json}"),
        Err(error) => error.to_string(),
    }
}

fn assert_one_line(message: &str, expected: &[&str]) {
    assert!(!message.contains('\n'), "`{message}` is not one line");
    for part in expected {
        assert!(message.contains(part), "`{message}` lacks `{part}`");
    }
}

#[test]
fn bad_chromatic_input_names_the_field() {
    // A vector of the wrong length.
    assert_one_line(
        &error_of(r#"{"length": 1, "extinction": [{"homogeneous": [0.1, 0.2]}]}"#),
        &["extinction[0]", "homogeneous", "3 numbers", "got 2"],
    );
    assert_one_line(
        &error_of(
            r#"{"length": 1, "extinction": [{"piecewise_linear": [[0, [1, 2, 3]], [1, [1, 2, 3, 4]]]}]}"#,
        ),
        &["extinction[0]", "piecewise_linear[1]", "got 4"],
    );
    assert_one_line(
        &error_of(r#"{"length": 1, "extinction": [{"expression": ["t", "2*t"]}]}"#),
        &["extinction[0]", "expression", "got 2"],
    );
    assert_one_line(
        &error_of(r#"{"length": 1, "extinction": [{"homogeneous": 1}], "albedo": [[0.5, 0.5]]}"#),
        &["albedo[0]", "3 numbers", "got 2"],
    );
    // A mix of grey and RGB points in one profile.
    assert_one_line(
        &error_of(
            r#"{"length": 1, "extinction": [{"piecewise_linear": [[0, [1, 2, 3]], [1, 2]]}]}"#,
        ),
        &["extinction[0]", "piecewise_linear[1]", "grey", "RGB"],
    );
    // A negative channel.
    assert_one_line(
        &error_of(r#"{"length": 1, "extinction": [{"homogeneous": [0.1, -0.2, 0.3]}]}"#),
        &[
            "extinction[0].homogeneous (channel g)",
            "must be ≥ 0",
            "-0.2",
        ],
    );
    assert_one_line(
        &error_of(
            r#"{"length": 2, "extinction": [{"piecewise_linear": [[0, [1, 2, 3]], [2, [1, 2, -3]]]}]}"#,
        ),
        &[
            "extinction[0].piecewise_linear[1] (channel b)",
            "must be ≥ 0",
        ],
    );
    assert_one_line(
        &error_of(
            r#"{"length": 1, "extinction": [{"homogeneous": 1}], "albedo": [[0.5, 1.5, 0.5]]}"#,
        ),
        &["albedo[0] (channel g)", "[0, 1]", "1.5"],
    );
    // An albedo of three grey values on one component is not silently read as RGB.
    assert_one_line(
        &error_of(
            r#"{"length": 1, "extinction": [{"homogeneous": 1}], "albedo": [0.9, 0.5, 0.1]}"#,
        ),
        &[
            "albedo",
            "3 values",
            "1 extinction components",
            "[[r, g, b]]",
        ],
    );
}

#[test]
fn chromatic_scene_files_round_trip() {
    for text in [
        MIXED,
        nullscope_core::Preset::find("rgb-cloud").unwrap().json,
    ] {
        let file = SceneFile::parse(text, SceneFormat::Json).expect("parses");
        assert!(file.is_chromatic());
        for format in [SceneFormat::Json, SceneFormat::Ron] {
            let again = SceneFile::parse(&file.to_text(format), format).expect("parses again");
            assert_eq!(again, file, "{format:?}");
        }
    }
    // A grey scene writes as it always did: no list where one number was given.
    let grey = preset("step").file;
    let json = grey.to_text(SceneFormat::Json);
    assert!(!grey.is_chromatic());
    assert_eq!(SceneFile::parse(&json, SceneFormat::Json).unwrap(), grey);
}
