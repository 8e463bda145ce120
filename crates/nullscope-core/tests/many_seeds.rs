//! Every method on every preset and on hostile scenes, over many seeds: a finite sample hides an
//! infinite variance, so one seed's `|mean − exact| ≤ 4σ/√N` proves little. Here each method and
//! scene runs [`SEEDS`] seeds, each seed's distance from the exact answer is taken in units of
//! the exact standard error where a closed form of the variance exists (a heavy tail cannot
//! shrink it) and of the sample's otherwise, and the count of `|z| > 3` is held to what a normal
//! distribution allows: at most 2 of 20 for one method and scene (3 or more happens with
//! probability 2·10⁻⁵), and in all no more than the binomial count exceeded with probability 10⁻⁴.
//!
//! The variance diagnostic is held here both ways: it must stay quiet on every run of every
//! seed, except on the pairs of [`MUST_FIRE`], where the sample cannot see the variance at this
//! walk count and it must say so in most seeds, and of [`MAY_FIRE`], where the verdict is
//! borderline at this walk count. A seed whose diagnostic fired is judged by its z
//! only where the exact variance is known: its sample's error bar means nothing.
//!
//! `NULLSCOPE_MANY_SEEDS_PRINT=1` prints every run's z and diagnostic statistics.

mod common;

use std::sync::Arc;

use nullscope_core::exact::References;
use nullscope_core::methods::{Family, Method, RunOptions};
use nullscope_core::report::run_report;
use nullscope_core::scene::{Preset, Scene};
use nullscope_core::stats::RunControl;

use common::scene_from_json;

/// Seeds per method and scene.
const SEEDS: u64 = 20;

/// Walks per seed.
const WALKS: u64 = 20_000;

/// `P(|z| > 3)` for a standard normal.
const P_BEYOND_3: f64 = 0.002_699_796;

/// The hostile scenes: thick, loose, not bounding (negative null densities), a light almost on
/// the ray, and a chromatic medium with a channel that holds nothing.
pub const HOSTILE: &[(&str, &str)] = &[
    (
        "thick, τ = 30",
        r#"{"name": "thick", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 6.0], [2.0, 9.0], [4.0, 6.0]]}],
            "albedo": 0.5, "majorant": {"grid": {"cells": 8, "scale": 1.0}}}"#,
    ),
    (
        "majorant 100× loose",
        r#"{"name": "loose", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.2], [1.5, 0.6], [2.5, 0.3], [4.0, 0.4]]}],
            "albedo": 0.8, "majorant": {"constant": 60.0}}"#,
    ),
    (
        "not bounding",
        r#"{"name": "not bounding", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.2], [1.5, 1.4], [2.5, 0.3], [4.0, 0.5]]}],
            "albedo": 0.8, "majorant": {"constant": 1.0}, "control": {"constant": 0.3}}"#,
    ),
    (
        "light 10⁻³ from the ray, nulls",
        r#"{"name": "light 1e-3", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 1.2], [2.5, 0.6], [4.0, 0.9]]}],
            "albedo": 0.9, "majorant": {"constant": 1.5},
            "light": {"at": 4.0, "distance": 0.001, "intensity": 1.0}}"#,
    ),
    (
        "light 10⁻⁶ from the ray",
        r#"{"name": "light 1e-6", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 1.2], [2.5, 0.6], [4.0, 0.9]]}],
            "albedo": 0.9, "majorant": {"constant": 1.5},
            "light": {"at": 2.0, "distance": 1e-6, "intensity": 1.0}}"#,
    ),
    (
        "chromatic, a zero channel",
        r#"{"name": "zero channel", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, [0.0, 0.3, 0.6]], [2.0, [0.0, 0.9, 1.8]],
                                                 [4.0, [0.0, 0.3, 0.6]]]}],
            "albedo": [[0.9, 0.8, 0.6]], "majorant": {"grid": {"cells": 8, "scale": 1.0}}}"#,
    ),
];

