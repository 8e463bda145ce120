//! Random input to the real app, with fixed seeds.

use egui::accesskit::Role;
use egui::{Key, Modifiers, Pos2};
use egui_kittest::kittest::Queryable;

use super::harness::*;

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
                    queue_double_click(&mut harness, at);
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
