#![forbid(unsafe_code)]
//! The bottom panel: the histogram of the accumulated free-path distances (weighted where the
//! method weights them) under the exact density `μt T`, and the escape mass beside `T(L)`.

use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotBounds};

use super::engine::HISTOGRAM_BINS;
use super::estimate_view::{self, EstimateLine};
use super::glossary::{Term, explained};
use super::model::Model;
use super::palette;
use nullscope_core::exact;
use nullscope_core::{CHANNEL_NAMES, Family};

/// A fixed plot of densities along the ray, `size` points, with its legend in `corner`.
fn density_plot(
    id: &str,
    size: [f32; 2],
    corner: egui_plot::Corner,
    x_label: &str,
) -> Plot<'static> {
    super::plot::still_plot(id.to_owned())
        .y_grid_spacer(super::plot::nice_grid_spacer())
        .y_axis_formatter(super::plot::axis_label)
        .x_grid_spacer(super::plot::nice_grid_spacer())
        .x_axis_formatter(super::plot::axis_label)
        .width(size[0])
        .height(size[1])
        .legend(
            Legend::default()
                .position(corner)
                .text_style(egui::TextStyle::Small),
        )
        .x_axis_label(x_label.to_owned())
        .y_axis_label("density")
}

/// The fixed bar plot of probabilities beside a density plot: escape mass or estimate against
/// the exact value.
fn probability_plot(size: [f32; 2]) -> Plot<'static> {
    super::plot::still_plot("escape")
        .width(size[0])
        .height(size[1])
        .show_x(false)
        .show_axes([false, true])
        .y_axis_label("probability")
}

/// The width kept for the y axis of the histogram and of the residual strip under it, in points.
const DENSITY_AXIS_WIDTH: f32 = 44.0;

/// Samples of the exact density.
const DENSITY_SAMPLES: usize = 300;

/// The histogram panel's own state: the exact curve, computed once per scene.
#[derive(Default)]
pub struct HistogramPanel {
    /// `(t, μt(t) T(t))` for the scene revision it was computed for.
    pub density: Option<(u64, Vec<[f64; 2]>)>,
    /// The exact mean density in each histogram bin, for the same revision as `density`.
    pub exact_bins: Vec<f64>,
    /// For a chromatic scene: each channel's exact density, for the revision it was computed for.
    pub channels: Option<(u64, [Vec<[f64; 2]>; 3])>,
    /// For a light method: the pdfs and the normalised integrand, for the revision they were
    /// computed for.
    pub pdfs: Option<(u64, LightCurves)>,
    /// Whether the drawn pdf is being drawn.
    pub drawing: bool,
}

/// The curves of the pdf panel, each normalised on `[0, L]`.
#[derive(Clone, Debug, Default)]
pub struct LightCurves {
    /// `T μs f / L_ss`.
    integrand: Vec<[f64; 2]>,
    /// `μt T / (1 − T(L))`.
    free_path: Vec<[f64; 2]>,
    /// The equiangular pdf.
    equiangular: Vec<[f64; 2]>,
    /// The drawn pdf, as steps.
    drawn: Vec<[f64; 2]>,
    /// The largest value of any curve.
    top: f64,
}

/// Cells of a drawn pdf made in the app.
const DRAWN_CELLS: usize = 16;

/// The curves of the pdf panel for the current scene.
fn light_curves(model: &Model) -> LightCurves {
    let setup = model.doc().setup();
    let medium = &setup.medium;
    let length = medium.length();
    let Some(light) = &setup.light() else {
        return LightCurves::default();
    };
    let total = model
        .doc()
        .derived()
        .reference
        .single_scattering
        .filter(|value| *value > 0.0)
        .unwrap_or(1.0);
    let escape = 1.0 - (-medium.total_optical_depth()).exp();
    let equiangular = light.equiangular(0.0, length);
    let ts: Vec<f64> = (0..=DENSITY_SAMPLES)
        .map(|i| length * i as f64 / DENSITY_SAMPLES as f64)
        .collect();
    let integrand: Vec<[f64; 2]> = ts
        .iter()
        .map(|&t| {
            [
                t,
                exact::single_scattering_density(medium, light, t) / total,
            ]
        })
        .collect();
    let free_path: Vec<[f64; 2]> = ts
        .iter()
        .map(|&t| [t, exact::density(medium, t) / escape.max(1e-300)])
        .collect();
    let equiangular: Vec<[f64; 2]> = ts.iter().map(|&t| [t, equiangular.pdf(t)]).collect();
    let mut drawn = Vec::new();
    for (pair, value) in light.drawn.edges().windows(2).zip(light.drawn.values()) {
        drawn.push([pair[0], *value]);
        drawn.push([pair[1], *value]);
    }
    let top = [&integrand, &free_path, &equiangular, &drawn]
        .iter()
        .flat_map(|curve| curve.iter().map(|point| point[1]))
        .filter(|value| value.is_finite())
        .fold(0.0, f64::max);
    LightCurves {
        integrand,
        free_path,
        equiangular,
        drawn,
        top,
    }
}