/// The methods and scenes where the sample variance cannot be trusted at [`WALKS`] walks, though
/// the variance is finite (or finite only in name), and why. The diagnostic must fire there in
/// at least [`MUST_FIRE_SEEDS`] of the seeds.
pub const MUST_FIRE: &[(&[&str], &str, &str)] = &[
    (
        &[
            "regular",
            "delta",
            "weighted-delta",
            "decomposition",
            "overlapping",
            "spectral",
            "hero",
        ],
        "thick, τ = 30",
        "a walk scores only if it escapes, with probability T = 9·10⁻¹⁴: no walk does",
    ),
    (
        &["ratio", "pseries-ratio"],
        "thick, τ = 30",
        "the relative variance is exp(∫μt²/μ̄) − 1 ≈ e³⁰: the product is 0 unless every \
         tentative collision misses the matter",
    ),
    (
        &["next-flight-delta", "next-flight-ratio"],
        "thick, τ = 30",
        "T_μ̄(t, L) scores only the rare vertices near L",
    ),
    (
        &["light-delta", "light-weighted-delta"],
        "light 10⁻³ from the ray, nulls",
        "free-path sampling scores f ∝ 1/d², peaked on 10⁻³ around the light, where few free paths \
         end",
    ),
    (
        &["light-delta", "light-weighted-delta"],
        "light 10⁻⁶ from the ray",
        "free-path sampling scores f ∝ 1/d², peaked on 10⁻⁶ around the light, where few free paths \
         end",
    ),
    (
        &["unbiased-ray-marching"],
        "thin-spike",
        "comb estimates differ by more than the roulette's c where a tooth hits the spike: the \
         high orders' terms grow like ((X_j − X_i)/c)^k, and the sample variance grows with N \
         (42–56 at 2·10⁴ walks, 32–78 at 2·10⁵, 87–102 at 2·10⁶)",
    ),
];

/// The pairs where the verdict at [`WALKS`] walks may go either way, and why: a finite variance
/// with a heavy tail, whose sample settles only at many more walks. The test neither requires
/// nor forbids the diagnostic there; the seeds it passes are judged by their z as everywhere.
pub const MAY_FIRE: &[(&[&str], &str, &str)] = &[(
    &["unbiased-ray-marching"],
    "overlapping",
    "the overlapping volume's narrow component spreads the comb estimates: a relative variance \
     of 10⁵ (98–135 against T = 0.037 from 2·10⁴ to 2·10⁶ walks), VOV 0.03–0.07 at 2·10⁴ and 0.005 \
     at 2·10⁶",
)];

/// Of [`SEEDS`], how many at least must fire on a pair of [`MUST_FIRE`].
const MUST_FIRE_SEEDS: usize = 10;

