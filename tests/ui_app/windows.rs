//! The windows and the view: the lesson, the glossary, the comparison, the sweep, the projector's
//! zoom and presenter layout, high contrast, and a layout that holds still.

use egui::Key;
use egui_kittest::{Harness, kittest::Queryable};
use nullscope::app::NullscopeApp;

use super::harness::*;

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
    // The step is marked done, and stays so in the list of every step.
    harness.run_steps(1);
    assert!(harness.state().lesson_panel.done_steps.contains(&tight));
    harness.get_by_label(format!("all {} steps", steps.len()).as_str());
    // Back goes back one step.
    harness.get_by_label("< Back").click();
    harness.run_steps(3);
    assert_eq!(harness.state().lesson_panel.step, tight - 1);
}

#[test]
fn every_glossary_term_has_a_tooltip_on_screen() {
    use nullscope::app::glossary::Term;
    let mut harness = harness();
    let mut seen: Vec<String> = descriptions(&harness);
    // The terms of other methods show with them: the light's, a weighted one, ray marching, decomposition
    // (its control, its residual and its control sample), overlapping volumes, and the evaluation
    // points of a power series.
    for (preset, method) in [
        (
            "Point light close to the ray, thin haze",
            nullscope_core::Method::Equiangular,
        ),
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
    // A replayed trace's legend has the contradicted events' cross.
    let trace = nullscope_core::check::Trace::parse("walk,t,event,sigma_t\n0,0.5,null,9\n")
        .expect("a trace");
    harness
        .state_mut()
        .model
        .animation
        .set_replay(Some(nullscope::app::animation::Replay::new(
            trace,
            "trace.csv".into(),
        )));
    harness.run_steps(2);
    seen.extend(descriptions(&harness));
    harness.state_mut().model.animation.set_replay(None);
    harness.run_steps(2);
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
fn the_glossary_names_every_method() {
    let mut harness = harness();
    harness.get_by_label("Glossary").click();
    harness.run_steps(2);
    for &method in nullscope_core::Method::ALL {
        let summary = method.info().summary;
        // The method panel may show it too: at least the glossary's row.
        assert!(harness.get_all_by_label_contains(summary).count() >= 1);
    }
}

#[test]
fn readme_gives_every_glossary_term_as_the_app_does() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/app.md"))
        .expect("docs/app.md");
    for term in nullscope::app::glossary::Term::ALL {
        // The app's no-break spaces (which keep "[0, 1)" on one line) are plain in the docs.
        let line = format!("- **{}**: {}", term.name(), term.meaning()).replace('\u{a0}', " ");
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
    // Grouped by family, free-path samplers first, under a heading each.
    assert!(harness.query_by_label("T(L) estimators").is_some());
    assert!(harness.query_by_label("free-path samplers").is_some());
    assert!(harness.query_by_label("(T(L) from escapes)").is_some());
    // Sorted by efficiency, the most efficient first, within each family.
    harness.get_by_label("sort by efficiency").click();
    harness.run_steps(1);
    let panel = &harness.state().compare_panel;
    let order = panel.order();
    let family = |index: usize| panel.rows[index].family;
    assert!(
        order.windows(2).all(|pair| {
            family(pair[0]) == family(pair[1])
                || family(pair[0]) == nullscope_core::Family::FreePath
        }),
        "{order:?}"
    );
    let same_family: Vec<&[usize]> = order
        .windows(2)
        .filter(|pair| family(pair[0]) == family(pair[1]))
        .collect();
    let key = |index: usize| nullscope::app::compare_panel::rank_key(&panel.rows[index]);
    assert!(
        same_family.iter().all(|pair| key(pair[0]) >= key(pair[1])),
        "{order:?}"
    );
    // A row without a trusted variance has no efficiency and comes after every ranked one of
    // its family.
    let unranked = |index: usize| panel.rows[index].efficiency.is_nan();
    assert!(
        same_family
            .iter()
            .all(|pair| !unranked(pair[0]) || unranked(pair[1])),
        "{order:?}"
    );
    // Ray marching is biased by construction, but its closed form shows it exact on this
    // piecewise-linear scene: not red. The zeroth order of unbiased ray marching is biased, and
    // the note under the table says so; a biased row is not ranked.
    let row = |name: &str| {
        panel
            .rows
            .iter()
            .find(|row| row.method == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    assert!(!row("ray-marching").biased, "{:?}", row("ray-marching"));
    assert!(row("marched-exp").biased);
    assert_eq!(
        nullscope::app::compare_panel::rank_key(row("marched-exp")),
        f64::MIN
    );
    assert!(
        harness
            .query_by_label_contains("marched-exp, in red, is biased: ")
            .is_some()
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
    // The plot is the window's second view.
    harness.get_by_label("Convergence plot").click();
    harness.run_steps(2);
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
    harness.get_by_label("Fit tight").click_accesskit();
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

/// Waits for the A/B window's estimates.
fn wait_for_sides(harness: &mut Harness<'static, NullscopeApp>) {
    for _ in 0..3000 {
        harness.run_steps(1);
        if !harness.state().side_by_side.is_running() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    harness.run_steps(1);
    assert!(!harness.state().side_by_side.is_running(), "the sides ran");
}

#[test]
fn the_side_by_side_window_walks_both_sides_on_the_same_random_numbers() {
    use nullscope::app::side_by_side::{DELTA_AGAINST_RATIO, SideMajorant, TIGHT_AGAINST_LOOSE};
    let mut harness = harness();
    load_preset(&mut harness, "Step over fog");
    harness.get_by_label("Side by side").click();
    harness.run_steps(2);
    wait_for_sides(&mut harness);
    let panel = &harness.state().side_by_side;
    assert_eq!(panel.sides, TIGHT_AGAINST_LOOSE);
    let SideMajorant::Constant { scale } = panel.sides[1].majorant else {
        panic!("B is a constant majorant");
    };
    let views = panel.views.as_ref().expect("both sides drawn");
    let exact = harness.state().model.doc().derived().exact_transmittance();
    let reports = [0, 1].map(|side| views[side].report.clone().expect("estimates in"));
    for report in &reports {
        // Unbiased on both sides: within 4σ of the exact T(L).
        let transmittance = &report.transmittance;
        assert!(
            (transmittance.estimate - exact).abs() <= 4.0 * transmittance.std_error,
            "{} ± {} against {exact}",
            transmittance.estimate,
            transmittance.std_error
        );
        assert_eq!(report.walks, panel.walks);
    }
    // Delta tracking's tentative collisions per walk are μ̄ ∫T(t) dt under a constant majorant:
    // B's are `scale` times A's in expectation (to 3 % over 20 000 walks).
    let cost_ratio = reports[1].cost.tentative_per_walk / reports[0].cost.tentative_per_walk;
    assert!(
        (cost_ratio / scale - 1.0).abs() < 0.03,
        "B/A tentative = {cost_ratio}, scale {scale}"
    );
    // The same random numbers: B's first tentative collision of a walk is the same exponential
    // draw over a majorant `scale` times larger, at a `scale`-th of A's distance.
    let first = |side: usize| views[side].events.first().copied().expect("an event");
    let (a, b) = (first(0), first(1));
    assert_ne!(
        a.kind,
        nullscope_core::EventKind::Escape,
        "walk 1 collides in A"
    );
    assert!(
        (a.t - scale * b.t).abs() < 1e-9 * a.t,
        "{} against {}",
        a.t,
        b.t
    );
    // The next walk on both sides; the estimates stand.
    harness.get_by_label("Next walk").click();
    harness.run_steps(2);
    let panel = &harness.state().side_by_side;
    assert_eq!(panel.walk_index, 1);
    assert!(!panel.is_running());
    // Delta against ratio: ratio tracking's variance is below delta tracking's on the same
    // majorant, and it costs more lookups (it walks the whole ray).
    harness.get_by_label("Delta against ratio").click();
    harness.run_steps(2);
    wait_for_sides(&mut harness);
    let panel = &harness.state().side_by_side;
    assert_eq!(panel.sides, DELTA_AGAINST_RATIO);
    let views = panel.views.as_ref().expect("both sides drawn");
    let reports = [0, 1].map(|side| views[side].report.clone().expect("estimates in"));
    assert_eq!(reports[1].method, "ratio");
    assert!(reports[1].variance.estimate < reports[0].variance.estimate);
    assert!(reports[1].cost.lookups_per_walk > reports[0].cost.lookups_per_walk);
    assert!(harness.query_by_label_contains("B against A").is_some());
}

#[test]
fn the_volume_panel_moves_the_ray_and_the_scene_follows() {
    use nullscope::app::volume_panel::Overlay;
    let mut harness = harness();
    let app = harness.state_mut();
    app.volume_panel.load_shipped_cloud(&mut app.model);
    // The panel settles its size over its first frames.
    harness.run_steps(10);
    let before = harness.state().model.doc().file().clone();
    let exact_before = harness.state().model.doc().derived().exact_transmittance();
    // The corner-to-corner ray of the shipped cloud: L is the cube's diagonal, 2√3.
    assert!(
        (before.length - 2.0 * 3.0_f64.sqrt()).abs() < 1e-9,
        "{}",
        before.length
    );
    assert!(before.name.contains("example cloud"));
    let [_, b] = harness
        .state()
        .volume_panel
        .last_ends
        .expect("the ray was drawn");
    // Drag B (the ray's end) down to the box's right edge, at a third of its height.
    let [a, _] = harness.state().volume_panel.last_ends.expect("drawn");
    let to = egui::pos2(b.x, a.y + (b.y - a.y) / 3.0);
    drag(&mut harness, b, to);
    let model = &harness.state().model;
    let after = model.doc().file();
    assert_ne!(after.length, before.length, "the scene follows the ray");
    assert!(after.length > 0.0 && after.length < before.length);
    let exact_after = model.doc().derived().exact_transmittance();
    assert_ne!(exact_after, exact_before);
    let ray = harness.state().volume_panel.ray;
    assert!((ray.from - nullscope_core::grid::DVec3::splat(-1.0)).length() < 1e-12);
    // z of B is kept (the view looks along z); x and y moved.
    assert!((ray.to.z - 1.0).abs() < 1e-12);
    assert!(
        (ray.to.x - 1.0).abs() < 0.05 && ray.to.y < 0.0,
        "{:?}",
        ray.to
    );
    // One drag is one undo step.
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(harness.state().model.doc().file(), &before);
    // The majorants side by side on this ray: the finer, the less ∫μmaj.
    harness
        .get_by_label("compare four majorants on this ray")
        .click();
    harness.run_steps(2);
    let (_, rows) = harness
        .state()
        .volume_panel
        .majorants
        .clone()
        .expect("the majorants side by side");
    assert_eq!(rows.len(), 4);
    assert!(rows[0].integral > rows[1].integral && rows[1].integral > rows[2].integral);
    harness.get_by_label_contains("majorant grid 64³: ∫μmaj");
    // The cost map: computed in the background, then drawn, with its legend.
    harness.get_by_label("cost map").click();
    harness.run_steps(1);
    wait_for_cost_map(&mut harness);
    harness.run_steps(2);
    let panel = &harness.state().volume_panel;
    assert_eq!(panel.overlay, Overlay::CostMap);
    let (_, _, map) = panel.cost.as_ref().expect("the cost map was computed");
    assert_eq!((map.width, map.height), (64, 64));
    assert!(map.overall > 0.0 && map.overall < 1.0, "{}", map.overall);
    harness.get_by_label_contains("all these rays together");
    // A coarser majorant grid wastes more: the map is made again and its total falls.
    let overall = map.overall;
    harness.state_mut().volume_panel.cells = 4;
    harness.run_steps(1);
    wait_for_cost_map(&mut harness);
    let (_, structure, map) = harness
        .state()
        .volume_panel
        .cost
        .as_ref()
        .expect("the cost map again");
    assert_eq!(*structure, nullscope_core::volume::VolumeMajorant::Grid(4));
    assert!(
        map.overall < overall,
        "4³ cells: {} against 16³: {overall}",
        map.overall
    );
}

/// Runs frames until the volume panel's cost map is made (at most a few seconds).
fn wait_for_cost_map(harness: &mut Harness<'static, NullscopeApp>) {
    for _ in 0..2000 {
        harness.run_steps(1);
        let panel = &harness.state().volume_panel;
        if !panel.is_running() && panel.cost.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}
