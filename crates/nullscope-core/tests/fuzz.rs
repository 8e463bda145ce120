//! Scenes at the edges of what a file can say: subnormal and huge values, long profiles, deep
//! expressions, huge grids, rays from 1e-300 to 1e308 long, chromatic values and lights. Every
//! case must end in `Ok` or a clear `Err`, within a bounded time, and never panic.
//!
//! CI runs a few hundred cases; `NULLSCOPE_FUZZ_CASES=100000 cargo test --release -p
//! nullscope-core --test fuzz` runs a long fuzz (README, "Tests").

use std::time::{Duration, Instant};

use nullscope_core::light::LightSpec;
use nullscope_core::medium::{AlbedoSpec, ComponentSpec};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::scene::{Scene, SceneFile, SceneFormat};
use nullscope_core::spectrum::ChannelValue;
use nullscope_core::trace::NoTrace;
use nullscope_core::walker::walk_rng;
use nullscope_core::{ControlSpec, MajorantSpec};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Cases per property: `NULLSCOPE_FUZZ_CASES`, or `default`.
fn cases(default: u32) -> u32 {
    std::env::var("NULLSCOPE_FUZZ_CASES")
        .ok()
        .and_then(|text| text.parse().ok())
        .unwrap_or(default)
}

/// The longest one case may take (scene, setup, references, checks and a few capped walks of
/// every method), with a wide margin for a slow, busy machine: 20 s in a release build, where the
/// slowest cases (grids of 2^20 cells) take 2–5 s; a debug build runs them about five times
/// slower.
const CASE_TIME: Duration = Duration::from_secs(if cfg!(debug_assertions) { 90 } else { 20 });

/// Numbers at the edges of `f64`, and ordinary ones.
fn edge_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::MIN_POSITIVE * f64::EPSILON), // the smallest subnormal
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
        Just(1e-10),
        Just(0.0),
        Just(1.0),
        Just(1e10),
        Just(1e300),
        Just(1e308),
        Just(f64::MAX),
        Just(-1.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        0.0..10.0f64,
    ]
}

/// Ray lengths from 1e-300 to 1e308.
fn edge_length() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(1e-300),
        Just(1e-10),
        Just(4.0),
        Just(1e10),
        Just(1e300),
        Just(1e308),
        (-300.0..308.0f64).prop_map(|exponent| 10f64.powf(exponent)),
    ]
}

/// A profile of `n` points over `[0, length]`.
fn profile(length: f64, n: usize, value: f64) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let t = length * i as f64 / (n - 1).max(1) as f64;
            [t, value * (1.0 + 0.5 * (i % 7) as f64)]
        })
        .collect()
}

fn edge_component(length: f64) -> impl Strategy<Value = ComponentSpec> {
    prop_oneof![
        edge_number().prop_map(ComponentSpec::Homogeneous),
        (2usize..2000, edge_number())
            .prop_map(move |(n, value)| ComponentSpec::PiecewiseLinear(profile(length, n, value))),
        (edge_number(), edge_number(), edge_number())
            .prop_map(|(r, g, b)| ComponentSpec::HomogeneousRgb([r, g, b])),
        prop_oneof![
            Just("1 + 0.8*sin(6*t)".to_owned()),
            Just("exp(t)".to_owned()),
            Just("1e300*t".to_owned()),
            Just("t^t^t".to_owned()),
            (1usize..400).prop_map(|depth| format!("{}t{}", "(".repeat(depth), ")".repeat(depth))),
            "[a-z0-9+*/^() .-]{0,24}",
        ]
        .prop_map(ComponentSpec::Expression),
    ]
}

