#![forbid(unsafe_code)]
//! The status bar: walks, walks per second, frame time, `T(L)` against the exact value, cost
//! against the expected, the majorant's efficiency, and the core's warnings.

use nullscope_core::report::VarianceReport;

use super::estimate_view::{sigmas_off, sigmas_shown, variance_trust_ui};
use super::glossary::{Term, explained};
use super::model::{FrameClock, Model};
use super::palette::{self, MAJ};
use super::plot::CHANNEL_WORDS;

/// The status bar's own state (none: it only reads the model).
#[derive(Default)]
pub struct StatusBar {}

impl StatusBar {
    /// Draws the bar.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut Model) {
        let Self {} = self;
        let analysis = model.analysis();
        let total = model.engine.total();
        let walks = total.map_or(0, nullscope_core::Accumulator::walks);
        let (ui_ms, _) = FrameClock::mean_max(&model.frame.ui_ms);
        let (cpu_ms, _) = FrameClock::mean_max(&model.frame.cpu_ms);
        ui.horizontal_wrapped(|ui| {
            // Each item whole: one that does not fit starts the next row, rather than breaking
            // a figure from its error bar.
            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
            if model.accumulate && model.accumulation_held {
                ui.label(
                    egui::RichText::new("run-many waits while the comparison or the sweep runs")
                        .color(ui.visuals().weak_text_color()),
                );
                ui.separator();
            }
            // The walks run many (not the animated one); a compact row says it in fewer words.
            ui.label(if model.compact {
                format!("run-many walks {}", super::estimate_view::grouped(walks))
            } else {
                format!("walks accumulated {}", super::estimate_view::grouped(walks))
            })
            .on_hover_text(
                "the walks that \"Run many walks\" accumulated, apart from the one animated",
            );
            ui.separator();
            let full_rate = rate_text(
                model.engine.walks_per_second(),
                model.engine.workers(),
                model.engine.is_threaded(),
                model.engine.walks_per_second_per_core(),
            );
            // A compact row gives the total and the workers; the per-core figure on hover.
            let rate = if model.compact && model.engine.workers() > 1 {
                ui.label(rate_text(
                    model.engine.walks_per_second(),
                    model.engine.workers(),
                    model.engine.is_threaded(),
                    0.0,
                ))
                .on_hover_text(full_rate)
            } else {
                ui.label(full_rate)
            };
            explained(rate, Term::WalkRate);
            ui.separator();
            // The frame's CPU time where the backend gives it, else the layout's alone; while
            // walks accumulate, the share of it they took.
            let frame_ms = if model.frame.cpu_ms.is_empty() {
                ui_ms
            } else {
                cpu_ms
            };
            // A compact row keeps to one line: the share is in the frame's hover text.
            let text = if model.accumulate && !model.compact {
                let share = accumulation_share(model.engine.pump_ms(), frame_ms);
                format!("frame {frame_ms:.1} ms ({share} of it on walks)")
            } else {
                format!("frame {frame_ms:.1} ms")
            };
            let frame = ui.label(text);
            explained(frame, Term::Frame);
            ui.separator();
            // A compact screen gives the estimate its own row, under this one, so that neither
            // row wraps.
            if !model.compact {
                estimate_ui(ui, model);
                ui.separator();
            }
            let lookups = total.map(nullscope_core::Accumulator::lookups_per_walk);
            let text = match (lookups, analysis.expected.lookups) {
                // Analytic sampling inverts τ in closed form: it reads no μt at points.
                (_, Some(0.0)) => {
                    "lookups of μt per walk: none (the free path is inverted in closed form)"
                        .to_owned()
                }
                (Some(measured), Some(expected)) if walks > 0 => {
                    format!("lookups of μt per walk {measured:.3} (expected {expected:.3})")
                }
                (Some(measured), None) if walks > 0 => {
                    format!("lookups of μt per walk {measured:.3}")
                }
                (_, Some(expected)) => format!("lookups of μt per walk expected {expected:.3}"),
                _ => "lookups of μt per walk: measured once walks run".to_owned(),
            };
            explained(ui.label(text), Term::Lookup);
            // A compact screen: the last load's or export's outcome after it, where it fits whole
            // (its words are in the toolbar's name and the notice's hover otherwise).
            if model.compact {
                if let Some(notice) = &model.notice {
                    let color = if notice.error {
                        palette::WARNING
                    } else {
                        ui.visuals().weak_text_color()
                    };
                    let text = palette::display(&notice.text);
                    if fits_whole(ui, &text) {
                        ui.separator();
                        ui.label(egui::RichText::new(text).color(color));
                    }
                }
                return;
            }
            // The majorant panel gives it too; a method that walks no majorant has no use for it.
            if !model.method.info().uses_majorant {
                return;
            }
            // Only where the row has room for it: a second row would move the plot.
            let text = format!(
                "tightness ∫μt/∫{MAJ} = {:.3}",
                model.doc().setup().diagnostics().efficiency
            );
            if !fits_whole(ui, &text) {
                return;
            }
            ui.separator();
            explained(ui.label(text), Term::Efficiency);
        });
        let mut warnings: Vec<String> = match &analysis.check {
            Ok(warnings) => warnings.clone(),
            Err(error) => vec![format!("cannot run: {error}")],
        };
        if let Some(total) = total
            && total.capped > 0
        {
            warnings.push(format!(
                "{} walk(s) hit the cap of {} tentative collisions: the estimate is biased",
                total.capped,
                model.doc().options().cap
            ));
        }
        if let Some(replay) = &model.animation.replay
            && replay.contradictions > 0
        {
            warnings.push(format!(
                "the replayed trace breaks this scene at {} event(s) in {} walk(s) (a red cross on each, as its walk plays)",
                replay.contradictions, replay.contradicted_walks
            ));
        }
        // One row, always: the layout above must not move while the user drags.
        // A method that stays unbiased where the majorant does not bound (weighted tracking,
        // ratio tracking) gets a note in the text's colour: the red of a warning said it was wrong.
        // That is the core's one warning then, by its own diagnostics; any other makes it serious.
        let info = model.method.info();
        let unbiased_without_bound = info.uses_majorant
            && !info.needs_bound
            && !model.doc().setup().diagnostics().bound.bounding;
        let serious = !(warnings.len() == 1 && analysis.check.is_ok() && unbiased_without_bound);
        let word = if serious { "warning" } else { "note" };
        let text = match warnings.as_slice() {
            [] => "no warnings".to_owned(),
            [only] => format!("{word}: {only}"),
            [first, rest @ ..] => format!("{word}: {first} (and {} more: hover)", rest.len()),
        };
        let color = if warnings.is_empty() {
            ui.visuals().weak_text_color()
        } else if serious {
            palette::WARNING
        } else {
            ui.visuals().text_color()
        };
        if model.compact {
            // The estimate, then the warnings whole: on its row where they fit, else on a row of
            // their own, wrapped.
            let text = palette::display(&text);
            let mut own_row = false;
            ui.horizontal_wrapped(|ui| {
                ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
                estimate_ui(ui, model);
                if fits_whole(ui, &text) {
                    ui.separator();
                    warnings_label_ui(ui, &text, color, &warnings);
                } else {
                    own_row = true;
                }
            });
            if own_row {
                ui.scope(|ui| {
                    ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Wrap);
                    warnings_label_ui(ui, &text, color, &warnings);
                });
            }
            return;
        }
        ui.horizontal(|ui| {
            // A warning first, with the row's room (it says what is wrong with the run); the last
            // load's or export's outcome after it, in what is left. Without warnings, the outcome
            // first, cut to half the row.
            let notice_ui = |ui: &mut egui::Ui, share: f32| {
                let Some(notice) = &model.notice else {
                    return;
                };
                let color = if notice.error {
                    palette::WARNING
                } else {
                    ui.visuals().weak_text_color()
                };
                let text = palette::display(&notice.text);
                ui.scope(|ui| {
                    ui.set_max_width(share * ui.available_width());
                    ui.add(egui::Label::new(egui::RichText::new(&text).color(color)).truncate())
                        .on_hover_text(text.as_str());
                });
            };
            let warnings_ui = |ui: &mut egui::Ui, width: f32| {
                let text = palette::display(&text);
                ui.scope(|ui| {
                    ui.set_max_width(width);
                    let response = ui
                        .add(egui::Label::new(egui::RichText::new(&text).color(color)).truncate());
                    if warnings.len() > 1 {
                        response.on_hover_text(palette::display(&warnings.join("\n")));
                    } else {
                        response.on_hover_text(text.as_str());
                    }
                });
            };
            if warnings.is_empty() {
                if model.notice.is_some() {
                    notice_ui(ui, 0.5);
                    ui.separator();
                }
                warnings_ui(ui, ui.available_width());
            } else {
                // The warning's own width, at most the row; the outcome only where a readable
                // part of it fits.
                let font = egui::TextStyle::Body.resolve(ui.style());
                let width = ui
                    .painter()
                    .layout_no_wrap(palette::display(&text), font, color)
                    .size()
                    .x
                    + 1.0;
                warnings_ui(ui, width.min(ui.available_width()));
                // The outcome after it only where it fits whole (it is in the notice's hover
                // and the toolbar's name otherwise).
                let notice_width = model.notice.as_ref().map(|notice| {
                    ui.painter()
                        .layout_no_wrap(
                            palette::display(&notice.text),
                            egui::TextStyle::Body.resolve(ui.style()),
                            color,
                        )
                        .size()
                        .x
                });
                if notice_width.is_some_and(|notice_width| {
                    ui.available_width() > notice_width + 2.0 * ui.spacing().item_spacing.x + 4.0
                }) {
                    ui.separator();
                    notice_ui(ui, 1.0);
                }
            }
        });
    }
}

