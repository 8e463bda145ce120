//! The command line: `nullscope run`, `nullscope methods`, `nullscope bench`, and with no
//! arguments the app.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};

use crate::tracking::methods::{Family, FreePathSample, Method, RunOptions};
use crate::tracking::report::{Report, run_report};
use crate::tracking::scene::load_scene;
use crate::tracking::stats::SampleSink;
use crate::tracking::walker::DEFAULT_WALK_CAP;

/// Exit status for bad input: a scene, a method or a setting that cannot be used.
pub const EXIT_BAD_INPUT: u8 = 2;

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
}

/// Arguments of `nullscope open`.
#[derive(Debug, clap::Args)]
pub struct OpenArgs {
    /// A scene file (.json or .ron), a CSV of `t,μ` rows (.csv), or the name of a preset
    /// (`nullscope open step`).
    pub scene: String,
    /// The method to start with (see `nullscope methods`).
    #[arg(long, short)]
    pub method: Option<String>,
    /// Start accumulating walks ("run many") instead of animating one.
    #[arg(long)]
    pub run_many: bool,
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
    /// Ray-marching step (default L/64).
    #[arg(long)]
    pub step: Option<f64>,
    /// Worker threads (default: all cores, or RAYON_NUM_THREADS).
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
        Self { status: 1, error }
    }
}

/// Parses the process arguments and runs; the binary's `main`.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Run(args)) => run(&args),
        Some(Command::Methods) => {
            print!("{}", methods_text());
            Ok(())
        }
        Some(Command::Bench(args)) => bench(&args),
        Some(Command::Open(args)) => open_scene(&args),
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

/// `nullscope open`: the app on a scene, after checking the scene and the method here, so that
/// bad input gets the same one-line error and exit status as `nullscope run`.
#[cfg(feature = "gui")]
fn open_scene(args: &OpenArgs) -> Result<(), CliError> {
    use crate::app::Startup;
    let method = args
        .method
        .as_deref()
        .map(Method::from_name)
        .transpose()
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{error}")))?;
    let path = std::path::Path::new(&args.scene);
    // Read and checked here, once: bad input is refused before a window opens.
    let scene = if crate::tracking::Preset::find(&args.scene).is_some() && !path.exists() {
        crate::app::StartScene::Preset(args.scene.clone())
    } else {
        let file = crate::app::io::load_scene_or_csv(
            path,
            crate::app::document::Document::default().file(),
        )
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{error}")))?;
        crate::app::StartScene::File {
            file,
            source: path.display().to_string(),
        }
    };
    crate::app::run_with(Startup {
        scene: Some(scene),
        method,
        run_many: args.run_many,
    })
    .map_err(CliError::from)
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
    for family in [Family::FreePath, Family::Transmittance] {
        text.push_str(match family {
            Family::FreePath => "free-path sampling (each also estimates T(L) by its escape):\n",
            Family::Transmittance => "transmittance estimation:\n",
        });
        for method in Method::ALL.iter().filter(|m| m.info().family == family) {
            let info = method.info();
            text.push_str(&format!("  {:<18} {}\n", info.name, info.summary));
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

/// `nullscope run`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let scene_path = args.scene.display().to_string();
    let scene = load_scene(&args.scene).map_err(CliError::bad_input)?;
    let method = Method::from_name(&args.method)
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("--method: {error}")))?;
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
        step: args.step,
        cap: args.cap,
        allow_bias: args.allow_bias,
        ..RunOptions::default()
    };
    let mut writer = match &args.samples {
        Some(path) => {
            let file = File::create(path)
                .with_context(|| format!("{}: cannot create the samples file", path.display()))?;
            let mut writer = BufWriter::new(file);
            writeln!(writer, "distance,weight,event").context("writing samples")?;
            Some(writer)
        }
        None => None,
    };
    let mut write_error: Option<std::io::Error> = None;
    let mut sink = |_walk_index: u64, sample: &FreePathSample| {
        if write_error.is_some() {
            return;
        }
        if let Some(writer) = writer.as_mut()
            && let Err(error) = writeln!(
                writer,
                "{},{},{}",
                sample.distance,
                sample.weight,
                sample.event.name()
            )
        {
            write_error = Some(error);
        }
    };
    let run_all = |sink: Option<SampleSink<'_>>| {
        run_report(&scene, method, &options, args.walks, args.seed, sink)
    };
    let has_samples = args.samples.is_some();
    let result = match args.threads {
        Some(threads) => {
            if threads == 0 {
                return Err(CliError::bad_input(anyhow::anyhow!(
                    "--threads: must be at least 1"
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
    Ok(())
}

fn optional(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_owned(), |v| format!("{v:.6}"))
}

/// The human-readable form of a report.
pub fn report_text(report: &Report) -> String {
    let t = &report.transmittance;
    let deviation = t
        .exact
        .filter(|_| t.std_error > 0.0)
        .map(|exact| format!("  ({:+.2}σ)", (t.estimate - exact) / t.std_error))
        .unwrap_or_default();
    format!(
        "scene      {}\nmethod     {}   walks {}   seed {}\n\
         T(L)       {:.6} ± {:.6}   exact {}{deviation}\n\
         variance   {:.6}   exact {}\n\
         tentative  {:.4} per walk   expected {}\n\
         lookups    {:.4} per walk   expected {}\n\
         majorant   ∫μ̄ = {:.4}   efficiency ∫μt/∫μ̄ = {:.4}   {}\n\
         speed      {:.3e} walks/s ({:.3} s)\n",
        report.scene,
        report.method,
        report.walks,
        report.seed,
        t.estimate,
        t.std_error,
        optional(t.exact),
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
