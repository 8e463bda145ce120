#![forbid(unsafe_code)]
//! The plot axes: grid steps from the 1–2–5 series and tick labels with the decimals they need.

/// Grid steps from the 1–2–5 series, about four labelled steps over the axis, so that a short
/// plot of a tall profile still has numbers on its axis (egui_plot's default steps are powers of
/// ten only).
pub(crate) fn nice_grid_spacer() -> impl Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    egui_plot::uniform_grid_spacer(|input| {
        let range = (input.bounds.1 - input.bounds.0).abs();
        let points_per_unit = 8.0 / input.base_step_size.max(f64::MIN_POSITIVE);
        // On a short axis, fewer and larger steps, at least 30 points apart (so that their labels
        // show in full), while a larger one still fits in the range.
        let mut large = nice_step(range / 4.0).max(input.base_step_size);
        while large * points_per_unit < 30.0 && nice_step(large * 1.5) < range {
            large = nice_step(large * 1.5);
        }
        // egui_plot fades a tick's label where its ticks stand 20 to 30 points apart: a half step
        // that close is left out (its label would be a faint grey), so that every label shown
        // is in full. `base_step_size` spans egui_plot's least grid spacing, 8 points.
        let middle = if large / 2.0 * points_per_unit >= 30.0 {
            large / 2.0
        } else {
            large / 10.0
        };
        [large / 10.0, middle, large]
    })
}

/// A tick label with as many decimals as its step needs (`0.5` has one, `0.25` two), which
/// egui_plot's default, made for powers of ten, gets wrong on the 1–2–5 steps.
pub(crate) fn axis_label(
    mark: egui_plot::GridMark,
    _range: &std::ops::RangeInclusive<f64>,
) -> String {
    format!(
        "{:.*}",
        step_decimals(mark.step_size.abs()) as usize,
        mark.value
    )
}

/// The decimals that a grid step of `step` needs (at most 9).
fn step_decimals(step: f64) -> i32 {
    (0..=9)
        .find(|&decimals| {
            let scaled = step * 10f64.powi(decimals);
            (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(9)
}

/// [`axis_label`], in powers of ten where fixed decimals would run to more than three (`2e-4`,
/// not `0.0002`): a strip's axis keeps the width of the plot's above it, so that their t axes
/// line up.
pub(crate) fn compact_axis_label(
    mark: egui_plot::GridMark,
    range: &std::ops::RangeInclusive<f64>,
) -> String {
    let step = mark.step_size.abs();
    let decimals = step_decimals(step);
    let value = (mark.value / step).round() * step;
    if decimals <= 3 || !value.is_finite() {
        return axis_label(mark, range);
    }
    if value == 0.0 {
        return "0".to_owned();
    }
    let exponent = value.abs().log10().floor() as i32;
    let mantissa_decimals = (decimals + exponent).max(0) as usize;
    format!("{value:.mantissa_decimals$e}")
}

/// The member of the 1–2–5 series nearest above `raw` (1 for a zero or non-finite `raw`).
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let power = 10f64.powf(raw.log10().floor());
    let mantissa = raw / power;
    let lead = if mantissa <= 1.0 {
        1.0
    } else if mantissa <= 2.0 {
        2.0
    } else if mantissa <= 5.0 {
        5.0
    } else {
        10.0
    };
    lead * power
}

/// A plot that the pointer does not move: no drag, zoom, scroll, boxed zoom or double-click
/// reset, since every plot of the app sets its own bounds (and some are drawn on by dragging).
pub(crate) fn still_plot(id: impl egui::AsIdSalt) -> egui_plot::Plot<'static> {
    egui_plot::Plot::new(id)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        // No crosshair under a resting pointer: on a projected screen it reads as two stray
        // grid lines; and no coordinates or dot on the nearest curve's point either, which a
        // pointer left over a plot draws as a marker no legend explains.
        .show_crosshair(false)
        .show_x(false)
        .show_y(false)
}

/// A fixed plot of densities along the ray, `size` points. Its legend is a row of its own
/// ([`super::legend_rows_ui`]), off the data.
pub(crate) fn density_plot(id: &str, size: [f32; 2], x_label: &str) -> egui_plot::Plot<'static> {
    still_plot(id.to_owned())
        .y_grid_spacer(nice_grid_spacer())
        .y_axis_formatter(axis_label)
        .x_grid_spacer(nice_grid_spacer())
        .x_axis_formatter(axis_label)
        .width(size[0])
        .height(size[1])
        .x_axis_label(x_label.to_owned())
        .y_axis_label("density")
}

/// One labelled tick, a round value at or under `largest`, for an axis too short for two labels
/// apart; as [`zero_and_round`], its label needs a formatter of its value.
pub(crate) fn one_tick(largest: f64) -> impl Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    round_ticks(largest, &[1.0])
}

/// Two labelled ticks for a short axis up to `largest`: 0 and a round value at or under it (one
/// significant digit), the 0 left out where the two would overlap. egui_plot's own spacing gives
/// a short plot only its 0, or none, and an axis with no values reads as a shape alone. Its
/// labels need a formatter of their value (the step it gives is the axis's size, not the ticks'
/// spacing).
pub(crate) fn zero_and_round(
    largest: f64,
) -> impl Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    round_ticks(largest, &[0.0, 1.0])
}

