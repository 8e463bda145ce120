#![forbid(unsafe_code)]
//! The walk and its methods: the tentative-collision walker, the events it records, the methods'
//! settings, the registry of methods, and the exact references their closed forms are made of.

pub mod describe;
pub mod exact;
pub mod methods;
pub mod trace;
pub mod walker;
