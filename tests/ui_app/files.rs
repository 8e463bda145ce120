//! What lasts and travels: the saved state, the command line's start, links, exports and the
//! browser's file picker.

use egui::Key;
use egui_kittest::kittest::Queryable;
use nullscope::app::NullscopeApp;
use nullscope_core::ComponentSpec;

use super::harness::*;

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
    assert!(
        (app.model
            .doc()
            .derived()
            .scene
            .media
            .grey()
            .expect("a grey scene")
            .sigma_t(1.0)
            - 2.0)
            .abs()
            < 1e-12
    );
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
        after.model.doc().derived().exact_transmittance(),
        before.model.doc().derived().exact_transmittance()
    );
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
    let exact = harness.state().model.doc().derived().exact_transmittance();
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
        nullscope::app::document::curve_ts(model.doc().file()).len()
    );
    for row in &sigma_t {
        assert_eq!(
            number(row[2]),
            setup
                .media()
                .grey()
                .expect("a grey setup")
                .sigma_t(number(row[1]))
        );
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
