//! Single scattering from a point light (docs/theory.md §7): every estimator of `L_ss` against the
//! exact value, equiangular samples against their CDF, the variance ratio of free-path to
//! equiangular sampling as the light nears the ray, and bad input.

mod common;

use std::sync::Arc;

use common::{WALKS, assert_within_4_sigma, ks_critical, scene_from_json, setup};
use nullscope_core::describe::MethodSettings;
use nullscope_core::exact::Reference;
use nullscope_core::methods::light::{HEURISTIC, PDF, STEPS};
use nullscope_core::methods::{Family, Method, RunOptions, Setup};
use nullscope_core::scene::{Scene, SceneFormat};
use nullscope_core::stats::{Accumulator, run_parallel};
use nullscope_core::walker::walk_rng;

/// A thin haze with a light whose foot is at `at`, at distance `distance`, under `majorant`.
fn light_scene(at: f64, distance: f64, majorant: &str, pdf: &str) -> Scene {
    scene_from_json(&format!(
        r#"{{"length": 4.0,
            "extinction": [{{"piecewise_linear": [[0, 0.2], [1.5, 0.45], [2.5, 0.3], [4, 0.15]]}},
                           {{"homogeneous": 0.05}}],
            "albedo": [0.8, 0.5],
            "majorant": {majorant},
            "light": {{"at": {at}, "distance": {distance}, "intensity": 2.0{pdf}}}}}"#
    ))
}

/// Every light method with each of its settings.
fn light_methods() -> Vec<(String, Method, RunOptions)> {
    let with = |spec, name: &str| RunOptions {
        settings: MethodSettings::default().with(spec, spec.choice_value(name).expect("a choice")),
        ..RunOptions::default()
    };
    let mut methods = vec![
        (
            "light-delta".to_owned(),
            Method::LightDelta,
            RunOptions::default(),
        ),
        (
            "light-weighted-delta".to_owned(),
            Method::LightWeightedDelta,
            RunOptions::default(),
        ),
        (
            "equiangular".to_owned(),
            Method::Equiangular,
            RunOptions::default(),
        ),
    ];
    for pdf in ["majorant", "equiangular", "drawn"] {
        methods.push((
            format!("light-tracking {pdf}"),
            Method::LightTracking,
            with(&PDF, pdf),
        ));
    }
    // The course's one-sample form with the majorant's pdf: weighted delta tracking, whose
    // variance is finite.
    methods.push((
        "light-tracking majorant, every step from p".to_owned(),
        Method::LightTracking,
        RunOptions {
            settings: MethodSettings::default()
                .with(&PDF, PDF.choice_value("majorant").expect("a choice"))
                .with(&STEPS, STEPS.choice_value("pdf").expect("a choice")),
            ..RunOptions::default()
        },
    ));
    for heuristic in ["balance", "power"] {
        methods.push((
            format!("light-mis {heuristic}"),
            Method::LightMis,
            with(&HEURISTIC, heuristic),
        ));
    }
    methods
}

/// Runs `method` and checks it against the exact `L_ss`; returns the accumulator.
fn check_method(
    label: &str,
    name: &str,
    method: Method,
    setup: &Arc<Setup>,
    seed: u64,
) -> Accumulator {
    let prepared = method.prepare(setup).expect("prepares");
    prepared
        .check()
        .unwrap_or_else(|error| panic!("{name} on {label}: {error}"));
    let accumulator = run_parallel(&prepared, seed, WALKS, 8);
    let reference = Reference::new(setup).expect("a grey setup");
    let exact = reference.single_scattering.expect("a light");
    assert!(reference.single_scattering_error < 1e-9 * exact);
    assert_eq!(accumulator.capped, 0, "{name} on {label}");
    assert_within_4_sigma(&format!("{name} on {label}"), &accumulator.estimate, exact);
    accumulator
}

