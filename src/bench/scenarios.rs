#![forbid(unsafe_code)]
//! The benchmark's scenarios: each a scene and a method, the same for `nullscope bench`, `cargo
//! bench` and the browser build's bench (`#bench`), which runs them in its Web Workers. This part
//! builds for every target; the timing is `measure.rs`'s (native).

use nullscope_core::majorant::{ControlSpec, MajorantSpec};
use nullscope_core::medium::{AlbedoSpec, ComponentSpec};
use nullscope_core::methods::{Method, Prepared, RunOptions};
use nullscope_core::scene::{Preset, Scene, SceneFile};
use nullscope_core::stats::{Accumulator, run_range};

/// Histogram bins of the accumulators of benchmark runs (as in a report).
pub const BENCH_BINS: usize = 64;

/// The seed of every benchmark walk.
pub const BENCH_SEED: u64 = 1;

/// The scenario whose figure the main targets are about.
pub const REFERENCE_SCENARIO: &str = "ratio/constant/8-point";

/// The scenario with a long profile, compared with [`REFERENCE_SCENARIO`].
pub const LONG_PROFILE_SCENARIO: &str = "ratio/constant/100000-point";

/// Points of the long profile.
pub const LONG_PROFILE_POINTS: usize = 100_000;

/// One benchmark case: a method prepared on a setup.
#[derive(Debug)]
pub struct Scenario {
    /// A short name, `method/majorant/medium`.
    pub name: &'static str,
    /// What is measured, in words.
    pub description: &'static str,
    /// The method, prepared on its medium, majorant and control.
    pub prepared: Prepared,
}

impl Scenario {
    /// Runs walks `first .. first + count` on the calling thread and returns what they
    /// accumulated.
    #[inline(never)]
    pub fn run_walks(&self, first: u64, count: u64) -> Accumulator {
        let length = self.prepared.setup().length();
        let mut accumulator = Accumulator::new(length, BENCH_BINS);
        run_range(
            &self.prepared,
            BENCH_SEED,
            first,
            count,
            &mut accumulator,
            |_, _| {},
        );
        accumulator
    }
}

/// The ray length of the synthetic scenarios.
const LENGTH: f64 = 4.0;

/// The constant majorant of the synthetic scenarios: `∫μmaj = 8` tentative collisions per walk.
const MAJORANT: f64 = 2.0;

/// The 8-point profile: a lumpy cloud between 0.2 and 1.8.
fn eight_points() -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.3],
        [0.5, 0.8],
        [1.0, 1.6],
        [1.5, 1.2],
        [2.0, 1.8],
        [2.5, 0.9],
        [3.0, 0.5],
        [4.0, 0.2],
    ]
}

/// A profile of [`LONG_PROFILE_POINTS`] points on `[0, 4]`, between 0.2 and 1.8, with detail at
/// every scale so that no two neighbouring pieces are alike.
pub fn long_profile_points() -> Vec<[f64; 2]> {
    (0..LONG_PROFILE_POINTS)
        .map(|i| {
            let t = LENGTH * i as f64 / (LONG_PROFILE_POINTS - 1) as f64;
            let detail = (i as f64 * 0.618_033_988_75).fract() - 0.5;
            let mu = 1.0 + 0.5 * (1.7 * t).sin() * (5.3 * t).cos() + 0.5 * detail;
            [t, mu.clamp(0.2, 1.8)]
        })
        .collect()
}

/// The long profile's values at unevenly spread points: the spacing varies smoothly by a factor
/// of 1.9 along the ray (`t = L (x + 0.3 sin(2πx)/(2π))` for evenly spread `x`), so that lookups
/// take the warped index of unevenly but smoothly spread points rather than the direct one of
/// evenly spread points.
pub fn graded_profile_points() -> Vec<[f64; 2]> {
    let tau = std::f64::consts::TAU;
    long_profile_points()
        .into_iter()
        .map(|[t, mu]| {
            let x = t / LENGTH;
            [LENGTH * (x + 0.3 * (tau * x).sin() / tau), mu]
        })
        .collect()
}

fn synthetic(
    name: &str,
    extinction: ComponentSpec,
    majorant: MajorantSpec,
    control: ControlSpec,
) -> SceneFile {
    SceneFile {
        name: name.to_owned(),
        length: LENGTH,
        extinction: vec![extinction],
        albedo: AlbedoSpec::Constant(0.7),
        majorant,
        control,
        light: None,
    }
}

/// A scenario before it is prepared: its name, what it measures, its scene and its method.
#[derive(Clone, Debug)]
pub struct ScenarioSpec {
    /// A short name, `method/majorant/medium`.
    pub name: &'static str,
    /// What is measured, in words.
    pub description: &'static str,
    /// The method.
    pub method: Method,
    /// The scene it runs on.
    pub scene: SceneFile,
}

impl ScenarioSpec {
    fn new(
        name: &'static str,
        description: &'static str,
        method: Method,
        scene: &SceneFile,
    ) -> Self {
        Self {
            name,
            description,
            method,
            scene: scene.clone(),
        }
    }

