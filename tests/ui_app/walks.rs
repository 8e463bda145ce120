//! Walking: the animation and its events, running many walks on the UI thread and on workers,
//! every method, the light, chromatic scenes, the strips and the variance's trust.

use egui::accesskit::Role;
use egui::{Key, Modifiers, Pos2};
use egui_kittest::{Harness, kittest::Queryable};
use nullscope::app::{NullscopeApp, animation};
use nullscope_core::MajorantSpec;

use super::harness::*;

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
    let exact = harness.state().model.doc().derived().exact_transmittance();
    harness.get_by_label_contains(&format!("T(L) exact {exact:.5}"));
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
    let exact = model.doc().derived().exact_transmittance();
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
    harness.get_by_label_contains("L_ss (light scattered once) exact");
    pause(&mut harness);
    let before = scene_light(&harness);
    let from = harness
        .state()
        .plot_panel
        .light_position(&harness.state().model)
        .expect("the light is drawn");
    // Half a unit along the ray, and away from it.
    let to_t = screen(&harness, before.at + 0.5, 0.0).x;
    drag(&mut harness, from, Pos2::new(to_t, from.y - 12.0));
    let after = scene_light(&harness);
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
    for channel in ["exact, per channel: red 0.", " green 0.", " blue 0."] {
        harness.get_by_label_contains(channel);
    }
    harness.get_by_label_contains("w per channel");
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
    let gauge =
        nullscope::app::plot::gauge_parts(&event, &nullscope_core::describe::Decision::DELTA, None)
            .expect("a decided event");
    let (sigma_t, height) = (event.sigma_t.expect("μt"), event.height.expect("u·μmaj"));
    // A bounding majorant: the real part is μt/μmaj, and u·μmaj sits at height/μmaj.
    assert!(
        (gauge.parts[0].0 - sigma_t / event.sigma_maj).abs() < 1e-12,
        "{gauge:?}"
    );
    assert!((gauge.marker - height / event.sigma_maj).abs() < 1e-12);
    let total: f64 = gauge.parts.iter().map(|part| part.0).sum();
    assert!((total - 1.0).abs() < 1e-12);
    // Decomposition tests μc + u·μ̄r against μt: the bar runs to μc + μ̄r, μc's share first.
    let residual_test = nullscope_core::Event::new(nullscope_core::EventKind::Null, 1.5, 3).tested(
        0.3 + 1.0,
        3.2,
        3.1,
    );
    let decomposition = nullscope_core::Method::Decomposition.info();
    let gauge =
        nullscope::app::plot::gauge_parts(&residual_test, &decomposition.decision, Some(0.3))
            .expect("a decided event");
    let shares: Vec<f64> = gauge.parts.iter().map(|part| part.0).collect();
    for (share, exact) in shares.iter().zip([0.3 / 3.5, 2.8 / 3.5, 0.4 / 3.5]) {
        assert!((share - exact).abs() < 1e-12, "{gauge:?}");
    }
    assert!((gauge.marker - 1.3 / 3.5).abs() < 1e-12);
    assert_eq!(gauge.marker_label, "μc + u·μmaj,r");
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
    let exact = harness.state().model.doc().derived().exact_transmittance();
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
    // Nor a photon, in the legends or the strip: nothing flies along the ray.
    assert!(harness.query_by_label_contains("the photon").is_none());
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

/// The scene's light, which it must have.
fn scene_light(harness: &Harness<'static, NullscopeApp>) -> nullscope_core::light::LightSpec {
    harness
        .state()
        .model
        .doc()
        .file()
        .light
        .clone()
        .expect("a light")
}
