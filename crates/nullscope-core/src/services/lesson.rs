#![forbid(unsafe_code)]
//! Lessons: a sequence of steps, each setting the scene, the method and its settings, saying a
//! few sentences, giving one thing to look at or do, and maybe checking that it was done. They
//! are data files (JSON or RON), so that a lecturer writes one without Rust; `assets/lessons/`
//! holds those shipped, compiled into the binary.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::services::scene::{LoadError, Preset, Scene, SceneFile, SceneFormat};
use crate::walk::describe::MethodSettings;
use crate::walk::methods::Method;

/// A lesson as a file writes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LessonFile {
    /// Its name.
    pub name: String,
    /// Its steps, in order.
    pub steps: Vec<StepFile>,
}

/// One step as a file writes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepFile {
    /// A short title.
    pub title: String,
    /// The scene: a preset's id (`"step"`) ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// ... or a scene written out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<SceneFile>,
    /// The method's name (`nullscope methods`).
    pub method: String,
    /// Method settings by key: a number, or a choice's name (`{"scheme": "max"}`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, SettingValue>,
    /// What the step says: 2 to 5 sentences.
    pub text: String,
    /// The one thing to look at or do.
    pub task: String,
    /// A condition that says the task is done.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<Check>,
    /// Start accumulating walks when the step opens.
    #[serde(default)]
    pub run_many: bool,
    /// Show the statistics under the plot when the step opens (a compact screen shows them only
    /// on demand): for a step whose task reads them.
    #[serde(default)]
    pub statistics: bool,
    /// The step is a ray through the shipped cloud: its scene is the cloud's preset ray (give no
    /// preset or scene), and the volume panel opens on the cloud.
    #[serde(default)]
    pub volume: bool,
}

/// A setting's value in a lesson file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SettingValue {
    /// A number.
    Number(f64),
    /// The name of a choice.
    Name(String),
}

/// A condition on what the student has done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// The majorant bounds `μt` (`true`) or does not (`false`).
    Bounding(bool),
    /// At least this many walks are accumulated.
    WalksAtLeast(u64),
    /// This method is picked.
    Method(String),
    /// The majorant's tightness `∫μt/∫μ̄` is at least this.
    EfficiencyAtLeast(f64),
}

impl Check {
    /// What the condition says, as the lesson panel writes it: "the majorant bounds μt".
    pub fn description(&self) -> String {
        match self {
            Self::Bounding(true) => "the majorant bounds μt everywhere".to_owned(),
            Self::Bounding(false) => "the majorant falls below μt somewhere".to_owned(),
            Self::WalksAtLeast(walks) => format!("at least {walks} walks are accumulated"),
            Self::Method(name) => format!("the method is {name}"),
            Self::EfficiencyAtLeast(value) => {
                format!("the tightness ∫μt/∫μmaj is at least {value}")
            }
        }
    }
}

/// A checked step: its scene is valid, its method and settings exist.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// A short title.
    pub title: String,
    /// The scene it opens.
    pub scene: SceneFile,
    /// The method it picks.
    pub method: Method,
    /// The settings it gives.
    pub settings: MethodSettings,
    /// What it says.
    pub text: String,
    /// What to look at or do.
    pub task: String,
    /// When the task is done.
    pub check: Option<Check>,
    /// Whether walks accumulate when it opens.
    pub run_many: bool,
    /// Whether the statistics show when it opens.
    pub statistics: bool,
    /// Whether the volume panel opens on the shipped cloud.
    pub volume: bool,
}

/// A checked lesson.
#[derive(Clone, Debug, PartialEq)]
pub struct Lesson {
    /// Its id (the file stem of a shipped lesson, or the file's path).
    pub id: String,
    /// Its name.
    pub name: String,
    /// Its steps.
    pub steps: Vec<Step>,
}

/// The most steps a lesson may have.
pub const MAX_STEPS: usize = 100;

/// The number of sentences in `text`: runs that end in `.`, `!` or `?` followed by a space or
/// the end (decimal points and `e.g.`-style abbreviations inside a word do not count).
fn sentences(text: &str) -> usize {
    let chars: Vec<char> = text.trim().chars().collect();
    let mut count = 0;
    for (index, &c) in chars.iter().enumerate() {
        if matches!(c, '.' | '!' | '?')
            && chars.get(index + 1).is_none_or(|next| next.is_whitespace())
            && index > 0
            && !chars[index - 1].is_whitespace()
        {
            count += 1;
        }
    }
    if count == 0 && !chars.is_empty() {
        1
    } else {
        count
    }
}

impl Lesson {
    /// Checks a lesson file; an error names the step and the field (`steps[3].method`).
    pub fn new(id: &str, file: LessonFile) -> Result<Self, SceneError> {
        if file.name.trim().is_empty() {
            return Err(SceneError::invalid("name", "a lesson needs a name"));
        }
        if file.steps.is_empty() || file.steps.len() > MAX_STEPS {
            return Err(SceneError::invalid(
                "steps",
                format!(
                    "a lesson has 1 to {MAX_STEPS} steps, this one has {}",
                    file.steps.len()
                ),
            ));
        }
        let steps = file
            .steps
            .into_iter()
            .enumerate()
            .map(|(index, step)| {
                Self::step(step).map_err(|error| error.within(&format!("steps[{index}]")))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            id: id.to_owned(),
            name: file.name,
            steps,
        })
    }

