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

/// `image` as PNG bytes (8-bit RGBA).
pub fn png_bytes(image: &egui::ColorImage) -> Result<Vec<u8>, String> {
    let [width, height] = image.size;
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|error| error.to_string())?;
    let rgba: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|pixel| pixel.to_srgba_unmultiplied())
        .collect();
    writer
        .write_image_data(&rgba)
        .map_err(|error| error.to_string())?;
    writer.finish().map_err(|error| error.to_string())?;
    Ok(bytes)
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

    #[test]
    fn a_png_reads_back_with_its_size_and_pixels() {
        let image = egui::ColorImage::new(
            [3, 2],
            vec![
                egui::Color32::RED,
                egui::Color32::GREEN,
                egui::Color32::BLUE,
                egui::Color32::WHITE,
                egui::Color32::BLACK,
                egui::Color32::from_rgb(10, 20, 30),
            ],
        );
        let bytes = super::png_bytes(&image).expect("encodes");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("a PNG");
        let mut pixels = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut pixels).expect("a frame");
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(&pixels[..4], &[255, 0, 0, 255]);
        assert_eq!(&pixels[20..24], &[10, 20, 30, 255]);
    }
}
