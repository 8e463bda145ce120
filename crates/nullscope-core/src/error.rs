#![forbid(unsafe_code)]
//! Typed errors of the tracker core. Each one names the field it is about.

use thiserror::Error;

/// Everything that can be wrong with a scene, a medium, a majorant or a method choice.
///
/// `field` is a path into the scene, such as `extinction[0].piecewise_linear[3]`, so that a user
/// can find the offending value in the file or the panel that made it.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A value is out of its allowed range or not finite.
    #[error("{field}: {message}")]
    Invalid {
        /// Where in the scene the value lives.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The scene file could not be parsed at all.
    #[error("{message}")]
    Syntax {
        /// The parser's message, with line and column where it gives them.
        message: String,
    },
}

impl SceneError {
    /// An [`SceneError::Invalid`] for `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error with ` (channel {name})` after its field path: a value of one channel of
    /// a chromatic one.
    #[must_use]
    pub fn in_channel(self, name: &str) -> Self {
        match self {
            Self::Invalid { field, message } => Self::Invalid {
                field: format!("{field} (channel {name})"),
                message,
            },
            syntax @ Self::Syntax { .. } => syntax,
        }
    }

    /// The same error with `prefix.` put in front of its field path.
    #[must_use]
    pub fn within(self, prefix: &str) -> Self {
        match self {
            Self::Invalid { field, message } => Self::Invalid {
                field: if field.is_empty() {
                    prefix.to_owned()
                } else if field.starts_with('[') {
                    format!("{prefix}{field}")
                } else {
                    format!("{prefix}.{field}")
                },
                message,
            },
            syntax @ Self::Syntax { .. } => syntax,
        }
    }
}

/// Why a method cannot run on a given setup.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MethodError {
    /// No method of that name exists.
    #[error("unknown method `{name}`; the methods are: {known}")]
    Unknown {
        /// The name that was asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// The method applies only to some media.
    #[error("method `{method}` {requirement}")]
    NotApplicable {
        /// The method's name.
        method: &'static str,
        /// What it needs, as a sentence fragment ("needs a homogeneous medium ...").
        requirement: String,
    },
    /// The method needs a majorant that bounds `μt` and this one does not.
    #[error(
        "method `{method}` needs a bounding majorant, but {what} does not bound μt on {intervals} \
         (largest deficit {deficit:.4}); pass --allow-bias to run it anyway, or use weighted-delta \
         or a ratio estimator"
    )]
    NotBounding {
        /// The method's name.
        method: &'static str,
        /// Which majorant ("the majorant", "the control", "component 1's majorant").
        what: String,
        /// The intervals, formatted like `[1.000, 1.400]`.
        intervals: String,
        /// The largest `μt − μ̄`.
        deficit: f64,
    },
    /// A setting of the method is out of range.
    #[error("{field}: {message}")]
    Setting {
        /// Which setting.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// Running would need more tentative collisions per walk than the cap allows.
    #[error(
        "method `{method}` would need about {expected:.3e} tentative collisions per walk, more than \
         the cap of {cap}; lower the majorant or shorten the ray"
    )]
    TooCostly {
        /// The method's name.
        method: &'static str,
        /// Expected tentative collisions per walk.
        expected: f64,
        /// The per-walk cap.
        cap: u64,
    },
}
