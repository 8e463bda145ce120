#![forbid(unsafe_code)]
//! The scene being edited: always a valid [`SceneFile`], with undo and redo, and everything the
//! core derives from it (the validated scene, the walk setup, the exact references).

use std::sync::Arc;

use nullscope_core::exact::{Reference, References};
use nullscope_core::methods::Expected;
use nullscope_core::report::media_warnings;
use nullscope_core::{Method, Prepared, Preset, RunOptions, Scene, SceneFile, Setup};

/// How many undo steps are kept.
const UNDO_DEPTH: usize = 200;

/// The scene and what the core derives from it. It exists only for valid scenes.
pub struct Derived {
    /// The validated scene.
    pub scene: Scene,
    /// The walk setup, shared with the accumulation worker.
    pub setup: Arc<Setup>,
    /// Exact `T(L)` and the integrals of the closed forms: grey, or one per channel.
    pub references: References,
}

impl Derived {
    /// The exact `T(L)` the running estimate is compared with: for a chromatic scene, the mean
    /// over the channels, as the estimate is.
    pub fn exact_transmittance(&self) -> f64 {
        self.references.transmittance()
    }

    /// The grey scene's references; `None` for a chromatic scene, whose channels each have
    /// theirs.
    pub fn reference(&self) -> Option<&Reference> {
        self.references.grey()
    }
}

/// What the core says of a method on the current scene.
pub struct Analysis {
    /// The method.
    pub method: Method,
    /// The method prepared on the scene, shared with the animation and the accumulation; `None`
    /// when it cannot be prepared (`check` says why).
    pub prepared: Option<Arc<Prepared>>,
    /// `Ok(warnings)` when it can run, `Err(why not)` otherwise.
    pub check: Result<Vec<String>, String>,
    /// Closed forms of its cost and variance.
    pub expected: Expected,
}

impl Analysis {
    /// The prepared method, when it can run.
    pub fn runnable(&self) -> Option<&Arc<Prepared>> {
        self.prepared.as_ref().filter(|_| self.check.is_ok())
    }
}

/// A scene under edit.
pub struct Document {
    file: SceneFile,
    derived: Derived,
    options: RunOptions,
    undo: Vec<SceneFile>,
    redo: Vec<SceneFile>,
    /// The gesture that the last edit belonged to: edits of one gesture make one undo step.
    gesture: Option<String>,
    revision: u64,
}

/// The options every walk of the app runs with: methods that need a bounding majorant run on
/// one that does not bound, and the warnings say what that does.
pub fn app_options() -> RunOptions {
    RunOptions {
        allow_bias: true,
        cap: 1_000_000,
        ..RunOptions::default()
    }
}

impl Default for Document {
    fn default() -> Self {
        Self::from_preset(nullscope_core::scene::DEFAULT_PRESET).unwrap_or_else(Self::fallback)
    }
}

impl Document {
    /// A document on a valid scene file, or why it is not valid.
    pub fn new(file: SceneFile) -> Result<Self, String> {
        let options = app_options();
        let derived = derive(file.clone(), &options)?;
        Ok(Self {
            file,
            derived,
            options,
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            revision: 0,
        })
    }

    /// A document on one of the presets.
    pub fn from_preset(id: &str) -> Option<Self> {
        let file = Preset::find(id)?.file().ok()?;
        Self::new(file).ok()
    }

    /// A homogeneous slab: the scene of last resort if every preset failed to parse.
    fn fallback() -> Self {
        let file = SceneFile {
            name: "Homogeneous slab".into(),
            length: 2.0,
            extinction: vec![nullscope_core::ComponentSpec::Homogeneous(0.8)],
            albedo: nullscope_core::AlbedoSpec::Constant(0.5),
            majorant: nullscope_core::MajorantSpec::Constant(1.5),
            control: nullscope_core::ControlSpec::Minimum,
            light: None,
        };
        let options = app_options();
        let scene = Scene::new(file.clone()).unwrap_or_else(|_| unreachable!("a valid slab"));
        let setup = scene
            .setup(&options)
            .unwrap_or_else(|_| unreachable!("valid options"));
        let references = References::new(&setup);
        Self {
            file,
            derived: Derived {
                scene,
                setup: Arc::new(setup),
                references,
            },
            options,
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            revision: 0,
        }
    }

    /// The scene file (always valid).
    pub fn file(&self) -> &SceneFile {
        &self.file
    }

    /// What the core derives from it.
    pub fn derived(&self) -> &Derived {
        &self.derived
    }

    /// The walk setup.
    pub fn setup(&self) -> &Arc<Setup> {
        &self.derived.setup
    }

    /// The run options.
    pub fn options(&self) -> &RunOptions {
        &self.options
    }

