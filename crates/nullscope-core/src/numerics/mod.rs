//! The numerics, below everything else: the colour channels, the fast math of the hot loops, the
//! compiled expressions' lane programs, Gauss–Kronrod quadrature, and the one module with unsafe
//! code.
//!
//! This file cannot start with `#![forbid(unsafe_code)]` (a `forbid` here would bind `unchecked`
//! too); it is held to the workspace's `unsafe_code = "deny"`, and every other file of the folder
//! forbids it.

pub(crate) mod channels;
pub(crate) mod fastmath;
pub(crate) mod program;
pub mod quadrature;
// The one module with unsafe code: the bounds-check-free lookups of the hot loop (a
// piecewise-linear profile's segment, a grid majorant's cell) and a prefetch, whose every
// invariant their constructors check; its tests run under Miri in CI.
pub(crate) mod unchecked;
