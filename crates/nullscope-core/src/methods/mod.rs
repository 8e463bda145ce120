#![forbid(unsafe_code)]
//! The methods of the course, each a small handler over the tentative-collision walker, and the
//! registry that names them.
//!
//! A new estimator is one file here with a type that implements [`Tracker`], and one line in the
//! `methods!` registry below. It describes itself in its [`MethodInfo`] (its events, caption and
//! settings), and its type holds what only it needs, made by [`Prepare`]; the command line and the app
//! pick it up from [`Method::ALL`] and name no method.

pub mod analytic;
mod control;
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

use std::ops::ControlFlow;
use std::sync::Arc;

use serde::Serialize;

use super::describe::{self, EventSpec, MethodSettings, OptionSpec};
use super::error::MethodError;
use super::light::Light;
use super::majorant::{
    BoundCheck, Majorant, MajorantDiagnostics, PiecewiseConstant, check_bound, check_bound_over,
};
use super::medium::Medium;
use super::spectrum::{CHANNEL_NAMES, CHANNELS, Rgb, SpectralSample, SpectralWalk, in_channel};
use super::trace::{Event, EventKind, Recorder};
use super::walker::{DEFAULT_WALK_CAP, Tentative, WalkEnd, WalkRng, sample_t_maj, uniform};

/// Which question a method answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// It samples a free-path distance (and, as its escape indicator, estimates `T(L)`).
    FreePath,
    /// It estimates the transmittance `T(L)` only.
    Transmittance,
    /// It estimates the single-scattered radiance `L_ss` from the scene's point light.
    Light,
}

/// What the registry knows of a method: everything the command line and the app show of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MethodInfo {
    /// The name used by the command line and the app, such as `weighted-delta`.
    pub name: &'static str,
    /// A one-line description.
    pub summary: &'static str,
    /// Free-path sampling or transmittance estimation.
    pub family: Family,
    /// Whether it is biased unless `μ̄ ≥ μt` everywhere.
    pub needs_bound: bool,
    /// Whether it uses the control medium `μc`.
    pub uses_control: bool,
    /// Whether it walks tentative collisions against the majorant.
    pub uses_majorant: bool,
    /// Whether its free-path samples carry weights other than 1.
    pub weighted: bool,
    /// Whether it is biased by construction (ray marching).
    pub biased: bool,
    /// The kinds of event its walks record, each with the method's words for it, in the order
    /// a legend lists them.
    pub events: &'static [EventSpec],
    /// How its caption writes the weight update at a tentative collision that no uniform number
    /// decides (the ratio estimators), up to the majorant's value: `weight × (1 − μt/μ̄) with μ̄`.
    pub weight_rule: Option<&'static str>,
    /// Its settings, with their defaults and ranges.
    pub options: &'static [OptionSpec],
}

impl MethodInfo {
    /// A free-path sampler named `name`, described by `summary`; the builders below say what
    /// else is true of it.
    pub const fn free_path(name: &'static str, summary: &'static str) -> Self {
        Self::new(name, summary, Family::FreePath)
    }

    /// A transmittance estimator named `name`, described by `summary`.
    pub const fn transmittance(name: &'static str, summary: &'static str) -> Self {
        Self::new(name, summary, Family::Transmittance)
    }

    /// An estimator of the single-scattered radiance from the light, named `name`.
    pub const fn light(name: &'static str, summary: &'static str) -> Self {
        Self::new(name, summary, Family::Light)
    }

    const fn new(name: &'static str, summary: &'static str, family: Family) -> Self {
        Self {
            name,
            summary,
            family,
            needs_bound: false,
            uses_control: false,
            uses_majorant: false,
            weighted: false,
            biased: false,
            events: &[],
            weight_rule: None,
            options: &[],
        }
    }

    /// It is biased unless the majorant bounds `μt`.
    #[must_use]
    pub const fn needing_bound(self) -> Self {
        Self {
            needs_bound: true,
            ..self
        }
    }