    /// Increases on every change of the scene or the options: anything derived from an older
    /// revision (statistics, the walk being animated) is stale.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Replaces the scene as one undo step. A scene that is not valid changes nothing, and the
    /// error says why.
    pub fn edit(&mut self, file: SceneFile) -> Result<(), String> {
        self.edit_in_gesture(file, None)
    }

    /// Replaces the scene; consecutive edits with the same `gesture` (a drag, typing in one
    /// field) make a single undo step.
    pub fn edit_in_gesture(
        &mut self,
        file: SceneFile,
        gesture: Option<&str>,
    ) -> Result<(), String> {
        if file == self.file {
            return Ok(());
        }
        let derived = derive(file.clone(), &self.options)?;
        let same_gesture = gesture.is_some() && self.gesture.as_deref() == gesture;
        if !same_gesture {
            self.undo.push(self.file.clone());
            if self.undo.len() > UNDO_DEPTH {
                self.undo.remove(0);
            }
        }
        self.redo.clear();
        self.gesture = gesture.map(str::to_owned);
        self.file = file;
        self.derived = derived;
        self.revision += 1;
        Ok(())
    }

    /// Ends the current gesture: the next edit is a new undo step.
    pub fn end_gesture(&mut self) {
        self.gesture = None;
    }

    /// Replaces the scene with a loaded one (one undo step).
    pub fn load(&mut self, file: SceneFile) -> Result<(), String> {
        self.end_gesture();
        self.edit(file)
    }

    /// Changes the run options (not an undo step).
    pub fn set_options(&mut self, options: RunOptions) -> Result<(), String> {
        if options == self.options {
            return Ok(());
        }
        let derived = derive(self.file.clone(), &options)?;
        self.options = options;
        self.derived = derived;
        self.revision += 1;
        Ok(())
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Steps back one edit.
    pub fn undo(&mut self) -> bool {
        self.end_gesture();
        while let Some(file) = self.undo.pop() {
            if let Ok(derived) = derive(file.clone(), &self.options) {
                let current = std::mem::replace(&mut self.file, file);
                self.redo.push(current);
                self.derived = derived;
                self.revision += 1;
                return true;
            }
        }
        false
    }

    /// Steps forward one undone edit.
    pub fn redo(&mut self) -> bool {
        self.end_gesture();
        while let Some(file) = self.redo.pop() {
            if let Ok(derived) = derive(file.clone(), &self.options) {
                let current = std::mem::replace(&mut self.file, file);
                self.undo.push(current);
                self.derived = derived;
                self.revision += 1;
                return true;
            }
        }
        false
    }

    /// What the core says of `method` on this scene.
    pub fn analyse(&self, method: Method) -> Analysis {
        let prepared = match method.prepare(&self.derived.setup) {
            Ok(prepared) => prepared,
            Err(error) => {
                return Analysis {
                    method,
                    prepared: None,
                    check: Err(error.to_string()),
                    expected: Expected::default(),
                };
            }
        };
        let check = prepared
            .check_with(&self.derived.references)
            .map(|mut warnings| {
                warnings.extend(media_warnings(&self.derived.references));
                warnings
            })
            .map_err(|error| error.to_string());
        Analysis {
            method,
            expected: prepared.expected(&self.derived.references),
            prepared: Some(Arc::new(prepared)),
            check,
        }
    }
}

fn derive(file: SceneFile, options: &RunOptions) -> Result<Derived, String> {
    let scene = Scene::new(file).map_err(|error| error.to_string())?;
    let setup = scene.setup(options).map_err(|error| error.to_string())?;
    let references = References::new(&setup);
    Ok(Derived {
        scene,
        setup: Arc::new(setup),
        references,
    })
}

/// Samples of the curves across the ray.
pub const CURVE_SAMPLES: usize = 400;

/// The most profile points added to the curves' samples: past it, a profile is drawn from the
/// even samples alone (its points are then closer than a pixel).
const MAX_KNOTS_DRAWN: usize = 4096;

/// Where the curves are sampled: evenly across the ray, and at every point of a piecewise-linear
/// profile, so that a spike narrower than the even spacing is drawn to its true peak.
pub fn curve_ts(file: &SceneFile) -> Vec<f64> {
    let length = file.length;
    let mut ts: Vec<f64> = (0..=CURVE_SAMPLES)
        .map(|i| length * i as f64 / CURVE_SAMPLES as f64)
        .collect();
    let knots: usize = file
        .extinction
        .iter()
        .map(nullscope_core::medium::ComponentSpec::point_count)
        .sum();
    if knots <= MAX_KNOTS_DRAWN {
        for component in &file.extinction {
            ts.extend(component.point_ts().filter(|t| (0.0..=length).contains(t)));
        }
        ts.sort_by(f64::total_cmp);
        ts.dedup();
    }
    ts
}
