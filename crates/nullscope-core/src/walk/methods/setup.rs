#![forbid(unsafe_code)]
//! What every method runs on: the run's options ([`RunOptions`]) and the setup made once per scene
//! and options ([`Setup`]: the medium, the majorant, the control and their derived figures).

use std::ops::ControlFlow;
use std::sync::Arc;

use crate::error::MethodError;
use crate::media::light::Light;
use crate::media::majorant::{
    BoundCheck, Majorant, MajorantDiagnostics, PiecewiseConstant, check_bound_over,
};
use crate::media::medium::{Media, Medium};
use crate::media::spectrum::{CHANNELS, Rgb};
use crate::walk::describe::{MethodSettings, OptionSpec};
use crate::walk::trace::EventKind;
use crate::walk::walker::{DEFAULT_WALK_CAP, Tentative, WalkEnd, WalkRng, sample_t_maj, uniform};

/// Settings of a run that are not part of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Cap on tentative collisions (or steps) per walk.
    pub cap: u32,
    /// Run methods that need a bounding majorant on one that does not bound, with a warning.
    pub allow_bias: bool,
    /// Values of the methods' settings ([`MethodInfo::options`](super::MethodInfo::options)); the others take their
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
/// method needs, it prepares itself ([`Prepare`](super::Prepare)).
#[derive(Clone, Debug)]
pub struct Setup {
    /// The media: grey, or one medium per channel.
    media: Media,
    /// The length `L` of the ray.
    length: f64,
    /// The majorant `μ̄`.
    pub majorant: PiecewiseConstant,
    /// Its diagnostics.
    pub(crate) diagnostics: MajorantDiagnostics,
    /// The control medium `μc`.
    pub control: PiecewiseConstant,
    /// Where the control exceeds `μt` (it must not, for decomposition tracking).
    pub(crate) control_check: BoundCheck,
    /// `∫_0^L μc`.
    pub(crate) control_depth: f64,
    /// `∫_0^L μ̄` as a majorant optical depth, for next-flight estimates.
    pub(crate) majorant_depth: f64,
    /// Cap on tentative collisions per walk.
    pub cap: u32,
    /// Whether bias is allowed.
    pub allow_bias: bool,
    /// The methods' settings.
    pub settings: MethodSettings,
    /// For chromatic media, the setup of each channel: that channel's medium (grey) under the
    /// same majorant and control; `diagnostics` and `control_check` are then over all three.
    /// `None` for a grey medium.
    channels: Option<[Arc<Setup>; CHANNELS]>,
    /// The point light beside the ray, for the single-scattering estimators.
    pub(crate) light: Option<Light>,
}

impl Setup {
    /// The majorant's diagnostics: where it fails to bound `μt`, its empty cells, its efficiency
    /// (over all three channels on a chromatic scene).
    pub fn diagnostics(&self) -> &MajorantDiagnostics {
        &self.diagnostics
    }

    /// Where the control exceeds `μt` (it must not, for decomposition tracking).
    pub fn control_check(&self) -> &BoundCheck {
        &self.control_check
    }

    /// `∫_0^L μc`.
    pub fn control_depth(&self) -> f64 {
        self.control_depth
    }

    /// `∫_0^L μ̄`, the majorant's optical depth.
    pub fn majorant_depth(&self) -> f64 {
        self.majorant_depth
    }

    /// The point light beside the ray, for the single-scattering estimators.
    pub fn light(&self) -> Option<&Light> {
        self.light.as_ref()
    }

    /// The setup with `light` beside the ray (a scene's light, set where the scene makes its
    /// setup).
    pub(crate) fn with_light(mut self, light: Option<Light>) -> Self {
        self.light = light;
        self
    }

