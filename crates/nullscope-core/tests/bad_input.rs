//! Bad input gets a clear error that names the field, never a panic.

use nullscope_core::medium::{AlbedoSpec, ComponentSpec, Medium};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::report::run_report;
use nullscope_core::scene::{Scene, SceneFormat};

fn json_error(json: &str) -> String {
    match Scene::parse(json, SceneFormat::Json) {
        Ok(_) => panic!("accepted: {json}"),
        Err(error) => error.to_string(),
    }
}

fn ron_error(ron: &str) -> String {
    match Scene::parse(ron, SceneFormat::Ron) {
        Ok(_) => panic!("accepted: {ron}"),
        Err(error) => error.to_string(),
    }
}

/// The setup, with the run's default options, of a scene that must be valid (`why` says why).
fn json_setup(json: &str, why: &str) -> std::sync::Arc<nullscope_core::Setup> {
    let scene = Scene::parse(json, SceneFormat::Json).expect(why);
    std::sync::Arc::new(scene.setup(&RunOptions::default()).expect("setup"))
}

fn assert_message(message: &str, expected: &[&str]) {
    for part in expected {
        assert!(message.contains(part), "`{message}` lacks `{part}`");
    }
}

#[test]
fn nan_infinite_and_negative_extinction() {
    assert_message(
        &ron_error("(length: 1.0, extinction: [homogeneous(NaN)])"),
        &["extinction[0].homogeneous", "NaN"],
    );
    assert_message(
        &ron_error("(length: 1.0, extinction: [homogeneous(inf)])"),
        &["extinction[0].homogeneous", "infinite"],
    );
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"homogeneous": 0.2}, {"homogeneous": -0.5}]}"#,
        ),
        &["extinction[1].homogeneous", "must be ≥ 0", "-0.5"],
    );
    assert_message(
        &json_error(r#"{"length": 2.0, "extinction": [{"piecewise_linear": [[0, 1], [1, -2]]}]}"#),
        &["extinction[0].piecewise_linear[1]", "must be ≥ 0"],
    );
    assert_message(
        &ron_error("(length: 2.0, extinction: [piecewise_linear([(0.0, 1.0), (1.0, NaN)])])"),
        &["extinction[0].piecewise_linear[1]", "NaN"],
    );
    // JSON has no NaN literal: the parser says so, with the position.
    assert_message(
        &json_error(r#"{"length": 1.0, "extinction": [{"homogeneous": NaN}]}"#),
        &["extinction[0].homogeneous", "line 1"],
    );
    // Through the API too.
    let error = Medium::new(
        1.0,
        &[ComponentSpec::Homogeneous(f64::NAN)],
        &AlbedoSpec::Constant(1.0),
    )
    .unwrap_err()
    .to_string();
    assert_message(&error, &["extinction[0].homogeneous", "NaN"]);
}

#[test]
fn a_negative_null_density_is_not_an_input_error() {
    // μ̄ < μt somewhere gives μn < 0: a valid scene, which only some methods refuse.
    let setup = json_setup(
        r#"{"length": 1.0, "extinction": [{"homogeneous": 2.0}], "majorant": {"constant": 1.0}}"#,
        "a non-bounding majorant is a valid scene",
    );
    assert!(!setup.diagnostics().bound.bounding);
    let prepared = Method::WeightedDelta.prepare(&setup).expect("prepared");
    assert!(prepared.check().is_ok());
}

#[test]
fn zero_and_infinite_majorants() {
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"homogeneous": 1}], "majorant": {"constant": 0}}"#,
        ),
        &["majorant.constant", "must be greater than 0"],
    );
    assert_message(
        &ron_error("(length: 1.0, extinction: [homogeneous(1.0)], majorant: constant(inf))"),
        &["majorant.constant", "infinite"],
    );
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"homogeneous": 1}], "majorant": {"cells": [0, 0, 0]}}"#,
        ),
        &["majorant.cells", "every cell is 0"],
    );
    assert_message(
        &ron_error("(length: 1.0, extinction: [homogeneous(1.0)], majorant: cells([1.0, inf]))"),
        &["majorant.cells[1]", "infinite"],
    );
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"homogeneous": 1}], "majorant": {"grid": {"cells": 8, "scale": 0}}}"#,
        ),
        &["majorant.grid.scale", "must be greater than 0"],
    );
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"homogeneous": 1}], "control": {"constant": -1}}"#,
        ),
        &["control.constant", "must be ≥ 0"],
    );
}

