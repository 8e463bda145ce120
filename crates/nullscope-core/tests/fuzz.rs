//! Scenes at the edges of what a file can say: subnormal and huge values, long profiles, deep
//! expressions, huge grids, rays from 1e-300 to 1e308 long, chromatic values and lights. Every
//! case must end in `Ok` or a clear `Err`, within a bounded time, and never panic. A clear error
//! is one line that says what is wrong and where: the field of the scene (a path that exists in
//! the file), the line and column of a text, or the method and what it needs. An `Ok` scene must
//! be usable: it sets up, its exact `T(L)` is a probability, and some method walks it.
//!
//! Random texts through both parsers are checked here only (`properties.rs` keeps the scene
//! properties): `edge_texts_end_in_ok_or_a_clear_error` covers any text of up to 200 characters,
//! deep nesting, and presets with a typo.
//!
//! CI runs a few hundred cases; `NULLSCOPE_FUZZ_CASES=100000 cargo test --release -p
//! nullscope-core --test fuzz` runs a long fuzz (docs/tests.md).

use std::time::{Duration, Instant};

use nullscope_core::error::{MethodError, SceneError};
use nullscope_core::light::LightSpec;
use nullscope_core::medium::{AlbedoSpec, ComponentSpec};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::scene::{Preset, Scene, SceneFile, SceneFormat};
use nullscope_core::spectrum::{CHANNEL_NAMES, ChannelValue};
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

/// Checks that `shown`, an error's message, is one line that says something: not empty, no line
/// break, some words, and not a placeholder.
fn assert_one_line(shown: &str, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(!shown.trim().is_empty(), "{what}: an empty error");
    prop_assert!(
        !shown.contains(['\n', '\r']),
        "{what}: an error on more than one line: {shown:?}"
    );
    prop_assert!(
        shown.chars().any(char::is_alphabetic),
        "{what}: an error without words: {shown:?}"
    );
    prop_assert!(
        !shown.to_lowercase().contains("unknown error"),
        "{what}: an error that does not say what is wrong: {shown:?}"
    );
    Ok(())
}

fn is_number(text: &str) -> bool {
    !text.is_empty() && text.bytes().all(|byte| byte.is_ascii_digit())
}

/// What a parser's message says is wrong, without where: `None` unless it gives a position, as
/// `… at line 3 column 7` (serde_json, and ron past its lexer) or `3:7-3:9: …` (ron's lexer).
fn without_position(message: &str) -> Option<&str> {
    if let Some((what, at)) = message.rsplit_once(" at line ") {
        let (line, column) = at.split_once(" column ")?;
        return (is_number(line) && is_number(column)).then_some(what);
    }
    let (span, what) = message.split_once(": ")?;
    span.split('-')
        .all(|point| {
            point
                .split_once(':')
                .is_some_and(|(line, column)| is_number(line) && is_number(column))
        })
        .then_some(what)
}

/// Whether `field`, an error's path such as `extinction[1].piecewise_linear[3] (channel g)`, names
/// a value that `file` has: each step of the path is looked up in the file as JSON writes it.
fn names_a_field(file: &SceneFile, field: &str) -> bool {
    let path = match field.split_once(" (channel ") {
        Some((path, channel)) => {
            if !CHANNEL_NAMES
                .iter()
                .any(|name| channel.strip_suffix(')') == Some(*name))
            {
                return false;
            }
            path
        }
        None => field,
    };
    let Ok(root) = serde_json::to_value(file) else {
        return false;
    };
    let found = path.split('.').try_fold(&root, |value, step| {
        let mut parts = step.split('[');
        let mut value = value.get(parts.next()?)?;
        for index in parts {
            value = value.get(index.strip_suffix(']')?.parse::<usize>().ok()?)?;
        }
        Some(value)
    });
    found.is_some()
}

/// Checks that `error` is clear: one line that says where the problem is. A value out of range
/// names its field, which `file` (the scene file the text parsed into, if it did) has; a text
/// that does not parse into a scene file gets the parser's line and column.
fn assert_clear_scene_error(
    error: &SceneError,
    file: Option<&SceneFile>,
    what: &str,
) -> Result<(), TestCaseError> {
    let shown = error.to_string();
    assert_one_line(&shown, what)?;
    match (error, file) {
        (SceneError::Invalid { field, message }, Some(file)) => {
            prop_assert!(
                !message.trim().is_empty(),
                "{what}: says nothing of {field}"
            );
            prop_assert!(
                shown.starts_with(field.as_str()),
                "{what}: does not start with its field: {shown}"
            );
            prop_assert!(
                names_a_field(file, field),
                "{what}: `{field}` is not a field of the scene: {shown}"
            );
        }
        (SceneError::Invalid { .. }, None) => {
            return Err(TestCaseError::fail(format!(
                "{what}: a field error from a text that does not parse: {shown}"
            )));
        }
        (SceneError::Syntax { message }, None) => match without_position(message) {
            Some(wrong) => prop_assert!(
                wrong.chars().any(char::is_alphabetic),
                "{what}: a position but not what is wrong: {shown}"
            ),
            None => {
                return Err(TestCaseError::fail(format!(
                    "{what}: a syntax error without a position: {shown}"
                )));
            }
        },
        (SceneError::Syntax { .. }, Some(_)) => {
            return Err(TestCaseError::fail(format!(
                "{what}: a scene file that parsed is refused naming no field: {shown}"
            )));
        }
        // A kind of error this test does not know yet: it must be taught it.
        (other, _) => {
            return Err(TestCaseError::fail(format!(
                "{what}: an error of a kind this test does not check: {other:?}"
            )));
        }
    }
    Ok(())
}

