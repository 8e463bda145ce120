#![forbid(unsafe_code)]
//! The command line's text output: the method list, reports, comparisons and sweeps as a person
//! reads them (`--json` prints the core's own structures instead).

use nullscope_core::methods::{Family, Method};
use nullscope_core::report::{Report, TransmittanceReport};

/// The text of `nullscope methods`.
pub fn methods_text() -> String {
    let mut text = String::new();
    for family in [Family::FreePath, Family::Transmittance, Family::Light] {
        text.push_str(match family {
            Family::FreePath => "free-path sampling (each also estimates T(L) by its escape):\n",
            Family::Transmittance => "transmittance estimation:\n",
            Family::Light => {
                "single scattering from a point light, L_ss (scenes with a \"light\"):\n"
            }
        });
        for method in Method::ALL.iter().filter(|m| m.info().family == family) {
            let info = method.info();
            text.push_str(&format!("  {:<18} {}\n", info.name, info.summary));
            for spec in info.options {
                text.push_str(&format!("  {:<18}   --{}: {}\n", "", spec.key, spec.help));
            }
        }
    }
    text
}

/// The human-readable form of a sweep: a table per sweep, the tight and the best point marked.
pub fn sweep_text(sweep: &nullscope_core::sweep::Sweep) -> String {
    let mut text = format!(
        "{}, {}: {} walks per point, crossing weight {}\n",
        sweep.scene, sweep.method, sweep.walks, sweep.crossing_weight
    );
    let table = |text: &mut String,
                 title: &str,
                 points: &[nullscope_core::sweep::SweepPoint],
                 best: Option<usize>,
                 marks_tight: bool| {
        text.push_str(&format!("\n{title}\n"));
        text.push_str(&format!(
            "{:>6} {:>6} {:>10} {:>9} {:>12} {:>10} {:>9} {:>10} {:>11}\n",
            "scale",
            "cells",
            "∫μ̄",
            "bounds",
            "variance",
            "lookups",
            "crossed",
            "cost",
            "efficiency"
        ));
        for (index, point) in points.iter().enumerate() {
            let mark = |exact: bool| if exact { "" } else { "*" };
            let tight = marks_tight && point.scale == 1.0;
            let note = match (Some(index) == best, tight, point.biased) {
                (_, _, true) => format!("  biased ({:.1}σ off)", point.sigmas_off),
                (true, true, _) => "  <- best, tight".to_owned(),
                (true, false, _) => "  <- best".to_owned(),
                (false, true, _) => "  tight".to_owned(),
                _ => String::new(),
            };
            text.push_str(&format!(
                "{:>6.2} {:>6} {:>10.4} {:>9} {:>11.4e}{:1} {:>9.4}{:1} {:>9.3} {:>10.4} {:>11.4e}{note}\n",
                point.scale,
                point.cells,
                point.majorant_integral,
                if point.bounding { "yes" } else { "NO" },
                point.variance,
                mark(point.variance_exact),
                point.lookups,
                mark(point.lookups_exact),
                point.crossings,
                point.cost,
                point.efficiency,
            ));
        }
    };
    table(
        &mut text,
        &format!("majorant scale, at {} cells", sweep.scale_cells),
        &sweep.scales,
        sweep.best_scale,
        true,
    );
    table(
        &mut text,
        "cell count, at scale 1 (tight)",
        &sweep.cells,
        sweep.best_cells,
        false,
    );
    text.push_str(
        "* measured (no closed form); the other figures are closed forms; efficiency NaN: the \
         sample variance is unreliable and there is no closed form\n",
    );
    if let Some(limit) = &sweep.loose_limit {
        text.push_str(&format!("{}\n", limit.explanation));
    }
    text.push_str(&format!(
        "\ngrid for one crossing at weight {} (cost = ∫μ̄ + w × cells; lower cost/efficiency is \
         better)\n{:>10} {:>6} {:>10} {:>10} {:>10} {:>14}\n",
        sweep.crossing_weight, "", "cells", "∫μ̄", "efficiency", "cost", "cost/efficiency"
    ));
    for (name, figures) in [
        ("scene's", &sweep.current),
        ("suggested", &sweep.suggestion.best),
    ] {
        text.push_str(&format!(
            "{name:>10} {:>6} {:>10.4} {:>10.4} {:>10.4} {:>14.4}{}\n",
            figures.cells,
            figures.majorant_integral,
            figures.efficiency,
            figures.cost,
            figures.cost_per_efficiency,
            if figures.bounding {
                ""
            } else {
                "  (does not bound)"
            }
        ));
    }
    text.push_str(&format!(
        "suggested: {{\"grid\": {{\"cells\": {}, \"scale\": 1}}}}, the tight fit of {} equal cells\n",
        sweep.suggestion.best.cells, sweep.suggestion.best.cells
    ));
    text
}

