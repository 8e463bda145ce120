#![forbid(unsafe_code)]
//! The samples a tracker wrote, in the CSV forms that `nullscope run --samples` writes: free
//! paths (`distance,weight,event`, or `walk,distance,weight_r,weight_g,weight_b,event` through
//! a chromatic medium), or one `estimate` per walk.

use thiserror::Error;

use crate::media::spectrum::CHANNELS;
use crate::walk::trace::EventKind;

/// The most rows a samples file may have: 20 million rows take about 1 GB to check.
pub const MAX_ROWS: usize = 20_000_000;

/// What is wrong with a samples file.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("line {line}: {message}")]
pub struct SamplesError {
    /// The line, counted from 1 (0 for the file as a whole).
    pub line: usize,
    /// What is wrong with it.
    pub message: String,
}

/// One free-path row: where the walk ended and how, with a weight per channel (the first only,
/// for a grey medium).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreePathRow {
    /// The walk it belongs to (the row's index for the grey form, which has a row per walk).
    pub walk: u64,
    /// The distance of the real collision, or of the escape.
    pub distance: f64,
    /// The weights: `[w, 0, 0]` for the grey form.
    pub weights: [f64; CHANNELS],
    /// Absorption, scattering or escape.
    pub event: EventKind,
}

/// A samples file's rows, in one of its forms.
#[derive(Clone, Debug, PartialEq)]
pub enum Samples {
    /// `distance,weight,event`: a row per walk.
    FreePath(Vec<FreePathRow>),
    /// `walk,distance,weight_r,weight_g,weight_b,event`: one row or more per walk.
    Chromatic(Vec<FreePathRow>),
    /// `estimate`: a walk's estimate of `T(L)` or `L_ss` per row.
    Estimates(Vec<f64>),
}

/// The forms' headers, as `nullscope run --samples` writes them.
const HEADERS: [(&str, usize); 3] = [
    ("distance,weight,event", 3),
    ("walk,distance,weight_r,weight_g,weight_b,event", 6),
    ("estimate", 1),
];

