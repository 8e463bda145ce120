#![forbid(unsafe_code)]
//! The estimate against the exact answer, readable at any magnitude: a number line centred on
//! the exact value with the estimate and its ±2σ bar on it (never two slivers on a 0–1 axis), and
//! the running estimate against the walk count on a log axis, inside the ±2σ/√N band that an
//! unbiased estimator stays in.

use egui::{Color32, Pos2, Stroke, Vec2};
use egui_plot::{HLine, Line, PlotBounds, Polygon};

use nullscope_core::report::VarianceReport;

use super::engine::ConvergencePoint;
use super::glossary::{Term, explain_rect, explained};
use super::palette;
use super::plot::{Glyph, legend_rows_ui};

/// What the number line shows.
pub struct EstimateLine<'a> {
    /// The quantity's name, `T(L)` or `L_ss`.
    pub name: &'a str,
    /// The exact value.
    pub exact: f64,
    /// The running estimate and its standard error, once walks have run.
    pub estimate: Option<(f64, f64)>,
    /// The name of the estimate: "escaped" for a free-path method, "estimate" otherwise.
    pub estimate_name: &'a str,
    /// The core's judgement of the run (how many σ off, in which σ, and whether the sample
    /// variance can be trusted), once walks have run.
    pub variance: Option<&'a VarianceReport>,
    /// The value a biased method's estimate converges to (ray marching's), marked on the line
    /// from the start: its bias is known before any walk.
    pub converges_to: Option<f64>,
}

/// A count of walks with its digits in groups of three, `130 723 376`: a projected screen's
/// long numbers read at a glance (the groups kept together by no-break spaces).
pub fn grouped(count: u64) -> String {
    let digits = count.to_string();
    let mut text = String::with_capacity(digits.len() + digits.len() / 3 * 2);
    for (index, digit) in digits.chars().enumerate() {
        if index > 0 && (digits.len() - index).is_multiple_of(3) {
            text.push('\u{a0}');
        }
        text.push(digit);
    }
    text
}

/// `value` with the decimals that `scale` needs to show two significant digits of it.
pub fn with_decimals(value: f64, scale: f64) -> String {
    if !(scale.is_finite() && scale > 0.0) {
        return nullscope_core::describe::number(value);
    }
    if scale < 1e-6 || value.abs() >= 1e6 {
        return format!("{value:.3e}");
    }
    let decimals = (1.0 - scale.log10().floor()).clamp(2.0, 9.0) as usize;
    format!("{value:.decimals$}")
}

/// How many standard errors `estimate` is from `exact` (0 when the error is 0).
pub fn sigmas_off(estimate: f64, error: f64, exact: f64) -> f64 {
    if error > 0.0 {
        (estimate - exact).abs() / error
    } else {
        0.0
    }
}