    /// It walks tentative collisions against the majorant.
    #[must_use]
    pub const fn on_majorant(self) -> Self {
        Self {
            uses_majorant: true,
            ..self
        }
    }

    /// It uses the control medium `μc`.
    #[must_use]
    pub const fn with_control(self) -> Self {
        Self {
            uses_control: true,
            ..self
        }
    }

    /// Its samples or estimates carry weights other than 1.
    #[must_use]
    pub const fn with_weights(self) -> Self {
        Self {
            weighted: true,
            ..self
        }
    }

    /// It is biased by construction.
    #[must_use]
    pub const fn biased_by_construction(self) -> Self {
        Self {
            biased: true,
            ..self
        }
    }

    /// The kinds of event its walks record, in the order a legend lists them.
    #[must_use]
    pub const fn with_events(self, events: &'static [EventSpec]) -> Self {
        Self { events, ..self }
    }

    /// How its caption writes the weight update (see [`MethodInfo::weight_rule`]).
    #[must_use]
    pub const fn with_weight_rule(self, rule: &'static str) -> Self {
        Self {
            weight_rule: Some(rule),
            ..self
        }
    }

    /// Its settings.
    #[must_use]
    pub const fn with_options(self, options: &'static [OptionSpec]) -> Self {
        Self { options, ..self }
    }

    /// Whether the app writes each event's weight: weighted samples, and every transmittance
    /// estimator's running estimate.
    pub fn weights_shown(&self) -> bool {
        self.weighted || self.family != Family::FreePath
    }

    /// The caption of event `index` (counted from 1) of one of its walks.
    pub fn caption(&self, index: usize, event: &Event) -> String {
        describe::caption(self.events, self.weight_rule, index, event)
    }

    /// The event log's line on event `index` (counted from 0) of one of its walks.
    pub fn log_line(&self, index: usize, event: &Event) -> String {
        describe::log_line(self.events, self.weights_shown(), index, event)
    }

    /// Its words for events of `kind`, if it records them.
    pub fn event(&self, kind: EventKind) -> Option<&'static EventSpec> {
        self.events.iter().find(|spec| spec.kind == kind)
    }
}

/// Settings of a run that are not part of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Cap on tentative collisions (or steps) per walk.
    pub cap: u32,
    /// Run methods that need a bounding majorant on one that does not bound, with a warning.
    pub allow_bias: bool,
    /// Values of the methods' settings ([`MethodInfo::options`]); the others take their
    /// defaults.
    pub settings: MethodSettings,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            cap: DEFAULT_WALK_CAP,
            allow_bias: false,
            settings: MethodSettings::default(),
        }
    }
}

/// Everything a walk of any method needs, prepared once per scene and options. What only one
/// method needs, it prepares itself ([`Prepare`]).
#[derive(Clone, Debug)]
pub struct Setup {
    /// The medium.
    pub medium: Medium,
    /// The majorant `μ̄`.
    pub majorant: PiecewiseConstant,
    /// Its diagnostics.
    pub diagnostics: MajorantDiagnostics,
    /// The control medium `μc`.
    pub control: PiecewiseConstant,
    /// Where the control exceeds `μt` (it must not, for decomposition tracking).
    pub control_check: BoundCheck,
    /// `∫_0^L μc`.
    pub control_depth: f64,
    /// `∫_0^L μ̄` as a majorant optical depth, for next-flight estimates.
    pub majorant_depth: f64,
    /// Cap on tentative collisions per walk.
    pub cap: u32,
    /// Whether bias is allowed.
    pub allow_bias: bool,
    /// The methods' settings.
    pub settings: MethodSettings,
    /// For a chromatic medium, the setup of each channel: that channel's medium under the same
    /// majorant and control. `None` for a grey medium. `medium` is then the red channel's, and
    /// `diagnostics` and `control_check` are over all three.
    pub channels: Option<[Arc<Setup>; CHANNELS]>,
    /// The point light beside the ray, for the single-scattering estimators.
    pub light: Option<Light>,
}

