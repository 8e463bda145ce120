#![forbid(unsafe_code)]
//! The medium along the ray: extinction as a sum of components (overlapping volumes), albedo, and
//! the exact optical depth and its inverse.
//!
//! A [`Medium`] is one channel. A scene's [`Media`] say which it has: one grey medium for every
//! wavelength, or one per channel sharing one majorant ([`Medium::channels`]).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::media::cubic::{CubicPiece, CubicProfile};
use crate::media::expression::ExpressionProfile;
use crate::media::profile::{KindedLookup, LinearProfile, ProfilePoint};
use crate::media::spectrum::{CHANNEL_NAMES, CHANNELS, ChannelValue, Rgb, rgb_of};

/// One extinction component as a scene describes it. Every value may be grey (one number) or
/// chromatic (`[r, g, b]`, docs/theory.md §4.4): the `*Rgb` variants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawComponent", into = "RawComponent")]
pub enum ComponentSpec {
    /// The same extinction everywhere.
    Homogeneous(f64),
    /// Linear between points `(t, μ)`, sorted by `t`; a repeated `t` makes a jump. The end values
    /// hold beyond the first and last points.
    PiecewiseLinear(Vec<ProfilePoint>),
    /// An expression in `t`, such as `1 + 0.8*sin(6*t)`.
    Expression(String),
    /// The same extinction everywhere, per channel: `{"homogeneous": [r, g, b]}`.
    HomogeneousRgb(Rgb),
    /// Linear between points `(t, [r, g, b])`: `{"piecewise_linear": [[0, [1, 2, 3]], …]}`.
    PiecewiseLinearRgb(Vec<RgbPoint>),
    /// One expression per channel: `{"expression": ["1 + t", "2 + t", "4 + t"]}`.
    ExpressionRgb([String; CHANNELS]),
    /// Cubic on contiguous pieces covering `[0, L]`, each row `[t0, t1, c0, c1, c2, c3]` for
    /// `μ = c0 + c1·s + c2·s² + c3·s³` with `s = t − t0`: the density along a ray through a grid
    /// that is looked up trilinearly (`crate::grid`).
    PiecewiseCubic(Vec<CubicRow>),
    /// Cubic pieces with coefficients per channel: rows `[t0, t1, [[c0, c1, c2, c3] × 3]]`.
    PiecewiseCubicRgb(Vec<CubicRgbRow>),
}

/// A grey cubic piece as a file writes it: `[t0, t1, c0, c1, c2, c3]`.
pub type CubicRow = [f64; 6];

/// A chromatic cubic piece: `t0`, `t1` and the four coefficients of each channel.
pub type CubicRgbRow = (f64, f64, [[f64; 4]; CHANNELS]);

/// A point `(t, [r, g, b])` of a chromatic piecewise-linear profile.
pub type RgbPoint = (f64, Rgb);

/// A component as a file writes it, before grey and chromatic values are told apart.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawComponent {
    Homogeneous(ChannelValue),
    PiecewiseLinear(Vec<(f64, ChannelValue)>),
    Expression(RawExpression),
    PiecewiseCubic(Vec<RawCubicRow>),
}

/// A cubic row, grey or chromatic.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum RawCubicRow {
    Grey(CubicRow),
    Channels(CubicRgbRow),
}

/// One expression, or one per channel.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum RawExpression {
    Grey(String),
    Channels(Vec<String>),
}

impl TryFrom<RawComponent> for ComponentSpec {
    type Error = String;

    fn try_from(raw: RawComponent) -> Result<Self, String> {
        Ok(match raw {
            RawComponent::Homogeneous(ChannelValue::Grey(mu)) => Self::Homogeneous(mu),
            RawComponent::Homogeneous(ChannelValue::Channels(values)) => {
                Self::HomogeneousRgb(rgb_of(&values).map_err(|m| format!("homogeneous: {m}"))?)
            }
            RawComponent::PiecewiseLinear(points) => {
                let chromatic = points
                    .first()
                    .is_some_and(|(_, value)| value.is_chromatic());
                for (index, (_, value)) in points.iter().enumerate() {
                    if value.is_chromatic() != chromatic {
                        let (this, first) = if chromatic {
                            ("grey", "RGB")
                        } else {
                            ("RGB", "grey")
                        };
                        return Err(format!(
                            "piecewise_linear[{index}]: this point is {this} but the first is \
                             {first}; give every point of a profile as one number or every \
                             point as [r, g, b]"
                        ));
                    }
                }
                if chromatic {
                    let mut rgb_points = Vec::with_capacity(points.len());
                    for (index, (t, value)) in points.iter().enumerate() {
                        let ChannelValue::Channels(values) = value else {
                            continue;
                        };
                        let rgb = rgb_of(values)
                            .map_err(|m| format!("piecewise_linear[{index}]: {m}"))?;
                        rgb_points.push((*t, rgb));
                    }
                    Self::PiecewiseLinearRgb(rgb_points)
                } else {
                    Self::PiecewiseLinear(
                        points
                            .iter()
                            .map(|(t, value)| [*t, value.channel(0)])
                            .collect(),
                    )
                }
            }
            RawComponent::PiecewiseCubic(rows) => {
                let chromatic = matches!(rows.first(), Some(RawCubicRow::Channels(_)));
                let mixed = rows
                    .iter()
                    .position(|row| matches!(row, RawCubicRow::Channels(_)) != chromatic);
                if let Some(index) = mixed {
                    return Err(format!(
                        "piecewise_cubic[{index}]: give every row as [t0, t1, c0, c1, c2, c3] \
                         or every row as [t0, t1, [[c0, c1, c2, c3] for r, g and b]]"
                    ));
                }
                if chromatic {
                    Self::PiecewiseCubicRgb(
                        rows.into_iter()
                            .filter_map(|row| match row {
                                RawCubicRow::Channels(row) => Some(row),
                                RawCubicRow::Grey(_) => None,
                            })
                            .collect(),
                    )
                } else {
                    Self::PiecewiseCubic(
                        rows.into_iter()
                            .filter_map(|row| match row {
                                RawCubicRow::Grey(row) => Some(row),
                                RawCubicRow::Channels(_) => None,
                            })
                            .collect(),
                    )
                }
            }
            RawComponent::Expression(RawExpression::Grey(text)) => Self::Expression(text),
            RawComponent::Expression(RawExpression::Channels(texts)) => {
                let count = texts.len();
                Self::ExpressionRgb(<[String; CHANNELS]>::try_from(texts).map_err(|_| {
                    format!(
                        "expression: give one expression, or {CHANNELS} (one per channel r, g, \
                         b); got {count}"
                    )
                })?)
            }
        })
    }
}

