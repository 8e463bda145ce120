#![forbid(unsafe_code)]
//! The bottom panel: the histogram of the accumulated free-path distances (weighted where the
//! method weights them) under the exact density `μt T`, and the escape mass beside `T(L)`; for a
//! light method, the light panel in its place (`light_panel.rs`).

use egui_plot::{Bar, BarChart, Line, PlotBounds};

use super::engine::HISTOGRAM_BINS;
use super::estimate_view::{self, EstimateLine};
use super::glossary::{Term, explained};
use super::light_panel::LightPanel;
use super::model::Model;
use super::palette;
use super::plot::{DENSITY_SAMPLES, Glyph, density_plot, legend_rows_ui, probability_plot};
use nullscope_core::Family;
use nullscope_core::exact;

/// The width kept for the y axis of the histogram and of the residual strip under it, in points.
const DENSITY_AXIS_WIDTH: f32 = 44.0;

/// The histogram panel's own state: the exact curve, computed once per scene.
#[derive(Default)]
pub struct HistogramPanel {
    /// `(t, μt(t) T(t))` for the scene revision it was computed for.
    pub density: Option<(u64, Vec<[f64; 2]>)>,
    /// The exact mean density in each histogram bin, for the same revision as `density`.
    pub exact_bins: Vec<f64>,
    /// For a chromatic scene: each channel's exact density, for the revision it was computed for.
    pub channels: Option<(u64, [Vec<[f64; 2]>; 3])>,
    /// The panel that takes this one's place for a light method.
    pub light: LightPanel,
}

/// The residual strip under the histogram: each bin's histogram minus its exact mean density,
/// inside the band of ±2 standard errors of the bin. An unbiased method's residuals stay in the
/// band (about 95% of bins); a biased one's leave it where the bias is.
/// The residual strip's scale: the extent of its axis, the 1–2–5 value its ticks and legend
/// name, and the widest ±2σ band.
fn residual_scale(histogram: Option<&(Vec<f64>, Vec<f64>)>, exact_bins: &[f64]) -> [f64; 3] {
    let Some((density, errors)) = histogram else {
        return [1e-9, 1e-9, 0.0];
    };
    let largest = density
        .iter()
        .zip(exact_bins)
        .map(|(measured, exact)| (measured - exact).abs())
        .filter(|value| value.is_finite())
        .fold(0.0, f64::max);
    let widest_band = errors
        .iter()
        .filter(|sigma| sigma.is_finite())
        .fold(0.0, |widest: f64, sigma| widest.max(2.0 * sigma));
    let extent = largest.max(widest_band).max(1e-9) * 1.15;
    [extent, nice_floor(extent / 1.15), widest_band]
}

