//! The layout at the sizes a lecturer projects at: every text that egui paints (labels, buttons,
//! the plots' ticks, titles and legends alike, read from the painted shapes) must lie inside the
//! window, must not be cut off by its panel, must not be elided, and must not lie over another.
//!
//! The check runs on every preset, for one method of each family, and on every lesson step, at
//! 1280×720, 1366×768 and 1920×1080, and at the projector's zoom of 1.5 and 2 on 1920×1080.

use std::collections::BTreeSet;

use egui::epaint::{ClippedShape, Shape};
use egui::{Rect, Vec2};
use egui_kittest::{Harness, kittest::Queryable};
use nullscope::app::engine::Engine;
use nullscope::app::{DEFAULT_ZOOM, NullscopeApp, Startup, setup_context};
use nullscope_core::Method;
use nullscope_core::scene::Preset;

/// A screen the app is shown on: its size in pixels and the app's zoom (its default, or a
/// projector's `--zoom`).
#[derive(Clone, Copy, Debug)]
pub struct Screen {
    /// Width and height in pixels.
    pub pixels: [f32; 2],
    /// The zoom of every text and line.
    pub zoom: f32,
}

impl Screen {
    fn name(self) -> String {
        let [width, height] = self.pixels;
        if (self.zoom - DEFAULT_ZOOM).abs() < 1e-6 {
            format!("{width}×{height}")
        } else {
            format!("{width}×{height} at zoom {}", self.zoom)
        }
    }
}

/// The sizes the app is shown at.
pub const SCREENS: [Screen; 5] = [
    Screen {
        pixels: [1280.0, 720.0],
        zoom: DEFAULT_ZOOM,
    },
    Screen {
        pixels: [1366.0, 768.0],
        zoom: DEFAULT_ZOOM,
    },
    Screen {
        pixels: [1920.0, 1080.0],
        zoom: DEFAULT_ZOOM,
    },
    Screen {
        pixels: [1920.0, 1080.0],
        zoom: 1.5,
    },
    Screen {
        pixels: [1920.0, 1080.0],
        zoom: 2.0,
    },
];

/// One text as egui painted it.
#[derive(Clone, Debug)]
pub struct PaintedText {
    /// What it says.
    pub text: String,
    /// Where its glyphs are, in points.
    pub rect: Rect,
    /// Where each of its rows is: a wrapped text's first row may start after another text on its
    /// line, beside which its bounding box runs.
    pub rows: Vec<Rect>,
    /// The clip rectangle it was painted under (its panel, scroll area or plot).
    pub clip: Rect,
    /// Whether egui elided it ("…") to fit.
    pub elided: bool,
    /// Whether a row of it that its clip's foot cuts in half is hidden: painted over, later in
    /// the frame, by a filled rectangle (a scroll area covers the row its bottom edge cuts).
    pub foot_covered: bool,
}

impl PaintedText {
    /// The part that shows.
    fn visible(&self) -> Rect {
        self.rect.intersect(self.clip)
    }

    /// Whether a row of it lies over a row of `other`, where both show.
    fn overlaps(&self, other: &PaintedText) -> bool {
        let clip = self.clip.intersect(other.clip);
        self.rows.iter().any(|a| {
            other.rows.iter().any(|b| {
                let overlap = a.intersect(*b).intersect(clip);
                let lower = a.height().min(b.height());
                overlap.width() > SLACK && overlap.height() > SLACK.max(0.25 * lower)
            })
        })
    }

    fn shows(&self) -> bool {
        let visible = self.visible();
        visible.width() > 0.5 && visible.height() > 0.5
    }
}

/// Every text painted in the last frame.
pub fn painted_texts(shapes: &[ClippedShape]) -> Vec<PaintedText> {
    let mut texts = Vec::new();
    let mut covers = Vec::new();
    for clipped in shapes {
        collect(&clipped.shape, clipped.clip_rect, &mut texts, &mut covers);
    }
    // Which rows cut by their clip's foot a later filled rectangle hides.
    for (painted_at, text) in &mut texts {
        let painted_at = *painted_at;
        let cut = text.rows_cut_at_foot();
        text.foot_covered = !cut.is_empty()
            && cut.iter().all(|row| {
                covers.iter().any(|(cover_at, cover): &(usize, Rect)| {
                    *cover_at > painted_at && cover.expand(SLACK).contains_rect(*row)
                })
            });
    }
    texts.into_iter().map(|(_, text)| text).collect()
}

