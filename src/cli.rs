#![forbid(unsafe_code)]
//! The command line: `nullscope run`, `nullscope methods`, `nullscope bench`, and with no
//! arguments the app.

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use nullscope_core::describe::{MethodSettings, OptionKind};
use nullscope_core::methods::{Family, Method, RunOptions};
use nullscope_core::report::{Report, TransmittanceReport, run_report};
use nullscope_core::scene::{Preset, Scene, SceneFile};
use nullscope_core::stats::{RunControl, Sample, SampleSink};
use nullscope_core::walker::DEFAULT_WALK_CAP;

/// Exit status for bad input: a scene, a method or a setting that cannot be used.
pub const EXIT_BAD_INPUT: u8 = 2;

/// Exit status when a file cannot be written (or another failure that is not the input's).
pub const EXIT_FAILURE: u8 = 1;

/// Exit status of a run stopped by Ctrl-C, after its partial result is printed.
pub const EXIT_INTERRUPTED: u8 = 130;

/// The most worker threads `--threads` takes: more only cost the time to start them.
pub const MAX_THREADS: usize = 1024;

/// nullscope: distance sampling along a single ray, from delta tracking to spectral tracking.
#[derive(Debug, Parser)]
#[command(name = "nullscope", version, about, long_about = None)]
pub struct Cli {
    /// What to do; with none, the app opens.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run many walks of one method on a scene and compare them with the exact answer.
    Run(RunArgs),
    /// List the methods, with a line on each.
    Methods,
    /// Measure the tracker core's throughput (tentative collisions per second) beside the limit.
    Bench(BenchArgs),
    /// Open the app on a scene file, a CSV of `t,μ` rows, or a preset.
    Open(OpenArgs),
    /// Open the app on a lesson: a shipped one by name (`course`), or a lesson file.
    Lesson(LessonArgs),
    /// Run every method that applies to a scene and set them side by side: estimate, variance,
    /// cost and efficiency against the closed forms.
    Compare(CompareArgs),
    /// One method's variance, cost and efficiency against the majorant's scale and cell count.
    Sweep(SweepArgs),
    /// Print the shareable link of a scene (and a method): `nullscope open 'LINK'` opens it,
    /// and so does the web build at `--base`.
    Link(LinkArgs),
}

/// Arguments of `nullscope sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scene file (.json, .ron or a .csv of `t,μ` rows).
    pub scene: PathBuf,
    /// The method (see `nullscope methods`).
    #[arg(long, short)]
    pub method: String,
    /// Walks per point.
    #[arg(long, short = 'n', default_value_t = 20_000)]
    pub walks: u64,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,

    /// The cost of crossing a majorant cell, in lookups (a renderer's DDA step).
    #[arg(long, default_value_t = 0.0)]
    pub crossing_weight: f64,
    /// Cap on tentative collisions per walk.
    #[arg(long, default_value_t = DEFAULT_WALK_CAP)]
    pub cap: u32,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `nullscope compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The scene file (.json, .ron or a .csv of `t,μ` rows).
    pub scene: PathBuf,
    /// Walks per method.
    #[arg(long, short = 'n', default_value_t = 100_000)]
    pub walks: u64,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,

    /// Seed; walk i of every method draws from a generator seeded by (seed, i), as `nullscope
    /// run` does, so that each row is that method's `nullscope run`.
    #[arg(long, short, default_value_t = 1)]
    pub seed: u64,
    /// Cap on tentative collisions per walk.
    #[arg(long, default_value_t = DEFAULT_WALK_CAP)]
    pub cap: u32,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `nullscope link`.
#[derive(Debug, clap::Args)]
pub struct LinkArgs {
    /// A scene file (.json or .ron), a CSV of `t,μ` rows (.csv), or the name of a preset.
    pub scene: String,
    /// The method the link opens on (see `nullscope methods`).
    #[arg(long, short)]
    pub method: Option<String>,
    /// What comes before `#scene=`: the web build's address (`https://HOST/nullscope/`), or
    /// `nullscope:` for the native app.
    #[arg(long, default_value = "nullscope:")]
    pub base: String,
}

