#![forbid(unsafe_code)]
//! The methods of the course, each a small handler over the tentative-collision walker, and the
//! registry that names them.
//!
//! A new estimator is one file here with a type that implements [`Tracker`], and one line in the
//! `methods!` registry below. It describes itself in its [`MethodInfo`] (its events, caption and
//! settings), and its type holds what only it needs, made by [`Prepare`]; the command line and the app
//! pick it up from [`Method::ALL`] and name no method.

pub mod analytic;
pub(crate) mod control;
pub mod decomposition;
pub mod delta;
mod lanes;
pub mod light;
pub mod marched_exp;
pub mod next_flight;
pub mod overlapping;
pub mod pseries_cmf;
pub mod pseries_cumulative;
pub mod pseries_ratio;
pub mod ratio;
pub mod ray_marching;
pub mod regular;
pub mod residual_ratio;
pub mod spectral;
pub mod unbiased_ray_marching;
pub mod weighted_delta;

use std::sync::Arc;

use serde::Serialize;

use crate::error::MethodError;
use crate::media::majorant::PiecewiseConstant;
use crate::media::spectrum::{CHANNEL_NAMES, CHANNELS, in_channel};
use crate::walk::describe::{MethodSettings, OptionSpec};
use crate::walk::trace::{Event, Recorder};
use crate::walk::walker::WalkRng;

mod info;
mod result;
pub(crate) mod setup;
mod tracker;

pub use info::{Family, MethodInfo};
pub use result::{Expected, FreePathSample, RgbSample, RgbWalk, WalkResult, WalkSink, Walks};
pub use setup::{RunOptions, Setup, classify, sigma_t_rgb};
pub use tracker::{Prepare, Stateless, Tracker, common_check};

/// The exact integrals that the closed forms are made of, computed once per setup.
pub use crate::walk::exact::{Reference, References};
pub use control::Residual;

/// Checks every setting against the method option that it names: a key that no method has, or a
/// value out of its option's range, is an error. The registry checks it (the setup cannot: the
/// options are the methods', above it), before any method is prepared and when a scene makes a
/// setup.
pub fn check_settings(settings: &MethodSettings) -> Result<(), MethodError> {
    for (key, value) in settings.iter() {
        let spec = Method::option_spec(key).ok_or(MethodError::Setting {
            field: key,
            message: "no method has this setting".into(),
        })?;
        spec.check(value)?;
    }
    Ok(())
}

macro_rules! methods {
    ($($variant:ident => $handler:ty),* $(,)?) => {
        /// Every method of the course, by name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
        pub enum Method {
            $(
                #[doc = concat!("See [`", stringify!($handler), "`].")]
                $variant,
            )*
        }

        /// Each method, prepared.
        #[derive(Debug)]
        enum Data {
            $($variant($handler),)*
        }

        impl Data {
            /// The method `method` prepared on `setup`.
            fn prepare(method: Method, setup: &Setup) -> Result<Self, MethodError> {
                Ok(match method {
                    $(Method::$variant => Data::$variant(<$handler as Prepare>::prepare(setup)?),)*
                })
            }

            /// [`Tracker::check`].
            fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
                match self {
                    $(Data::$variant(method) => method.check(setup),)*
                }
            }

            /// [`Tracker::walk`], through a grey `setup`.
            #[inline]
            fn walk<R: Recorder>(
                &self,
                setup: &Setup,
                rng: &mut WalkRng,
                recorder: &mut R,
            ) -> WalkResult {
                match self {
                    $(Data::$variant(method) => method.walk(setup, rng, recorder),)*
                }
            }

            /// [`Tracker::walk_rgb`].
            #[inline]
            fn walk_rgb<R: Recorder>(
                &self,
                setup: &Setup,
                rng: &mut WalkRng,
                recorder: &mut R,
            ) -> RgbWalk {
                match self {
                    $(Data::$variant(method) => method.walk_rgb(setup, rng, recorder),)*
                }
            }

            /// [`Tracker::run_batch`], through a grey `setup`.
            #[inline]
            fn run_batch(
                &self,
                setup: &Setup,
                seed: u64,
                walks: Walks,
                sink: &mut impl WalkSink,
            ) -> bool {
                match self {
                    $(Data::$variant(method) => method.run_batch(setup, seed, walks, sink),)*
                }
            }

            /// [`Tracker::prepared_note`].
            fn prepared_note(&self, setup: &Setup) -> Option<String> {
                match self {
                    $(Data::$variant(method) => method.prepared_note(setup),)*
                }
            }

            /// [`Tracker::converges_to`].
            fn converges_to(&self, setup: &Setup) -> Option<f64> {
                match self {
                    $(Data::$variant(method) => method.converges_to(setup),)*
                }
            }

            /// [`Tracker::expected`], through a grey `setup` whose references are `reference`.
            fn expected(&self, setup: &Setup, reference: &Reference) -> Expected {
                match self {
                    $(Data::$variant(method) => method.expected(setup, reference),)*
                }
            }
        }

        impl Method {
            /// All methods, in the order the command line lists them.
            pub const ALL: &'static [Method] = &[$(Method::$variant),*];

            /// What the registry knows of it.
            pub fn info(self) -> &'static MethodInfo {
                match self {
                    $(Method::$variant => &<$handler as Tracker>::INFO,)*
                }
            }

            /// Whether one walk carries every channel of a chromatic medium
            /// ([`Tracker::SPECTRAL`]); the others run once per channel.
            pub fn is_spectral(self) -> bool {
                match self {
                    $(Method::$variant => <$handler as Tracker>::SPECTRAL,)*
                }
            }
        }
    };
}

