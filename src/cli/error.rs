#![forbid(unsafe_code)]
//! The command line's exit statuses, and the error that carries one.

/// Exit status for bad input: a scene, a method or a setting that cannot be used.
pub const EXIT_BAD_INPUT: u8 = 2;

/// Exit status when a file cannot be written (or another failure that is not the input's).
pub const EXIT_FAILURE: u8 = 1;

/// Exit status of `nullscope check` when the samples fail a check (or, with `--grade`, when
/// a file fails).
pub const EXIT_CHECK_FAILED: u8 = 3;

/// Exit status of a run stopped by Ctrl-C, after its partial result is printed.
pub const EXIT_INTERRUPTED: u8 = 130;

/// An error that the command line reports, with its exit status.
#[derive(Debug)]
pub struct CliError {
    /// 2 for bad input, 1 otherwise.
    pub status: u8,
    /// The error.
    pub error: anyhow::Error,
}

impl CliError {
    /// A failure of the input: exit status 2.
    pub fn bad_input(error: impl Into<anyhow::Error>) -> Self {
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
