#![forbid(unsafe_code)]
//! Chromatic values: three channels (red, green, blue) under one scalar majorant, a scene's value
//! per channel, and the arithmetic of [`Rgb`] (docs/theory.md §4.4). What a walk through chromatic
//! media gives back is a [`crate::walk::methods::RgbWalk`].
//!
//! A chromatic scene is three grey media, one per channel, built from the same components (a
//! grey component is the same in every channel). Methods that carry every channel in one walk
//! (spectral and hero-channel tracking, the ratio and next-flight estimators) read all three at
//! each tentative collision; the others run once per channel ([`crate::Prepared::walk_rgb`]).

use serde::{Deserialize, Serialize};

pub use crate::numerics::channels::{CHANNEL_NAMES, CHANNELS, Rgb};

/// A value of a scene file that may be grey (one number) or chromatic (`[r, g, b]`), as it is
/// read, before its length is checked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ChannelValue {
    /// One number for every channel.
    Grey(f64),
    /// One number per channel; valid with exactly [`CHANNELS`] of them.
    Channels(Vec<f64>),
}

impl ChannelValue {
    /// The value per channel: `Ok(None)` for a grey value, or an error that says how many
    /// numbers were given.
    pub fn rgb(&self) -> Result<Option<Rgb>, RgbLengthError> {
        match self {
            Self::Grey(_) => Ok(None),
            Self::Channels(values) => rgb_of(values).map(Some),
        }
    }

    /// The value in channel `channel` (a grey value is the same in all).
    pub fn channel(&self, channel: usize) -> f64 {
        match self {
            Self::Grey(value) => *value,
            Self::Channels(values) => values.get(channel).copied().unwrap_or(f64::NAN),
        }
    }

    /// Whether it gives one number per channel.
    pub fn is_chromatic(&self) -> bool {
        matches!(self, Self::Channels(_))
    }
}

/// A list of numbers given where an RGB value needs [`CHANNELS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("an RGB value needs {CHANNELS} numbers [r, g, b], got {count}")]
pub struct RgbLengthError {
    /// How many numbers there were.
    pub count: usize,
}

/// Three numbers as [`Rgb`], or an error that says how many there were.
pub fn rgb_of(values: &[f64]) -> Result<Rgb, RgbLengthError> {
    <Rgb>::try_from(values).map_err(|_| RgbLengthError {
        count: values.len(),
    })
}

/// `values` times `factor`, channel by channel.
#[inline(always)]
pub fn scaled(values: Rgb, factor: f64) -> Rgb {
    [values[0] * factor, values[1] * factor, values[2] * factor]
}

/// The mean of the channels.
#[inline(always)]
pub fn mean(values: Rgb) -> f64 {
    (values[0] + values[1] + values[2]) * (1.0 / CHANNELS as f64)
}

/// One in channel `channel` and zero in the others, times `value`.
#[inline(always)]
pub fn in_channel(channel: usize, value: f64) -> Rgb {
    let mut values = [0.0; CHANNELS];
    values[channel] = value;
    values
}