/// Arguments of `nullscope open`.
#[derive(Debug, clap::Args)]
pub struct OpenArgs {
    /// A scene file (.json or .ron), a CSV of `t,μ` rows (.csv), the name of a preset
    /// (`nullscope open step`), or a link the app copied (`nullscope open 'nullscope:#scene=1.…'`).
    pub scene: String,
    /// The method to start with (see `nullscope methods`).
    #[arg(long, short)]
    pub method: Option<String>,
    /// Start accumulating walks ("run many") instead of animating one.
    #[arg(long)]
    pub run_many: bool,
    /// Open the comparison window and run every method on the scene.
    #[arg(long)]
    pub compare: bool,
    /// Open the majorant sweep window on the method.
    #[arg(long)]
    pub sweep: bool,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,
    /// Write the plot and the histogram as a PNG after `--after` seconds, then close: a figure
    /// for slides from a script.
    #[arg(long, value_name = "OUT.png")]
    pub export_png: Option<PathBuf>,
    /// Seconds before `--export-png` takes its picture.
    #[arg(long, default_value_t = 3.0, value_name = "SECONDS")]
    pub after: f64,
    /// Start in the presenter layout (the plot, its caption and the status line only; F5).
    #[arg(long)]
    pub presenter: bool,
    /// Start in the high-contrast look (thick lines, large markers, black text).
    #[arg(long)]
    pub high_contrast: bool,
    /// Start at this zoom of every text and line, from 0.5 to 3 (Ctrl + and Ctrl − later).
    #[arg(long, value_name = "FACTOR")]
    pub zoom: Option<f32>,
    /// Run-many on this many worker threads, from 1 to 64 (default: one per core).
    #[arg(long, value_name = "N")]
    pub workers: Option<usize>,
}

#[cfg(feature = "gui")]
impl OpenArgs {
    /// What it asks of the app besides the scene, checked: the method, run many, the comparison
    /// and the sweep, the scripted PNG, and the view.
    fn startup(&self) -> Result<crate::app::Startup, CliError> {
        let method = self.method.as_deref().map(method_arg).transpose()?;
        if !(self.after.is_finite() && self.after >= 0.0) {
            return Err(CliError::bad_input(anyhow::anyhow!(
                "--after: must be a number of seconds ≥ 0, got {}",
                self.after
            )));
        }
        Ok(crate::app::Startup {
            method,
            run_many: self.run_many,
            compare: self.compare,
            sweep: self.sweep,
            export_png: self.export_png.clone(),
            export_after: self.after,
            view: self.view()?,
            workers: self.workers()?,
            ..crate::app::Startup::default()
        })
    }

    /// The worker threads it asks for, checked.
    fn workers(&self) -> Result<Option<usize>, CliError> {
        match self.workers {
            Some(workers) if !(1..=crate::app::engine::MAX_WORKERS).contains(&workers) => {
                Err(CliError::bad_input(anyhow::anyhow!(
                    "--workers: must be from 1 to {}, got {workers}",
                    crate::app::engine::MAX_WORKERS
                )))
            }
            workers => Ok(workers),
        }
    }

    /// The view it asks for, checked: `--presenter`, `--high-contrast` and `--zoom`.
    fn view(&self) -> Result<crate::app::StartView, CliError> {
        if let Some(zoom) = self.zoom
            && !(0.5..=3.0).contains(&zoom)
        {
            return Err(CliError::bad_input(anyhow::anyhow!(
                "--zoom: must be from 0.5 to 3, got {zoom}"
            )));
        }
        Ok(crate::app::StartView {
            presenter: self.presenter,
            high_contrast: self.high_contrast,
            zoom: self.zoom,
        })
    }
}

