#![forbid(unsafe_code)]
//! The command line's arguments: clap's definitions of every command, with a flag for every
//! method's every setting on `nullscope run`.

use std::path::PathBuf;

use clap::{CommandFactory, Parser, Subcommand};

use super::error::CliError;
use nullscope_core::describe::{MethodSettings, OptionKind};
use nullscope_core::methods::Method;
use nullscope_core::walker::DEFAULT_WALK_CAP;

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
    /// Judge another tracker's samples against the scene's exact answer, and name the bug when
    /// they fail: exit status 0 on pass, 3 on fail.
    Check(CheckArgs),
    /// Read an OpenVDB file and write its grid as a Mitsuba `.vol` (the child process that reads
    /// `.vdb` files for the others, so that a damaged file cannot bring them down).
    #[command(hide = true)]
    VdbToVol(VdbToVolArgs),
}

/// Arguments of `nullscope vdb-to-vol`.
#[derive(Debug, clap::Args)]
pub struct VdbToVolArgs {
    /// The OpenVDB file.
    pub input: PathBuf,
    /// The `.vol` to write.
    pub output: PathBuf,
    /// The float grid to read (default `density`).
    #[arg(long)]
    pub grid: Option<String>,
    /// The most bytes the grid's values may take.
    #[arg(long)]
    pub max_bytes: u64,
}

/// What `--quantity` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum QuantityArg {
    /// `T(L)`, the transmittance of the ray.
    Transmittance,
    /// `L_ss`, the light scattered once (scenes with a light).
    Lss,
}