/// Whether `text` fits whole in what is left of the row, after a separator.
fn fits_whole(ui: &egui::Ui, text: &str) -> bool {
    let width = ui
        .painter()
        .layout_no_wrap(
            text.to_owned(),
            egui::TextStyle::Body.resolve(ui.style()),
            egui::Color32::BLACK,
        )
        .size()
        .x;
    ui.available_size_before_wrap().x >= width + 3.0 * ui.spacing().item_spacing.x + 2.0
}

/// The warnings' line (or "no warnings"), with every warning on hover where there are several.
fn warnings_label_ui(ui: &mut egui::Ui, text: &str, color: egui::Color32, warnings: &[String]) {
    let response = ui.label(egui::RichText::new(text).color(color));
    if warnings.len() > 1 {
        response.on_hover_text(palette::display(&warnings.join("\n")));
    }
}

/// The run's estimate against the exact answer (each channel's on a chromatic scene, `L_ss` for a
/// light method), or the exact answer alone before walks run.
fn estimate_ui(ui: &mut egui::Ui, model: &Model) {
    let derived = model.doc().derived();
    let exact = derived.exact_transmittance();
    let analysis = model.analysis();
    let total = model.engine.total();
    let light = analysis.method.info().family == nullscope_core::Family::Light;
    // In the presenter layout the estimate against the exact answer is the result the
    // room reads: it is drawn large.
    let presenter = model.presenter;
    let emphasis = |text: egui::RichText| {
        if presenter {
            text.heading().strong()
        } else {
            text
        }
    };
    match total.filter(|total| total.walks() > 1) {
        Some(total) if light => {
            let estimate = total.estimate.mean;
            let error = total.estimate.std_error();
            let exact = derived
                .reference()
                .and_then(|reference| reference.single_scattering)
                .unwrap_or(f64::NAN);
            let variance = VarianceReport::new(&total.estimate, exact, None);
            let sigmas = sigmas_shown(&variance);
            let text = format!(
                "L_ss (light scattered once) = {estimate:.6} ± {error:.2e} (± σ, one standard \
                 error; exact {exact:.6}, {sigmas:.1}σ\u{a0}off)"
            );
            let color = if sigmas > 4.0 {
                palette::WARNING
            } else {
                ui.visuals().text_color()
            };
            ui.label(emphasis(egui::RichText::new(text).color(color)));
            variance_trust_ui(ui, &variance, false);
        }
        None if light => {
            let exact = derived
                .reference()
                .and_then(|reference| reference.single_scattering)
                .unwrap_or(f64::NAN);
            ui.label(format!("L_ss (light scattered once) exact {exact:.6}"));
        }
        Some(total) if total.channels.is_some() => {
            if let (Some(channels), Some(references)) =
                (&total.channels, derived.references.channels())
            {
                for channel in 0..3 {
                    let welford = &channels.estimate[channel];
                    let (estimate, error) = (welford.mean, welford.std_error());
                    let exact = references[channel].transmittance;
                    let sigmas = sigmas_off(estimate, error, exact);
                    // A compact row names T(L) once and gives each channel's
                    // figures in five decimals, its error in two digits.
                    let text = match (model.compact, channel) {
                        (false, _) => format!(
                            "T(L) {} {estimate:.5} ± {error:.5} (exact {exact:.5}, \
                             {sigmas:.1}σ)",
                            CHANNEL_WORDS[channel]
                        ),
                        (true, 0) => format!(
                            "T(L) {} {estimate:.5} ± {error:.1e} (exact {exact:.5})",
                            CHANNEL_WORDS[channel]
                        ),
                        (true, _) => format!(
                            "{} {estimate:.5} ± {error:.1e} (exact {exact:.5})",
                            CHANNEL_WORDS[channel]
                        ),
                    };
                    let color = if sigmas > 4.0 {
                        palette::WARNING
                    } else {
                        palette::channel(channel)
                    };
                    ui.label(emphasis(egui::RichText::new(text).color(color)));
                }
                explained(
                    ui.label(
                        egui::RichText::new("(± σ, one standard error)")
                            .color(ui.visuals().weak_text_color()),
                    ),
                    Term::Sigma,
                );
                // The run's estimate is the mean over the channels: its variance is
                // judged once.
                let exact = derived.exact_transmittance();
                variance_trust_ui(
                    ui,
                    &VarianceReport::new(&total.estimate, exact, None),
                    false,
                );
            }
        }
        Some(total) => {
            let estimate = total.estimate.mean;
            let error = total.estimate.std_error();
            let variance = VarianceReport::new(&total.estimate, exact, analysis.expected.variance);
            let sigmas = sigmas_shown(&variance);
            let text = transmittance_text(estimate, error, exact, sigmas);
            let color = if sigmas > 4.0 {
                palette::WARNING
            } else {
                ui.visuals().text_color()
            };
            explained(
                ui.label(emphasis(egui::RichText::new(text).color(color))),
                Term::Sigma,
            );
            variance_trust_ui(ui, &variance, false);
        }
        None => match derived.references.channels() {
            Some(references) => {
                // One label, each channel's name in its colour and its figure in the
                // text's (a red number would read as an error).
                let mut job = egui::text::LayoutJob::default();
                let text_color = ui.visuals().text_color();
                let format = |color| egui::TextFormat {
                    font_id: egui::TextStyle::Body.resolve(ui.style()),
                    color,
                    ..Default::default()
                };
                job.append(
                    if model.compact {
                        "transmittance T(L) exact:"
                    } else {
                        "transmittance T(L) exact, per channel:"
                    },
                    0.0,
                    format(text_color),
                );
                for (channel, reference) in references.iter().enumerate() {
                    job.append(
                        &format!(" {}", CHANNEL_WORDS[channel]),
                        0.0,
                        format(palette::channel(channel)),
                    );
                    job.append(
                        &format!(" {:.5}", reference.transmittance),
                        0.0,
                        format(text_color),
                    );
                }
                explained(ui.label(job), Term::Transmittance);
            }
            None => {
                explained(
                    ui.label(format!("transmittance T(L) exact {exact:.5}")),
                    Term::Transmittance,
                );
            }
        },
    }
}