impl From<ComponentSpec> for RawComponent {
    fn from(spec: ComponentSpec) -> Self {
        match spec {
            ComponentSpec::Homogeneous(mu) => Self::Homogeneous(ChannelValue::Grey(mu)),
            ComponentSpec::PiecewiseLinear(points) => Self::PiecewiseLinear(
                points
                    .into_iter()
                    .map(|[t, mu]| (t, ChannelValue::Grey(mu)))
                    .collect(),
            ),
            ComponentSpec::Expression(text) => Self::Expression(RawExpression::Grey(text)),
            ComponentSpec::HomogeneousRgb(rgb) => {
                Self::Homogeneous(ChannelValue::Channels(rgb.to_vec()))
            }
            ComponentSpec::PiecewiseLinearRgb(points) => Self::PiecewiseLinear(
                points
                    .into_iter()
                    .map(|(t, rgb)| (t, ChannelValue::Channels(rgb.to_vec())))
                    .collect(),
            ),
            ComponentSpec::ExpressionRgb(texts) => {
                Self::Expression(RawExpression::Channels(texts.to_vec()))
            }
            ComponentSpec::PiecewiseCubic(rows) => {
                Self::PiecewiseCubic(rows.into_iter().map(RawCubicRow::Grey).collect())
            }
            ComponentSpec::PiecewiseCubicRgb(rows) => {
                Self::PiecewiseCubic(rows.into_iter().map(RawCubicRow::Channels).collect())
            }
        }
    }
}

impl ComponentSpec {
    /// A short human name of the kind ("homogeneous", "piecewise linear", "expression").
    pub fn kind_name(&self) -> &'static str {
        match self {
            Self::Homogeneous(_) => "homogeneous",
            Self::PiecewiseLinear(_) => "piecewise linear",
            Self::Expression(_) => "expression",
            Self::HomogeneousRgb(_) => "homogeneous RGB",
            Self::PiecewiseLinearRgb(_) => "piecewise linear RGB",
            Self::ExpressionRgb(_) => "expression RGB",
            Self::PiecewiseCubic(_) => "piecewise cubic",
            Self::PiecewiseCubicRgb(_) => "piecewise cubic RGB",
        }
    }

    /// The number of points of a piecewise-linear profile (0 for any other kind).
    pub fn point_count(&self) -> usize {
        match self {
            Self::PiecewiseLinear(points) => points.len(),
            Self::PiecewiseLinearRgb(points) => points.len(),
            _ => 0,
        }
    }

    /// The `t` of each point of a piecewise-linear profile (none for any other kind).
    pub fn point_ts(&self) -> impl Iterator<Item = f64> + '_ {
        let (grey, rgb): (&[[f64; 2]], &[RgbPoint]) = match self {
            Self::PiecewiseLinear(points) => (points, &[]),
            Self::PiecewiseLinearRgb(points) => (&[], points),
            _ => (&[], &[]),
        };
        grey.iter()
            .map(|point| point[0])
            .chain(rgb.iter().map(|(t, _)| *t))
    }

    /// Whether it gives a value per channel.
    pub fn is_chromatic(&self) -> bool {
        matches!(
            self,
            Self::HomogeneousRgb(_)
                | Self::PiecewiseLinearRgb(_)
                | Self::ExpressionRgb(_)
                | Self::PiecewiseCubicRgb(_)
        )
    }

    /// The grey component of channel `channel` (a grey component is the same in every one).
    pub fn channel(&self, channel: usize) -> Self {
        match self {
            Self::HomogeneousRgb(rgb) => Self::Homogeneous(rgb[channel]),
            Self::PiecewiseLinearRgb(points) => {
                Self::PiecewiseLinear(points.iter().map(|(t, rgb)| [*t, rgb[channel]]).collect())
            }
            Self::ExpressionRgb(texts) => Self::Expression(texts[channel].clone()),
            Self::PiecewiseCubicRgb(rows) => Self::PiecewiseCubic(
                rows.iter()
                    .map(|(t0, t1, coefficients)| {
                        let [c0, c1, c2, c3] = coefficients[channel];
                        [*t0, *t1, c0, c1, c2, c3]
                    })
                    .collect(),
            ),
            grey => grey.clone(),
        }
    }
}

