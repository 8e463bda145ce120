//! The app, driven headlessly through its real UI with egui_kittest (no display, no GPU).
#![cfg(feature = "gui")]

use egui::accesskit::Role;
use egui::{Key, Modifiers, Pos2};
use egui_kittest::{
    Harness,
    kittest::{NodeT, Queryable},
};
use egui_plot::PlotPoint;
use nullscope::app::{NullscopeApp, animation, edit, setup_context};
use nullscope_core::{ComponentSpec, MajorantSpec};

/// The app on its default scene, with walks accumulated on the UI thread (deterministic).
fn harness() -> Harness<'static, NullscopeApp> {
    let mut harness = Harness::builder()
        .with_size([1280.0, 800.0])
        .with_step_dt(1.0 / 60.0)
        .with_context_setup(setup_context)
        .build_ui_state(
            |ui, app: &mut NullscopeApp| app.ui_root(ui),
            NullscopeApp::time_sliced(),
        );
    harness.run_steps(3);
    harness
}

fn load_preset(harness: &mut Harness<'static, NullscopeApp>, name: &str) {
    harness
        .get_by_role_and_label(Role::ComboBox, "Preset")
        .click();
    harness.run_steps(2);
    harness.get_by_label(name).click();
    harness.run_steps(2);
}

/// Screen position of a plot point in the central plot, as last drawn.
fn screen(harness: &Harness<'static, NullscopeApp>, t: f64, mu: f64) -> Pos2 {
    let screen_from_plot = harness
        .state()
        .plot_panel
        .last_screen_from_plot
        .expect("the plot was drawn");
    screen_from_plot.position_from_point(&PlotPoint::new(t, mu))
}

/// Presses at `from`, moves to `to` in a few steps, and releases there.
fn drag(harness: &mut Harness<'static, NullscopeApp>, from: Pos2, to: Pos2) {
    harness.hover_at(from);
    harness.run_steps(1);
    harness.drag_at(from);
    harness.run_steps(1);
    for k in 1..=6 {
        harness.hover_at(from + (to - from) * (k as f32 / 6.0));
        harness.run_steps(1);
    }
    harness.drop_at(to);
    harness.run_steps(2);
}

fn pause(harness: &mut Harness<'static, NullscopeApp>) {
    if harness.state().model.animation.playing {
        harness.key_press(Key::Space);
        harness.run_steps(1);
    }
    assert!(!harness.state().model.animation.playing);
}

#[test]
fn starts_on_the_smooth_cloud_animating() {
    let mut harness = harness();
    let model = &harness.state().model;
    assert_eq!(
        model.doc().file().name,
        "Smooth cloud, loose constant majorant"
    );
    assert_eq!(model.doc().file().majorant, MajorantSpec::Constant(2.0));
    assert!(model.animation.playing);
    assert!(!model.animation.trace.is_empty());
    harness.run_steps(120);
    assert!(harness.state().model.animation.revealed > 0);
    // The status bar shows the exact transmittance from the core.
    let exact = harness
        .state()
        .model
        .doc()
        .derived()
        .reference
        .transmittance;
    harness.get_by_label_contains(&format!("T(L) exact {exact:.5}"));
}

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
    assert!(model.doc().setup().diagnostics.bound.bounding);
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
    assert!(!model.doc().setup().diagnostics.bound.bounding);
    harness.get_by_label_contains("warning: majorant does not bound on [");
    harness.get_by_label_contains("delta is biased here");
    // And the majorant section says so too.
    harness.get_by_label_contains("does NOT bound μt on");
}

#[test]
fn stepping_shows_the_events_of_a_walk_in_order() {
    let mut harness = harness();
    pause(&mut harness);
    harness.key_press(Key::N);
    harness.run_steps(1);
    harness.get_by_label("show the events of this walk").click();
    harness.run_steps(1);
    // A walk with at least three events: walks are seeded, so this is deterministic.
    while harness.state().model.animation.trace.len() < 3 {
        harness.key_press(Key::N);
        harness.run_steps(1);
    }
    let trace = harness.state().model.animation.trace.clone();
    assert_eq!(harness.state().model.animation.revealed, 0);
    let method = harness.state().model.method;
    for step in 1..=trace.len() {
        harness.key_press(Key::ArrowRight);
        harness.run_steps(1);
        assert_eq!(harness.state().model.animation.revealed, step);
        for (index, event) in trace.iter().enumerate() {
            let line = animation::log_line(method, index, event);
            let shown = harness.query_by_label(&line).is_some();
            assert_eq!(
                shown,
                index < step,
                "event {index} after {step} steps: {line}"
            );
        }
    }
    // The last event ends the walk: an escape at L or a real collision.
    let last = trace.last().expect("events");
    assert!(last.kind.is_real() || last.kind == nullscope_core::EventKind::Escape);
    // Times are increasing along a delta-tracking walk.
    assert!(trace.windows(2).all(|pair| pair[0].t <= pair[1].t));
}

