#![forbid(unsafe_code)]
//! The three colour channels, below everything that carries one value per channel: the events of
//! a walk ([`crate::walk::trace`]) and the chromatic media and walks ([`crate::media::spectrum`]).

/// The number of channels of a chromatic medium.
pub const CHANNELS: usize = 3;

/// One value per channel: red, green, blue.
pub type Rgb = [f64; CHANNELS];

/// The channels' names, as the report and the command line write them.
pub const CHANNEL_NAMES: [&str; CHANNELS] = ["r", "g", "b"];