/// The panel for a light method: the distance pdfs over the integrand `T μs f`, all normalised
/// on `[0, L]`, with the drawn pdf drawn by dragging; and the running `L_ss` against the exact
/// value, with its variance and relative error per walk.
fn light_panel_ui(
    ui: &mut egui::Ui,
    model: &mut Model,
    cache: &mut Option<(u64, LightCurves)>,
    drawing: &mut bool,
) {
    let look = palette::Look::of(ui.ctx());
    let revision = model.doc().revision();
    if cache.as_ref().is_none_or(|(cached, _)| *cached != revision) {
        *cache = Some((revision, light_curves(model)));
    }
    let Some((_, curves)) = cache.as_ref() else {
        return;
    };
    let length = model.doc().setup().medium.length();
    let exact = model.doc().derived().reference.single_scattering;
    let total = model.engine.total();
    let walks = total.map_or(0, nullscope_core::Accumulator::walks);
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new("Distance pdfs toward the light").strong());
        ui.label(
            egui::RichText::new(
                "each normalised on [0, L]; drag in the plot to draw the drawn pdf",
            )
            .small(),
        );
    });
    let available = ui.available_size();
    let side_width = 250.0_f32.min(available.x * 0.35);
    let top = curves.top.max(1e-6) * 1.15;
    let mut drawn_at = None;
    ui.horizontal(|ui| {
        let response = density_plot(
            "pdfs",
            [
                (available.x - side_width - 12.0).max(100.0),
                available.y.max(60.0),
            ],
            egui_plot::Corner::LeftTop,
            "distance y along the ray",
        )
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                [-0.02 * length, -0.02 * top],
                [1.02 * length, top],
            ));
            plot_ui.line(
                Line::new(
                    "integrand T·μs·f (what L_ss sums)",
                    curves.integrand.clone(),
                )
                .color(palette::EXACT)
                .width(look.line(3.0)),
            );
            plot_ui.line(
                Line::new("free-path pdf μt·T", curves.free_path.clone())
                    .color(palette::SIGMA_T)
                    .width(look.line(2.0)),
            );
            plot_ui.line(
                Line::new(
                    "equiangular pdf, proportional to 1/d²",
                    curves.equiangular.clone(),
                )
                .color(palette::LIGHT)
                .width(look.line(2.0)),
            );
            plot_ui.line(
                Line::new("drawn pdf (drag to draw)", curves.drawn.clone())
                    .color(palette::SCATTERING)
                    .width(look.line(2.0))
                    .allow_band(false)
                    .style(egui_plot::LineStyle::dashed_dense()),
            );
            let pointer = plot_ui.pointer_coordinate();
            let down = plot_ui.response().is_pointer_button_down_on();
            if down && let Some(pointer) = pointer {
                drawn_at = Some(pointer);
            }
        });
        if response.response.hovered() {
            ui.set_cursor_icon(egui::CursorIcon::Crosshair);
        }
        ui.vertical(|ui| {
            ui.set_width(side_width);
            ui.label(egui::RichText::new("L_ss, the light scattered once").strong());
            match exact {
                Some(exact) => {
                    ui.label(format!("exact {exact:.6}"));
                }
                None => {
                    ui.label("no light in the scene");
                }
            }
            match total.filter(|_| walks > 1) {
                Some(total) => {
                    let estimate = &total.estimate;
                    let error = estimate.std_error();
                    let variance = nullscope_core::report::VarianceReport::new(
                        estimate,
                        exact.unwrap_or(f64::NAN),
                        None,
                    );
                    let sigmas = if exact.is_some() {
                        estimate_view::sigmas_shown(&variance)
                    } else {
                        0.0
                    };
                    let color = if sigmas > 4.0 {
                        palette::WARNING
                    } else {
                        ui.visuals().text_color()
                    };
                    ui.label(
                        egui::RichText::new(format!(
                            "estimate {:.6} ± {error:.2e} ({sigmas:.1}σ off)",
                            estimate.mean
                        ))
                        .color(color),
                    );
                    ui.label(format!("variance per walk {:.3e}", estimate.variance()));
                    estimate_view::variance_trust_ui(ui, &variance, true);
                    if let Some(exact) = exact.filter(|exact| *exact > 0.0) {
                        ui.label(format!(
                            "relative error per walk σ/L_ss = {:.3}",
                            estimate.variance().sqrt() / exact
                        ));
                    }
                    ui.label(format!("{walks} walks"));
                }
                None => {
                    ui.label("press \"Run many walks\" to estimate it");
                }
            }
            ui.add(
                egui::Label::new(
                    egui::RichText::new(
                        "The closer a pdf follows the integrand, the less the estimate varies. \
                         Drag the light (in the strip above the plot) toward the ray: the \
                         integrand sharpens, free paths rarely land under it and their relative \
                         error grows, while equiangular sampling follows it.",
                    )
                    .small(),
                )
                .wrap(),
            );
        });
    });
    // Drawing: the cell under the pointer takes the pointer's height.
    match drawn_at {
        Some(pointer) => {
            let mut file = model.doc().file().clone();
            if let Some(light) = &mut file.light {
                let cells = light.pdf.get_or_insert_with(|| {
                    // Start from what is drawn: the current pdf's values.
                    let drawn = &model
                        .doc()
                        .setup()
                        .light()
                        .as_ref()
                        .map(|l| l.drawn.clone());
                    match drawn {
                        Some(drawn) if drawn.values().len() > 1 => drawn.values().to_vec(),
                        _ => vec![1.0 / length; DRAWN_CELLS],
                    }
                });
                let count = cells.len();
                let cell =
                    ((pointer.x / length * count as f64).floor().max(0.0) as usize).min(count - 1);
                // The heights are in the normalised units shown; normalised again when read.
                let scale = cells.iter().sum::<f64>() / (count as f64 / length);
                cells[cell] = (pointer.y.max(0.0)) * scale;
                if cells.iter().all(|value| *value == 0.0) {
                    cells[cell] = 1e-6;
                }
            }
            if let Err(error) = model.edit_in_gesture(file, "drawn pdf") {
                model.notice = Some(super::model::Notice::error(error));
            }
            *drawing = true;
        }
        None if *drawing => {
            *drawing = false;
            model.end_gesture();
        }
        None => {}
    }
}