#[test]
fn a_zero_majorant_cell_under_matter_is_flagged_for_every_estimator() {
    let setup = json_setup(
        r#"{"length": 2.0, "extinction": [{"homogeneous": 1}], "majorant": {"cells": [2.0, 0.0]}}"#,
        "valid scene",
    );
    assert_eq!(setup.diagnostics().empty_cells, vec![1]);
    let check = |method: Method| method.prepare(&setup).expect("prepared").check();
    let warnings = check(Method::Ratio).expect("ratio runs");
    assert!(
        warnings.iter().any(|w| w.contains("zero on 1 cell")),
        "{warnings:?}"
    );
    assert!(check(Method::Delta).is_err());
}

#[test]
fn a_non_bounding_majorant_for_a_method_that_needs_a_bound() {
    let scene = Scene::parse(
        r#"{"length": 4.0,
            "extinction": [{"piecewise_linear": [[0, 0.3], [1.0, 0.3], [1.2, 2.0], [1.4, 0.3], [4, 0.3]]}],
            "majorant": {"constant": 1.2}}"#,
        SceneFormat::Json,
    )
    .expect("valid");
    let options = RunOptions::default();
    for method in [
        Method::Delta,
        Method::Decomposition,
        Method::NextFlightDelta,
    ] {
        let error = run_report(&scene, method, &options, 100, 1, None, Default::default())
            .unwrap_err()
            .to_string();
        assert_message(
            &error,
            &[
                method.name(),
                "needs a bounding majorant",
                "[1.106, 1.294]",
                "--allow-bias",
            ],
        );
    }
    let allowed = RunOptions {
        allow_bias: true,
        ..options
    };
    let (report, _) = run_report(
        &scene,
        Method::Delta,
        &allowed,
        1000,
        1,
        None,
        Default::default(),
    )
    .expect("runs");
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("delta is biased here"))
    );
    assert!(!report.majorant.bounding);
}

#[test]
fn empty_unsorted_and_short_profiles() {
    assert_message(
        &json_error(r#"{"length": 1.0, "extinction": [{"piecewise_linear": []}]}"#),
        &["extinction[0].piecewise_linear", "empty"],
    );
    assert_message(
        &json_error(r#"{"length": 1.0, "extinction": [{"piecewise_linear": [[0.5, 1.0]]}]}"#),
        &["extinction[0].piecewise_linear", "at least 2 points"],
    );
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"piecewise_linear": [[0, 1], [0.8, 1], [0.4, 2]]}]}"#,
        ),
        &["extinction[0].piecewise_linear[2]", "sorted"],
    );
    assert_message(
        &json_error(
            r#"{"length": 1.0, "extinction": [{"piecewise_linear": [[0.5, 1], [0.5, 2]]}]}"#,
        ),
        &["extinction[0].piecewise_linear", "same t"],
    );
    assert_message(
        &json_error(r#"{"length": 1.0, "extinction": []}"#),
        &["extinction", "at least one component"],
    );
}

#[test]
fn lengths_of_zero_or_less() {
    for length in ["0", "-1.5"] {
        assert_message(
            &json_error(&format!(
                r#"{{"length": {length}, "extinction": [{{"homogeneous": 1}}]}}"#
            )),
            &["length", "greater than 0"],
        );
    }
}

#[test]
fn unknown_methods() {
    let error = Method::from_name("woodcock").unwrap_err().to_string();
    assert_message(
        &error,
        &[
            "unknown method `woodcock`",
            "delta",
            "weighted-delta",
            "next-flight-ratio",
        ],
    );
}

