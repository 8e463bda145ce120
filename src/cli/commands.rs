#![forbid(unsafe_code)]
//! The commands: each reads its arguments, asks the core, and prints the result as text or JSON.

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};

use anyhow::Context as _;

use nullscope_core::describe::MethodSettings;
use nullscope_core::methods::{Family, RunOptions};
use nullscope_core::report::run_report;
use nullscope_core::scene::{Preset, Scene, SceneFile};
use nullscope_core::stats::{RunControl, Sample, SampleSink};

use super::args::{
    BenchArgs, CheckArgs, CompareArgs, LessonArgs, LinkArgs, MAX_THREADS, OpenArgs, QuantityArg,
    RunArgs, SweepArgs, VolumeArgs, VolumeMajorantArg, method_arg,
};
use super::error::{CliError, EXIT_CHECK_FAILED, EXIT_INTERRUPTED};
use super::progress::{Progress, interrupt_flag};
use super::text::{
    GradeRow, check_text, compare_text, grade_text, majorants_text, report_text, sweep_text,
    trace_text,
};

/// `nullscope` with no command: the app on the restored state.
#[cfg(feature = "gui")]
pub fn open_app() -> Result<(), CliError> {
    crate::app::run_with(crate::app::Startup::default()).map_err(CliError::from)
}

