#![forbid(unsafe_code)]
//! The state restored on the next start (the scene, the method, the animation speed), in a file
//! of its own: written atomically, and kept aside, not dropped, when it cannot be read.

use std::path::{Path, PathBuf};

use super::io::write_atomically;
use super::model::Saved;

/// Where the state lives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateFile {
    path: PathBuf,
}

/// What a start found in the state file.
#[derive(Debug)]
pub enum Restored {
    /// No state was saved (a first start).
    Missing,
    /// The state, read back.
    State(Saved),
    /// The file could not be read as a state; it was moved to `kept` (when the move worked).
    Corrupt {
        /// Why it could not be read.
        error: String,
        /// Where the unreadable file now is.
        kept: Option<PathBuf>,
    },
}

impl StateFile {
    /// The state file at `path`.
    pub fn at(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into() }
    }

    /// `state.ron` in the app's data folder (on Linux `$XDG_DATA_HOME/nullscope`, else
    /// `~/.local/share/nullscope`), where there is one.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn default_location() -> Option<Self> {
        eframe::storage_dir("nullscope").map(|folder| Self::at(folder.join("state.ron")))
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads the state. A file that is not a state is renamed to `*.corrupt`, so that nothing
    /// the user made is lost, and the caller says so.
    pub fn load(&self) -> Restored {
        let text = match std::fs::read_to_string(&self.path) {
            Ok(text) => text,
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Restored::Missing,
            Err(error) => return self.corrupt(error.to_string()),
        };
        match ron::from_str::<Saved>(&text) {
            Ok(saved) => Restored::State(saved),
            Err(error) => self.corrupt(error.to_string()),
        }
    }

    fn corrupt(&self, error: String) -> Restored {
        let mut kept = self.path.clone().into_os_string();
        kept.push(".corrupt");
        let kept = PathBuf::from(kept);
        let moved = std::fs::rename(&self.path, &kept).is_ok();
        Restored::Corrupt {
            error,
            kept: moved.then_some(kept),
        }
    }

    /// Writes the state atomically: a crash mid-save leaves the previous state whole.
    pub fn save(&self, saved: &Saved) -> Result<(), String> {
        let text = ron::ser::to_string_pretty(saved, ron::ser::PrettyConfig::default())
            .map_err(|error| error.to_string())?;
        if let Some(folder) = self.path.parent() {
            std::fs::create_dir_all(folder)
                .map_err(|error| format!("{}: {error}", folder.display()))?;
        }
        write_atomically(&self.path, text.as_bytes())
            .map_err(|error| format!("{}: {error}", self.path.display()))
    }
}