/// Albedo as a scene describes it: one value, or one per component, each grey or `[r, g, b]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AlbedoSpec {
    /// The same albedo for all matter.
    Constant(f64),
    /// One albedo per extinction component, in the same order.
    PerComponent(Vec<f64>),
    /// One albedo per extinction component, each one number or `[r, g, b]`.
    PerComponentRgb(Vec<ChannelValue>),
}

impl Default for AlbedoSpec {
    fn default() -> Self {
        Self::Constant(1.0)
    }
}

impl AlbedoSpec {
    /// Whether some component's albedo differs by channel.
    pub fn is_chromatic(&self) -> bool {
        match self {
            Self::PerComponentRgb(values) => values.iter().any(ChannelValue::is_chromatic),
            _ => false,
        }
    }

    /// The grey albedo of channel `channel`.
    pub fn channel(&self, channel: usize) -> Self {
        match self {
            Self::PerComponentRgb(values) => {
                Self::PerComponent(values.iter().map(|value| value.channel(channel)).collect())
            }
            grey => grey.clone(),
        }
    }
}

/// A validated extinction component on `[0, L]`.
#[derive(Clone, Debug)]
pub enum Component {
    /// Constant extinction.
    Homogeneous(f64),
    /// Piecewise-linear extinction.
    PiecewiseLinear(LinearProfile),
    /// Extinction from an expression.
    Expression(Box<ExpressionProfile>),
    /// Piecewise-cubic extinction (a ray through a trilinear grid).
    PiecewiseCubic(CubicProfile),
}

impl Component {
    /// `μ(t)` of this component alone.
    #[inline]
    pub fn sigma_t(&self, t: f64) -> f64 {
        match self {
            Self::Homogeneous(mu) => *mu,
            Self::PiecewiseLinear(profile) => profile.eval(t),
            Self::Expression(expression) => expression.eval(t),
            Self::PiecewiseCubic(profile) => profile.eval(t),
        }
    }

    /// `τ(0, t)` of this component alone: exact but for an expression's quadrature.
    pub fn optical_depth_to(&self, t: f64) -> f64 {
        match self {
            Self::Homogeneous(mu) => mu * t,
            Self::PiecewiseLinear(profile) => profile.optical_depth_to(t),
            Self::Expression(expression) => expression.optical_depth_to(t),
            Self::PiecewiseCubic(profile) => profile.optical_depth_to(t),
        }
    }

    /// `τ(0, L)` of this component alone.
    pub fn total_optical_depth(&self, length: f64) -> f64 {
        match self {
            Self::Homogeneous(mu) => mu * length,
            Self::PiecewiseLinear(profile) => profile.total_optical_depth(),
            Self::Expression(expression) => expression.total_optical_depth(),
            Self::PiecewiseCubic(profile) => profile.total_optical_depth(),
        }
    }
}

/// A validated medium: extinction `μt(t) = Σ_k μt,k(t) ≥ 0` on `[0, L]`, and albedo.
///
/// The homogeneous and piecewise-linear components are merged at construction into one indexed
/// piecewise-linear profile, so a lookup costs one indexed segment read plus one evaluation per
/// expression component, however many components and points there are.
#[derive(Clone, Debug)]
pub struct Medium {
    length: f64,
    components: Vec<Component>,
    /// Sum of the homogeneous and piecewise-linear components.
    linear: LinearProfile,
    /// Indices into `components` of the components evaluated out of line: the expressions and
    /// the piecewise-cubic ones.
    expression_indices: Vec<usize>,
    /// Whether some component is an expression (its optical depth is a quadrature).
    has_expression: bool,
    /// All of `μt` as one piecewise-cubic profile, when some component is cubic and none is an
    /// expression: its optical depth, inverse and extrema are then exact.
    cubic: Option<CubicProfile>,
    albedo: Albedo,
}

/// A lookup of `μt(t)`: the whole [`Medium`], or its [`LinearProfile`] alone when that is all of
/// it ([`Medium::linear_only`]). Walkers are generic over it, so that the common case compiles to
/// a loop without a call.
pub trait SigmaT {
    /// Whether [`SigmaT::sigma_t_lanes`] is faster than a lookup per lane (an expression
    /// evaluated over lane vectors), so that the lane kernel gathers its lookups.
    const LANES_AT_ONCE: bool = false;

    /// `μt(t)`.
    fn sigma_t(&self, t: f64) -> f64;

    /// Whether [`SigmaT::prefetch`] is worth calling ahead of lookups: a profile whose table is
    /// too large for the cache to keep at hand.
    fn prefetches(&self) -> bool {
        false
    }

    /// Starts bringing into the cache what `sigma_t(t)` reads, for a lookup a little later;
    /// changes no value. Returns a guess for [`SigmaT::sigma_t_guessed`]`(_, t)`, so that the
    /// lookup does not repeat the work of finding what to fetch.
    #[inline(always)]
    fn prefetch(&self, _t: f64) -> usize {
        0
    }

    /// Whether [`SigmaT::sigma_t_guessed`] is sooner than [`SigmaT::sigma_t`] for the guess of
    /// [`SigmaT::prefetch`] (a warped index, whose guess takes a read and an interpolation),
    /// so that the kernel keeps the guesses; elsewhere it lets them go, which costs less.
    const KEEPS_GUESSES: bool = false;

