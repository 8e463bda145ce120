#![forbid(unsafe_code)]
//! Scene files (JSON or RON, chosen by extension) and the validated [`Scene`] they make.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::{MethodError, SceneError};
use crate::media::light::{Light, LightSpec};
use crate::media::majorant::{
    ControlSpec, Majorant, MajorantSpec, PiecewiseConstant, control_over,
};
use crate::media::medium::{AlbedoSpec, ComponentSpec, Media};
use crate::walk::methods::{Method, Prepared, RunOptions, Setup};

/// A scene as it is written in a file: a ray of `length` through a sum of extinction components,
/// with an albedo, a majorant and a control medium.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// A name to show.
    #[serde(default = "default_name")]
    pub name: String,
    /// The length `L` of the ray through the medium.
    pub length: f64,
    /// The extinction components; `μt` is their sum. Each value is one number (grey) or three
    /// (`[r, g, b]`), which makes the scene chromatic.
    pub extinction: Vec<ComponentSpec>,
    /// Albedo: one value, or one per component (each grey or `[r, g, b]`). Default 1.
    #[serde(default)]
    pub albedo: AlbedoSpec,
    /// The majorant. Default: a tight grid of 32 cells.
    #[serde(default)]
    pub majorant: MajorantSpec,
    /// The control medium. Default: the minimum of `μt`.
    #[serde(default)]
    pub control: ControlSpec,
    /// A point light beside the ray, for the single-scattering estimators (docs/theory.md §7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light: Option<LightSpec>,
}

fn default_name() -> String {
    "Untitled".to_owned()
}

/// A file format for scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    /// JSON (`.json`).
    Json,
    /// Rusty Object Notation (`.ron`).
    Ron,
}

impl SceneFormat {
    /// The format for a path's extension, if it is `.json` or `.ron`.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path
            .extension()
            .and_then(|extension| extension.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("json") => Some(Self::Json),
            Some("ron") => Some(Self::Ron),
            _ => None,
        }
    }
}

impl SceneFile {
    /// Whether some value is given per channel, so that the scene is chromatic.
    pub fn is_chromatic(&self) -> bool {
        self.extinction.iter().any(ComponentSpec::is_chromatic) || self.albedo.is_chromatic()
    }

    /// Parses a scene in `format`. Errors give the path to the field and, where the parser knows
    /// it, the line and column.
    pub fn parse(text: &str, format: SceneFormat) -> Result<Self, SceneError> {
        match format {
            SceneFormat::Json => {
                let mut deserializer = serde_json::Deserializer::from_str(text);
                serde_path_to_error::deserialize(&mut deserializer).map_err(|error| {
                    syntax_error(&error.path().to_string(), &error.inner().to_string())
                })
            }
            SceneFormat::Ron => {
                let mut deserializer = ron::Deserializer::from_str(text)
                    .map_err(|error| syntax_error(".", &error.to_string()))?;
                serde_path_to_error::deserialize(&mut deserializer).map_err(|error| {
                    // A second, plain parse knows the line and column.
                    let position = ron::from_str::<Self>(text)
                        .err()
                        .map(|spanned| {
                            format!(
                                " at line {} column {}",
                                spanned.span.start.line, spanned.span.start.col
                            )
                        })
                        .unwrap_or_default();
                    syntax_error(
                        &error.path().to_string(),
                        &format!("{}{position}", error.inner()),
                    )
                })
            }
        }
    }

    /// Writes the scene in `format`.
    pub fn to_text(&self, format: SceneFormat) -> String {
        match format {
            SceneFormat::Json => serde_json::to_string_pretty(self).unwrap_or_default(),
            SceneFormat::Ron => ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
                .unwrap_or_default(),
        }
    }
}

fn syntax_error(path: &str, message: &str) -> SceneError {
    if path.is_empty() || path == "." {
        SceneError::Syntax {
            message: message.to_owned(),
        }
    } else {
        SceneError::Syntax {
            message: format!("{path}: {message}"),
        }
    }
}

/// A valid scene: it exists only if every field was checked.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The description it was built from.
    pub file: SceneFile,
    /// Its media: grey, or one medium per channel.
    pub media: Media,
    /// The majorant (one for all channels).
    pub majorant: Majorant,
    /// The control medium (one for all channels).
    pub control: PiecewiseConstant,
    /// The point light, if any.
    pub light: Option<Light>,
}

