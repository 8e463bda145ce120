//! Files: scenes in JSON or RON, and extinction profiles as CSV rows of `t,μ`.

use std::path::Path;

use crate::tracking::{ComponentSpec, MajorantSpec, Scene, SceneFile, SceneFormat};

/// The rows of a CSV of `t,μ` pairs: commas, semicolons, tabs or spaces between the two
/// numbers; a header line and lines starting with `#` are skipped. Rows are sorted by `t`.
pub fn parse_profile_csv(text: &str) -> Result<Vec<[f64; 2]>, String> {
    let mut points = Vec::new();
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
        let numbers: Vec<Result<f64, _>> =
            fields.iter().take(2).map(|f| f.parse::<f64>()).collect();
        match numbers.as_slice() {
            [Ok(t), Ok(mu)] => {
                if !t.is_finite() || !mu.is_finite() {
                    return Err(format!("line {}: t and μ must be finite", line_index + 1));
                }
                if *mu < 0.0 {
                    return Err(format!(
                        "line {}: μ = {mu} is negative; extinction must be ≥ 0",
                        line_index + 1
                    ));
                }
                points.push([*t, *mu]);
            }
            // A header: words where numbers would be, before any data.
            _ if points.is_empty() && fields.iter().any(|f| f.parse::<f64>().is_err()) => {}
            _ => {
                return Err(format!(
                    "line {}: expected two numbers `t,μ`, got `{line}`",
                    line_index + 1
                ));
            }
        }
    }
    if points.len() < 2 {
        return Err(format!(
            "a profile needs at least two rows of t,μ; found {}",
            points.len()
        ));
    }
    points.sort_by(|a, b| a[0].total_cmp(&b[0]));
    Ok(points)
}

/// A scene file (JSON or RON) at `path`, or a CSV of `t,μ` rows (by its `.csv` extension) made
/// into a scene on the settings of `current`; the error names the file.
pub fn load_scene_or_csv(path: &std::path::Path, current: &SceneFile) -> Result<SceneFile, String> {
    let is_csv = path
        .extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("csv"));
    if is_csv {
        std::fs::read_to_string(path)
            .map_err(|error| error.to_string())
            .and_then(|text| scene_from_csv(&text, current))
            .map_err(|error| format!("{}: {error}", path.display()))
    } else {
        crate::tracking::load_scene(path)
            .map(|scene| scene.file)
            .map_err(|error| error.to_string())
    }
}

/// The scene `current` with its extinction replaced by the CSV's profile: the ray runs from 0
/// to the last `t`, and a constant majorant is refitted as a tight grid (a renderer's dump is
/// rarely under a constant the user picked for another profile).
pub fn scene_from_csv(text: &str, current: &SceneFile) -> Result<SceneFile, String> {
    let points = parse_profile_csv(text)?;
    let length = points.last().map_or(0.0, |point| point[0]);
    if length <= 0.0 {
        return Err(format!(
            "the last t is {length}: the profile must reach t > 0 (the ray is [0, last t])"
        ));
    }
    let mut file = current.clone();
    file.length = length;
    file.extinction = vec![ComponentSpec::PiecewiseLinear(points)];
    file.albedo = match &current.albedo {
        crate::tracking::AlbedoSpec::PerComponent(values) => {
            crate::tracking::AlbedoSpec::Constant(values.first().copied().unwrap_or(1.0))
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
    Scene::new(file.clone()).map_err(|error| error.to_string())?;
    Ok(file)
}

/// Writes `file` to `path` as JSON or RON, chosen by the extension.
pub fn save_scene(file: &SceneFile, path: &Path) -> Result<(), String> {
    let format = SceneFormat::from_path(path).ok_or_else(|| {
        format!(
            "{}: unknown scene format; use a .json or .ron file",
            path.display()
        )
    })?;
    std::fs::write(path, file.to_text(format))
        .map_err(|error| format!("{}: {error}", path.display()))
}