fn collect(
    shape: &Shape,
    clip: Rect,
    texts: &mut Vec<(usize, PaintedText)>,
    covers: &mut Vec<(usize, Rect)>,
) {
    let order = texts.len() + covers.len();
    match shape {
        Shape::Vec(shapes) => {
            for shape in shapes {
                collect(shape, clip, texts, covers);
            }
        }
        Shape::Rect(rect) if rect.fill.a() == 255 => {
            covers.push((order, rect.rect.intersect(clip)));
        }
        Shape::Text(text) => {
            let words = text.galley.job.text.trim();
            if words.is_empty() || text.opacity_factor == 0.0 {
                return;
            }
            let rect = shape.visual_bounding_rect();
            let rows = if text.angle == 0.0 {
                text.galley
                    .rows
                    .iter()
                    .filter(|row| !row.row.glyphs.is_empty())
                    // The ink of the row's glyphs, not its line's height.
                    .map(|row| {
                        row.row
                            .visuals
                            .mesh_bounds
                            .translate(text.pos.to_vec2() + row.pos.to_vec2())
                    })
                    .collect()
            } else {
                vec![rect]
            };
            texts.push((
                order,
                PaintedText {
                    text: words.to_owned(),
                    rect,
                    rows,
                    clip,
                    elided: text.galley.elided,
                    foot_covered: false,
                },
            ));
        }
        _ => {}
    }
}

impl PaintedText {
    /// The parts that show of its rows that its clip's bottom edge cuts in half.
    fn rows_cut_at_foot(&self) -> Vec<Rect> {
        let foot = self.clip.max.y;
        self.rows
            .iter()
            .filter(|row| row.min.y < foot - SLACK && row.max.y > foot + SLACK)
            .map(|row| row.intersect(self.clip))
            .collect()
    }
}

/// How far, in points, a text may reach past an edge or into another before it counts: the
/// glyphs' bounds include a little of the line's leading.
const SLACK: f32 = 1.5;

/// What is wrong with the texts on a screen of `screen` points: each as one line that names the
/// text, without coordinates, so that a list of them compares across runs.
pub fn problems(texts: &[PaintedText], screen: Rect) -> BTreeSet<String> {
    problems_with(texts, screen, false)
}

/// [`problems`], with the rectangles of overlapping texts when `with_rects` (for working on the
/// layout: `LAYOUT_RECTS=1`).
fn problems_with(texts: &[PaintedText], screen: Rect, with_rects: bool) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let shown: Vec<&PaintedText> = texts.iter().filter(|text| text.shows()).collect();
    for text in &shown {
        let name = short(&text.text);
        // What shows of it: a scroll area hides the rest.
        if !screen.expand(SLACK).contains_rect(text.visible()) {
            found.insert(format!("outside the window: \"{name}\""));
        }
        // Cut off at the side by its panel (a scroll area cuts rows at its top and bottom, which
        // the scroll bar shows).
        if text.rect.min.x < text.clip.min.x - SLACK || text.rect.max.x > text.clip.max.x + SLACK {
            found.insert(format!("cut off: \"{name}\""));
        }
        if text.elided {
            found.insert(format!("elided: \"{name}\""));
        }
        // Cut in half by its scroll area's (or plot's) foot, where nothing hides the cut row.
        if !text.foot_covered && !text.rows_cut_at_foot().is_empty() {
            let mut problem = format!("cut at its area's foot: \"{name}\"");
            if with_rects {
                problem.push_str(&format!(" at {:?} under {:?}", text.rect, text.clip));
            }
            found.insert(problem);
        }
    }
    for (i, a) in shown.iter().enumerate() {
        for b in &shown[i + 1..] {
            if a.overlaps(b) {
                let (first, second) = {
                    let (x, y) = (short(&a.text), short(&b.text));
                    if x <= y { (x, y) } else { (y, x) }
                };
                let mut problem = format!("overlap: \"{first}\" and \"{second}\"");
                if with_rects {
                    problem.push_str(&format!(" at {:?} and {:?}", a.rect, b.rect));
                }
                found.insert(problem);
            }
        }
    }
    found
}

