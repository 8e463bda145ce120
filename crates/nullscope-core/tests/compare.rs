//! The comparison table: each row is exactly its method's `nullscope run` (the same report, seed
//! and walks), its closed forms hold within the closed-form tests' tolerances, and a method that
//! is biased here is shown so, with its bias, not hidden.

mod common;

use common::preset;
use nullscope_core::compare::{Comparison, Quantity, VarianceSource, compare};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::report::run_report;

const WALKS: u64 = 50_000;

fn comparison(id: &str) -> Comparison {
    compare(
        &preset(id),
        &RunOptions::default(),
        WALKS,
        7,
        Default::default(),
        |_| {},
    )
}

#[test]
fn each_row_is_its_methods_run() {
    for id in ["step", "non-bounding"] {
        let scene = preset(id);
        let table = comparison(id);
        assert!(table.rows.len() >= 10, "{id}: {} rows", table.rows.len());
        for row in &table.rows {
            let method = Method::from_name(row.method).expect("a method");
            let options = RunOptions {
                allow_bias: true,
                ..RunOptions::default()
            };
            let (report, _) =
                run_report(&scene, method, &options, WALKS, 7, None, Default::default())
                    .expect("runs");
            assert_eq!(row.estimate, report.transmittance.estimate, "{id} {method}");
            assert_eq!(
                row.std_error, report.transmittance.std_error,
                "{id} {method}"
            );
            assert_eq!(row.variance, report.variance.estimate, "{id} {method}");
            assert_eq!(row.exact_variance, report.variance.exact, "{id} {method}");
            assert_eq!(
                row.lookups_per_walk, report.cost.lookups_per_walk,
                "{id} {method}"
            );
            assert_eq!(
                row.expected_lookups_per_walk, report.cost.expected_lookups_per_walk,
                "{id} {method}"
            );
            assert_eq!(row.walks, WALKS);
        }
    }
}

#[test]
fn closed_forms_hold_and_efficiencies_are_relative_to_delta() {
    let table = comparison("step");
    let delta = table
        .rows
        .iter()
        .find(|row| row.method == "delta")
        .expect("delta");
    assert_eq!(delta.relative_efficiency, Some(1.0));
    // Delta tracking's estimate is a coin with p = T(L): its variance p(1 − p), within 4 standard
    // errors of the sample variance (fourth central moment p(1−p)(1 − 3p + 3p²)).
    let p = delta.exact;
    let variance = p * (1.0 - p);
    let fourth = variance * (1.0 - 3.0 * p + 3.0 * p * p);
    let tolerance = 4.0 * ((fourth - variance * variance) / WALKS as f64).sqrt();
    assert!(
        (delta.variance - variance).abs() <= tolerance,
        "{} vs {variance}",
        delta.variance
    );
    assert_eq!(delta.exact_variance, Some(variance));
    for row in &table.rows {
        // Unbiased rows: within 4σ of the exact value.
        if !row.biased {
            assert!(
                row.sigmas_off < 4.0,
                "{}: {}σ off",
                row.method,
                row.sigmas_off
            );
        }
        // Costs within 1% of their closed forms (the standard error of a mean cost at 5·10^4 walks
        // is about 0.3% here).
        if let Some(expected) = row.expected_lookups_per_walk {
            assert!(
                (row.lookups_per_walk - expected).abs() <= 0.01 * expected,
                "{}: {} lookups vs {expected}",
                row.method,
                row.lookups_per_walk
            );
        }
        // Efficiency from the exact variance where one exists, else from the sample's, which
        // every method here passes at 5·10⁴ walks.
        let (variance, from) = match row.exact_variance {
            Some(exact) => (exact, VarianceSource::Exact),
            None => (row.variance, VarianceSource::Sample),
        };
        assert_eq!(row.efficiency_from, from, "{}", row.method);
        assert!(row.variance_unreliable.is_none(), "{row:?}");
        let efficiency = 1.0 / (variance * row.lookups_per_walk);
        assert_eq!(row.efficiency, efficiency, "{}", row.method);
        assert!(row.nanoseconds_per_walk > 0.0);
    }
    // Analytic sampling needs a homogeneous medium, and the scene has no light: left out, with
    // the reason.
    let skipped: Vec<_> = table.skipped.iter().map(|skip| skip.method).collect();
    assert!(skipped.contains(&"analytic"), "{skipped:?}");
    assert!(skipped.contains(&"equiangular"), "{skipped:?}");
}