/// The human-readable form of a comparison: one row per method, a bar of its efficiency
/// relative to the baseline (one `#` per doubling above 1/16), and the methods left out.
/// The majorant structures of a ray through a grid side by side (`nullscope compare` on a
/// volume file): what each costs, from the closed forms.
pub fn majorants_text(rows: &[nullscope_core::volume::MajorantRow]) -> String {
    let mut text = String::from(
        "\nMajorants along this ray, as renderers build them (closed forms, no walks; \
         tightness ∫μt/∫μ̄; variance × lookups: lower is better)\n",
    );
    let methods: Vec<&str> = rows
        .first()
        .map(|row| row.methods.iter().map(|m| m.method).collect())
        .unwrap_or_default();
    text.push_str(&format!(
        "{:<32} {:>9} {:>10} {:>6}",
        "majorant", "∫μ̄", "tightness", "cells"
    ));
    for method in &methods {
        text.push_str(&format!(" {:>22}", format!("{method} var×lookups")));
    }
    text.push('\n');
    for row in rows {
        text.push_str(&format!(
            "{:<32} {:>9.3} {:>10.3} {:>6}",
            row.majorant, row.integral, row.efficiency, row.cells_crossed
        ));
        for method in &methods {
            match row.methods.iter().find(|m| m.method == *method) {
                Some(m) => text.push_str(&format!(" {:>22.4}", m.variance_times_cost)),
                None => text.push_str(&format!(" {:>22}", "—")),
            }
        }
        text.push('\n');
    }
    text
}

/// The comparison table of `nullscope compare`.
pub fn compare_text(comparison: &nullscope_core::compare::Comparison) -> String {
    let mut text = format!(
        "{}: {} walks per method, seed {}\n",
        comparison.scene, comparison.walks, comparison.seed
    );
    text.push_str(&format!(
        "{:<22} {:>4} {:>22} {:>10} {:>8} {:>21} {:>17} {:>17} {:>10} {:>8} {:>8}  {}\n",
        "method",
        "of",
        "estimate ± σ",
        "exact",
        "off",
        "variance (exact)",
        "lookups (exp.)",
        "tentative (exp.)",
        "efficiency",
        "× base",
        "ns/walk",
        "efficiency, relative"
    ));
    let exact_or_dash = |value: Option<f64>, width: usize| match value {
        Some(value) => format!("{value:>width$.4}"),
        None => format!("{:>width$}", "—"),
    };
    for row in &comparison.rows {
        let relative = row.relative_efficiency;
        let bar = relative
            .filter(|value| value.is_finite() && *value > 0.0)
            .map_or(String::new(), |value| {
                "#".repeat((value.log2() + 4.0).round().clamp(0.0, 24.0) as usize)
            });
        let unreliable = row.efficiency_from == nullscope_core::compare::VarianceSource::Unreliable;
        let efficiency_text = if unreliable {
            "unreliable".to_owned()
        } else {
            format!("{:.3e}", row.efficiency)
        };
        let bar = if unreliable {
            "variance unreliable: not ranked".to_owned()
        } else {
            bar
        };
        // In the exact σ where the variance has a closed form, else in the sample's.
        let sigmas = row.sigmas_off_exact.unwrap_or(row.sigmas_off);
        let off = if row.biased {
            format!("{sigmas:.1}σ B")
        } else {
            format!("{sigmas:.1}σ")
        };
        text.push_str(&format!(
            "{:<22} {:>4} {:>22} {:>10.6} {:>8} {:>10.3e} {} {:>8.3} {} {:>8.3} {} {:>10} {:>8} {:>8.0}  {}\n",
            row.method,
            row.quantity.name(),
            format!("{:.6} ± {:.6}", row.estimate, row.std_error),
            row.exact,
            off,
            row.variance,
            row.exact_variance
                .map_or(format!("{:>10}", "—"), |value| format!("{value:>10.3e}")),
            row.lookups_per_walk,
            exact_or_dash(row.expected_lookups_per_walk, 8),
            row.tentative_per_walk,
            exact_or_dash(row.expected_tentative_per_walk, 8),
            efficiency_text,
            relative.map_or("—".to_owned(), |value| format!("{value:.2}")),
            row.nanoseconds_per_walk,
            bar
        ));
    }
    let biased: Vec<_> = comparison.rows.iter().filter(|row| row.biased).collect();
    if !biased.is_empty() {
        text.push_str("B: biased here\n");
        for row in biased {
            text.push_str(&format!(
                "  {}: {} (bias {:+.3e})\n",
                row.method,
                row.why_biased.as_deref().unwrap_or("biased"),
                row.bias
            ));
        }
    }
    let unreliable: Vec<_> = comparison
        .rows
        .iter()
        .filter_map(|row| row.variance_unreliable.as_ref().map(|why| (row, why)))
        .collect();
    if !unreliable.is_empty() {
        text.push_str(
            "sample variance unreliable (efficiency from the exact variance where one exists, \
             else not ranked):\n",
        );
        for (row, why) in unreliable {
            text.push_str(&format!("  {}: {why}\n", row.method));
        }
    }
    for skipped in &comparison.skipped {
        text.push_str(&format!(
            "not run: {}: {}\n",
            skipped.method, skipped.reason
        ));
    }
    text
}

