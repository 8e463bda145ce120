#![forbid(unsafe_code)]
//! The decision, drawn: beside the plot, a gauge of the current tentative collision. It is split
//! into a real part and a null part (or, for spectral tracking, the probabilities of absorption,
//! scattering and a null collision), with the uniform number that decided marked on it.

use egui::{Color32, Pos2, Rect, Stroke};

use super::labels::Labels;
use crate::app::model::Model;
use crate::app::palette;
use nullscope_core::{Event, EventKind};

/// What the gauge shows of an event: its parts from the bottom, each a share of the whole with
/// its label and colour, and where the uniform number fell, as a share too.
#[derive(Clone, Debug, PartialEq)]
pub struct GaugeParts {
    /// `(share, label, colour)`, from the bottom up; the shares sum to 1.
    pub parts: Vec<(f64, String, Color32)>,
    /// Where `u` fell, from 0 (bottom) to 1 (top).
    pub marker: f64,
    /// The label of the marker.
    pub marker_label: String,
    /// What the whole bar spans, said under it.
    pub span: GaugeSpan,
    /// The bar's whole length in units of μ (the plot's y axis), where it is one; `None` for
    /// probabilities.
    pub total: Option<f64>,
}

/// What a gauge's whole bar spans: the range its drawn height falls in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaugeSpan {
    /// Spectral tracking's probabilities, 0 to 1.
    Probabilities,
    /// 0 to the majorant, `μt + μn` (for overlapping volumes, component `k`'s own).
    Majorant(Option<u32>),
    /// 0 to `|μt| + |μn|`, where the majorant does not bound `μt`.
    Magnitudes,
    /// 0 to the majorant a replayed trace read.
    TraceMajorant,
}

impl GaugeSpan {
    /// The words under the bar.
    pub fn words(self) -> String {
        match self {
            Self::Probabilities => "bar: 0 to 1".to_owned(),
            Self::Majorant(None) => "bar: 0 to μmaj".to_owned(),
            Self::Majorant(Some(k)) => format!("bar: 0 to μmaj,{k}"),
            Self::Magnitudes => "bar: 0 to μt+|μn|".to_owned(),
            Self::TraceMajorant => "bar: the trace's μmaj".to_owned(),
        }
    }

    /// The sum the bar is made of, where it defines the null density `μn` (said where it fits).
    pub fn sum(self) -> Option<String> {
        match self {
            Self::Majorant(None) => Some("= μt + μn".to_owned()),
            Self::Majorant(Some(k)) => Some(format!("= μt,{k} + μn,{k}")),
            _ => None,
        }
    }
}

/// The gauge of `event`, when a uniform number decided it; `decision` names the drawn height
/// (`u·μmaj`, decomposition's `μc + u·μ̄r`, weighted tracking's `u·(|μt|+|μn|)`). `control` is
/// `μc` at the event for a method that tests the residual above it (decomposition): the bar
/// then runs from 0 to `μc + μ̄r`, with `μc`'s share at the bottom.
pub fn gauge_parts(
    event: &Event,
    decision: &nullscope_core::describe::Decision,
    control: Option<f64>,
) -> Option<GaugeParts> {
    let height = event.height?;
    if let Some([p_a, p_s, p_n]) = event.probabilities {
        // Spectral tracking: the height is u·μmaj, so u is height/μmaj.
        let marker = if event.sigma_maj > 0.0 {
            height / event.sigma_maj
        } else {
            0.0
        };
        return Some(GaugeParts {
            parts: vec![
                (
                    p_a,
                    format!("absorb P(a) {}", short(p_a)),
                    palette::ABSORPTION,
                ),
                (
                    p_s,
                    format!("scatter P(s) {}", short(p_s)),
                    palette::SCATTERING,
                ),
                (p_n, format!("null P(n) {}", short(p_n)), palette::MAJORANT),
            ],
            marker: marker.clamp(0.0, 1.0),
            marker_label: "u".to_owned(),
            span: GaugeSpan::Probabilities,
            total: None,
        });
    }
    let sigma_t = event.sigma_t?;
    let sigma_maj = event.sigma_maj;
    if sigma_maj <= 0.0 {
        return None;
    }
    // The bar's parts from the bottom up: μc's share where the method tests the residual above
    // it (decomposition: μc + u·μ̄r against μt, on a bar of μc + μ̄r), then the real part and the
    // null part. Without a control the bar is |μt| + |μn|: μmaj itself wherever it bounds μt;
    // more where it does not (weighted tracking draws on that sum, and delta tracking finds
    // every collision real there).
    let sigma_c = control.unwrap_or(0.0);
    // Overlapping volumes test one component against its own majorant: its μt,k and μn,k.
    let of = event
        .component
        .map_or_else(String::new, |component| format!(",{component}"));
    let (real, null, real_label) = match control {
        Some(_) => (
            (sigma_t - sigma_c).max(0.0),
            (sigma_c + sigma_maj - sigma_t).max(0.0),
            format!("real μt−μc {}", short(sigma_t - sigma_c)),
        ),
        None => (
            sigma_t.abs(),
            (sigma_maj - sigma_t).abs(),
            format!("real μt{of} {}", short(sigma_t)),
        ),
    };
    let total = sigma_c + real + null;
    if total <= 0.0 {
        return None;
    }
    // A negative μn (μmaj below μt) takes its magnitude on the bar, and the label says so.
    let sigma_n = sigma_c + sigma_maj - sigma_t;
    let null_label = if sigma_n < 0.0 {
        format!("null |μn{of}| {} (μn < 0)", short(-sigma_n))
    } else {
        format!("null μn{of} {}", short(sigma_n))
    };
    let parts = control
        .map(|_| {
            (
                sigma_c / total,
                format!("μc {}", short(sigma_c)),
                palette::CONTROL,
            )
        })
        .into_iter()
        .chain([
            (real / total, real_label, palette::SIGMA_T),
            (null / total, null_label, palette::MAJORANT),
        ])
        .collect();
    Some(GaugeParts {
        parts,
        marker: (height / total).clamp(0.0, 1.0),
        // Overlapping volumes: the component's own number for its k.
        marker_label: nullscope_core::describe::of_component(
            &palette::display(decision.height),
            event.component,
        ),
        // Without a control the bar is |μt| + |μn|: μmaj wherever μmaj bounds μt. A method that
        // draws on that sum (weighted tracking) has it said under the bar everywhere, so that the
        // bar and the drawn height are written alike.
        span: if control.is_none() && (sigma_t > sigma_maj || decision.height.contains("|μn|")) {
            GaugeSpan::Magnitudes
        } else {
            GaugeSpan::Majorant(event.component)
        },
        total: Some(total),
    })
}