impl Setup {
    /// Prepares a medium, majorant and control for walks. Every setting given must be one of
    /// some method's, with a valid value.
    pub fn new(
        medium: Medium,
        majorant: &Majorant,
        control: PiecewiseConstant,
        options: &RunOptions,
    ) -> Result<Self, MethodError> {
        if options.cap == 0 {
            return Err(MethodError::Setting {
                field: "cap",
                message: "the walk cap must be at least 1".into(),
            });
        }
        for (key, value) in options.settings.iter() {
            let spec = Method::option_spec(key).ok_or(MethodError::Setting {
                field: key,
                message: "no method has this setting".into(),
            })?;
            spec.check(value)?;
        }
        let diagnostics = MajorantDiagnostics::new(&medium, majorant);
        let control_check = check_bound(&medium, &control, true);
        Ok(Self {
            control_check,
            control_depth: control.integral(),
            majorant_depth: majorant.function.integral(),
            majorant: majorant.function.clone(),
            diagnostics,
            control,
            cap: options.cap,
            allow_bias: options.allow_bias,
            settings: options.settings.clone(),
            medium,
            channels: None,
            light: None,
        })
    }

    /// Prepares a chromatic medium, one [`Medium`] per channel, under one majorant and control.
    pub fn new_chromatic(
        channels: [Medium; CHANNELS],
        majorant: &Majorant,
        control: PiecewiseConstant,
        options: &RunOptions,
    ) -> Result<Self, MethodError> {
        let [red, green, blue] = channels;
        let media = [red.clone(), green.clone(), blue.clone()];
        let channel = |medium: Medium| -> Result<Arc<Self>, MethodError> {
            Ok(Arc::new(Self::new(
                medium,
                majorant,
                control.clone(),
                options,
            )?))
        };
        let channels = [channel(red)?, channel(green)?, channel(blue)?];
        let mut setup = Self::new(media[0].clone(), majorant, control, options)?;
        setup.diagnostics = MajorantDiagnostics::over(&media, majorant);
        setup.control_check = check_bound_over(&media, &setup.control, true);
        setup.channels = Some(channels);
        Ok(setup)
    }

    /// Whether the medium differs by channel.
    pub fn is_chromatic(&self) -> bool {
        self.channels.is_some()
    }

    /// The medium of each channel: the same grey medium three times for a grey setup.
    #[inline(always)]
    pub fn channel_media(&self) -> [&Medium; CHANNELS] {
        match &self.channels {
            Some([red, green, blue]) => [&red.medium, &green.medium, &blue.medium],
            None => [&self.medium; CHANNELS],
        }
    }

    /// Walks the tentative collisions of the whole ray `[0, L)` against `μ̄`, at most `cap` of
    /// them, handing each to `handler` (docs/theory.md §3.2).
    #[inline(always)]
    pub fn sample_t_maj<H>(&self, rng: &mut WalkRng, handler: H) -> (WalkEnd, u32)
    where
        H: FnMut(Tentative, &mut WalkRng) -> ControlFlow<()>,
    {
        sample_t_maj(
            &self.majorant,
            0.0,
            self.medium.length(),
            rng,
            self.cap,
            handler,
        )
    }

    /// `T_μ̄(t, L) = exp(−∫_t^L μ̄)`, for `t` in majorant cell `segment`.
    #[inline(always)]
    pub fn majorant_transmittance_to_end(&self, t: f64, segment: usize) -> f64 {
        (-(self.majorant_depth - self.majorant.integral_to_in(t, segment))).exp()
    }

    /// Draws absorption or scattering for a real collision at `t` where `μt = sigma_t`.
    #[inline(always)]
    pub fn real_event(&self, t: f64, sigma_t: f64, rng: &mut WalkRng) -> EventKind {
        classify(&self.medium, t, sigma_t, rng)
    }

    /// The value of `spec` on this ray: the one given, or its default.
    pub fn setting(&self, spec: &OptionSpec) -> f64 {
        self.settings.value(spec, self.medium.length())
    }
}

