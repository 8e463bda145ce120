#![forbid(unsafe_code)]
//! The caption above the plot: what the current event is and how it was decided.

use crate::app::model::Model;
use crate::app::palette;
use nullscope_core::EventKind;

/// The line above the strip: what the current event is and how it was decided.
pub(super) fn caption_ui(ui: &mut egui::Ui, model: &Model, paint: bool) {
    let text = if paint {
        "Paint mode: drag across the plot to draw the profile of the selected component.".to_owned()
    } else if let Some((event, testing)) = model.animation.current() {
        let index = model.animation.revealed;
        // While an event is tested the photon flies to it (the triangle on the axis and in the
        // strip), and arrives as its outcome shows.
        let lead = if model.method.info().flies() {
            "Photon flying to tentative collision"
        } else {
            "Tentative collision"
        };
        // What a tentative collision is, where the caption first names one; and what comes
        // next, in a whole sentence (a trailing "testing..." read as a cut one).
        if testing && event.height.is_none() {
            // A ratio estimator decides nothing: it reads μt and weighs the collision.
            format!(
                "{lead} {index} at t = {:.3} (a point where μt is read): μt is read there next, to weigh the \
                 walk.",
                event.t
            )
        } else if testing && event.probabilities.is_some() {
            // Spectral tracking: u picks the outcome by the scheme's probabilities, not by a
            // height against one channel's μt.
            format!(
                "{lead} {index} at t = {:.3}{MAY_COLLIDE}, drawn at height u·μmaj = {}: next, u \
                 picks absorption, scattering or null by the scheme's P(a), P(s), P(n) (the bar at \
                 the right).",
                event.t,
                nullscope_core::describe::number(event.height.unwrap_or(0.0)),
            )
        } else if testing {
            // Where it is drawn, and why there: the height the uniform number u gives it.
            format!(
                "{lead} {index} at t = {:.3}{MAY_COLLIDE}, drawn at height {} = {}: next, that \
                 height is tested against {}.",
                event.t,
                decision_height(model, event.component),
                nullscope_core::describe::number(event.height.unwrap_or(0.0)),
                decision_against(model, event.component),
            )
        } else if event.kind == EventKind::ControlSample && event.past_end {
            // The control's free path past L is drawn at L: say so, or it reads as a collision.
            format!(
                "Event {index}: the control sample tc lies past L (drawn at L), so only a real \
                 collision of the residual μt − μc can end the walk before L."
            )
        } else {
            let caption = palette::display(&model.method.info().caption(index, event));
            with_albedo_value(caption, model, event)
        }
    } else if let Some(start) = model.method.info().start.filter(|_| model.runnable()) {
        format!(
            "{} Space plays, the right arrow steps.",
            palette::display(start)
        )
    } else if model.runnable()
        && model
            .method
            .info()
            .events
            .iter()
            .any(|spec| spec.kind == EventKind::Candidate)
    {
        "The photon starts at t = 0. Each component k draws tentative collisions against its own \
         majorant μmaj,k, at height u·μmaj,k: real below μt,k, null above. The nearest real one \
         wins."
            .to_owned()
    } else if model.runnable()
        && model.method.info().uses_majorant
        && !model
            .method
            .info()
            .events
            .iter()
            .any(|spec| spec.kind.is_real())
    {
        "The photon starts at t = 0. None of its tentative collisions is tested: at each, μt is \
         read and the weight w is multiplied. Space plays, the right arrow steps."
            .to_owned()
    } else if model.runnable()
        && model.method.info().uses_majorant
        && model.method.is_spectral()
        && model.doc().setup().is_chromatic()
    {
        "The photon starts at t = 0 with weight 1 per channel (R, G, B). Each tentative \
         collision absorbs, scatters or is null with the scheme's probabilities; the weights \
         change (the row below)."
            .to_owned()
    } else if model.runnable() && model.method.info().uses_majorant {
        // The height the method draws (u·μmaj; decomposition's μc + u·μmaj,r) decides.
        let height = decision_height(model, None);
        format!(
            "The photon starts at t = 0. A tentative collision is drawn at its t and at height \
             {height} (u uniform in [0,\u{a0}1)): real below μt, null above. Space plays or pauses, the \
             right arrow steps, the N key a new walk.",
        )
    } else if model.runnable()
        && !model
            .method
            .info()
            .events
            .iter()
            .any(|spec| matches!(spec.kind, EventKind::Step | EventKind::Evaluation))
    {
        "The walk starts at t = 0 and reads μt nowhere: in a \
         homogeneous medium the free path is t = −ln(1 − u)/μt, u uniform in [0,\u{a0}1). Space plays \
         or pauses, the N key a new walk."
            .to_owned()
    } else if model.runnable() {
        "The walk starts at t = 0 and reads μt at the points it picks, drawn on the μt curve. Space plays or pauses, the right arrow steps."
            .to_owned()
    } else {
        "This method cannot run on this scene (see the side panel).".to_owned()
    };
    // A replayed event that the scene contradicts: what is wrong, in place of how it was
    // decided (the red cross marks it).
    let flag = (!paint)
        .then(|| model.animation.current_flag())
        .flatten()
        .filter(|_| {
            !model
                .animation
                .current()
                .is_some_and(|(_, testing)| testing)
        });
    let (text, color) = match flag {
        Some(flag) => (
            {
                // The crosses on earlier events of the walk are contradictions of their own.
                let earlier = model.animation.flags().map_or(0, |flags| {
                    flags
                        .iter()
                        .take(model.animation.revealed.saturating_sub(1))
                        .filter(|flag| flag.is_some())
                        .count()
                });
                let earlier = match earlier {
                    0 => String::new(),
                    1 => " (as does 1 earlier event, crossed)".to_owned(),
                    more => format!(" (as do {more} earlier events, crossed)"),
                };
                format!(
                    "Event {} of this replayed walk contradicts the scene{earlier}. {}",
                    model.animation.revealed,
                    palette::display(flag)
                )
            },
            Some(palette::WARNING),
        ),
        None => (text, None),
    };
    // An equation stays on one line: no row breaks at its "=".
    let text = text.replace(" = ", "\u{a0}=\u{a0}");
    // Wrapped, in a row two lines high whatever it says, so that the plot does not jump as the
    // caption grows and shrinks, and no part of the rule is cut off.
    // Where two lines do not hold it, the definition of a tentative collision goes first, then
    // the font shrinks.
    let width = ui.available_width();
    let color = color.unwrap_or_else(|| ui.visuals().text_color());
    let fits = |text: &str, size: f32| {
        let galley = ui.painter().layout(
            text.to_owned(),
            egui::FontId::proportional(size),
            color,
            width,
        );
        galley.size().y <= CAPTION_HEIGHT + 0.5
    };
    let shorter = text.replace(MAY_COLLIDE, "");
    let shown = [
        (text.clone(), 15.0),
        (shorter.clone(), 15.0),
        (shorter.clone(), 13.0),
        (shorter.clone(), 11.5),
    ]
    .into_iter()
    .find(|(text, size)| fits(text, *size));
    // Past the smallest font (a narrow central panel, with both side panels shown), the row
    // grows to hold the whole: never cut, never elided.
    let (shown, size) = shown.unwrap_or((shorter, 11.5));
    ui.allocate_ui(egui::Vec2::new(width, CAPTION_HEIGHT), |ui| {
        ui.set_min_size(egui::Vec2::new(width, CAPTION_HEIGHT));
        let rich = egui::RichText::new(shown).size(size).color(color);
        ui.add(egui::Label::new(rich).wrap());
    });
}

