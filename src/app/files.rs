#![forbid(unsafe_code)]
//! Files through dialogs: what each request of the toolbar asks the user, the native dialogs,
//! the browser's file picker and downloads, and the PNG export of the plot and the histogram.
//! What a file does to the scene is the [`Model`]'s; writing it atomically is [`io`]'s.

use std::sync::{Arc, Mutex};

use super::io;
use super::model::{FileRequest, Model};
#[cfg(target_arch = "wasm32")]
use super::{model::Notice, web};

/// What a request's dialog shows: its title, the kinds of file it offers, and for a save the
/// name it proposes.
struct Dialog {
    /// The title.
    title: &'static str,
    /// Each kind of file: its name and its extensions.
    filters: &'static [(&'static str, &'static [&'static str])],
    /// The proposed file name of a save or an export; `None` for a file to open.
    file_name: Option<&'static str>,
}

/// The dialog of `request`.
fn dialog(request: FileRequest) -> Dialog {
    const CSV: &[(&str, &[&str])] = &[("CSV", &["csv"])];
    match request {
        FileRequest::Open => Dialog {
            title: "Open a scene",
            filters: &[("Scene", &["json", "ron"])],
            file_name: None,
        },
        FileRequest::OpenVolume => Dialog {
            title: "Open a density grid",
            filters: &[("Density grid", &["vol", "vdb"])],
            file_name: None,
        },
        FileRequest::ImportCsv => Dialog {
            title: "Import an extinction profile (CSV of t,μ)",
            filters: &[("t,μ pairs", &["csv", "txt"])],
            file_name: None,
        },
        FileRequest::Save => Dialog {
            title: "Save the scene",
            filters: &[("JSON scene", &["json"]), ("RON scene", &["ron"])],
            file_name: Some("scene.json"),
        },
        FileRequest::ExportPng => Dialog {
            title: "Export the plot and the histogram",
            filters: &[("PNG image", &["png"])],
            file_name: Some("nullscope.png"),
        },
        FileRequest::ExportCsv => Dialog {
            title: "Export the figures and the histogram",
            filters: CSV,
            file_name: Some("nullscope.csv"),
        },
        FileRequest::ExportPlotCsv => Dialog {
            title: "Export the plot's curves and walk",
            filters: CSV,
            file_name: Some("nullscope-plot.csv"),
        },
    }
}

/// The outcome of a PNG export: where the file went, or why it was not made.
type PngOutcome = Result<String, String>;

/// The PNG export of the plot and the histogram: where they were on the last frame, and the
/// outcome of the last export, which the screenshot's callback leaves for the next frame.
#[derive(Default)]
pub struct PngExport {
    /// Where the plot and the histogram were on the last frame, in points.
    pub region: Option<egui::Rect>,
    /// The last export's outcome, until a frame takes it.
    outcome: Arc<Mutex<Option<PngOutcome>>>,
}

impl PngExport {
    /// Asks eframe for a screenshot of the next frame; its callback crops it to the region,
    /// encodes it as PNG, hands the bytes to `write` (a file, or the browser's download), and
    /// keeps the outcome for [`Self::take_outcome`].
    pub fn request(
        &self,
        ctx: &egui::Context,
        write: impl FnOnce(&[u8]) -> PngOutcome + Send + 'static,
    ) {
        let outcome = Arc::clone(&self.outcome);
        let region = self.region;
        let repaint = ctx.clone();
        let pixels_per_point = ctx.pixels_per_point();
        let callback = egui::ScreenshotCallback::new(move |image| {
            let image = match region {
                Some(rect) => image.region(&rect, Some(pixels_per_point)),
                None => (*image).clone(),
            };
            let made = io::png_bytes(&image)
                .map_err(|error| format!("the PNG was not made: {error}"))
                .and_then(|bytes| write(&bytes));
            if let Ok(mut slot) = outcome.lock() {
                *slot = Some(made);
            }
            repaint.request_repaint();
        });
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(callback));
    }

    /// The outcome of an export that finished since the last call.
    pub fn take_outcome(&self) -> Option<PngOutcome> {
        self.outcome
            .lock()
            .ok()
            .and_then(|mut outcome| outcome.take())
    }
}

/// Writes `bytes` to `path` atomically: what was written, or why not.
pub fn write_png(path: &std::path::Path, bytes: &[u8]) -> PngOutcome {
    io::write_atomically(path, bytes)
        .map(|()| path.display().to_string())
        .map_err(|error| format!("{}: not exported: {error}", path.display()))
}

