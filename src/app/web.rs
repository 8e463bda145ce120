#![forbid(unsafe_code)]
//! The browser build's page (`wasm32`): starting an app in its canvas, its address (a shared link
//! is the page's own address with its `#scene=` fragment), its title, and downloads. The file
//! picker and what the app does with files are `files.rs`'s; the saved state goes to the page's
//! local storage through eframe's storage.

use eframe::wasm_bindgen::{JsCast as _, JsValue};
use eframe::web_sys;

/// The id of the canvas in `index.html` that the app draws into.
pub const CANVAS_ID: &str = "nullscope_canvas";
/// The id of the loading message in `index.html`, removed once the app runs.
const LOADING_ID: &str = "nullscope_loading";

/// Starts the app that `make_app` makes in the page's canvas, and removes the loading message
/// once it runs (or puts why not in its place).
pub fn start(
    make_app: impl FnOnce(&eframe::CreationContext<'_>) -> Box<dyn eframe::App> + 'static,
) {
    let _ = eframe::WebLogger::init(log::LevelFilter::Warn);
    wasm_bindgen_futures::spawn_local(async move {
        let document = web_sys::window().and_then(|window| window.document());
        let Some(document) = document else {
            log::error!("nullscope: no document to start in");
            return;
        };
        let canvas = document
            .get_element_by_id(CANVAS_ID)
            .and_then(|element| element.dyn_into::<web_sys::HtmlCanvasElement>().ok());
        let Some(canvas) = canvas else {
            show_failure(
                &document,
                &format!("no <canvas id=\"{CANVAS_ID}\"> in the page"),
            );
            return;
        };
        let started = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(move |cc| Ok(make_app(cc))),
            )
            .await;
        match started {
            Ok(()) => {
                if let Some(loading) = document.get_element_by_id(LOADING_ID) {
                    loading.remove();
                }
                // The browser test waits for this line.
                log::warn!("nullscope: started");
            }
            Err(error) => show_failure(&document, &format!("{error:?}")),
        }
    });
}

/// Puts `why` in place of the loading message.
fn show_failure(document: &web_sys::Document, why: &str) {
    log::error!("nullscope could not start: {why}");
    if let Some(loading) = document.get_element_by_id(LOADING_ID) {
        loading.set_text_content(Some(&format!("nullscope could not start: {why}")));
    }
}

/// The page's fragment (`#…`, with the `#`), or empty.
pub fn page_fragment() -> String {
    web_sys::window()
        .and_then(|window| window.location().hash().ok())
        .unwrap_or_default()
}

/// The page's address without its fragment: what a copied link starts with.
pub fn page_base() -> String {
    let location = web_sys::window().map(|window| window.location());
    let part = |get: fn(&web_sys::Location) -> Result<String, JsValue>| {
        location
            .as_ref()
            .and_then(|location| get(location).ok())
            .unwrap_or_default()
    };
    format!(
        "{}{}{}",
        part(web_sys::Location::origin),
        part(web_sys::Location::pathname),
        part(web_sys::Location::search)
    )
}

/// Shows `fragment` (`#scene=…`) in the address bar without reloading the page.
pub fn set_page_fragment(fragment: &str) {
    if let Some(window) = web_sys::window()
        && let Ok(history) = window.history()
    {
        let _ = history.replace_state_with_url(&JsValue::NULL, "", Some(fragment));
    }
}

/// Shows `title` as the page's title (the browser test reads the scene's name there).
pub fn set_page_title(title: &str) {
    if let Some(document) = web_sys::window().and_then(|window| window.document()) {
        document.set_title(title);
    }
}

/// Offers `bytes` as a download named `file_name`. Returns why not, when the browser refused.
pub fn download(file_name: &str, mime: &str, bytes: &[u8]) -> Result<(), String> {
    let fail = |error: JsValue| format!("{file_name}: the download failed: {error:?}");
    let window = web_sys::window().ok_or("no browser window")?;
    let document = window.document().ok_or("no document")?;
    let array = JsValue::from(js_sys::Uint8Array::from(bytes));
    let parts = js_sys::Array::of1(&array);
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob =
        web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options).map_err(fail)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(fail)?;
    let anchor = document
        .create_element("a")
        .map_err(fail)?
        .dyn_into::<web_sys::HtmlAnchorElement>()
        .map_err(|_| format!("{file_name}: the download failed: no anchor element"))?;
    anchor.set_href(&url);
    anchor.set_download(file_name);
    anchor.click();
    let _ = web_sys::Url::revoke_object_url(&url);
    Ok(())
}