/// What a tentative collision is, where the caption names one: left out where two lines do not
/// hold it.
const MAY_COLLIDE: &str = " (a point where it may collide)";

/// The height the method draws a tentative collision at, as the caption names it: `u·μmaj`,
/// decomposition's `μc + u·μmaj,r` with what `μmaj,r` is, overlapping volumes' `u·μmaj,k` with
/// the component's number once it is known.
fn decision_height(model: &Model, component: Option<u32>) -> String {
    let height = palette::display(model.method.info().decision.height);
    if height.contains("μmaj,r") {
        // The residual majorant written out: its value follows the height.
        height.replace("μmaj,r", "(μmaj − μc)")
    } else if component.is_some() {
        nullscope_core::describe::of_component(&height, component)
    } else if height.contains(",k") {
        format!("{height} (μmaj,k: its component k's majorant)")
    } else {
        height
    }
}

/// What the drawn height is tested against, as the caption names it: `μt`, a component's `μt,0`
/// once the event records which.
fn decision_against(model: &Model, component: Option<u32>) -> String {
    let against = palette::display(model.method.info().decision.against);
    nullscope_core::describe::of_component(&against, component)
}

/// The caption's height: two lines.
const CAPTION_HEIGHT: f32 = 38.0;

/// The row under the caption for a chromatic scene: the current event's weight in each channel,
/// as a bar and a number, and what the weight is.
pub(super) fn weights_row_ui(ui: &mut egui::Ui, model: &Model) {
    let current = model.animation.current().map(|(event, _)| event);
    // While an event is tested its outcome is hidden, and so is the weight it leaves: the row
    // shows the weights the photon carries into it (those of the event before, 1 at the start).
    let weights = match model.animation.current() {
        Some((event, false)) => event.weights,
        Some((_, true)) => model
            .animation
            .visible()
            .iter()
            .rev()
            .skip(1)
            .find_map(|event| event.weights)
            .or(Some([1.0; 3])),
        // Before a walk's first event its photon carries its whole weight in each channel.
        None => model.runnable().then_some([1.0; 3]),
    };
    // Spectral tracking's bars have their scale (0, 1, 2) printed under them: a row of 32.
    let height = if model.method.is_spectral() {
        32.0
    } else {
        20.0
    };
    let (rect, response) = ui.allocate_exact_size(
        egui::Vec2::new(ui.available_width(), height),
        egui::Sense::hover(),
    );
    // What the row says, for screen readers (and the UI tests).
    let spoken = match weights {
        Some(weights) => format!(
            "w per channel: r {}, g {}, b {}",
            nullscope_core::describe::number(weights[0]),
            nullscope_core::describe::number(weights[1]),
            nullscope_core::describe::number(weights[2])
        ),
        None => "w per channel: no walk yet".to_owned(),
    };
    response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Label, true, spoken.clone())
    });
    let painter = ui.painter_at(rect);
    let font = egui::FontId::proportional(14.0);
    let text_color = ui.visuals().text_color();
    let y = rect.center().y;
    // A method of one channel walks each channel on its own: say which, and that its weight is 1.
    if !model.method.is_spectral() {
        let text = match current.and_then(|event| event.channel) {
            Some(channel) => {
                let channel = usize::from(channel) % 3;
                // The sentence in the text's colour, the channel's name alone in its own.
                let mut job = egui::text::LayoutJob::default();
                let format = |color| egui::TextFormat::simple(font.clone(), color);
                job.append(
                    "This method carries one channel: it walks red, then green, then blue. \
                     This walk: the ",
                    0.0,
                    format(text_color),
                );
                job.append(
                    super::scene_layer::CHANNEL_WORDS[channel],
                    0.0,
                    format(palette::channel(channel)),
                );
                job.append(" channel.", 0.0, format(text_color));
                let galley = painter.layout_job(job);
                painter.galley(
                    egui::Pos2::new(rect.left(), y - galley.size().y / 2.0),
                    galley,
                    text_color,
                );
                return;
            }
            None => "This method carries one channel: it walks red, then green, then blue.",
        };
        painter.text(
            egui::Pos2::new(rect.left(), y),
            egui::Align2::LEFT_CENTER,
            text,
            font,
            text_color,
        );
        return;
    }
    // The bars' line, with their scale under them.
    let y = rect.top() + 10.0;
    // The rule in full where the row has room for it and the three weights (about 150 points
    // each, with their tracks), else the name alone: the method's text in the side panel gives
    // the rule.
    // Which scheme set the probabilities, where the method has schemes (the lesson's task
    // switches them).
    let scheme = model
        .method
        .info()
        .options
        .iter()
        .find(|spec| spec.key == "scheme")
        .and_then(|spec| spec.choice_name(model.doc().setup().setting(spec)))
        .map_or_else(String::new, |name| format!("{name} scheme, "));
    // The bars' scale is under them (0, 1, 2): without it they read as sliders.
    let label = [
        "w per channel (1 at t = 0, × μx/(μmaj·P(x)) at each event; x: a absorb, s scatter, n \
         null; P(x) its probability):",
        "w per channel (× μx/(μmaj·P(x)) at each event; x: a absorb, s scatter, n null):",
        "w per channel (× μx/(μmaj·P(x)) at each event):",
        "w per channel:",
    ]
    .map(|text| format!("{scheme}{text}"))
    .into_iter()
    .chain(["w per channel:".to_owned()])
    .find(|text| {
        painter
            .layout_no_wrap(text.clone(), font.clone(), text_color)
            .size()
            .x
            + 460.0
            <= rect.width()
    })
    .unwrap_or_else(|| "w per channel:".to_owned());
    let label = painter.text(
        egui::Pos2::new(rect.left(), y),
        egui::Align2::LEFT_CENTER,
        label,
        font.clone(),
        text_color,
    );
    let mut x = label.right() + 10.0;
    // A bar of 30 points is a weight of 1; longer weights are capped, with their number beside.
    let unit = 30.0;
    for channel in 0..3 {
        let color = palette::channel(channel);
        let name = nullscope_core::CHANNEL_NAMES[channel];
        let value = weights.map(|weights| weights[channel]);
        let length = value.map_or(0.0, |value| (value.abs().min(2.0) * unit) as f32);
        let bar = egui::Rect::from_min_size(
            egui::Pos2::new(x + 22.0, y - 6.0),
            egui::Vec2::new(length.max(1.0), 12.0),
        );
        painter.text(
            egui::Pos2::new(x, y),
            egui::Align2::LEFT_CENTER,
            format!("w{name}"),
            font.clone(),
            color,
        );
        // The bar in its track (0 to 2), so that a weight near 0 reads as a short bar, not as
        // a stroke of the text; the number after the track.
        let track = egui::Rect::from_min_size(bar.min, egui::Vec2::new(2.0 * unit as f32, 12.0));
        painter.rect_stroke(
            track,
            2.0,
            egui::Stroke::new(1.0, egui::Color32::from_gray(200)),
            egui::StrokeKind::Inside,
        );
        if length > 0.5 {
            painter.rect_filled(bar, 2.0, color.gamma_multiply(0.8));
        }
        // The track's scale: a tick at w = 1, its middle (a bar that fills the track is 2 or
        // more, and its number says how much).
        let one = track.left() + unit as f32;
        painter.line_segment(
            [
                egui::Pos2::new(one, track.top() - 2.0),
                egui::Pos2::new(one, track.bottom() + 2.0),
            ],
            egui::Stroke::new(1.5, egui::Color32::from_gray(90)),
        );
        // The track's values, as a gauge's: 0, 1 and 2 under its start, tick and end.
        let scale_font = egui::FontId::proportional(11.0);
        for (value, at) in [("0", track.left()), ("1", one), ("2", track.right())] {
            painter.text(
                egui::Pos2::new(at, track.bottom() + 1.0),
                egui::Align2::CENTER_TOP,
                value,
                scale_font.clone(),
                ui.visuals().weak_text_color(),
            );
        }
        let number = value.map_or("–".to_owned(), nullscope_core::describe::number);
        let drawn = painter.text(
            egui::Pos2::new(track.right() + 4.0, y),
            egui::Align2::LEFT_CENTER,
            number,
            font.clone(),
            color,
        );
        x = (drawn.right() + 12.0).max(x + 22.0 + 2.0 * unit as f32 + 50.0);
    }
}

/// A real collision's caption says that the albedo μs/μt picked scattering or absorption: with
/// its value there, the channel's where the walk is one channel's.
fn with_albedo_value(caption: String, model: &Model, event: &nullscope_core::Event) -> String {
    const NAME: &str = "the albedo μs/μt";
    if !event.kind.is_real() || event.probabilities.is_some() || !caption.contains(NAME) {
        return caption;
    }
    let setup = model.doc().setup();
    let media = setup.channel_media();
    let medium = media[event
        .channel
        .map_or(0, |channel| usize::from(channel) % media.len())];
    let albedo = medium.scattering_probability(event.t, medium.sigma_t(event.t));
    let number = nullscope_core::describe::number;
    // Absorption's probability is 1 − the albedo: both numbers, so that neither reads as the
    // other.
    const ONE_MINUS: &str = "1 − the albedo μs/μt";
    if caption.contains(ONE_MINUS) {
        return caption.replacen(
            ONE_MINUS,
            &format!(
                "{ONE_MINUS} = {} here (albedo {})",
                number(1.0 - albedo),
                number(albedo)
            ),
            1,
        );
    }
    caption.replacen(NAME, &format!("{NAME} = {} here", number(albedo)), 1)
}