/// A value to 6 decimals, or `—` where there is none.
fn optional(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_owned(), |v| format!("{v:.6}"))
}

/// `  (+0.52σ; +0.50σ of the exact σ)`: the estimate's distance from the exact answer in units of
/// its sample standard error and, where the variance has a closed form, of the exact one.
fn sigmas_text(variance: &nullscope_core::report::VarianceReport) -> String {
    if !variance.sigmas_off.is_finite() && variance.sigmas_off_exact.is_none() {
        return String::new();
    }
    match variance.sigmas_off_exact {
        Some(exact) => format!(
            "  ({:+.2}σ; {exact:+.2}σ of the exact σ)",
            variance.sigmas_off
        ),
        None => format!("  ({:+.2}σ)", variance.sigmas_off),
    }
}

/// How far an estimate lies from the exact value, in standard errors: `  (+0.42σ)`.
fn deviation(t: &TransmittanceReport) -> String {
    t.exact
        .filter(|_| t.std_error > 0.0)
        .map(|exact| format!("  ({:+.2}σ)", (t.estimate - exact) / t.std_error))
        .unwrap_or_default()
}

/// The human-readable form of a report.
pub fn report_text(report: &Report) -> String {
    let mut text = grey_report_text(report);
    for channel in report.channels.iter().flatten() {
        let t = &channel.transmittance;
        text.push_str(&format!(
            "channel {}  T(L) {:.6} ± {:.6}   exact {}{}   variance {:.6}\n",
            channel.channel,
            t.estimate,
            t.std_error,
            optional(t.exact),
            deviation(t),
            channel.variance,
        ));
        if let Some(s) = &channel.scattering {
            text.push_str(&format!(
                "           P(scatter) {:.6} ± {:.6}   exact {}{}\n",
                s.estimate,
                s.std_error,
                optional(s.exact),
                deviation(s),
            ));
        }
    }
    text
}