fn residual_ui(
    ui: &mut egui::Ui,
    size: [f32; 2],
    length: f64,
    histogram: Option<&(Vec<f64>, Vec<f64>)>,
    exact_bins: &[f64],
) {
    let look = palette::Look::of(ui.ctx());
    let bins = exact_bins.len().max(1);
    let width = length / bins as f64;
    let (residuals, band): (Vec<[f64; 2]>, Vec<f64>) = match histogram {
        Some((density, errors)) => (
            density
                .iter()
                .zip(exact_bins)
                .enumerate()
                .flat_map(|(i, (measured, exact))| {
                    let r = measured - exact;
                    [[i as f64 * width, r], [(i + 1) as f64 * width, r]]
                })
                .collect(),
            errors.clone(),
        ),
        None => (Vec::new(), vec![0.0; bins]),
    };
    let [extent, mark, _] = residual_scale(histogram, exact_bins);
    let upper: Vec<[f64; 2]> = band
        .iter()
        .enumerate()
        .flat_map(|(i, sigma)| {
            [
                [i as f64 * width, 2.0 * sigma],
                [(i + 1) as f64 * width, 2.0 * sigma],
            ]
        })
        .collect();
    let lower: Vec<[f64; 2]> = upper.iter().map(|[t, y]| [*t, -y]).collect();
    // Three ticks, −m, 0 and m, where the strip has room for them (the legend names m).
    let response = super::plot::still_plot("residual")
        .width(size[0])
        .height(size[1])
        .x_grid_spacer(super::plot::nice_grid_spacer())
        .x_axis_formatter(super::plot::axis_label)
        .y_grid_spacer(move |_input| {
            [-mark, 0.0, mark]
                .into_iter()
                .map(|value| egui_plot::GridMark {
                    value,
                    step_size: mark,
                })
                .collect()
        })
        .y_axis_formatter(super::plot::axis_label)
        .x_axis_label("distance t where the walk collides (its free path)")
        .y_axis_label("diff")
        // The same axis width as the histogram above, so that the t axes line up.
        .y_axis_min_width(DENSITY_AXIS_WIDTH)
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                [-super::plot::T_MARGIN * length, -extent],
                [(1.0 + super::plot::T_MARGIN) * length, extent],
            ));

            plot_ui.line(
                Line::new("±2σ of each bin", upper)
                    .color(palette::EXACT.gamma_multiply(0.45))
                    .width(look.line(1.0))
                    .allow_band(false),
            );
            plot_ui.line(
                Line::new("±2σ of each bin", lower)
                    .color(palette::EXACT.gamma_multiply(0.45))
                    .width(look.line(1.0))
                    .allow_band(false),
            );
            plot_ui.hline(
                egui_plot::HLine::new("", 0.0)
                    .color(palette::EXACT)
                    .width(look.line(1.0)),
            );
            plot_ui.line(
                Line::new("histogram − exact", residuals)
                    .color(palette::HISTOGRAM)
                    .width(look.line(1.5))
                    .allow_band(false),
            );
        });
    response.response.on_hover_text(
        "Each bin's histogram minus the exact density there, inside the band of ±2 standard \
         errors of the bin: an unbiased method stays in the band (about 19 bins in 20), a biased \
         one leaves it where the bias is.",
    );
}

/// The largest 1–2–5 value at or below `value`.
fn nice_floor(value: f64) -> f64 {
    if !(value.is_finite() && value > 0.0) {
        return 1.0;
    }
    let power = 10f64.powf(value.log10().floor());
    let mantissa = value / power;
    let lead = if mantissa >= 5.0 {
        5.0
    } else if mantissa >= 2.0 {
        2.0
    } else {
        1.0
    };
    lead * power
}