/// Arguments of `nullscope lesson`.
#[derive(Debug, clap::Args)]
pub struct LessonArgs {
    /// A shipped lesson (`course`) or a lesson file (.json or .ron).
    pub lesson: String,
    /// The step to open, from 1.
    #[arg(long, default_value_t = 1)]
    pub step: usize,
}

/// Arguments of `nullscope bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Seconds spent measuring each figure.
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
    /// Measure only the scenarios whose name contains this text (and skip the scaling figure
    /// unless it names the reference scenario).
    #[arg(long)]
    pub filter: Option<String>,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `nullscope run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scene file (.json or .ron).
    pub scene: PathBuf,
    /// The method (see `nullscope methods`).
    #[arg(long, short)]
    pub method: String,
    /// Number of walks.
    #[arg(long, short = 'n', default_value_t = 100_000)]
    pub walks: u64,
    /// Seed; walk i draws from a generator seeded by (seed, i).
    #[arg(long, short, default_value_t = 1)]
    pub seed: u64,
    /// The methods' settings (`--step`, `--component-cells`, …), one flag per setting that a
    /// method declares; filled in by [`main`] from the flags that [`method_settings_args`] adds.
    #[arg(skip)]
    pub settings: MethodSettings,
    /// Worker threads, 1 to 1024 (default: all cores, or RAYON_NUM_THREADS).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run methods that need a bounding majorant even when it does not bound.
    #[arg(long)]
    pub allow_bias: bool,
    /// Cap on tentative collisions per walk.
    #[arg(long, default_value_t = DEFAULT_WALK_CAP)]
    pub cap: u32,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write one CSV row per walk, `distance,weight,event` (free-path methods).
    #[arg(long, value_name = "FILE.csv")]
    pub samples: Option<PathBuf>,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,
}

/// An error that the command line reports, with its exit status.
#[derive(Debug)]
pub struct CliError {
    /// 2 for bad input, 1 otherwise.
    pub status: u8,
    /// The error.
    pub error: anyhow::Error,
}

impl CliError {
    fn bad_input(error: impl Into<anyhow::Error>) -> Self {
        Self {
            status: EXIT_BAD_INPUT,
            error: error.into(),
        }
    }
}

impl From<anyhow::Error> for CliError {
    fn from(error: anyhow::Error) -> Self {
        Self {
            status: EXIT_FAILURE,
            error,
        }
    }
}

/// The command line, with a flag for every method's every setting on `nullscope run`.
pub fn command() -> clap::Command {
    Cli::command().mut_subcommand("run", method_settings_args)
}

/// Adds to `run` one flag per setting that some method declares ([`nullscope_core::MethodInfo::options`]), such
/// as `--step` for ray marching: a new method's settings need nothing here.
pub fn method_settings_args(mut run: clap::Command) -> clap::Command {
    let mut seen = Vec::new();
    for method in Method::ALL {
        for spec in method.info().options {
            if seen.contains(&spec.key) {
                continue;
            }
            seen.push(spec.key);
            let users: Vec<&str> = Method::ALL
                .iter()
                .filter(|m| m.info().options.iter().any(|o| o.key == spec.key))
                .map(|m| m.name())
                .collect();
            let default = match spec.kind {
                OptionKind::Distance {
                    default_per_length, ..
                } => format!("L × {default_per_length}"),
                OptionKind::Count { default, .. } => default.to_string(),
                OptionKind::Number { default, .. } => default.to_string(),
                OptionKind::Choice { default, choices } => choices
                    .get(default as usize)
                    .copied()
                    .unwrap_or("")
                    .to_owned(),
            };
            let arg = clap::Arg::new(spec.key)
                .long(spec.key)
                .help_heading("Method settings")
                .help(format!(
                    "{} [{}; default {default}]",
                    spec.help,
                    users.join(", ")
                ));
            let arg = match spec.kind {
                OptionKind::Choice { choices, .. } => arg
                    .value_name("NAME")
                    .value_parser(clap::builder::PossibleValuesParser::new(choices)),
                _ => arg
                    .value_name(if spec.is_count() { "N" } else { "X" })
                    .value_parser(clap::value_parser!(f64)),
            };
            run = run.arg(arg);
        }
    }
    run
}

/// The settings given on `run`'s command line.
fn method_settings(matches: &clap::ArgMatches) -> MethodSettings {
    let mut settings = MethodSettings::default();
    for method in Method::ALL {
        for spec in method.info().options {
            if let Ok(Some(&value)) = matches.try_get_one::<f64>(spec.key) {
                settings.set(spec, value);
            } else if let Ok(Some(name)) = matches.try_get_one::<String>(spec.key)
                && let Some(value) = spec.choice_value(name)
            {
                settings.set(spec, value);
            }
        }
    }
    settings
}

/// Parses the process arguments and runs; the binary's `main`.
pub fn main() -> ExitCode {
    let matches = command().get_matches();
    let mut cli = Cli::from_arg_matches(&matches).unwrap_or_else(|error| error.exit());
    if let (Some(Command::Run(args)), Some(run_matches)) =
        (cli.command.as_mut(), matches.subcommand_matches("run"))
    {
        args.settings = method_settings(run_matches);
    }
    let result = match cli.command {
        Some(Command::Run(args)) => run(&args),
        Some(Command::Methods) => {
            print!("{}", methods_text());
            Ok(())
        }
        Some(Command::Bench(args)) => bench(&args),
        Some(Command::Open(args)) => open_scene(&args),
        Some(Command::Lesson(args)) => open_lesson(&args),
        Some(Command::Compare(args)) => compare(&args),
        Some(Command::Sweep(args)) => sweep(&args),
        Some(Command::Link(args)) => link(&args),
        None => open_app(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError { status, error }) => {
            // One line: every cause, joined.
            eprintln!("error: {error:#}");
            ExitCode::from(status)
        }
    }
}

#[cfg(feature = "gui")]
fn open_app() -> Result<(), CliError> {
    crate::app::run_with(crate::app::Startup::default()).map_err(CliError::from)
}

/// `nullscope link`: the link of a scene (a file, a CSV or a preset) and a method, on stdout.
pub fn link(args: &LinkArgs) -> Result<(), CliError> {
    let path = std::path::Path::new(&args.scene);
    let file = match Preset::find(&args.scene).filter(|_| !path.exists()) {
        Some(preset) => preset
            .file()
            .map_err(|error| anyhow::anyhow!("{}: {error}", args.scene)),
        None => load_with_majorant(path, None),
    }
    .map_err(CliError::bad_input)?;
    Scene::new(file.clone())
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{}: {error}", args.scene)))?;
    let method = args.method.as_deref().map(method_arg).transpose()?;
    let link = nullscope_core::link::SceneLink {
        scene: file,
        method: method.map(|method| method.name().to_owned()),
        settings: Default::default(),
        view: Default::default(),
    };
    let text = link
        .to_link(&args.base)
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{error}")))?;
    println!("{text}");
    Ok(())
}

/// `nullscope open`: the app on a scene, after checking the scene and the method here, so that
/// bad input gets the same one-line error and exit status as `nullscope run`.
#[cfg(feature = "gui")]
fn open_scene(args: &OpenArgs) -> Result<(), CliError> {
    use crate::app::Startup;
    let startup = args.startup()?;
    let path = std::path::Path::new(&args.scene);
    // A shared link (`nullscope:#scene=1.…`, or a web address with that fragment).
    if args.scene.contains(nullscope_core::link::LINK_KEY) && !path.exists() {
        let link = nullscope_core::link::SceneLink::parse(&args.scene)
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("{error}")))?;
        Scene::new(link.scene.clone())
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("the link's scene: {error}")))?;
        if let Some(name) = &link.method {
            Method::from_name(name)
                .map_err(|error| CliError::bad_input(anyhow::anyhow!("the link: {error}")))?;
        }
        return crate::app::run_with(Startup {
            link: Some(link),
            ..startup
        })
        .map_err(CliError::from);
    }
    // Read and checked here, once: bad input is refused before a window opens.
    let scene = if Preset::find(&args.scene).is_some() && !path.exists() {
        crate::app::StartScene::Preset(args.scene.clone())
    } else {
        let file =
            load_with_majorant(path, args.majorant.as_deref()).map_err(CliError::bad_input)?;
        Scene::new(file.clone())
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("{}: {error}", path.display())))?;
        crate::app::StartScene::File {
            file,
            source: path.display().to_string(),
        }
    };
    crate::app::run_with(Startup {
        scene: Some(scene),
        ..startup
    })
    .map_err(CliError::from)
}

