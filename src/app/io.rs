#![forbid(unsafe_code)]
//! Writing scenes in JSON or RON (reading them, and CSV profiles, is the core's). Every write is
//! atomic: a crash or a full disk mid-save leaves the old file whole.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use nullscope_core::{SceneFile, SceneFormat};

/// Writes `file` to `path` as JSON or RON, chosen by the extension.
pub fn save_scene(file: &SceneFile, path: &Path) -> Result<(), String> {
    let format = SceneFormat::from_path(path).ok_or_else(|| {
        format!(
            "{}: unknown scene format; use a .json or .ron file",
            path.display()
        )
    })?;
    write_atomically(path, file.to_text(format).as_bytes())
        .map_err(|error| format!("{}: {error}", path.display()))
}

/// Writes `bytes` to a temporary file beside `path`, flushes it to the disk, and renames it over
/// `path`: readers see the old file or the new one, never a part of either.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let temporary = temporary_path(path);
    let written = std::fs::File::create(&temporary).and_then(|mut file| {
        file.write_all(bytes)?;
        file.sync_all()
    });
    match written.and_then(|()| std::fs::rename(&temporary, path)) {
        Ok(()) => Ok(()),
        Err(error) => {
            // Nothing half-written is left behind; the old file was never touched.
            let _ = std::fs::remove_file(&temporary);
            Err(error)
        }
    }
}

/// `.NAME.tmp-PID` in the folder of `path`: the same file system, so the rename is atomic.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(
        || "scene".into(),
        |name| name.to_string_lossy().into_owned(),
    );
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_whole_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("nullscope-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.json");
        write_atomically(&path, b"old").unwrap();
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        // A rename onto a folder fails after the temporary was written: the folder is untouched
        // and the temporary is gone.
        let folder = dir.join("a-folder");
        std::fs::create_dir_all(folder.join("inside")).unwrap();
        assert!(write_atomically(&folder, b"x").is_err());
        assert!(folder.join("inside").is_dir());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(Result::ok)
            .filter(|entry| entry.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(left.is_empty(), "temporaries left: {left:?}");
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
    }
}