/// The first of `notes` (in full, then shorter) that fits the gauge under its title (which ends at
/// `top`), beside the bar at its middle; none where none fits: never cut.
fn note_ui(
    painter: &egui::Painter,
    rect: Rect,
    bar: Rect,
    notes: &[&str],
    font: egui::FontId,
    color: Color32,
    top: f32,
) {
    let galley = notes
        .iter()
        .map(|note| painter.layout_no_wrap((*note).to_owned(), font.clone(), color))
        .find(|galley| galley.size().y <= rect.bottom() - top);
    if let Some(galley) = galley {
        let half = 0.5 * galley.size().y;
        let y = bar
            .center()
            .y
            .clamp(top + half, (rect.bottom() - half).max(top + half));
        painter.galley(Pos2::new(bar.right() + 4.0, y - half), galley, color);
    }
}

fn short(value: f64) -> String {
    nullscope_core::describe::number(value)
}

/// The gauge's title and note where the method draws nothing against a bar (or before the first
/// event): what it decides, in full and then shorter.
fn method_notes(model: &Model) -> (&'static str, Vec<String>) {
    let info = model.method.info();
    // A method with no real collision among its events tests none: it weighs them.
    let tests = info.events.iter().any(|spec| spec.kind.is_real());
    let spectral = model.method.is_spectral() && model.doc().setup().is_chromatic();
    // Overlapping volumes walk each component against its own majorant.
    let own_majorants = info
        .events
        .iter()
        .any(|spec| spec.kind == EventKind::Candidate);
    let notes: Vec<String> = if own_majorants {
        vec![
            "each tentative\ncollision's\ntest: real\nbelow μt,k,\nnull above".to_owned(),
            "real below\nμt,k, null\nabove".to_owned(),
        ]
    } else if spectral {
        vec![
            "each tentative\ncollision:\nabsorbed,\nscattered\nor null, by\nthe scheme's\nP(a), P(s), P(n)"
                .to_owned(),
            "absorbed,\nscattered\nor null".to_owned(),
        ]
    } else if info.uses_majorant
        && tests
        && info.decision.height != nullscope_core::describe::Decision::DELTA.height
    {
        // A rule other than delta tracking's (weighted tracking's, decomposition's): its
        // height, written out.
        vec![
            format!(
                "each tentative\ncollision: real\nif the height\n{}\n< {}, else null",
                // Decomposition's residual majorant written out, as the legend writes it.
                palette::display(info.decision.height).replace("μmaj,r", "(μmaj − μc)"),
                palette::display(info.decision.against)
            ),
            "real or null".to_owned(),
        ]
    } else if info.uses_majorant && tests {
        vec![
            "each tentative\ncollision's\ntest, as a bar\nonce the walk\nstarts: real\nbelow μt,\nnull above"
                .to_owned(),
            "each tentative\ncollision's\ntest: real\nbelow μt,\nnull above".to_owned(),
            "real below\nμt, null\nabove".to_owned(),
        ]
    } else if info
        .events
        .iter()
        .any(|spec| matches!(spec.kind, EventKind::Step | EventKind::Evaluation))
    {
        // Regular tracking reads μt once per piece it enters; the others at points.
        return (
            NO_TEST,
            if model.method == nullscope_core::Method::Regular {
                vec![
                    "μt is read\nonce per piece\nit enters".to_owned(),
                    "μt read\nper piece".to_owned(),
                ]
            } else {
                vec![
                    "at each point\nμt is read".to_owned(),
                    "μt is read".to_owned(),
                ]
            },
        );
    } else if info.uses_majorant {
        // The factor itself where the method has one rule (ratio tracking's 1 − μt/μmaj).
        let factor = info.weight_rule.map(|rule| {
            palette::display(rule.split(" with ").next().unwrap_or(rule)).replace(" × ", " ×\n")
        });
        let mut notes = Vec::new();
        if let Some(factor) = &factor {
            notes.push(format!("at each\ntentative\ncollision:\n{factor}"));
            notes.push(factor.clone());
        }
        notes.push("at each\ntentative\ncollision\nthe weight is\nmultiplied".to_owned());
        notes.push("w multiplied".to_owned());
        return (NO_TEST, notes);
    } else {
        return (
            NO_TEST,
            vec![
                "the free path\nis drawn at\nonce:\nt = −ln(1−u)/μt".to_owned(),
                "t = −ln(1−u)/μt".to_owned(),
            ],
        );
    };
    (if spectral { OUTCOME } else { TESTED }, notes)
}

