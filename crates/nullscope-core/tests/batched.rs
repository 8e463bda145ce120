//! The batched kernels (`Method::run_batch`, walks side by side in lanes) give every walk the
//! same result, to the bit, as the walk-by-walk path that the app animates and traces, under a
//! constant majorant (through an expression, within the compiled program's tolerance); under a grid they invert the majorant's optical depth, and are held to the
//! exact answers (4σ and KS).

mod common;

use std::sync::Arc;

use common::{assert_within_4_sigma, ks_critical, ks_statistic, prepare, preset, scene_from_json};
use nullscope_core::methods::{FreePathSample, Method, RunOptions, Setup, WalkResult, WalkSink};
use nullscope_core::scene::Scene;
use nullscope_core::stats::Welford;
use nullscope_core::trace::NoTrace;
use nullscope_core::walker::walk_rng;

/// How far a batched walk through an expression medium may be from the walker's, relative: the
/// compiled program's tolerance, carried through a walk's products.
const EXPRESSION_TOLERANCE: f64 = 1e-8;

/// Collects every walk a batched kernel hands over, by walk index.
struct Collect {
    first: u64,
    results: Vec<Option<WalkResult>>,
}

impl WalkSink for Collect {
    fn walk_ended(&mut self, walk_index: u64, result: &WalkResult) {
        let slot = &mut self.results[(walk_index - self.first) as usize];
        assert!(slot.is_none(), "walk {walk_index} ended twice");
        *slot = Some(*result);
    }
}

/// Runs `count` walks from `first` in the batched kernel and walk by walk, and checks that both
/// give the same results. Returns whether the method has a batched kernel for this setup, and
/// how many walks hit the cap.
fn compare(method: Method, setup: &Arc<Setup>, seed: u64, first: u64, count: u64) -> (bool, u64) {
    // A piecewise-linear medium is looked up as the walker looks it up: the same to the bit. An
    // expression is evaluated over lane vectors by its compiled program, within its tolerance of
    // exmex's value; a decision could flip only where `u μ̄` falls within that of `μt`.
    let exact_lookups = setup
        .media()
        .grey()
        .expect("a grey setup")
        .is_piecewise_linear();
    let prepared = prepare(method, setup);
    let mut collect = Collect {
        first,
        results: vec![None; count as usize],
    };
    if !prepared.run_batch(seed, first..first + count, &mut collect) {
        assert!(collect.results.iter().all(Option::is_none), "ran walks");
        return (false, 0);
    }
    let mut capped = 0;
    for (offset, batched) in collect.results.iter().enumerate() {
        let walk_index = first + offset as u64;
        let batched = batched.unwrap_or_else(|| panic!("{method}: walk {walk_index} never ended"));
        let walked = prepared.walk(&mut walk_rng(seed, walk_index), &mut NoTrace);
        let close = |a: f64, b: f64| {
            if exact_lookups {
                a.to_bits() == b.to_bits()
            } else {
                (a - b).abs() <= EXPRESSION_TOLERANCE * b.abs().max(1e-12)
            }
        };
        assert!(
            close(batched.estimate, walked.estimate),
            "{method}, walk {walk_index}: {} against {}",
            batched.estimate,
            walked.estimate
        );
        assert_eq!(
            batched.tentative, walked.tentative,
            "{method}, walk {walk_index}"
        );
        assert_eq!(
            batched.lookups, walked.lookups,
            "{method}, walk {walk_index}"
        );
        assert_eq!(batched.capped, walked.capped, "{method}, walk {walk_index}");
        match (batched.sample, walked.sample) {
            (Some(a), Some(b)) => {
                assert_eq!(a.event, b.event, "{method}, walk {walk_index}");
                assert!(close(a.distance, b.distance), "{method}, walk {walk_index}");
                assert!(close(a.weight, b.weight), "{method}, walk {walk_index}");
            }
            (a, b) => assert_eq!(a, b, "{method}, walk {walk_index}"),
        }
        capped += u64::from(walked.capped);
    }
    (true, capped)
}

fn scenes() -> Vec<(&'static str, Scene)> {
    vec![
        ("homogeneous", preset("homogeneous")),
        ("step", preset("step")),
        ("loose-majorant", preset("loose-majorant")),
        ("non-bounding", preset("non-bounding")),
        // An expression medium: its lookups go through the expression.
        ("smooth-cloud", preset("smooth-cloud")),
        // Evenly spread points (the direct index) under a constant majorant.
        (
            "sampled",
            scene_from_json(
                r#"{"name": "sampled", "length": 3.0,
                    "extinction": [{"piecewise_linear": [[0, 0.5], [0.5, 1.5], [1, 0.2],
                        [1.5, 2.0], [2, 1.0], [2.5, 0.1], [3, 0.7]]}],
                    "majorant": {"constant": 2.5}, "control": {"constant": 0.4}}"#,
            ),
        ),
        // Profiles whose lines are too large for the cache, so that the kernel prefetches
        // each step's lookups: evenly spread points (the direct index) and smoothly unevenly
        // spread ones (the warped index).
        ("long, even", long_scene(false)),
        ("long, graded", long_scene(true)),
    ]
}