    /// `sigma_t(t)`, to the bit, for any `guess`; sooner for the one that
    /// [`SigmaT::prefetch`]`(t)` returned.
    #[inline(always)]
    fn sigma_t_guessed(&self, _guess: usize, t: f64) -> f64 {
        self.sigma_t(t)
    }

    /// `μt` at every `t` of `ts`.
    #[inline(always)]
    fn sigma_t_lanes<const N: usize>(&self, ts: &[f64; N]) -> [f64; N] {
        let mut sigma_t = [0.0; N];
        for lane in 0..N {
            sigma_t[lane] = self.sigma_t(ts[lane]);
        }
        sigma_t
    }
}

impl SigmaT for Medium {
    const LANES_AT_ONCE: bool = true;

    #[inline(always)]
    fn sigma_t(&self, t: f64) -> f64 {
        Medium::sigma_t(self, t)
    }

    /// The linear part lane by lane, and each expression over the lane vector: its compiled
    /// program where it has one (`program.rs`), within its tolerance of exmex's value, else
    /// exmex's lane by lane.
    #[inline(always)]
    fn sigma_t_lanes<const N: usize>(&self, ts: &[f64; N]) -> [f64; N] {
        let mut sigma_t = [0.0; N];
        // Where every component is an expression the linear part is 0 everywhere.
        if self.expression_indices.len() < self.components.len() {
            sigma_t = linear_lanes(&self.linear, ts);
        }
        for &index in &self.expression_indices {
            match &self.components[index] {
                Component::Expression(expression) => {
                    let values = expression.eval_lanes(ts);
                    for lane in 0..N {
                        sigma_t[lane] += values[lane];
                    }
                }
                component => {
                    for lane in 0..N {
                        sigma_t[lane] += component.sigma_t(ts[lane]);
                    }
                }
            }
        }
        sigma_t
    }
}

/// `profile` at every `t` of `ts`, the kind of its index dispatched on once: out of line, so that
/// a lane kernel's loop over expressions does not carry every kind of lookup (inlined, they cost
/// the expression scenario of `nullscope bench` a sixth of its speed).
#[inline(never)]
fn linear_lanes<const N: usize>(profile: &LinearProfile, ts: &[f64; N]) -> [f64; N] {
    fn each<const N: usize>(ts: &[f64; N], eval: impl Fn(f64) -> f64) -> [f64; N] {
        let mut values = [0.0; N];
        for lane in 0..N {
            values[lane] = eval(ts[lane]);
        }
        values
    }
    match profile.kinded() {
        KindedLookup::Buckets(lookup) => each(ts, |t| lookup.eval(t)),
        KindedLookup::Direct(lookup) => each(ts, |t| lookup.eval(t)),
        KindedLookup::DirectOnGrid(lookup) => each(ts, |t| lookup.eval(t)),
        KindedLookup::Warped(lookup) => each(ts, |t| lookup.eval(t)),
    }
}

impl SigmaT for LinearProfile {
    #[inline(always)]
    fn sigma_t(&self, t: f64) -> f64 {
        self.eval(t)
    }
}

/// A profile lookup of an index kind known ahead ([`LinearProfile::kinded`]): the lane kernel's
/// loop then holds no branch on the kind.
impl<const KIND: u8> SigmaT for crate::numerics::unchecked::OfKind<'_, KIND> {
    #[inline(always)]
    fn sigma_t(&self, t: f64) -> f64 {
        self.eval(t)
    }

    const KEEPS_GUESSES: bool = KIND == crate::numerics::unchecked::Index::Warped as u8;

    fn prefetches(&self) -> bool {
        crate::numerics::unchecked::OfKind::prefetches(*self)
    }

    #[inline(always)]
    fn prefetch(&self, t: f64) -> usize {
        crate::numerics::unchecked::OfKind::prefetch(*self, t)
    }

    #[inline(always)]
    fn sigma_t_guessed(&self, guess: usize, t: f64) -> f64 {
        self.eval_guessed(guess, t)
    }
}

/// The media of a scene or setup: one grey medium for every channel, or one per channel. Code that
/// means one channel says which: [`Media::grey`], [`Media::channel`], or a `match`.
#[derive(Clone, Debug)]
// The grey medium stays inline, where every walk reads it (an `allow`, not an `expect`: on
// wasm32 the variants are closer in size).
#[allow(clippy::large_enum_variant)]
pub enum Media {
    /// One medium for every channel.
    Grey(Medium),
    /// A medium per channel (red, green, blue), all of one length.
    Rgb(Arc<[Medium; CHANNELS]>),
}

impl From<Medium> for Media {
    fn from(medium: Medium) -> Self {
        Self::Grey(medium)
    }
}

impl From<[Medium; CHANNELS]> for Media {
    fn from(channels: [Medium; CHANNELS]) -> Self {
        Self::Rgb(Arc::new(channels))
    }
}

impl Media {
    /// Builds and checks the media a scene's values describe: grey when no value is given per
    /// channel, else one medium per channel ([`Medium::new`], [`Medium::channels`]).
    pub fn new(
        length: f64,
        extinction: &[ComponentSpec],
        albedo: &AlbedoSpec,
    ) -> Result<Self, SceneError> {
        if extinction.iter().any(ComponentSpec::is_chromatic) || albedo.is_chromatic() {
            Ok(Self::Rgb(Arc::new(Medium::channels(
                length, extinction, albedo,
            )?)))
        } else {
            Ok(Self::Grey(Medium::new(length, extinction, albedo)?))
        }
    }