/// The panel for a chromatic scene: each channel's weighted histogram (as steps) over its exact
/// density `μt,λ T_λ`, and each channel's escape mass or estimate beside its `T_λ(L)`.
fn chromatic_ui(ui: &mut egui::Ui, model: &Model, cache: &mut Option<(u64, [Vec<[f64; 2]>; 3])>) {
    let look = palette::Look::of(ui.ctx());
    let revision = model.doc().revision();
    let setup = model.doc().setup();
    let length = setup.length();
    if cache.as_ref().is_none_or(|(cached, _)| *cached != revision) {
        let media = setup.channel_media();
        let curve = |channel: usize| -> Vec<[f64; 2]> {
            (0..=DENSITY_SAMPLES)
                .map(|i| {
                    let t = length * i as f64 / DENSITY_SAMPLES as f64;
                    [t, exact::density(media[channel], t)]
                })
                .collect()
        };
        *cache = Some((revision, [curve(0), curve(1), curve(2)]));
    }
    let Some((_, curves)) = cache.as_ref() else {
        return;
    };
    let info = model.method.info();
    let free_path = info.family == Family::FreePath;
    let total = model.engine.total();
    let walks = total.map_or(0, nullscope_core::Accumulator::walks);
    let walks_text = super::estimate_view::grouped(walks);
    let channels = total.and_then(|total| total.channels.as_deref());
    ui.horizontal_wrapped(|ui| {
        ui.label(egui::RichText::new("Free-path distances, per channel").strong());
        let note = match (info.family, walks) {
            (Family::Transmittance, _) => {
                "this method estimates T(L) per channel only: it samples no distances".to_owned()
            }
            (_, 0) => "press \"Run many walks\" to fill the histograms".to_owned(),
            _ => format!("{walks_text} walks, samples weighted per channel"),
        };
        ui.add(egui::Label::new(egui::RichText::new(note).small()).wrap());
    });
    let densities: Option<[Vec<f64>; 3]> = channels
        .filter(|_| free_path && walks > 0)
        .map(|channels| std::array::from_fn(|channel| channels.histograms[channel].density()));
    let top = curves
        .iter()
        .flatten()
        .map(|point| point[1])
        .chain(densities.iter().flatten().flatten().copied())
        .fold(0.0, f64::max)
        .max(1e-6)
        * 1.2;
    let exact: [f64; 3] = model
        .doc()
        .derived()
        .references
        .channels()
        .map_or([0.0; 3], |references| {
            std::array::from_fn(|channel| references[channel].transmittance)
        });
    let estimates: Option<[(f64, f64); 3]> = channels.filter(|_| walks > 0).map(|channels| {
        std::array::from_fn(|channel| {
            if free_path {
                (channels.histograms[channel].escape_mass(), 0.0)
            } else {
                let welford = &channels.estimate[channel];
                (welford.mean, welford.std_error())
            }
        })
    });
    let mut entries = Vec::new();
    for (channel, name) in super::plot::CHANNEL_WORDS.iter().enumerate() {
        let color = palette::channel(channel);
        if densities.is_some() {
            entries.push((
                format!("histogram, {name}"),
                color.gamma_multiply(0.3),
                Glyph::Band,
                None,
            ));
        }
        entries.push((format!("exact μt·T, {name}"), color, Glyph::Dashed, None));
    }
    legend_rows_ui(ui, entries);
    let available = ui.available_size();
    let side_width = 230.0_f32.min(available.x * 0.35);
    let plot_height = available.y.max(60.0);
    let mut plot = density_plot(
        "histogram",
        [(available.x - side_width - 12.0).max(100.0), plot_height],
        "distance t where the walk collides (its free path)",
    );
    // A short plot's axis still has values: 0 and one round tick (the 0 dropped where the two
    // would overlap), where egui_plot's own spacing leaves it none.
    if plot_height < 110.0 {
        plot = plot
            .y_grid_spacer(super::plot::zero_and_round(top / 1.2))
            .y_axis_formatter(super::plot::round_tick_label);
    }
    ui.horizontal(|ui| {
        plot.show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                // Room under 0 for its tick's label, which the frame would cut.
                [-super::plot::T_MARGIN * length, 0.0_f64.min(-0.08 * top)],
                [(1.0 + super::plot::T_MARGIN) * length, top],
            ));
            for (channel, curve) in curves.iter().enumerate() {
                let name = super::plot::CHANNEL_WORDS[channel];
                let color = palette::channel(channel);
                if let Some(densities) = &densities {
                    let bins = &densities[channel];
                    let width = length / bins.len().max(1) as f64;
                    let steps: Vec<[f64; 2]> = bins
                        .iter()
                        .enumerate()
                        .flat_map(|(i, value)| {
                            [[i as f64 * width, *value], [(i + 1) as f64 * width, *value]]
                        })
                        .collect();
                    // Steps in a solid line beside the exact one's dashes, barely filled: three
                    // fills on top of each other blended into one grey mass.
                    plot_ui.line(
                        Line::new(format!("histogram, {name}"), steps)
                            .color(color)
                            .fill(0.0)
                            .fill_alpha(0.05)
                            .width(look.line(2.0)),
                    );
                }
                plot_ui.line(
                    Line::new(format!("exact μt·T, {name}"), curve.clone())
                        .color(color)
                        .width(look.line(2.5))
                        .style(crate::app::palette::dashed()),
                );
            }
        });
        let estimate_name = if free_path { "escaped" } else { "estimate" };
        // What the bars are, above them: inside the plot it ran past a small one.
        ui.vertical(|ui| {
            ui.set_width(side_width);
            ui.add(
                egui::Label::new(
                    egui::RichText::new(if estimates.is_some() {
                        format!("left: {estimate_name}, right: exact T(L)")
                    } else {
                        format!(
                            "exact T(L) per channel; once walks run, {} stands beside each",
                            if free_path {
                                "the escaped fraction"
                            } else {
                                "the estimate"
                            }
                        )
                    })
                    .small()
                    .color(palette::EXACT),
                )
                .wrap(),
            );
            // What the panel has left, and no more: a plot taller than that is cut at its foot.
            let bars_height = ui.available_height().max(30.0);
            let bar_top = exact
                .iter()
                .copied()
                .chain(
                    estimates
                        .iter()
                        .flatten()
                        .map(|(value, error)| value + error),
                )
                .fold(0.05, f64::max)
                * 1.6;
            // Two labelled ticks, a round value near the tallest bar and its half: egui_plot's
            // own spacing gives a short plot only its 0, which the frame cuts.
            probability_plot([side_width, bars_height])
                // Its 0 too where the plot is tall enough for it to clear the frame.
                .y_grid_spacer(if bars_height < 36.0 {
                    Box::new(super::plot::one_tick(bar_top / 1.6))
                        as Box<dyn Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark>>
                } else {
                    Box::new(super::plot::zero_and_round(bar_top / 1.6))
                })
                .y_axis_formatter(super::plot::round_tick_label)
                // Its name, short enough for a short plot: what the bars are.
                .y_axis_label(if bars_height < 36.0 { "" } else { "T(L)" })
                .show(ui, |plot_ui| {
                    // Below 0 by at least 12 points, so that the 0 tick's label is not cut by
                    // the frame.
                    let below = f64::from((12.0 / (bars_height - 12.0).max(1.0)).max(0.12));
                    plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                        [-0.6, -below * bar_top],
                        [5.6, bar_top],
                    ));
                    let mut bars = Vec::new();
                    for channel in 0..3 {
                        let x = 2.0 * channel as f64;
                        let color = palette::channel(channel);
                        bars.push(
                            Bar::new(x + 0.9, exact[channel])
                                .width(0.8)
                                .fill(color.gamma_multiply(0.35))
                                .name(format!(
                                    "exact T(L), {}",
                                    super::plot::CHANNEL_WORDS[channel]
                                )),
                        );
                        if let Some(estimates) = &estimates {
                            let (value, error) = estimates[channel];
                            bars.push(
                                Bar::new(x, value)
                                    .width(0.8)
                                    .fill(color.gamma_multiply(0.8))
                                    .name(estimate_name),
                            );
                            if error > 0.0 {
                                plot_ui.line(
                                    Line::new(
                                        "",
                                        vec![[x, value - 2.0 * error], [x, value + 2.0 * error]],
                                    )
                                    .color(palette::EXACT)
                                    .width(look.line(2.0)),
                                );
                            }
                        }
                        plot_ui.text(
                            egui_plot::Text::new(
                                "",
                                egui_plot::PlotPoint::new(x + 0.45, bar_top * 0.97),
                                // Room above the tallest bar (a 1.6 headroom) for the name.
                                super::plot::CHANNEL_WORDS[channel],
                            )
                            .color(color)
                            .anchor(egui::Align2::CENTER_TOP),
                        );
                    }
                    plot_ui.bar_chart(BarChart::new("", bars));
                });
        });
    });
}