/// Why `list` names `method` on the scene `label`, if it does.
fn listed(
    list: &[(&[&str], &str, &'static str)],
    method: Method,
    label: &str,
) -> Option<&'static str> {
    list.iter()
        .find(|(methods, scene, _)| *scene == label && methods.contains(&method.name()))
        .map(|(_, _, why)| *why)
}

/// What one method on one scene gave over the seeds.
pub struct Runs {
    /// The scene and the method.
    pub label: String,
    /// Why the diagnostic must fire here, if it must.
    pub must_fire: Option<&'static str>,
    /// Whether the diagnostic's verdict may go either way here ([`MAY_FIRE`]).
    pub may_fire: bool,
    /// Each seed's distance from the exact answer, in the units said above.
    pub z: Vec<f64>,
    /// Whether the units were the exact standard error.
    pub exact_units: bool,
    /// The seeds whose variance diagnostic fired, with its reason.
    pub unreliable: Vec<(u64, String)>,
}

/// Runs `method` on `scene` over every seed; `None` where the method does not apply, or is
/// biased here (by construction, or by a majorant that does not bound where it needs one).
pub fn runs(label: &str, scene: &Scene, method: Method, walks: u64) -> Option<Runs> {
    let info = method.info();
    if info.biased || (info.family == Family::Light && scene.light.is_none()) {
        return None;
    }
    let options = RunOptions::default();
    let setup = Arc::new(scene.setup(&options).ok()?);
    let prepared = method.prepare(&setup).ok()?;
    prepared.check().ok()?;
    // Light methods need a reference of L_ss; every method needs the exact mean.
    let references = References::new(&setup);
    let single_scattering = references
        .grey()
        .and_then(|reference| reference.single_scattering);
    if info.family == Family::Light && single_scattering.is_none() {
        return None;
    }
    let mut out = Runs {
        label: format!("{method} on {label}"),
        must_fire: listed(MUST_FIRE, method, label),
        may_fire: listed(MAY_FIRE, method, label).is_some(),
        z: Vec::new(),
        exact_units: false,
        unreliable: Vec::new(),
    };
    for seed in 0..SEEDS {
        let (report, _) = run_report(
            scene,
            method,
            &options,
            walks,
            1000 + seed,
            None,
            RunControl::default(),
        )
        .unwrap_or_else(|error| panic!("{method} on {label} passed its check, then: {error}"));
        let variance = &report.variance;
        out.exact_units = variance.sigmas_off_exact.is_some();
        let z = variance.sigmas_off_exact.unwrap_or(variance.sigmas_off);
        if !variance.reliable {
            out.unreliable
                .push((seed, variance.reason.clone().unwrap_or_default()));
        }
        // A sample error bar that the diagnostic rejected says nothing: such a seed is judged
        // only in exact units.
        if variance.reliable || out.exact_units {
            out.z.push(z);
        }
        if std::env::var_os("NULLSCOPE_MANY_SEEDS_PRINT").is_some() {
            println!(
                "{:<48} seed {seed:>2}  z {:>8.3} ({})  VOV {:.3e}  largest {:.3e}  reliable {}",
                out.label,
                z,
                if out.exact_units { "exact" } else { "sample" },
                variance.variance_of_variance,
                variance.largest_share,
                variance.reliable
            );
        }
    }
    Some(out)
}

/// The smallest count `k` with `P(Binomial(n, p) > k) ≤ alpha`.
fn binomial_bound(n: usize, p: f64, alpha: f64) -> usize {
    let mut term = (1.0 - p).powi(n as i32);
    let mut cumulative = term;
    let mut k = 0;
    while 1.0 - cumulative > alpha && k < n {
        term *= (n - k) as f64 / (k + 1) as f64 * p / (1.0 - p);
        cumulative += term;
        k += 1;
    }
    k
}

/// Every scene of the test: the presets, then the hostile scenes.
fn scenes() -> Vec<(String, Scene)> {
    let mut scenes: Vec<(String, Scene)> = Preset::all()
        .map(|preset| {
            (
                preset.id.to_owned(),
                preset.scene().expect("a preset is valid"),
            )
        })
        .collect();
    scenes.extend(
        HOSTILE
            .iter()
            .map(|(label, json)| ((*label).to_owned(), scene_from_json(json))),
    );
    scenes
}

#[test]
fn every_method_on_every_scene_stays_within_what_a_normal_distribution_allows_over_many_seeds() {
    let scenes = scenes();
    let mut all: Vec<Runs> = Vec::new();
    let mut ran = std::collections::BTreeMap::<&str, usize>::new();
    for &method in Method::ALL {
        if method.info().biased {
            // Ray marching and marched-exp: their bias is tested in estimators.rs.
            continue;
        }
        ran.insert(method.name(), 0);
        for (label, scene) in &scenes {
            if let Some(runs) = runs(label, scene, method, WALKS) {
                *ran.entry(method.name()).or_default() += 1;
                all.push(runs);
            }
        }
    }
    let mut failures = Vec::new();
    let mut beyond_total = 0;
    let mut seeds_total = 0;
    for runs in &all {
        let beyond = runs.z.iter().filter(|z| z.abs() > 3.0).count();
        beyond_total += beyond;
        seeds_total += runs.z.len();
        if beyond >= 3 {
            failures.push(format!(
                "{}: {beyond} of {} seeds have |z| > 3 ({} units): {:?}",
                runs.label,
                runs.z.len(),
                if runs.exact_units {
                    "exact σ"
                } else {
                    "sample σ"
                },
                runs.z
                    .iter()
                    .map(|z| (z * 100.0).round() / 100.0)
                    .collect::<Vec<_>>()
            ));
        }
        match (runs.must_fire, runs.unreliable.len()) {
            (None, _) if runs.may_fire => {}
            (None, 0) => {}
            (None, fired) => failures.push(format!(
                "{}: the variance diagnostic fired on a finite-variance estimator in {fired} of \
                 {SEEDS} seeds, first: seed {} ({})",
                runs.label, runs.unreliable[0].0, runs.unreliable[0].1
            )),
            (Some(why), fired) if fired < MUST_FIRE_SEEDS => failures.push(format!(
                "{}: the variance diagnostic fired in only {fired} of {SEEDS} seeds, though \
                 {why}",
                runs.label
            )),
            (Some(_), _) => {}
        }
    }
    let bound = binomial_bound(seeds_total, P_BEYOND_3, 1e-4);
    if beyond_total > bound {
        failures.push(format!(
            "{beyond_total} of {seeds_total} seeds have |z| > 3, more than the {bound} a normal \
             distribution exceeds with probability 1e-4"
        ));
    }
    // Every pair that must fire ran.
    for (methods, scene, _) in MUST_FIRE {
        for method in *methods {
            let label = format!("{method} on {scene}");
            if !all.iter().any(|runs| runs.label == label) {
                failures.push(format!("{label} did not run"));
            }
        }
    }
    // Each method is checked on at least one scene: none drops out because it never applies.
    for (method, count) in &ran {
        if *count == 0 {
            failures.push(format!("{method} ran on no scene"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} runs of {SEEDS} seeds × {WALKS} walks:\n{}",
        all.len(),
        failures.join("\n")
    );
}

#[test]
fn the_binomial_bound_is_the_upper_quantile() {
    // Binomial(20, 0.0027): P(> 1) = 1.4e-3, P(> 2) = 2.4e-5.
    assert_eq!(binomial_bound(20, P_BEYOND_3, 1e-3), 2);
    assert_eq!(binomial_bound(20, P_BEYOND_3, 1e-4), 2);
    assert_eq!(binomial_bound(20, P_BEYOND_3, 1e-5), 3);
    assert_eq!(binomial_bound(1000, 0.5, 0.5), 500);
}
