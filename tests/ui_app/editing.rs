//! Editing the scene: presets, dragging and adding points, painting, the majorant, expressions,
//! a failed load, undo and redo, dense profiles and a renderer's ray.

use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use nullscope::app::edit;
use nullscope_core::{ComponentSpec, MajorantSpec};

use super::harness::*;

#[test]
fn loads_a_preset() {
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    let model = &harness.state().model;
    assert_eq!(model.doc().file().name, "Step over fog");
    assert_eq!(model.doc().file().extinction.len(), 2);
    assert_eq!(model.doc().file().majorant, MajorantSpec::Constant(3.5));
    harness.get_by_label_contains("loaded the preset \"Step over fog\"");
}

#[test]
fn dragging_a_profile_point_changes_the_scene_and_refits_the_majorant() {
    let mut harness = harness();
    load_preset(&mut harness, "Two overlapping volumes");
    let before = harness.state().model.doc().file().clone();
    assert!(matches!(before.majorant, MajorantSpec::Grid { .. }));
    let majorant_before = harness.state().model.doc().setup().majorant.eval(1.5);
    assert!((majorant_before - 1.6).abs() < 0.2, "{majorant_before}");
    // Component 0's peak at (1.5, 1.6), dragged up to 2.4.
    let from = screen(&harness, 1.5, 1.6);
    let to = screen(&harness, 1.5, 2.2);
    drag(&mut harness, from, to);
    let model = &harness.state().model;
    let points = edit::points(model.doc().file(), 0).expect("component 0 has points");
    let peak = points[2];
    assert!((peak[0] - 1.5).abs() < 0.05, "{peak:?}");
    assert!((peak[1] - 2.2).abs() < 0.05, "{peak:?}");
    let majorant_after = model.doc().setup().majorant.eval(1.5);
    assert!(
        majorant_after > 2.1,
        "the grid majorant refits to the new peak: {majorant_after}"
    );
    assert!(model.doc().setup().diagnostics().bound.bounding);
    assert!(model.doc().can_undo());
}

#[test]
fn dragging_the_majorant_below_the_profile_warns() {
    let mut harness = harness();
    assert!(harness.query_by_label_contains("does not bound").is_none());
    let from = screen(&harness, 0.5, 2.0);
    let to = screen(&harness, 0.5, 1.0);
    drag(&mut harness, from, to);
    let model = &harness.state().model;
    let MajorantSpec::Constant(value) = model.doc().file().majorant else {
        panic!("still a constant majorant");
    };
    assert!((value - 1.0).abs() < 0.05, "{value}");
    assert!(!model.doc().setup().diagnostics().bound.bounding);
    harness.get_by_label_contains("warning: majorant does not bound on [");
    harness.get_by_label_contains("delta is biased here");
    // And the majorant section says so too.
    harness.get_by_label_contains("does NOT bound μt on");
}

#[test]
fn undo_and_redo() {
    let mut harness = harness();
    harness.get_by_label("Fit tight").click();
    harness.run_steps(1);
    let tight = harness.state().model.doc().file().majorant.clone();
    // The peak of the cloud is 1.4; the fit of an expression adds a small margin.
    assert!(matches!(tight, MajorantSpec::Constant(v) if (1.4..1.5).contains(&v)));
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_steps(1);
    assert_eq!(
        harness.state().model.doc().file().majorant,
        MajorantSpec::Constant(2.0)
    );
    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    harness.run_steps(1);
    assert_eq!(harness.state().model.doc().file().majorant, tight);
    // The toolbar buttons do the same.
    harness.get_by_label("Undo").click();
    harness.run_steps(1);
    assert_eq!(
        harness.state().model.doc().file().majorant,
        MajorantSpec::Constant(2.0)
    );
    harness.get_by_label("Redo").click();
    harness.run_steps(1);
    assert_eq!(harness.state().model.doc().file().majorant, tight);
}