impl HistogramPanel {
    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {
            density,
            exact_bins,
            channels,
            light,
        } = self;
        let look = palette::Look::of(ui.ctx());
        // The panel keeps the height it was given: its content is laid out a little short of it
        // (so that rounding never makes it grow) and the rest is claimed (so that it never
        // shrinks to its content either).
        ui.set_min_height(ui.available_height());
        // Clear of the panel's top edge, which is its handle: a heading there reads as struck.
        ui.add_space(4.0);
        if model.method.info().family == Family::Light {
            light.ui(ui, model);
            return;
        }
        let revision = model.doc().revision();
        let setup = model.doc().setup();
        let Some(medium) = setup.media().grey() else {
            chromatic_ui(ui, model, channels);
            return;
        };
        let length = medium.length();
        if density
            .as_ref()
            .is_none_or(|(cached, _)| *cached != revision)
        {
            let curve = (0..=DENSITY_SAMPLES)
                .map(|i| {
                    let t = length * i as f64 / DENSITY_SAMPLES as f64;
                    [t, exact::density(medium, t)]
                })
                .collect();
            *density = Some((revision, curve));
            *exact_bins = exact::bin_densities(medium, HISTOGRAM_BINS);
        }
        let curve = density
            .as_ref()
            .map(|(_, curve)| curve.clone())
            .unwrap_or_default();
        let exact_transmittance = model.doc().derived().exact_transmittance();
        let info = model.method.info();
        let free_path = info.family == Family::FreePath;
        let total = model.engine.total();
        let walks = total.map_or(0, nullscope_core::Accumulator::walks);
        let walks_text = super::estimate_view::grouped(walks);
        let exact_variance = model.analysis().expected.variance;

