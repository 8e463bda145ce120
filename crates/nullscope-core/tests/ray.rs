//! A renderer's ray: its density as `t,μ` rows and its majorant as segments
//! `t_min,t_max,sigma_maj` (pbrt-v4's `RayMajorantSegment`). It round-trips through a scene file
//! with the same figures, and a majorant with gaps, overlaps or unsorted segments is refused with
//! the line named.

use nullscope_core::csv::{CsvError, parse_segments_csv, ray_from_csv};
use nullscope_core::methods::{Method, RunOptions};
use nullscope_core::report::run_report;
use nullscope_core::scene::{Preset, Scene, SceneFormat};
use nullscope_core::{Majorant, MajorantSpec};

const DENSITY: &str = "t,mu\n0,0.5\n1,0.5\n1,3\n2.5,3\n2.5,0.2\n4,0.2\n";

/// Segments of uneven width, as a renderer's DDA over a coarse grid gives them.
const SEGMENTS: &str = "t_min,t_max,sigma_maj\n0,0.7,0.6\n0.7,1.4,3.2\n1.4,2.6,3.1\n2.6,4,0.3\n";

fn base() -> nullscope_core::scene::SceneFile {
    Preset::default_file().expect("the default scene")
}

#[test]
fn a_renderers_ray_round_trips_through_a_scene_file() {
    let file = ray_from_csv(DENSITY, SEGMENTS, &base()).expect("a valid ray");
    let MajorantSpec::Segments(segments) = &file.majorant else {
        panic!("segments: {:?}", file.majorant)
    };
    assert_eq!(segments.len(), 4);
    let scene = Scene::new(file.clone()).expect("valid");
    // The majorant is exactly the segments: ∫μ̄ = Σ width × sigma_maj.
    let integral: f64 = segments.iter().map(|[a, b, s]| (b - a) * s).sum();
    assert!((scene.majorant.function.integral() - integral).abs() < 1e-12);
    // Saved as JSON and RON and read back, the scene runs to the same figures, to the bit.
    for format in [SceneFormat::Json, SceneFormat::Ron] {
        let text = file.to_text(format);
        let again = Scene::parse(&text, format).expect("reads back");
        assert_eq!(again.file, file);
        for method in [Method::Delta, Method::Ratio, Method::WeightedDelta] {
            let options = RunOptions::default();
            let report = |scene: &Scene| {
                run_report(scene, method, &options, 20_000, 3, None, Default::default())
                    .expect("runs")
                    .0
            };
            let (a, b) = (report(&scene), report(&again));
            assert_eq!(a.transmittance, b.transmittance, "{method}");
            assert_eq!(a.cost, b.cost, "{method}");
        }
    }
    // It bounds the step profile: delta tracking is unbiased through it.
    let (report, _) = run_report(
        &scene,
        Method::Delta,
        &RunOptions::default(),
        200_000,
        5,
        None,
        Default::default(),
    )
    .expect("bounds");
    let t = report.transmittance;
    let exact = t.exact.expect("exact");
    assert!((t.estimate - exact).abs() <= 4.0 * t.std_error, "{t:?}");
}

fn line_error(segments: &str) -> (usize, String) {
    match parse_segments_csv(segments, 4.0) {
        Err(CsvError::Row { line, message }) => (line, message),
        other => panic!("expected a row error, got {other:?}"),
    }
}

#[test]
fn gaps_overlaps_and_unsorted_segments_are_refused_naming_the_line() {
    // The rows, the line the error names, and what it says.
    let cases = [
        ("t_min,t_max,sigma_maj\n0,1,2\n1.5,4,2\n", 3, "gap [1, 1.5]"),
        ("0,2,2\n1.5,4,2\n", 2, "must not overlap"),
        ("# a comment\n0,2,2\n2,4,2\n1,2,2\n", 4, "sorted by t_min"),
        ("0,1,2\n1,3,2\n", 2, "must end at the ray's length 4"),
        ("0.5,4,2\n", 1, "must start at 0"),
        ("0,2,2\n2,4,-1\n", 2, "negative"),
        (
            "0,2,2\n2,4,x\n",
            2,
            "expected 3 numbers `t_min,t_max,sigma_maj`",
        ),
    ];
    for (rows, expected_line, expected) in cases {
        let (line, message) = line_error(rows);
        assert_eq!(line, expected_line, "{rows:?}: {message}");
        assert!(message.contains(expected), "{rows:?}: {message}");
    }
    // In a scene file, the field names the segment.
    let error = Scene::parse(
        r#"{"length": 4, "extinction": [{"homogeneous": 1}],
            "majorant": {"segments": [[0, 1, 2], [1, 2, 2], [2.5, 4, 2]]}}"#,
        SceneFormat::Json,
    )
    .expect_err("a gap")
    .to_string();
    assert!(error.contains("majorant.segments[2]"), "{error}");
    assert!(error.contains("gap [2, 2.5]"), "{error}");
    // And a majorant that does not bound is reported as any other.
    let unit = Scene::parse(
        r#"{"length": 4, "extinction": [{"homogeneous": 1}]}"#,
        SceneFormat::Json,
    )
    .expect("valid");
    let low = Majorant::new(
        &MajorantSpec::Segments(vec![[0.0, 2.0, 0.5], [2.0, 4.0, 2.0]]),
        unit.media.grey().expect("a grey scene"),
        "majorant",
    )
    .expect("a valid majorant");
    assert_eq!(low.function.values(), &[0.5, 2.0]);
}