    /// Prepares media (a grey [`Medium`] or one per channel), a majorant and a control for walks.
    /// Its settings are checked against the methods' options where a method is prepared on it
    /// ([`crate::walk::methods::check_settings`]), and where a scene makes it.
    pub fn new(
        media: impl Into<Media>,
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
        let media = media.into();
        let channels = match &media {
            Media::Grey(_) => None,
            Media::Rgb(channels) => {
                let channel = |medium: &Medium| -> Result<Arc<Self>, MethodError> {
                    Ok(Arc::new(Self::new(
                        medium.clone(),
                        majorant,
                        control.clone(),
                        options,
                    )?))
                };
                Some([
                    channel(&channels[0])?,
                    channel(&channels[1])?,
                    channel(&channels[2])?,
                ])
            }
        };
        Ok(Self {
            length: media.length(),
            diagnostics: MajorantDiagnostics::over(media.as_slice(), majorant),
            control_check: check_bound_over(media.as_slice(), &control, true),
            control_depth: control.integral(),
            majorant_depth: majorant.function.integral(),
            majorant: majorant.function.clone(),
            control,
            cap: options.cap,
            allow_bias: options.allow_bias,
            settings: options.settings.clone(),
            media,
            channels,
            light: None,
        })
    }

    /// Its media: grey, or one medium per channel.
    pub fn media(&self) -> &Media {
        &self.media
    }

    /// The medium that a method of one channel walks, which the registry runs only on a grey
    /// setup (a grey scene's, or one channel's of a chromatic scene: [`Setup::channel_setups`]).
    /// Code that may see chromatic media reads [`Setup::media`]; in debug builds this checks
    /// that it is not asked of them.
    #[inline(always)]
    pub(crate) fn medium(&self) -> &Medium {
        debug_assert!(
            !self.media.is_chromatic(),
            "a medium of one channel asked of a chromatic setup"
        );
        match &self.media {
            Media::Grey(medium) => medium,
            Media::Rgb(channels) => &channels[0],
        }
    }

    /// The length `L` of the ray.
    #[inline(always)]
    pub fn length(&self) -> f64 {
        self.length
    }

    /// For chromatic media, the setup of each channel (each grey); `None` for a grey medium.
    pub fn channel_setups(&self) -> Option<&[Arc<Setup>; CHANNELS]> {
        self.channels.as_ref()
    }

    /// Whether the medium differs by channel.
    pub fn is_chromatic(&self) -> bool {
        self.media.is_chromatic()
    }

    /// The medium of each channel: the same grey medium three times for a grey setup.
    #[inline(always)]
    pub fn channel_media(&self) -> [&Medium; CHANNELS] {
        self.media.channels()
    }

    /// Walks the tentative collisions of the whole ray `[0, L)` against `μ̄`, at most `cap` of
    /// them, handing each to `handler` (docs/theory.md §3.2).
    #[inline(always)]
    pub fn sample_t_maj<H>(&self, rng: &mut WalkRng, handler: H) -> (WalkEnd, u32)
    where
        H: FnMut(Tentative, &mut WalkRng) -> ControlFlow<()>,
    {
        sample_t_maj(&self.majorant, 0.0, self.length(), rng, self.cap, handler)
    }

    /// `T_μ̄(t, L) = exp(−∫_t^L μ̄)`, for `t` in majorant cell `segment`.
    #[inline(always)]
    pub fn majorant_transmittance_to_end(&self, t: f64, segment: usize) -> f64 {
        (-(self.majorant_depth - self.majorant.integral_to_in(t, segment))).exp()
    }

    /// Draws absorption or scattering for a real collision at `t` where `μt = sigma_t`, in the
    /// medium of a grey setup (crate-private, as [`Setup::medium`] is: a chromatic setup has no
    /// one medium to draw from).
    #[inline(always)]
    pub(crate) fn real_event(&self, t: f64, sigma_t: f64, rng: &mut WalkRng) -> EventKind {
        classify(self.medium(), t, sigma_t, rng)
    }

    /// The value of `spec` on this ray: the one given, or its default.
    pub fn setting(&self, spec: &OptionSpec) -> f64 {
        self.settings.value(spec, self.length())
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

/// `μt` of every channel at `t`: one lookup.
#[inline(always)]
pub fn sigma_t_rgb(media: [&Medium; CHANNELS], t: f64) -> Rgb {
    [
        media[0].sigma_t(t),
        media[1].sigma_t(t),
        media[2].sigma_t(t),
    ]
}
