#![forbid(unsafe_code)]
//! Extinction profiles dumped by a renderer: CSV rows of `t,μ`, made into scenes.

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::error::SceneError;
use crate::media::majorant::MajorantSpec;
use crate::media::medium::{AlbedoSpec, ComponentSpec};
use crate::services::scene::{LoadError, Scene, SceneFile, load_scene};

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
    crate::media::majorant::check_segments(&segments, length).map_err(|error| CsvError::Row {
        line: rows.get(error.index).map_or(0, |(line, _)| *line),
        message: error.message,
    })?;
    Ok(segments)
}

/// The rows of `N` numbers of a CSV, each with its line (counted from 1): commas, semicolons,
/// tabs or spaces between the numbers (the first of `,`, `;` or a tab in the text is the
/// separator, else spaces are); blank lines, lines starting with `#`, and a header (words where
/// numbers would be, before any data) are skipped. `columns` names the numbers in errors. The
/// `csv` crate splits the rows.
fn numeric_rows<const N: usize>(
    text: &str,
    columns: &str,
) -> Result<Vec<(usize, [f64; N])>, CsvError> {
    let delimiter = text
        .bytes()
        .find(|byte| matches!(byte, b',' | b';' | b'\t'))
        .unwrap_or(b' ');
    let mut reader = ::csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(::csv::Trim::All)
        // No quoting, as the rows are numbers: a stray `"` stays on its line.
        .quoting(false)
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    let mut record = ::csv::StringRecord::new();
    loop {
        let line = reader.position().line() as usize;
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(error) => {
                return Err(CsvError::Row {
                    line,
                    message: error.to_string(),
                });
            }
        }
        // The line the record starts on, counted from its byte offset (the reader's own line
        // count leaves out blank lines).
        let line = record.position().map_or(line, |position| {
            let start =
                usize::try_from(position.byte()).map_or(text.len(), |byte| byte.min(text.len()));
            // The reader's offset is where it began to read: before the blank lines it passed.
            let start = start
                + text.as_bytes()[start..]
                    .iter()
                    .take_while(|&&byte| byte == b'\n' || byte == b'\r')
                    .count();
            1 + text.as_bytes()[..start]
                .iter()
                .filter(|&&byte| byte == b'\n')
                .count()
        });
        // Runs of spaces (or a separator beside spaces) leave empty fields: they are not numbers.
        let fields: Vec<&str> = record
            .iter()
            .flat_map(|field| field.split([',', ';', '\t', ' ']))
            .map(str::trim)
            .filter(|field| !field.is_empty())
            .collect();
        // A comment indented by spaces is a comment too.
        if fields.first().is_none_or(|field| field.starts_with('#')) {
            continue;
        }
        let numbers: Vec<f64> = fields
            .iter()
            .take(N)
            .map_while(|field| field.parse::<f64>().ok())
            .collect();
        match <[f64; N]>::try_from(numbers) {
            Ok(row) => rows.push((line, row)),
            Err(_) if rows.is_empty() && fields.iter().any(|f| f.parse::<f64>().is_err()) => {}
            Err(_) => {
                let shown = text
                    .lines()
                    .nth(line.saturating_sub(1))
                    .unwrap_or("")
                    .trim();
                return Err(CsvError::Row {
                    line,
                    message: format!("expected {N} numbers `{columns}`, got `{shown}`"),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_take_any_separator_skip_headers_and_comments_and_errors_name_their_line() {
        let text = "# a renderer's dump\nt mu\n0   0.5\n1;0.7\n  # indented\n\n2,\t0.9\n3 1.1\n";
        assert_eq!(
            parse_profile_csv(text).unwrap(),
            vec![[0.0, 0.5], [1.0, 0.7], [2.0, 0.9], [3.0, 1.1]]
        );
        let rows = numeric_rows::<2>(text, "t,μ").unwrap();
        let lines: Vec<usize> = rows.iter().map(|(line, _)| *line).collect();
        assert_eq!(lines, vec![3, 4, 7, 8]);
        // A stray quote stays on its line; the error names the line and shows it.
        let error = parse_profile_csv("t,mu\n0,0.5\n1,\"0.7\n2,0.9\n").unwrap_err();
        assert_eq!(
            error.to_string(),
            "line 3: expected 2 numbers `t,μ`, got `1,\"0.7`"
        );
        let error = parse_profile_csv("0,0.5\n1,-2\n").unwrap_err();
        assert_eq!(
            error.to_string(),
            "line 2: μ = -2 is negative; extinction must be ≥ 0"
        );
        let error = parse_segments_csv("t_min,t_max,sigma_maj\n0,1,2\n1.5,4,2\n", 4.0).unwrap_err();
        assert!(error.to_string().starts_with("line 3: "), "{error}");
    }
}