#[test]
fn every_estimator_of_single_scattering_is_unbiased() {
    let scenes = [
        (
            "a light over the ray",
            light_scene(2.2, 0.2, r#"{"grid": {"cells": 16, "scale": 1.0}}"#, ""),
        ),
        (
            "a light beyond L",
            light_scene(5.5, 0.8, r#"{"constant": 0.7}"#, ""),
        ),
        (
            "a drawn pdf",
            light_scene(
                1.0,
                0.4,
                r#"{"grid": {"cells": 8, "scale": 1.5}}"#,
                r#", "pdf": [1, 3, 2, 0.5]"#,
            ),
        ),
    ];
    let mut checked = 0;
    for (scene_index, (label, scene)) in scenes.iter().enumerate() {
        for (method_index, (name, method, options)) in light_methods().into_iter().enumerate() {
            let setup = Arc::new(scene.setup(&options).expect("setup"));
            let seed = 12_000 + 100 * scene_index as u64 + method_index as u64;
            check_method(label, &name, method, &setup, seed);
            checked += 1;
        }
    }
    assert_eq!(checked, 3 * light_methods().len());
}

#[test]
fn the_weighted_forms_stay_unbiased_under_a_majorant_that_does_not_bound() {
    // μt peaks at 0.5; a constant 0.3 does not bound it on [0.6, 3.2].
    let scene = light_scene(2.2, 0.2, r#"{"constant": 0.3}"#, "");
    let mut checked = 0;
    for (method_index, (name, method, options)) in light_methods().into_iter().enumerate() {
        let setup = Arc::new(scene.setup(&options).expect("setup"));
        assert!(!setup.diagnostics().bound.bounding);
        if method.info().needs_bound {
            // Delta tracking in light-delta and light-mis: refused, naming the interval.
            let error = check_error(method, &setup);
            assert!(error.contains("bounding"), "{name}: {error}");
            continue;
        }
        check_method(
            "a non-bounding majorant",
            &name,
            method,
            &setup,
            13_000 + method_index as u64,
        );
        checked += 1;
    }
    assert_eq!(
        checked, 6,
        "weighted delta, equiangular, the three pdfs of light-tracking and its one-sample form"
    );
}

#[test]
fn equiangular_samples_follow_their_exact_cdf() {
    for (index, (at, distance)) in [(2.2, 0.05), (2.2, 1.0), (-1.5, 0.4)]
        .into_iter()
        .enumerate()
    {
        let scene = light_scene(at, distance, r#"{"constant": 1.0}"#, "");
        let light = scene.light.clone().expect("a light");
        let pdf = light.equiangular(0.0, 4.0);
        let mut rng = walk_rng(14_000 + index as u64, 0);
        let mut samples: Vec<f64> = (0..WALKS)
            .map(|_| pdf.sample(nullscope_core::walker::uniform(&mut rng)))
            .collect();
        samples.sort_by(f64::total_cmp);
        let n = samples.len() as f64;
        let statistic = samples
            .iter()
            .enumerate()
            .map(|(i, &y)| {
                let f = pdf.cdf(y);
                (f - i as f64 / n).abs().max((f - (i + 1) as f64 / n).abs())
            })
            .fold(0.0, f64::max);
        assert!(
            statistic < ks_critical(samples.len()),
            "t_l = {at}, D = {distance}: KS {statistic:.5}"
        );
        // The test can fail: the same samples against the CDF of a light four times as far.
        let far = light_scene(at, 4.0 * distance, r#"{"constant": 1.0}"#, "");
        let far = far.light.expect("a light").equiangular(0.0, 4.0);
        let wrong = samples
            .iter()
            .enumerate()
            .map(|(i, &y)| (far.cdf(y) - (i as f64 + 0.5) / n).abs())
            .fold(0.0, f64::max);
        assert!(wrong > 3.0 * ks_critical(samples.len()), "{wrong}");
    }
}

#[test]
fn free_path_sampling_loses_to_equiangular_as_the_light_nears_the_ray() {
    // The variance of light-delta over that of equiangular at three distances of the light: the
    // integrand's peak, of width D, narrows as D shrinks, and free paths rarely land in it.
    let mut ratios = Vec::new();
    for (index, distance) in [1.0, 0.3, 0.05].into_iter().enumerate() {
        let scene = light_scene(
            2.2,
            distance,
            r#"{"grid": {"cells": 16, "scale": 1.0}}"#,
            "",
        );
        let setup = setup(&scene);
        let free_path = check_method(
            "D",
            "light-delta",
            Method::LightDelta,
            &setup,
            15_000 + index as u64,
        );
        let equiangular = check_method(
            "D",
            "equiangular",
            Method::Equiangular,
            &setup,
            15_100 + index as u64,
        );
        let ratio = free_path.estimate.variance() / equiangular.estimate.variance();
        eprintln!(
            "D = {distance}: variance light-delta {:.4e}, equiangular {:.4e}, ratio {ratio:.2}",
            free_path.estimate.variance(),
            equiangular.estimate.variance()
        );
        ratios.push(ratio);
    }
    // With 10⁵ walks a variance is known to a few percent (heavier tails for free paths near the
    // light): margins of 1.5× between neighbours hold far from that noise. A far light (D = 1,
    // about L/4) favours free paths, whose pdf follows the medium; a near one equiangular.
    assert!(ratios[0] < 1.0, "{ratios:?}");
    assert!(ratios[1] > 1.5 * ratios[0] && ratios[1] > 1.0, "{ratios:?}");
    assert!(ratios[2] > 1.5 * ratios[1], "{ratios:?}");
}

#[test]
fn the_exact_variances_of_free_path_and_equiangular_sampling_match_their_walks() {
    // `exact::light_variances` against the sample variance of light-delta and equiangular, near
    // and far lights, under a tight grid and a loose one (ratio tracking's noise in T(y) grows
    // with the majorant). A sample variance s² has relative variance VOV (MCNP's variance of
    // the variance), so |s² − exact| ≤ 4 s² √VOV.
    let mut seed = 15_500;
    for distance in [1.0, 0.3, 0.05] {
        for majorant in [
            r#"{"grid": {"cells": 16, "scale": 1.0}}"#,
            r#"{"grid": {"cells": 4, "scale": 3.0}}"#,
        ] {
            let scene = light_scene(2.2, distance, majorant, "");
            let setup = setup(&scene);
            let exact = nullscope_core::exact::light_variances(&setup).expect("a grey light scene");
            let reference = Reference::new(&setup).expect("grey");
            let single_scattering = reference.single_scattering.expect("a light");
            assert!(
                (exact.single_scattering - single_scattering).abs() <= 1e-9 * single_scattering,
                "{exact:?} against {single_scattering}"
            );
            // Ratio tracking's T̂ only adds variance to equiangular sampling's.
            assert!(exact.equiangular > exact.equiangular_known_t, "{exact:?}");
            for (name, method, variance) in [
                ("light-delta", Method::LightDelta, exact.free_path),
                ("equiangular", Method::Equiangular, exact.equiangular),
            ] {
                seed += 1;
                let label = format!("D = {distance}, {majorant}");
                let walks = check_method(&label, name, method, &setup, seed);
                let sample = walks.estimate.variance();
                let bound = 4.0 * sample * walks.estimate.variance_of_variance().sqrt();
                eprintln!("{name} on {label}: variance {sample:.5e}, exact {variance:.5e}");
                assert!(
                    (sample - variance).abs() <= bound,
                    "{name} on {label}: sample variance {sample:e}, exact {variance:e}, \
                     bound {bound:e}"
                );
            }
        }
    }
}

#[test]
fn a_drawn_pdf_with_a_hole_is_flagged_and_biased() {
    // The drawn pdf is 0 on [1, 3], where the light is: light-tracking never samples there.
    let scene = light_scene(2.0, 0.3, r#"{"constant": 1.0}"#, r#", "pdf": [1, 0, 0, 1]"#);
    let options = RunOptions {
        settings: MethodSettings::default().with(&PDF, PDF.choice_value("drawn").expect("drawn")),
        ..RunOptions::default()
    };
    let setup = Arc::new(scene.setup(&options).expect("setup"));
    let prepared = Method::LightTracking.prepare(&setup).unwrap();
    let warnings = prepared.check().expect("runs, with a warning");
    assert!(
        warnings.iter().any(
            |w| w.contains("drawn pdf is 0 on [1.000, 2.000], [2.000, 3.000]")
                && w.contains("biased")
        ),
        "{warnings:?}"
    );
    let accumulator = run_parallel(&prepared, 16_000, WALKS, 8);
    let exact = Reference::new(&setup)
        .expect("a grey setup")
        .single_scattering
        .expect("a light");
    let deviation = (exact - accumulator.estimate.mean) / accumulator.estimate.std_error();
    assert!(deviation > 10.0, "biased low by only {deviation:.1}σ");
    // A pdf without a hole gives no warning.
    let whole = light_scene(
        2.0,
        0.3,
        r#"{"constant": 1.0}"#,
        r#", "pdf": [1, 0.1, 0.1, 1]"#,
    );
    let setup = Arc::new(whole.setup(&options).expect("setup"));
    let warnings = Method::LightTracking
        .prepare(&setup)
        .unwrap()
        .check()
        .unwrap();
    assert!(
        warnings.iter().all(|w| !w.contains("drawn pdf")),
        "{warnings:?}"
    );
}

fn error_of(json: &str) -> String {
    match Scene::parse(json, SceneFormat::Json) {
        Ok(_) => panic!("accepted: {json}"),
        Err(error) => error.to_string(),
    }
}

#[test]
fn bad_lights_name_the_field() {
    let base = |light: &str| {
        format!(r#"{{"length": 4, "extinction": [{{"homogeneous": 0.3}}], "light": {light}}}"#)
    };
    for (light, expected) in [
        (r#"{"at": 2, "distance": 0}"#, "light.distance"),
        (r#"{"at": 2, "distance": -1}"#, "light.distance"),
        (
            r#"{"at": 2, "distance": 0.1, "intensity": -1}"#,
            "light.intensity",
        ),
        (r#"{"at": 2, "distance": 0.1, "pdf": [0, 0]}"#, "light.pdf"),
        (
            r#"{"at": 2, "distance": 0.1, "pdf": [1, -1]}"#,
            "light.pdf[1]",
        ),
        (r#"{"at": 2}"#, "distance"),
        (r#"{"at": 2, "distance": 1, "colour": 3}"#, "colour"),
    ] {
        let message = error_of(&base(light));
        assert!(message.contains(expected), "{light}: `{message}`");
        assert!(!message.contains('\n'), "{message}");
    }
    // Non-finite intensity, in RON (JSON has no literal for it).
    let ron = "(length: 4.0, extinction: [homogeneous(0.3)], light: Some((at: 2.0, distance: 0.1, \
               intensity: inf)))";
    match Scene::parse(ron, SceneFormat::Ron) {
        Ok(_) => panic!("accepted an infinite intensity"),
        Err(error) => {
            let message = error.to_string();
            assert!(
                message.contains("light.intensity") && message.contains("inf"),
                "{message}"
            );
        }
    }
    // Light methods refuse a scene without a light, and say how to give one.
    let scene = scene_from_json(r#"{"length": 4, "extinction": [{"homogeneous": 0.3}]}"#);
    let setup = setup(&scene);
    for &method in Method::ALL
        .iter()
        .filter(|m| m.info().family == Family::Light)
    {
        let error = check_error(method, &setup);
        assert!(error.contains("\"light\""), "{method}: {error}");
    }
}

#[test]
fn every_step_from_the_equiangular_pdf_is_heavy_tailed_and_majorant_steps_are_not() {
    use nullscope_core::report::run_report;
    use nullscope_core::stats::RunControl;
    // A light 0.001 from the ray's end over a medium with many null collisions: a null vertex
    // far from the light has a tiny equiangular density, and its factor T_μ̄/p grows like r²/D.
    let scene = scene_from_json(
        r#"{"length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 1.2], [2.5, 0.6], [4.0, 0.9]]}],
            "albedo": 0.9, "majorant": {"constant": 1.5},
            "light": {"at": 4.0, "distance": 0.001, "intensity": 1.0}}"#,
    );
    let with_steps = |steps: &str| RunOptions {
        settings: MethodSettings::default()
            .with(&STEPS, STEPS.choice_value(steps).expect("a choice")),
        ..RunOptions::default()
    };
    let exact = Reference::new(&setup(&scene))
        .expect("a grey setup")
        .single_scattering
        .expect("a light");
    assert!((exact - 3.847).abs() < 1e-3, "{exact}");
    // The one-sample form: warned of, and its sample variance is flagged in most seeds.
    let every_step = with_steps("pdf");
    let warnings = Method::LightTracking
        .prepare(&Arc::new(scene.setup(&every_step).expect("setup")))
        .expect("prepares")
        .check()
        .expect("runs");
    assert!(
        warnings.iter().any(|w| w.contains("--steps pdf")),
        "{warnings:?}"
    );
    let mut fired = 0;
    for seed in 0..10 {
        let (report, _) = run_report(
            &scene,
            Method::LightTracking,
            &every_step,
            20_000,
            seed,
            None,
            RunControl::default(),
        )
        .expect("runs");
        fired += usize::from(!report.variance.reliable);
    }
    assert!(fired >= 8, "the diagnostic fired in {fired} of 10 seeds");
    // The default, majorant steps: unbiased, quiet, and no warning.
    let default = RunOptions::default();
    let prepared = Method::LightTracking
        .prepare(&Arc::new(scene.setup(&default).expect("setup")))
        .expect("prepares");
    assert!(prepared.check().expect("runs").is_empty());
    for seed in 0..10 {
        let (report, accumulator) = run_report(
            &scene,
            Method::LightTracking,
            &default,
            20_000,
            seed,
            None,
            RunControl::default(),
        )
        .expect("runs");
        assert!(
            report.variance.reliable,
            "seed {seed}: {:?}",
            report.variance
        );
        assert_within_4_sigma(
            &format!("light-tracking, majorant steps, seed {seed}"),
            &accumulator.estimate,
            exact,
        );
    }
}

/// Why `method`, prepared on `setup`, refuses to run there (it must).
fn check_error(method: Method, setup: &Arc<Setup>) -> String {
    method
        .prepare(setup)
        .expect("prepared")
        .check()
        .expect_err("refused")
        .to_string()
}