/// The lines of a report that every scene has (for a chromatic one, `T(L)` is the channels'
/// mean).
fn grey_report_text(report: &Report) -> String {
    let mean = if report.channels.is_some() {
        " (mean of r, g, b)"
    } else {
        ""
    };
    let t = &report.transmittance;
    let quantity = match &report.single_scattering {
        None => format!(
            "T(L)       {:.6} ± {:.6}   exact {}{}{mean}",
            t.estimate,
            t.std_error,
            optional(t.exact),
            sigmas_text(&report.variance)
        ),
        Some(s) => format!(
            "L_ss       {:.6e} ± {:.3e}   exact {:.6e} (quadrature error ≤ {:.1e}){}   \
             relative error per walk {:.3}",
            s.estimate,
            s.std_error,
            s.exact,
            s.exact_error,
            sigmas_text(&report.variance),
            s.relative_error_per_walk
        ),
    };
    let reliability = match &report.variance.reason {
        None => format!(
            "reliable (VOV {:.2e}, largest walk {:.1} % of Σd²)",
            report.variance.variance_of_variance,
            100.0 * report.variance.largest_share
        ),
        Some(reason) => format!("UNRELIABLE: {reason}"),
    };
    format!(
        "scene      {}\nmethod     {}   walks {}   seed {}\n\
         {quantity}\n\
         variance   {:.6}   exact {}   {reliability}\n\
         tentative  {:.4} per walk   expected {}\n\
         lookups    {:.4} per walk   expected {}\n\
         majorant   ∫μ̄ = {:.4}   efficiency ∫μt/∫μ̄ = {:.4}   {}\n\
         speed      {:.3e} walks/s ({:.3} s)\n",
        report.scene,
        report.method,
        report.walks,
        report.seed,
        report.variance.estimate,
        optional(report.variance.exact),
        report.cost.tentative_per_walk,
        optional(report.cost.expected_tentative_per_walk),
        report.cost.lookups_per_walk,
        optional(report.cost.expected_lookups_per_walk),
        report.majorant.integral,
        report.majorant.efficiency,
        if report.majorant.bounding {
            "bounding"
        } else {
            "NOT bounding"
        },
        report.walks_per_second,
        report.seconds,
    )
}

/// One row of `nullscope check --grade`: a file and what checking it gave.
pub struct GradeRow {
    /// The file's name.
    pub file: String,
    /// Its report, or why it could not be checked.
    pub result: Result<nullscope_core::check::CheckReport, String>,
}

impl GradeRow {
    /// Whether the file passed.
    pub fn passed(&self) -> bool {
        self.result
            .as_ref()
            .is_ok_and(|report| report.verdict == nullscope_core::check::Verdict::Pass)
    }

    /// The verdict: `pass`, `fail`, or `error` for a file that could not be checked.
    fn verdict(&self) -> &'static str {
        match &self.result {
            Ok(_) if self.passed() => "pass",
            Ok(_) => "fail",
            Err(_) => "error",
        }
    }

    /// The first failing check, with its channel.
    fn failing(&self) -> Option<String> {
        let report = self.result.as_ref().ok()?;
        let check = report.checks.iter().find(|check| !check.passed)?;
        Some(match check.channel {
            Some(channel) => format!("{} ({channel})", check.name),
            None => check.name.clone(),
        })
    }

    /// The diagnosis, or the error.
    fn diagnosis(&self) -> Option<String> {
        match &self.result {
            Err(error) => Some(error.clone()),
            Ok(report) => report.diagnosis.as_ref().map(|fit| {
                if fit.fits {
                    fit.name.clone()
                } else {
                    "no common bug fits".to_owned()
                }
            }),
        }
    }

    /// The row as `--json` gives it.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "file": self.file,
            "verdict": self.verdict(),
            "failing_check": self.failing(),
            "diagnosis": self.diagnosis(),
            "report": self.result.as_ref().ok(),
        })
    }
}

/// The table of `nullscope check --grade`.
pub fn grade_text(rows: &[GradeRow]) -> String {
    let width = rows
        .iter()
        .map(|row| row.file.len())
        .max()
        .unwrap_or(4)
        .max(4);
    let mut text = format!("{:width$}  verdict  failing check / diagnosis\n", "file");
    for row in rows {
        let mut detail = row.failing().unwrap_or_default();
        if let Some(diagnosis) = row.diagnosis() {
            if !detail.is_empty() {
                detail.push_str(" / ");
            }
            detail.push_str(&diagnosis);
        }
        text.push_str(&format!(
            "{:width$}  {:7}  {detail}\n",
            row.file,
            row.verdict()
        ));
    }
    let passed = rows.iter().filter(|row| row.passed()).count();
    text.push_str(&format!("{passed} of {} file(s) pass\n", rows.len()));
    text
}