/// The number line, `height` points high: the exact value in the middle, the estimate as a dot
/// with its ±2σ bar, and the span chosen so that both show, whatever their magnitude.
pub fn estimate_line_ui(ui: &mut egui::Ui, line: &EstimateLine<'_>, height: f32) {
    let (rect, _) = ui.allocate_exact_size(
        Vec2::new(ui.available_width(), height),
        egui::Sense::hover(),
    );
    let painter = ui.painter_at(rect);
    let text_color = ui.visuals().text_color();
    let font = egui::FontId::proportional(12.0);
    let exact = line.exact;
    // The half-span: room for the estimate and for ±3σ, and never zero.
    let mut half: f64 = 0.05 * exact.abs().max(1e-300);
    if let Some((estimate, error)) = line.estimate {
        half = (3.0 * error).max(1.15 * (estimate - exact).abs() + 2.0 * error);
        if half <= 0.0 {
            half = 1e-3 * exact.abs().max(1e-300);
        }
    }
    // A biased method's limit lies on the line: at its end before any walk.
    if let Some(limit) = line.converges_to {
        half = half.max((limit - exact).abs());
    }
    // Never below a billionth of the value: a spread under the value's last bits (an estimator of
    // zero variance) would make the ends equal and every position on the axis 0/0.
    half = half.max(1e-9 * exact.abs()).max(1e-300);
    let (lo, hi) = (exact - half, exact + half);
    // Three rows: the exact value's name, the axis with its ends, the estimate's name.
    let axis_y = rect.top() + 30.0;
    let left = rect.left() + 8.0;
    let right = rect.right() - 8.0;
    let x_of =
        |value: f64| left + ((value - lo) / (hi - lo)).clamp(0.0, 1.0) as f32 * (right - left);
    painter.line_segment(
        [Pos2::new(left, axis_y), Pos2::new(right, axis_y)],
        Stroke::new(1.0, Color32::from_gray(120)),
    );
    // A biased method's limit: a red tick, named above the axis beside it (toward the exact
    // value) where that clears the exact value's tick, else in place of its end's label.
    let exact_x = x_of(exact);
    // Never rounder than about three significant digits, however wide the line (a biased limit
    // widens it).
    let exact_text = format!(
        "exact {} = {}",
        line.name,
        with_decimals(exact, half.min(0.01 * exact.abs()))
    );
    let exact_size = painter
        .layout_no_wrap(exact_text.clone(), font.clone(), text_color)
        .size();
    let exact_label = egui::Rect::from_center_size(
        Pos2::new(exact_x, rect.top() + 1.0 + 0.5 * exact_size.y),
        exact_size,
    );
    let limit_label = line.converges_to.map(|limit| {
        let x = x_of(limit);
        let high = limit > exact;
        let galley = painter.layout_no_wrap(
            format!("biased limit {}", with_decimals(limit, half)),
            egui::FontId::proportional(11.0),
            palette::WARNING,
        );
        let size = galley.size();
        let left = if high { x - 5.0 - size.x } else { x + 5.0 };
        let above = egui::Rect::from_min_size(Pos2::new(left, axis_y - 3.0 - size.y), size);
        let clears = above.left() > rect.left()
            && above.right() < rect.right()
            && !above
                .expand2(Vec2::new(4.0, 0.0))
                .x_range()
                .contains(exact_x)
            && !above.expand(1.0).intersects(exact_label);
        // Else under the axis, in its end's place: before walks the limit is the end itself,
        // so that end's value is the limit's.
        let at = if clears {
            above
        } else {
            let left = if high { x - size.x } else { x };
            egui::Rect::from_min_size(Pos2::new(left, axis_y + 5.0), size)
        };
        (x, high, clears, at, galley)
    });
    // Ends of the span, labelled (but where the limit's label took an end's place).
    for (value, align, high) in [
        (lo, egui::Align2::LEFT_TOP, false),
        (hi, egui::Align2::RIGHT_TOP, true),
    ] {
        let x = x_of(value);
        painter.line_segment(
            [Pos2::new(x, axis_y - 3.0), Pos2::new(x, axis_y + 3.0)],
            Stroke::new(1.0, Color32::from_gray(120)),
        );
        let taken = limit_label
            .as_ref()
            .is_some_and(|(_, limit_high, clears, _, _)| !clears && *limit_high == high);
        if !taken {
            painter.text(
                Pos2::new(x, axis_y + 5.0),
                align,
                with_decimals(value, half),
                egui::FontId::proportional(11.0),
                Color32::from_gray(90),
            );
        }
    }
    if let Some((x, _, _, at, galley)) = limit_label {
        painter.line_segment(
            [Pos2::new(x, axis_y - 8.0), Pos2::new(x, axis_y + 8.0)],
            Stroke::new(2.0, palette::WARNING),
        );
        painter.galley(at.min, galley, palette::WARNING);
    }
    // The exact value: a black tick across the axis, named above it.
    painter.line_segment(
        [
            Pos2::new(exact_x, axis_y - 12.0),
            Pos2::new(exact_x, axis_y + 12.0),
        ],
        Stroke::new(2.5, palette::EXACT),
    );
    painter.text(
        Pos2::new(exact_x, rect.top() + 1.0),
        egui::Align2::CENTER_TOP,
        exact_text,
        font.clone(),
        text_color,
    );
    let Some((estimate, error)) = line.estimate else {
        // Under the exact value where the line has room, else moved in from the edge (or
        // shortened): never cut at the line's ends.
        let gray = Color32::from_gray(90);
        let galley = ["no walks yet: press \"Run many walks\"", "no walks yet"]
            .into_iter()
            .map(|text| painter.layout_no_wrap(text.to_owned(), font.clone(), gray))
            .find(|galley| galley.size().x <= rect.width() - 4.0);
        if let Some(galley) = galley {
            let half_width = 0.5 * galley.size().x;
            let x = exact_x.clamp(
                rect.left() + 2.0 + half_width,
                (rect.right() - 2.0 - half_width).max(rect.left() + 2.0 + half_width),
            );
            painter.galley(Pos2::new(x - half_width, axis_y + 20.0), galley, gray);
        }
        return;
    };
    let off = line
        .variance
        .map_or_else(|| sigmas_off(estimate, error, exact), sigmas_shown);
    let color = if off > 4.0 {
        palette::WARNING
    } else {
        palette::ESCAPE
    };
    let x = x_of(estimate);
    let bar = (x_of(estimate - 2.0 * error), x_of(estimate + 2.0 * error));
    painter.line_segment(
        [Pos2::new(bar.0, axis_y), Pos2::new(bar.1, axis_y)],
        Stroke::new(4.0, color.gamma_multiply(0.6)),
    );
    for end in [bar.0, bar.1] {
        painter.line_segment(
            [Pos2::new(end, axis_y - 5.0), Pos2::new(end, axis_y + 5.0)],
            Stroke::new(1.5, color),
        );
    }
    painter.circle_filled(Pos2::new(x, axis_y), 5.0, color);
    painter.text(
        Pos2::new(
            x.clamp(rect.left() + 80.0, rect.right() - 80.0),
            axis_y + 20.0,
        ),
        egui::Align2::CENTER_TOP,
        format!(
            "{} {} (bar ± 2σ)",
            line.estimate_name,
            with_decimals(estimate, half)
        ),
        font,
        color,
    );
}

