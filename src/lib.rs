//! nullscope: an explorer for distance sampling along a single ray.
//!
//! The [`tracking`] module is the tracker core: every free-path sampler and transmittance
//! estimator of the SIGGRAPH 2018 course *Monte Carlo methods for physically based volume
//! rendering*, with exact references to check them against. It has no UI dependency. The
//! [`cli`] module is the command line; the `app` module (feature `gui`) is the egui explorer.
//! The [`bench`] module holds the throughput scenarios of `cargo bench` and `nullscope bench`.

pub mod bench;
pub mod cli;
pub mod tracking;

#[cfg(feature = "gui")]
pub mod app;