/// `T(L) = estimate ± error (exact …, … σ off)` with as many decimals as two significant digits of
/// the error need (at least 5, at most 12), so that a long run's small error does not read
/// `0.00000`.
fn transmittance_text(estimate: f64, error: f64, exact: f64, sigmas: f64) -> String {
    let decimals = if error > 0.0 && error.is_finite() {
        (1.0 - error.log10().floor()).clamp(5.0, 12.0) as usize
    } else {
        5
    };
    format!(
        "T(L) = {estimate:.decimals$} ± {error:.decimals$} (± σ, one standard error; exact \
         {exact:.decimals$}, {sigmas:.1}σ\u{a0}off)"
    )
}

/// `12.3 M`-style numbers.
fn si(value: f64) -> String {
    if value >= 1e9 {
        format!("{:.2} G", value / 1e9)
    } else if value >= 1e6 {
        format!("{:.2} M", value / 1e6)
    } else if value >= 1e3 {
        format!("{:.1} k", value / 1e3)
    } else {
        format!("{value:.0}")
    }
}

/// The walk rate: all threads together, and, with more than one worker thread, per core.
pub fn rate_text(walks_per_second: f64, workers: usize, threaded: bool, per_core: f64) -> String {
    let total = si(walks_per_second);
    if !threaded {
        format!("{total} walks/s (on the UI thread)")
    } else if workers > 1 && per_core <= 0.0 {
        format!("{total} walks/s ({workers} workers)")
    } else if workers > 1 {
        // The workers share the cores with the app and the rest of the machine: the share of the
        // time they ran makes the figures add up (total = workers × per CPU second × share).
        let share = (walks_per_second / (workers as f64 * per_core)).clamp(0.0, 1.0);
        format!(
            "{total} walks/s ({workers} workers × {} per CPU-second × busy {:.0}% of the wall time)",
            si(per_core),
            100.0 * share
        )
    } else {
        format!("{total} walks/s (1 core)")
    }
}