impl Method {
    /// The method prepared on `setup`, ready to walk; an error names a setting or part of the
    /// scene that it cannot use.
    pub fn prepare(self, setup: &Arc<Setup>) -> Result<Prepared, MethodError> {
        check_settings(&setup.settings)?;
        let body = match setup.channel_setups() {
            // A method that carries one channel runs once per channel of chromatic media, each
            // on its channel's own (grey) setup.
            Some(channels) if !self.is_spectral() => {
                let [red, green, blue] = channels.each_ref().map(|setup| {
                    Ok::<_, MethodError>(OnChannel {
                        data: Data::prepare(self, setup)?,
                        setup: Arc::clone(setup),
                    })
                });
                Body::PerChannel(Box::new([red?, green?, blue?]))
            }
            _ => Body::Own(Data::prepare(self, setup)?),
        };
        Ok(Prepared {
            method: self,
            setup: Arc::clone(setup),
            body,
        })
    }
}

impl Prepared {
    /// Whether it can run: `Ok` with warnings, or an error that says why not. Run once per
    /// channel, it is checked on each, and a warning names its channel.
    pub fn check(&self) -> Result<Vec<String>, MethodError> {
        match &self.body {
            Body::Own(data) => data.check(&self.setup),
            Body::PerChannel(channels) => {
                let mut warnings: Vec<String> = Vec::new();
                for (name, channel) in CHANNEL_NAMES.iter().zip(channels.iter()) {
                    for warning in channel.data.check(&channel.setup)? {
                        let warning = format!("channel {name}: {warning}");
                        if !warnings.contains(&warning) {
                            warnings.push(warning);
                        }
                    }
                }
                Ok(warnings)
            }
        }
    }

    /// One walk, recording its events into `recorder`. Through chromatic media it is
    /// [`Prepared::walk_rgb`] summarised: the mean of the channels' estimates and samples.
    #[inline]
    pub fn walk<R: Recorder>(&self, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
        match &self.body {
            Body::Own(data) if !self.setup.is_chromatic() => data.walk(&self.setup, rng, recorder),
            Body::Own(data) => data.walk_rgb(&self.setup, rng, recorder).grey_summary(),
            Body::PerChannel(channels) => per_channel_walk(channels, rng, recorder).grey_summary(),
        }
    }

    /// One walk that carries every channel (docs/theory.md §4.4): a spectral method's own, or,
    /// for a method of one channel through a chromatic medium, one walk per channel, whose events
    /// name their channel.
    #[inline]
    pub fn walk_rgb<R: Recorder>(&self, rng: &mut WalkRng, recorder: &mut R) -> RgbWalk {
        match &self.body {
            Body::Own(data) => data.walk_rgb(&self.setup, rng, recorder),
            Body::PerChannel(channels) => per_channel_walk(channels, rng, recorder),
        }
    }