    /// Whether the media differ by channel.
    pub fn is_chromatic(&self) -> bool {
        matches!(self, Self::Rgb(_))
    }

    /// The grey medium; `None` for chromatic media.
    #[inline(always)]
    pub fn grey(&self) -> Option<&Medium> {
        match self {
            Self::Grey(medium) => Some(medium),
            Self::Rgb(_) => None,
        }
    }

    /// The medium of `channel` (0, 1, 2 for red, green, blue): the grey medium in every channel.
    /// A channel past the last is the last.
    #[inline(always)]
    pub fn channel(&self, channel: usize) -> &Medium {
        match self {
            Self::Grey(medium) => medium,
            Self::Rgb(channels) => &channels[channel.min(CHANNELS - 1)],
        }
    }

    /// The medium of each channel: the grey medium three times for grey media.
    #[inline(always)]
    pub fn channels(&self) -> [&Medium; CHANNELS] {
        match self {
            Self::Grey(medium) => [medium; CHANNELS],
            Self::Rgb(channels) => [&channels[0], &channels[1], &channels[2]],
        }
    }

    /// The distinct media: one for grey media, three for chromatic ones.
    pub fn as_slice(&self) -> &[Medium] {
        match self {
            Self::Grey(medium) => std::slice::from_ref(medium),
            Self::Rgb(channels) => &channels[..],
        }
    }

    /// The length `L` of the ray (the same in every channel).
    #[inline(always)]
    pub fn length(&self) -> f64 {
        self.channel(0).length()
    }

    /// The largest optical depth `τ(0, L)` over the channels.
    pub fn max_optical_depth(&self) -> f64 {
        self.as_slice()
            .iter()
            .map(Medium::total_optical_depth)
            .fold(0.0, f64::max)
    }
}

/// A validated albedo.
#[derive(Clone, Debug, PartialEq)]
pub enum Albedo {
    /// One albedo for all matter.
    Constant(f64),
    /// One per component.
    PerComponent(Vec<f64>),
}

impl Medium {
    /// Builds and checks a grey medium. Errors name the offending field (`length`,
    /// `extinction[k]…`, `albedo…`); a chromatic value is refused (see [`Medium::channels`]).
    pub fn new(
        length: f64,
        extinction: &[ComponentSpec],
        albedo: &AlbedoSpec,
    ) -> Result<Self, SceneError> {
        if let Some(index) = extinction.iter().position(ComponentSpec::is_chromatic) {
            return Err(SceneError::invalid(
                format!("extinction[{index}]"),
                "gives a value per channel, where one grey medium was expected",
            ));
        }
        if albedo.is_chromatic() {
            return Err(SceneError::invalid(
                "albedo",
                "gives a value per channel, where one grey medium was expected",
            ));
        }
        Self::build(length, extinction, &albedo.channel(0), None)
    }

    /// Builds and checks the medium of each channel of a scene whose values may be chromatic: a
    /// grey component or albedo is the same in every channel. Errors name the field and, for a
    /// chromatic value, the channel (`extinction[0].homogeneous (channel g)`).
    pub fn channels(
        length: f64,
        extinction: &[ComponentSpec],
        albedo: &AlbedoSpec,
    ) -> Result<[Self; CHANNELS], SceneError> {
        if let AlbedoSpec::PerComponentRgb(values) = albedo {
            for (index, value) in values.iter().enumerate() {
                value.rgb().map_err(|error| {
                    SceneError::invalid(format!("albedo[{index}]"), error.to_string())
                })?;
            }
        }
        let build = |channel: usize| {
            let specs: Vec<ComponentSpec> = extinction
                .iter()
                .map(|spec| spec.channel(channel))
                .collect();
            Self::build(
                length,
                &specs,
                &albedo.channel(channel),
                Some((channel, extinction, albedo)),
            )
        };
        Ok([build(0)?, build(1)?, build(2)?])
    }