#[test]
fn a_method_biased_here_is_shown_with_its_bias() {
    let table = comparison("non-bounding");
    let delta = table
        .rows
        .iter()
        .find(|row| row.method == "delta")
        .expect("delta is shown");
    assert!(delta.biased);
    assert!(
        delta
            .why_biased
            .as_deref()
            .is_some_and(|why| why.contains("does not bound")),
        "{:?}",
        delta.why_biased
    );
    // The bias is measured: the shortfall of the majorant makes T(L) too large.
    assert!(delta.bias > 0.0 && delta.sigmas_off > 4.0, "{delta:?}");
    // Weighted delta tracking does not need the bound: unbiased, and shown so.
    let weighted = table
        .rows
        .iter()
        .find(|row| row.method == "weighted-delta")
        .expect("weighted delta");
    assert!(
        !weighted.biased && weighted.sigmas_off < 4.0,
        "{weighted:?}"
    );
}

#[test]
fn light_methods_compare_their_single_scattering_against_light_delta() {
    let table = comparison("point-light");
    let light: Vec<_> = table
        .rows
        .iter()
        .filter(|row| row.quantity == Quantity::SingleScattering)
        .collect();
    assert_eq!(light.len(), 5, "{light:?}");
    let base = light
        .iter()
        .find(|row| row.method == "light-delta")
        .expect("light-delta");
    assert_eq!(base.relative_efficiency, Some(1.0));
    // Equiangular sampling follows the integrand: more efficient than free paths here.
    let equiangular = light
        .iter()
        .find(|row| row.method == "equiangular")
        .expect("equiangular");
    assert!(
        equiangular
            .relative_efficiency
            .is_some_and(|value| value > 1.0),
        "{equiangular:?}"
    );
    for row in light {
        assert!(row.sigmas_off < 4.0, "{}: {}σ", row.method, row.sigmas_off);
    }
}

#[test]
fn a_convergence_curve_follows_sigma_over_root_n_and_a_biased_one_levels_off() {
    use nullscope_core::compare::convergence;
    // Ratio tracking on the smooth cloud, with its closed-form σ: every point from 256 walks on
    // within 4σ/√N of the exact T(L).
    let scene = nullscope_core::scene::PRESETS
        .iter()
        .find(|preset| preset.id == "smooth-cloud")
        .expect("preset")
        .scene()
        .expect("scene");
    let setup = std::sync::Arc::new(scene.setup(&RunOptions::default()).expect("setup"));
    let references = nullscope_core::References::new(&setup);
    let reference = references.grey().expect("a grey setup");
    let prepared = Method::Ratio.prepare(&setup).expect("ratio");
    let sigma = prepared
        .expected(&references)
        .variance
        .expect("closed form")
        .sqrt();
    let points = convergence(
        &prepared,
        reference.transmittance,
        100_000,
        7,
        Default::default(),
    );
    let walks: Vec<u64> = points.iter().map(|point| point.walks).collect();
    assert_eq!(walks.first(), Some(&16));
    assert_eq!(walks.last(), Some(&100_000));
    assert!(
        walks
            .windows(2)
            .all(|pair| pair[1] == (2 * pair[0]).min(100_000))
    );
    for point in points.iter().filter(|point| point.walks >= 256) {
        assert!(
            point.error <= 4.0 * sigma / (point.walks as f64).sqrt(),
            "{point:?}: more than 4σ/√N off"
        );
    }
    // The last point is the run of the same walks.
    let accumulator = nullscope_core::stats::run_parallel(&prepared, 7, 100_000, 1);
    assert!((points[points.len() - 1].estimate - accumulator.estimate.mean).abs() < 1e-12);

    // The zeroth order of unbiased ray marching on the thin spike: its error levels off at its
    // bias, far above σ/√N at the end.
    let scene = nullscope_core::scene::PRESETS
        .iter()
        .find(|preset| preset.id == "thin-spike")
        .expect("preset")
        .scene()
        .expect("scene");
    let setup = std::sync::Arc::new(scene.setup(&RunOptions::default()).expect("setup"));
    let reference = nullscope_core::Reference::new(&setup).expect("a grey setup");
    let prepared = Method::MarchedExp.prepare(&setup).expect("marched-exp");
    let points = convergence(
        &prepared,
        reference.transmittance,
        100_000,
        7,
        Default::default(),
    );
    let last = points.last().expect("points");
    assert!(last.error > 0.1, "{last:?}: the bias is about 0.19");
    let middle = points[points.len() / 2];
    assert!(
        (last.error - middle.error).abs() < 0.2 * last.error,
        "{middle:?} → {last:?}: the error does not fall once the bias dominates"
    );
}