    /// [`Tracker::run_batch`]: `walks` in the method's batched kernel, if it has one (none
    /// through chromatic media).
    #[inline]
    pub fn run_batch(&self, seed: u64, walks: Walks, sink: &mut impl WalkSink) -> bool {
        match &self.body {
            Body::Own(data) if !self.setup.is_chromatic() => {
                data.run_batch(&self.setup, seed, walks, sink)
            }
            _ => false,
        }
    }

    /// [`Tracker::prepared_note`]: what it chose for itself on its setup (on a chromatic medium
    /// walked once per channel, the red channel's).
    pub fn prepared_note(&self) -> Option<String> {
        match &self.body {
            Body::Own(data) => data.prepared_note(&self.setup),
            Body::PerChannel(channels) => channels[0].data.prepared_note(&channels[0].setup),
        }
    }

    /// [`Tracker::converges_to`]: the value its estimate converges to where that is not the
    /// exact answer (on a grey setup; `None` through chromatic media, walked per channel).
    pub fn converges_to(&self) -> Option<f64> {
        match &self.body {
            Body::Own(data) if !self.setup.is_chromatic() => data.converges_to(&self.setup),
            _ => None,
        }
    }

    /// Closed forms of its cost and variance, from its setup's `references` (none through
    /// chromatic media).
    pub fn expected(&self, references: &References) -> Expected {
        match (&self.body, references.grey()) {
            (Body::Own(data), Some(reference)) if !self.setup.is_chromatic() => {
                data.expected(&self.setup, reference)
            }
            _ => Expected::default(),
        }
    }
}

/// A method prepared on a setup: the setup, shared, and what the method made of it for itself.
#[derive(Debug)]
pub struct Prepared {
    method: Method,
    setup: Arc<Setup>,
    body: Body,
}

/// What a prepared method walks with.
#[derive(Debug)]
// A method's own data stays inline, where every walk reads it (an `allow`, not an `expect`: on
// wasm32 the variants are closer in size).
#[allow(clippy::large_enum_variant)]
enum Body {
    /// Its own data on its setup: a grey setup, or chromatic media for a method whose one walk
    /// carries every channel ([`Tracker::SPECTRAL`]).
    Own(Data),
    /// For a method of one channel through chromatic media: the method on each channel's setup.
    PerChannel(Box<[OnChannel; CHANNELS]>),
}

/// A method of one channel prepared on one channel's setup (grey) of chromatic media.
#[derive(Debug)]
struct OnChannel {
    setup: Arc<Setup>,
    data: Data,
}

/// One walk per channel of `channels`, one after the other on one generator, into one
/// chromatic walk; each event names its channel.
#[inline]
fn per_channel_walk<R: Recorder>(
    channels: &[OnChannel; CHANNELS],
    rng: &mut WalkRng,
    recorder: &mut R,
) -> RgbWalk {
    let mut walk = RgbWalk::default();
    for (channel, on_channel) in channels.iter().enumerate() {
        let result = on_channel.data.walk(
            &on_channel.setup,
            rng,
            &mut InChannel {
                recorder: &mut *recorder,
                channel: channel as u8,
            },
        );
        walk.estimate[channel] = result.estimate;
        walk.samples[channel] = result.sample.map(|sample| RgbSample {
            distance: sample.distance,
            weights: in_channel(channel, sample.weight),
            event: sample.event,
        });
        walk.tentative = walk.tentative.saturating_add(result.tentative);
        walk.lookups = walk.lookups.saturating_add(result.lookups);
        walk.capped |= result.capped;
    }
    walk
}

/// A recorder that tags every event with the channel its walk carries.
struct InChannel<'a, R> {
    recorder: &'a mut R,
    channel: u8,
}

impl<R: Recorder> Recorder for InChannel<'_, R> {
    const ENABLED: bool = R::ENABLED;

    #[inline(always)]
    fn record(&mut self, event: Event) {
        self.recorder.record(event.in_channel(self.channel));
    }
}