/// Runs the native file dialog of `request`, then opens, imports, saves or exports what the user
/// chose (never from tests: the dialog blocks until the user answers).
#[cfg(not(target_arch = "wasm32"))]
pub fn run_dialog(request: FileRequest, model: &mut Model, png: &PngExport, ctx: &egui::Context) {
    let Dialog {
        title,
        filters,
        file_name,
    } = dialog(request);
    let mut chooser = rfd::FileDialog::new().set_title(title);
    for &(name, extensions) in filters {
        chooser = chooser.add_filter(name, extensions);
    }
    let chosen = match file_name {
        Some(file_name) => chooser.set_file_name(file_name).save_file(),
        None => chooser.pick_file(),
    };
    let Some(path) = chosen else {
        return;
    };
    match request {
        FileRequest::Open => {
            model.open_path(&path);
        }
        FileRequest::ImportCsv => {
            model.import_csv_path(&path);
        }
        FileRequest::OpenVolume => {
            model.volume_request = Some(super::model::VolumeRequest::File(path));
        }
        FileRequest::Save => {
            model.save_path(&path);
        }
        FileRequest::ExportPng => png.request(ctx, move |bytes| write_png(&path, bytes)),
        FileRequest::ExportCsv => {
            model.export_csv_path(&path);
        }
        FileRequest::ExportPlotCsv => {
            model.export_plot_csv_path(&path);
        }
    }
}

/// A file the browser's picker read: what it was asked for, its name and its text.
#[cfg(target_arch = "wasm32")]
pub struct PickedFile {
    /// What the toolbar asked for ([`FileRequest::Open`] or [`FileRequest::ImportCsv`]).
    pub request: FileRequest,
    /// The file's name.
    pub name: String,
    /// Its contents, or why they could not be read.
    pub text: Result<String, String>,
}

/// Where a picked file waits for the next frame.
#[cfg(target_arch = "wasm32")]
pub type PickedSlot = Arc<Mutex<Option<PickedFile>>>;

/// The browser's equivalents of the file dialogs: its file picker to open (the file lands in
/// `picked`, and [`load_picked`] loads it on the next frame), a download to save and export.
#[cfg(target_arch = "wasm32")]
pub fn run_dialog(
    request: FileRequest,
    model: &mut Model,
    png: &PngExport,
    picked: &PickedSlot,
    ctx: &egui::Context,
) {
    // An export downloads under the name the native dialog proposes; a save under the scene's.
    let proposed = dialog(request).file_name.unwrap_or("nullscope");
    let downloaded = |name: &str, outcome: Result<(), String>| match outcome {
        Ok(()) => Notice::info(format!("downloaded {name}")),
        Err(error) => Notice::error(error),
    };
    match request {
        FileRequest::Open | FileRequest::ImportCsv => pick_file(request, picked, ctx),
        FileRequest::OpenVolume => {
            model.notice = Some(Notice::info(
                "the browser build opens the example cloud (cloud.vol); open your own grid in the native app",
            ));
        }
        FileRequest::Save => {
            let name = format!("{}.json", file_stem(&model.doc().file().name));
            let text = model
                .doc()
                .file()
                .to_text(nullscope_core::SceneFormat::Json);
            let outcome = web::download(&name, "application/json", text.as_bytes());
            model.notice = Some(downloaded(&name, outcome));
        }
        FileRequest::ExportCsv => {
            if let Some(text) = model.accumulation_csv() {
                let outcome = web::download(proposed, "text/csv", text.as_bytes());
                model.notice = Some(downloaded(proposed, outcome));
            }
        }
        FileRequest::ExportPlotCsv => {
            let text = model.plot_csv();
            let outcome = web::download(proposed, "text/csv", text.as_bytes());
            model.notice = Some(downloaded(proposed, outcome));
        }
        FileRequest::ExportPng => png.request(ctx, move |bytes| {
            web::download(proposed, "image/png", bytes).map(|()| format!("{proposed} (downloaded)"))
        }),
    }
}

/// Loads a file the browser's picker read since the last frame, if there is one.
#[cfg(target_arch = "wasm32")]
pub fn load_picked(model: &mut Model, picked: &PickedSlot) {
    let Some(picked) = picked.lock().ok().and_then(|mut slot| slot.take()) else {
        return;
    };
    match (&picked.text, picked.request) {
        (Err(error), _) => model.notice = Some(Notice::error(error.clone())),
        (Ok(text), FileRequest::ImportCsv) => {
            model.import_csv_text(&picked.name, text);
        }
        (Ok(text), _) => {
            model.open_text(&picked.name, text);
        }
    }
}

/// Opens the browser's file picker for `request`; the file it reads lands in `slot`, and the
/// next frame loads it.
#[cfg(target_arch = "wasm32")]
fn pick_file(request: FileRequest, slot: &PickedSlot, ctx: &egui::Context) {
    let Dialog { title, filters, .. } = dialog(request);
    let mut chooser = rfd::AsyncFileDialog::new().set_title(title);
    for &(name, extensions) in filters {
        chooser = chooser.add_filter(name, extensions);
    }
    let slot = Arc::clone(slot);
    let ctx = ctx.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let Some(handle) = chooser.pick_file().await else {
            return;
        };
        let name = handle.file_name();
        let bytes = handle.read().await;
        let text = String::from_utf8(bytes).map_err(|_| format!("{name}: not UTF-8 text"));
        if let Ok(mut slot) = slot.lock() {
            *slot = Some(PickedFile {
                request,
                name,
                text,
            });
        }
        ctx.request_repaint();
    });
}

/// A file name made of a scene's name: letters, digits, `-` and `_` kept, the rest `-`.
#[cfg(target_arch = "wasm32")]
fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    let stem = stem.trim_matches('-');
    if stem.is_empty() {
        "scene".to_owned()
    } else {
        stem.to_owned()
    }
}