#[test]
fn running_many_walks_fills_the_histogram_and_an_edit_resets_it() {
    let mut harness = harness();
    harness.get_by_label("Run many walks").click();
    harness.run_steps(1);
    for _ in 0..200 {
        harness.run_steps(1);
        let walks = harness
            .state()
            .model
            .engine
            .total()
            .map_or(0, |t| t.walks());
        if walks >= 20_000 {
            break;
        }
    }
    let model = &harness.state().model;
    let total = model.engine.total().expect("statistics");
    assert!(total.walks() >= 20_000, "{}", total.walks());
    let histogram = &total.histogram;
    assert_eq!(histogram.samples, total.walks());
    assert!(histogram.weights.iter().filter(|&&w| w > 0.0).count() > 40);
    // The estimate agrees with the exact T(L).
    let exact = model.doc().derived().reference.transmittance;
    assert!((total.estimate.mean - exact).abs() < 5.0 * total.estimate.std_error());
    let walks_before = total.walks();

    // An edit ("Fit tight") resets the statistics.
    harness.get_by_label("Fit tight").click();
    harness.run_steps(1);
    let model = &harness.state().model;
    let walks_after = model.engine.total().map_or(0, |t| t.walks());
    assert!(
        walks_after < walks_before / 2,
        "{walks_after} vs {walks_before}"
    );
    assert!(
        matches!(model.doc().file().majorant, MajorantSpec::Constant(v) if (1.4..1.5).contains(&v))
    );
    assert!(model.engine.is_running());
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
    load_preset(&mut harness, "Majorant that does not bound");
    let count = edit::points(harness.state().model.doc().file(), 0)
        .expect("points")
        .len();
    let at = screen(&harness, 2.6, 0.6);
    harness.hover_at(at);
    // Let the clicks that loaded the preset age, or egui counts a triple click.
    harness.run_steps(40);
    // All four in one frame, so that the two clicks are close enough in time.
    for pressed in [true, false, true, false] {
        harness.input_mut().events.push(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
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
fn every_method_is_in_the_picker_and_runs() {
    let mut harness = harness();
    load_preset(&mut harness, "Two overlapping volumes");
    for &method in nullscope_core::Method::ALL {
        harness
            .get_by_role_and_label(Role::ComboBox, "Method")
            .click();
        harness.run_steps(2);
        harness.get_by_label(method.name()).click();
        harness.run_steps(2);
        assert_eq!(harness.state().model.method, method);
        // Step through a few events of each; none panics.
        for _ in 0..5 {
            harness.key_press(Key::ArrowRight);
            harness.run_steps(1);
        }
    }
}

#[test]
fn the_scene_and_settings_are_saved() {
    let mut harness = harness();
    harness.get_by_label("Fit tight").click();
    harness.run_steps(1);
    let saved = harness.state().model.saved();
    let text = ron::to_string(&saved).unwrap();
    let restored: nullscope::app::Saved = ron::from_str(&text).unwrap();
    let app = NullscopeApp::with_saved(
        Some(restored),
        nullscope::app::engine::Engine::time_sliced(),
    );
    assert_eq!(app.model.doc().file(), harness.state().model.doc().file());
    assert_eq!(app.model.method, harness.state().model.method);
}

#[test]
fn the_worker_thread_accumulates() {
    use nullscope::app::engine::Engine;
    let doc = nullscope::app::document::Document::default();
    let mut engine = Engine::threaded();
    assert!(engine.is_threaded());
    let prepared = nullscope_core::Method::Delta
        .prepare(doc.setup())
        .expect("delta runs on the default scene");
    engine.start(std::sync::Arc::new(prepared));
    let start = std::time::Instant::now();
    while engine.total().map_or(0, |t| t.walks()) < 10_000 {
        assert!(
            start.elapsed().as_secs() < 30,
            "the worker produced nothing"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
        engine.pump(std::time::Duration::ZERO);
    }
    assert!(engine.walks_per_second() > 0.0);
    engine.reset();
    assert!(engine.total().is_none());
}

/// Two workers share one walk counter: after a pause the walks counted are exactly `0..n`, the
/// same walks one `run_range` runs (the integer counts agree exactly, the mean to rounding), and
/// a resume goes on after them.
#[test]
fn two_workers_count_every_walk_once() {
    use nullscope::app::engine::{ACCUMULATION_SEED, Engine, HISTOGRAM_BINS};
    let doc = nullscope::app::document::Document::default();
    let prepared = std::sync::Arc::new(
        nullscope_core::Method::Delta
            .prepare(doc.setup())
            .expect("delta runs on the default scene"),
    );
    let mut engine = Engine::with_workers(2);
    assert_eq!(engine.workers(), 2);
    // Pumps until `done`, for at most 30 s.
    let pump_until = |engine: &mut Engine, done: &dyn Fn(&Engine) -> bool, what: &str| {
        let start = std::time::Instant::now();
        while !done(engine) {
            assert!(start.elapsed().as_secs() < 30, "{what}");
            std::thread::sleep(std::time::Duration::from_millis(2));
            engine.pump(std::time::Duration::ZERO);
        }
    };
    for _ in 0..2 {
        let target = engine.claimed_walks() + 20_000;
        engine.resume(std::sync::Arc::clone(&prepared));
        pump_until(
            &mut engine,
            &|engine| engine.total().map_or(0, |t| t.walks()) >= target,
            "the workers produced nothing",
        );
        engine.pause();
        pump_until(
            &mut engine,
            &|engine| !engine.has_slices_in_flight(),
            "slices never arrived",
        );
        let total = engine.total().expect("walks were accumulated");
        let walks = total.walks();
        assert_eq!(walks, engine.claimed_walks());
        let mut reference =
            nullscope_core::Accumulator::for_setup(prepared.setup(), HISTOGRAM_BINS);
        nullscope_core::stats::run_range(
            &prepared,
            ACCUMULATION_SEED,
            0,
            walks,
            &mut reference,
            |_, _| {},
        );
        assert_eq!(total.tentative, reference.tentative);
        assert_eq!(total.lookups, reference.lookups);
        assert_eq!(total.absorptions, reference.absorptions);
        assert_eq!(total.scatterings, reference.scatterings);
        assert_eq!(total.escapes, reference.escapes);
        assert!(
            (total.estimate.mean - reference.estimate.mean).abs() <= 1e-12,
            "{} against {}",
            total.estimate.mean,
            reference.estimate.mean
        );
    }
    assert!(engine.walks_per_second() > 0.0);
    assert!(engine.walks_per_second_per_core() > 0.0);
    engine.reset();
    assert!(engine.total().is_none());
    assert_eq!(engine.claimed_walks(), 0);
}

#[test]
fn freehand_paint_draws_the_profile() {
    let mut harness = harness();
    // The default cloud is an expression; painting turns it into points.
    harness.get_by_label("Freehand paint").click();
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
    let medium = &model.doc().derived().scene.medium;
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
fn space_toggles_once_even_with_the_play_button_focused() {
    let mut harness = harness();
    harness.get_by_label("Pause (Space)").click();
    harness.run_steps(1);
    assert!(!harness.state().model.animation.playing);
    harness.key_press(Key::Space);
    harness.run_steps(1);
    assert!(harness.state().model.animation.playing);
}

#[test]
fn the_command_line_start_loads_a_scene_a_method_and_runs_many() {
    use nullscope::app::{StartScene, Startup};
    use nullscope_core::Method;
    let mut app = NullscopeApp::time_sliced();
    app.start(&Startup {
        scene: Some(StartScene::Preset("step".into())),
        method: Some(Method::Ratio),
        run_many: true,
        ..Startup::default()
    });
    assert_eq!(app.model.doc().file().name, "Step over fog");
    assert_eq!(app.model.method, Method::Ratio);
    assert!(app.model.accumulate && app.model.engine.is_running());

    // A scene the command line read: loaded, and the notice names its source.
    let dir = std::env::temp_dir().join(format!("nullscope-start-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("dump.csv");
    std::fs::write(&csv, "t,mu\n0,0.5\n1,2\n3,0.5\n").unwrap();
    let mut app = NullscopeApp::time_sliced();
    let file = nullscope_core::csv::load_scene_or_csv(&csv, app.model.doc().file()).unwrap();
    app.start(&Startup {
        scene: Some(StartScene::File {
            file,
            source: csv.display().to_string(),
        }),
        ..Startup::default()
    });
    assert_eq!(app.model.doc().file().length, 3.0);
    assert!((app.model.doc().derived().scene.medium.sigma_t(1.0) - 2.0).abs() < 1e-12);
    let notice = app.model.notice.clone().expect("a notice");
    assert!(
        !notice.error && notice.text.contains("dump.csv"),
        "{notice:?}"
    );

    // One that the core refuses (a negative μt) keeps the scene and says why.
    let before = app.model.doc().file().clone();
    let mut bad = before.clone();
    bad.extinction = vec![ComponentSpec::Homogeneous(-1.0)];
    app.start(&Startup {
        scene: Some(StartScene::File {
            file: bad,
            source: "bad.json".into(),
        }),
        ..Startup::default()
    });
    assert_eq!(app.model.doc().file(), &before);
    let notice = app.model.notice.clone().expect("a notice");
    assert!(
        notice.error && notice.text.contains("bad.json"),
        "{notice:?}"
    );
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
fn the_state_is_saved_atomically_and_a_corrupt_one_is_kept_aside() {
    use nullscope::app::engine::Engine;
    use nullscope::app::persist::StateFile;
    let dir = std::env::temp_dir().join(format!("nullscope-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state.ron");
    let _ = std::fs::remove_file(&path);

    // Saved, then restored on the next start.
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    let state_file = StateFile::at(&path);
    state_file.save(&harness.state().model.saved()).unwrap();
    let app = NullscopeApp::with_state_file(Some(state_file.clone()), Engine::time_sliced());
    assert_eq!(app.model.doc().file().name, "Step over fog");
    assert!(app.model.notice.is_none());

    // A state cut short by a crash (as a non-atomic write would leave it): the app starts on the
    // default scene, says so, and keeps the file.
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() / 2]).unwrap();
    let app = NullscopeApp::with_state_file(Some(state_file), Engine::time_sliced());
    assert_eq!(
        app.model.doc().file().name,
        "Smooth cloud, loose constant majorant"
    );
    let notice = app.model.notice.as_ref().expect("a notice");
    assert!(
        notice.error && notice.text.contains("could not be read"),
        "{notice:?}"
    );
    let kept = dir.join("state.ron.corrupt");
    assert_eq!(
        std::fs::read_to_string(&kept).unwrap(),
        &text[..text.len() / 2]
    );
    assert!(!path.exists());
}

#[test]
fn the_light_is_dragged_in_the_strip_and_the_pdf_panel_shows_its_estimators() {
    let mut harness = harness();
    load_preset(&mut harness, "Point light close to the ray, thin haze");
    harness
        .get_by_role_and_label(Role::ComboBox, "Method")
        .click();
    harness.run_steps(2);
    harness.get_by_label("equiangular").click();
    harness.run_steps(2);
    assert_eq!(harness.state().model.method.name(), "equiangular");
    harness.get_by_label("Distance pdfs toward the light");
    harness.get_by_label_contains("L_ss exact");
    pause(&mut harness);
    let before = harness
        .state()
        .model
        .doc()
        .file()
        .light
        .clone()
        .expect("a light");
    let from = harness
        .state()
        .plot_panel
        .light_position(&harness.state().model)
        .expect("the light is drawn");
    // Half a unit along the ray, and away from it.
    let to_t = screen(&harness, before.at + 0.5, 0.0).x;
    drag(&mut harness, from, Pos2::new(to_t, from.y - 12.0));
    let after = harness
        .state()
        .model
        .doc()
        .file()
        .light
        .clone()
        .expect("a light");
    assert!((after.at - (before.at + 0.5)).abs() < 0.05, "{after:?}");
    assert!(after.distance > before.distance, "{after:?}");
    // The exact L_ss follows the light; undo puts it back.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_steps(2);
    assert_eq!(harness.state().model.doc().file().light, Some(before));
}

#[test]
fn a_chromatic_scene_runs_spectral_tracking_with_each_scheme() {
    let mut harness = harness();
    load_preset(
        &mut harness,
        "RGB cloud: red, green and blue differ by 6.7x",
    );
    assert!(
        harness.state().model.doc().setup().is_chromatic(),
        "{}",
        harness.state().model.doc().file().name
    );
    harness
        .get_by_role_and_label(Role::ComboBox, "Method")
        .click();
    harness.run_steps(2);
    harness.get_by_label("spectral").click();
    harness.run_steps(2);
    for scheme in ["max", "average", "history"] {
        harness.get_by_label(scheme).click();
        harness.run_steps(2);
        let spec = nullscope_core::methods::spectral::SCHEME;
        let value = harness.state().model.doc().setup().setting(&spec);
        assert_eq!(spec.choice_name(value), Some(scheme));
        for _ in 0..4 {
            harness.key_press(Key::ArrowRight);
            harness.run_steps(1);
        }
    }
    // Each channel's exact T(L) is on screen before any walk.
    for channel in ["red", "green", "blue"] {
        harness.get_by_label_contains(&format!("T(L) {channel} exact"));
    }
    harness.get_by_label_contains("w per channel");
}

/// SplitMix64: the monkey's fixed-seed source of randomness.
struct Monkey(u64);

impl Monkey {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    /// A point in `[x0, x1] × [y0, y1]`.
    fn point(&mut self, x0: f32, x1: f32, y0: f32, y1: f32) -> Pos2 {
        let u = (self.next() >> 11) as f32 / (1u64 << 53) as f32;
        let v = (self.next() >> 11) as f32 / (1u64 << 53) as f32;
        Pos2::new(x0 + u * (x1 - x0), y0 + v * (y1 - y0))
    }
}

/// Random input to the real app, with fixed seeds: clicks and drags over the plots and the side
/// panel (the toolbar's file dialogs excepted), keys, typed text, preset and method switches,
/// undo and redo. No panic; the document stays a valid scene; every frame's UI time is bounded;
/// and undoing a round's edits restores the scene it started from.
#[test]
fn a_monkey_of_random_input_breaks_nothing() {
    let presets: Vec<String> = nullscope_core::Preset::all()
        .map(|preset| preset.file().expect("a preset").name)
        .collect();
    let mut events = 0;
    let mut slowest = std::time::Duration::ZERO;
    for seed in [1u64, 2, 3, 4, 5] {
        let mut monkey = Monkey(seed);
        let mut harness = harness();
        let first = harness.state().model.doc().file().clone();
        // Start each round on a preset, so that a round begins with its own undo history.
        // Not the default preset, whose name is on the box already.
        let start_preset = &presets[1 + monkey.below(presets.len() as u64 - 1) as usize];
        load_preset(&mut harness, start_preset);
        for _ in 0..400 {
            let action = monkey.below(14);
            match action {
                0 => {
                    let at = monkey.point(450.0, 1270.0, 200.0, 430.0);
                    harness.hover_at(at);
                    harness.run_steps(1);
                    harness.drag_at(at);
                    harness.drop_at(at);
                }
                1 => {
                    let from = monkey.point(450.0, 1270.0, 60.0, 720.0);
                    let to = monkey.point(450.0, 1270.0, 60.0, 720.0);
                    drag(&mut harness, from, to);
                }
                2 => harness.key_press(Key::Space),
                3 => harness.key_press(Key::ArrowRight),
                4 => harness.key_press(Key::N),
                5 => harness.key_press_modifiers(Modifiers::COMMAND, Key::Z),
                6 => harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z),
                7 => harness.key_press(Key::Delete),
                8 => {
                    let at = monkey.point(10.0, 430.0, 40.0, 720.0);
                    harness.hover_at(at);
                    harness.run_steps(1);
                    harness.drag_at(at);
                    harness.drop_at(at);
                }
                9 => {
                    let texts = ["1+t", "((", "0.5", "-3", "1e308", "sin(t", "2*t^2", "x"];
                    harness.event(egui::Event::Text(
                        texts[monkey.below(texts.len() as u64) as usize].to_owned(),
                    ));
                    if monkey.below(2) == 0 {
                        harness.key_press(Key::Enter);
                    }
                }
                10 => {
                    let name = &presets[monkey.below(presets.len() as u64) as usize];
                    harness.key_press(Key::Escape);
                    harness.run_steps(1);
                    harness
                        .get_by_role_and_label(Role::ComboBox, "Preset")
                        .click();
                    harness.run_steps(2);
                    // The current preset's name is on the box too: the menu's item is the last.
                    if let Some(item) = harness.query_all_by_label(name).last() {
                        item.click();
                    }
                }
                11 => {
                    harness.key_press(Key::Escape);
                    harness.run_steps(1);
                    let methods = nullscope_core::Method::ALL;
                    let method = methods[monkey.below(methods.len() as u64) as usize];
                    harness
                        .get_by_role_and_label(Role::ComboBox, "Method")
                        .click();
                    harness.run_steps(2);
                    if let Some(item) = harness.query_by_label(method.name()) {
                        item.click();
                    }
                }
                12 => {
                    let at = monkey.point(450.0, 1270.0, 200.0, 430.0);
                    for pressed in [true, false, true, false] {
                        harness.input_mut().events.push(egui::Event::PointerButton {
                            pos: at,
                            button: egui::PointerButton::Primary,
                            pressed,
                            modifiers: Modifiers::NONE,
                        });
                    }
                }
                _ => {
                    let at = monkey.point(450.0, 1270.0, 200.0, 430.0);
                    harness.hover_at(at);
                    harness.run_steps(1);
                    harness.event(egui::Event::PointerButton {
                        pos: at,
                        button: egui::PointerButton::Secondary,
                        pressed: true,
                        modifiers: Modifiers::NONE,
                    });
                    harness.event(egui::Event::PointerButton {
                        pos: at,
                        button: egui::PointerButton::Secondary,
                        pressed: false,
                        modifiers: Modifiers::NONE,
                    });
                }
            }
            let frame = std::time::Instant::now();
            harness.run_steps(1);
            let elapsed = frame.elapsed();
            slowest = slowest.max(elapsed);
            assert!(
                elapsed < std::time::Duration::from_secs(2),
                "seed {seed}: a frame took {elapsed:?} after action {action}"
            );
            let file = harness.state().model.doc().file().clone();
            assert!(
                nullscope_core::Scene::new(file).is_ok(),
                "seed {seed}: the document is not a valid scene after action {action}"
            );
            events += 1;
        }
        // Undo every edit: back to the first scene (the undo history holds up to 200 steps; a
        // round makes fewer).
        harness.key_press(Key::Escape);
        harness.run_steps(2);
        let mut undone = 0;
        while harness.state().model.doc().can_undo() && undone < 1000 {
            harness.state_mut().model.undo();
            undone += 1;
        }
        assert!(
            undone < 200,
            "seed {seed}: {undone} undo steps, more than the history keeps"
        );
        // The preset's own load is an undo step too: the file before it is the previous scene,
        // so step forward again to the round's start only if the first step undid the load.
        // Random undos may have gone back past the round's preset and forked the history; its
        // start is the app's first scene either way.
        assert_eq!(
            harness.state().model.doc().file(),
            &first,
            "seed {seed}: undo did not restore the first scene ({undone} steps undone)"
        );
    }
    eprintln!("monkey: {events} random events, slowest frame {slowest:?}");
    assert_eq!(events, 2000);
}

#[test]
fn a_lesson_advances_sets_its_scene_and_checks_its_task() {
    use nullscope::app::Startup;
    let lesson = nullscope_core::lesson::Lesson::find("course")
        .expect("shipped")
        .expect("valid");
    let steps = lesson.steps.clone();
    let mut harness = harness();
    harness.state_mut().start(&Startup {
        lesson: Some(lesson),
        ..Startup::default()
    });
    harness.run_steps(3);
    // Step 1 opens its scene and method.
    assert_eq!(harness.state().model.doc().file(), &steps[0].scene);
    assert_eq!(harness.state().model.method, steps[0].method);
    harness.get_by_label_contains("step 1 of");
    // Next, through every step: each opens its own scene and method.
    for (index, step) in steps.iter().enumerate().skip(1) {
        harness.get_by_label("Next >").click();
        harness.run_steps(3);
        let model = &harness.state().model;
        assert_eq!(model.doc().file(), &step.scene, "step {}", index + 1);
        assert_eq!(model.method, step.method, "step {}", index + 1);
        assert_eq!(harness.state().lesson_panel.step, index);
    }
    // The step on majorants: its check says "to do" until the majorant is fitted tight.
    let tight = steps
        .iter()
        .position(|step| {
            matches!(
                step.check,
                Some(nullscope_core::lesson::Check::EfficiencyAtLeast(_))
            )
        })
        .expect("a step about majorants");
    harness
        .get_by_label((tight + 1).to_string().as_str())
        .click();
    harness.run_steps(3);
    assert_eq!(
        harness.state().lesson_panel.done(&harness.state().model),
        Some(false)
    );
    harness.get_by_label_contains("to do:");
    // Through accesskit: the button may lie below the side panel's scrolled view.
    harness.get_by_label("Fit tight").click_accesskit();
    harness.run_steps(3);
    assert_eq!(
        harness.state().lesson_panel.done(&harness.state().model),
        Some(true)
    );
    harness.get_by_label_contains("done:");
    // Back goes back one step.
    harness.get_by_label("< Back").click();
    harness.run_steps(3);
    assert_eq!(harness.state().lesson_panel.step, tight - 1);
}

#[test]
fn the_gauge_splits_at_mu_t_and_the_event_log_steps_to_a_row() {
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    pause(&mut harness);
    // A delta walk with a few events.
    while harness.state().model.animation.trace.len() < 3 {
        harness.key_press(Key::N);
        harness.run_steps(1);
    }
    for _ in 0..3 {
        harness.key_press(Key::ArrowRight);
        harness.run_steps(1);
    }
    let (event, _) = harness.state().model.animation.current().expect("an event");
    let event = *event;
    let gauge = nullscope::app::plot::gauge_parts(&event).expect("a decided event");
    let (sigma_t, height) = (event.sigma_t.expect("μt"), event.height.expect("u·μmaj"));
    // A bounding majorant: the real part is μt/μmaj, and u·μmaj sits at height/μmaj.
    assert!(
        (gauge.parts[0].0 - sigma_t / event.sigma_maj).abs() < 1e-12,
        "{gauge:?}"
    );
    assert!((gauge.marker - height / event.sigma_maj).abs() < 1e-12);
    let total: f64 = gauge.parts.iter().map(|part| part.0).sum();
    assert!((total - 1.0).abs() < 1e-12);
    // The event log: one row per event shown; a click on the first steps back to it.
    harness.get_by_label("show the events of this walk").click();
    harness.run_steps(1);
    let method = harness.state().model.method;
    let first = animation::log_line(method, 0, &harness.state().model.animation.trace[0]);
    harness.get_by_label(&first).click();
    harness.run_steps(1);
    assert_eq!(harness.state().model.animation.revealed, 1);
    assert!(!harness.state().model.animation.playing);
}

/// The descriptions (hover texts) of every widget on screen.
fn descriptions(harness: &Harness<'static, NullscopeApp>) -> Vec<String> {
    harness
        .query_all(egui_kittest::kittest::By::new().predicate(|node| node.description().is_some()))
        .filter_map(|node| node.accesskit_node().description())
        .collect()
}

#[test]
fn every_glossary_term_has_a_tooltip_on_screen() {
    use nullscope::app::glossary::Term;
    let mut harness = harness();
    let mut seen: Vec<String> = descriptions(&harness);
    // The terms of other methods show with them: a weighted one, ray marching, decomposition
    // (its control, its residual and its control sample), overlapping volumes, and the evaluation
    // points of a power series.
    for (preset, method) in [
        ("Step over fog", nullscope_core::Method::Ratio),
        ("Step over fog", nullscope_core::Method::RayMarching),
        ("Step over fog", nullscope_core::Method::PseriesCmf),
        ("Step over fog", nullscope_core::Method::Decomposition),
        (
            "Two overlapping volumes",
            nullscope_core::Method::Overlapping,
        ),
    ] {
        if harness.state().model.doc().file().name != preset {
            load_preset(&mut harness, preset);
        }
        harness.state_mut().model.set_method(method);
        harness.run_steps(2);
        // Step until the walk has shown a few events.
        for _ in 0..6 {
            harness.key_press(Key::ArrowRight);
            harness.run_steps(1);
        }
        seen.extend(descriptions(&harness));
    }
    // σ shows with the estimate, once walks have run.
    harness.get_by_label("Run many walks").click();
    harness.run_steps(20);
    seen.extend(descriptions(&harness));
    let missing: Vec<&str> = Term::ALL
        .iter()
        .filter(|term| !seen.iter().any(|text| text == term.meaning()))
        .map(|term| term.name())
        .collect();
    assert!(missing.is_empty(), "no tooltip on screen for {missing:?}");
}

#[test]
fn the_weight_strip_the_residual_strip_and_the_running_estimate_show() {
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    harness
        .state_mut()
        .model
        .set_method(nullscope_core::Method::Ratio);
    harness.run_steps(2);
    // A weighted method has the weight strip under the plot.
    assert!(harness.query_by_label("weight strip").is_some());
    harness.get_by_label("Run many walks").click();
    for _ in 0..120 {
        harness.run_steps(1);
    }
    let history = harness.state().model.engine.history().to_vec();
    assert!(history.len() > 5, "{history:?}");
    // The history is the running estimate at walk counts growing by a few percent, up to the
    // total's.
    assert!(history.windows(2).all(|pair| pair[1].walks > pair[0].walks));
    let total = harness.state().model.engine.total().expect("walks").clone();
    let last = history.last().expect("points");
    assert!(last.walks <= total.walks());
    assert!(last.walks as f64 * 1.05 >= total.walks() as f64);
    assert!(harness.query_by_label("convergence plot").is_some());
    // Delta tracking has no weight strip; its histogram has the residual strip.
    harness
        .state_mut()
        .model
        .set_method(nullscope_core::Method::Delta);
    harness.run_steps(30);
    assert!(harness.query_by_label("weight strip").is_none());
    let panel = &harness.state().histogram_panel;
    assert_eq!(
        panel.exact_bins.len(),
        nullscope::app::engine::HISTOGRAM_BINS
    );
    // The exact bins integrate to 1 − T(L).
    let length = harness.state().model.doc().file().length;
    let mass: f64 = panel.exact_bins.iter().sum::<f64>() * length / panel.exact_bins.len() as f64;
    let exact = harness
        .state()
        .model
        .doc()
        .derived()
        .reference
        .transmittance;
    assert!(
        (mass - (1.0 - exact)).abs() < 1e-9,
        "{mass} vs {}",
        1.0 - exact
    );
}

#[test]
fn an_estimator_of_evaluation_points_animates_them_and_tests_nothing() {
    use nullscope_core::{EventKind, Method};
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    harness
        .state_mut()
        .model
        .set_method(Method::UnbiasedRayMarching);
    harness.run_steps(2);
    for _ in 0..3 {
        harness.key_press(Key::ArrowRight);
        harness.run_steps(1);
    }
    {
        let animation = &harness.state().model.animation;
        let (event, testing) = animation.current().expect("an event shown");
        // A comb's point: looked up, not tested, and the photon does not fly to it.
        assert_eq!(event.kind, EventKind::Evaluation);
        assert!(!testing, "an evaluation point has no outcome to hold back");
        assert_eq!(event.component, Some(0), "the first comb");
        assert!(event.sigma_t.is_some());
        assert_eq!(animation.photon_t(), 0.0);
        let caption = Method::UnbiasedRayMarching
            .info()
            .caption(animation.revealed, event);
        assert!(caption.contains("comb"), "{caption}");
        assert!(!caption.contains("testing"), "{caption}");
    }
    // Its weights show as dots in the strip; it walks no majorant, so the particle strip has no
    // fictitious particles.
    assert!(harness.query_by_label("weight strip").is_some());
    assert!(harness.query_by_label("fictitious particles,").is_none());
    // A power series draws its points from the majorant: the fictitious particles are back.
    harness.state_mut().model.set_method(Method::PseriesRatio);
    harness.run_steps(2);
    assert!(harness.query_by_label("fictitious particles,").is_some());
}

#[test]
fn a_thin_spike_is_zoomed_past_and_can_be_shown_whole() {
    let mut harness = harness();
    load_preset(
        &mut harness,
        "Thin spike (narrower than the ray-marching step)",
    );
    harness.run_steps(2);
    let top_of = |harness: &Harness<'static, NullscopeApp>| {
        harness
            .state()
            .plot_panel
            .last_screen_from_plot
            .expect("drawn")
            .bounds()
            .max()[1]
    };
    let peak = harness
        .state()
        .model
        .doc()
        .setup()
        .majorant
        .values()
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let zoomed = top_of(&harness);
    assert!(zoomed < 0.2 * peak, "zoomed top {zoomed}, peak {peak}");
    harness.get_by_label("zoom").click();
    harness.run_steps(2);
    let whole = top_of(&harness);
    assert!(whole > peak, "whole top {whole}, peak {peak}");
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
    assert!(shown.len() < 20, "{} of 200 drawn", shown.len());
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
fn the_layout_holds_still_from_frame_to_frame() {
    // A panel whose content is a little shorter or taller than the panel resizes itself every
    // frame; the plot then moves under a drag. Its frame must not move while walks animate and
    // accumulate, for a free-path method and a weighted one.
    let mut harness = harness();
    for method in [nullscope_core::Method::Delta, nullscope_core::Method::Ratio] {
        harness.state_mut().model.set_method(method);
        harness.state_mut().model.set_accumulate(true);
        harness.run_steps(3);
        let first = *harness
            .state()
            .plot_panel
            .last_screen_from_plot
            .expect("drawn")
            .frame();
        for step in 0..40 {
            harness.run_steps(1);
            let frame = *harness
                .state()
                .plot_panel
                .last_screen_from_plot
                .expect("drawn")
                .frame();
            assert_eq!(frame, first, "{method}: step {step}");
        }
    }
}

#[test]
fn readme_gives_every_glossary_term_as_the_app_does() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/app.md"))
        .expect("docs/app.md");
    for term in nullscope::app::glossary::Term::ALL {
        let line = format!("- **{}**: {}", term.name(), term.meaning());
        assert!(readme.contains(&line), "docs/app.md lacks: {line}");
    }
}

#[test]
fn the_comparison_fills_in_and_sorts_by_efficiency() {
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    harness.get_by_label("Compare").click();
    harness.run_steps(2);
    harness.state_mut().compare_panel.walks = 4000;
    harness.get_by_label("Run every method").click();
    harness.run_steps(1);
    assert!(harness.state().compare_panel.is_running());
    for _ in 0..3000 {
        harness.run_steps(1);
        if !harness.state().compare_panel.is_running() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let panel = &harness.state().compare_panel;
    assert!(!panel.is_running(), "the comparison ended");
    assert!(panel.rows.len() >= 10, "{} rows", panel.rows.len());
    assert!(panel.rows.iter().any(|row| row.method == "delta"));
    // Each row is its method's run with the same walks and seed.
    let scene = harness.state().model.doc().derived().scene.clone();
    let options = nullscope_core::methods::RunOptions {
        allow_bias: true,
        ..nullscope::app::document::app_options()
    };
    let (report, _) = nullscope_core::report::run_report(
        &scene,
        nullscope_core::Method::Ratio,
        &options,
        4000,
        1,
        None,
        Default::default(),
    )
    .expect("runs");
    let ratio = panel
        .rows
        .iter()
        .find(|row| row.method == "ratio")
        .expect("ratio");
    assert_eq!(ratio.estimate, report.transmittance.estimate);
    // Sorted by efficiency, the most efficient first.
    harness.get_by_label("sort by efficiency").click();
    harness.run_steps(1);
    let panel = &harness.state().compare_panel;
    let order = panel.order();
    let key = |index: usize| nullscope::app::compare_panel::rank_key(&panel.rows[index]);
    assert!(
        order.windows(2).all(|pair| key(pair[0]) >= key(pair[1])),
        "{order:?}"
    );
    // A row without a trusted variance has no efficiency and comes after every ranked one.
    let unranked = |index: usize| panel.rows[index].efficiency.is_nan();
    assert!(
        order
            .windows(2)
            .all(|pair| !unranked(pair[0]) || unranked(pair[1])),
        "{order:?}"
    );
    // The convergence plot follows the table: the default methods' curves, up to the table's
    // walks, doubling from 16.
    let wait_for_curves = |harness: &mut Harness<'static, NullscopeApp>| {
        for _ in 0..3000 {
            harness.run_steps(1);
            let convergence = &harness.state().compare_panel.convergence;
            if !convergence.is_running() && convergence.curves.len() == convergence.picked.len() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
    };
    wait_for_curves(&mut harness);
    let convergence = &harness.state().compare_panel.convergence;
    assert_eq!(
        convergence.picked,
        ["delta", "ratio", "residual-ratio", "unbiased-ray-marching"]
    );
    assert_eq!(convergence.curves.len(), 4);
    for curve in &convergence.curves {
        let walks: Vec<u64> = curve.points.iter().map(|point| point.walks).collect();
        assert_eq!(walks.first(), Some(&16), "{}", curve.method);
        assert_eq!(walks.last(), Some(&4000), "{}", curve.method);
        assert!(walks.windows(2).all(|pair| pair[1] <= 2 * pair[0]));
    }
    assert!(
        harness
            .query_by_label("convergence of the methods")
            .is_some()
    );
    // Ticking another method adds its curve; unticking drops it.
    harness
        .get_by_role_and_label(egui::accesskit::Role::CheckBox, "pseries-cmf")
        .click();
    harness.run_steps(1);
    wait_for_curves(&mut harness);
    let convergence = &harness.state().compare_panel.convergence;
    assert_eq!(convergence.picked.last(), Some(&"pseries-cmf"));
    assert!(
        convergence
            .curves
            .iter()
            .any(|curve| curve.method == "pseries-cmf")
    );
    // (egui may lay the window out twice in a frame: the first node is the one drawn.)
    harness
        .query_all_by_role_and_label(egui::accesskit::Role::CheckBox, "residual-ratio")
        .next()
        .expect("a checkbox")
        .click();
    harness.run_steps(1);
    let convergence = &harness.state().compare_panel.convergence;
    assert!(!convergence.picked.contains(&"residual-ratio"));
    assert!(
        !convergence
            .curves
            .iter()
            .any(|curve| curve.method == "residual-ratio")
    );
    // An edit makes the table stale, and says so (the window, closed for the edit, reopened).
    harness.state_mut().compare_panel.open = false;
    harness.run_steps(2);
    harness.get_by_label("Fit tight").click();
    harness.run_steps(2);
    harness.state_mut().compare_panel.open = true;
    harness.run_steps(2);
    harness.get_by_label_contains("The scene changed since this table");
}

#[test]
fn the_sweep_fills_in_and_follows_the_method() {
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    harness.state_mut().sweep_panel.walks = 2000;
    harness.get_by_label("Sweep").click();
    let wait = |harness: &mut Harness<'static, NullscopeApp>| {
        for _ in 0..3000 {
            harness.run_steps(1);
            let panel = &harness.state().sweep_panel;
            if !panel.is_running() && panel.cells.len() == 9 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
    };
    wait(&mut harness);
    let panel = &harness.state().sweep_panel;
    assert_eq!(panel.scales.len(), nullscope_core::sweep::SCALES.len());
    assert_eq!(panel.cells.len(), nullscope_core::sweep::CELLS.len());
    assert_eq!(
        panel.key.map(|key| key.1),
        Some(nullscope_core::Method::Delta)
    );
    // Delta tracking: the best scale is the tight one.
    let best = nullscope_core::sweep::best(&panel.scales).expect("a best point");
    assert_eq!(panel.scales[best].scale, 1.0);
    // Another method: the sweep starts again, for it.
    harness
        .state_mut()
        .model
        .set_method(nullscope_core::Method::Ratio);
    harness.run_steps(2);
    assert_eq!(
        harness.state().sweep_panel.key.map(|key| key.1),
        Some(nullscope_core::Method::Ratio)
    );
    wait(&mut harness);
    let panel = &harness.state().sweep_panel;
    assert_eq!(panel.cells.len(), 9);
    // Ratio tracking's variance falls as the majorant loosens.
    let tight = panel.scales.iter().find(|p| p.scale == 1.0).expect("tight");
    let loose = panel.scales.iter().find(|p| p.scale == 4.0).expect("loose");
    assert!(loose.variance < tight.variance, "{loose:?} vs {tight:?}");
}

#[test]
fn a_renderers_segments_show_as_their_own_cells_and_keep_their_edges_when_dragged() {
    let mut harness = harness();
    let base = harness.state().model.doc().file().clone();
    let file = nullscope_core::csv::ray_from_csv(
        "t,mu\n0,0.5\n1,0.5\n1,3\n2.5,3\n2.5,0.2\n4,0.2\n",
        "t_min,t_max,sigma_maj\n0,0.7,0.6\n0.7,1.4,3.2\n1.4,2.6,3.1\n2.6,4,0.3\n",
        &base,
    )
    .expect("a valid ray");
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
    let base = harness.state().model.doc().file().clone();
    // The last segment (0.15) is below μt = 0.2 there.
    let file = nullscope_core::csv::ray_from_csv(
        "t,mu\n0,0.5\n1,0.5\n1,3\n2.5,3\n2.5,0.2\n4,0.2\n",
        "t_min,t_max,sigma_maj\n0,0.7,0.6\n0.7,1.4,3.2\n1.4,2.6,3.1\n2.6,4,0.15\n",
        &base,
    )
    .expect("a valid ray");
    harness.state_mut().model.edit(file).expect("a valid scene");
    harness.run_steps(2);
    // A renderer's segments show the cell strip at once; the checkbox hides it.
    harness.get_by_label("cell strip");
    harness.get_by_label("cells").click();
    harness.run_steps(2);
    assert!(harness.query_by_label("cell strip").is_none());
    harness.get_by_label("cells").click();
    harness.run_steps(2);
    harness.get_by_label("cell strip");
    // Suggest a grid for a crossing weight of 0.5 lookups per cell, and use it.
    harness.get_by_label("Suggest a grid").click();
    harness.run_steps(2);
    harness.state_mut().majorant_panel.crossing_weight = 0.5;
    harness.get_by_label("Suggest").click();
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
            .diagnostics
            .bound
            .bounding
    );
    // A suggestion of an earlier scene says so.
    harness.get_by_label_contains("The scene changed: suggest again.");
}

#[test]
fn copy_link_restores_the_scene_method_settings_and_view_in_a_fresh_app() {
    use nullscope_core::link::SceneLink;
    let mut harness = self::harness();
    load_preset(
        &mut harness,
        "Thin spike (narrower than the ray-marching step)",
    );
    harness
        .state_mut()
        .model
        .set_method(nullscope_core::Method::RayMarching);
    harness.run_steps(2);
    let mut options = harness.state().model.doc().options().clone();
    options
        .settings
        .set(&nullscope_core::methods::ray_marching::STEP, 0.02);
    harness
        .state_mut()
        .model
        .set_options(options)
        .expect("valid");
    harness.get_by_label("earlier walks").click();
    harness.run_steps(2);
    harness.get_by_label("Share").click();
    harness.run_steps(2);
    harness.get_by_label("Copy link").click();
    harness.run_steps(2);
    let text = harness
        .state()
        .last_link
        .clone()
        .expect("a link was copied");
    assert!(text.starts_with("nullscope:#scene=1."), "{text}");
    harness.get_by_label_contains("link copied");

    // A fresh app opens it: the same scene, method, step and view.
    let mut fresh = self::harness();
    let link = SceneLink::parse(&text).expect("reads");
    fresh.state_mut().apply_link(&link).expect("opens");
    fresh.run_steps(2);
    let (before, after) = (harness.state(), fresh.state());
    assert_eq!(after.model.doc().file(), before.model.doc().file());
    assert_eq!(after.model.method, nullscope_core::Method::RayMarching);
    assert_eq!(
        after.model.doc().options().settings,
        before.model.doc().options().settings
    );
    assert_eq!(after.model.show_past_walks, before.model.show_past_walks);
    assert!(!after.model.show_past_walks);
    assert_eq!(
        after.model.doc().derived().reference.transmittance,
        before.model.doc().derived().reference.transmittance
    );
}

#[test]
fn the_projector_view_zooms_and_the_presenter_layout_leaves_the_plot_alone() {
    let mut harness = self::harness();
    let zoom = harness.ctx.zoom_factor();
    // Ctrl + makes every text and line larger.
    harness.key_press_modifiers(egui::Modifiers::COMMAND, Key::Plus);
    harness.run_steps(2);
    assert!(
        harness.ctx.zoom_factor() > zoom,
        "{} → {}",
        zoom,
        harness.ctx.zoom_factor()
    );
    harness.ctx.set_zoom_factor(2.0);
    harness.run_steps(2);
    assert!((harness.ctx.pixels_per_point() - 2.0).abs() < 1e-6);
    harness.ctx.set_zoom_factor(zoom);
    harness.run_steps(2);
    // The presenter layout (F5, or the View menu) hides the editing panels and the histogram,
    // and leaves the plot.
    assert!(harness.query_by_label("Fit tight").is_some());
    assert!(harness.query_by_label("Run many walks").is_some());
    harness.key_press(Key::F5);
    harness.run_steps(2);
    assert!(harness.state().model.presenter);
    assert!(harness.query_by_label("Fit tight").is_none());
    assert!(harness.query_by_label("Run many walks").is_none());
    assert!(
        harness
            .query_by_label_contains("Running estimate")
            .is_none()
    );
    assert!(harness.state().plot_panel.last_screen_from_plot.is_some());
    harness.get_by_label("View").click();
    harness.run_steps(2);
    harness.get_by_label("Presenter layout").click();
    harness.run_steps(2);
    assert!(!harness.state().model.presenter);
    assert!(harness.query_by_label("Fit tight").is_some());
}

#[test]
fn export_writes_the_figures_and_the_histogram_against_their_exact_values() {
    let mut harness = self::harness();
    load_preset(&mut harness, "Homogeneous slab");
    let dir = std::env::temp_dir().join(format!("nullscope-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("figures.csv");
    // Nothing accumulated: refused, saying why.
    harness.state_mut().model.reset_walks();
    assert!(!harness.state_mut().model.export_csv_path(&path));
    assert!(!path.exists());
    harness.get_by_label("Run many walks").click();
    for _ in 0..40 {
        harness.run_steps(1);
    }
    assert!(harness.state_mut().model.export_csv_path(&path));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let title = lines.next().unwrap();
    assert!(
        title.starts_with("# nullscope: Homogeneous slab, method"),
        "{title}"
    );
    assert_eq!(lines.next(), Some("row,t_min,t_max,value,std_error,exact"));
    let rows: Vec<Vec<&str>> = lines.map(|line| line.split(',').collect()).collect();
    assert!(rows.iter().all(|row| row.len() == 6), "{rows:?}");
    let exact = harness
        .state()
        .model
        .doc()
        .derived()
        .reference
        .transmittance;
    let transmittance = &rows[0];
    assert_eq!(transmittance[0], "T(L)");
    let value: f64 = transmittance[3].parse().unwrap();
    let error: f64 = transmittance[4].parse().unwrap();
    assert_eq!(transmittance[5].parse::<f64>().unwrap(), exact);
    assert!(
        (value - exact).abs() <= 4.0 * error,
        "{value} ± {error} vs {exact}"
    );
    assert_eq!(rows[1][0], "lookups per walk");
    let density: Vec<&Vec<&str>> = rows.iter().filter(|row| row[0] == "density").collect();
    assert_eq!(density.len(), nullscope::app::engine::HISTOGRAM_BINS);
    // The bins' exact densities integrate to 1 − T(L).
    let width: f64 = density[0][2].parse::<f64>().unwrap();
    let mass: f64 = density
        .iter()
        .map(|row| row[5].parse::<f64>().unwrap())
        .sum::<f64>()
        * width;
    assert!((mass - (1.0 - exact)).abs() < 1e-9, "{mass}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_high_contrast_look_thickens_lines_darkens_text_and_is_saved() {
    use nullscope::app::palette::Look;
    let mut harness = self::harness();
    assert!(!Look::of(&harness.ctx).high_contrast);
    assert_eq!(harness.ctx.global_style().visuals.override_text_color, None);
    harness.get_by_label("View").click();
    harness.run_steps(2);
    harness.get_by_label("High contrast").click();
    harness.run_steps(2);
    let look = Look::of(&harness.ctx);
    assert!(look.high_contrast);
    assert!(harness.state().model.high_contrast);
    assert_eq!(look.line(2.0), 4.0);
    assert_eq!(look.marker(4.0), 6.0);
    let visuals = harness.ctx.global_style().visuals.clone();
    assert_eq!(visuals.override_text_color, Some(egui::Color32::BLACK));
    assert!(visuals.widgets.inactive.fg_stroke.width >= 2.0);
    // No light grey: the weak text is dark on the white panels.
    let weak = visuals.weak_text_color();
    assert!(weak.r() < 80 && weak.g() < 80 && weak.b() < 80, "{weak:?}");
    assert!(harness.state().model.saved().high_contrast);
    // A state saved before the look existed reads as off.
    let saved = harness.state().model.saved();
    let text = ron::ser::to_string(&saved).unwrap();
    let old = text.replace(",high_contrast:true", "");
    assert_ne!(old, text, "{text}");
    let read: nullscope::app::Saved = ron::from_str(&old).unwrap();
    assert!(!read.high_contrast);
    // Off again: the usual look comes back whole.
    if harness.query_by_label("High contrast").is_none() {
        harness.get_by_label("View").click();
        harness.run_steps(2);
    }
    harness.get_by_label("High contrast").click();
    harness.run_steps(2);
    assert!(!Look::of(&harness.ctx).high_contrast);
    assert_eq!(
        harness.ctx.global_style().visuals.weak_text_color(),
        egui::Visuals::light().weak_text_color()
    );
}

#[test]
fn a_scene_read_by_the_browser_picker_opens_or_is_refused_naming_the_file() {
    let mut harness = self::harness();
    let step = nullscope_core::Preset::find("step").unwrap();
    assert!(harness.state_mut().model.open_text("mine.json", step.json));
    assert_eq!(harness.state().model.doc().file().name, "Step over fog");
    assert_eq!(
        harness.state().model.notice.as_ref().unwrap().text,
        "loaded mine.json"
    );
    // A name with no scene extension, and a broken file: nothing changes, and the notice says
    // which file and why.
    let revision = harness.state().model.doc().revision();
    assert!(!harness.state_mut().model.open_text("mine.txt", step.json));
    let notice = harness.state().model.notice.clone().unwrap();
    assert!(
        notice.error && notice.text.contains("mine.txt"),
        "{notice:?}"
    );
    assert!(
        !harness
            .state_mut()
            .model
            .open_text("broken.json", "{\"name\": 3")
    );
    let notice = harness.state().model.notice.clone().unwrap();
    assert!(
        notice.error && notice.text.contains("broken.json"),
        "{notice:?}"
    );
    assert_eq!(harness.state().model.doc().revision(), revision);
    // A CSV profile read the same way.
    assert!(
        harness
            .state_mut()
            .model
            .import_csv_text("dump.csv", "t,mu\n0,1\n0.5,3\n1,2\n")
    );
    match &harness.state().model.doc().file().extinction[..] {
        [ComponentSpec::PiecewiseLinear(points)] => assert_eq!(points.len(), 3),
        other => panic!("{other:?}"),
    }
}

#[test]
fn plot_data_export_writes_the_curves_as_drawn_and_the_walk_on_screen() {
    let mut harness = self::harness();
    load_preset(&mut harness, "Step over fog");
    pause(&mut harness);
    // A walk of at least three events (walks are seeded), all of them on screen.
    harness.key_press(Key::N);
    harness.run_steps(1);
    while harness.state().model.animation.trace.len() < 3 {
        harness.key_press(Key::N);
        harness.run_steps(1);
    }
    for _ in 0..harness.state().model.animation.trace.len() {
        harness.key_press(Key::ArrowRight);
        harness.run_steps(1);
    }
    let dir = std::env::temp_dir().join(format!("nullscope-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plot.csv");
    assert!(harness.state_mut().model.export_plot_csv_path(&path));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("# nullscope plot data: Step over fog")
    );
    assert_eq!(lines.next(), Some("curve,t,value,weight"));
    let rows: Vec<Vec<&str>> = lines.map(|line| line.split(',').collect()).collect();
    assert!(rows.iter().all(|row| row.len() == 4), "{rows:?}");
    let number = |text: &str| text.parse::<f64>().unwrap();
    let model = &harness.state().model;
    let setup = model.doc().setup();
    let sigma_t: Vec<&Vec<&str>> = rows.iter().filter(|row| row[0] == "sigma_t").collect();
    assert_eq!(
        sigma_t.len(),
        nullscope::app::plot::curve_ts(model.doc().file()).len()
    );
    for row in &sigma_t {
        assert_eq!(number(row[2]), setup.medium.sigma_t(number(row[1])));
    }
    // The step profile's jump at t = 1 is drawn to both of its values.
    assert!(sigma_t.iter().any(|row| number(row[1]) == 1.0));
    let majorant: Vec<&Vec<&str>> = rows.iter().filter(|row| row[0] == "sigma_maj").collect();
    assert_eq!(majorant.len(), 2 * setup.majorant.values().len());
    assert_eq!(number(majorant[0][1]), 0.0);
    assert_eq!(
        number(majorant.last().unwrap()[1]),
        model.doc().file().length
    );
    let visible = model.animation.visible();
    assert!(visible.len() >= 3, "{}", visible.len());
    let events: Vec<&Vec<&str>> = rows
        .iter()
        .filter(|row| !row[0].starts_with("sigma_"))
        .collect();
    assert_eq!(events.len(), visible.len());
    for (row, event) in events.iter().zip(visible) {
        assert_eq!(row[0], event.kind.name());
        assert_eq!(number(row[3]), event.weight);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_estimate_panel_and_the_status_bar_say_when_the_variance_cannot_be_trusted() {
    use nullscope::app::{StartScene, Startup};
    use nullscope_core::Method;
    use nullscope_core::describe::MethodSettings;
    use nullscope_core::methods::light::STEPS;
    // Light tracking with every step from the equiangular pdf, a light 0.001 from the ray's end:
    // a heavy tail that the diagnostic calls out within a few thousand walks.
    let file = nullscope_core::scene::SceneFile::parse(
        r#"{"name": "light at the end", "length": 4.0,
            "extinction": [{"piecewise_linear": [[0.0, 0.4], [1.0, 1.2], [2.5, 0.6], [4.0, 0.9]]}],
            "albedo": 0.9, "majorant": {"constant": 1.5},
            "light": {"at": 4.0, "distance": 0.001, "intensity": 1.0}}"#,
        nullscope_core::scene::SceneFormat::Json,
    )
    .expect("parses");
    let mut harness = harness();
    harness.state_mut().start(&Startup {
        scene: Some(StartScene::File {
            file,
            source: "light-at-the-end.json".into(),
        }),
        method: Some(Method::LightTracking),
        ..Startup::default()
    });
    let mut options = harness.state().model.doc().options().clone();
    options.settings =
        MethodSettings::default().with(&STEPS, STEPS.choice_value("pdf").expect("a choice"));
    harness
        .state_mut()
        .model
        .set_options(options)
        .expect("valid settings");
    harness.run_steps(2);
    harness.get_by_label("Run many walks").click();
    harness.run_steps(1);
    assert!(
        harness.state().model.accumulate,
        "{:?} {:?}",
        harness.state().model.analysis().check,
        descriptions(&harness)
    );
    let walks = |harness: &Harness<'static, NullscopeApp>| {
        harness
            .state()
            .model
            .engine
            .total()
            .map_or(0, |total| total.walks())
    };
    for _ in 0..400 {
        harness.run_steps(1);
        if walks(&harness) >= 20_000 {
            break;
        }
    }
    assert!(walks(&harness) >= 20_000, "{}", walks(&harness));
    // Shown both beside L_ss and in the status bar.
    assert!(
        harness.query_all_by_label("variance unreliable").count() >= 2,
        "{:?}",
        descriptions(&harness)
    );
    // The default majorant steps: the same scene, trusted.
    let mut options = harness.state().model.doc().options().clone();
    options.settings = MethodSettings::default();
    harness
        .state_mut()
        .model
        .set_options(options)
        .expect("valid settings");
    for _ in 0..400 {
        harness.run_steps(1);
        if walks(&harness) >= 20_000 {
            break;
        }
    }
    assert!(walks(&harness) >= 20_000);
    assert_eq!(harness.query_all_by_label("variance unreliable").count(), 0);
    assert!(
        harness
            .query_all_by_label_contains("variance trusted")
            .count()
            >= 1
    );
}