/// The share of a frame's time that the UI thread spent on the accumulation, as a percentage.
pub fn accumulation_share(pump_ms: f64, frame_ms: f64) -> String {
    if frame_ms > 0.0 {
        let percent = (100.0 * pump_ms / frame_ms).clamp(0.0, 100.0);
        if percent < 1.0 {
            format!("{percent:.1}%")
        } else {
            format!("{percent:.0}%")
        }
    } else {
        "—".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::transmittance_text;

    #[test]
    fn small_errors_keep_two_significant_digits() {
        assert_eq!(
            transmittance_text(0.003_348_12, 2.8e-6, 0.003_345_97, 0.77),
            "T(L) = 0.0033481 ± 0.0000028 (± σ, one standard error; exact 0.0033460, 0.8σ\u{a0}off)"
        );
        assert_eq!(
            transmittance_text(0.2018, 4.0e-4, 0.201_896, 0.24),
            "T(L) = 0.20180 ± 0.00040 (± σ, one standard error; exact 0.20190, 0.2σ\u{a0}off)"
        );
        assert_eq!(
            transmittance_text(0.5, 0.0, 0.5, 0.0),
            "T(L) = 0.50000 ± 0.00000 (± σ, one standard error; exact 0.50000, 0.0σ\u{a0}off)"
        );
    }

    #[test]
    fn the_rate_names_its_threads() {
        assert_eq!(
            super::rate_text(4.8e6, 2, true, 2.4e6),
            "4.80 M walks/s (2 workers × 2.40 M per CPU-second × busy 100% of the wall time)"
        );
        assert_eq!(
            super::rate_text(3.58e6, 2, true, 3.45e6),
            "3.58 M walks/s (2 workers × 3.45 M per CPU-second × busy 52% of the wall time)"
        );
        // Idle: no per-CPU figure to give.
        assert_eq!(super::rate_text(0.0, 2, true, 0.0), "0 walks/s (2 workers)");
        assert_eq!(
            super::rate_text(3e6, 1, true, 3e6),
            "3.00 M walks/s (1 core)"
        );
        assert!(super::rate_text(1e6, 1, false, 1e6).contains("UI thread"));
        assert_eq!(super::accumulation_share(0.5, 10.0), "5%");
        assert_eq!(super::accumulation_share(0.02, 10.0), "0.2%");
        assert_eq!(super::accumulation_share(1.0, 0.0), "—");
    }
}