#[test]
fn a_row_whose_variance_cannot_be_trusted_is_not_ranked() {
    use nullscope_core::compare::{CompareRow, row_from_report, set_relative_efficiencies};
    use nullscope_core::report::run_report;
    use nullscope_core::stats::RunControl;
    // Free-path sampling toward a light 10⁻⁶ from the ray: the score peaks where almost no
    // free path ends, and 20 000 walks cannot see its variance. Equiangular sampling can.
    let scene = common::scene_from_json(
        r#"{"length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 1.2], [2.5, 0.6], [4.0, 0.9]]}],
            "albedo": 0.9, "majorant": {"constant": 1.5},
            "light": {"at": 2.0, "distance": 1e-6, "intensity": 1.0}}"#,
    );
    let options = RunOptions::default();
    let row = |method: Method| -> CompareRow {
        let (report, _) = run_report(
            &scene,
            method,
            &options,
            20_000,
            3,
            None,
            RunControl::default(),
        )
        .expect("runs");
        row_from_report(method, &report, None)
    };
    let mut rows = vec![row(Method::LightDelta), row(Method::Equiangular)];
    set_relative_efficiencies(&mut rows);
    let (free_path, equiangular) = (&rows[0], &rows[1]);
    assert_eq!(free_path.efficiency_from, VarianceSource::Unreliable);
    assert!(free_path.efficiency.is_nan());
    assert!(free_path.variance_unreliable.is_some());
    // The baseline itself is unranked, so nothing is relative to it.
    assert_eq!(free_path.relative_efficiency, None);
    assert_eq!(equiangular.efficiency_from, VarianceSource::Sample);
    assert!(equiangular.efficiency.is_finite() && equiangular.efficiency > 0.0);
    assert_eq!(equiangular.relative_efficiency, None);
}

/// Through a grey medium spectral and hero-channel tracking are delta tracking (every weight
/// stays 1), and they are ranked by the same closed forms: two rows whose walks agree to the digit
/// do not rank 1.00× and 1.04× because one is ranked by its sample's variance.
#[test]
fn spectral_and_hero_tracking_through_a_grey_medium_rank_by_delta_trackings_closed_forms() {
    let table = comparison("step");
    let row = |name: &str| {
        table
            .rows
            .iter()
            .find(|row| row.method == name)
            .unwrap_or_else(|| panic!("{name} has a row"))
    };
    let delta = row("delta");
    for name in ["spectral", "hero"] {
        let other = row(name);
        assert_eq!(other.efficiency_from, VarianceSource::Exact, "{name}");
        assert_eq!(other.exact_variance, delta.exact_variance, "{name}");
        assert_eq!(
            other.expected_lookups_per_walk, delta.expected_lookups_per_walk,
            "{name}"
        );
        // The closed form holds for its own walks: within 4 standard errors of the sample's
        // variance, whose relative error for a 0/1 score is about 1/√(N T).
        let exact = other.exact_variance.expect("a closed form");
        let relative = (other.variance / exact - 1.0).abs();
        let transmittance = other.exact;
        assert!(
            relative <= 4.0 / (WALKS as f64 * transmittance).sqrt(),
            "{name}: sample variance {} against {exact}",
            other.variance
        );
    }
    // Spectral tracking's walks are delta tracking's (its weights 1 to rounding, as μx/(μ̄ P_x)
    // is computed): so are their costs and efficiencies.
    let spectral = row("spectral");
    assert!((spectral.estimate - delta.estimate).abs() <= 1e-12 * delta.estimate);
    assert_eq!(spectral.lookups_per_walk, delta.lookups_per_walk);
    assert_eq!(spectral.relative_efficiency, delta.relative_efficiency);
}