    /// Builds one channel from grey specs. `chromatic`, for a channel of a chromatic scene, gives
    /// the channel and the scene's own specs, so that an error names the channel of a value that
    /// has one.
    fn build(
        length: f64,
        extinction: &[ComponentSpec],
        albedo: &AlbedoSpec,
        chromatic: Option<(usize, &[ComponentSpec], &AlbedoSpec)>,
    ) -> Result<Self, SceneError> {
        // An error about a value given per channel names the channel.
        let channel_of = |is_chromatic: bool| {
            move |error: SceneError| match chromatic {
                Some((channel, ..)) if is_chromatic => error.in_channel(CHANNEL_NAMES[channel]),
                _ => error,
            }
        };
        let component_channel = |index: usize| {
            channel_of(
                chromatic
                    .and_then(|(_, specs, _)| specs.get(index))
                    .is_some_and(ComponentSpec::is_chromatic),
            )
        };
        let albedo_channel = |index: usize| {
            channel_of(match chromatic {
                Some((_, _, AlbedoSpec::PerComponentRgb(values))) => {
                    values.get(index).is_some_and(ChannelValue::is_chromatic)
                }
                _ => false,
            })
        };
        if !length.is_finite() || length <= 0.0 {
            return Err(SceneError::invalid(
                "length",
                format!("must be a finite number greater than 0, got {length}"),
            ));
        }
        if extinction.is_empty() {
            return Err(SceneError::invalid(
                "extinction",
                "needs at least one component",
            ));
        }
        let mut components = Vec::with_capacity(extinction.len());
        let mut homogeneous_sum = 0.0;
        let mut linear_points: Vec<&[ProfilePoint]> = Vec::new();
        let mut expression_indices = Vec::new();
        for (index, spec) in extinction.iter().enumerate() {
            let field = format!("extinction[{index}]");
            let named = |kind: &str| format!("{field}.{kind}");
            // A chromatic component names its channel: `extinction[0].homogeneous (channel g)`.
            let in_channel = component_channel(index);
            let component = match spec {
                ComponentSpec::Homogeneous(mu) => {
                    check_extinction(*mu, &named("homogeneous")).map_err(in_channel)?;
                    homogeneous_sum += mu;
                    Component::Homogeneous(*mu)
                }
                ComponentSpec::PiecewiseLinear(points) => {
                    let field = named("piecewise_linear");
                    check_points(points, &field).map_err(in_channel)?;
                    linear_points.push(points);
                    Component::PiecewiseLinear(LinearProfile::sum_of_points(length, &[points], 0.0))
                }
                ComponentSpec::Expression(text) => {
                    expression_indices.push(index);
                    Component::Expression(Box::new(
                        ExpressionProfile::new(text, length, &named("expression"))
                            .map_err(in_channel)?,
                    ))
                }
                ComponentSpec::PiecewiseCubic(rows) => {
                    expression_indices.push(index);
                    let pieces = rows
                        .iter()
                        .map(|&[t0, t1, c0, c1, c2, c3]| CubicPiece {
                            t0,
                            t1,
                            coefficients: [c0, c1, c2, c3],
                        })
                        .collect();
                    let profile = CubicProfile::new(length, pieces).map_err(|error| {
                        in_channel(SceneError::invalid(
                            format!("{}[{}]", named("piecewise_cubic"), error.index),
                            error.message,
                        ))
                    })?;
                    Component::PiecewiseCubic(profile)
                }
                chromatic_spec => {
                    return Err(SceneError::invalid(
                        field,
                        format!(
                            "a {} component in a grey medium",
                            chromatic_spec.kind_name()
                        ),
                    ));
                }
            };
            components.push(component);
        }
        let linear = LinearProfile::sum_of_points(length, &linear_points, homogeneous_sum);
        let has_expression = components
            .iter()
            .any(|component| matches!(component, Component::Expression(_)));
        let cubics: Vec<&CubicProfile> = components
            .iter()
            .filter_map(|component| match component {
                Component::PiecewiseCubic(profile) => Some(profile),
                _ => None,
            })
            .collect();
        let cubic = (!has_expression && !cubics.is_empty())
            .then(|| CubicProfile::sum(length, &linear, &cubics));
        let albedo = match albedo {
            AlbedoSpec::Constant(value) => {
                check_albedo(*value, "albedo")?;
                Albedo::Constant(*value)
            }
            AlbedoSpec::PerComponentRgb(_) => {
                return Err(SceneError::invalid(
                    "albedo",
                    "a value per channel in a grey medium",
                ));
            }
            AlbedoSpec::PerComponent(values) => {
                if values.len() != components.len() {
                    return Err(SceneError::invalid(
                        "albedo",
                        format!(
                            "has {} values but there are {} extinction components (one value \
                             per component; an RGB albedo is [[r, g, b]] for one component)",
                            values.len(),
                            components.len()
                        ),
                    ));
                }
                for (index, value) in values.iter().enumerate() {
                    check_albedo(*value, &format!("albedo[{index}]"))
                        .map_err(albedo_channel(index))?;
                }
                if values.windows(2).all(|pair| pair[0] == pair[1]) {
                    Albedo::Constant(values[0])
                } else {
                    Albedo::PerComponent(values.clone())
                }
            }
        };
        Ok(Self {
            length,
            components,
            linear,
            expression_indices,
            has_expression,
            cubic,
            albedo,
        })
    }

    /// A medium made of one of this medium's components, with that component's albedo.
    pub fn component_medium(&self, index: usize) -> Self {
        let component = self.components[index].clone();
        let linear = match &component {
            Component::Homogeneous(mu) => LinearProfile::constant(self.length, *mu),
            Component::PiecewiseLinear(profile) => profile.clone(),
            Component::Expression(_) | Component::PiecewiseCubic(_) => {
                LinearProfile::constant(self.length, 0.0)
            }
        };
        let expression_indices = match component {
            Component::Expression(_) | Component::PiecewiseCubic(_) => vec![0],
            _ => Vec::new(),
        };
        let has_expression = matches!(component, Component::Expression(_));
        let cubic = match &component {
            Component::PiecewiseCubic(profile) => Some(profile.clone()),
            _ => None,
        };
        Self {
            length: self.length,
            components: vec![component],
            linear,
            expression_indices,
            has_expression,
            cubic,
            albedo: Albedo::Constant(self.component_albedo(index)),
        }
    }

    /// The length `L` of the ray through the medium.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The validated components.
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// The albedo.
    pub fn albedo(&self) -> &Albedo {
        &self.albedo
    }

    /// The albedo of component `index`.
    pub fn component_albedo(&self, index: usize) -> f64 {
        match &self.albedo {
            Albedo::Constant(value) => *value,
            Albedo::PerComponent(values) => values[index],
        }
    }