/// A text as a problem names it: its first line, at most 40 characters, with the digits of
/// running figures masked, so that a count that moves does not make a new problem.
fn short(text: &str) -> String {
    let line = text.lines().next().unwrap_or_default();
    let masked: String = line
        .chars()
        .map(|c| if c.is_ascii_digit() { '#' } else { c })
        .collect();
    let mut cut: String = masked.chars().take(40).collect();
    if masked.chars().count() > 40 {
        cut.push('…');
    }
    cut
}

/// The app at `screen`, walks on the UI thread.
pub fn harness_at(screen: Screen) -> Harness<'static, NullscopeApp> {
    let [width, height] = screen.pixels;
    let zoom = screen.zoom;
    // egui_kittest gives the screen in points, where a window gives it in pixels: the points of
    // a window of these pixels at this zoom.
    let mut harness = Harness::builder()
        .with_size(Vec2::new(width / zoom, height / zoom))
        .with_pixels_per_point(zoom)
        .with_step_dt(1.0 / 60.0)
        .with_context_setup(move |ctx| {
            setup_context(ctx);
            ctx.set_zoom_factor(zoom);
        })
        // A fixed number of walks a frame, so that every run shows the same figures.
        .build_ui_state(
            |ui, app: &mut NullscopeApp| app.ui_root(ui),
            NullscopeApp::with_saved(None, Engine::counted(20_000)),
        );
    harness.run_steps(3);
    harness
}

/// The problems of the frame on screen, each prefixed by where it was seen. The volume panel,
/// docked at the right, is checked with the rest.
fn frame_problems(harness: &Harness<'static, NullscopeApp>, place: &str) -> BTreeSet<String> {
    let screen = harness.ctx.content_rect();
    let with_rects = std::env::var_os("LAYOUT_RECTS").is_some();
    let texts = painted_texts(&harness.output().shapes);
    problems_with(&texts, screen, with_rects)
        .into_iter()
        .map(|problem| format!("{place}: {problem}"))
        .collect()
}

/// The rect of the window whose area is `id` and the index of the shape that starts its frame,
/// when it is on screen this frame.
fn window_frame(harness: &Harness<'static, NullscopeApp>, id: &str) -> Option<(Rect, usize)> {
    let window = harness
        .ctx
        .memory(|memory| memory.area_rect(egui::Id::unique(id)))?;
    let frame = harness
        .output()
        .shapes
        .iter()
        .position(|clipped| match &clipped.shape {
            // Its title bar, or the whole frame: at the window's top left, as wide as it.
            Shape::Rect(rect) => {
                (rect.rect.min - window.min).length() < 3.0
                    && (rect.rect.width() - window.width()).abs() < 3.0
            }
            _ => false,
        })?;
    Some((window, frame))
}

/// The methods each scene is looked at with: one of each family, and those that draw a strip or a
/// panel of their own (the weights, the points in no order, the light's pdfs, the channels).
fn methods_for(preset: &str) -> Vec<Method> {
    let mut methods = vec![
        Method::Delta,
        Method::Ratio,
        Method::WeightedDelta,
        Method::UnbiasedRayMarching,
    ];
    match preset {
        "point-light" => methods.extend([Method::Equiangular, Method::LightTracking]),
        "rgb-cloud" => methods.push(Method::Spectral),
        "overlapping" => methods.push(Method::Overlapping),
        "step" => methods.push(Method::Decomposition),
        _ => {}
    }
    methods
}

/// The problems of `preset` walked by `method`: one walk with some of its events shown, then
/// many walks (the histogram and the running estimate).
fn scene_problems(
    harness: &mut Harness<'static, NullscopeApp>,
    preset: &str,
    method: Method,
    place: &str,
) -> BTreeSet<String> {
    let app = harness.state_mut();
    app.model.load_preset(preset);
    app.model.set_method(method);
    harness.run_steps(40);
    let mut found = frame_problems(harness, place);
    harness.state_mut().model.set_accumulate(true);
    harness.run_steps(20);
    found.extend(frame_problems(harness, &format!("{place}, run many")));
    harness.state_mut().model.set_accumulate(false);
    harness.run_steps(1);
    found
}

