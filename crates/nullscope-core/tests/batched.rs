//! The batched kernels (`Method::run_batch`, walks side by side in lanes) give every walk the
//! same result, to the bit, as the walk-by-walk path that the app animates and traces.

mod common;

use std::sync::Arc;

use common::{prepare, preset, scene_from_json};
use nullscope_core::methods::{Method, RunOptions, Setup, WalkResult, WalkSink};
use nullscope_core::scene::Scene;
use nullscope_core::trace::NoTrace;
use nullscope_core::walker::walk_rng;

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
        assert_eq!(
            batched.estimate.to_bits(),
            walked.estimate.to_bits(),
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
        assert_eq!(batched.sample, walked.sample, "{method}, walk {walk_index}");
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
    ]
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

#[test]
fn grid_majorants_run_walk_by_walk() {
    let scene = scene_from_json(
        r#"{"name": "grid", "length": 2.0,
            "extinction": [{"piecewise_linear": [[0, 0.5], [1, 2.0], [2, 0.5]]}],
            "majorant": {"grid": {"cells": 8, "scale": 1.0}}}"#,
    );
    let setup = Arc::new(scene.setup(&RunOptions::default()).expect("setup"));
    let (batched, _) = compare(Method::Ratio, &setup, 1, 0, 100);
    assert!(
        !batched,
        "a grid majorant took the constant-majorant kernel"
    );
}