/// A profile of 40 000 points on `[0, 4]` between 0.2 and 1.8 under μ̄ = 2: evenly spread, or
/// `graded` (their spacing varies smoothly by a factor of 1.9).
fn long_scene(graded: bool) -> Scene {
    const POINTS: usize = 40_000;
    let points: Vec<String> = (0..POINTS)
        .map(|i| {
            let x = i as f64 / (POINTS - 1) as f64;
            let x = if graded {
                x + 0.3 * (std::f64::consts::TAU * x).sin() / std::f64::consts::TAU
            } else {
                x
            };
            let detail = (i as f64 * 0.618_033_988_75).fract() - 0.5;
            let mu = (1.0 + 0.5 * (6.8 * x).sin() + 0.5 * detail).clamp(0.2, 1.8);
            format!("[{:?}, {mu:?}]", 4.0 * x)
        })
        .collect();
    scene_from_json(&format!(
        r#"{{"name": "long", "length": 4.0,
            "extinction": [{{"piecewise_linear": [{}]}}],
            "majorant": {{"constant": 2.0}}, "control": {{"constant": 0.4}}}}"#,
        points.join(", ")
    ))
}

/// The methods that run in the lane kernel under a constant majorant.
const LANE_METHODS: [Method; 4] = [
    Method::Ratio,
    Method::ResidualRatio,
    Method::Delta,
    Method::WeightedDelta,
];

#[test]
fn lanes_match_walk_by_walk_to_the_bit() {
    for (name, scene) in scenes() {
        let setup = Arc::new(scene.setup(&RunOptions::default()).expect("setup"));
        // Every expression of these scenes runs compiled in the kernel.
        for component in setup.media().grey().expect("a grey setup").components() {
            if let nullscope_core::medium::Component::Expression(expression) = component {
                assert!(expression.is_compiled(), "{name}: {}", expression.text());
            }
        }
        for method in LANE_METHODS {
            if prepare(method, &setup).check().is_err() {
                continue;
            }
            // Fewer walks than lanes, an odd count, and a range that does not start at 0.
            for (first, count) in [(0, 1), (5, 3), (0, 9), (1000, 4321)] {
                let (batched, _) = compare(method, &setup, 17, first, count);
                assert!(batched, "{method} on {name} has no batched kernel");
            }
        }
    }
}

#[test]
fn capped_walks_match_walk_by_walk() {
    // A cap of 3 on walks of about 5.6 tentative collisions: most walks are capped.
    let options = RunOptions {
        cap: 3,
        ..RunOptions::default()
    };
    // `Prepared::check` would refuse this setup (the expected cost passes the cap); the kernel
    // runs it anyway, as the cap is its last guard, and has to agree.
    let setup = Arc::new(preset("loose-majorant").setup(&options).expect("setup"));
    assert!(prepare(Method::Ratio, &setup).check().is_err());
    let (batched, capped) = compare(Method::Ratio, &setup, 3, 0, 2000);
    assert!(batched);
    assert!(capped > 1000, "only {capped} of 2000 walks were capped");
    // Free-path walks end early at a real collision: fewer are capped, but some are.
    for method in [Method::Delta, Method::WeightedDelta] {
        let (batched, capped) = compare(method, &setup, 3, 0, 2000);
        assert!(batched, "{method}");
        assert!(
            capped > 100,
            "{method}: only {capped} of 2000 walks were capped"
        );
    }
}

/// Weighted delta tracking under a majorant that does not bound: weights of both signs, in the
/// kernel as walk by walk (the check warns, and the walks run).
#[test]
fn weighted_delta_lanes_match_under_a_non_bounding_majorant() {
    let setup = Arc::new(
        preset("non-bounding")
            .setup(&RunOptions::default())
            .expect("setup"),
    );
    assert!(prepare(Method::WeightedDelta, &setup).check().is_ok());
    let (batched, _) = compare(Method::WeightedDelta, &setup, 5, 0, 5000);
    assert!(batched);
    let prepared = prepare(Method::WeightedDelta, &setup);
    let negative = (0..5000)
        .filter(|&walk_index| {
            let walk = prepared.walk(&mut walk_rng(5, walk_index), &mut NoTrace);
            walk.sample.is_some_and(|sample| sample.weight < 0.0)
        })
        .count();
    assert!(negative > 0, "no walk carried a negative weight");
}

/// Runs `walks` of `method` from walk 0 in the batched kernel; `None` when it has none for this
/// setup.
fn batched(method: Method, setup: &Arc<Setup>, seed: u64, walks: u64) -> Option<Vec<WalkResult>> {
    let prepared = prepare(method, setup);
    let mut collect = Collect {
        first: 0,
        results: vec![None; walks as usize],
    };
    if !prepared.run_batch(seed, 0..walks, &mut collect) {
        return None;
    }
    Some(
        collect
            .results
            .into_iter()
            .map(|result| result.expect("every walk ended"))
            .collect(),
    )
}