/// `nullscope lesson`: the app on a lesson, checked here first, so that a bad lesson file gets a
/// one-line error naming the step and the field, and exit status 2.
#[cfg(feature = "gui")]
fn open_lesson(args: &LessonArgs) -> Result<(), CliError> {
    let lesson = nullscope_core::lesson::load_lesson(&args.lesson)
        .map_err(|error| CliError::bad_input(anyhow::Error::new(error)))?;
    let steps = lesson.steps.len();
    if !(1..=steps).contains(&args.step) {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--step: the lesson has steps 1 to {steps}, got {}",
            args.step
        )));
    }
    crate::app::run_with(crate::app::Startup {
        lesson: Some(lesson),
        lesson_step: args.step - 1,
        ..Default::default()
    })
    .map_err(CliError::from)
}

#[cfg(not(feature = "gui"))]
fn open_lesson(args: &LessonArgs) -> Result<(), CliError> {
    // Checked anyway: a lecturer can validate a lesson file with this build.
    nullscope_core::lesson::load_lesson(&args.lesson)
        .map_err(|error| CliError::bad_input(anyhow::Error::new(error)))?;
    Err(CliError::bad_input(anyhow::anyhow!(
        "this build has no app (feature `gui` is off); the lesson is valid"
    )))
}

#[cfg(not(feature = "gui"))]
fn open_scene(_args: &OpenArgs) -> Result<(), CliError> {
    Err(CliError::bad_input(anyhow::anyhow!(
        "this build has no app (feature `gui` is off); use `nullscope run`"
    )))
}

