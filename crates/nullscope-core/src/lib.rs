//! The tracker core of nullscope: distance sampling along one ray through a heterogeneous medium.
//!
//! It holds the media ([`Medium`]: sums of homogeneous, piecewise-linear and expression
//! components), the majorants ([`Majorant`]: a constant or a grid of cells), the
//! tentative-collision walker ([`walker`]), one small handler per method of the course
//! ([`methods`]), statistics ([`stats`]), exact references ([`exact`]) and scene files
//! ([`scene`], [`csv`]). It depends on no UI crate. The estimators, their variances and costs are
//! written out in `docs/theory.md` at the top of the repository.
//!
//! Ratio tracking of `T(L)` through a step profile under a constant majorant, against the exact
//! answer:
//!
//! ```
//! use std::sync::Arc;
//!
//! use nullscope_core::majorant::control;
//! use nullscope_core::stats::run_parallel;
//! use nullscope_core::{AlbedoSpec, ComponentSpec, ControlSpec, Majorant, MajorantSpec};
//! use nullscope_core::{Medium, Method, Reference, RunOptions, Setup};
//!
//! let step = ComponentSpec::PiecewiseLinear(vec![[0.0, 0.5], [1.0, 0.5], [1.0, 3.0], [2.0, 3.0]]);
//! let medium = Medium::new(2.0, &[step], &AlbedoSpec::Constant(1.0))?;
//! let majorant = Majorant::new(&MajorantSpec::Constant(3.5), &medium, "majorant")?;
//! let control = control(&ControlSpec::Minimum, &medium, "control")?;
//! let setup = Arc::new(Setup::new(medium, &majorant, control, &RunOptions::default())?);
//! let ratio = Method::Ratio.prepare(&setup)?;
//! let walks = run_parallel(&ratio, 1, 100_000, 64);
//! let exact = Reference::new(&setup).transmittance; // exp(−0.5 − 3), exactly
//! assert!((walks.estimate.mean - exact).abs() <= 4.0 * walks.estimate.std_error());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod cells;
pub mod channels;
pub mod compare;
pub mod csv;
pub mod describe;
pub mod error;
pub mod exact;
pub mod expression;
pub mod fastmath;
pub mod lesson;
pub mod light;
pub mod link;
pub mod majorant;
pub mod medium;
pub mod methods;
pub mod profile;
pub mod program;
pub mod quadrature;
pub mod report;
pub mod scene;
pub mod spectrum;
pub mod stats;
pub mod sweep;
pub mod trace;
// The one module with unsafe code: the bounds-check-free segment lookup of piecewise-linear
// profiles, whose every invariant its constructor checks. Every other module file starts with
// `#![forbid(unsafe_code)]`; this crate root cannot (a `forbid` here would bind `unchecked` too),
// and is held to the workspace's `unsafe_code = "deny"`, as is everything not marked otherwise.
mod unchecked;
pub mod walker;

pub use describe::{EventSpec, MethodSettings, OptionKind, OptionSpec};
pub use error::{MethodError, SceneError};
pub use exact::Reference;
pub use majorant::{ControlSpec, Majorant, MajorantDiagnostics, MajorantSpec, PiecewiseConstant};
pub use medium::{AlbedoSpec, ComponentSpec, Medium};
pub use methods::{Family, Method, MethodInfo, Prepared, RunOptions, Setup, WalkResult};
pub use report::{Report, run_report};
pub use scene::{CHROMATIC_PRESETS, PRESETS, Preset, Scene, SceneFile, SceneFormat, load_scene};
pub use spectrum::{CHANNEL_NAMES, CHANNELS, Rgb, SpectralSample, SpectralWalk};
pub use stats::{Accumulator, Histogram, Welford};
pub use trace::{Event, EventKind, NoTrace, Recorder};
pub use walker::{WalkRng, walk_rng};