/// Checks that `error`, `method`'s refusal of a valid scene, is one clear line that names the
/// method and what it needs, or the setting it is about.
fn assert_clear_method_error(method: Method, error: &MethodError) -> Result<(), TestCaseError> {
    let shown = error.to_string();
    let what = method.name();
    assert_one_line(&shown, what)?;
    let named = match error {
        MethodError::NotApplicable {
            method: named,
            requirement,
        } => {
            prop_assert!(
                !requirement.trim().is_empty(),
                "{what}: needs what? {shown}"
            );
            named
        }
        MethodError::NotBounding {
            method: named,
            what: majorant,
            intervals,
            ..
        } => {
            prop_assert!(
                !majorant.is_empty() && !intervals.is_empty(),
                "{what}: does not say which majorant fails where: {shown}"
            );
            named
        }
        MethodError::TooCostly { method: named, .. } => named,
        MethodError::Setting { field, message } => {
            prop_assert!(
                !field.is_empty() && !message.trim().is_empty(),
                "{what}: a setting error that names no setting: {shown}"
            );
            return Ok(());
        }
        MethodError::Unknown { name, .. } => {
            return Err(TestCaseError::fail(format!(
                "{what}: a method of the registry is unknown as `{name}`"
            )));
        }
        other => {
            return Err(TestCaseError::fail(format!(
                "{what}: an error of a kind this test does not check: {other:?}"
            )));
        }
    };
    prop_assert_eq!(*named, method.name(), "{}", shown);
    prop_assert!(
        shown.contains(&format!("`{}`", method.name())),
        "{what}: does not name the method: {shown}"
    );
    Ok(())
}

/// Parses `text` as `format` and checks that it ends in a usable scene or a clear error.
fn parse_clearly(text: &str, format: SceneFormat) -> Result<(), TestCaseError> {
    let what = format!(
        "{format:?} text {:?}",
        text.chars().take(80).collect::<String>()
    );
    match Scene::parse(text, format) {
        Ok(scene) => {
            let setup = scene.setup(&RunOptions::default());
            prop_assert!(
                setup.is_ok(),
                "{what}: parses but does not set up: {:?}",
                setup.err()
            );
        }
        Err(error) => {
            let file = SceneFile::parse(text, format).ok();
            assert_clear_scene_error(&error, file.as_ref(), &what)?;
        }
    }
    Ok(())
}

