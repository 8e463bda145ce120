#![forbid(unsafe_code)]
//! The media along the ray: piecewise-linear profiles and expressions, the medium as a sum of
//! components with its exact optical depth, grey or per channel, the majorant and its cells, and
//! the point light beside the ray.

pub mod cells;
pub mod cubic;
pub mod expression;
pub mod grid;
pub mod light;
pub mod majorant;
pub mod medium;
pub mod profile;
pub mod spectrum;