#[test]
fn a_grids_cells_give_their_efficiency_share_and_deficit_exactly() {
    use nullscope_core::cells::cell_figures;
    // μt = 2 on [0, 4], under segments 2, 3 and 1 (the last does not bound).
    let medium = nullscope_core::scene::Scene::new(
        ray_from_csv(
            "t,mu\n0,2\n4,2\n",
            "t_min,t_max,sigma_maj\n0,1,2\n1,3,3\n3,4,1\n",
            &base(),
        )
        .expect("a valid ray"),
    )
    .expect("valid");
    let cells = cell_figures(&medium.media, &medium.majorant.function).expect("three cells");
    assert_eq!(cells.len(), 3);
    let efficiencies: Vec<f64> = cells.iter().map(|cell| cell.efficiency.unwrap()).collect();
    let shares: Vec<f64> = cells.iter().map(|cell| cell.share).collect();
    let deficits: Vec<f64> = cells.iter().map(|cell| cell.deficit).collect();
    for (got, want) in efficiencies.iter().zip([1.0, 2.0 / 3.0, 2.0]) {
        assert!((got - want).abs() < 1e-12, "{efficiencies:?}");
    }
    for (got, want) in shares.iter().zip([2.0 / 9.0, 6.0 / 9.0, 1.0 / 9.0]) {
        assert!((got - want).abs() < 1e-12, "{shares:?}");
    }
    assert_eq!(deficits[..2], [0.0, 0.0]);
    assert!((deficits[2] - 1.0).abs() < 1e-12, "{deficits:?}");
}

#[test]
fn the_suggested_grid_trades_lookups_against_crossings() {
    use nullscope_core::cells::{SUGGESTED_CELLS, suggest_grid};
    let scene =
        Scene::new(ray_from_csv(DENSITY, SEGMENTS, &base()).expect("a valid ray")).expect("valid");
    let depth = scene
        .media
        .grey()
        .expect("a grey scene")
        .total_optical_depth();
    // Free crossings: the finest fit that wastes least; its cost is ∫μ̄ and cost/eff ∫μ̄²/∫μt.
    let free = suggest_grid(&scene.media, 0.0);
    assert_eq!(free.tried.len(), SUGGESTED_CELLS.len());
    assert!(
        free.tried
            .iter()
            .all(|tried| tried.cost_per_efficiency >= free.best.cost_per_efficiency)
    );
    let integral = free.best.majorant_integral;
    assert!((free.best.cost - integral).abs() < 1e-12);
    assert!((free.best.cost_per_efficiency - integral * integral / depth).abs() < 1e-9);
    assert_eq!(free.values.len(), free.best.cells);
    // Costly crossings: one cell.
    let costly = suggest_grid(&scene.media, 1e6);
    assert_eq!(costly.best.cells, 1);
    // In between, more cells than that and fewer than the finest.
    let some = suggest_grid(&scene.media, 0.05);
    assert!(
        some.best.cells > 1 && some.best.cells <= free.best.cells,
        "{}",
        some.best.cells
    );
}

#[test]
fn a_tight_grid_over_an_expression_has_no_deficit_in_any_cell() {
    use nullscope_core::cells::cell_figures;
    // The smooth cloud is an expression: its tight fit is padded to bound, and no cell of it may
    // show a deficit, as the bound check finds none.
    let mut file = Preset::find("smooth-cloud").unwrap().scene().unwrap().file;
    file.majorant = MajorantSpec::Grid {
        cells: 16,
        scale: 1.0,
    };
    let scene = Scene::new(file).expect("valid");
    let cells = cell_figures(&scene.media, &scene.majorant.function).expect("16 cells");
    assert!(cells.iter().all(|cell| cell.deficit == 0.0), "{cells:?}");
    assert!(cells.iter().all(|cell| cell.efficiency.unwrap() <= 1.0));
    // Scaled to 0.8 it fails to bound somewhere, and those cells say by how much.
    let mut file = scene.file.clone();
    file.majorant = MajorantSpec::Grid {
        cells: 16,
        scale: 0.8,
    };
    let low = Scene::new(file).expect("valid");
    let cells = cell_figures(&low.media, &low.majorant.function).expect("16 cells");
    assert!(cells.iter().any(|cell| cell.deficit > 0.0));
}
