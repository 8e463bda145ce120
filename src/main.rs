#![forbid(unsafe_code)]
//! The `nullscope` binary: the command line, and with no arguments the app. In a browser
//! (`wasm32`), the app alone, started in the page's canvas.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    nullscope::cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {
    // In a Web Worker (no window) the module only answers chunks of walks: `nullscope_worker`.
    if nullscope::app::web_workers::in_page() {
        nullscope::app::start_in_page();
    }
}

/// A Web Worker's entry (`worker.js` calls it for each message): runs the chunk of walks that
/// `request` asks for and returns `[header JSON, the accumulator's bytes]`.
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen::prelude::wasm_bindgen]
pub fn nullscope_worker(request: &str) -> wasm_bindgen::JsValue {
    nullscope::app::web_workers::answer(request)
}

#[cfg(all(target_arch = "wasm32", not(feature = "gui")))]
compile_error!("the web build is the app: build it with the `gui` feature (the default)");
