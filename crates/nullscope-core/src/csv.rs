#![forbid(unsafe_code)]
//! Extinction profiles dumped by a renderer: CSV rows of `t,μ`, made into scenes.

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::error::SceneError;
use crate::majorant::MajorantSpec;
use crate::medium::{AlbedoSpec, ComponentSpec};
use crate::scene::{LoadError, Scene, SceneFile, load_scene};

/// What is wrong with a CSV profile.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CsvError {
    /// A row is not the finite numbers expected, or one of them is out of its range.
    #[error("line {line}: {message}")]
    Row {
        /// The line, counted from 1.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The profile as a whole cannot make a ray.
    #[error("{0}")]
    Profile(String),
    /// The scene it makes is not valid.
    #[error("{0}")]
    Scene(#[from] SceneError),
}

/// The rows of a CSV of majorant segments `t_min,t_max,sigma_maj`, as a renderer dumps them from
/// its majorant iterator (pbrt-v4's `RayMajorantSegment`): the separators, the header and the
/// comments of [`parse_profile_csv`]. The segments are checked for a ray of `length`: sorted,
/// without gaps or overlaps, from 0 to `length`; an error names the line.
pub fn parse_segments_csv(text: &str, length: f64) -> Result<Vec<[f64; 3]>, CsvError> {
    let rows = numeric_rows::<3>(text, "t_min,t_max,sigma_maj")?;
    let segments: Vec<[f64; 3]> = rows.iter().map(|(_, row)| *row).collect();
    crate::majorant::check_segments(&segments, length).map_err(|error| CsvError::Row {
        line: rows.get(error.index).map_or(0, |(line, _)| *line),
        message: error.message,
    })?;
    Ok(segments)
}

/// The rows of `N` numbers of a CSV, each with its line (counted from 1): commas, semicolons,
/// tabs or spaces between the numbers; blank lines, lines starting with `#`, and a header (words
/// where numbers would be, before any data) are skipped. `columns` names the numbers in errors.
fn numeric_rows<const N: usize>(
    text: &str,
    columns: &str,
) -> Result<Vec<(usize, [f64; N])>, CsvError> {
    let mut rows = Vec::new();
    for (line_index, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split([',', ';', '\t', ' '])
            .map(str::trim)
            .filter(|field| !field.is_empty())
            .collect();
        let numbers: Vec<f64> = fields
            .iter()
            .take(N)
            .map_while(|field| field.parse::<f64>().ok())
            .collect();
        match <[f64; N]>::try_from(numbers) {
            Ok(row) => rows.push((line_index + 1, row)),
            Err(_) if rows.is_empty() && fields.iter().any(|f| f.parse::<f64>().is_err()) => {}
            Err(_) => {
                return Err(CsvError::Row {
                    line: line_index + 1,
                    message: format!("expected {N} numbers `{columns}`, got `{line}`"),
                });
            }
        }
    }
    Ok(rows)
}

/// A renderer's ray: the density of `density` (a CSV of `t,μ` rows, as [`scene_from_csv`]
/// reads it) under the majorant segments of `segments` (a CSV of `t_min,t_max,sigma_maj` rows).
pub fn ray_from_csv(
    density: &str,
    segments: &str,
    base: &SceneFile,
) -> Result<SceneFile, CsvError> {
    let file = scene_from_csv(density, base)?;
    let segments = parse_segments_csv(segments, file.length)?;
    ray_from_csv_parts(file, segments)
}

/// Reads a renderer's ray from its two CSV files; see [`ray_from_csv`].
pub fn load_ray(
    density: &Path,
    segments: &Path,
    base: &SceneFile,
) -> Result<SceneFile, CsvLoadError> {
    let read = |path: &Path| {
        std::fs::read_to_string(path).map_err(|reason| CsvLoadError::Io {
            path: path.to_owned(),
            reason,
        })
    };
    let (density_text, segments_text) = (read(density)?, read(segments)?);
    let file = scene_from_csv(&density_text, base).map_err(|reason| CsvLoadError::Csv {
        path: density.to_owned(),
        reason,
    })?;
    let segments =
        parse_segments_csv(&segments_text, file.length).map_err(|reason| CsvLoadError::Csv {
            path: segments.to_owned(),
            reason,
        })?;
    ray_from_csv_parts(file, segments).map_err(|reason| CsvLoadError::Csv {
        path: density.to_owned(),
        reason,
    })
}

fn ray_from_csv_parts(mut file: SceneFile, segments: Vec<[f64; 3]>) -> Result<SceneFile, CsvError> {
    file.majorant = MajorantSpec::Segments(segments);
    file.name = "Imported ray".into();
    Scene::new(file.clone())?;
    Ok(file)
}

/// The rows of a CSV of `t,μ` pairs: commas, semicolons, tabs or spaces between the two
/// numbers; a header line and lines starting with `#` are skipped. Rows are sorted by `t`.
pub fn parse_profile_csv(text: &str) -> Result<Vec<[f64; 2]>, CsvError> {
    let mut points = Vec::new();
    for (line, [t, mu]) in numeric_rows::<2>(text, "t,μ")? {
        let row_error = |message: String| CsvError::Row { line, message };
        if !t.is_finite() || !mu.is_finite() {
            return Err(row_error("t and μ must be finite".into()));
        }
        if mu < 0.0 {
            return Err(row_error(format!(
                "μ = {mu} is negative; extinction must be ≥ 0"
            )));
        }
        points.push([t, mu]);
    }
    if points.len() < 2 {
        return Err(CsvError::Profile(format!(
            "a profile needs at least two rows of t,μ; found {}",
            points.len()
        )));
    }
    points.sort_by(|a, b| a[0].total_cmp(&b[0]));
    Ok(points)
}

/// The scene `base` with its extinction replaced by the CSV's profile: the ray runs from 0 to
/// the last `t`, and a constant majorant is refitted as a tight grid (a renderer's dump is
/// rarely under a constant picked for another profile).
pub fn scene_from_csv(text: &str, base: &SceneFile) -> Result<SceneFile, CsvError> {
    let points = parse_profile_csv(text)?;
    let length = points.last().map_or(0.0, |point| point[0]);
    if length <= 0.0 {
        return Err(CsvError::Profile(format!(
            "the last t is {length}: the profile must reach t > 0 (the ray is [0, last t])"
        )));
    }
    let mut file = base.clone();
    file.length = length;
    file.extinction = vec![ComponentSpec::PiecewiseLinear(points)];
    file.albedo = match &base.albedo {
        AlbedoSpec::PerComponent(values) => {
            AlbedoSpec::Constant(values.first().copied().unwrap_or(1.0))
        }
        constant => constant.clone(),
    };
    if !matches!(file.majorant, MajorantSpec::Grid { .. }) {
        file.majorant = MajorantSpec::Grid {
            cells: 32,
            scale: 1.0,
        };
    }
    file.name = "Imported profile".into();
    Scene::new(file.clone())?;
    Ok(file)
}

/// A CSV file that could not be made into a scene.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CsvLoadError {
    /// It could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// Its rows do not make a valid scene.
    #[error("{path}: {reason}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// What is wrong, and on which line.
        reason: CsvError,
    },
    /// A scene file (JSON or RON) that could not be loaded.
    #[error(transparent)]
    Scene(#[from] LoadError),
}

/// Reads a CSV of `t,μ` rows at `path` into a scene on the settings of `base`.
pub fn load_csv(path: &Path, base: &SceneFile) -> Result<SceneFile, CsvLoadError> {
    let text = std::fs::read_to_string(path).map_err(|reason| CsvLoadError::Io {
        path: path.to_owned(),
        reason,
    })?;
    scene_from_csv(&text, base).map_err(|reason| CsvLoadError::Csv {
        path: path.to_owned(),
        reason,
    })
}

/// A scene file (JSON or RON) at `path`, or a CSV of `t,μ` rows (by its `.csv` extension) made
/// into a scene on the settings of `base`; the error names the file.
pub fn load_scene_or_csv(path: &Path, base: &SceneFile) -> Result<SceneFile, CsvLoadError> {
    let is_csv = path
        .extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("csv"));
    if is_csv {
        load_csv(path, base)
    } else {
        Ok(load_scene(path)?.file)
    }
}