fn edge_scene() -> impl Strategy<Value = SceneFile> {
    edge_length().prop_flat_map(|length| {
        (
            prop::collection::vec(edge_component(length), 1..3),
            prop_oneof![
                edge_number().prop_map(AlbedoSpec::Constant),
                (edge_number(), edge_number()).prop_map(|(a, b)| AlbedoSpec::PerComponentRgb(
                    vec![
                        ChannelValue::Channels(vec![a, b, 0.5]),
                        ChannelValue::Grey(a)
                    ]
                )),
            ],
            prop_oneof![
                edge_number().prop_map(MajorantSpec::Constant),
                (
                    // Grids of 2^20 cells take seconds to fit and check: one grid in a
                    // hundred, so that a long run of 10^5 cases takes minutes, not hours.
                    prop_oneof![
                        40 => Just(1usize),
                        40 => Just(64),
                        1 => Just(1 << 20),
                        20 => Just(1_000_000_000),
                    ],
                    edge_number()
                )
                    .prop_map(|(cells, scale)| MajorantSpec::Grid { cells, scale }),
            ],
            prop_oneof![
                Just(ControlSpec::Minimum),
                edge_number().prop_map(ControlSpec::Constant)
            ],
            prop::option::of((edge_number(), edge_number(), edge_number()).prop_map(
                |(at, distance, intensity)| LightSpec {
                    at,
                    distance,
                    intensity,
                    pdf: None,
                },
            )),
        )
            .prop_map(
                move |(extinction, albedo, majorant, control, light)| SceneFile {
                    name: "edge".into(),
                    length,
                    extinction,
                    albedo,
                    majorant,
                    control,
                    light,
                },
            )
    })
}

/// Runs one scene as the command line would, and checks that it ended, `Ok` or `Err`, within
/// [`CASE_TIME`] (an early `Err` included: a refusal that takes minutes is a hang to the user).
fn exercise(file: SceneFile) -> Result<(), TestCaseError> {
    let summary = format!(
        "length {:e}, majorant {}, extinction {}",
        file.length,
        format!("{:?}", file.majorant)
            .chars()
            .take(60)
            .collect::<String>(),
        format!("{:?}", file.extinction)
            .chars()
            .take(120)
            .collect::<String>(),
    );
    let start = Instant::now();
    let result = walk_every_method(file);
    let elapsed = start.elapsed();
    if elapsed > Duration::from_secs(2) {
        eprintln!("slow case: {elapsed:?}: {summary}");
    }
    prop_assert!(elapsed < CASE_TIME, "a case took {elapsed:?}: {summary}");
    result
}

/// Builds the scene and its setup, checks every method against the references, and takes a few
/// capped walks of each that runs.
fn walk_every_method(file: SceneFile) -> Result<(), TestCaseError> {
    let Ok(scene) = Scene::new(file) else {
        return Ok(());
    };
    let options = RunOptions {
        cap: 2_000,
        allow_bias: true,
        ..RunOptions::default()
    };
    let Ok(setup) = scene.setup(&options) else {
        return Ok(());
    };
    let setup = std::sync::Arc::new(setup);
    let reference = nullscope_core::Reference::new(&setup);
    for &method in Method::ALL {
        let Ok(prepared) = method.prepare(&setup) else {
            continue;
        };
        if prepared.check_with(&reference).is_err() {
            continue;
        }
        for walk_index in 0..4 {
            let walk = if setup.is_chromatic() {
                prepared
                    .walk_spectral(&mut walk_rng(3, walk_index), &mut NoTrace)
                    .grey_summary()
            } else {
                prepared.walk(&mut walk_rng(3, walk_index), &mut NoTrace)
            };
            // A chromatic method of one channel walks three times.
            prop_assert!(walk.tentative <= 3 * options.cap, "{method}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(200),
        rng_seed: RngSeed::Fixed(2026),
        max_shrink_iters: 64,
        ..ProptestConfig::default()
    })]

    #[test]
    fn edge_scenes_end_in_ok_or_a_clear_error(file in edge_scene()) {
        exercise(file)?;
    }

    #[test]
    fn edge_texts_end_in_ok_or_a_clear_error(text in prop_oneof![
        ".{0,200}",
        (1usize..3000).prop_map(|depth| format!(
            r#"{{"length": 1, "extinction": [{{"expression": "{}t{}"}}]}}"#,
            "(".repeat(depth),
            ")".repeat(depth)
        )),
        (1usize..2000).prop_map(|depth| format!(
            r#"{{"length": 1, "extinction": [{}{{"homogeneous": 1}}{}]}}"#,
            "[".repeat(depth),
            "]".repeat(depth)
        )),
    ]) {
        let _ = Scene::parse(&text, SceneFormat::Json);
        let _ = Scene::parse(&text, SceneFormat::Ron);
    }
}