/// A grid with a cell of zero majorant where the medium is empty, an uneven profile and a ray
/// that the cells cut unevenly: the kernel's inversion of the optical depth is held to the exact
/// answers, as the walker's crossing of cells is.
fn grid_scene() -> Scene {
    scene_from_json(
        r#"{"name": "grid", "length": 3.0,
            "extinction": [{"piecewise_linear": [[0, 0.5], [0.9, 2.5], [1.0, 0.0], [2.0, 0.0],
                [2.0, 1.2], [3, 0.3]]}],
            "majorant": {"grid": {"cells": 12, "scale": 1.0}}}"#,
    )
}

/// A grid over a step with a control below `μt` everywhere, for residual ratio tracking.
fn controlled_grid_scene() -> Scene {
    scene_from_json(
        r#"{"name": "controlled grid", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0, 0.5], [1, 0.5], [1, 3.0], [2.5, 3.0],
                [2.5, 0.2], [4, 0.2]]}],
            "majorant": {"grid": {"cells": 7, "scale": 1.1}},
            "control": {"constant": 0.15}}"#,
    )
}

#[test]
fn grid_majorants_run_in_the_kernel_and_agree_with_the_exact_answers() {
    let setup = Arc::new(grid_scene().setup(&RunOptions::default()).expect("setup"));
    assert!(setup.majorant.values().len() == 12);
    assert!(
        setup.majorant.values().contains(&0.0),
        "no empty cell: {:?}",
        setup.majorant.values()
    );
    let reference = nullscope_core::exact::Reference::new(&setup).expect("a grey setup");
    let exact = reference.transmittance;
    let depth = setup.majorant.integral();
    let walks = 200_000;
    let controlled = Arc::new(
        controlled_grid_scene()
            .setup(&RunOptions::default())
            .expect("setup"),
    );
    let controlled_exact = nullscope_core::exact::Reference::new(&controlled)
        .expect("a grey setup")
        .transmittance;
    let residual = batched(Method::ResidualRatio, &controlled, 29, walks)
        .expect("residual ratio on a grid takes the kernel");
    let mut estimate = Welford::default();
    for result in &residual {
        estimate.push(result.estimate);
    }
    assert_within_4_sigma(
        "residual-ratio on a grid: T(L)",
        &estimate,
        controlled_exact,
    );
    for method in LANE_METHODS {
        if method == Method::ResidualRatio {
            continue;
        }
        assert!(prepare(method, &setup).check().is_ok(), "{method}");
        let results = batched(method, &setup, 23, walks)
            .unwrap_or_else(|| panic!("{method}: a grid took the walker"));
        let mut estimate = Welford::default();
        let mut tentative = Welford::default();
        for result in &results {
            estimate.push(result.estimate);
            tentative.push(f64::from(result.tentative));
            assert_eq!(result.lookups, result.tentative, "{method}");
            assert!(!result.capped, "{method}");
        }
        assert_within_4_sigma(&format!("{method} on a grid: T(L)"), &estimate, exact);
        // Tentative collisions per walk: every one of the majorant for ratio tracking (a
        // Poisson count of mean ∫μ̄), those before the real collision for delta tracking (∫μ̄T).
        match method {
            Method::Ratio => assert_within_4_sigma("ratio: tentative", &tentative, depth),
            Method::Delta => assert_within_4_sigma(
                "delta: tentative",
                &tentative,
                reference.majorant_times_transmittance,
            ),
            _ => {}
        }
        if method == Method::Delta {
            let samples: Vec<FreePathSample> = results
                .iter()
                .map(|result| result.sample.expect("a free-path sample"))
                .collect();
            // No collision in the empty stretch [1, 2), where the majorant is zero.
            assert!(
                samples
                    .iter()
                    .filter(|sample| sample.event.is_real())
                    .all(|sample| !(1.0..2.0).contains(&sample.distance)),
                "a real collision where μt = 0"
            );
            let statistic = ks_statistic(&samples, |t| {
                nullscope_core::exact::cdf(setup.media().grey().expect("a grey setup"), t)
            });
            let critical = ks_critical(samples.len());
            assert!(
                statistic < critical,
                "delta on a grid: KS {statistic} ≥ {critical}"
            );
        }
    }
    // The walker and the kernel see the same setup: a grid too large for the depth guide takes
    // the walker.
    let huge = scene_from_json(
        r#"{"name": "huge grid", "length": 1.0,
            "extinction": [{"piecewise_linear": [[0, 0.5], [1, 2.0]]}],
            "majorant": {"grid": {"cells": 5000, "scale": 1.0}}}"#,
    );
    let setup = Arc::new(huge.setup(&RunOptions::default()).expect("setup"));
    assert!(batched(Method::Ratio, &setup, 1, 10).is_none());
}
