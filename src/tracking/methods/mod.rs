//! The methods of the course, each a small handler over the tentative-collision walker, and the
//! registry that names them.
//!
//! A new estimator is one file here with a type that implements [`Tracker`], and one line in the
//! `methods!` registry below; the command line and the app pick it up from [`Method::ALL`].

mod analytic;
mod decomposition;
mod delta;
mod next_flight;
mod overlapping;
mod ratio;
mod ray_marching;
mod regular;
mod residual_ratio;
mod weighted_delta;

use serde::Serialize;

use super::error::MethodError;
use super::majorant::{BoundCheck, Majorant, MajorantDiagnostics, PiecewiseConstant, check_bound};
use super::medium::Medium;
use super::trace::{EventKind, Recorder};
use super::walker::{DEFAULT_WALK_CAP, WalkRng, uniform};

/// Which question a method answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// It samples a free-path distance (and, as its escape indicator, estimates `T(L)`).
    FreePath,
    /// It estimates the transmittance `T(L)` only.
    Transmittance,
}

/// What the registry knows of a method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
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
}

/// Settings of a run that are not part of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Ray-marching step; `None` means `L / 64`.
    pub step: Option<f64>,
    /// Cap on tentative collisions (or steps) per walk.
    pub cap: u32,
    /// Run methods that need a bounding majorant on one that does not bound, with a warning.
    pub allow_bias: bool,
    /// Cells of each component's own tight grid, for overlapping volumes.
    pub component_cells: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            step: None,
            cap: DEFAULT_WALK_CAP,
            allow_bias: false,
            component_cells: super::majorant::DEFAULT_GRID_CELLS,
        }
    }
}

/// One component of an overlapping medium, with its own tight majorant.
#[derive(Clone, Debug)]
pub struct ComponentSetup {
    /// The component alone.
    pub medium: Medium,
    /// Its tight grid majorant.
    pub majorant: Majorant,
    /// Where that majorant fails to bound it (only possible for sampled fits).
    pub bound: BoundCheck,
}

/// Everything a walk needs, prepared once per scene and options.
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
    /// The residual majorant `μ̄r = max(μ̄ − μc, 0)`, on the union of both cell sets.
    pub residual_majorant: PiecewiseConstant,
    /// `μc` on each cell of `residual_majorant`.
    pub residual_control: Vec<f64>,
    /// `∫_0^L μc`.
    pub control_depth: f64,
    /// `exp(−∫_0^L μc)`, the control's transmittance, where residual ratio tracking starts.
    pub control_transmittance: f64,
    /// `∫_0^L μ̄` as a majorant optical depth, for next-flight estimates.
    pub majorant_depth: f64,
    /// The components, each with its own tight majorant (overlapping volumes).
    pub components: Vec<ComponentSetup>,
    /// The ray-marching step.
    pub step: f64,
    /// Cap on tentative collisions per walk.
    pub cap: u32,
    /// Whether bias is allowed.
    pub allow_bias: bool,
}

