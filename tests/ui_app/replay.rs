//! Replaying a user's trace (`nullscope open SCENE --trace`): their walks play as the app's own,
//! each event the scene contradicts is marked and explained, and the controls end the replay.

use egui_kittest::kittest::Queryable;
use nullscope::app::{StartScene, Startup};
use nullscope_core::Method;
use nullscope_core::check::Trace;

use crate::harness::{harness, pause};

/// Walks on `step.json` (μt = 0.6 on [0, 1), 3.1 on [1, 2.5), 0.3 after; μ̄ = 3.5): the first
/// right, the second with a lookup bug at its second event and a null that its u makes
/// impossible at its third, the third and fourth with every other kind of contradiction.
const TRACE: &str = "walk,t,event,u,sigma_maj,sigma_t,weight\n\
    0,0.5,null,0.9,3.5,0.6,1\n\
    0,1.5,scattering,0.2,3.5,3.1,1\n\
    1,0.3,null,0.8,3.5,0.6,1\n\
    1,0.7,null,0.9,3.5,3.1,1\n\
    1,1.2,null,0.1,3.5,3.1,1\n\
    1,4,escape,,,,1\n\
    2,0.5,null,0.99,0.5,0.6,1\n\
    2,0.4,null,0.9,3.5,0.6,1\n\
    2,0.8,null,0.9,3.5,0.6,0.5\n\
    2,4.5,null,0.9,3.5,,1\n\
    3,0.5,absorption,0.1,3.5,0.6,1\n\
    3,0.9,null,0.9,3.5,0.6,1\n";

#[test]
fn a_replayed_trace_plays_its_walks_and_marks_what_the_scene_contradicts() {
    let mut harness = harness();
    let trace = Trace::parse(TRACE).expect("a trace");
    harness.state_mut().start(&Startup {
        scene: Some(StartScene::Preset("step".into())),
        method: Some(Method::Delta),
        replay: Some((trace, "homework.csv".into())),
        ..Startup::default()
    });
    harness.run_steps(2);
    pause(&mut harness);
    let animation = &harness.state().model.animation;
    assert_eq!(animation.trace.len(), 2, "the first walk of the trace");
    assert!((animation.trace[0].t - 0.5).abs() < 1e-12);
    assert_eq!(
        animation
            .flags()
            .expect("replayed")
            .iter()
            .flatten()
            .count(),
        0
    );
    let replay = animation.replay.as_ref().expect("a replay");
    assert_eq!(replay.contradicted_walks, 3);
    harness.get_by_label_contains("contradicted: the trace's event");
    // The second walk: its second event is a lookup bug, its third an impossible null.
    harness.key_press(egui::Key::N);
    harness.run_steps(2);
    let flags: Vec<bool> = harness
        .state()
        .model
        .animation
        .flags()
        .expect("replayed")
        .iter()
        .map(Option::is_some)
        .collect();
    assert_eq!(flags, [false, true, true, false]);
    while harness.state().model.animation.revealed < 2 {
        harness.key_press(egui::Key::ArrowRight);
        harness.run_steps(1);
    }
    let flag = harness
        .state()
        .model
        .animation
        .current_flag()
        .expect("the current event is contradicted")
        .to_owned();
    assert!(
        flag.contains("line 5") && flag.contains("lookup bug"),
        "{flag}"
    );
    harness.get_by_label_contains("contradicts the scene. line 5 of homework.csv");
    harness.key_press(egui::Key::ArrowRight);
    harness.run_steps(1);
    let flag = harness
        .state()
        .model
        .animation
        .current_flag()
        .expect("contradicted")
        .to_owned();
    assert!(flag.contains("u = 0.1 < μt/μ̄"), "{flag}");
    // The third and fourth walks: every other kind, each on its event.
    for (events, words) in [
        (
            4,
            vec![
                "is below μt",
                "behind the event before",
                "weight 0.5 ",
                "off the ray",
            ],
        ),
        (2, vec!["", "after the walk's absorption ended it"]),
    ] {
        harness.key_press(egui::Key::N);
        harness.run_steps(2);
        let flags = harness
            .state()
            .model
            .animation
            .flags()
            .expect("replayed")
            .to_vec();
        assert_eq!(flags.len(), events);
        for (flag, expected) in flags.iter().zip(&words) {
            match flag {
                Some(flag) => assert!(flag.contains(expected), "{flag} lacks {expected}"),
                None => assert!(expected.is_empty(), "no mark where {expected} is expected"),
            }
        }
    }
    // Back to the method's own walks: the replay ends and the animation walks delta tracking.
    harness.state_mut().model.show_controls = true;
    harness.run_steps(2);
    harness
        .get_by_label("Back to the method's own walks")
        .click();
    harness.run_steps(2);
    let animation = &harness.state().model.animation;
    assert!(animation.replay.is_none());
    assert!(animation.flags().is_none());
    assert!(!animation.trace.is_empty(), "the method's own walk");
}