/// The figures under the number line: the estimate ± σ, how many σ off (in the exact σ where
/// the variance has a closed form), the standard deviation of one walk against its closed form,
/// and whether the sample variance can be trusted, from the core's judgement in `line.variance`.
/// In a short panel, the lines that fit, in this order (the figures under it are dropped, not
/// cut).
pub fn estimate_figures_ui(ui: &mut egui::Ui, line: &EstimateLine<'_>, walks: u64) {
    let Some((estimate, error)) = line.estimate else {
        return;
    };
    // Room for a row, within what the panel shows too (its clip can end above the column's
    // room).
    let room = |ui: &egui::Ui| {
        ui.available_height() >= FIGURE_ROW
            && ui.cursor().top() + FIGURE_ROW <= ui.clip_rect().bottom()
    };
    if !room(ui) {
        return;
    }
    let variance = line.variance;
    let off = variance.map_or_else(|| sigmas_off(estimate, error, line.exact), sigmas_shown);
    let color = if off > 4.0 {
        palette::WARNING
    } else {
        ui.visuals().text_color()
    };
    let term = if line.estimate_name == "escaped" {
        Term::Escape
    } else {
        Term::Transmittance
    };
    explained(
        ui.label(
            egui::RichText::new(format!(
                "{} {} ± {}",
                line.estimate_name,
                with_decimals(estimate, error),
                with_decimals(error, error)
            ))
            .color(color),
        ),
        term,
    );
    if !room(ui) {
        return;
    }
    explained(
        ui.add(
            egui::Label::new(
                egui::RichText::new(if (2.0..=4.0).contains(&off) {
                    // Past the bar, and not yet a sign of bias: say how often that happens.
                    format!(
                        "{off:.1}σ\u{a0}off, {walks} walks (an unbiased run lands past 2σ about 1 \
                         time in 20)"
                    )
                } else {
                    format!("{off:.1}σ\u{a0}off, {walks} walks")
                })
                .color(color),
            )
            .wrap(),
        ),
        Term::Sigma,
    );
    let Some(variance) = variance else {
        return;
    };
    // Whether the variance can be trusted before the variance itself: a short panel keeps that.
    if !room(ui) {
        return;
    }
    variance_trust_ui(ui, variance, true);
    if !room(ui) {
        return;
    }
    let sigma = variance.estimate.sqrt();
    // The variance per walk, the figure the lessons and the comparison name, with its square
    // root s (the spread of one walk) that the line above uses.
    let number = nullscope_core::describe::number;
    let text = match variance.exact {
        Some(exact) => format!(
            "variance per walk s² {} (closed form {}), s {}",
            number(variance.estimate),
            number(exact),
            with_decimals(sigma, sigma)
        ),
        None => format!(
            "variance per walk s² {}, s {}",
            number(variance.estimate),
            with_decimals(sigma, sigma)
        ),
    };
    explained(ui.label(egui::RichText::new(text).small()), Term::Sigma);
}

/// The height of a row of figures, in points, with its spacing.
const FIGURE_ROW: f32 = 20.0;