/// Every problem of every scene, method and lesson step at `screen`.
fn screen_problems(screen: Screen) -> BTreeSet<String> {
    let size = screen.name();
    let mut found = BTreeSet::new();
    let mut harness = harness_at(screen);
    for preset in Preset::all() {
        for method in methods_for(preset.id) {
            let place = format!("{size}, {}, {}", preset.id, method.name());
            found.extend(scene_problems(&mut harness, preset.id, method, &place));
        }
    }
    // A compact screen with the side panel and the statistics both shown (the toolbar's
    // "Controls" and "Statistics"): the plot's room at its smallest.
    if harness.state().model.compact {
        let app = harness.state_mut();
        app.model.show_controls = true;
        app.model.show_statistics = true;
        for preset in Preset::all() {
            for method in [Method::Delta, Method::Ratio] {
                let place = format!(
                    "{size}, controls and statistics shown, {}, {}",
                    preset.id,
                    method.name()
                );
                found.extend(scene_problems(&mut harness, preset.id, method, &place));
            }
        }
        let app = harness.state_mut();
        app.model.show_controls = false;
        app.model.show_statistics = false;
    }
    let lesson = nullscope_core::lesson::Lesson::find("course")
        .expect("shipped")
        .expect("valid");
    let steps = lesson.steps.len();
    harness.state_mut().start(&Startup {
        lesson: Some(lesson),
        ..Startup::default()
    });
    for step in 0..steps {
        harness.state_mut().lesson_panel.go_to(step);
        harness.run_steps(30);
        found.extend(frame_problems(
            &harness,
            &format!("{size}, lesson step {}", step + 1),
        ));
    }
    found
}

/// Every text fits, whole and alone, at every size, on every scene with each family's methods
/// and on every lesson step. A failure lists every problem it saw, each with where.
#[test]
fn every_text_fits_whole_and_alone_at_every_size() {
    let mut found = Vec::new();
    for screen in SCREENS {
        found.extend(screen_problems(screen));
    }
    assert!(
        found.is_empty(),
        "{} layout problem(s):\n{}",
        found.len(),
        found.join("\n")
    );
}

/// The problems of the window whose area is `id`, open on screen: the texts painted inside it
/// (a window's content is clipped to it; the panels beneath are clipped to themselves), each
/// prefixed by where it was seen. A window past the screen's edge is a problem too.
fn window_problems(
    harness: &Harness<'static, NullscopeApp>,
    id: &str,
    place: &str,
) -> BTreeSet<String> {
    let screen = harness.ctx.content_rect();
    let Some(window) = harness
        .ctx
        .memory(|memory| memory.area_rect(egui::Id::unique(id)))
    else {
        return BTreeSet::from([format!("{place}: the window is not on screen")]);
    };
    let mut found = BTreeSet::new();
    if !screen.expand(SLACK).contains_rect(window) {
        found.insert(format!(
            "{place}: the window runs past the screen: {window:?}"
        ));
    }
    // The window's layer is painted after the panels beneath it, starting with its frame: its
    // texts are those after that frame, inside it.
    let shapes = &harness.output().shapes;
    let frame = window_frame(harness, id).map_or(0, |(_, frame)| frame);
    let inside: Vec<PaintedText> = painted_texts(&shapes[frame..])
        .into_iter()
        .filter(|text| {
            window
                .expand(SLACK)
                .contains_rect(text.clip.intersect(screen))
        })
        .collect();
    found.extend(
        problems(&inside, screen)
            .into_iter()
            .map(|problem| format!("{place}: {problem}")),
    );
    found
}