/// `nullscope link`: the link of a scene (a file, a CSV or a preset) and a method, on stdout.
pub fn link(args: &LinkArgs) -> Result<(), CliError> {
    let path = std::path::Path::new(&args.scene);
    let file = match Preset::find(&args.scene).filter(|_| !path.exists()) {
        Some(preset) => preset
            .file()
            .map_err(|error| anyhow::anyhow!("{}: {error}", args.scene)),
        None => load_with_majorant(path, None, &VolumeArgs::default()),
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
pub fn open_scene(args: &OpenArgs) -> Result<(), CliError> {
    use crate::app::Startup;
    let mut startup = args.startup()?;
    if let Some(path) = &args.trace {
        let trace = read_bounded(path)
            .and_then(|text| {
                nullscope_core::check::Trace::parse(&text).map_err(|error| error.to_string())
            })
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("{}: {error}", path.display())))?;
        // The file's name: the controls and the notice have room for it, not for a path.
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |name| name.to_string_lossy().into_owned(),
        );
        startup.replay = Some((trace, name));
    }
    let path = std::path::Path::new(&args.scene);
    // A shared link (`nullscope:#scene=1.…`, or a web address with that fragment).
    if args.scene.contains(nullscope_core::link::LINK_KEY) && !path.exists() {
        let link = nullscope_core::link::SceneLink::parse(&args.scene)
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("{error}")))?;
        Scene::new(link.scene.clone())
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("the link's scene: {error}")))?;
        if let Some(name) = &link.method {
            nullscope_core::Method::from_name(name)
                .map_err(|error| CliError::bad_input(anyhow::anyhow!("the link: {error}")))?;
        }
        return crate::app::run_with(Startup {
            link: Some(link),
            ..startup
        })
        .map_err(CliError::from);
    }
    // A density grid: read and its ray checked here; the volume panel opens on them.
    if nullscope_core::volume::is_volume_path(path) {
        let _checked =
            load_with_majorant(path, args.majorant.as_deref(), &args.volume).map_err(|error| {
                CliError::bad_input(anyhow::anyhow!("{}: {error:#}", path.display()))
            })?;
        let mut volume = start_volume(path, &args.volume).map_err(CliError::bad_input)?;
        volume.cost_map = args.cost_map;
        return crate::app::run_with(Startup {
            volume: Some(volume),
            ..startup
        })
        .map_err(CliError::from);
    }
    // Read and checked here, once: bad input is refused before a window opens.
    let scene = if Preset::find(&args.scene).is_some() && !path.exists() {
        crate::app::StartScene::Preset(args.scene.clone())
    } else {
        let file = load_with_majorant(path, args.majorant.as_deref(), &args.volume)
            .map_err(CliError::bad_input)?;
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
pub fn open_lesson(args: &LessonArgs) -> Result<(), CliError> {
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

/// `nullscope lesson`, in a build without the app: an error that says so.
#[cfg(not(feature = "gui"))]
pub fn open_lesson(args: &LessonArgs) -> Result<(), CliError> {
    // Checked anyway: a lecturer can validate a lesson file with this build.
    nullscope_core::lesson::load_lesson(&args.lesson)
        .map_err(|error| CliError::bad_input(anyhow::Error::new(error)))?;
    Err(CliError::bad_input(anyhow::anyhow!(
        "this build has no app (feature `gui` is off); the lesson is valid"
    )))
}

/// `nullscope open`, in a build without the app: an error that says so.
#[cfg(not(feature = "gui"))]
pub fn open_scene(_args: &OpenArgs) -> Result<(), CliError> {
    Err(CliError::bad_input(anyhow::anyhow!(
        "this build has no app (feature `gui` is off); use `nullscope run`"
    )))
}

/// `nullscope` with no command, in a build without the app: the help, and why.
#[cfg(not(feature = "gui"))]
pub fn open_app() -> Result<(), CliError> {
    use clap::CommandFactory as _;
    super::args::Cli::command()
        .print_help()
        .context("printing help")?;
    println!("\n\nThis build has no app (feature `gui` is off); use `nullscope run`.");
    Ok(())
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

/// A scene file (JSON or RON), a CSV of `t,μ` rows on the default scene's other settings, or
/// a ray through a density grid (`.vol` with `--ray`).
fn load_scene_or_csv(path: &std::path::Path, volume: &VolumeArgs) -> anyhow::Result<SceneFile> {
    let base = Preset::default_file()?;
    if nullscope_core::volume::is_volume_path(path) {
        return load_volume_ray(path, volume, &base);
    }
    if volume.ray.is_some() {
        anyhow::bail!(
            "--ray: {} is not a density grid; --ray takes a ray through a volume file (.vol, \
             .vdb)",
            path.display()
        );
    }
    Ok(nullscope_core::csv::load_scene_or_csv(path, &base)?)
}

/// The grid of a volume file: a `.vdb` read in a child process ([`crate::vdb_child`]), a
/// `.vol` here.
pub(crate) fn load_grid(
    path: &std::path::Path,
    grid_name: Option<&str>,
    max_bytes: u64,
) -> anyhow::Result<nullscope_core::grid::DensityGrid> {
    if nullscope_core::volume::is_vdb_path(path) {
        return crate::vdb_child::load_vdb_isolated(path, grid_name, max_bytes)
            .map_err(|error| anyhow::anyhow!(error));
    }
    Ok(nullscope_core::volume::load_vol(path, max_bytes)?)
}

/// The scene along `--ray` through the grid of a volume file.
fn load_volume_ray(
    path: &std::path::Path,
    volume: &VolumeArgs,
    base: &SceneFile,
) -> anyhow::Result<SceneFile> {
    let Some(ray_text) = &volume.ray else {
        anyhow::bail!(
            "{}: a density grid needs a ray through it: --ray X0,Y0,Z0:X1,Y1,Z1 (in the grid's \
             world space)",
            path.display()
        );
    };
    let ray = nullscope_core::grid::Ray::parse(ray_text).context("--ray")?;
    let max_bytes = volume.max_grid_mb.saturating_mul(1 << 20);
    let grid = load_grid(path, volume.grid.as_deref(), max_bytes)?;
    let majorant = volume_majorant(volume);
    let ray =
        nullscope_core::volume::scene_of_ray(&grid, &ray, volume.density_scale, majorant, base)
            .with_context(|| format!("{}", path.display()))?;
    Ok(ray.file)
}

/// The grid of a volume file, with `--ray` and the majorant asked for, for the app's volume
/// window.
#[cfg(feature = "gui")]
fn start_volume(
    path: &std::path::Path,
    volume: &VolumeArgs,
) -> anyhow::Result<crate::app::StartVolume> {
    let ray = nullscope_core::grid::Ray::parse(volume.ray.as_deref().unwrap_or_default())
        .context("--ray")?;
    let max_bytes = volume.max_grid_mb.saturating_mul(1 << 20);
    let grid = load_grid(path, volume.grid.as_deref(), max_bytes)?;
    Ok(crate::app::StartVolume {
        grid: std::sync::Arc::new(grid),
        name: path.file_name().map_or_else(
            || path.display().to_string(),
            |name| name.to_string_lossy().into_owned(),
        ),
        ray,
        majorant: volume_majorant(volume),
        scale: volume.density_scale,
        cost_map: false,
    })
}

/// The majorant `--volume-majorant` and `--majorant-grid` name.
fn volume_majorant(volume: &VolumeArgs) -> nullscope_core::volume::VolumeMajorant {
    use nullscope_core::volume::VolumeMajorant;
    match volume.volume_majorant {
        VolumeMajorantArg::Grid => VolumeMajorant::Grid(volume.majorant_grid),
        VolumeMajorantArg::Global => VolumeMajorant::Global,
        VolumeMajorantArg::Fitted => VolumeMajorant::Fitted(volume.majorant_grid),
    }
}

/// [`load_scene_or_csv`], with a renderer's majorant segments in place of the scene's majorant
/// when `majorant` names their CSV.
fn load_with_majorant(
    path: &std::path::Path,
    majorant: Option<&std::path::Path>,
    volume: &VolumeArgs,
) -> anyhow::Result<SceneFile> {
    let mut file = load_scene_or_csv(path, volume)?;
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
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref(), &args.volume)
        .and_then(|file| Scene::new(file).map_err(anyhow::Error::from))
        .map_err(CliError::bad_input)?;
    let method = method_arg(&args.method)?;
    if args.walks == 0 {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "--walks: must be at least 1"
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
            let header = if method.info().family != Family::FreePath {
                "estimate"
            } else if scene.is_chromatic() {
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
            Sample::Estimate(estimate) => writeln!(writer, "{estimate}"),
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
        progress: progress.shown().then_some(&show as &(dyn Fn(u64) + Sync)),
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
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref(), &args.volume)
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
    let majorants = if nullscope_core::volume::is_volume_path(&args.scene) {
        Some(volume_majorants(&args.scene, &args.volume).map_err(CliError::bad_input)?)
    } else {
        None
    };
    if args.json {
        let mut value = serde_json::to_value(&comparison).context("formatting the comparison")?;
        if let (Some(rows), Some(object)) = (&majorants, value.as_object_mut()) {
            object.insert(
                "majorants".to_owned(),
                serde_json::to_value(rows).context("formatting the majorants")?,
            );
        }
        println!("{value}");
    } else {
        print!("{}", compare_text(&comparison));
        if let Some(rows) = &majorants {
            print!("{}", majorants_text(rows));
        }
    }
    if comparison.interrupted {
        return Err(CliError {
            status: EXIT_INTERRUPTED,
            error: anyhow::anyhow!("interrupted; the rows above are of the methods that ran"),
        });
    }
    Ok(())
}

/// The majorants renderers build along `--ray` through the grid of `path`, side by side: the
/// global maximum, the majorant grid at `--majorant-grid` and at four times as many cells per
/// axis, and the ray's own fitted cells.
fn volume_majorants(
    path: &std::path::Path,
    volume: &VolumeArgs,
) -> anyhow::Result<Vec<nullscope_core::volume::MajorantRow>> {
    use nullscope_core::volume::VolumeMajorant;
    let ray_text = volume.ray.as_deref().unwrap_or_default();
    let ray = nullscope_core::grid::Ray::parse(ray_text).context("--ray")?;
    let max_bytes = volume.max_grid_mb.saturating_mul(1 << 20);
    let grid = load_grid(path, volume.grid.as_deref(), max_bytes)?;
    let cells = volume.majorant_grid.max(1);
    let finer = (cells * 4).min(nullscope_core::grid::MAX_MAJORANT_RESOLUTION);
    let mut structures = vec![VolumeMajorant::Global, VolumeMajorant::Grid(cells)];
    if finer > cells {
        structures.push(VolumeMajorant::Grid(finer));
    }
    structures.push(VolumeMajorant::Fitted(32));
    let base = Preset::default_file()?;
    Ok(nullscope_core::volume::compare_majorants(
        &grid,
        &ray,
        volume.density_scale,
        &structures,
        &base,
    )?)
}

/// `nullscope sweep`.
pub fn sweep(args: &SweepArgs) -> Result<(), CliError> {
    let scene_path = args.scene.display().to_string();
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref(), &args.volume)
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

/// `nullscope check`: one samples file against the scene, or with `--grade` every CSV of a
/// folder.
pub fn check(args: &CheckArgs) -> Result<(), CliError> {
    use nullscope_core::check::{
        CheckOptions, Quantity, Samples, Trace, Verdict, check_samples, check_trace,
    };
    let scene_path = args.scene.display().to_string();
    let scene = load_with_majorant(&args.scene, args.majorant.as_deref(), &args.volume)
        .and_then(|file| Scene::new(file).map_err(anyhow::Error::from))
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{scene_path}: {error:#}")))?;
    let options = CheckOptions {
        quantity: args.quantity.map(|quantity| match quantity {
            QuantityArg::Transmittance => Quantity::Transmittance,
            QuantityArg::Lss => Quantity::SingleScattering,
        }),
        method: args.method.as_deref().map(method_arg).transpose()?,
        run: RunOptions {
            allow_bias: true,
            ..RunOptions::default()
        },
    };
    let check_file =
        |path: &std::path::Path| -> Result<nullscope_core::check::CheckReport, String> {
            let text = read_bounded(path)?;
            let samples = Samples::parse(&text).map_err(|error| error.to_string())?;
            check_samples(&scene, &samples, &options).map_err(|error| error.to_string())
        };
    if let Some(path) = &args.trace {
        let report = read_bounded(path)
            .and_then(|text| Trace::parse(&text).map_err(|error| error.to_string()))
            .and_then(|trace| {
                check_trace(&scene, &trace, &options).map_err(|error| error.to_string())
            })
            .map_err(|error| CliError::bad_input(anyhow::anyhow!("{}: {error}", path.display())))?;
        print_report(args.json, &report, trace_text)?;
        if report.verdict == Verdict::Fail {
            return Err(CliError {
                status: EXIT_CHECK_FAILED,
                error: anyhow::anyhow!(
                    "{}: the scene contradicts {} event(s)",
                    path.display(),
                    report.contradictions.len()
                ),
            });
        }
        return Ok(());
    }
    if let Some(folder) = &args.grade {
        let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(folder)
            .with_context(|| format!("{}: cannot read the folder", folder.display()))
            .map_err(CliError::bad_input)?
            .filter_map(|entry| entry.ok().map(|entry| entry.path()))
            .filter(|path| {
                path.extension()
                    .is_some_and(|extension| extension.eq_ignore_ascii_case("csv"))
            })
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(CliError::bad_input(anyhow::anyhow!(
                "{}: no .csv file to grade",
                folder.display()
            )));
        }
        let rows: Vec<GradeRow> = files
            .iter()
            .map(|path| GradeRow {
                file: path
                    .file_name()
                    .map_or_else(String::new, |name| name.to_string_lossy().into_owned()),
                result: check_file(path),
            })
            .collect();
        if args.json {
            let table: Vec<serde_json::Value> = rows.iter().map(GradeRow::to_json).collect();
            println!(
                "{}",
                serde_json::to_string(&serde_json::json!({ "files": table }))
                    .context("formatting the grades")?
            );
        } else {
            print!("{}", grade_text(&rows));
        }
        let failed = rows.iter().filter(|row| !row.passed()).count();
        if failed > 0 {
            return Err(CliError {
                status: EXIT_CHECK_FAILED,
                error: anyhow::anyhow!("{failed} of {} file(s) fail", rows.len()),
            });
        }
        return Ok(());
    }
    let Some(path) = &args.samples else {
        return Err(CliError::bad_input(anyhow::anyhow!(
            "give a samples file, or --grade DIR"
        )));
    };
    let report = check_file(path)
        .map_err(|error| CliError::bad_input(anyhow::anyhow!("{}: {error}", path.display())))?;
    print_report(args.json, &report, check_text)?;
    if report.verdict == Verdict::Fail {
        let failed = report.checks.iter().filter(|check| !check.passed).count();
        return Err(CliError {
            status: EXIT_CHECK_FAILED,
            error: anyhow::anyhow!(
                "{}: {failed} of {} check(s) fail",
                path.display(),
                report.checks.len()
            ),
        });
    }
    Ok(())
}

/// The most bytes `check` and `open --trace` read from one file: 20 million rows of samples are
/// under 1 GB.
const MAX_FILE_BYTES: u64 = 1 << 30;

/// A file's text, refused before it is read when it is larger than [`MAX_FILE_BYTES`].
fn read_bounded(path: &std::path::Path) -> Result<String, String> {
    let size = std::fs::metadata(path)
        .map_err(|error| format!("cannot read it: {error}"))?
        .len();
    if size > MAX_FILE_BYTES {
        return Err(format!(
            "{} MB, more than the {} MB that one check reads: check a part of it",
            size >> 20,
            MAX_FILE_BYTES >> 20
        ));
    }
    std::fs::read_to_string(path).map_err(|error| format!("cannot read it: {error}"))
}

/// Prints a report: one JSON object with `--json`, else its text.
fn print_report<T: serde::Serialize>(
    json: bool,
    report: &T,
    text: impl FnOnce(&T) -> String,
) -> Result<(), CliError> {
    if json {
        println!(
            "{}",
            serde_json::to_string(report).context("formatting the report")?
        );
    } else {
        print!("{}", text(report));
    }
    Ok(())
}