/// Arguments of `nullscope check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The scene file (.json, .ron, a .csv of `t,μ` rows, or a density grid (.vol, .vdb) with `--ray`).
    pub scene: PathBuf,
    /// The samples: `distance,weight,event` rows, `walk,distance,weight_r,weight_g,weight_b,event`
    /// rows for a chromatic medium, or one `estimate` per row (the forms `nullscope run
    /// --samples` writes).
    #[arg(required_unless_present_any = ["grade", "trace"])]
    pub samples: Option<PathBuf>,
    /// Check every .csv file in a folder, one row per file.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["samples", "trace"])]
    pub grade: Option<PathBuf>,
    /// Check a trace of walks, event by event (`walk,t,event[,u,sigma_maj,sigma_t,weight]` CSV,
    /// or JSON lines): every event that the scene contradicts.
    #[arg(long, value_name = "TRACE", conflicts_with = "samples")]
    pub trace: Option<PathBuf>,
    /// What `estimate` rows estimate (default: the method's quantity, else transmittance).
    #[arg(long, value_enum)]
    pub quantity: Option<QuantityArg>,
    /// The method the samples follow: their variance is checked against its closed form.
    #[arg(long, short)]
    pub method: Option<String>,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,
    /// A ray through a density grid, when the scene is a volume file (.vol).
    #[command(flatten)]
    pub volume: VolumeArgs,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `nullscope sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scene file (.json, .ron, a .csv of `t,μ` rows, or a density grid (.vol, .vdb) with `--ray`).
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
    /// A ray through a density grid, when the scene is a volume file (.vol).
    #[command(flatten)]
    pub volume: VolumeArgs,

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
    /// The scene file (.json, .ron, a .csv of `t,μ` rows, or a density grid (.vol, .vdb) with `--ray`).
    pub scene: PathBuf,
    /// Walks per method.
    #[arg(long, short = 'n', default_value_t = 100_000)]
    pub walks: u64,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,
    /// A ray through a density grid, when the scene is a volume file (.vol).
    #[command(flatten)]
    pub volume: VolumeArgs,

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

/// A ray through a density grid: the scene, when it is a volume file (`.vol`, `.vdb`), is the grid's
/// density along the ray, exactly (cubic between voxel-centre planes).
#[derive(Debug, Default, clap::Args)]
pub struct VolumeArgs {
    /// The ray through the grid, in the grid's world space: from the first point to the second,
    /// clipped to the grid's box (`--ray X0,Y0,Z0:X1,Y1,Z1`).
    #[arg(long, value_name = "X0,Y0,Z0:X1,Y1,Z1", allow_hyphen_values = true)]
    pub ray: Option<String>,
    /// The majorant along the ray, as renderers build it: `grid` (pbrt-v4's majorant grid of
    /// N³ cells, walked by a DDA), `global` (the grid's largest value, as Mitsuba 3 uses) or
    /// `fitted` (nullscope's own cells along the ray).
    #[arg(long, value_enum, default_value_t = VolumeMajorantArg::Grid)]
    pub volume_majorant: VolumeMajorantArg,
    /// Cells per axis of the majorant grid (`--volume-majorant grid`), or cells along the ray
    /// (`fitted`).
    #[arg(long, value_name = "N", default_value_t = 16)]
    pub majorant_grid: usize,
    /// A factor on the grid's density (a renderer's `scale`).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub density_scale: f64,
    /// The most memory the grid's values may take, in MiB.
    #[arg(long, value_name = "MIB", default_value_t = 4096)]
    pub max_grid_mb: u64,
    /// The float grid of an OpenVDB file to read (default `density`).
    #[arg(long, value_name = "NAME")]
    pub grid: Option<String>,
}

/// What `--volume-majorant` names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum VolumeMajorantArg {
    /// pbrt-v4's majorant grid of N³ cells over the box, walked by a 3D DDA.
    #[default]
    Grid,
    /// The grid's largest value along the whole ray (Mitsuba 3).
    Global,
    /// nullscope's grid of N equal cells along the ray, fitted to the density.
    Fitted,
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
    /// Open the A/B window: the scene under two majorants or with two methods, side by side on
    /// the same walks (`tight-loose`, the default, or `delta-ratio`).
    #[arg(long, value_name = "PAIR", num_args = 0..=1, default_missing_value = "tight-loose")]
    pub side_by_side: Option<String>,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,
    /// A ray through a density grid, when the scene is a volume file (.vol).
    #[command(flatten)]
    pub volume: VolumeArgs,
    /// Write the plot and the histogram as a PNG after `--after` seconds, then close: a figure
    /// for slides from a script.
    #[arg(long, value_name = "OUT.png")]
    pub export_png: Option<PathBuf>,
    /// Replay a trace of walks (`walk,t,event[,u,sigma_maj,sigma_t,weight]` CSV, or JSON
    /// lines) in the animation, with what the scene contradicts marked.
    #[arg(long, value_name = "TRACE")]
    pub trace: Option<PathBuf>,
    /// Seconds before `--export-png` takes its picture.
    #[arg(long, default_value_t = 3.0, value_name = "SECONDS")]
    pub after: f64,
    /// With a density grid: start the volume panel on its cost map (the tightness ∫μt/∫μmaj of
    /// one ray per pixel) rather than its density.
    #[arg(long)]
    pub cost_map: bool,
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
    pub fn startup(&self) -> Result<crate::app::Startup, CliError> {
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
            side_by_side: match self.side_by_side.as_deref() {
                None => None,
                Some("tight-loose") => Some(crate::app::side_by_side::TIGHT_AGAINST_LOOSE),
                Some("delta-ratio") => Some(crate::app::side_by_side::DELTA_AGAINST_RATIO),
                Some(other) => {
                    return Err(CliError::bad_input(anyhow::anyhow!(
                        "--side-by-side: must be tight-loose or delta-ratio, got {other}"
                    )));
                }
            },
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
    pub fn view(&self) -> Result<crate::app::StartView, CliError> {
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
    /// The scene file (.json, .ron, a .csv of `t,μ` rows, or a density grid (.vol, .vdb) with `--ray`).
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
    /// Write one CSV row per walk: `distance,weight,event` for a free-path method
    /// (`walk,distance,weight_r,weight_g,weight_b,event` on chromatic media), `estimate` for the
    /// others; `nullscope check` reads both.
    #[arg(long, value_name = "FILE.csv")]
    pub samples: Option<PathBuf>,
    /// A renderer's majorant segments (a CSV of `t_min,t_max,sigma_maj` rows) in place of the
    /// scene's majorant.
    #[arg(long, value_name = "SEGMENTS.csv")]
    pub majorant: Option<PathBuf>,
    /// A ray through a density grid, when the scene is a volume file (.vol).
    #[command(flatten)]
    pub volume: VolumeArgs,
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
pub fn method_settings(matches: &clap::ArgMatches) -> MethodSettings {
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

/// The method `--method` names, or the error that says what it may be.
pub fn method_arg(name: &str) -> Result<Method, CliError> {
    Method::from_name(name)
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("--method: {error}")))
}
