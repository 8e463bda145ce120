//! The tracker core of nullscope: distance sampling along one ray through a heterogeneous medium.
//!
//! It holds the media ([`Medium`]: sums of homogeneous, piecewise-linear and expression
//! components), the majorants ([`Majorant`]: a constant or a grid of cells), the
//! tentative-collision walker ([`walker`]), one small handler per method of the course
//! ([`methods`]), statistics ([`stats`]), exact references ([`exact`]) and scene files
//! ([`scene`], [`csv`]). It depends on no UI crate. The estimators, their variances and costs are
//! written out in `docs/theory.md` at the top of the repository.
//!
//! # The public types, from the ground up
//!
//! - **A scene** is a [`SceneFile`] (what a JSON or RON file says; [`scene`], with the
//!   [`PRESETS`]), checked into a [`Scene`] ([`Scene::new`], or [`load_scene`] from a path;
//!   [`csv`] reads a renderer's `t,μ` rows and majorant segments). A bad value is a
//!   [`SceneError`] that names its field.
//! - **A medium** is a [`Medium`]: `μt(t)` as a sum of [`ComponentSpec`]s (homogeneous,
//!   piecewise-linear, expression), with an albedo ([`AlbedoSpec`]); [`medium`] and [`profile`]
//!   hold its exact optical depth and its inverse. A scene's [`Media`] say whether it is grey
//!   (one [`Medium`]) or chromatic (one per channel: [`spectrum`], [`Rgb`], [`CHANNELS`]), so
//!   that code that means one channel names it.
//! - **A majorant** is a [`Majorant`] ([`MajorantSpec`]: a constant, a grid of cells or a
//!   renderer's segments), a [`PiecewiseConstant`] `μ̄(t)` with its [`MajorantDiagnostics`]
//!   (where it fails to bound, its efficiency); [`ControlSpec`] gives residual tracking's
//!   control. [`cells`] gives each cell's figures.
//! - **A setup** is a [`Setup`]: the media, the majorant, the control and the [`RunOptions`]
//!   (walk cap, bias allowed, the methods' settings), shared by every walk. Chromatic media have
//!   a grey setup per channel ([`Setup::channel_setups`]), which methods of one channel walk.
//! - **A method** is a [`Method`] of the registry ([`Method::ALL`], [`MethodInfo`]: its family,
//!   events, rule and settings). [`Method::prepare`] makes a [`Prepared`] tracker for a setup,
//!   or a [`MethodError`] that says why it cannot run there. One walk gives a [`WalkResult`]
//!   (a [`RgbWalk`] on a chromatic scene); a [`Recorder`] sees its [`Event`]s
//!   ([`NoTrace`] records nothing). Walk `i` of a run draws from [`walk_rng`]`(seed, i)`.
//! - **Many walks** accumulate in an [`Accumulator`] ([`stats`]: [`Welford`] moments with the
//!   variance diagnostic, a [`Histogram`] of distances), on every core.
//! - **The exact answer** is a [`Reference`] ([`exact`]): `T(L)`, the free-path density, `L_ss`
//!   toward a light ([`light`]), and the closed-form variances of the estimators that have one;
//!   [`References`] holds one for a grey setup or one per channel.
//! - **On top**: [`run_report`] makes a [`Report`] (estimate, exact value, σ off, the variance's
//!   trust); [`compare`] sets every method side by side, [`sweep`] runs one under looser and
//!   finer majorants, [`link`] packs a scene into a shareable link, [`lesson`] holds the lessons.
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
//! let exact = Reference::new(&setup).expect("a grey setup").transmittance; // exp(−0.5 − 3)
//! assert!((walks.estimate.mean - exact).abs() <= 4.0 * walks.estimate.std_error());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// The source is grouped by layer, each folder importing only from those above it in this list
// (tools/import-graph.py --check shows it): the numerics; the media along the ray; the walk and
// its methods; the services on top. The public paths stay flat: `nullscope_core::medium`, not
// `nullscope_core::media::medium`.
mod media;
mod numerics;
mod services;
mod walk;

pub mod error;
pub use media::{cells, cubic, expression, grid, light, majorant, medium, profile, spectrum};
pub use numerics::quadrature;
pub use services::{check, compare, csv, lesson, link, report, scene, stats, sweep, volume};
pub use walk::{describe, exact, methods, trace, walker};

pub use describe::{EventSpec, MethodSettings, OptionKind, OptionSpec};
pub use error::{MethodError, SceneError};
pub use exact::{Reference, References};
pub use majorant::{ControlSpec, Majorant, MajorantDiagnostics, MajorantSpec, PiecewiseConstant};
pub use medium::{AlbedoSpec, ComponentSpec, Media, Medium};
pub use methods::{
    Family, Method, MethodInfo, Prepared, RgbSample, RgbWalk, RunOptions, Setup, WalkResult,
};
pub use report::{Report, run_report};
pub use scene::{CHROMATIC_PRESETS, PRESETS, Preset, Scene, SceneFile, SceneFormat, load_scene};
pub use spectrum::{CHANNEL_NAMES, CHANNELS, Rgb};
pub use stats::{Accumulator, Histogram, Welford};
pub use trace::{Event, EventKind, NoTrace, Recorder};
pub use walker::{WalkRng, walk_rng};
