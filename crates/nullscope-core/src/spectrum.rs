#![forbid(unsafe_code)]
//! Chromatic media: three channels (red, green, blue) under one scalar majorant, and what one walk
//! that carries all three produces (docs/theory.md §4.4).
//!
//! A chromatic scene is three grey media, one per channel, built from the same components (a
//! grey component is the same in every channel). Methods that carry every channel in one walk
//! (spectral and hero-channel tracking, the ratio and next-flight estimators) read all three at
//! each tentative collision; the others run once per channel ([`crate::Prepared::walk_spectral`]).

use serde::{Deserialize, Serialize};

use crate::trace::EventKind;

pub use crate::channels::{CHANNEL_NAMES, CHANNELS, Rgb};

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

/// A free-path sample of a walk through a chromatic medium: where it ended, and its weight in
/// each channel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpectralSample {
    /// The distance of the real collision, or `L` on escape.
    pub distance: f64,
    /// The weight per channel: the sampled event's contribution to each channel's free-path
    /// density (or escape probability). A per-channel run gives a sample weight in its own
    /// channel only.
    pub weights: Rgb,
    /// `Absorption`, `Scattering` or `Escape`.
    pub event: EventKind,
}

/// What one walk through a chromatic medium produced. A method that carries every channel gives
/// one sample; a method run once per channel gives one per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpectralWalk {
    /// The walk's estimate of `T_λ(L)` per channel.
    pub estimate: Rgb,
    /// Its free-path samples.
    pub samples: [Option<SpectralSample>; CHANNELS],
    /// Tentative collisions, over all the walks it took.
    pub tentative: u32,
    /// Lookups of `μt`: one lookup reads every channel at a point.
    pub lookups: u32,
    /// Whether a walk hit the cap.
    pub capped: bool,
}

impl SpectralWalk {
    /// The mean of the per-channel estimates: a chromatic walk's grey summary.
    pub fn mean_estimate(&self) -> f64 {
        self.estimate.iter().sum::<f64>() / CHANNELS as f64
    }

    /// The weight per channel of the walk's samples that scattered.
    pub fn scattering(&self) -> Rgb {
        let mut scattering = [0.0; CHANNELS];
        for sample in self.samples.iter().flatten() {
            if sample.event == EventKind::Scattering {
                for (total, weight) in scattering.iter_mut().zip(sample.weights) {
                    *total += weight;
                }
            }
        }
        scattering
    }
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