#[cfg(not(feature = "gui"))]
fn open_app() -> Result<(), CliError> {
    use clap::CommandFactory as _;
    Cli::command().print_help().context("printing help")?;
    println!("\n\nThis build has no app (feature `gui` is off); use `nullscope run`.");
    Ok(())
}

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

/// `nullscope bench`.
pub fn bench(args: &BenchArgs) -> Result<(), CliError> {
    if !args.seconds.is_finite() || args.seconds <= 0.0 || args.seconds > 600.0 {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--seconds: must be a number of seconds in (0, 600], got {}",
            args.seconds
        )));
    }
    let report = crate::bench::run_bench(args.seconds, args.filter.as_deref())
        .context("starting the thread pools")?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).context("formatting the bench report")?
        );
    } else {
        print!("{}", crate::bench::report_text(&report));
    }
    Ok(())
}

/// A scene file (JSON or RON), or a CSV of `t,μ` rows on the default scene's other settings.
/// The method `--method` names, or the error that says what it may be.
fn method_arg(name: &str) -> Result<Method, CliError> {
    Method::from_name(name)
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("--method: {error}")))
}

fn load_scene_or_csv(path: &std::path::Path) -> anyhow::Result<SceneFile> {
    let base = Preset::default_file()?;
    Ok(nullscope_core::csv::load_scene_or_csv(path, &base)?)
}

/// [`load_scene_or_csv`], with a renderer's majorant segments in place of the scene's majorant
/// when `majorant` names their CSV.
fn load_with_majorant(
    path: &std::path::Path,
    majorant: Option<&std::path::Path>,
) -> anyhow::Result<SceneFile> {
    let mut file = load_scene_or_csv(path)?;
    if let Some(segments_path) = majorant {
        let text = std::fs::read_to_string(segments_path)
            .with_context(|| format!("--majorant: {}", segments_path.display()))?;
        let segments = nullscope_core::csv::parse_segments_csv(&text, file.length)
            .with_context(|| format!("--majorant: {}", segments_path.display()))?;
        file.majorant = nullscope_core::MajorantSpec::Segments(segments);
    }
    Ok(file)
}