/// Draws absorption or scattering for a real collision in `medium` at `t` where `μt = sigma_t`.
#[inline(always)]
pub fn classify(medium: &Medium, t: f64, sigma_t: f64, rng: &mut WalkRng) -> EventKind {
    if uniform(rng) < medium.scattering_probability(t, sigma_t) {
        EventKind::Scattering
    } else {
        EventKind::Absorption
    }
}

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
    pub fn broadcast(&self) -> SpectralWalk {
        SpectralWalk {
            estimate: [self.estimate; CHANNELS],
            samples: [
                self.sample.map(|sample| SpectralSample {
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

/// The exact integrals that the closed forms are made of, computed once per setup.
pub use super::exact::Reference;
pub use control::Residual;

/// A range of walk indices: walk `i` draws from `walk_rng(seed, i)`.
pub type Walks = std::ops::Range<u64>;

/// What a batched kernel ([`Tracker::run_batch`]) hands each walk's result to, as the walk ends.
pub trait WalkSink {
    /// Walk `walk_index` ended with `result`.
    fn walk_ended(&mut self, walk_index: u64, result: &WalkResult);
}

/// How a method is made on a setup. Its type holds what it prepares once per setup and that no
/// other method needs (the residual majorant, the components' own grids, the marching step);
/// [`Prepared`] keeps it beside the shared setup.
pub trait Prepare: Sized {
    /// Prepares it on `setup`; an error says which setting or part of the scene is wrong.
    fn prepare(setup: &Setup) -> Result<Self, MethodError>;
}

/// A method that prepares nothing of its own: a unit type, made by `Default`.
pub trait Stateless: Default {}

impl<T: Stateless> Prepare for T {
    fn prepare(_setup: &Setup) -> Result<Self, MethodError> {
        Ok(Self::default())
    }
}

/// A method: a small handler over the walker.
pub trait Tracker: Prepare + Send + Sync + std::fmt::Debug {
    /// What the registry shows of it.
    const INFO: MethodInfo;

    /// Whether it can run on `setup`: `Ok` with warnings, or an error that says why not.
    fn check(&self, setup: &Setup) -> Result<Vec<String>, MethodError> {
        common_check(&Self::INFO, setup)
    }

    /// Whether one walk carries every channel of a chromatic medium ([`Tracker::walk_spectral`]).
    /// A method that does not runs once per channel there, on each channel's setup.
    const SPECTRAL: bool = false;

    /// One walk.
    fn walk<R: Recorder>(&self, setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult;

    /// One walk that carries every channel of `setup`'s medium (docs/theory.md §4.4). Methods
    /// with [`Tracker::SPECTRAL`] implement it; the default, for a grey setup, is the grey walk
    /// in every channel.
    #[inline]
    fn walk_spectral<R: Recorder>(
        &self,
        setup: &Setup,
        rng: &mut WalkRng,
        recorder: &mut R,
    ) -> SpectralWalk {
        self.walk(setup, rng, recorder).broadcast()
    }

    /// Runs `walks` (walk `i` seeded by `(seed, i)`) with traces off in a batched kernel of its
    /// own, handing each walk's result, the same to the bit as [`Tracker::walk`]'s, to
    /// `sink` in any order. Returns `false`, having run nothing, when it has no such kernel.
    #[inline]
    fn run_batch(
        &self,
        _setup: &Setup,
        _seed: u64,
        _walks: Walks,
        _sink: &mut impl WalkSink,
    ) -> bool {
        false
    }

    /// Its expected cost and variance, where closed forms exist.
    fn expected(&self, _setup: &Setup, _reference: &Reference) -> Expected {
        Expected::default()
    }

    /// What it chose for itself on this setup, in one line, where a setting leaves the choice to
    /// it (unbiased ray marching's comb size from the control, the terms a power series always
    /// takes): shown beside its settings.
    fn prepared_note(&self, _setup: &Setup) -> Option<String> {
        None
    }
}

/// The checks shared by all methods that walk the majorant: bounding, empty cells, sampled fits.
pub fn common_check(info: &MethodInfo, setup: &Setup) -> Result<Vec<String>, MethodError> {
    let mut warnings = Vec::new();
    let bound = &setup.diagnostics.bound;
    if info.uses_majorant && !bound.bounding {
        if info.needs_bound {
            if !setup.allow_bias {
                return Err(MethodError::NotBounding {
                    method: info.name,
                    what: "the majorant".into(),
                    intervals: bound.intervals_text(),
                    deficit: bound.largest_deficit,
                });
            }
            warnings.push(format!(
                "majorant does not bound on {}: {} is biased here",
                bound.intervals_text(),
                info.name
            ));
        } else {
            warnings.push(format!(
                "majorant does not bound on {}: {} stays unbiased, with more variance",
                bound.intervals_text(),
                info.name
            ));
        }
    }
    if info.uses_majorant && !setup.diagnostics.empty_cells.is_empty() {
        warnings.push(format!(
            "majorant is zero on {} cell(s) where μt > 0: no collision can be sampled there, so \
             every estimate is biased",
            setup.diagnostics.empty_cells.len()
        ));
    }
    if info.uses_majorant && !setup.diagnostics.fit_guaranteed {
        warnings.push(
            "the grid majorant was fitted to sampled maxima of an expression: bounding is not \
             guaranteed"
                .into(),
        );
    }
    Ok(warnings)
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

        impl Method {
            /// All methods, in the order the command line lists them.
            pub const ALL: &'static [Method] = &[$(Method::$variant),*];

            /// What the registry knows of it.
            pub fn info(self) -> &'static MethodInfo {
                match self {
                    $(Method::$variant => &<$handler as Tracker>::INFO,)*
                }
            }

            /// The method prepared on `setup`, ready to walk; an error names a setting or part
            /// of the scene that it cannot use.
            pub fn prepare(self, setup: &Arc<Setup>) -> Result<Prepared, MethodError> {
                let data = match self {
                    $(Method::$variant => Data::$variant(<$handler as Prepare>::prepare(setup)?),)*
                };
                // A method that carries one channel runs once per channel of a chromatic medium.
                let channels = match &setup.channels {
                    Some([red, green, blue]) if !self.is_spectral() => Some(Box::new([
                        self.prepare(red)?,
                        self.prepare(green)?,
                        self.prepare(blue)?,
                    ])),
                    _ => None,
                };
                Ok(Prepared {
                    method: self,
                    setup: Arc::clone(setup),
                    data,
                    channels,
                })
            }

            /// Whether one walk carries every channel of a chromatic medium
            /// ([`Tracker::SPECTRAL`]); the others run once per channel.
            pub fn is_spectral(self) -> bool {
                match self {
                    $(Method::$variant => <$handler as Tracker>::SPECTRAL,)*
                }
            }
        }

        impl Prepared {
            /// Whether it can run: `Ok` with warnings, or an error that says why not. Run once
            /// per channel, it is checked on each, and a warning names its channel.
            pub fn check(&self) -> Result<Vec<String>, MethodError> {
                if let Some(channels) = &self.channels {
                    let mut warnings: Vec<String> = Vec::new();
                    for (name, prepared) in CHANNEL_NAMES.iter().zip(channels.iter()) {
                        for warning in prepared.check()? {
                            let warning = format!("channel {name}: {warning}");
                            if !warnings.contains(&warning) {
                                warnings.push(warning);
                            }
                        }
                    }
                    return Ok(warnings);
                }
                match &self.data {
                    $(Data::$variant(method) => method.check(&self.setup),)*
                }
            }

            /// One walk, recording its events into `recorder`. Through a chromatic medium it is
            /// [`Prepared::walk_spectral`] summarised: the mean of the channels' estimates and
            /// samples.
            #[inline]
            pub fn walk<R: Recorder>(&self, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
                if self.setup.channels.is_some() {
                    return self.walk_spectral(rng, recorder).grey_summary();
                }
                self.walk_grey(rng, recorder)
            }

            /// One walk of the method's own through its setup's `medium`.
            #[inline]
            fn walk_grey<R: Recorder>(&self, rng: &mut WalkRng, recorder: &mut R) -> WalkResult {
                match &self.data {
                    $(Data::$variant(method) => method.walk(&self.setup, rng, recorder),)*
                }
            }

            /// One walk that carries every channel (docs/theory.md §4.4): a spectral method's
            /// own, or, for a method of one channel through a chromatic medium, one walk per
            /// channel, whose events name their channel.
            #[inline]
            pub fn walk_spectral<R: Recorder>(
                &self,
                rng: &mut WalkRng,
                recorder: &mut R,
            ) -> SpectralWalk {
                if let Some(channels) = &self.channels {
                    return per_channel_walk(channels, rng, recorder);
                }
                match &self.data {
                    $(Data::$variant(method) => method.walk_spectral(&self.setup, rng, recorder),)*
                }
            }

            /// [`Tracker::run_batch`]: `walks` in the method's batched kernel, if it has one.
            #[inline]
            pub fn run_batch(
                &self,
                seed: u64,
                walks: std::ops::Range<u64>,
                sink: &mut impl WalkSink,
            ) -> bool {
                if self.setup.channels.is_some() {
                    return false;
                }
                match &self.data {
                    $(Data::$variant(method) => method.run_batch(&self.setup, seed, walks, sink),)*
                }
            }

            /// [`Tracker::prepared_note`]: what it chose for itself on its setup (on a
            /// chromatic medium walked once per channel, the red channel's).
            pub fn prepared_note(&self) -> Option<String> {
                if let Some(channels) = &self.channels {
                    return channels[0].prepared_note();
                }
                match &self.data {
                    $(Data::$variant(method) => method.prepared_note(&self.setup),)*
                }
            }

            /// Closed forms of its cost and variance (none through a chromatic medium).
            pub fn expected(&self, reference: &Reference) -> Expected {
                if self.setup.channels.is_some() {
                    return Expected::default();
                }
                match &self.data {
                    $(Data::$variant(method) => method.expected(&self.setup, reference),)*
                }
            }
        }
    };
}

/// A method prepared on a setup: the setup, shared, and what the method made of it for itself.
#[derive(Debug)]
pub struct Prepared {
    method: Method,
    setup: Arc<Setup>,
    data: Data,
    /// For a method of one channel through a chromatic medium: the method on each channel.
    channels: Option<Box<[Prepared; CHANNELS]>>,
}

/// One walk per channel of `channels`, one after the other on one generator, into one
/// chromatic walk; each event names its channel.
#[inline]
fn per_channel_walk<R: Recorder>(
    channels: &[Prepared; CHANNELS],
    rng: &mut WalkRng,
    recorder: &mut R,
) -> SpectralWalk {
    let mut walk = SpectralWalk::default();
    for (channel, prepared) in channels.iter().enumerate() {
        let result = prepared.walk_grey(
            rng,
            &mut InChannel {
                recorder: &mut *recorder,
                channel: channel as u8,
            },
        );
        walk.estimate[channel] = result.estimate;
        walk.samples[channel] = result.sample.map(|sample| SpectralSample {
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

impl SpectralWalk {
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
                    weight: super::spectrum::mean(sample.weights),
                    event: sample.event,
                }),
            tentative: self.tentative,
            lookups: self.lookups,
            capped: self.capped,
        }
    }
}

/// `μt` of every channel at `t`: one lookup.
#[inline(always)]
pub fn sigma_t_rgb(media: [&Medium; CHANNELS], t: f64) -> Rgb {
    [
        media[0].sigma_t(t),
        media[1].sigma_t(t),
        media[2].sigma_t(t),
    ]
}

impl Prepared {
    /// [`Prepared::check`], then the cost its closed forms give with `reference`: a method whose
    /// walks are expected to take more tentative collisions than the cap is refused, for every
    /// walk would stop at the cap (biased, and each after seconds). Methods that walk the whole
    /// ray are refused by `check` already, from `∫μ̄`; this catches delta tracking's `∫μ̄T`.
    pub fn check_with(&self, reference: &Reference) -> Result<Vec<String>, MethodError> {
        let warnings = self.check()?;
        if let Some(expected) = self.expected(reference).tentative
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
