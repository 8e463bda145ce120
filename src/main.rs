#![forbid(unsafe_code)]
//! The `nullscope` binary: the command line, and with no arguments the app.

fn main() -> std::process::ExitCode {
    nullscope::cli::main()
}
