//! Property tests: optical depth is additive, its inverse round-trips, tight grids bound, and no
//! scene makes anything panic. Random texts through the parsers are `fuzz.rs`'s
//! (`edge_texts_end_in_ok_or_a_clear_error`), which also checks that each error is clear.

use nullscope_core::majorant::{ControlSpec, Majorant, MajorantSpec, check_bound};
use nullscope_core::medium::{AlbedoSpec, ComponentSpec, Medium};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::scene::{Scene, SceneFile};
use nullscope_core::trace::{Event, NoTrace};
use nullscope_core::walker::walk_rng;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Sorted profile points on roughly `[−0.5, L + 0.5]`, with repeated `t` (jumps) now and then.
fn profile(length: f64) -> impl Strategy<Value = Vec<[f64; 2]>> {
    prop::collection::vec((0.0..1.0f64, 0.0..5.0f64, prop::bool::weighted(0.2)), 2..40).prop_map(
        move |raw| {
            let mut t = -0.5;
            let step = (length + 1.0) / raw.len() as f64;
            raw.into_iter()
                .map(|(dt, mu, jump)| {
                    if !jump {
                        t += dt * step * 2.0;
                    }
                    [t, mu]
                })
                .collect()
        },
    )
}

fn expression() -> impl Strategy<Value = String> {
    (0.05..2.0f64, 0.0..1.0f64, 0.5..8.0f64, 0usize..3).prop_map(|(a, b, c, kind)| match kind {
        0 => format!("{a} + {b}*{a}*sin({c}*t)"),
        1 => format!("{a}*exp(-((t - 1)^2)*{c}) + 0.01"),
        _ => format!("{a} + {b}*t^2"),
    })
}

fn medium() -> impl Strategy<Value = Medium> {
    (0.1..6.0f64).prop_flat_map(|length| {
        (
            Just(length),
            prop::collection::vec(profile(length), 0..3),
            prop::option::of(0.0..2.0f64),
            prop::option::of(expression()),
        )
            .prop_filter_map(
                "needs a component",
                |(length, profiles, homogeneous, expression)| {
                    let mut components: Vec<ComponentSpec> = profiles
                        .into_iter()
                        .map(ComponentSpec::PiecewiseLinear)
                        .collect();
                    components.extend(homogeneous.map(ComponentSpec::Homogeneous));
                    components.extend(expression.map(ComponentSpec::Expression));
                    Medium::new(length, &components, &AlbedoSpec::Constant(0.5)).ok()
                },
            )
    })
}

proptest! {
    // Fixed seeds: CI sees the same cases on every run (a failure is then reproducible).
    #![proptest_config(ProptestConfig {
        cases: 200,
        rng_seed: RngSeed::Fixed(2018),
        ..ProptestConfig::default()
    })]

    #[test]
    fn optical_depth_is_additive(medium in medium(), x in 0.0..1.0f64, y in 0.0..1.0f64, z in 0.0..1.0f64) {
        let length = medium.length();
        let mut points = [x * length, y * length, z * length];
        points.sort_by(f64::total_cmp);
        let [a, b, c] = points;
        let whole = medium.optical_depth(a, c);
        let parts = medium.optical_depth(a, b) + medium.optical_depth(b, c);
        let scale = medium.total_optical_depth().max(1.0);
        prop_assert!((whole - parts).abs() <= 1e-10 * scale, "{whole} vs {parts}");
        prop_assert!(medium.optical_depth(a, b) >= -1e-12 * scale);
    }

    #[test]
    fn the_inverse_round_trips(medium in medium(), x in 0.0..1.0f64) {
        let length = medium.length();
        let t = x * length;
        let tau = medium.optical_depth_to(t);
        let scale = medium.total_optical_depth().max(1.0);
        match medium.invert_optical_depth(tau) {
            // Where μt = 0 on an interval the inverse is its left end: compare depths, not t.
            Some(back) => {
                prop_assert!((0.0..=length).contains(&back));
                prop_assert!((medium.optical_depth_to(back) - tau).abs() <= 1e-9 * scale,
                    "t = {t}, τ = {tau}, back = {back}, τ(back) = {}", medium.optical_depth_to(back));
            }
            None => prop_assert!(tau >= medium.total_optical_depth() - 1e-9 * scale),
        }
        prop_assert_eq!(medium.invert_optical_depth(medium.total_optical_depth() + 1.0), None);
    }

    #[test]
    fn tight_grids_bound_piecewise_linear_media(medium in medium(), cells in 1usize..80) {
        prop_assume!(medium.is_piecewise_linear());
        let majorant = Majorant::fit(&medium, cells, 1.0);
        prop_assert!(majorant.fit_guaranteed);
        let check = check_bound(&medium, &majorant.function, false);
        prop_assert!(check.bounding, "{:?}", check.violations);
        let loose = Majorant::fit(&medium, cells, 0.5);
        let max = majorant.function.values().iter().copied().fold(0.0, f64::max);
        if max > 0.0 {
            prop_assert!(!check_bound(&medium, &loose.function, false).bounding);
        }
    }
}

