#![forbid(unsafe_code)]
//! The panel of a light method, in the histogram's place: the distance pdfs over the integrand
//! `T μs f`, all normalised on `[0, L]`, with the drawn pdf drawn by dragging; and the running
//! `L_ss` against the exact value, with its variance and relative error per walk.

use egui_plot::{Line, PlotBounds};

use super::estimate_view::{self};
use super::model::Model;
use super::palette;
use super::plot::{DENSITY_SAMPLES, Glyph, density_plot, legend_rows_ui};
use nullscope_core::{Method, exact};

/// The light panel's own state: its curves, computed once per scene, and the drawing gesture.
#[derive(Default)]
pub struct LightPanel {
    /// The pdfs and the normalised integrand, for the revision they were computed for.
    pub pdfs: Option<(u64, LightCurves)>,
    /// Whether the drawn pdf is being drawn.
    pub drawing: bool,
}

impl LightPanel {
    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self { pdfs, drawing } = self;
        light_panel_ui(ui, model, pdfs, drawing);
    }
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
    /// The exact variances per walk of free-path and equiangular sampling.
    variances: Option<exact::LightVariances>,
}

/// Cells of a drawn pdf made in the app.
const DRAWN_CELLS: usize = 16;

/// The curves of the pdf panel for the current scene.
fn light_curves(model: &Model) -> LightCurves {
    let setup = model.doc().setup();
    // The light methods need a grey medium (their check says so on a chromatic scene).
    let (Some(medium), Some(light)) = (setup.media().grey(), setup.light()) else {
        return LightCurves::default();
    };
    let length = medium.length();
    let total = model
        .doc()
        .derived()
        .reference()
        .and_then(|reference| reference.single_scattering)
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
        variances: exact::light_variances(setup),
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
    let length = model.doc().setup().length();
    let exact = model
        .doc()
        .derived()
        .reference()
        .and_then(|reference| reference.single_scattering);
    ui.horizontal_wrapped(|ui| {
        ui.label(egui::RichText::new("Distance pdfs toward the light").strong());
        ui.label(
            egui::RichText::new(
                "each normalised on [0, L]; drag in the plot to draw the drawn pdf",
            )
            .small(),
        );
    });
    // A compact screen names the curves in one row; the side column says what the symbols
    // are.
    let names: [&str; 4] = if model.compact {
        [
            "integrand T·μs·f (what L_ss sums)",
            "free-path pdf μt·T",
            "equiangular pdf, proportional to 1/r², r the distance to the light",
            "drawn pdf (drag to draw)",
        ]
    } else {
        [
            "integrand T·μs·f (what L_ss sums; μs scattering, f = I/(4πr²) the light arriving)",
            "free-path pdf μt(t)·T(t)",
            "equiangular pdf, proportional to 1/r² (r: distance to the light)",
            "drawn pdf (drag to draw)",
        ]
    };
    let colors = [
        palette::EXACT,
        palette::SIGMA_T,
        palette::LIGHT,
        palette::SCATTERING,
    ];
    let glyphs = [Glyph::Line, Glyph::Line, Glyph::Line, Glyph::Dashed];
    legend_rows_ui(
        ui,
        (0..4)
            .map(|k| (names[k].to_owned(), colors[k], glyphs[k], None))
            .collect(),
    );
    // Room for the top tick's label, which the plot draws half above its frame.
    ui.add_space(6.0);
    let available = ui.available_size();
    let side_width = 330.0_f32.min(available.x * 0.38);
    let top = curves.top.max(1e-6) * 1.15;
    let mut drawn_at = None;
    ui.horizontal(|ui| {
        let response = density_plot(
            "pdfs",
            [
                (available.x - side_width - 12.0).max(100.0),
                available.y.max(20.0),
            ],
            // A short plot keeps its frame and a shorter axis title; only one too short for
            // both leaves the title out.
            if available.y < 60.0 {
                ""
            } else if available.y < 90.0 {
                "distance t"
            } else {
                "distance t along the ray"
            },
        )
        // A short plot's axis still has values: 0 and one round tick, as the histogram's.
        .y_grid_spacer(if available.y < 110.0 {
            Box::new(super::plot::zero_and_round(top / 1.15))
                as Box<dyn Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark>>
        } else {
            Box::new(super::plot::nice_grid_spacer())
        })
        .y_axis_formatter(if available.y < 110.0 {
            super::plot::round_tick_label
        } else {
            super::plot::axis_label
        })
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds(PlotBounds::from_min_max(
                // Room under 0 for its tick's label, which the frame would cut.
                [-super::plot::T_MARGIN * length, -0.08 * top],
                [(1.0 + super::plot::T_MARGIN) * length, top],
            ));
            plot_ui.line(
                Line::new(
                    "integrand T·μs·f (what L_ss sums; μs scattering, f = I/(4πr²) the light arriving)",
                    curves.integrand.clone(),
                )
                .color(palette::EXACT)
                .width(look.line(3.0)),
            );
            plot_ui.line(
                Line::new("free-path pdf μt(t)·T(t)", curves.free_path.clone())
                    .color(palette::SIGMA_T)
                    .width(look.line(2.0)),
            );
            plot_ui.line(
                Line::new(
                    "equiangular pdf, proportional to 1/r² (r: distance to the light)",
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
                    .style(crate::app::palette::dashed()),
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
            if available.y < 60.0 {
                // No room for a row of figures and the note under it: say where they are.
                ui.label(
                    egui::RichText::new("figures: the status bar; more in a taller window")
                        .small()
                        .weak(),
                );
                return;
            }
            // The figures scroll where the panel is shorter than they are.
            crate::app::scroll_note::scroll_with_note_ui(
                ui,
                egui::ScrollArea::vertical().id_salt("single scattering figures"),
                available.y,
                |ui| figures_ui(ui, model, curves, exact),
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

/// The figures beside the pdfs: `L_ss` exact and estimated, then the variance per walk, this
/// run's against the exact ones of the free-path baseline and of equiangular sampling (from the
/// scene alone, whichever method runs), then what to try. Each on a wrapped line of its own.
fn figures_ui(ui: &mut egui::Ui, model: &Model, curves: &LightCurves, exact: Option<f64>) {
    let line = |ui: &mut egui::Ui, text: egui::RichText| {
        ui.add(egui::Label::new(text).wrap());
    };
    // A compact screen gives the figures a few lines: the status bar names L_ss, and the
    // relative error (which the lesson's task reads) comes first.
    if !model.compact {
        ui.label(egui::RichText::new("L_ss, the light scattered once").strong());
    }
    let Some(exact) = exact else {
        ui.label("no light in the scene");
        return;
    };
    let total = model.engine.total();
    let walks = total.map_or(0, nullscope_core::Accumulator::walks);
    match total.filter(|_| walks > 1) {
        Some(total) => {
            let estimate = &total.estimate;
            let error = estimate.std_error();
            let variance = nullscope_core::report::VarianceReport::new(estimate, exact, None);
            let sigmas = estimate_view::sigmas_shown(&variance);
            let color = if sigmas > 4.0 {
                palette::WARNING
            } else {
                ui.visuals().text_color()
            };
            let relative = estimate.variance().sqrt() / exact.max(f64::MIN_POSITIVE);
            if model.compact {
                line(
                    ui,
                    egui::RichText::new(format!(
                        "relative error per walk s/L_ss = {relative:.3} (s: one walk's standard \
                         deviation)"
                    ))
                    .strong(),
                );
                line(
                    ui,
                    egui::RichText::new(format!(
                        "L_ss {:.6} ± {error:.1e} (exact {exact:.6}, {sigmas:.1}σ\u{a0}off)",
                        estimate.mean
                    ))
                    .color(color),
                );
            } else {
                line(
                    ui,
                    egui::RichText::new(format!(
                        "{:.6} ± {error:.1e} after {walks} walks (exact {exact:.6}, {sigmas:.1}σ \
                         off)",
                        estimate.mean
                    ))
                    .color(color),
                );
                line(
                    ui,
                    egui::RichText::new(format!(
                        "variance per walk {:.3e}; relative error per walk s/L_ss = {relative:.3} \
                         (s: one walk's standard deviation)",
                        estimate.variance(),
                    )),
                );
            }
            estimate_view::variance_trust_ui(ui, &variance, true);
        }
        None => line(
            ui,
            egui::RichText::new(format!(
                "exact {exact:.6}; press \"Run many walks\" to estimate it"
            )),
        ),
    }
    if model.compact {
        line(
            ui,
            egui::RichText::new(
                "T·μs·f is what L_ss sums: μs is the scattering coefficient, and f = I/(4πr²) the \
                 light arriving from the point light, of intensity I, at distance r.",
            )
            .small(),
        );
    }
    if let Some(variances) = &curves.variances {
        exact_variances_ui(ui, variances, model.method);
    }
    line(
        ui,
        egui::RichText::new(
            "The closer a pdf follows the integrand, the less the estimate varies. Drag the light \
             (in the strip above the plot) toward the ray: the integrand sharpens, free paths \
             rarely land under it and their variance grows, while equiangular sampling follows \
             it.",
        )
        .small(),
    );
}

/// The exact variances per walk of the free-path baseline and of equiangular sampling, with their
/// ratio: what the pdf toward the light buys on this scene, whichever method runs.
fn exact_variances_ui(ui: &mut egui::Ui, variances: &exact::LightVariances, method: Method) {
    let mark = |this: Method| if method == this { " (this method)" } else { "" };
    let mut text = format!(
        "exact variance per walk: free path (light-delta) {:.3e}{}; equiangular {:.3e}{}",
        variances.free_path,
        mark(Method::LightDelta),
        variances.equiangular,
        mark(Method::Equiangular),
    );
    if variances.equiangular > 0.0 {
        text.push_str(&format!(
            "; free path / equiangular = {:.2} (equiangular with T(y) known: {:.3e})",
            variances.free_path / variances.equiangular,
            variances.equiangular_known_t
        ));
    }
    ui.add(egui::Label::new(text).wrap()).on_hover_text(
        "From the scene alone, by quadrature (docs/theory.md §7.2.1): free-path sampling \
         (light-delta) against equiangular sampling with T by ratio tracking (equiangular), \
         whichever method runs.",
    );
}
