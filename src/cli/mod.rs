#![forbid(unsafe_code)]
//! The command line: `nullscope run`, `methods`, `bench`, `open`, `lesson`, `compare`, `sweep`,
//! `link` and `check`, and with no arguments the app. Its arguments are `args.rs`'s, the commands
//! `commands.rs`'s, their text output `text.rs`'s, the progress bar and Ctrl-C `progress.rs`'s,
//! and the exit statuses `error.rs`'s.

mod args;
mod commands;
mod error;
mod progress;
mod text;

use std::process::ExitCode;

use clap::FromArgMatches;

pub use args::{
    BenchArgs, CheckArgs, Cli, Command, CompareArgs, LessonArgs, LinkArgs, MAX_THREADS, OpenArgs,
    RunArgs, SweepArgs, command, method_settings_args,
};
pub use commands::{bench, check, compare, link, run, sweep};
pub use error::{CliError, EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_FAILURE, EXIT_INTERRUPTED};
pub use text::{
    check_text, compare_text, grade_text, methods_text, report_text, sweep_text, trace_text,
};

use args::method_settings;
use commands::{open_app, open_lesson, open_scene};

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
        Some(Command::Check(args)) => check(&args),
        Some(Command::VdbToVol(args)) => crate::vdb_child::vdb_to_vol(
            &args.input,
            &args.output,
            args.grid.as_deref(),
            args.max_bytes,
        )
        .map_err(|error| CliError::bad_input(anyhow::anyhow!(error))),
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