    /// The method prepared on the scene, with the command line's default options.
    pub fn prepare(&self) -> Scenario {
        let name = self.name;
        // The scenarios are fixed and valid: a failure here is a bug in this module.
        let scene = Scene::new(self.scene.clone())
            .unwrap_or_else(|error| panic!("benchmark scene `{name}`: {error}"));
        let prepared = scene
            .prepare(self.method, &RunOptions::default())
            .unwrap_or_else(|error| panic!("benchmark scenario `{name}`: {error}"));
        if let Err(error) = prepared.check() {
            panic!("benchmark scenario `{name}`: {error}");
        }
        Scenario {
            name,
            description: self.description,
            prepared,
        }
    }
}

/// The scenarios that the browser build's bench (`#bench`) runs in its Web Workers, beside
/// native figures of the same names.
pub const WEB_SCENARIOS: [&str; 3] = [
    REFERENCE_SCENARIO,
    "delta/constant/8-point",
    "delta/smooth-cloud",
];

/// Every benchmark scenario, prepared, in the order they are reported.
pub fn scenarios() -> Vec<Scenario> {
    scenario_specs().iter().map(ScenarioSpec::prepare).collect()
}

/// Every benchmark scenario, in the order they are reported.
pub fn scenario_specs() -> Vec<ScenarioSpec> {
    let constant = MajorantSpec::Constant(MAJORANT);
    let control = ControlSpec::Constant(0.2);
    let homogeneous = synthetic(
        "homogeneous",
        ComponentSpec::Homogeneous(1.0),
        constant.clone(),
        control.clone(),
    );
    let eight = synthetic(
        "8-point",
        ComponentSpec::PiecewiseLinear(eight_points()),
        constant.clone(),
        control.clone(),
    );
    let long = synthetic(
        "100000-point",
        ComponentSpec::PiecewiseLinear(long_profile_points()),
        constant.clone(),
        control.clone(),
    );
    let graded = synthetic(
        "100000-point, graded",
        ComponentSpec::PiecewiseLinear(graded_profile_points()),
        constant.clone(),
        control.clone(),
    );
    let expression = synthetic(
        "expression",
        ComponentSpec::Expression("1 + 0.8*sin(6*t)".to_owned()),
        constant,
        control.clone(),
    );
    let grid = synthetic(
        "8-point, grid",
        ComponentSpec::PiecewiseLinear(eight_points()),
        MajorantSpec::Grid {
            cells: 64,
            scale: 1.0,
        },
        control,
    );
    let cloud = Preset::find("smooth-cloud")
        .and_then(|preset| preset.file().ok())
        .unwrap_or_else(|| panic!("the smooth-cloud preset is missing or invalid"));
    vec![
        ScenarioSpec::new(
            "ratio/constant/homogeneous",
            "ratio tracking, μmaj = 2, homogeneous μt = 1, L = 4",
            Method::Ratio,
            &homogeneous,
        ),
        ScenarioSpec::new(
            REFERENCE_SCENARIO,
            "ratio tracking, μmaj = 2, 8-point piecewise-linear μt, L = 4",
            Method::Ratio,
            &eight,
        ),
        ScenarioSpec::new(
            LONG_PROFILE_SCENARIO,
            "ratio tracking, μmaj = 2, 100 000-point piecewise-linear μt, L = 4",
            Method::Ratio,
            &long,
        ),
        ScenarioSpec::new(
            "ratio/constant/100000-point-graded",
            "ratio tracking, μmaj = 2, 100 000 unevenly spread points (the warped index), L = 4",
            Method::Ratio,
            &graded,
        ),
        ScenarioSpec::new(
            "ratio/constant/expression",
            "ratio tracking, μmaj = 2, μt = 1 + 0.8 sin(6t), L = 4",
            Method::Ratio,
            &expression,
        ),
        ScenarioSpec::new(
            "delta/constant/8-point",
            "delta tracking, μmaj = 2, 8-point piecewise-linear μt, L = 4 (the free-path method \
             users run most)",
            Method::Delta,
            &eight,
        ),
        ScenarioSpec::new(
            "unbiased-ray-marching/8-point",
            "unbiased ray marching (M from the control, p_Z = 0.9, c = 2), 8-point profile",
            Method::UnbiasedRayMarching,
            &eight,
        ),
        ScenarioSpec::new(
            "delta/smooth-cloud",
            "delta tracking on the smooth-cloud preset (expression, μmaj = 2)",
            Method::Delta,
            &cloud,
        ),
        ScenarioSpec::new(
            "weighted-delta/smooth-cloud",
            "weighted delta tracking on the smooth-cloud preset",
            Method::WeightedDelta,
            &cloud,
        ),
        ScenarioSpec::new(
            "ratio/grid-64/8-point",
            "ratio tracking, tight 64-cell grid majorant, 8-point profile",
            Method::Ratio,
            &grid,
        ),
        ScenarioSpec::new(
            "decomposition/constant-control/8-point",
            "decomposition tracking, μc = 0.2, μmaj = 2, 8-point profile",
            Method::Decomposition,
            &eight,
        ),
        ScenarioSpec::new(
            "residual-ratio/constant-control/8-point",
            "residual ratio tracking, μc = 0.2, μmaj = 2, 8-point profile",
            Method::ResidualRatio,
            &eight,
        ),
    ]
}
