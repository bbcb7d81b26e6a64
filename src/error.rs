//! The library's error type.
//!
//! An [`Error`] means a computation could not start or could not be carried out with the
//! data given (bad input, a singular model). Numerical outcomes of a finished computation
//! that are not failures of the input (an optimiser that stops at its iteration limit, say)
//! are reported as status values in the result structs instead.

use std::path::PathBuf;

/// Everything that can go wrong in linkopt.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },

    /// A problem file is not valid TOML or does not match the schema (unknown or missing
    /// field, wrong type). The message carries the parser's line and column.
    #[error("{file}: {message}")]
    Parse { file: String, message: String },

    /// A value is out of its admissible range. `field` is the dotted path of the field in
    /// the problem file (or the name of the argument for library calls).
    #[error("{file}: field `{field}`: {reason}")]
    Invalid {
        file: String,
        field: String,
        reason: String,
    },

    /// The stiffness matrix could not be factorised: the model has a mechanism that is not
    /// accounted for as a rigid-body mode, or a value made it indefinite.
    #[error("singular model: {reason}")]
    Singular { reason: String },

    /// A numerical routine failed to converge or produced a non-finite value.
    #[error("numerical failure in {routine}: {reason}")]
    Numerical {
        routine: &'static str,
        reason: String,
    },
}

impl Error {
    /// An [`Error::Invalid`] for a library argument (no file involved).
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            file: "<input>".to_string(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Attach a file name to an error raised without one.
    pub fn in_file(self, file: &str) -> Self {
        match self {
            Error::Invalid { field, reason, .. } => Error::Invalid {
                file: file.to_string(),
                field,
                reason,
            },
            other => other,
        }
    }
}

/// Shorthand for results in this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Check that `value` is finite and strictly positive.
pub(crate) fn require_positive(field: &str, value: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::invalid(
            field,
            format!("must be a finite number, got {value}"),
        ));
    }
    if value <= 0.0 {
        return Err(Error::invalid(
            field,
            format!("must be positive, got {value}"),
        ));
    }
    Ok(())
}

/// Check that `value` is finite and not negative.
pub(crate) fn require_non_negative(field: &str, value: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::invalid(
            field,
            format!("must be a finite number, got {value}"),
        ));
    }
    if value < 0.0 {
        return Err(Error::invalid(
            field,
            format!("must not be negative, got {value}"),
        ));
    }
    Ok(())
}
