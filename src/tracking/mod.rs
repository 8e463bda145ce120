//! The tracker core: media, majorants, the tentative-collision walker, one handler per method,
//! statistics, exact references and scene files. Nothing here knows about a UI.

pub mod error;
pub mod exact;
pub mod expression;
pub mod majorant;
pub mod medium;
pub mod methods;
pub mod profile;
pub mod quadrature;
pub mod report;
pub mod scene;
pub mod stats;
pub mod trace;
pub mod walker;

pub use error::{MethodError, SceneError};
pub use exact::Reference;
pub use majorant::{ControlSpec, Majorant, MajorantDiagnostics, MajorantSpec, PiecewiseConstant};
pub use medium::{AlbedoSpec, ComponentSpec, Medium};
pub use methods::{Family, Method, MethodInfo, RunOptions, Setup, WalkResult};
pub use report::{Report, run_report};
pub use scene::{PRESETS, Preset, Scene, SceneFile, SceneFormat, load_scene};
pub use stats::{Accumulator, Histogram, Welford};
pub use trace::{Event, EventKind, NoTrace, Recorder};
pub use walker::{WalkRng, walk_rng};