#[test]
fn double_click_adds_a_point_and_right_click_removes_it() {
    let mut harness = harness();
    load_preset(&mut harness, "Non-bounding majorant");
    let count = edit::points(harness.state().model.doc().file(), 0)
        .expect("points")
        .len();
    let at = screen(&harness, 2.6, 0.6);
    harness.hover_at(at);
    // Let the clicks that loaded the preset age, or egui counts a triple click.
    harness.run_steps(40);
    queue_double_click(&mut harness, at);
    harness.step();
    harness.run_steps(3);
    let points = edit::points(harness.state().model.doc().file(), 0)
        .expect("points")
        .to_vec();
    assert_eq!(points.len(), count + 1);
    assert!(
        points
            .iter()
            .any(|p| (p[0] - 2.6).abs() < 0.05 && (p[1] - 0.6).abs() < 0.05)
    );
    let at = screen(&harness, 2.6, 0.6);
    harness.hover_at(at);
    harness.run_steps(1);
    for pressed in [true, false] {
        harness.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Secondary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
    harness.run_steps(3);
    let after = edit::points(harness.state().model.doc().file(), 0).expect("points");
    assert_eq!(after.len(), count);
}

#[test]
fn a_bad_expression_is_refused_inline_and_changes_nothing() {
    let mut harness = harness();
    let before = harness.state().model.doc().file().clone();
    let field = harness.get_by_label("    μ(t) =");
    field.focus();
    harness.run_steps(1);
    harness.get_by_label("    μ(t) =").type_text(" + (");
    harness.run_steps(2);
    assert_eq!(harness.state().model.doc().file(), &before);
    harness.get_by_label_contains("not applied:");
}

#[test]
fn a_failed_load_changes_nothing_and_says_why() {
    let mut harness = harness();
    let before = harness.state().model.doc().file().clone();
    let dir = std::env::temp_dir().join(format!("nullscope-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"length": -1, "extinction": [{"homogeneous": 1}]}"#,
    )
    .unwrap();
    assert!(!harness.state_mut().model.open_path(&bad));
    harness.run_steps(1);
    assert_eq!(harness.state().model.doc().file(), &before);
    harness.get_by_label_contains("nothing changed, the load failed");
    harness.get_by_label_contains("length: must be");

    // A CSV dump of t,μ pairs becomes the profile.
    let csv = dir.join("profile.csv");
    std::fs::write(&csv, "t,mu\n0,0.5\n1,2.0\n2,0.5\n3,0.1\n").unwrap();
    assert!(harness.state_mut().model.import_csv_path(&csv));
    harness.run_steps(1);
    let file = harness.state().model.doc().file().clone();
    assert_eq!(file.length, 3.0);
    assert_eq!(
        file.extinction,
        vec![ComponentSpec::PiecewiseLinear(vec![
            [0.0, 0.5],
            [1.0, 2.0],
            [2.0, 0.5],
            [3.0, 0.1]
        ])]
    );
    let bad_csv = dir.join("bad.csv");
    std::fs::write(&bad_csv, "0,1\n1,oops\n").unwrap();
    assert!(!harness.state_mut().model.import_csv_path(&bad_csv));
    assert_eq!(harness.state().model.doc().file(), &file);

    // Save and load round trip, in both formats.
    for name in ["scene.json", "scene.ron"] {
        let path = dir.join(name);
        assert!(harness.state_mut().model.save_path(&path));
        harness.state_mut().model.load_preset("step");
        assert!(harness.state_mut().model.open_path(&path));
        assert_eq!(harness.state().model.doc().file(), &file);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn freehand_paint_draws_the_profile() {
    let mut harness = harness();
    // The default cloud is an expression; painting turns it into points.
    harness.get_by_label("paint μt freehand").click();
    harness.run_steps(1);
    assert!(harness.state().plot_panel.paint);
    let from = screen(&harness, 1.0, 0.9);
    let to = screen(&harness, 3.0, 0.9);
    drag(&mut harness, from, to);
    let model = &harness.state().model;
    let points = edit::points(model.doc().file(), 0).expect("painted into points");
    let painted: Vec<_> = points
        .iter()
        .filter(|p| p[0] > 1.05 && p[0] < 2.95)
        .collect();
    assert!(painted.len() >= 10, "{points:?}");
    assert!(
        painted.iter().all(|p| (p[1] - 0.9).abs() < 0.05),
        "{painted:?}"
    );
    // Outside the stroke the cloud is kept.
    let medium = &model
        .doc()
        .derived()
        .scene
        .media
        .grey()
        .expect("a grey scene");
    assert!((medium.sigma_t(0.1) - 0.2).abs() < 0.02);
    assert!((medium.sigma_t(2.0) - 0.9).abs() < 0.05);
    // One undo step brings the cloud back.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_steps(1);
    assert!(matches!(
        harness.state().model.doc().file().extinction[0],
        ComponentSpec::Expression(_)
    ));
}

#[test]
fn values_beyond_a_widgets_range_are_shown_not_changed() {
    // A ray far longer than the length field's drag range, a level above the level field's, and
    // a majorant above the majorant field's: the widgets bound what a drag can reach, and leave
    // a loaded value as it is.
    let mut harness = harness();
    let dir = std::env::temp_dir().join(format!("nullscope-ui-range-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("huge.json");
    std::fs::write(
        &path,
        r#"{"name": "huge", "length": 1e308, "extinction": [{"homogeneous": 5000}],
            "majorant": {"constant": 20000}}"#,
    )
    .unwrap();
    assert!(harness.state_mut().model.open_path(&path));
    let loaded = harness.state().model.doc().file().clone();
    harness.run_steps(4);
    let file = harness.state().model.doc().file();
    assert_eq!(file, &loaded, "the panels changed the loaded scene");
    assert_eq!(file.length, 1e308);
}

#[test]
fn a_dense_profile_draws_its_handles_only_near_the_pointer_and_still_drags() {
    let mut harness = harness();
    // 200 points over the ray: closer than the handles' spacing on screen.
    let mut file = harness.state().model.doc().file().clone();
    file.extinction = vec![ComponentSpec::PiecewiseLinear(
        (0..200)
            .map(|i| {
                let t = 4.0 * f64::from(i) / 199.0;
                [t, 1.0 + 0.5 * (3.0 * t).sin()]
            })
            .collect(),
    )];
    harness.state_mut().model.edit(file).expect("a valid scene");
    harness.run_steps(2);
    let screen_from_plot = harness
        .state()
        .plot_panel
        .last_screen_from_plot
        .expect("drawn");
    let scale = [
        screen_from_plot.dpos_dvalue_x().abs(),
        screen_from_plot.dpos_dvalue_y().abs(),
    ];
    let ComponentSpec::PiecewiseLinear(dense) = &harness.state().model.doc().file().extinction[0]
    else {
        panic!("points")
    };
    // No pointer over the plot: none of the 200 crowded handles is drawn.
    assert!(nullscope::app::plot::shown_handles(dense, scale, None).is_empty());
    // The pointer at point 100: only its neighbours within the reach, point 100 among them.
    let shown = nullscope::app::plot::shown_handles(dense, scale, Some(dense[100]));
    assert!(shown.contains(&dense[100]), "{shown:?}");
    // At most the handles within the reach along t (the reach is 40 points), a few of the 200.
    let within_reach = dense
        .iter()
        .filter(|handle| ((handle[0] - dense[100][0]) * scale[0]).abs() < 40.0)
        .count();
    assert!(within_reach < 50, "{within_reach} of 200 within the reach");
    assert!(
        shown.len() <= within_reach,
        "{} of 200 drawn, {within_reach} within the reach",
        shown.len()
    );
    for handle in &shown {
        let dx = (handle[0] - dense[100][0]) * scale[0];
        let dy = (handle[1] - dense[100][1]) * scale[1];
        assert!(
            dx.hypot(dy) < 40.0,
            "{handle:?} is {:.0} points away",
            dx.hypot(dy)
        );
    }
    // An eight-point profile's handles stand apart: all drawn, pointer or not.
    let sparse: Vec<[f64; 2]> = (0..8).map(|i| [4.0 * f64::from(i) / 7.0, 1.0]).collect();
    assert_eq!(
        nullscope::app::plot::shown_handles(&sparse, scale, None),
        sparse
    );
    // A handle can still be grabbed and dragged where the pointer is.
    let from = screen(
        &harness,
        4.0 * 100.0 / 199.0,
        1.0 + 0.5 * (3.0 * 4.0 * 100.0 / 199.0f64).sin(),
    );
    let to = from + egui::vec2(0.0, -30.0);
    drag(&mut harness, from, to);
    let file = harness.state().model.doc().file().clone();
    let ComponentSpec::PiecewiseLinear(points) = &file.extinction[0] else {
        panic!("points")
    };
    assert_eq!(points.len(), 200);
    assert!(points[100][1] > 1.0 + 0.5 * (3.0 * points[100][0]).sin() + 0.05);
}

#[test]
fn a_renderers_segments_show_as_their_own_cells_and_keep_their_edges_when_dragged() {
    let mut harness = harness();
    let file = renderer_ray(&harness, 0.3);
    harness.state_mut().model.edit(file).expect("a valid scene");
    harness.run_steps(2);
    harness.get_by_label("a renderer's segments");
    harness.get_by_label_contains("4 segments as the renderer gave them");
    let setup = harness.state().model.doc().setup().clone();
    assert_eq!(setup.majorant.edges(), &[0.0, 0.7, 1.4, 2.6, 4.0]);
    // Drag the last segment's level up: its edges stay, only its value changes.
    let from = screen(&harness, 3.3, 0.3);
    let to = screen(&harness, 3.3, 1.0);
    drag(&mut harness, from, to);
    let MajorantSpec::Segments(segments) = &harness.state().model.doc().file().majorant else {
        panic!("still segments")
    };
    assert_eq!(segments.len(), 4);
    assert_eq!([segments[3][0], segments[3][1]], [2.6, 4.0]);
    assert!((segments[3][2] - 1.0).abs() < 0.1, "{segments:?}");
    assert_eq!(segments[0], [0.0, 0.7, 0.6]);
}

#[test]
fn a_renderers_grid_shows_its_cells_and_a_better_grid_can_be_suggested_and_used() {
    use nullscope_core::MajorantSpec;
    let mut harness = harness();
    // The last segment (0.15) is below μt = 0.2 there.
    let file = renderer_ray(&harness, 0.15);
    harness.state_mut().model.edit(file).expect("a valid scene");
    harness.run_steps(2);
    // A renderer's segments show the cell strip at once; the checkbox hides it.
    harness.get_by_label("cell strip");
    harness.get_by_label("cell strip: ∫μt/∫μmaj").click();
    harness.run_steps(2);
    assert!(harness.query_by_label("cell strip").is_none());
    harness.get_by_label("cell strip: ∫μt/∫μmaj").click();
    harness.run_steps(2);
    harness.get_by_label("cell strip");
    // Suggest a grid for a crossing weight of 0.5 lookups per cell, and use it.
    // Through accesskit: the side panel may hold them below its scrolled view.
    harness.get_by_label("Suggest a grid").click_accesskit();
    harness.run_steps(2);
    harness.state_mut().majorant_panel.crossing_weight = 0.5;
    harness.get_by_label("Suggest").click_accesskit();
    harness.run_steps(2);
    let (cells, best, current) = {
        let found = harness
            .state()
            .majorant_panel
            .suggestion
            .as_ref()
            .expect("a suggestion");
        (
            found.grid.best.cells,
            found.grid.best.cost_per_efficiency,
            found.current.clone(),
        )
    };
    assert!(!current.bounding, "the last segment is too low");
    assert_eq!(current.cells, 4);
    assert!(best.is_finite());
    harness
        .get_by_label(&format!("Use the suggested {cells}-cell grid"))
        .click_accesskit();
    harness.run_steps(2);
    assert_eq!(
        harness.state().model.doc().file().majorant,
        MajorantSpec::Grid { cells, scale: 1.0 }
    );
    assert!(
        harness
            .state()
            .model
            .doc()
            .setup()
            .diagnostics()
            .bound
            .bounding
    );
    // A suggestion of an earlier scene says so.
    harness.get_by_label_contains("The scene changed: suggest again.");
}

/// Where the majorant does not bound, the status bar warns in red of a method it biases (delta
/// tracking) and only notes it for one that stays unbiased (weighted delta tracking).
#[test]
fn a_majorant_that_does_not_bound_warns_of_bias_and_notes_the_rest() {
    let mut harness = harness();
    harness.state_mut().model.load_preset("non-bounding");
    harness
        .state_mut()
        .model
        .set_method(nullscope_core::Method::Delta);
    harness.run_steps(3);
    harness.get_by_label_contains("warning: majorant does not bound on [");
    assert!(harness.query_by_label_contains("note: majorant").is_none());
    harness
        .state_mut()
        .model
        .set_method(nullscope_core::Method::WeightedDelta);
    harness.run_steps(3);
    harness.get_by_label_contains("note: majorant does not bound on [");
    harness.get_by_label_contains("stays unbiased");
    assert!(
        harness
            .query_by_label_contains("warning: majorant")
            .is_none()
    );
}