#[test]
fn malformed_json_and_ron() {
    assert_message(
        &json_error(r#"{"length": 1.0, "extinction": [{"homogeneous": 1}"#),
        &["EOF", "line 1"],
    );
    assert_message(
        &json_error(r#"{"length": "long", "extinction": []}"#),
        &["length", "invalid type", "line 1"],
    );
    assert_message(
        &json_error(r#"{"extinction": [{"homogeneous": 1}]}"#),
        &["missing field `length`"],
    );
    assert_message(
        &json_error(r#"{"length": 1, "extinction": [{"fog": 1}]}"#),
        &["extinction[0]", "unknown variant `fog`"],
    );
    assert_message(
        &json_error(r#"{"length": 1, "extinction": [{"homogeneous": 1}], "colour": 3}"#),
        &["unknown field `colour`"],
    );
    assert_message(
        &ron_error("(length: 1.0, extinction: [homogeneous(1.0)"),
        &["line 1"],
    );
    assert_message(
        &ron_error("(length: 1.0, extinction: [fog(1.0)])"),
        &["extinction[0]", "fog", "line 1"],
    );
}

#[test]
fn expressions_that_do_not_parse_or_yield_nan() {
    assert_message(
        &json_error(r#"{"length": 1.0, "extinction": [{"expression": "1 + * t"}]}"#),
        &["extinction[0].expression", "does not parse"],
    );
    assert_message(
        &json_error(r#"{"length": 2.0, "extinction": [{"expression": "sqrt(t - 1)"}]}"#),
        &["extinction[0].expression", "NaN at t = 0.0000"],
    );
    assert_message(
        &json_error(r#"{"length": 2.0, "extinction": [{"expression": "0/0"}]}"#),
        &["extinction[0].expression", "NaN"],
    );
    assert_message(
        &json_error(r#"{"length": 2.0, "extinction": [{"expression": "exp(-t^2)"}]}"#),
        &["extinction[0].expression", "ambiguous", "-(t^…)"],
    );
}

#[test]
fn an_underflowing_transmittance_stays_finite_and_warns() {
    let scene = Scene::parse(
        r#"{"length": 1.0, "extinction": [{"homogeneous": 900}], "majorant": {"constant": 1000}}"#,
        SceneFormat::Json,
    )
    .expect("valid");
    for method in [
        Method::Delta,
        Method::Ratio,
        Method::Analytic,
        Method::NextFlightRatio,
    ] {
        let (report, _) = run_report(
            &scene,
            method,
            &RunOptions::default(),
            2_000,
            1,
            None,
            Default::default(),
        )
        .expect("runs");
        assert!(report.transmittance.estimate.is_finite(), "{method}");
        assert_eq!(report.transmittance.exact, Some(0.0));
        assert!(report.variance.estimate.is_finite());
        assert!(
            report.warnings.iter().any(|w| w.contains("underflows")),
            "{method}: {:?}",
            report.warnings
        );
    }
}

#[test]
fn a_walk_that_would_outrun_the_cap_is_refused_up_front() {
    let scene = Scene::parse(
        r#"{"length": 1.0, "extinction": [{"homogeneous": 1}], "majorant": {"constant": 1e9}}"#,
        SceneFormat::Json,
    )
    .expect("valid");
    let error = run_report(
        &scene,
        Method::Ratio,
        &RunOptions::default(),
        10,
        1,
        None,
        Default::default(),
    )
    .unwrap_err()
    .to_string();
    assert_message(&error, &["ratio", "tentative collisions per walk", "cap"]);
    // Delta tracking stops at its first real collision: where its expected walk, ∫μ̄T, fits
    // under the cap it runs, and the walks that still hit the cap are counted and reported.
    // (Where even the expected walk passes the cap, it is refused like ratio tracking.)
    let scene = Scene::parse(
        r#"{"length": 1.0, "extinction": [{"homogeneous": 1}], "majorant": {"constant": 10}}"#,
        SceneFormat::Json,
    )
    .expect("valid");
    let options = RunOptions {
        cap: 8,
        ..RunOptions::default()
    };
    let (report, _) = run_report(
        &scene,
        Method::Delta,
        &options,
        1000,
        1,
        None,
        Default::default(),
    )
    .expect("runs");
    // ∫μ̄T = 10 (1 − e⁻¹) ≈ 6.3 tentative collisions on average; more than 8 now and then.
    assert!(report.capped_walks > 50, "{}", report.capped_walks);
    assert!(report.warnings.iter().any(|w| w.contains("hit the cap")));
    let refused = run_report(
        &scene,
        Method::Delta,
        &RunOptions {
            cap: 3,
            ..RunOptions::default()
        },
        1000,
        1,
        None,
        Default::default(),
    )
    .unwrap_err()
    .to_string();
    assert_message(
        &refused,
        &["delta", "tentative collisions per walk", "cap of 3"],
    );
}

#[test]
fn a_ray_too_long_for_the_cap_is_refused_up_front_under_a_fitted_grid() {
    // L = 1e308 with the default tight grid: `length · i` overflowed, the grid's edges became
    // infinite and ∫μ̄ NaN, which passed the cost check, and every walk ran to the cap.
    let scene = Scene::parse(
        r#"{"length": 1e308, "extinction": [{"homogeneous": 1e-300}]}"#,
        SceneFormat::Json,
    )
    .expect("a valid scene");
    let setup = scene.setup(&RunOptions::default()).expect("setup");
    assert!(
        setup.majorant_depth().is_finite(),
        "∫μ̄ = {}",
        setup.majorant_depth()
    );
    assert!(setup.majorant.edges().iter().all(|edge| edge.is_finite()));
    // (Residual ratio tracking needs no collision here: its control is all of μt.)
    for method in [Method::Ratio, Method::NextFlightRatio] {
        let start = std::time::Instant::now();
        let error = run_report(
            &scene,
            method,
            &RunOptions::default(),
            2_000,
            1,
            None,
            Default::default(),
        )
        .expect_err("refused")
        .to_string();
        assert!(
            error.contains("tentative collisions per walk"),
            "{method}: {error}"
        );
        assert!(
            start.elapsed().as_secs() < 5,
            "{method} took {:?}",
            start.elapsed()
        );
    }
}

#[test]
fn bad_lesson_files_name_the_step_and_the_field() {
    use nullscope_core::lesson::Lesson;
    let lesson = |step: &str| {
        format!(
            r#"{{"name": "x", "steps": [
                {{"title": "fine", "preset": "step", "method": "delta",
                  "text": "One. Two.", "task": "look"}},
                {step}]}}"#
        )
    };
    for (step, expected) in [
        (
            r#"{"title": "t", "preset": "nowhere", "method": "delta", "text": "A. B.", "task": "x"}"#,
            "steps[1].preset",
        ),
        (
            r#"{"title": "t", "preset": "step", "method": "woodcock", "text": "A. B.", "task": "x"}"#,
            "steps[1].method",
        ),
        (
            r#"{"title": "t", "preset": "step", "method": "delta", "text": "Only one.", "task": "x"}"#,
            "steps[1].text",
        ),
        (
            r#"{"title": "t", "preset": "step", "method": "spectral", "settings": {"scheme": "best"}, "text": "A. B.", "task": "x"}"#,
            "steps[1].settings.scheme",
        ),
        (
            r#"{"title": "t", "scene": {"length": -1, "extinction": [{"homogeneous": 1}]}, "method": "delta", "text": "A. B.", "task": "x"}"#,
            "steps[1].scene.length",
        ),
        (
            r#"{"title": "t", "preset": "step", "method": "delta", "text": "A. B.", "task": "x", "check": {"method": "nope"}}"#,
            "steps[1].check.method",
        ),
        (
            r#"{"title": "t", "preset": "step", "method": "delta", "text": "A. B.", "task": "x", "colour": 1}"#,
            "colour",
        ),
    ] {
        let message = Lesson::parse("test", &lesson(step), SceneFormat::Json)
            .err()
            .unwrap_or_else(|| panic!("accepted: {step}"))
            .to_string();
        assert!(message.contains(expected), "{step}: `{message}`");
        assert!(!message.contains('\n'), "{message}");
    }
}

#[test]
fn the_cap_bounds_a_walk_of_overlapping_volumes_over_all_its_components() {
    // Two components, each of which alone would run to the cap: together they stop at it.
    use nullscope_core::methods::{Method, RunOptions};
    use nullscope_core::scene::{Scene, SceneFormat};
    use nullscope_core::trace::NoTrace;
    use nullscope_core::walker::walk_rng;
    let scene = Scene::parse(
        // Each component is almost empty but for a peak of 1e6 at its end: its own grid's last
        // cell is 1e6 high, and a walk through it meets tens of thousands of null collisions.
        r#"{"length": 1, "extinction": [{"piecewise_linear": [[0, 0], [0.999, 0], [1, 1e6]]},
                                         {"piecewise_linear": [[0, 0], [0.999, 0], [1, 1e6]]}]}"#,
        SceneFormat::Json,
    )
    .expect("a valid scene");
    let options = RunOptions {
        cap: 500,
        allow_bias: true,
        ..RunOptions::default()
    };
    let prepared = scene
        .prepare(Method::Overlapping, &options)
        .expect("prepared");
    for walk_index in 0..20 {
        let walk = prepared.walk(&mut walk_rng(4, walk_index), &mut NoTrace);
        assert!(walk.capped, "walk {walk_index}");
        assert!(
            walk.tentative <= 500,
            "walk {walk_index}: {}",
            walk.tentative
        );
    }
}