impl RgbWalk {
    /// A grey summary of the walk: the mean of the channels' estimates, and its first sample
    /// with the mean of its weights.
    pub fn grey_summary(&self) -> WalkResult {
        WalkResult {
            estimate: self.mean_estimate(),
            sample: self
                .samples
                .iter()
                .flatten()
                .next()
                .map(|sample| FreePathSample {
                    distance: sample.distance,
                    weight: crate::media::spectrum::mean(sample.weights),
                    event: sample.event,
                }),
            tentative: self.tentative,
            lookups: self.lookups,
            capped: self.capped,
        }
    }
}

impl Prepared {
    /// [`Prepared::check`], then the cost its closed forms give with `references`: a method whose
    /// walks are expected to take more tentative collisions than the cap is refused, for every
    /// walk would stop at the cap (biased, and each after seconds). Methods that walk the whole
    /// ray are refused by `check` already, from `∫μ̄`; this catches delta tracking's `∫μ̄T`.
    pub fn check_with(&self, references: &References) -> Result<Vec<String>, MethodError> {
        let warnings = self.check()?;
        if let Some(expected) = self.expected(references).tentative
            && (expected.is_nan() || expected > f64::from(self.setup.cap))
        {
            return Err(MethodError::TooCostly {
                method: self.info().name,
                expected,
                cap: u64::from(self.setup.cap),
            });
        }
        Ok(warnings)
    }

    /// For overlapping volumes through a grey medium: each component's own majorant, the one
    /// its walks use; `None` for every other method.
    pub fn component_majorants(&self) -> Option<Vec<&PiecewiseConstant>> {
        match &self.body {
            Body::Own(Data::Overlapping(overlapping)) => Some(
                overlapping
                    .components
                    .iter()
                    .map(|component| &component.majorant.function)
                    .collect(),
            ),
            _ => None,
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// What the registry knows of it.
    pub fn info(&self) -> &'static MethodInfo {
        self.method.info()
    }

    /// The setup it walks.
    pub fn setup(&self) -> &Arc<Setup> {
        &self.setup
    }
}

methods! {
    Analytic => analytic::Analytic,
    Regular => regular::Regular,
    RayMarching => ray_marching::RayMarching,
    Delta => delta::Delta,
    WeightedDelta => weighted_delta::WeightedDelta,
    Decomposition => decomposition::Decomposition,
    Overlapping => overlapping::Overlapping,
    Ratio => ratio::Ratio,
    ResidualRatio => residual_ratio::ResidualRatio,
    NextFlightDelta => next_flight::NextFlightDelta,
    NextFlightRatio => next_flight::NextFlightRatio,
    PseriesRatio => pseries_ratio::PseriesRatio,
    PseriesCumulative => pseries_cumulative::PseriesCumulative,
    PseriesCmf => pseries_cmf::PseriesCmf,
    UnbiasedRayMarching => unbiased_ray_marching::UnbiasedRayMarching,
    MarchedExp => marched_exp::MarchedExp,
    Spectral => spectral::Spectral,
    Hero => spectral::Hero,
    LightDelta => light::LightDelta,
    LightWeightedDelta => light::LightWeightedDelta,
    Equiangular => light::Equiangular,
    LightTracking => light::LightTracking,
    LightMis => light::LightMis,
}

impl Method {
    /// The method's name, such as `next-flight-ratio`.
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Every method, in the order the command line lists them ([`Method::ALL`]).
    pub fn all() -> &'static [Method] {
        Self::ALL
    }

    /// The setting `key` of whichever method has it.
    pub fn option_spec(key: &str) -> Option<&'static OptionSpec> {
        Self::ALL
            .iter()
            .flat_map(|method| method.info().options)
            .find(|spec| spec.key == key)
    }

    /// Looks a method up by name.
    pub fn from_name(name: &str) -> Result<Self, MethodError> {
        Self::ALL
            .iter()
            .copied()
            .find(|method| method.name() == name)
            .ok_or_else(|| MethodError::Unknown {
                name: name.to_owned(),
                known: Self::ALL
                    .iter()
                    .map(|method| method.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}

/// Delta tracking, where the course starts.
impl Default for Method {
    fn default() -> Self {
        Self::Delta
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = MethodError;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Self::from_name(name)
    }
}
