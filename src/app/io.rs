#![forbid(unsafe_code)]
//! Writing scenes in JSON or RON (reading them, and CSV profiles, is the core's).

use std::path::Path;

use nullscope_core::{SceneFile, SceneFormat};

/// Writes `file` to `path` as JSON or RON, chosen by the extension.
pub fn save_scene(file: &SceneFile, path: &Path) -> Result<(), String> {
    let format = SceneFormat::from_path(path).ok_or_else(|| {
        format!(
            "{}: unknown scene format; use a .json or .ron file",
            path.display()
        )
    })?;
    std::fs::write(path, file.to_text(format))
        .map_err(|error| format!("{}: {error}", path.display()))
}