    /// The sum of the homogeneous and piecewise-linear components.
    pub fn linear_part(&self) -> &LinearProfile {
        &self.linear
    }

    /// Whether `μt` is piecewise linear (no expression or cubic component), so that its maxima,
    /// optical depth and inverse are exact and [`Medium::linear_part`] is all of it.
    pub fn is_piecewise_linear(&self) -> bool {
        self.expression_indices.is_empty()
    }

    /// Whether `μt`'s optical depth, inverse and extrema are exact: no expression component
    /// (piecewise linear, or piecewise cubic with [`Medium::cubic_profile`]).
    pub fn is_exact(&self) -> bool {
        !self.has_expression
    }

    /// All of `μt` as one piecewise-cubic profile, when some component is cubic and none is an
    /// expression.
    pub fn cubic_profile(&self) -> Option<&CubicProfile> {
        self.cubic.as_ref()
    }

    /// Whether `μt` is one constant (only homogeneous components).
    pub fn homogeneous_value(&self) -> Option<f64> {
        let only_homogeneous = self
            .components
            .iter()
            .all(|component| matches!(component, Component::Homogeneous(_)));
        only_homogeneous.then(|| self.linear.segments()[0].mu0)
    }

    /// The piecewise-linear profile that is all of `μt`, when there is no expression component:
    /// a lookup through it holds no call, so a walker's loop keeps its state in registers.
    #[inline(always)]
    pub fn linear_only(&self) -> Option<&LinearProfile> {
        self.expression_indices.is_empty().then_some(&self.linear)
    }

    /// `μt(t)`: one lookup.
    #[inline(always)]
    pub fn sigma_t(&self, t: f64) -> f64 {
        let linear = self.linear.eval(t);
        if self.expression_indices.is_empty() {
            linear
        } else {
            // Out of line, so that the walker's loop holds no call when there is no expression
            // and keeps its state in registers.
            linear + self.expression_sigma_t(t)
        }
    }

    /// The sum of the components evaluated out of line (expressions and cubic pieces) at `t`.
    #[inline(never)]
    fn expression_sigma_t(&self, t: f64) -> f64 {
        let mut sigma_t = 0.0;
        for &index in &self.expression_indices {
            sigma_t += self.components[index].sigma_t(t);
        }
        sigma_t
    }

    /// The probability that a real collision at `t`, where the extinction is `sigma_t`, is a
    /// scattering: `μs(t) / μt(t)`.
    #[inline(always)]
    pub fn scattering_probability(&self, t: f64, sigma_t: f64) -> f64 {
        match &self.albedo {
            Albedo::Constant(value) => *value,
            // Out of line: the loop over the components would crowd every walk that inlines this.
            Albedo::PerComponent(values) => self.per_component_scattering(values, t, sigma_t),
        }
    }

    /// [`Medium::scattering_probability`] with an albedo per component: `Σ αᵢ μᵢ(t) / μt(t)`.
    #[inline(never)]
    fn per_component_scattering(&self, values: &[f64], t: f64, sigma_t: f64) -> f64 {
        if sigma_t <= 0.0 {
            return 0.0;
        }
        let sigma_s: f64 = self
            .components
            .iter()
            .zip(values)
            .map(|(component, albedo)| albedo * component.sigma_t(t))
            .sum();
        sigma_s / sigma_t
    }

    /// `τ(0, t)`: exact for piecewise-linear and cubic parts, adaptive quadrature for
    /// expressions.
    pub fn optical_depth_to(&self, t: f64) -> f64 {
        let mut tau = self.linear.optical_depth_to(t);
        for &index in &self.expression_indices {
            tau += self.components[index].optical_depth_to(t);
        }
        tau
    }

    /// `τ(a, b)`.
    pub fn optical_depth(&self, a: f64, b: f64) -> f64 {
        self.optical_depth_to(b) - self.optical_depth_to(a)
    }

    /// `τ(0, L)`.
    pub fn total_optical_depth(&self) -> f64 {
        let mut tau = self.linear.total_optical_depth();
        for &index in &self.expression_indices {
            tau += self.components[index].total_optical_depth(self.length);
        }
        tau
    }

    /// An upper estimate of the absolute error of [`Self::total_optical_depth`]: zero when it is
    /// exact.
    pub fn optical_depth_error(&self) -> f64 {
        self.expression_indices
            .iter()
            .map(|&index| match &self.components[index] {
                Component::Expression(expression) => expression.optical_depth_error(),
                _ => 0.0,
            })
            .sum()
    }