/// The gauge's title where a uniform number tests each tentative collision.
const TESTED: &str = "real or null?";
/// Spectral tracking's title: one uniform number picks one of three outcomes.
const OUTCOME: &str = "which outcome?";
/// The title where the method draws no height to test (its note says what it does instead).
const NO_TEST: &str = "how it\nsamples";

/// Draws the gauge of the current event in `rect`. `screen_y` maps a value of μ to the plot's
/// screen height: a bar in units of μ stands on the plot's μ = 0 and reaches its total's height,
/// level with the event's marker in the plot.
pub(super) fn gauge_ui(ui: &egui::Ui, rect: Rect, model: &Model, screen_y: impl Fn(f64) -> f32) {
    crate::app::glossary::explain_rect(ui, rect, "decision gauge", crate::app::glossary::Term::U);
    let painter = ui.painter_at(rect);
    let text = ui.visuals().text_color();
    let font = egui::FontId::proportional(12.0);
    // The title, centred on one or two lines; it returns where it ends.
    let title = |title: &str| {
        painter
            .text(
                Pos2::new(rect.center().x, rect.top() + 2.0),
                egui::Align2::CENTER_TOP,
                title,
                egui::FontId::proportional(13.0),
                text,
            )
            .bottom()
    };
    let bar = Rect::from_min_max(
        Pos2::new(rect.left() + 6.0, rect.top() + 22.0),
        Pos2::new(rect.left() + 26.0, rect.bottom() - 20.0),
    );
    // Where nothing is drawn against a bar, no empty bar: the note takes its place, under the
    // same title, and the same note before and during the walk.
    let no_bar = Rect::from_x_y_ranges(bar.left() - 4.0..=bar.left() - 4.0, bar.y_range());
    let method_note = || {
        let (heading, notes) = method_notes(model);
        let top = title(heading).max(rect.top() + 20.0) + 2.0;
        let notes: Vec<&str> = notes.iter().map(String::as_str).collect();
        note_ui(&painter, rect, no_bar, &notes, font.clone(), text, top);
    };
    let Some((event, _)) = model.animation.current() else {
        method_note();
        return;
    };
    let info = model.method.info();
    let control = (info.uses_control && info.decision.height.starts_with("μc"))
        .then(|| model.doc().setup().control.eval(event.t));
    let Some(gauge) = gauge_parts(event, &info.decision, control) else {
        method_note();
        return;
    };
    title(if event.probabilities.is_some() {
        OUTCOME
    } else {
        TESTED
    });
    // In units of μ, on the plot's scale where it fits the gauge: the u·μmaj tick then lies
    // level with the event's marker. Probabilities keep the gauge's own height.
    let bar = match gauge.total {
        Some(total) if total > 0.0 => {
            let (bottom, top) = (screen_y(0.0), screen_y(total));
            if top >= bar.top() && bottom <= rect.bottom() - 14.0 && bottom - top >= 12.0 {
                Rect::from_x_y_ranges(bar.x_range(), top..=bottom)
            } else {
                bar
            }
        }
        _ => bar,
    };
    painter.rect_stroke(
        bar,
        2.0,
        Stroke::new(1.0, Color32::from_gray(150)),
        egui::StrokeKind::Outside,
    );
    // A replayed trace's event carries the μt and μmaj that the user's code read: the gauge
    // says so, since the plot's curve is the scene's.
    let mut gauge = gauge;
    // A method walked once per channel tests against that channel's μt: its name and colour.
    if let Some(channel) = event.channel.filter(|_| event.probabilities.is_none()) {
        let channel = usize::from(channel) % 3;
        let name = nullscope_core::CHANNEL_NAMES[channel];
        for (_, label, color) in &mut gauge.parts {
            if label.starts_with("real μt") {
                *label = label.replacen("real μt", &format!("real μt,{name}"), 1);
                *color = palette::channel(channel);
            }
        }
    }
    if model.animation.replay.is_some() {
        for (_, label, _) in &mut gauge.parts {
            *label = label.replace("real μt", "trace μt");
        }
        // Where the trace's μt passes its μmaj, the bar spans |μt| + |μn|, as for the scene.
        if gauge.span != GaugeSpan::Magnitudes {
            gauge.span = GaugeSpan::TraceMajorant;
        }
    }
    let y_of = |share: f64| bar.bottom() - share as f32 * bar.height();
    // The title, the bar and the marker's label are placed first; each part's label then takes
    // the nearest free place beside its part, or none.
    let mut labels = Labels::new(&painter, rect);
    labels.reserve(Rect::from_min_max(
        rect.left_top(),
        Pos2::new(rect.right(), bar.top() - 2.0),
    ));
    labels.reserve(bar.expand(1.0));
    // Under the bar, what it is: the range the drawn height falls in.
    // Where it fits, the sum the bar is made of, which defines μn where the strip is not shown.
    let footer_at = Pos2::new(bar.left() - 4.0, bar.bottom() + 2.0);
    let room = egui::Vec2::new(rect.right() - footer_at.x, rect.bottom() - footer_at.y);
    let words = gauge.span.words();
    let sums = gauge.span.sum().map_or_else(Vec::new, |sum| {
        vec![format!("{words} {sum}"), format!("{words}\n{sum}")]
    });
    let span = sums
        .into_iter()
        .find(|text| {
            let size = painter
                .layout_no_wrap(text.clone(), font.clone(), Color32::BLACK)
                .size();
            size.x <= room.x && size.y <= room.y
        })
        .unwrap_or(words);
    let footer = painter.text(
        footer_at,
        egui::Align2::LEFT_TOP,
        span,
        font.clone(),
        ui.visuals().weak_text_color(),
    );
    labels.reserve(footer);
    // The drawn number's name beside its tick, placed before the parts' labels, which make
    // way for it. Shown while the event is tested too: the caption gives its value and the plot
    // its height then, and a gauge without it read as missing it.
    // A long name (decomposition's μc + u·μmaj,r) in a smaller font where it does not fit.
    for size in [12.0, 10.0] {
        let placed = labels.paint(
            Pos2::new(bar.right() + 4.0, y_of(gauge.marker)),
            egui::Align2::LEFT_CENTER,
            gauge.marker_label.clone(),
            egui::FontId::proportional(size),
            Color32::BLACK,
        );
        if placed.is_some() {
            break;
        }
    }
    let mut below = 0.0;
    for (share, label, color) in &gauge.parts {
        let part = Rect::from_min_max(
            Pos2::new(bar.left(), y_of(below + share)),
            Pos2::new(bar.right(), y_of(below)),
        );
        painter.rect_filled(part, 0.0, color.gamma_multiply(0.55));
        if *share > 0.0 {
            // In a smaller font where the full size finds no free place beside its part.
            for size in [12.0, 10.0] {
                let placed = labels.paint(
                    Pos2::new(bar.right() + 4.0, part.center().y),
                    egui::Align2::LEFT_CENTER,
                    palette::display(label),
                    egui::FontId::proportional(size),
                    *color,
                );
                if placed.is_some() {
                    break;
                }
            }
        }
        below += share;
    }
    // The uniform number's height on the bar.
    let y = y_of(gauge.marker);
    painter.line_segment(
        [
            Pos2::new(bar.left() - 5.0, y),
            Pos2::new(bar.right() + 2.0, y),
        ],
        Stroke::new(2.5, Color32::BLACK),
    );
}