        // A short panel (a classroom's 720 rows with a lesson beside) has no room for the strip
        // of differences under the histogram: the histogram takes it all and keeps its own t
        // axis.
        let with_residual = ui.available_height() >= 180.0;
        ui.horizontal_wrapped(|ui| {
            let title = if free_path {
                "Free-path distances"
            } else {
                "Running estimate of the transmittance T(L)"
            };
            ui.label(egui::RichText::new(title).strong());
            let note = match (free_path, walks) {
                (false, 0) => {
                    "it estimates T(L) and samples no distances; press \"Run\u{a0}many\u{a0}walks\""
                        .to_owned()
                }
                (false, _) => format!("{walks_text} walks: the estimate against the walk count"),
                (_, 0) if !with_residual => {
                    "press \"Run many walks\" to fill the histogram".to_owned()
                }
                (_, 0) => "press \"Run many walks\" to fill the histogram; under it, diff is \
                     histogram − exact"
                    .to_owned(),
                _ if !with_residual && info.weighted => {
                    format!("{walks_text} walks, each sample counted with its weight")
                }
                _ if !with_residual => format!("{walks_text} walks"),
                _ if info.weighted => format!(
                    "{walks_text} walks, each sample counted with its weight; under it, histogram − \
                     exact inside ±2σ of each bin (grey)"
                ),
                _ => format!(
                    "{walks_text} walks; under it, histogram − exact inside ±2σ of each bin (grey)"
                ),
            };
            ui.add(egui::Label::new(egui::RichText::new(note).small()).wrap());
        });