    /// The inverse of `τ(0, ·)`: the `t` where the optical depth reaches `r`, or `None` when
    /// `r ≥ τ(0, L)` (the photon escapes). Exact for piecewise-linear media; otherwise bisection
    /// safeguarded Newton on the quadrature, to `1e-13 · L`.
    pub fn invert_optical_depth(&self, r: f64) -> Option<f64> {
        if self.is_piecewise_linear() {
            return self.linear.invert_optical_depth(r);
        }
        if let Some(cubic) = &self.cubic {
            return cubic.invert_optical_depth(r);
        }
        if r.is_nan() || r >= self.total_optical_depth() {
            return None;
        }
        let r = r.max(0.0);
        let (mut lo, mut hi) = (0.0, self.length);
        let mut t = 0.5 * self.length;
        for _ in 0..200 {
            let residual = self.optical_depth_to(t) - r;
            if residual.abs() <= 1e-15 * (1.0 + r) {
                return Some(t);
            }
            if residual > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            if hi - lo <= 1e-13 * self.length {
                break;
            }
            let slope = self.sigma_t(t);
            let newton = t - residual / slope;
            t = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        Some(0.5 * (lo + hi))
    }

    /// The largest `μt` on `[a, b]`, and whether that value is exact. For expressions it is the
    /// largest of dense samples plus a margin (the largest change between neighbouring samples),
    /// which is not guaranteed to bound.
    pub fn max_on(&self, a: f64, b: f64) -> (f64, bool) {
        self.max_on_sampled(a, b, 256)
    }

    /// [`Medium::max_on`] with `samples` samples of an expression (at least 2): fits of grids
    /// with many cells take fewer per cell, so that the work of a fit stays bounded.
    pub fn max_on_sampled(&self, a: f64, b: f64, samples: usize) -> (f64, bool) {
        if self.is_piecewise_linear() {
            return (self.linear.max_on(a, b), true);
        }
        if let Some(cubic) = &self.cubic {
            return (cubic.max_on(a, b), true);
        }
        let samples = samples.max(2);
        let mut max = f64::NEG_INFINITY;
        let mut largest_step: f64 = 0.0;
        let mut previous = self.sigma_t(a);
        max = max.max(previous);
        for i in 1..=samples {
            let t = if i == samples {
                // Just left of `b`, so that a jump at `b` belongs to the next cell.
                b - (b - a) * 1e-9
            } else {
                a + (b - a) * i as f64 / samples as f64
            };
            let mu = self.sigma_t(t);
            max = max.max(mu);
            largest_step = largest_step.max((mu - previous).abs());
            previous = mu;
        }
        (max + largest_step.max(0.01 * max), false)
    }

    /// The smallest `μt` on `[a, b]`: exact for piecewise-linear media, sampled otherwise.
    pub fn min_on(&self, a: f64, b: f64) -> f64 {
        if self.is_piecewise_linear() {
            return self.linear.min_on(a, b);
        }
        if let Some(cubic) = &self.cubic {
            return cubic.min_on(a, b);
        }
        let samples = 256;
        (0..=samples)
            .map(|i| self.sigma_t(a + (b - a) * i as f64 / samples as f64))
            .fold(f64::INFINITY, f64::min)
    }
}

fn check_extinction(mu: f64, field: &str) -> Result<(), SceneError> {
    if mu.is_nan() {
        return Err(SceneError::invalid(field, "extinction is NaN"));
    }
    if mu.is_infinite() {
        return Err(SceneError::invalid(field, "extinction is infinite"));
    }
    if mu < 0.0 {
        return Err(SceneError::invalid(
            field,
            format!("extinction must be ≥ 0, got {mu}"),
        ));
    }
    Ok(())
}

fn check_albedo(value: f64, field: &str) -> Result<(), SceneError> {
    if !(0.0..=1.0).contains(&value) {
        return Err(SceneError::invalid(
            field,
            format!("albedo must be in [0, 1], got {value}"),
        ));
    }
    Ok(())
}

fn check_points(points: &[ProfilePoint], field: &str) -> Result<(), SceneError> {
    if points.is_empty() {
        return Err(SceneError::invalid(field, "the profile is empty"));
    }
    if points.len() < 2 {
        return Err(SceneError::invalid(
            field,
            "the profile needs at least 2 points",
        ));
    }
    for (index, point) in points.iter().enumerate() {
        let [t, mu] = *point;
        if !t.is_finite() {
            return Err(SceneError::invalid(
                format!("{field}[{index}]"),
                format!("t must be finite, got {t}"),
            ));
        }
        check_extinction(mu, &format!("{field}[{index}]"))?;
        if index > 0 && t < points[index - 1][0] {
            return Err(SceneError::invalid(
                format!("{field}[{index}]"),
                format!(
                    "t = {t} comes after t = {}; points must be sorted by t",
                    points[index - 1][0]
                ),
            ));
        }
    }
    if points[points.len() - 1][0] <= points[0][0] {
        return Err(SceneError::invalid(
            field,
            "all points have the same t; the profile needs a nonzero extent",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_components() {
        let medium = Medium::new(
            2.0,
            &[
                ComponentSpec::Homogeneous(0.5),
                ComponentSpec::PiecewiseLinear(vec![[0.0, 0.0], [2.0, 2.0]]),
                ComponentSpec::Expression("t^2".into()),
            ],
            &AlbedoSpec::Constant(0.5),
        )
        .unwrap();
        assert!((medium.sigma_t(1.0) - 2.5).abs() < 1e-12);
        let exact = 0.5 * 2.0 + 2.0 + 8.0 / 3.0;
        assert!((medium.total_optical_depth() - exact).abs() < 1e-10);
        let t = medium.invert_optical_depth(2.0).unwrap();
        assert!((medium.optical_depth_to(t) - 2.0).abs() < 1e-10);
    }

    #[test]
    fn per_component_albedo_mixes_by_extinction() {
        let medium = Medium::new(
            1.0,
            &[
                ComponentSpec::Homogeneous(1.0),
                ComponentSpec::Homogeneous(3.0),
            ],
            &AlbedoSpec::PerComponent(vec![1.0, 0.0]),
        )
        .unwrap();
        assert!((medium.scattering_probability(0.5, 4.0) - 0.25).abs() < 1e-12);
    }
}