/// The residual strip under the histogram: each bin's histogram minus its exact mean density,
/// inside the band of ±2 standard errors of the bin. An unbiased method's residuals stay in the
/// band (about 95% of bins); a biased one's leave it where the bias is.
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
    let extent = residuals
        .iter()
        .map(|point| point[1].abs())
        .chain(band.iter().map(|sigma| 2.0 * sigma))
        .filter(|value| value.is_finite())
        .fold(1e-9, f64::max)
        * 1.15;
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
    let response = super::plot::still_plot("residual")
        .width(size[0])
        .height(size[1])
        .x_grid_spacer(super::plot::nice_grid_spacer())
        .x_axis_formatter(super::plot::axis_label)
        .y_grid_spacer(super::plot::nice_grid_spacer())
        .y_axis_formatter(super::plot::axis_label)
        .x_axis_label("distance t of the real collision")
        .y_axis_label("diff")
        // The same axis width as the histogram above, so that the t axes line up.
        .y_axis_min_width(DENSITY_AXIS_WIDTH)
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                [-0.02 * length, -extent],
                [1.02 * length, extent],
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

/// The panel for a chromatic scene: each channel's weighted histogram (as steps) over its exact
/// density `μt,λ T_λ`, and each channel's escape mass or estimate beside its `T_λ(L)`.
fn chromatic_ui(ui: &mut egui::Ui, model: &Model, cache: &mut Option<(u64, [Vec<[f64; 2]>; 3])>) {
    let look = palette::Look::of(ui.ctx());
    let revision = model.doc().revision();
    let setup = model.doc().setup();
    let length = setup.medium.length();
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
    let channels = total.and_then(|total| total.channels.as_deref());
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new("Free-path distances, per channel").strong());
        let note = match (info.family, walks) {
            (Family::Transmittance, _) => {
                "this method estimates T(L) per channel only: it samples no distances".to_owned()
            }
            (_, 0) => "press \"Run many walks\" to fill the histograms".to_owned(),
            _ => format!("{walks} walks, samples weighted per channel"),
        };
        ui.label(note);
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
        .channels
        .as_ref()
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
    let available = ui.available_size();
    let side_width = 230.0_f32.min(available.x * 0.35);
    ui.horizontal(|ui| {
        density_plot(
            "histogram",
            [
                (available.x - side_width - 12.0).max(100.0),
                available.y.max(60.0),
            ],
            egui_plot::Corner::RightTop,
            "distance t of the real collision",
        )
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                [-0.02 * length, 0.0_f64.min(-0.02 * top)],
                [1.02 * length, top],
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
                    plot_ui.line(
                        Line::new(format!("histogram, {name}"), steps)
                            .color(color.gamma_multiply(0.8))
                            .width(look.line(1.5))
                            .allow_band(false),
                    );
                }
                plot_ui.line(
                    Line::new(format!("exact μt·T, {name}"), curve.clone())
                        .color(color)
                        .width(look.line(2.5))
                        .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
        });
        let estimate_name = if free_path { "escaped" } else { "estimate" };
        probability_plot([side_width, available.y.max(60.0)]).show(ui, |plot_ui| {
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
                * 1.35;
            plot_ui.set_plot_bounds(PlotBounds::from_min_max([-0.6, 0.0], [5.6, bar_top]));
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
                            Line::new("", vec![[x, value - 2.0 * error], [x, value + 2.0 * error]])
                                .color(palette::EXACT)
                                .width(look.line(2.0)),
                        );
                    }
                }
                plot_ui.text(
                    egui_plot::Text::new(
                        "",
                        egui_plot::PlotPoint::new(x + 0.45, bar_top * 0.97),
                        CHANNEL_NAMES[channel],
                    )
                    .color(color)
                    .anchor(egui::Align2::CENTER_TOP),
                );
            }
            plot_ui.bar_chart(BarChart::new("", bars));
            plot_ui.text(
                egui_plot::Text::new(
                    "",
                    egui_plot::PlotPoint::new(2.5, bar_top * 0.86),
                    format!("left: {estimate_name}, right: exact T(L)"),
                )
                .color(palette::EXACT)
                .anchor(egui::Align2::CENTER_TOP),
            );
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
            pdfs,
            drawing,
        } = self;
        let look = palette::Look::of(ui.ctx());
        // The panel keeps the height it was given: its content is laid out a little short of it
        // (so that rounding never makes it grow) and the rest is claimed (so that it never
        // shrinks to its content either).
        ui.set_min_height(ui.available_height());
        if model.method.info().family == Family::Light {
            light_panel_ui(ui, model, pdfs, drawing);
            return;
        }
        let revision = model.doc().revision();
        let setup = model.doc().setup();
        if setup.is_chromatic() {
            chromatic_ui(ui, model, channels);
            return;
        }
        let medium = &setup.medium;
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
        let exact_transmittance = model.doc().derived().reference.transmittance;
        let info = model.method.info();
        let free_path = info.family == Family::FreePath;
        let total = model.engine.total();
        let walks = total.map_or(0, nullscope_core::Accumulator::walks);
        let exact_variance = model.analysis().expected.variance;

        ui.horizontal(|ui| {
            let title = if free_path {
                "Free-path distances"
            } else {
                "Running estimate of T(L)"
            };
            ui.label(egui::RichText::new(title).strong());
            let note = match (free_path, walks) {
                (false, 0) => "it estimates T(L) and samples no distances; press \"Run many \
                     walks\""
                    .to_owned(),
                (false, _) => format!("{walks} walks: the estimate against the walk count"),
                (_, 0) => "press \"Run many walks\" to fill the histogram".to_owned(),
                _ if info.weighted => format!(
                    "{walks} walks, each sample counted with its weight; under it, histogram − \
                     exact inside ±2σ of each bin (grey)"
                ),
                _ => format!(
                    "{walks} walks; under it, histogram − exact inside ±2σ of each bin (grey)"
                ),
            };
            ui.add(egui::Label::new(egui::RichText::new(note).small()).truncate());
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
                let residual_height = (height * 0.4).clamp(56.0, 110.0);
                density_plot(
                    "histogram",
                    [main_width, height - residual_height - 4.0],
                    egui_plot::Corner::RightTop,
                    "",
                )
                .show_axes([false, true])
                .y_axis_min_width(DENSITY_AXIS_WIDTH)
                .show(ui, |plot_ui| {
                    plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                        [-0.02 * length, 0.0_f64.min(-0.02 * top)],
                        [1.02 * length, top],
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
                        Line::new("exact density μt·T", curve)
                            .color(palette::EXACT)
                            .width(look.line(2.0)),
                    );
                });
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
                explained(
                    ui.label(egui::RichText::new("T(L), the transmittance").strong()),
                    Term::Transmittance,
                );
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