/// The label of a tick of [`one_tick`] or [`zero_and_round`]: its value in its few digits (`0.4`,
/// `0.25`, `2e-4`), which a label formatted by the grid's step gets wrong there.
pub(crate) fn round_tick_label(
    mark: egui_plot::GridMark,
    _range: &std::ops::RangeInclusive<f64>,
) -> String {
    short_number(mark.value)
}

/// `value` in its few digits, up to six decimals: `0.4`, `3.5`, `2e-4`.
pub(crate) fn short_number(value: f64) -> String {
    if value != 0.0 && value.abs() < 1e-3 {
        return format!("{value:e}");
    }
    let fixed = format!("{value:.6}");
    fixed.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// Ticks at `shares` of a round value at or under `largest` (one significant digit).
fn round_ticks(
    largest: f64,
    shares: &'static [f64],
) -> impl Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let round = if largest > 0.0 && largest.is_finite() {
        let magnitude = 10f64.powf(largest.log10().floor());
        (largest / magnitude).floor() * magnitude
    } else {
        1.0
    };
    move |input| {
        // From the largest down, each tick at least 16 points from the one kept above it: two
        // labels closer than that overlap on a short axis.
        let points_per_unit = 8.0 / input.base_step_size.max(f64::MIN_POSITIVE);
        let mut kept: Vec<f64> = Vec::new();
        for share in shares.iter().rev() {
            let value = share * round;
            if kept
                .last()
                .is_none_or(|above| (above - value) * points_per_unit >= 16.0)
            {
                kept.push(value);
            }
        }
        kept.reverse();
        kept.into_iter()
            // A step as large as the axis: egui_plot hides the labels of a grid whose step is
            // small on screen, and a short axis makes every step small.
            .map(|value| egui_plot::GridMark {
                value,
                step_size: 1.35 * largest,
            })
            .collect()
    }
}

/// The fixed bar plot of probabilities beside a density plot: escape mass or estimate against
/// the exact value.
pub(crate) fn probability_plot(size: [f32; 2]) -> egui_plot::Plot<'static> {
    still_plot("escape")
        .width(size[0])
        .height(size[1])
        .show_x(false)
        .show_axes([false, true])
        .y_axis_label("probability")
}

/// The margin on either side of `[0, L]` of every plot along t, as a share of `L`: room for the
/// ring around an event at 0 or at L (13 points on a plot some 500 points wide).
pub(crate) const T_MARGIN: f64 = 0.03;

/// Samples of an exact density along the ray, in the histogram and the light panel.
pub(crate) const DENSITY_SAMPLES: usize = 300;

/// The width of the y axis of the main plot and of the strips under it, in points: the same on
/// each, so that their t axes line up (a collision and the weight it changes stand one above the
/// other). Wide enough for the rotated title and ticks such as `0.05`.
pub(crate) const T_AXIS_ALIGNED_WIDTH: f32 = 62.0;

#[cfg(test)]
mod tests {
    use super::compact_axis_label;
    use egui_plot::GridMark;

    fn label(value: f64, step_size: f64) -> String {
        compact_axis_label(GridMark { value, step_size }, &(0.0..=1.0))
    }

    #[test]
    fn small_ticks_read_in_powers_of_ten_and_the_rest_in_decimals() {
        assert_eq!(label(2e-4, 1e-4), "2e-4");
        assert_eq!(label(2.5e-4, 5e-5), "2.5e-4");
        // Float noise in the grid's value does not reach the label.
        assert_eq!(label(3.0000000000000004e-4, 1e-4), "3e-4");
        assert_eq!(label(0.0, 1e-4), "0");
        assert_eq!(label(0.5, 0.5), "0.5");
        assert_eq!(label(0.002, 0.001), "0.002");
        assert_eq!(label(10.0, 5.0), "10");
    }

    #[test]
    fn round_ticks_read_in_their_few_digits() {
        let round = |value: f64| {
            super::round_tick_label(
                GridMark {
                    value,
                    step_size: 1.0,
                },
                &(0.0..=1.0),
            )
        };
        assert_eq!(round(0.4), "0.4");
        assert_eq!(round(0.25), "0.25");
        assert_eq!(round(3.0), "3");
        assert_eq!(round(20.0), "20");
        assert_eq!(round(2e-4), "2e-4");
        // The ticks of an axis up to 0.87: 0 and 0.8, both where they stand apart, and 0.8
        // alone on an axis too short for two labels.
        let ticks = |base_step_size: f64| -> Vec<f64> {
            super::zero_and_round(0.87)(egui_plot::GridInput {
                bounds: (0.0, 1.0),
                base_step_size,
            })
            .iter()
            .map(|mark| mark.value)
            .collect()
        };
        assert_eq!(ticks(0.01), [0.0, 0.8]);
        assert_eq!(ticks(1.0), [0.8]);
    }
}
