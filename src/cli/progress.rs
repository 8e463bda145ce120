#![forbid(unsafe_code)]
//! What a long run shows and how it stops: a progress bar on a terminal, and Ctrl-C, which ends
//! the run with its partial result.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

use super::error::EXIT_INTERRUPTED;

/// The flag that Ctrl-C sets, with the handler installed on first use. A second Ctrl-C ends the
/// process at once.
pub fn interrupt_flag() -> &'static AtomicBool {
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
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    /// Walks below which no bar is drawn: such runs end before one would be seen.
    const MIN_WALKS: u64 = 10_000;

    /// A bar for a run of `walks` walks (none when stderr is not a terminal, or the run is short).
    pub fn new(walks: u64) -> Self {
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

    /// Whether a bar is drawn.
    pub fn shown(&self) -> bool {
        self.bar.is_some()
    }

    /// Shows `done` walks.
    pub fn show(&self, done: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(done);
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