#[test]
fn twenty_thousand_nested_parentheses_are_an_error_not_a_stack_overflow() {
    let text = format!(
        r#"{{"length": 1, "extinction": [{{"expression": "{}t{}"}}]}}"#,
        "(".repeat(20_000),
        ")".repeat(20_000)
    );
    let error = Scene::parse(&text, SceneFormat::Json)
        .expect_err("refused")
        .to_string();
    assert!(error.contains("extinction[0].expression"), "{error}");
    assert!(!error.contains('\n'), "{error}");
}

#[test]
fn a_hundred_thousand_point_profile_runs() {
    let file = SceneFile {
        name: "long profile".into(),
        length: 4.0,
        extinction: vec![ComponentSpec::PiecewiseLinear(profile(4.0, 100_000, 0.2))],
        albedo: AlbedoSpec::Constant(0.5),
        majorant: MajorantSpec::default(),
        control: ControlSpec::Minimum,
        light: None,
    };
    let start = Instant::now();
    exercise(file).expect("runs");
    assert!(start.elapsed() < CASE_TIME);
}

#[test]
fn an_expression_too_fast_to_integrate_is_refused_in_bounded_time() {
    // sin(6t) on a ray of 1e10 turns about 10^10 times: its optical depth table cannot converge,
    // and bisecting every piece to the end took 21 s before the budget.
    let start = Instant::now();
    let error = Scene::parse(
        r#"{"length": 1e10, "extinction": [{"expression": "1 + 0.8*sin(6*t)"}]}"#,
        SceneFormat::Json,
    )
    .expect_err("refused")
    .to_string();
    assert!(error.contains("extinction[0].expression"), "{error}");
    assert!(error.contains("varies too fast to integrate"), "{error}");
    assert!(start.elapsed() < CASE_TIME, "{:?}", start.elapsed());
}

#[test]
fn a_billion_cell_grid_is_refused_naming_the_field() {
    let text = r#"{"length": 1, "extinction": [{"homogeneous": 1}],
                   "majorant": {"grid": {"cells": 1000000000, "scale": 1}}}"#;
    let error = Scene::parse(text, SceneFormat::Json)
        .expect_err("refused")
        .to_string();
    assert!(error.contains("majorant.grid.cells"), "{error}");
}

#[test]
fn a_walk_that_would_run_to_the_cap_every_time_is_refused_up_front() {
    // μt = 1e-300 on a ray of 1e308 under μ̄ = 2: delta tracking expects ∫μ̄T = 2e300 tentative
    // collisions, every walk would stop at the cap, each after about a second.
    let scene = Scene::parse(
        r#"{"length": 1e308, "extinction": [{"homogeneous": 1e-300}],
            "majorant": {"constant": 2}}"#,
        SceneFormat::Json,
    )
    .expect("a valid scene");
    let start = Instant::now();
    for method in [Method::Delta, Method::NextFlightDelta, Method::Ratio] {
        let error = nullscope_core::report::run_report(
            &scene,
            method,
            &RunOptions::default(),
            1000,
            1,
            None,
            Default::default(),
        )
        .err()
        .unwrap_or_else(|| panic!("{method} ran"))
        .to_string();
        assert!(
            error.contains("tentative collisions per walk"),
            "{method}: {error}"
        );
    }
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
}