/// `nullscope run`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let scene_path = args.scene.display().to_string();
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref())
        .and_then(|file| Scene::new(file).map_err(anyhow::Error::from))
        .map_err(CliError::bad_input)?;
    let method = method_arg(&args.method)?;
    if args.walks == 0 {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--walks: must be at least 1"
        )));
    }
    if args.samples.is_some() && method.info().family != Family::FreePath {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--samples: method `{method}` estimates transmittance and samples no distance; use a \
             free-path method"
        )));
    }
    let options = RunOptions {
        cap: args.cap,
        allow_bias: args.allow_bias,
        settings: args.settings.clone(),
    };
    let mut writer = match &args.samples {
        Some(path) => {
            let file = File::create(path)
                .with_context(|| format!("{}: cannot create the samples file", path.display()))?;
            let mut writer = BufWriter::new(file);
            let header = if scene.is_chromatic() {
                "walk,distance,weight_r,weight_g,weight_b,event"
            } else {
                "distance,weight,event"
            };
            writeln!(writer, "{header}").context("writing samples")?;
            Some(writer)
        }
        None => None,
    };
    let mut write_error: Option<std::io::Error> = None;
    let mut sink = |walk_index: u64, sample: Sample<'_>| {
        if write_error.is_some() {
            return;
        }
        let Some(writer) = writer.as_mut() else {
            return;
        };
        let written = match sample {
            Sample::Grey(sample) => writeln!(
                writer,
                "{},{},{}",
                sample.distance,
                sample.weight,
                sample.event.name()
            ),
            // A method run once per channel gives a sample per channel: the walk column groups
            // them.
            Sample::Spectral(sample) => writeln!(
                writer,
                "{walk_index},{},{},{},{},{}",
                sample.distance,
                sample.weights[0],
                sample.weights[1],
                sample.weights[2],
                sample.event.name()
            ),
        };
        if let Err(error) = written {
            write_error = Some(error);
        }
    };
    // Ctrl-C stops the run: the walks done so far are reported, marked interrupted.
    let stop = interrupt_flag();
    let progress = Progress::new(args.walks);
    let show = |done: u64| progress.show(done);
    let control = RunControl {
        stop: Some(stop),
        progress: progress
            .bar
            .as_ref()
            .map(|_| &show as &(dyn Fn(u64) + Sync)),
    };
    let run_all = |sink: Option<SampleSink<'_>>| {
        run_report(
            &scene, method, &options, args.walks, args.seed, sink, control,
        )
    };
    let has_samples = args.samples.is_some();
    let result = match args.threads {
        Some(threads) => {
            if !(1..=MAX_THREADS).contains(&threads) {
                let cores = std::thread::available_parallelism().map_or(1, usize::from);
                return Err(CliError::bad_input(anyhow::anyhow!(
                    "--threads: must be between 1 and {MAX_THREADS}, got {threads} (this machine \
                     has {cores} cores)"
                )));
            }
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .context("starting the thread pool")?;
            pool.install(|| run_all(has_samples.then_some(&mut sink as _)))
        }
        None => run_all(has_samples.then_some(&mut sink as _)),
    };
    progress.finish();
    let (report, _accumulator) =
        result.map_err(|error| CliError::bad_input(anyhow::anyhow!("{scene_path}: {error}")))?;
    if let Some(error) = write_error {
        return Err(anyhow::Error::new(error).context("writing samples").into());
    }
    if let Some(mut writer) = writer {
        writer.flush().context("writing samples")?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).context("formatting the report")?
        );
    } else {
        print!("{}", report_text(&report));
    }
    if !args.json {
        for warning in &report.warnings {
            eprintln!("warning: {warning}");
        }
    }
    if report.interrupted {
        return Err(CliError {
            status: EXIT_INTERRUPTED,
            error: anyhow::anyhow!(
                "interrupted after {} of {} walks; the result above is theirs",
                report.walks,
                args.walks
            ),
        });
    }
    Ok(())
}