impl Samples {
    /// The form's name, as reports give it.
    pub fn form(&self) -> &'static str {
        match self {
            Self::FreePath(_) => "free paths",
            Self::Chromatic(_) => "free paths, a weight per channel",
            Self::Estimates(_) => "estimates",
        }
    }

    /// The number of walks: rows, or distinct walk indices of the chromatic form.
    pub fn walks(&self) -> u64 {
        match self {
            Self::FreePath(rows) => rows.len() as u64,
            Self::Estimates(estimates) => estimates.len() as u64,
            Self::Chromatic(rows) => {
                let mut walks: Vec<u64> = rows.iter().map(|row| row.walk).collect();
                walks.sort_unstable();
                walks.dedup();
                walks.len() as u64
            }
        }
    }

    /// Reads a samples file. The header, where there is one, names the form; without one the
    /// number of columns does (1, 3 or 6). Commas, semicolons or tabs separate the fields; blank
    /// lines and lines starting with `#` are skipped. An error names the line.
    pub fn parse(text: &str) -> Result<Self, SamplesError> {
        let mut columns: Option<usize> = None;
        let mut free_paths = Vec::new();
        let mut estimates = Vec::new();
        let mut rows = 0usize;
        for (index, line) in text.lines().enumerate() {
            let number = index + 1;
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split([',', ';', '\t']).map(str::trim).collect();
            if columns.is_none() {
                let joined = fields.join(",").to_ascii_lowercase();
                if let Some(&(_, count)) = HEADERS.iter().find(|(header, _)| *header == joined) {
                    columns = Some(count);
                    continue;
                }
                if fields[0].parse::<f64>().is_err() {
                    return Err(SamplesError {
                        line: number,
                        message: format!(
                            "`{line}` is not a header that `nullscope check` knows; the forms are \
                             `{}`, `{}` and `{}`",
                            HEADERS[0].0, HEADERS[1].0, HEADERS[2].0
                        ),
                    });
                }
                columns = Some(fields.len());
            }
            let expected = columns.unwrap_or(fields.len());
            if fields.len() != expected {
                return Err(SamplesError {
                    line: number,
                    message: format!(
                        "{} field(s) where this file's rows have {expected}: `{line}`",
                        fields.len()
                    ),
                });
            }
            rows += 1;
            if rows > MAX_ROWS {
                return Err(SamplesError {
                    line: number,
                    message: format!("more than {MAX_ROWS} rows: check a part of the file"),
                });
            }
            let number_at = |column: usize, name: &str| -> Result<f64, SamplesError> {
                let field = fields[column];
                match field.parse::<f64>() {
                    Ok(value) if value.is_finite() => Ok(value),
                    _ => Err(SamplesError {
                        line: number,
                        message: format!("{name} `{field}` is not a finite number"),
                    }),
                }
            };
            let event_at = |column: usize| -> Result<EventKind, SamplesError> {
                let field = fields[column];
                match field.to_ascii_lowercase().as_str() {
                    "absorption" | "absorbed" => Ok(EventKind::Absorption),
                    "scattering" | "scattered" => Ok(EventKind::Scattering),
                    "escape" | "escaped" => Ok(EventKind::Escape),
                    _ => Err(SamplesError {
                        line: number,
                        message: format!(
                            "event `{field}` is none of `absorption`, `scattering` and `escape`"
                        ),
                    }),
                }
            };
            // An escape's distance may be +∞ (a free path to infinity), the rest finite.
            let distance_at = |column: usize, event: EventKind| -> Result<f64, SamplesError> {
                if event == EventKind::Escape && fields[column].parse::<f64>() == Ok(f64::INFINITY)
                {
                    Ok(f64::INFINITY)
                } else {
                    number_at(column, "distance")
                }
            };
            match expected {
                1 => estimates.push(number_at(0, "estimate")?),
                3 => {
                    let event = event_at(2)?;
                    free_paths.push(FreePathRow {
                        walk: free_paths.len() as u64,
                        distance: distance_at(0, event)?,
                        weights: [number_at(1, "weight")?, 0.0, 0.0],
                        event,
                    });
                }
                6 => {
                    let walk = number_at(0, "walk")?;
                    let event = event_at(5)?;
                    if walk < 0.0 || walk.fract() != 0.0 || walk > 2f64.powi(53) {
                        return Err(SamplesError {
                            line: number,
                            message: format!("walk `{}` is not a walk's index", fields[0]),
                        });
                    }
                    free_paths.push(FreePathRow {
                        walk: walk as u64,
                        distance: distance_at(1, event)?,
                        weights: [
                            number_at(2, "weight_r")?,
                            number_at(3, "weight_g")?,
                            number_at(4, "weight_b")?,
                        ],
                        event,
                    });
                }
                other => {
                    return Err(SamplesError {
                        line: number,
                        message: format!(
                            "{other} field(s): the forms have 3 (`{}`), 6 (`{}`) or 1 (`{}`)",
                            HEADERS[0].0, HEADERS[1].0, HEADERS[2].0
                        ),
                    });
                }
            }
        }
        match columns {
            None => Err(SamplesError {
                line: 0,
                message: "no samples: the file has no rows".into(),
            }),
            Some(_) if rows == 0 => Err(SamplesError {
                line: 0,
                message: "no samples: the file has a header and no rows".into(),
            }),
            Some(1) => Ok(Self::Estimates(estimates)),
            Some(3) => Ok(Self::FreePath(free_paths)),
            Some(_) => Ok(Self::Chromatic(free_paths)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_each_form_with_or_without_its_header() {
        let grey = Samples::parse("distance,weight,event\n0.5,1,scattering\n4,1,escape\n").unwrap();
        assert_eq!(grey.walks(), 2);
        let Samples::FreePath(rows) = &grey else {
            panic!("{grey:?}")
        };
        assert_eq!(rows[1].event, EventKind::Escape);
        assert_eq!(rows[1].walk, 1);
        let bare = Samples::parse("# a comment\n\n0.5;2;absorption\n").unwrap();
        assert!(matches!(bare, Samples::FreePath(ref rows) if rows[0].weights[0] == 2.0));
        let rgb = Samples::parse(
            "walk,distance,weight_r,weight_g,weight_b,event\n0,4,1,0,0,escape\n0,1,0,1,0,scattering\n1,2,0,0,1,absorption\n",
        )
        .unwrap();
        assert_eq!(rgb.walks(), 2);
        assert!(
            matches!(Samples::parse("estimate\n0.5\n1\n").unwrap(), Samples::Estimates(ref e) if e == &[0.5, 1.0])
        );
    }

    #[test]
    fn names_the_line_of_a_bad_row() {
        let error =
            Samples::parse("distance,weight,event\n0.5,1,scattering\n0.7,1,bounced\n").unwrap_err();
        assert_eq!(error.line, 3);
        assert!(error.message.contains("bounced"), "{error}");
        let error = Samples::parse("distance,weight,event\n0.5,1\n").unwrap_err();
        assert_eq!(error.line, 2);
        assert!(error.message.contains("2 field(s)"), "{error}");
        let error = Samples::parse("estimate\nNaN\n").unwrap_err();
        assert!(error.message.contains("not a finite number"), "{error}");
        let error = Samples::parse("t,mu\n1,2\n").unwrap_err();
        assert!(error.message.contains("not a header"), "{error}");
        assert!(Samples::parse("estimate\n").is_err());
        assert!(Samples::parse("").is_err());
        let error = Samples::parse("1.5,0.2,1,0,0,escape\n").unwrap_err();
        assert!(error.message.contains("walk's index"), "{error}");
    }
}