/// How many σ the estimate is off, as the app shows it: in the exact σ where the variance has a
/// closed form (a heavy tail cannot shrink it), else in the sample's.
pub fn sigmas_shown(variance: &VarianceReport) -> f64 {
    variance
        .sigmas_off_exact
        .unwrap_or(variance.sigmas_off)
        .abs()
}

/// One line on the sample variance: "variance unreliable" in the warning colour, with the
/// core's reason on hover, or (when `show_trusted`) a quiet "variance trusted" with its VOV.
pub fn variance_trust_ui(ui: &mut egui::Ui, variance: &VarianceReport, show_trusted: bool) {
    if variance.reliable && !show_trusted {
        return;
    }
    let text = match &variance.reason {
        Some(_) => egui::RichText::new("variance unreliable").color(palette::WARNING),
        None => egui::RichText::new(format!(
            "variance trusted (VOV, the variance of its variance, {:.1e})",
            variance.variance_of_variance
        ))
        .small()
        .color(ui.visuals().weak_text_color()),
    };
    let response = explained(ui.label(text), Term::VarianceTrust);
    if let Some(reason) = &variance.reason {
        response.on_hover_text(palette::display(reason));
    }
}

/// Walk counts on a log axis: `1`, `10`, `100`, `1k` … at whole powers of ten.
fn walks_label(mark: egui_plot::GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    if mark.value.round() < 0.0 {
        return String::new();
    }
    power_of_ten_label(mark.value)
}

/// A whole power of ten on a log axis as the app writes it: `1`, `10`, `100`, `1k` … `1G`, else
/// `1e-3`; empty between the powers.
pub(crate) fn power_of_ten_label(value: f64) -> String {
    let power = value.round();
    if (value - power).abs() > 1e-6 {
        return String::new();
    }
    match power as i32 {
        0 => "1".into(),
        1 => "10".into(),
        2 => "100".into(),
        3 => "1k".into(),
        4 => "10k".into(),
        5 => "100k".into(),
        6 => "1M".into(),
        7 => "10M".into(),
        8 => "100M".into(),
        9 => "1G".into(),
        power => format!("1e{power}"),
    }
}

