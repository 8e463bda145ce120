#![forbid(unsafe_code)]
//! The command line's benchmark: the scenarios that `nullscope bench` measures (and `cargo bench`,
//! `benches/throughput.rs`, under criterion, and the browser build's `#bench` in its Web
//! Workers), and their timing beside the limit of the hardware, with the targets they are held to.
//!
//! It belongs to this crate, not to the core: it drives `nullscope_core` through its ordinary API
//! (`run_range`, `run_parallel`, `walk_rng`, `unit_exponential`), and the core has nothing that
//! exists only for it.

mod scenarios;
pub use scenarios::*;

#[cfg(not(target_arch = "wasm32"))]
mod measure;
#[cfg(not(target_arch = "wasm32"))]
pub use measure::*;
#[cfg(not(target_arch = "wasm32"))]
mod volume;
#[cfg(not(target_arch = "wasm32"))]
pub use volume::*;