/// Runs frames until `running` says the window's background work is done (at most about a
/// minute).
fn wait_until_done(
    harness: &mut Harness<'static, NullscopeApp>,
    running: impl Fn(&NullscopeApp) -> bool,
) {
    for _ in 0..20_000 {
        harness.run_steps(1);
        if !running(harness.state()) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    harness.run_steps(2);
}

/// Every window (the comparison in both views, the sweep, the A/B view and the glossary) fits
/// the screen, with its texts whole and alone, at every size.
#[test]
fn every_window_fits_whole_and_alone_at_every_size() {
    use nullscope::app::{compare_panel, glossary, side_by_side, sweep_panel, volume_panel};
    let mut found = BTreeSet::new();
    for screen in SCREENS {
        let size = screen.name();
        let mut harness = harness_at(screen);
        harness.state_mut().model.load_preset("step");
        harness.run_steps(3);
        // The comparison, filled in, in its table and its convergence plot.
        let app = harness.state_mut();
        app.compare_panel.walks = 2000;
        app.compare_panel.open = true;
        harness.run_steps(2);
        harness.get_by_label("Run every method").click();
        wait_until_done(&mut harness, |app| app.compare_panel.is_running());
        found.extend(window_problems(
            &harness,
            compare_panel::WINDOW_ID,
            &format!("{size}, compare, table"),
        ));
        harness.get_by_label("Convergence plot").click();
        harness.run_steps(3);
        found.extend(window_problems(
            &harness,
            compare_panel::WINDOW_ID,
            &format!("{size}, compare, convergence"),
        ));
        harness.state_mut().compare_panel.open = false;
        // The sweep of ratio tracking, whose note on the loose majorant is the longest.
        let app = harness.state_mut();
        app.model.set_method(Method::Ratio);
        app.sweep_panel.walks = 1000;
        app.sweep_panel.open = true;
        wait_until_done(&mut harness, |app| {
            app.sweep_panel.is_running() || app.sweep_panel.cells.len() < 9
        });
        found.extend(window_problems(
            &harness,
            sweep_panel::WINDOW_ID,
            &format!("{size}, sweep"),
        ));
        harness.state_mut().sweep_panel.open = false;
        // The A/B view, once both sides have their estimates.
        harness.state_mut().side_by_side.open = true;
        wait_until_done(&mut harness, |app| app.side_by_side.is_running());
        found.extend(window_problems(
            &harness,
            side_by_side::WINDOW_ID,
            &format!("{size}, side by side"),
        ));
        harness.state_mut().side_by_side.open = false;
        harness.state_mut().glossary.open = true;
        harness.run_steps(3);
        found.extend(window_problems(
            &harness,
            glossary::WINDOW_ID,
            &format!("{size}, glossary"),
        ));
        harness.state_mut().glossary.open = false;
        // The volume panel on the shipped cloud: its density, then its cost map.
        let app = harness.state_mut();
        app.volume_panel.load_shipped_cloud(&mut app.model);
        harness.run_steps(3);
        found.extend(frame_problems(
            &harness,
            &format!("{size}, volume, density"),
        ));
        let panel = &mut harness.state_mut().volume_panel;
        panel.overlay = volume_panel::Overlay::CostMap;
        panel.show_majorants = true;
        harness.run_steps(1);
        wait_until_done(&mut harness, |app| {
            app.volume_panel.is_running() || app.volume_panel.cost.is_none()
        });
        found.extend(frame_problems(
            &harness,
            &format!("{size}, volume, cost map and the majorants side by side"),
        ));
        harness.state_mut().volume_panel.open = false;
    }
    let found: Vec<String> = found.into_iter().collect();
    assert!(
        found.is_empty(),
        "{} layout problem(s) in windows:\n{}",
        found.len(),
        found.join("\n")
    );
}

/// The checker sees what it must: a text past the window, one cut off by its panel, one cut in
/// half by its scroll area's foot where nothing hides it, an elided one, and two on top of each
/// other, and nothing in a clean frame.
#[test]
fn the_layout_check_catches_cut_overlapping_and_elided_texts() {
    let screen = Rect::from_min_size(egui::Pos2::ZERO, Vec2::new(200.0, 100.0));
    let text = |text: &str, rect: Rect, clip: Rect, elided: bool| PaintedText {
        text: text.to_owned(),
        rect,
        rows: vec![rect],
        clip,
        elided,
        foot_covered: false,
    };
    let at = |x: f32, y: f32| Rect::from_min_size(egui::Pos2::new(x, y), Vec2::new(40.0, 12.0));
    let clean = [
        text("a", at(0.0, 0.0), screen, false),
        text("b", at(50.0, 0.0), screen, false),
        text("c", at(0.0, 20.0), screen, false),
    ];
    assert!(
        problems(&clean, screen).is_empty(),
        "{:?}",
        problems(&clean, screen)
    );
    let panel = Rect::from_min_max(egui::Pos2::ZERO, egui::Pos2::new(60.0, 100.0));
    let scroll = Rect::from_min_max(egui::Pos2::new(130.0, 0.0), egui::Pos2::new(200.0, 50.0));
    let other_scroll = Rect::from_min_max(egui::Pos2::new(60.0, 0.0), egui::Pos2::new(120.0, 50.0));
    let bad = [
        text("past", at(180.0, 0.0), Rect::EVERYTHING, false),
        text("cut", at(40.0, 40.0), panel, false),
        text("elid…", at(0.0, 80.0), screen, true),
        text("one", at(100.0, 60.0), screen, false),
        text("two", at(110.0, 62.0), screen, false),
        // Scrolled out of its panel: not shown, not a problem.
        text("hidden", at(100.0, 40.0), panel, false),
        // Cut in half by its scroll area's foot, at y = 50.
        text("half", at(140.0, 44.0), scroll, false),
        // The same, with the cut row painted over: hidden, not a problem.
        PaintedText {
            foot_covered: true,
            ..text("covered", at(65.0, 44.0), other_scroll, false)
        },
    ];
    let found: Vec<String> = problems(&bad, screen).into_iter().collect();
    assert_eq!(
        found,
        [
            "cut at its area's foot: \"half\"",
            "cut off: \"cut\"",
            "elided: \"elid…\"",
            "outside the window: \"past\"",
            "overlap: \"one\" and \"two\"",
        ],
    );
}

/// At 1280 × 720 the compact toolbar names the method by its title and keeps the scene's name
/// (Undo and Redo move into its File menu to make room), and a side panel taller than the screen
/// says under it that more lies below.
#[test]
fn the_compact_toolbar_keeps_the_scene_and_a_cut_panel_says_it_scrolls() {
    let mut harness = harness_at(SCREENS[0]);
    harness.state_mut().model.load_preset("step");
    harness.run_steps(3);
    assert!(harness.state().model.compact);
    harness.get_by_label("delta tracking on Step over fog");
    assert!(
        harness.query_by_label("Undo").is_none(),
        "Undo is in the File menu"
    );
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label("Undo (Ctrl+Z)");
    harness.key_press(egui::Key::Escape);
    harness.run_steps(2);
    // The side panel's controls run past the screen's foot.
    harness.state_mut().model.show_controls = true;
    harness.run_steps(3);
    harness.get_by_label("more below: scroll, or drag the bar");
}

/// On the smallest classroom screen, a lesson step's controls sit in sight under its task, led by
/// the ones it names: the walk's buttons on a step of one walk, "Run many walks" on a step about
/// many walks; "Fit tight" only on the step that asks for a tightness.
#[test]
fn a_lesson_step_shows_the_controls_its_task_names_without_scrolling() {
    let mut harness = harness_at(SCREENS[0]);
    let lesson = nullscope_core::lesson::Lesson::find("course")
        .expect("shipped")
        .expect("valid");
    let steps = lesson.steps.clone();
    harness.state_mut().start(&Startup {
        lesson: Some(lesson),
        ..Startup::default()
    });
    let window_bottom = SCREENS[0].pixels[1] / SCREENS[0].zoom;
    let in_sight = |harness: &Harness<'static, NullscopeApp>, label: &str, step: usize| {
        let rect = harness.get_by_label(label).rect();
        assert!(
            rect.bottom() < window_bottom - 60.0,
            "step {}: \"{label}\" at {rect:?}, below the fold of a {window_bottom}-point window",
            step + 1
        );
    };
    for (index, step) in steps.iter().enumerate() {
        harness.state_mut().lesson_panel.go_to(index);
        harness.run_steps(10);
        assert!(!harness.state().model.show_controls, "a compact screen");
        let tightness = matches!(
            step.check,
            Some(nullscope_core::lesson::Check::EfficiencyAtLeast(_))
        );
        assert_eq!(
            harness.query_by_label("Fit tight").is_some(),
            tightness,
            "step {}",
            index + 1
        );
        if tightness {
            in_sight(&harness, "Fit tight", index);
        }
        if step.task.contains("Step (Right)") {
            in_sight(&harness, "Step (Right)", index);
        }
        if step.task.contains("Run\u{a0}many\u{a0}walks") || step.task.contains("Run many walks") {
            in_sight(&harness, "Run many walks", index);
        }
    }
}