/// The running estimate against the walks (log axis), with the exact value and the band
/// `exact ± 2σ₁/√N` that an unbiased estimator's running mean stays inside about 95% of the
/// time; `sigma_one` is one walk's standard deviation (the closed form where there is one).
pub fn convergence_ui(
    ui: &mut egui::Ui,
    id: &str,
    size: [f32; 2],
    history: &[ConvergencePoint],
    exact: f64,
    sigma_one: Option<f64>,
    name: &str,
) {
    if history.is_empty() {
        ui.allocate_ui(Vec2::new(size[0], size[1]), |ui| {
            ui.set_min_size(Vec2::new(size[0], size[1]));
            // In full where the room holds it, else shorter: never cut at the foot.
            let texts = [
                format!(
                    "Once walks accumulate, the running estimate of {name} against the walk count \
                     shows here, beside the band exact ± 2σ, in which an unbiased \
                     estimator stays about 95 % of the time (σ = s/√N, the standard error of N walks; s: \
                     the standard deviation of one walk)."
                ),
                format!(
                    "Once walks accumulate, the running estimate of {name} against the walk count \
                     shows here, with the band exact ± 2σ."
                ),
                format!("The running estimate of {name} shows here once walks run."),
            ];
            let fits = |text: &String| {
                egui::WidgetText::from(egui::RichText::new(text.as_str()).small())
                    .into_galley(
                        ui,
                        Some(egui::TextWrapMode::Wrap),
                        size[0],
                        egui::TextStyle::Small,
                    )
                    .size()
                    .y
                    <= size[1]
            };
            if let Some(text) = texts.iter().find(|text| fits(text)) {
                ui.label(egui::RichText::new(text.as_str()).small());
            }
        });
        return;
    }
    let first = history
        .first()
        .map_or(1.0, |point| point.walks.max(1) as f64)
        .log10();
    let last = history
        .last()
        .map_or(3.0, |point| point.walks.max(10) as f64)
        .log10()
        .max(first + 1.0);
    let running: Vec<[f64; 2]> = history
        .iter()
        .map(|point| [(point.walks.max(1) as f64).log10(), point.mean])
        .collect();
    let band = |sign: f64| -> Vec<[f64; 2]> {
        let sigma = sigma_one.unwrap_or(0.0);
        (0..=64)
            .map(|k| {
                let x = first + (last - first) * f64::from(k) / 64.0;
                [x, exact + sign * 2.0 * sigma / 10f64.powf(x).sqrt()]
            })
            .collect()
    };
    let (upper, lower) = (band(1.0), band(-1.0));
    // The view: the running estimate after the first few points, and the band there.
    let settled = history.len() / 8;
    let spread =
        history[settled.min(history.len().saturating_sub(1))..]
            .iter()
            .map(|point| (point.mean - exact).abs())
            .chain(sigma_one.map(|sigma| {
                2.5 * sigma / 10f64.powf(first.max(0.0) + 0.5 * (last - first)).sqrt()
            }))
            .fold(1e-12 * exact.abs().max(1e-300), f64::max)
            * 1.2;
    let legend_top = ui.cursor().top();
    let mut entries = vec![
        (
            "running estimate".to_owned(),
            palette::ESCAPE,
            Glyph::Line,
            None,
        ),
        (format!("exact {name}"), palette::EXACT, Glyph::Line, None),
    ];
    if sigma_one.is_some() {
        entries.push((
            "exact ± 2σ, σ = s/√N, s of one walk, N walks (about 95 %)".to_owned(),
            palette::EXACT.gamma_multiply(0.3),
            Glyph::Band,
            Some(Term::Sigma),
        ));
    }
    legend_rows_ui(ui, entries);
    let height = (size[1] - (ui.cursor().top() - legend_top)).max(60.0);
    let response = super::plot::still_plot(id.to_owned())
        .width(size[0])
        .height(height)
        .x_grid_spacer(egui_plot::log_grid_spacer(10))
        .x_axis_formatter(walks_label)
        // Three ticks, near the bounds and at the exact value, each labelled: egui_plot's own
        // spacing gives a short plot none, and a running estimate with no values on its axis
        // reads as a shape alone.
        .y_grid_spacer(move |input| {
            // The exact value's tick only where it stands clear of the other two.
            let points_per_unit = 8.0 / input.base_step_size.max(f64::MIN_POSITIVE);
            let middle = 0.7 * spread * points_per_unit >= 18.0;
            [-0.7, 0.0, 0.7]
                .into_iter()
                .filter(|&side| side != 0.0 || middle)
                .map(|side| egui_plot::GridMark {
                    value: exact + side * spread,
                    step_size: 2.0 * spread,
                })
                .collect()
        })
        .y_axis_formatter(move |mark, _| with_decimals(mark.value, 0.7 * spread))
        // Room for a tick such as 0.003350 beside the axis's name.
        .y_axis_min_width(64.0)
        .x_axis_label("walks N (log scale)")
        // The legend names the axis too: on a short plot its ticks need the room.
        .y_axis_label(if height < 140.0 {
            String::new()
        } else {
            name.to_owned()
        })
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                [first - 0.05, exact - spread],
                [last + 0.05, exact + spread],
            ));
            if sigma_one.is_some() {
                // One convex quad per step (a polygon's fill is only right when it is convex),
                // then the band's two edges.
                for (up, down) in upper.windows(2).zip(lower.windows(2)) {
                    plot_ui.polygon(
                        Polygon::new("exact ± 2σ", vec![up[0], up[1], down[1], down[0]])
                            .fill_color(palette::EXACT.gamma_multiply(0.08))
                            .stroke(Stroke::new(0.0, palette::EXACT.gamma_multiply(0.08))),
                    );
                }
                for edge in [upper, lower] {
                    plot_ui.line(
                        Line::new("exact ± 2σ", edge)
                            .color(palette::EXACT.gamma_multiply(0.3))
                            .width(1.0)
                            .allow_band(false),
                    );
                }
            }
            plot_ui.hline(
                HLine::new(format!("exact {name}"), exact)
                    .color(palette::EXACT)
                    .width(1.5),
            );
            plot_ui.line(
                Line::new("running estimate", running)
                    .color(palette::ESCAPE)
                    .width(2.0),
            );
        });
    explain_rect(ui, response.response.rect, "convergence plot", Term::Sigma);
}

#[cfg(test)]
mod tests {
    use super::grouped;

    #[test]
    fn walk_counts_are_grouped_by_three_digits() {
        assert_eq!(grouped(0), "0");
        assert_eq!(grouped(999), "999");
        assert_eq!(grouped(1000), "1\u{a0}000");
        assert_eq!(grouped(130_723_376), "130\u{a0}723\u{a0}376");
    }
}
