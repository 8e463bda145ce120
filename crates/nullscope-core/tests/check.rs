//! `check`: it passes nullscope's own samples, fails biased ones with the right diagnosis, and
//! its false-alarm rate over many seeds stays near its stated level.

mod common;

use common::preset;
use nullscope_core::check::{
    CheckOptions, CheckReport, FreePathRow, Samples, Verdict, check_samples,
};
use nullscope_core::methods::{Family, Method, RunOptions};
use nullscope_core::scene::{Preset, Scene};
use nullscope_core::stats::{RunControl, Sample, run_parallel_with_samples};
use nullscope_core::{EventKind, References};

/// Walks per file of the passes.
const WALKS: u64 = 20_000;

/// The samples `nullscope run --samples` writes: free paths for a free-path method (a weight
/// per channel through a chromatic medium), estimates for the others.
fn samples_of(
    scene: &Scene,
    method: Method,
    options: &RunOptions,
    seed: u64,
    walks: u64,
) -> Samples {
    let prepared = scene.prepare(method, options).expect("prepares");
    let chromatic = prepared.setup().is_chromatic();
    let mut rows = Vec::new();
    let mut estimates = Vec::new();
    let mut sink = |walk: u64, sample: Sample<'_>| match sample {
        Sample::Grey(sample) => rows.push(FreePathRow {
            walk,
            distance: sample.distance,
            weights: [sample.weight, 0.0, 0.0],
            event: sample.event,
        }),
        Sample::Spectral(sample) => rows.push(FreePathRow {
            walk,
            distance: sample.distance,
            weights: sample.weights,
            event: sample.event,
        }),
        Sample::Estimate(estimate) => estimates.push(estimate),
    };
    run_parallel_with_samples(
        &prepared,
        seed,
        walks,
        16,
        Some(&mut sink),
        RunControl::default(),
    );
    if prepared.info().family != Family::FreePath {
        Samples::Estimates(estimates)
    } else if chromatic {
        Samples::Chromatic(rows)
    } else {
        Samples::FreePath(rows)
    }
}

fn check(scene: &Scene, samples: &Samples, method: Option<Method>) -> CheckReport {
    let options = CheckOptions {
        method,
        ..CheckOptions::default()
    };
    check_samples(scene, samples, &options).expect("checks")
}

fn failures(report: &CheckReport) -> Vec<String> {
    report
        .checks
        .iter()
        .filter(|check| !check.passed)
        .map(|check| {
            format!(
                "{} {:?}: {} > {}",
                check.name, check.channel, check.statistic, check.bound
            )
        })
        .collect()
}

/// Every free-path method on every preset where it runs unbiased (ray marching, biased by
/// design, has its own test below): `check` passes its samples.
#[test]
fn passes_every_free_path_methods_own_samples_on_every_preset() {
    let mut checked = 0;
    for (index, preset_info) in Preset::all().enumerate() {
        let scene = preset(preset_info.id);
        for (offset, &method) in Method::ALL.iter().enumerate() {
            if method.info().family != Family::FreePath || method == Method::RayMarching {
                continue;
            }
            let options = RunOptions::default();
            let Ok(prepared) = scene.prepare(method, &options) else {
                continue;
            };
            let references = References::new(prepared.setup());
            if prepared.check_with(&references).is_err() {
                continue;
            }
            let seed = 1000 + 100 * index as u64 + offset as u64;
            let samples = samples_of(&scene, method, &options, seed, WALKS);
            let report = check(&scene, &samples, None);
            assert_eq!(
                report.verdict,
                Verdict::Pass,
                "{method} on {}: {:?}",
                preset_info.id,
                failures(&report)
            );
            checked += 1;
        }
    }
    assert!(checked >= 30, "only {checked} method × preset pairs ran");
}

/// The estimates of transmittance and light methods pass against their closed-form variances.
#[test]
fn passes_estimates_with_their_closed_form_variance() {
    for (id, method) in [
        ("step", Method::Ratio),
        ("smooth-cloud", Method::ResidualRatio),
        ("point-light", Method::LightDelta),
        ("point-light", Method::Equiangular),
    ] {
        let scene = preset(id);
        let samples = samples_of(&scene, method, &RunOptions::default(), 77, WALKS);
        let report = check(&scene, &samples, Some(method));
        assert_eq!(
            report.verdict,
            Verdict::Pass,
            "{method} on {id}: {:?}",
            failures(&report)
        );
        assert!(
            report
                .checks
                .iter()
                .any(|check| check.name.starts_with("variance")),
            "{method} on {id}: the variance is checked: {:?}",
            report.checks
        );
    }
}

/// Biased samples fail, and the diagnosis names the bias: ray marching with a coarse step on
/// the smooth cloud, and delta tracking under a majorant that does not bound.
#[test]
fn fails_biased_samples_and_names_the_bias() {
    let scene = preset("smooth-cloud");
    let options = RunOptions {
        settings: {
            let mut settings = nullscope_core::MethodSettings::default();
            let step = Method::option_spec("step").expect("ray marching's step");
            settings.set(step, 0.8);
            settings
        },
        ..RunOptions::default()
    };
    let samples = samples_of(&scene, Method::RayMarching, &options, 5, 100_000);
    let report = check(&scene, &samples, None);
    assert_eq!(report.verdict, Verdict::Fail, "{:?}", report.checks);
    let diagnosis = report.diagnosis.expect("a diagnosis");
    assert_eq!(diagnosis.kind, "ray-marching", "{diagnosis:?}");
    assert!(diagnosis.fits, "{diagnosis:?}");
    // The fitted step is the one the samples were marched with.
    let nullscope_core::check::Alternative::RayMarching(step) = diagnosis.alternative else {
        panic!("{diagnosis:?}")
    };
    assert!((step - 0.8).abs() < 0.02, "step {step}");

    let scene = preset("non-bounding");
    let options = RunOptions {
        allow_bias: true,
        ..RunOptions::default()
    };
    let samples = samples_of(&scene, Method::Delta, &options, 6, 100_000);
    let report = check(&scene, &samples, None);
    assert_eq!(report.verdict, Verdict::Fail);
    let diagnosis = report.diagnosis.expect("a diagnosis");
    assert_eq!(
        diagnosis.kind, "scene-majorant-not-bounding",
        "{diagnosis:?} among {:?}",
        report.alternatives
    );
    assert!(diagnosis.fits);
}