impl Setup {
    /// Prepares a medium, majorant and control for walks.
    pub fn new(
        medium: Medium,
        majorant: &Majorant,
        control: PiecewiseConstant,
        options: &RunOptions,
    ) -> Result<Self, MethodError> {
        let length = medium.length();
        let step = options.step.unwrap_or(length / 64.0);
        if !step.is_finite() || step <= 0.0 {
            return Err(MethodError::Setting {
                field: "step",
                message: format!("the ray-marching step must be > 0, got {step}"),
            });
        }
        if options.cap == 0 {
            return Err(MethodError::Setting {
                field: "cap",
                message: "the walk cap must be at least 1".into(),
            });
        }
        if options.component_cells == 0 || options.component_cells > super::majorant::MAX_CELLS {
            return Err(MethodError::Setting {
                field: "component_cells",
                message: format!("must be between 1 and {}", super::majorant::MAX_CELLS),
            });
        }
        let diagnostics = MajorantDiagnostics::new(&medium, majorant);
        let control_check = check_bound(&medium, &control, true);
        let residual_majorant = majorant.function.clamped_difference(&control);
        let residual_control = control.on_edges(residual_majorant.edges());
        let components = (0..medium.components().len())
            .map(|index| {
                let component = medium.component_medium(index);
                let majorant = Majorant::fit(&component, options.component_cells, 1.0);
                let bound = check_bound(&component, &majorant.function, false);
                ComponentSetup {
                    medium: component,
                    majorant,
                    bound,
                }
            })
            .collect();
        Ok(Self {
            control_depth: control.integral(),
            control_transmittance: (-control.integral()).exp(),
            majorant_depth: majorant.function.integral(),
            majorant: majorant.function.clone(),
            diagnostics,
            control,
            control_check,
            residual_majorant,
            residual_control,
            components,
            step,
            cap: options.cap,
            allow_bias: options.allow_bias,
            medium,
        })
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
    /// The walk's estimate of `T(L)`.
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

/// Closed forms of a method's cost and variance, where they exist (THEORY.md §5).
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

/// What a batched kernel ([`Tracker::run_batch`]) hands each walk's result to, as the walk ends.
pub trait WalkSink {
    /// Walk `walk_index` ended with `result`.
    fn walk_ended(&mut self, walk_index: u64, result: &WalkResult);
}

/// A method: a handler over the walker.
pub trait Tracker {
    /// What the registry shows of it.
    const INFO: MethodInfo;

    /// Whether it can run on `setup`: `Ok` with warnings, or an error that says why not.
    fn check(setup: &Setup) -> Result<Vec<String>, MethodError> {
        common_check(&Self::INFO, setup)
    }

    /// One walk.
    fn walk<R: Recorder>(setup: &Setup, rng: &mut WalkRng, recorder: &mut R) -> WalkResult;

    /// Runs `walks` (walk `i` seeded by `(seed, i)`) with traces off in a batched kernel of its
    /// own, handing each walk's result, the same to the bit as [`Tracker::walk`]'s, to
    /// `sink` in any order. Returns `false`, having run nothing, when it has no such kernel.
    #[inline]
    fn run_batch(
        _setup: &Setup,
        _seed: u64,
        _walks: std::ops::Range<u64>,
        _sink: &mut impl WalkSink,
    ) -> bool {
        false
    }

    /// Its expected cost and variance, where closed forms exist.
    fn expected(_setup: &Setup, _reference: &Reference) -> Expected {
        Expected::default()
    }
}

/// The checks shared by all methods: bounding, empty cells, the control.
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
    if info.uses_control {
        let residual_empty = setup
            .residual_majorant
            .values()
            .iter()
            .zip(setup.majorant.on_edges(setup.residual_majorant.edges()))
            .zip(&setup.residual_control)
            .any(|((&residual, majorant), &control)| residual == 0.0 && majorant < control);
        if residual_empty {
            warnings.push(
                "the control exceeds the majorant in some cells: the residual majorant is clamped \
                 to 0 there"
                    .into(),
            );
        }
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

        impl Method {
            /// All methods, in the order the command line lists them.
            pub const ALL: &'static [Method] = &[$(Method::$variant),*];

            /// What the registry knows of it.
            pub fn info(self) -> &'static MethodInfo {
                match self {
                    $(Method::$variant => &<$handler as Tracker>::INFO,)*
                }
            }

            /// Whether it can run on `setup`, with warnings.
            pub fn check(self, setup: &Setup) -> Result<Vec<String>, MethodError> {
                match self {
                    $(Method::$variant => <$handler as Tracker>::check(setup),)*
                }
            }

            /// One walk, recording its events into `recorder`.
            #[inline]
            pub fn walk<R: Recorder>(
                self,
                setup: &Setup,
                rng: &mut WalkRng,
                recorder: &mut R,
            ) -> WalkResult {
                match self {
                    $(Method::$variant => <$handler as Tracker>::walk(setup, rng, recorder),)*
                }
            }

            /// [`Tracker::run_batch`]: `walks` in the method's batched kernel, if it has one.
            #[inline]
            pub fn run_batch(
                self,
                setup: &Setup,
                seed: u64,
                walks: std::ops::Range<u64>,
                sink: &mut impl WalkSink,
            ) -> bool {
                match self {
                    $(Method::$variant => <$handler as Tracker>::run_batch(setup, seed, walks, sink),)*
                }
            }

            /// Closed forms of its cost and variance.
            pub fn expected(self, setup: &Setup, reference: &Reference) -> Expected {
                match self {
                    $(Method::$variant => <$handler as Tracker>::expected(setup, reference),)*
                }
            }
        }
    };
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
}

impl Method {
    /// The method's name, such as `next-flight-ratio`.
    pub fn name(self) -> &'static str {
        self.info().name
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