        let histogram = total
            .filter(|total| free_path && total.walks() > 0)
            .map(|total| {
                (
                    total.histogram.density(),
                    total.histogram.density_std_error(),
                )
            });
        // Beside the plot: T(L) against its estimate, the escape mass of a free-path method or
        // the running estimate of a transmittance estimator, each with its standard error.
        let estimate = total.filter(|total| total.walks() > 1).map(|total| {
            let error = total.estimate.std_error();
            if free_path {
                (total.histogram.escape_mass(), error)
            } else {
                (total.estimate.mean, error)
            }
        });
        // The core's judgement of the run: σ off in both units, and whether the sample
        // variance can be trusted.
        let variance = total.filter(|total| total.walks() > 1).map(|total| {
            nullscope_core::report::VarianceReport::new(
                &total.estimate,
                exact_transmittance,
                exact_variance,
            )
        });
        let line = EstimateLine {
            name: "T(L)",
            exact: exact_transmittance,
            estimate,
            estimate_name: if free_path { "escaped" } else { "estimate" },
            variance: variance.as_ref(),
            converges_to: model
                .analysis()
                .prepared
                .as_ref()
                .and_then(|prepared| prepared.converges_to()),
        };
        let per_walk_sigma = variance.as_ref().map(|variance| variance.estimate.sqrt());
        let exact_sigma = exact_variance.map(f64::sqrt);
        let top = curve
            .iter()
            .map(|point| point[1])
            .chain(histogram.iter().flat_map(|(bins, _)| bins.iter().copied()))
            .fold(0.0, f64::max)
            .max(1e-6)
            * 1.2;
        let available = ui.available_size();
        let side_width = 270.0_f32.min(available.x * 0.36);
        let main_width = (available.x - side_width - 12.0).max(100.0);
        // A little short of the room: a panel whose content fills it exactly grows by a frame's
        // rounding every frame.
        let height = (available.y - 6.0).max(80.0);
        let history = model.engine.history();
        ui.horizontal(|ui| {
            ui.vertical(|ui| {
                ui.set_width(main_width);
                if !free_path {
                    estimate_view::convergence_ui(
                        ui,
                        "convergence",
                        [main_width, height],
                        history,
                        exact_transmittance,
                        exact_sigma.or(per_walk_sigma),
                        "T(L)",
                    );
                    return;
                }
                let legend_top = ui.cursor().top();

                // What is drawn, and only that: before any walk, the exact density alone.
                let mut entries = vec![(
                    "exact density μt(t)·T(t), T(t) the transmittance to t".to_owned(),
                    palette::EXACT,
                    Glyph::Line,
                    None,
                )];
                if histogram.is_some() {
                    entries.insert(
                        0,
                        (
                            "histogram of the samples".to_owned(),
                            palette::HISTOGRAM,
                            Glyph::Bar,
                            None,
                        ),
                    );
                }
                if histogram.is_some() && with_residual {
                    let [extent, mark, widest_band] =
                        residual_scale(histogram.as_ref(), exact_bins);
                    entries.push((
                        format!(
                            "below: histogram − exact (its axis ±{})",
                            nullscope_core::describe::number(mark)
                        ),
                        palette::HISTOGRAM,
                        Glyph::Line,
                        None,
                    ));
                    entries.push((
                        if widest_band < extent / 25.0 {
                            format!(
                                "±2σ of each bin (at most ±{}: too thin to see at this scale)",
                                nullscope_core::describe::number(widest_band)
                            )
                        } else {
                            "±2σ of each bin".to_owned()
                        },
                        palette::EXACT.gamma_multiply(0.45),
                        Glyph::Line,
                        None,
                    ));
                }
                legend_rows_ui(ui, entries);
                let height = (height - (ui.cursor().top() - legend_top)).max(80.0);
                let residual_height = if with_residual {
                    (height * 0.4).clamp(70.0, 110.0)
                } else {
                    0.0
                };
                let histogram_height = height - residual_height - 4.0;
                density_plot(
                    "histogram",
                    [main_width, histogram_height],
                    if with_residual {
                        ""
                    } else {
                        "distance t where the walk collides (its free path)"
                    },
                )
                // A short plot has no room for its rotated title: the legend above names it.
                .y_axis_label(if histogram_height < 70.0 {
                    ""
                } else {
                    "density"
                })
                .show_axes([!with_residual, true])
                .y_axis_min_width(DENSITY_AXIS_WIDTH)
                .show(ui, |plot_ui| {
                    plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                        // Room under 0 for its tick's label, which the frame would cut.
                        [-super::plot::T_MARGIN * length, 0.0_f64.min(-0.08 * top)],
                        [(1.0 + super::plot::T_MARGIN) * length, top],
                    ));
                    if let Some((bins, _)) = &histogram {
                        let width = length / bins.len().max(1) as f64;
                        let bars = bins
                            .iter()
                            .enumerate()
                            .map(|(i, value)| {
                                Bar::new((i as f64 + 0.5) * width, *value).width(width)
                            })
                            .collect();
                        plot_ui.bar_chart(
                            BarChart::new("histogram of the samples", bars)
                                .color(palette::HISTOGRAM),
                        );
                    }
                    plot_ui.line(
                        Line::new(
                            "exact density μt(t)·T(t), T(t) the transmittance to t",
                            curve,
                        )
                        .color(palette::EXACT)
                        .width(look.line(2.0)),
                    );
                });
                if !with_residual {
                    return;
                }
                residual_ui(
                    ui,
                    [main_width, residual_height],
                    length,
                    histogram.as_ref(),
                    exact_bins,
                );
            });
            ui.vertical(|ui| {
                ui.set_width(side_width);
                // A short panel leaves out the heading: the line under it names T(L) too.
                if ui.available_height() >= 170.0 {
                    explained(
                        ui.label(egui::RichText::new("T(L), the transmittance").strong()),
                        Term::Transmittance,
                    );
                }
                estimate_view::estimate_line_ui(ui, &line, 66.0);
                estimate_view::estimate_figures_ui(ui, &line, walks);
                let left = ui.available_height();
                if free_path && left > 60.0 {
                    estimate_view::convergence_ui(
                        ui,
                        "convergence",
                        [side_width, left],
                        history,
                        exact_transmittance,
                        exact_sigma.or(per_walk_sigma),
                        "T(L)",
                    );
                }
            });
        });
    }
}