/// Any finite or non-finite value, including the awkward ones.
fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e300),
        Just(1e-300),
        -10.0..10.0f64,
        0.0..1e6f64,
    ]
}

fn any_component() -> impl Strategy<Value = ComponentSpec> {
    prop_oneof![
        any_number().prop_map(ComponentSpec::Homogeneous),
        prop::collection::vec([any_number(), any_number()], 0..6)
            .prop_map(ComponentSpec::PiecewiseLinear),
        prop_oneof![
            Just("1 + 0.8*sin(6*t)".to_owned()),
            Just("0/0".to_owned()),
            Just("log(t)".to_owned()),
            Just("1e308*1e308".to_owned()),
            Just("((".to_owned()),
            Just("-t^2".to_owned()),
            "[a-z0-9+*/^() .-]{0,12}",
        ]
        .prop_map(ComponentSpec::Expression),
    ]
}

fn any_scene() -> impl Strategy<Value = SceneFile> {
    (
        any_number(),
        prop::collection::vec(any_component(), 0..4),
        prop_oneof![
            any_number().prop_map(AlbedoSpec::Constant),
            prop::collection::vec(any_number(), 0..4).prop_map(AlbedoSpec::PerComponent),
        ],
        prop_oneof![
            any_number().prop_map(MajorantSpec::Constant),
            (0usize..70, any_number())
                .prop_map(|(cells, scale)| MajorantSpec::Grid { cells, scale }),
            prop::collection::vec(any_number(), 0..6).prop_map(MajorantSpec::Cells),
        ],
        prop_oneof![
            Just(ControlSpec::Minimum),
            any_number().prop_map(ControlSpec::Constant),
            prop::collection::vec(any_number(), 0..6).prop_map(ControlSpec::Cells),
        ],
    )
        .prop_map(
            |(length, extinction, albedo, majorant, control)| SceneFile {
                name: "random".into(),
                length,
                extinction,
                albedo,
                majorant,
                control,
                light: None,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        rng_seed: RngSeed::Fixed(2014),
        ..ProptestConfig::default()
    })]

    #[test]
    fn no_scene_makes_anything_panic(file in any_scene(), allow_bias in any::<bool>()) {
        let Ok(scene) = Scene::new(file) else { return Ok(()); };
        let options = RunOptions { cap: 2_000, allow_bias, ..RunOptions::default() };
        let Ok(setup) = scene.setup(&options) else { return Ok(()); };
        let setup = std::sync::Arc::new(setup);
        let reference = nullscope_core::References::new(&setup);
        for &method in Method::ALL {
            let Ok(prepared) = method.prepare(&setup) else { continue; };
            let _ = prepared.expected(&reference);
            if prepared.check().is_err() {
                continue;
            }
            for walk_index in 0..8 {
                let mut rng = walk_rng(9, walk_index);
                let result = prepared.walk(&mut rng, &mut NoTrace);
                prop_assert!(result.tentative <= options.cap);
                let mut events: Vec<Event> = Vec::new();
                let mut rng = walk_rng(9, walk_index);
                let traced = prepared.walk(&mut rng, &mut events);
                // The trace goes through the same handler: the same walk, the same numbers.
                prop_assert_eq!(traced.tentative, result.tentative);
                prop_assert!(traced.estimate.to_bits() == result.estimate.to_bits()
                    || (traced.estimate.is_nan() && result.estimate.is_nan()));
            }
        }
    }
}

/// Every method has a title that the app's toolbar shows, its own, and unlike its command-line
/// name written out (with spaces) wherever the name is an abbreviation.
#[test]
fn every_method_has_its_own_title() {
    let mut titles = std::collections::BTreeSet::new();
    for &method in nullscope_core::methods::Method::ALL {
        let info = method.info();
        assert!(!info.title.trim().is_empty(), "{}", info.name);
        assert!(
            info.title.contains(' '),
            "{}: the title {:?} is a word, not what it is",
            info.name,
            info.title
        );
        assert!(titles.insert(info.title), "{}: title repeated", info.name);
    }
}
