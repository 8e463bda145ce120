#![forbid(unsafe_code)]
//! What a walk gives back: its estimate and free-path sample ([`WalkResult`]), the closed forms of
//! its cost and variance ([`Expected`]), where a batched kernel hands its walks ([`WalkSink`]), and a
//! walk through chromatic media ([`RgbWalk`], [`RgbSample`]).

use serde::Serialize;

use crate::media::spectrum::{CHANNELS, Rgb};
use crate::walk::trace::EventKind;

/// A free-path sample: where the walk ended, with its weight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FreePathSample {
    /// The distance of the real collision, or `L` on escape.
    pub distance: f64,
    /// The sample's weight (1 for unweighted methods).
    pub weight: f64,
    /// `Absorption`, `Scattering` or `Escape`.
    pub event: EventKind,
}

/// What one walk produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkResult {
    /// The walk's estimate of its method's quantity: `T(L)`, or `L_ss` for a light method.
    pub estimate: f64,
    /// The free-path sample, for free-path methods.
    pub sample: Option<FreePathSample>,
    /// Tentative collisions inside `[0, L)`, the real one included.
    pub tentative: u32,
    /// Evaluations of `μt`.
    pub lookups: u32,
    /// Whether the walk hit the cap (its estimate is then that of where it stopped).
    pub capped: bool,
}

impl WalkResult {
    /// This grey walk as a chromatic one whose channels are all the same.
    pub fn broadcast(&self) -> RgbWalk {
        RgbWalk {
            estimate: [self.estimate; CHANNELS],
            samples: [
                self.sample.map(|sample| RgbSample {
                    distance: sample.distance,
                    weights: [sample.weight; CHANNELS],
                    event: sample.event,
                }),
                None,
                None,
            ],
            tentative: self.tentative,
            lookups: self.lookups,
            capped: self.capped,
        }
    }
}

/// Closed forms of a method's cost and variance, where they exist (docs/theory.md §5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Expected {
    /// Expected tentative collisions per walk.
    pub tentative: Option<f64>,
    /// Expected lookups per walk.
    pub lookups: Option<f64>,
    /// Exact variance of the per-walk `T(L)` estimate.
    pub variance: Option<f64>,
}

/// A range of walk indices: walk `i` draws from `walk_rng(seed, i)`.
pub type Walks = std::ops::Range<u64>;

/// What a batched kernel ([`Tracker::run_batch`](super::Tracker::run_batch)) hands each walk's result to, as the walk ends.
pub trait WalkSink {
    /// Walk `walk_index` ended with `result`.
    fn walk_ended(&mut self, walk_index: u64, result: &WalkResult);
}

/// A free-path sample of a walk through a chromatic medium: where it ended, and its weight in
/// each channel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RgbSample {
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
pub struct RgbWalk {
    /// The walk's estimate of `T_λ(L)` per channel.
    pub estimate: Rgb,
    /// Its free-path samples.
    pub samples: [Option<RgbSample>; CHANNELS],
    /// Tentative collisions, over all the walks it took.
    pub tentative: u32,
    /// Lookups of `μt`: one lookup reads every channel at a point.
    pub lookups: u32,
    /// Whether a walk hit the cap.
    pub capped: bool,
}

impl RgbWalk {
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