    fn step(step: StepFile) -> Result<Step, SceneError> {
        if step.title.trim().is_empty() {
            return Err(SceneError::invalid("title", "a step needs a title"));
        }
        let scene = match (step.preset, step.scene) {
            (None, None) if step.volume => crate::services::volume::shipped_cloud_scene(
                &Preset::default_file()?,
            )
            .map_err(|error| {
                SceneError::invalid("volume", format!("the example cloud (cloud.vol): {error}"))
            })?,
            (Some(id), None) => Preset::find(&id)
                .ok_or_else(|| {
                    SceneError::invalid(
                        "preset",
                        format!(
                            "no preset `{id}`; the presets are: {}",
                            Preset::all()
                                .map(|preset| preset.id)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })?
                .file()?,
            (None, Some(scene)) => scene,
            (Some(_), Some(_)) => {
                return Err(SceneError::invalid(
                    "preset",
                    "give a preset or a scene, not both",
                ));
            }
            (None, None) => {
                return Err(SceneError::invalid(
                    "preset",
                    "a step needs a preset or a scene",
                ));
            }
        };
        // The scene must be valid as written.
        Scene::new(scene.clone()).map_err(|error| error.within("scene"))?;
        let method = Method::from_name(&step.method)
            .map_err(|error| SceneError::invalid("method", error.to_string()))?;
        let mut settings = MethodSettings::default();
        for (key, value) in &step.settings {
            let field = format!("settings.{key}");
            let spec = Method::option_spec(key)
                .ok_or_else(|| SceneError::invalid(field.clone(), "no method has this setting"))?;
            let number = match value {
                SettingValue::Number(number) => *number,
                SettingValue::Name(name) => spec.choice_value(name).ok_or_else(|| {
                    SceneError::invalid(
                        field.clone(),
                        format!("`{name}` is not one of {}", spec.choices().join(", ")),
                    )
                })?,
            };
            spec.check(number)
                .map_err(|error| SceneError::invalid(field.clone(), error.to_string()))?;
            settings.set(spec, number);
        }
        let count = sentences(&step.text);
        if !(2..=5).contains(&count) {
            return Err(SceneError::invalid(
                "text",
                format!("a step says 2 to 5 sentences; this one has {count}"),
            ));
        }
        if step.task.trim().is_empty() {
            return Err(SceneError::invalid(
                "task",
                "a step gives one thing to look at or do",
            ));
        }
        if let Some(check) = &step.check {
            match check {
                Check::Method(name) => {
                    Method::from_name(name)
                        .map_err(|error| SceneError::invalid("check.method", error.to_string()))?;
                }
                Check::EfficiencyAtLeast(value) if !(0.0..=1.0).contains(value) => {
                    return Err(SceneError::invalid(
                        "check.efficiency_at_least",
                        format!("an efficiency is in [0, 1], got {value}"),
                    ));
                }
                _ => {}
            }
        }
        Ok(Step {
            title: step.title,
            scene,
            method,
            settings,
            text: step.text,
            task: step.task,
            check: step.check,
            run_many: step.run_many,
            statistics: step.statistics,
            volume: step.volume,
        })
    }

    /// Parses and checks a lesson in `format`.
    pub fn parse(id: &str, text: &str, format: SceneFormat) -> Result<Self, SceneError> {
        let file: LessonFile = match format {
            SceneFormat::Json => {
                let mut deserializer = serde_json::Deserializer::from_str(text);
                serde_path_to_error::deserialize(&mut deserializer).map_err(|error| {
                    SceneError::Syntax {
                        message: format!("{}: {}", error.path(), error.inner()),
                    }
                })?
            }
            SceneFormat::Ron => ron::from_str(text).map_err(|error| SceneError::Syntax {
                message: error.to_string(),
            })?,
        };
        Self::new(id, file)
    }

    /// A shipped lesson, by id.
    pub fn find(id: &str) -> Option<Result<Self, SceneError>> {
        LESSONS
            .iter()
            .find(|(lesson, _)| *lesson == id)
            .map(|(lesson, json)| Self::parse(lesson, json, SceneFormat::Json))
    }
}

/// The shipped lessons: id and JSON text.
pub const LESSONS: &[(&str, &str)] = &[(
    "course",
    include_str!("../../../../assets/lessons/course.json"),
)];

/// A shipped lesson by id, or a lesson file (`.json` or `.ron`).
pub fn load_lesson(name: &str) -> Result<Lesson, LoadError> {
    if let Some(lesson) = Lesson::find(name) {
        return lesson.map_err(|reason| LoadError::Scene {
            path: name.into(),
            reason,
        });
    }
    let path = Path::new(name);
    let (text, format) = crate::services::scene::read_text(path)?;
    Lesson::parse(name, &text, format).map_err(|reason| LoadError::Scene {
        path: path.to_owned(),
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sentences_are_counted_by_their_ends() {
        assert_eq!(sentences("One. Two! Three?"), 3);
        assert_eq!(sentences("T = 0.5 here. And μ = 1.2e3 there."), 2);
        assert_eq!(sentences("No end"), 1);
    }

    #[test]
    fn the_course_is_a_valid_lesson() {
        let lesson = Lesson::find("course").expect("shipped").expect("valid");
        assert!(lesson.steps.len() >= 10, "{}", lesson.steps.len());
    }
}
