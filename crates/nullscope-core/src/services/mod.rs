#![forbid(unsafe_code)]
//! The services on top of the walk: statistics over many walks, scene files and renderers' CSV,
//! reports, links, lessons, the check of another tracker's samples, the comparison of methods and the sweep of majorants.

pub mod check;
pub mod compare;
pub mod csv;
pub mod lesson;
pub mod link;
pub mod report;
pub mod scene;
pub mod stats;
pub mod sweep;
pub mod volume;