/// `nullscope compare`.
pub fn compare(args: &CompareArgs) -> Result<(), CliError> {
    let scene_path = args.scene.display().to_string();
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref())
        .and_then(|file| Scene::new(file).map_err(anyhow::Error::from))
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{scene_path}: {error:#}")))?;
    if args.walks == 0 {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--walks: must be at least 1"
        )));
    }
    let options = RunOptions {
        cap: args.cap,
        allow_bias: true,
        settings: MethodSettings::default(),
    };
    let stop = interrupt_flag();
    let control = RunControl {
        stop: Some(stop),
        progress: None,
    };
    let shown = std::io::stderr().is_terminal() && !args.json;
    let comparison =
        nullscope_core::compare::compare(&scene, &options, args.walks, args.seed, control, |row| {
            if shown {
                eprintln!("{}: done", row.method);
            }
        });
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&comparison).context("formatting the comparison")?
        );
    } else {
        print!("{}", compare_text(&comparison));
    }
    if comparison.interrupted {
        return Err(CliError {
            status: EXIT_INTERRUPTED,
            error: anyhow::anyhow!("interrupted; the rows above are of the methods that ran"),
        });
    }
    Ok(())
}

/// `nullscope sweep`.
pub fn sweep(args: &SweepArgs) -> Result<(), CliError> {
    let scene_path = args.scene.display().to_string();
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref())
        .and_then(|file| Scene::new(file).map_err(anyhow::Error::from))
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{scene_path}: {error:#}")))?;
    let method = method_arg(&args.method)?;
    if args.walks == 0 {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--walks: must be at least 1"
        )));
    }
    if !(args.crossing_weight.is_finite() && args.crossing_weight >= 0.0) {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--crossing-weight: must be a finite number ≥ 0, got {}",
            args.crossing_weight
        )));
    }
    let settings = nullscope_core::sweep::SweepSettings {
        options: RunOptions {
            cap: args.cap,
            allow_bias: true,
            settings: MethodSettings::default(),
        },
        walks: args.walks,
        crossing_weight: args.crossing_weight,
    };
    let control = RunControl {
        stop: Some(interrupt_flag()),
        progress: None,
    };
    let sweep = nullscope_core::sweep::sweep(&scene, method, &settings, control, |_, _| {})
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{scene_path}: {error}")))?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&sweep).context("formatting the sweep")?
        );
    } else {
        print!("{}", sweep_text(&sweep));
    }
    Ok(())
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

/// The flag that Ctrl-C sets, with the handler installed on first use. A second Ctrl-C ends the
/// process at once.
fn interrupt_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        // Without a handler (a platform that refuses one), Ctrl-C ends the run as it always did.
        let _ = ctrlc::set_handler(|| {
            if STOP.swap(true, Ordering::SeqCst) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
        });
    });
    &STOP
}

/// A progress bar on stderr (walks done, rate, time left), only when stderr is a terminal, so
/// that `--json` and redirected output stay as they are.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    /// Walks below which no bar is drawn: such runs end before one would be seen.
    const MIN_WALKS: u64 = 10_000;

    fn new(walks: u64) -> Self {
        let shown = std::io::stderr().is_terminal() && walks >= Self::MIN_WALKS;
        let bar = shown.then(|| {
            let bar = indicatif::ProgressBar::new(walks);
            let style = indicatif::ProgressStyle::with_template(
                "{bar:40} {human_pos}/{human_len} walks  {per_sec}  {eta} left  (Ctrl-C stops)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar
        });
        Self { bar }
    }

    fn show(&self, done: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(done);
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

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
