#![forbid(unsafe_code)]
//! nullscope: an explorer for distance sampling along a single ray.
//!
//! The tracker core is its own crate, [`nullscope_core`]: every free-path sampler and
//! transmittance estimator, with exact references to check them against, and no UI dependency.
//! This crate holds what is built on it: the [`cli`] module is the command line, [`bench`] its
//! throughput scenarios (`nullscope bench`, `cargo bench`), and the `app` module (feature `gui`)
//! the egui explorer, which also runs in a browser (`wasm32`, without the command line).

pub mod bench;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
pub mod vdb_child;

#[cfg(feature = "gui")]
pub mod app;
