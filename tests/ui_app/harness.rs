//! The harness every UI test drives: the app on its default scene with walks accumulated on the
//! UI thread (deterministic), and the gestures the tests make.

use egui::accesskit::Role;
use egui::{Key, Pos2};
use egui_kittest::{
    Harness,
    kittest::{NodeT, Queryable},
};
use egui_plot::PlotPoint;
use nullscope::app::{NullscopeApp, setup_context};

/// The app on its default scene, with walks accumulated on the UI thread (deterministic).
pub fn harness() -> Harness<'static, NullscopeApp> {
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

pub fn load_preset(harness: &mut Harness<'static, NullscopeApp>, name: &str) {
    harness
        .get_by_role_and_label(Role::ComboBox, "Preset")
        .click();
    harness.run_steps(2);
    harness.get_by_label(name).click();
    harness.run_steps(2);
}

/// Screen position of a plot point in the central plot, as last drawn.
pub fn screen(harness: &Harness<'static, NullscopeApp>, t: f64, mu: f64) -> Pos2 {
    let screen_from_plot = harness
        .state()
        .plot_panel
        .last_screen_from_plot
        .expect("the plot was drawn");
    screen_from_plot.position_from_point(&PlotPoint::new(t, mu))
}

/// Queues a double click at `at`: both clicks in one frame, so that they are close enough in
/// time for egui.
pub fn queue_double_click(harness: &mut Harness<'static, NullscopeApp>, at: Pos2) {
    for pressed in [true, false, true, false] {
        harness.input_mut().events.push(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
}

/// Presses at `from`, moves to `to` in a few steps, and releases there.
pub fn drag(harness: &mut Harness<'static, NullscopeApp>, from: Pos2, to: Pos2) {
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

pub fn pause(harness: &mut Harness<'static, NullscopeApp>) {
    if harness.state().model.animation.playing {
        harness.key_press(Key::Space);
        harness.run_steps(1);
    }
    assert!(!harness.state().model.animation.playing);
}

/// The descriptions (hover texts) of every widget on screen.
pub fn descriptions(harness: &Harness<'static, NullscopeApp>) -> Vec<String> {
    harness
        .query_all(egui_kittest::kittest::By::new().predicate(|node| node.description().is_some()))
        .filter_map(|node| node.accesskit_node().description())
        .collect()
}

/// A renderer's ray on the default scene's other settings: a step profile as `t,mu` rows and four
/// majorant segments, the last of them at `last_sigma_maj`.
pub fn renderer_ray(
    harness: &Harness<'static, NullscopeApp>,
    last_sigma_maj: f64,
) -> nullscope_core::SceneFile {
    let base = harness.state().model.doc().file().clone();
    let segments = format!(
        "t_min,t_max,sigma_maj\n0,0.7,0.6\n0.7,1.4,3.2\n1.4,2.6,3.1\n2.6,4,{last_sigma_maj}\n"
    );
    nullscope_core::csv::ray_from_csv(
        "t,mu\n0,0.5\n1,0.5\n1,3\n2.5,3\n2.5,0.2\n4,0.2\n",
        &segments,
        &base,
    )
    .expect("a valid ray")
}
