//! The majorant sweep: on a homogeneous medium delta tracking's efficiency falls as 1/scale from
//! the tight fit, which is the best point, and its figures are the closed forms exactly; below
//! the tight fit the majorant does not bound and the points are marked biased.

mod common;

use common::{preset, scene_from_json};
use nullscope_core::methods::Method;
use nullscope_core::sweep::{SCALES, SweepSettings, sweep};

fn settings(crossing_weight: f64) -> SweepSettings {
    SweepSettings {
        walks: 20_000,
        crossing_weight,
        ..SweepSettings::default()
    }
}

#[test]
fn delta_trackings_best_majorant_is_the_tight_one_and_its_cost_is_the_closed_form() {
    let (sigma_t, length): (f64, f64) = (0.8, 3.0);
    let scene = scene_from_json(&format!(
        r#"{{"length": {length}, "extinction": [{{"homogeneous": {sigma_t}}}],
            "majorant": {{"constant": 2.0}}}}"#
    ));
    let result = sweep(
        &scene,
        Method::Delta,
        &settings(0.0),
        Default::default(),
        |_, _| {},
    )
    .expect("sweeps");
    let tight = SCALES
        .iter()
        .position(|&scale| scale == 1.0)
        .expect("scale 1");
    assert_eq!(result.best_scale, Some(tight));
    let transmittance = (-sigma_t * length).exp();
    for point in &result.scales {
        // ∫μ̄ = scale · μt · L, exactly.
        let integral = point.scale * sigma_t * length;
        assert!(
            (point.majorant_integral - integral).abs() <= 1e-12 * integral,
            "{point:?}"
        );
        assert_eq!(point.bounding, point.scale >= 1.0, "{point:?}");
        assert_eq!(point.biased, point.scale < 1.0, "{point:?}");
        if point.biased {
            continue;
        }
        // The closed forms: lookups ∫μ̄T = scale (1 − T), variance T(1 − T), so the efficiency
        // is 1 / (scale T (1 − T)²).
        assert!(point.lookups_exact && point.variance_exact, "{point:?}");
        let lookups = point.scale * (1.0 - transmittance);
        assert!(
            (point.lookups - lookups).abs() <= 1e-9 * lookups,
            "{point:?}"
        );
        let efficiency = 1.0 / (transmittance * (1.0 - transmittance) * lookups);
        assert!(
            (point.efficiency - efficiency).abs() <= 1e-9 * efficiency,
            "{point:?}: {efficiency}"
        );
    }
    // Below the fit, the runs are measured and biased: T(L) comes out too large.
    let half = &result.scales[0];
    assert!(half.biased && half.sigmas_off > 4.0, "{half:?}");
}

#[test]
fn the_crossing_weight_moves_the_best_cell_count_down() {
    // The step profile is constant on [0, 1), [1, 2.5) and [2.5, 4]: 8 cells fit it as well as
    // any finer grid, so without a crossing cost the best is the first grid that tight.
    let scene = preset("step");
    let delta_sweep = |crossing_weight: f64| {
        sweep(
            &scene,
            Method::Delta,
            &settings(crossing_weight),
            Default::default(),
            |_, _| {},
        )
        .expect("sweeps")
    };
    let free = delta_sweep(0.0);
    let best_free = free.best_cells.expect("a best point");
    assert_eq!(free.cells[best_free].cells, 8, "{:?}", free.cells);
    // With each crossing costing a lookup, fewer cells win.
    let costly = delta_sweep(1.0);
    let best_costly = costly.best_cells.expect("a best point");
    assert!(costly.cells[best_costly].cells < 8, "{:?}", costly.cells);
    // Crossings: a free path reaches each cell's start with probability T there.
    for point in &costly.cells {
        assert!(point.crossings >= 1.0 && point.crossings <= point.cells as f64);
        assert!((point.cost - (point.lookups + point.crossings)).abs() < 1e-12);
    }
}