impl Scene {
    /// Checks a scene description.
    pub fn new(file: SceneFile) -> Result<Self, SceneError> {
        let media = Media::new(file.length, &file.extinction, &file.albedo)?;
        let majorant = Majorant::new_over(&file.majorant, media.as_slice(), "majorant")?;
        let control = control_over(&file.control, media.as_slice(), "control")?;
        let light = file
            .light
            .as_ref()
            .map(|spec| Light::new(spec, file.length))
            .transpose()?;
        Ok(Self {
            file,
            media,
            majorant,
            control,
            light,
        })
    }

    /// Whether its media differ by channel.
    pub fn is_chromatic(&self) -> bool {
        self.media.is_chromatic()
    }

    /// Parses and checks a scene.
    pub fn parse(text: &str, format: SceneFormat) -> Result<Self, SceneError> {
        Self::new(SceneFile::parse(text, format)?)
    }

    /// Prepares the scene for walks.
    pub fn setup(&self, options: &RunOptions) -> Result<Setup, MethodError> {
        crate::walk::methods::check_settings(&options.settings)?;
        let setup = Setup::new(
            self.media.clone(),
            &self.majorant,
            self.control.clone(),
            options,
        )?;
        Ok(setup.with_light(self.light.clone()))
    }

    /// Prepares the scene for walks of `method`.
    pub fn prepare(&self, method: Method, options: &RunOptions) -> Result<Prepared, MethodError> {
        method.prepare(&Arc::new(self.setup(options)?))
    }
}

/// A scene file that could not be loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// It could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// Its extension is neither `.json` nor `.ron`.
    #[error("{path}: unknown scene format; use a .json or .ron file")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// It does not describe a valid scene.
    #[error("{path}: {reason}")]
    Scene {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        reason: SceneError,
    },
}

/// The text of a scene or lesson file, and its format from the extension.
pub(crate) fn read_text(path: &Path) -> Result<(String, SceneFormat), LoadError> {
    let format = SceneFormat::from_path(path).ok_or_else(|| LoadError::UnknownFormat {
        path: path.to_owned(),
    })?;
    let text = std::fs::read_to_string(path).map_err(|reason| LoadError::Io {
        path: path.to_owned(),
        reason,
    })?;
    Ok((text, format))
}

/// Reads, parses and checks a scene file; the format comes from the extension.
pub fn load_scene(path: &Path) -> Result<Scene, LoadError> {
    let (text, format) = read_text(path)?;
    Scene::parse(&text, format).map_err(|reason| LoadError::Scene {
        path: path.to_owned(),
        reason,
    })
}

/// A preset shipped in `assets/scenes/`, compiled into the binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Preset {
    /// File stem, such as `step`.
    pub id: &'static str,
    /// The JSON text.
    pub json: &'static str,
}

/// The preset a new session starts on, and whose settings (albedo, majorant, control) a CSV
/// profile loaded on its own takes.
pub const DEFAULT_PRESET: &str = "smooth-cloud";

/// A preset of `assets/scenes/`, by file stem.
macro_rules! preset {
    ($id:literal) => {
        Preset {
            id: $id,
            json: include_str!(concat!("../../../../assets/scenes/", $id, ".json")),
        }
    };
}

/// The grey presets, in menu order.
pub const PRESETS: &[Preset] = &[
    preset!("smooth-cloud"),
    preset!("homogeneous"),
    preset!("step"),
    preset!("thin-spike"),
    preset!("overlapping"),
    preset!("loose-majorant"),
    preset!("non-bounding"),
    preset!("point-light"),
];

/// The chromatic presets (a value per channel), in menu order after the grey ones.
pub const CHROMATIC_PRESETS: &[Preset] = &[preset!("rgb-cloud")];

impl Preset {
    /// Every preset, grey then chromatic, in menu order.
    pub fn all() -> impl Iterator<Item = Preset> {
        PRESETS.iter().chain(CHROMATIC_PRESETS).copied()
    }
}

impl Preset {
    /// Looks a preset up by id.
    pub fn find(id: &str) -> Option<Self> {
        Self::all().find(|preset| preset.id == id)
    }

    /// The preset's scene description.
    pub fn file(&self) -> Result<SceneFile, SceneError> {
        SceneFile::parse(self.json, SceneFormat::Json)
    }

    /// The scene description of [`DEFAULT_PRESET`].
    pub fn default_file() -> Result<SceneFile, SceneError> {
        Self::find(DEFAULT_PRESET)
            .ok_or_else(|| SceneError::Syntax {
                message: format!("the preset `{DEFAULT_PRESET}` is missing"),
            })?
            .file()
    }

    /// The preset's scene.
    pub fn scene(&self) -> Result<Scene, SceneError> {
        Scene::parse(self.json, SceneFormat::Json)
    }
}
