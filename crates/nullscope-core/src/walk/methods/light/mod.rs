#![forbid(unsafe_code)]
//! Estimators of the radiance singly scattered from a point light beside the ray,
//! `L_ss = ∫_0^L T μs f` (docs/theory.md §7): the distance pdf as a degree of freedom.
//!
//! - free-path sampling (delta and weighted delta tracking), scoring `w (μs/μt) f` at the real
//!   collision;
//! - equiangular sampling, with `T(y)` by ratio tracking;
//! - the weighted-tracking form of the course, `T_μ̄(x, y)/p(y)` times the collision weights, with
//!   the distance pdf `p` the majorant's, equiangular or drawn;
//! - one-sample MIS of free-path and equiangular sampling.
//!
//! One file a method (`free_path.rs` holds delta and weighted delta tracking, which differ by a
//! weight), over what they share (`common.rs`).

mod common;
mod equiangular;
mod free_path;
mod mis;
mod tracking;

pub use equiangular::Equiangular;
pub use free_path::{LightDelta, LightWeightedDelta};
pub use mis::{HEURISTIC, LightMis};
pub use tracking::{LightTracking, PDF, STEPS};