/// A preset's text, as JSON or RON, with a few characters at one place replaced by a few others:
/// a typo of someone editing a scene file.
fn edited_preset() -> impl Strategy<Value = String> {
    let presets: Vec<Preset> = Preset::all().collect();
    (
        prop::sample::select(presets),
        any::<bool>(),
        0.0..1.0f64,
        0usize..4,
        r#"[a-z0-9 ,:.\[\](){}"e-]{0,3}"#,
    )
        .prop_map(|(preset, ron, at, removed, inserted)| {
            let text = if ron {
                preset
                    .file()
                    .expect("a preset parses")
                    .to_text(SceneFormat::Ron)
            } else {
                preset.json.to_owned()
            };
            let chars: Vec<char> = text.chars().collect();
            let start = (chars.len() as f64 * at) as usize;
            let end = (start + removed).min(chars.len());
            chars[..start]
                .iter()
                .copied()
                .chain(inserted.chars())
                .chain(chars[end..].iter().copied())
                .collect()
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
/// capped walks of each that runs. A refusal must be clear; a valid scene must be usable.
fn walk_every_method(file: SceneFile) -> Result<(), TestCaseError> {
    let scene = match Scene::new(file.clone()) {
        Ok(scene) => scene,
        Err(error) => return assert_clear_scene_error(&error, Some(&file), "the scene"),
    };
    let options = RunOptions {
        cap: 2_000,
        allow_bias: true,
        ..RunOptions::default()
    };
    // Every option here is valid: a valid scene always sets up.
    let setup = scene
        .setup(&options)
        .map_err(|error| TestCaseError::fail(format!("a valid scene does not set up: {error}")))?;
    let setup = std::sync::Arc::new(setup);
    let reference = nullscope_core::References::new(&setup);
    prop_assert!(
        (0.0..=1.0).contains(&reference.transmittance()),
        "the exact T(L) of a valid scene is {} (τ = {})",
        reference.transmittance(),
        reference.optical_depth()
    );
    let mut walked = 0;
    for &method in Method::ALL {
        let prepared = match method.prepare(&setup) {
            Ok(prepared) => prepared,
            Err(error) => {
                assert_clear_method_error(method, &error)?;
                continue;
            }
        };
        if let Err(error) = prepared.check_with(&reference) {
            assert_clear_method_error(method, &error)?;
            continue;
        }
        for walk_index in 0..4 {
            let walk = if setup.is_chromatic() {
                prepared
                    .walk_rgb(&mut walk_rng(3, walk_index), &mut NoTrace)
                    .grey_summary()
            } else {
                prepared.walk(&mut walk_rng(3, walk_index), &mut NoTrace)
            };
            // A chromatic method of one channel walks three times.
            prop_assert!(walk.tentative <= 3 * options.cap, "{method}");
        }
        walked += 1;
    }
    // Ray marching at its default step L/64 takes 64 steps on any ray, so some method always runs.
    prop_assert!(walked > 0, "no method runs on a valid scene");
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
        1 => ".{0,200}",
        1 => (1usize..3000).prop_map(|depth| format!(
            r#"{{"length": 1, "extinction": [{{"expression": "{}t{}"}}]}}"#,
            "(".repeat(depth),
            ")".repeat(depth)
        )),
        1 => (1usize..2000).prop_map(|depth| format!(
            r#"{{"length": 1, "extinction": [{}{{"homogeneous": 1}}{}]}}"#,
            "[".repeat(depth),
            "]".repeat(depth)
        )),
        2 => edited_preset(),
    ]) {
        parse_clearly(&text, SceneFormat::Json)?;
        parse_clearly(&text, SceneFormat::Ron)?;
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

/// A small valid `.vol` file: 3×2×4 voxels of one channel over a box off the origin.
fn small_vol() -> Vec<u8> {
    use nullscope_core::grid::{DVec3, DensityGrid};
    let data = (0..24).map(|i| 0.25 + (i % 5) as f32).collect();
    let grid = DensityGrid::new(
        [3, 2, 4],
        1,
        DVec3::new(-1.0, 0.0, 0.5),
        DVec3::new(1.0, 1.0, 2.5),
        data,
    )
    .expect("a valid grid");
    nullscope_core::volume::vol_bytes(&grid)
}

/// A `.vol` file's bytes with a few of them changed, cut short or lengthened; or the header's
/// sizes, encoding and box set to edge values.
fn edited_vol() -> impl Strategy<Value = Vec<u8>> {
    let good = small_vol();
    let length = good.len();
    prop_oneof![
        prop::collection::vec((0..length, any::<u8>()), 1..6).prop_map({
            let good = good.clone();
            move |edits| {
                let mut bytes = good.clone();
                for (at, value) in edits {
                    bytes[at] = value;
                }
                bytes
            }
        }),
        (0..length + 8).prop_map({
            let good = good.clone();
            move |cut| {
                let mut bytes = good.clone();
                bytes.resize(cut, 0);
                bytes
            }
        }),
        (
            prop::sample::select(vec![8usize, 12, 16, 20, 4]),
            prop::sample::select(vec![0, -1, 1, 3, 65_536, i32::MAX, i32::MIN])
        )
            .prop_map(move |(at, value)| {
                let mut bytes = good.clone();
                bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
                bytes
            }),
        prop::collection::vec(any::<u8>(), 0..80),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(300),
        rng_seed: RngSeed::Fixed(2026),
        max_shrink_iters: 64,
        ..ProptestConfig::default()
    })]

    /// The `.vol` reader ends every file in a grid or one line of error, within its memory bound,
    /// and a grid it reads makes a ray's scene or a clear error.
    #[test]
    fn vol_files_end_in_a_grid_or_a_clear_error(bytes in edited_vol()) {
        use nullscope_core::grid::Ray;
        use nullscope_core::volume::{VolumeMajorant, parse_vol, scene_of_ray};
        match parse_vol(&bytes, 1 << 20) {
            Ok(grid) => {
                let base = Preset::default_file().expect("the default scene");
                let ray = Ray::parse("-2,0.3,0.7:2,0.6,2.2").expect("a ray");
                for majorant in [VolumeMajorant::Global, VolumeMajorant::Grid(4)] {
                    if let Err(error) = scene_of_ray(&grid, &ray, 1.0, majorant, &base) {
                        assert_one_line(&error.to_string(), "a ray's scene")?;
                    }
                }
            }
            Err(error) => assert_one_line(&error.to_string(), "a .vol error")?,
        }
    }
}