/// The human-readable form of a check's report: each check, its statistic and bound, the
/// verdict, and the diagnosis of a failure.
pub fn check_text(report: &nullscope_core::check::CheckReport) -> String {
    use nullscope_core::check::Verdict;
    let mut text = format!(
        "{} walks ({}), estimating {}\n",
        report.walks,
        report.form,
        match report.quantity {
            nullscope_core::check::Quantity::Transmittance => "T(L)",
            nullscope_core::check::Quantity::SingleScattering => "L_ss",
        }
    );
    for check in &report.checks {
        let channel = check
            .channel
            .map(|channel| format!(" [{channel}]"))
            .unwrap_or_default();
        let verdict = if check.passed { "pass" } else { "FAIL" };
        let relation = if check.passed { "≤" } else { ">" };
        let detail = match (check.observed, check.exact) {
            (Some(observed), Some(exact)) => format!(
                "{observed:.6} against exact {exact:.6}: {:.2} standard errors off, {relation} {}",
                check.statistic, check.bound
            ),
            _ if check.statistic.fract() == 0.0 && check.bound.fract() == 0.0 => format!(
                "{} = {} {relation} {}",
                check.statistic_name, check.statistic, check.bound
            ),
            _ => format!(
                "{} = {:.4} {relation} {:.4}",
                check.statistic_name, check.statistic, check.bound
            ),
        };
        text.push_str(&format!("  {verdict}  {}{channel}: {detail}\n", check.name));
    }
    for warning in &report.warnings {
        text.push_str(&format!("  note: {warning}\n"));
    }
    match report.verdict {
        Verdict::Pass => text.push_str("verdict: pass\n"),
        Verdict::Fail => {
            text.push_str("verdict: fail\n");
            match &report.diagnosis {
                Some(fit) if fit.fits => text.push_str(&format!(
                    "diagnosis: {}: {} (under that bug's distribution every check holds, the \
                     largest at {:.2} of its bound)\n",
                    fit.name, fit.explanation, fit.score
                )),
                Some(fit) => text.push_str(&format!(
                    "diagnosis: no common bug fits. The closest is \"{}\", whose checks reach \
                     {:.1}× their bounds\n",
                    fit.name, fit.score
                )),
                None => {}
            }
            let others: Vec<String> = report
                .alternatives
                .iter()
                .skip(1)
                .take(4)
                .map(|fit| format!("{} ({:.1}×)", fit.name, fit.score))
                .collect();
            if !others.is_empty() {
                text.push_str(&format!("next closest: {}\n", others.join(", ")));
            }
        }
    }
    text
}

/// The most contradictions `nullscope check --trace` lists in its text (`--json` has all).
const LISTED_CONTRADICTIONS: usize = 20;

/// The human-readable form of a trace's check: the counts by kind, then each contradiction with
/// its line.
pub fn trace_text(report: &nullscope_core::check::TraceReport) -> String {
    let mut text = format!(
        "{} walk(s), {} event(s): the scene contradicts {}\n",
        report.walks,
        report.events,
        match report.contradictions.len() {
            0 => "none".to_owned(),
            count => format!("{count} event(s)"),
        }
    );
    for (kind, count) in &report.counts {
        text.push_str(&format!("  {count:>6}  {}\n", kind.name()));
    }
    for contradiction in report.contradictions.iter().take(LISTED_CONTRADICTIONS) {
        text.push_str(&format!(
            "  line {} (walk {}, event {}): {}\n",
            contradiction.line,
            contradiction.walk,
            contradiction.event + 1,
            contradiction.message
        ));
    }
    if report.contradictions.len() > LISTED_CONTRADICTIONS {
        text.push_str(&format!(
            "  … and {} more (--json lists them all)\n",
            report.contradictions.len() - LISTED_CONTRADICTIONS
        ));
    }
    text.push_str(match report.verdict {
        nullscope_core::check::Verdict::Pass => "verdict: pass\n",
        nullscope_core::check::Verdict::Fail => "verdict: fail\n",
    });
    text
}