/// The false-alarm rate: over many seeds, correct samples fail at most 1 % of the time. Each
/// file is judged by four checks, at levels 0.001 (KS) and 6.3·10⁻⁵ (each 4σ test), so the rate
/// should be near 0.1 %; the bound leaves room for the KS level's asymptotics.
#[test]
fn false_alarms_stay_near_the_stated_level() {
    let cases: [(&str, Method, u64, u64); 4] = [
        ("step", Method::Delta, 1000, 4000),
        ("non-bounding", Method::WeightedDelta, 300, 4000),
        ("rgb-cloud", Method::Spectral, 200, 4000),
        ("step", Method::Ratio, 2000, 4000),
    ];
    for (id, method, files, walks) in cases {
        let scene = preset(id);
        let free_path = method.info().family == Family::FreePath;
        let failed = (0..files)
            .filter(|&seed| {
                let samples =
                    samples_of(&scene, method, &RunOptions::default(), 50_000 + seed, walks);
                let report = check(&scene, &samples, (!free_path).then_some(method));
                report.verdict == Verdict::Fail
            })
            .count();
        let rate = failed as f64 / files as f64;
        eprintln!(
            "{method} on {id}: {failed} of {files} correct files fail ({:.2} %)",
            100.0 * rate
        );
        assert!(
            rate <= 0.01,
            "{method} on {id}: {failed} of {files} correct files fail"
        );
    }
}

/// The checks can fail: delta tracking's samples of one scene fail against another's exact
/// answer, with no bug that fits.
#[test]
fn samples_of_another_scene_fail() {
    let step = preset("step");
    let samples = samples_of(&step, Method::Delta, &RunOptions::default(), 9, WALKS);
    let report = check(&preset("loose-majorant"), &samples, None);
    assert_eq!(report.verdict, Verdict::Fail);
    assert!(
        !report.checks[1].passed,
        "the distances fail: {:?}",
        report.checks[1]
    );
}

/// A real collision past `L` fails its own check, whatever the rest says.
#[test]
fn a_collision_past_the_ray_fails() {
    let scene = preset("step");
    let Samples::FreePath(mut rows) =
        samples_of(&scene, Method::Delta, &RunOptions::default(), 10, WALKS)
    else {
        panic!("free paths")
    };
    rows[0] = FreePathRow {
        walk: 0,
        distance: 4.5,
        weights: [1.0, 0.0, 0.0],
        event: EventKind::Absorption,
    };
    let report = check(&scene, &Samples::FreePath(rows), None);
    assert_eq!(report.verdict, Verdict::Fail);
    assert_eq!(report.checks[0].statistic, 1.0);
    assert!(!report.checks[0].passed);
}

/// Bad pairings are errors that say what is wrong, not verdicts.
#[test]
fn refuses_what_it_cannot_judge() {
    let scene = preset("step");
    let few = Samples::Estimates(vec![0.5; 10]);
    let error = check_samples(&scene, &few, &CheckOptions::default()).unwrap_err();
    assert!(error.to_string().contains("at least 100"), "{error}");
    let estimates = Samples::Estimates(vec![0.5; 200]);
    let options = CheckOptions {
        quantity: Some(nullscope_core::check::Quantity::SingleScattering),
        ..CheckOptions::default()
    };
    let error = check_samples(&scene, &estimates, &options).unwrap_err();
    assert!(error.to_string().contains("no light"), "{error}");
    let grey = samples_of(&scene, Method::Delta, &RunOptions::default(), 3, 200);
    let error = check_samples(&preset("rgb-cloud"), &grey, &CheckOptions::default()).unwrap_err();
    assert!(error.to_string().contains("chromatic"), "{error}");
}

/// A rare escape in a thick medium (T(L) = 10⁻⁵, 1000 walks): no walk escapes, as is likely, and
/// the file passes (the binomial count is judged exactly, not by a Gaussian of zero spread);
/// likewise for the escape indicators as estimates.
#[test]
fn a_rare_event_unseen_is_no_failure() {
    let scene = common::scene_from_json(
        r#"{"name": "thick", "length": 1.0, "extinction": [{"homogeneous": 11.512925465}],
            "albedo": 0.5, "majorant": {"constant": 12.0}}"#,
    );
    for seed in 0..20 {
        let samples = samples_of(&scene, Method::Delta, &RunOptions::default(), seed, 1000);
        let report = check(&scene, &samples, None);
        assert_eq!(
            report.verdict,
            Verdict::Pass,
            "seed {seed}: {:?}",
            failures(&report)
        );
        let Samples::FreePath(rows) = samples else {
            panic!("free paths")
        };
        let indicators = Samples::Estimates(
            rows.iter()
                .map(|row| f64::from(u8::from(row.event == EventKind::Escape)))
                .collect(),
        );
        let report = check(&scene, &indicators, Some(Method::Delta));
        assert_eq!(
            report.verdict,
            Verdict::Pass,
            "seed {seed}: {:?}",
            failures(&report)
        );
    }
}
