//! Helpers shared by the statistical tests.
#![allow(dead_code)]

use std::sync::Arc;

use nullscope_core::methods::{FreePathSample, Method, Prepared, RunOptions, Setup};
use nullscope_core::scene::{Preset, Scene, SceneFile, SceneFormat};
use nullscope_core::stats::{Accumulator, Welford, run_parallel};
use nullscope_core::trace::NoTrace;
use nullscope_core::walker::walk_rng;

/// Walks per statistical check: the issue asks for N ≥ 10⁵.
pub const WALKS: u64 = 100_000;

/// The preset `id` as a validated scene.
pub fn preset(id: &str) -> Scene {
    Preset::find(id)
        .unwrap_or_else(|| panic!("no preset {id}"))
        .scene()
        .unwrap_or_else(|error| panic!("preset {id}: {error}"))
}

/// A scene from JSON text.
pub fn scene_from_json(json: &str) -> Scene {
    Scene::new(SceneFile::parse(json, SceneFormat::Json).expect("parses")).expect("valid")
}

/// The setup of a scene with default options.
pub fn setup(scene: &Scene) -> Arc<Setup> {
    Arc::new(scene.setup(&RunOptions::default()).expect("setup"))
}

/// `method` prepared on `setup`.
pub fn prepare(method: Method, setup: &Arc<Setup>) -> Prepared {
    method
        .prepare(setup)
        .unwrap_or_else(|error| panic!("{method}: {error}"))
}

/// Runs `walks` walks in parallel.
pub fn run(method: Method, setup: &Arc<Setup>, seed: u64, walks: u64) -> Accumulator {
    run_parallel(&prepare(method, setup), seed, walks, 64)
}

/// Runs walks one by one, keeping every free-path sample and the per-walk cost statistics.
pub struct Detailed {
    /// The free-path samples, in walk order.
    pub samples: Vec<FreePathSample>,
    /// Per-walk estimates of T(L).
    pub estimate: Welford,
    /// Per-walk tentative-collision counts.
    pub tentative: Welford,
    /// Per-walk lookup counts.
    pub lookups: Welford,
}

/// Runs `walks` walks of `method` sequentially and keeps the details.
pub fn run_detailed(method: Method, setup: &Arc<Setup>, seed: u64, walks: u64) -> Detailed {
    let prepared = prepare(method, setup);
    let mut detailed = Detailed {
        samples: Vec::with_capacity(walks as usize),
        estimate: Welford::default(),
        tentative: Welford::default(),
        lookups: Welford::default(),
    };
    for walk_index in 0..walks {
        let mut rng = walk_rng(seed, walk_index);
        let result = prepared.walk(&mut rng, &mut NoTrace);
        detailed.estimate.push(result.estimate);
        detailed.tentative.push(f64::from(result.tentative));
        detailed.lookups.push(f64::from(result.lookups));
        if let Some(sample) = result.sample {
            detailed.samples.push(sample);
        }
    }
    detailed
}

/// Asserts `|mean − exact| ≤ 4σ/√N` (docs/theory.md §6), with a message that says by how much.
pub fn assert_within_4_sigma(what: &str, statistics: &Welford, exact: f64) {
    let std_error = statistics.std_error();
    let deviation = (statistics.mean - exact).abs();
    if std_error == 0.0 {
        assert!(
            deviation <= 1e-12 * exact.abs().max(1.0),
            "{what}: estimate {} has no variance but differs from the exact {exact}",
            statistics.mean
        );
        return;
    }
    assert!(
        deviation <= 4.0 * std_error,
        "{what}: estimate {} ± {std_error:.3e} is {:.2}σ from the exact {exact}",
        statistics.mean,
        deviation / std_error
    );
}

/// The KS statistic of unweighted samples against the free-path distribution: the supremum over
/// `t < L` of `|F_N(t) − F(t)|`, where escaped samples count as `+∞`.
pub fn ks_statistic(samples: &[FreePathSample], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut distances: Vec<f64> = samples
        .iter()
        .filter(|s| s.event.is_real())
        .map(|s| s.distance)
        .collect();
    distances.sort_by(f64::total_cmp);
    let n = samples.len() as f64;
    let mut sup: f64 = 0.0;
    for (i, &t) in distances.iter().enumerate() {
        let f = cdf(t);
        sup = sup
            .max((f - i as f64 / n).abs())
            .max((f - (i + 1) as f64 / n).abs());
    }
    sup
}

/// The KS-style statistic of weighted samples: the supremum over `t < L` of
/// `|(1/N) Σ wᵢ 1[xᵢ ≤ t] − F(t)|`.
pub fn weighted_ks_statistic(samples: &[FreePathSample], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut real: Vec<(f64, f64)> = samples
        .iter()
        .filter(|s| s.event.is_real())
        .map(|s| (s.distance, s.weight))
        .collect();
    real.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = samples.len() as f64;
    let mut cumulative = 0.0;
    let mut sup: f64 = 0.0;
    for &(t, weight) in &real {
        let f = cdf(t);
        sup = sup.max((f - cumulative / n).abs());
        cumulative += weight;
        sup = sup.max((f - cumulative / n).abs());
    }
    sup
}

/// The critical value of the two-sided KS test at α = 0.001 for `n` samples (as rand_distr's
/// tests use): `1.95/√n`.
pub fn ks_critical(n: usize) -> f64 {
    1.95 / (n as f64).sqrt()
}
