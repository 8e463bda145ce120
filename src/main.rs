#![forbid(unsafe_code)]
//! The `nullscope` binary: the command line, and with no arguments the app. In a browser
//! (`wasm32`), the app alone, started in the page's canvas.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    nullscope::cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {
    nullscope::app::start_in_page();
}

#[cfg(all(target_arch = "wasm32", not(feature = "gui")))]
compile_error!("the web build is the app: build it with the `gui` feature (the default)");
