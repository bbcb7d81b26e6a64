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
    /// the problem file (or the name of the argument for library calls); `file` names the
    /// file once it is known.
    #[error("{}field `{field}`: {reason}", file.as_deref().map(|f| format!("{f}: ")).unwrap_or_default())]
    Invalid {
        file: Option<String>,
        field: String,
        reason: String,
    },

    /// A command-line argument is out of its admissible range (`argument` as typed, for
    /// example `--elements`).
    #[error("argument {argument}: {reason}")]
    Argument { argument: String, reason: String },

    /// A model or run would need more memory than the machine has.
    #[error("{}field `{field}`: {reason}", file.as_deref().map(|f| format!("{f}: ")).unwrap_or_default())]
    TooLarge {
        file: Option<String>,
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

    /// An error met while doing something with a file whose name the error itself does not
    /// carry (a singular model found while optimising `par.toml`, say).
    #[error("{doing} {file}: {source}")]
    While {
        doing: String,
        file: String,
        source: Box<Error>,
    },
}

impl Error {
    /// An [`Error::Invalid`] for a library argument (no file involved).
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            file: None,
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// An [`Error::Argument`] for a command-line argument.
    pub fn argument(argument: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Argument {
            argument: argument.into(),
            reason: reason.into(),
        }
    }

    /// Attach a file name to an error raised without one (an error that already names a
    /// file keeps it).
    pub fn in_file(self, name: &str) -> Self {
        match self {
            Error::Invalid {
                file: None,
                field,
                reason,
            } => Error::Invalid {
                file: Some(name.to_string()),
                field,
                reason,
            },
            Error::TooLarge {
                file: None,
                field,
                reason,
            } => Error::TooLarge {
                file: Some(name.to_string()),
                field,
                reason,
            },
            other => other,
        }
    }

    /// The error as met while `doing` something with `file` ("optimising", "par.toml"):
    /// wrapped with those words unless its message already names its file or argument.
    pub fn while_doing(self, doing: &str, file: &std::path::Path) -> Self {
        if self.names_its_source() {
            return self;
        }
        Error::While {
            doing: doing.to_string(),
            file: file.display().to_string(),
            source: Box::new(self),
        }
    }

    /// Whether the message already names a file (or a command-line argument), so that a
    /// caller adds no context that repeats it.
    pub fn names_its_source(&self) -> bool {
        match self {
            Error::Io { .. }
            | Error::Parse { .. }
            | Error::Argument { .. }
            | Error::While { .. } => true,
            Error::Invalid { file, .. } | Error::TooLarge { file, .. } => file.is_some(),
            _ => false,
        }
    }
}

/// The largest magnitude of a stiffness, mass or inertia term (and the inverse of the
/// smallest) that linkopt computes with. Within it the product of any two such terms, as
/// eigensolvers and norms form them, stays finite; a real structure's terms in SI units are
/// within 1e-30 … 1e30. A value outside is refused by its field, instead of overflowing in
/// the middle of an analysis (a torsion constant of 1e300 m⁴ gave 0 Hz, an elastic modulus
/// of 1e300 Pa a field-less eigensolver failure).
pub const SCALE_LIMIT: f64 = 1e150;

/// Whether `v` is a finite magnitude within [1/SCALE_LIMIT, SCALE_LIMIT].
pub fn representable(v: f64) -> bool {
    v.is_finite() && v.abs() >= 1.0 / SCALE_LIMIT && v.abs() <= SCALE_LIMIT
}

/// The words for a value outside [`SCALE_LIMIT`] in messages.
pub const OUT_OF_SCALE: &str = "outside the range linkopt computes with (1e-150 … 1e150, \
                                where products of two terms stay finite in double precision)";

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_a_file_only_when_there_is_one() {
        let e = Error::invalid("link.length_m", "must be positive");
        assert_eq!(e.to_string(), "field `link.length_m`: must be positive");
        assert!(!e.names_its_source());
        let e = e.in_file("a.toml");
        assert_eq!(
            e.to_string(),
            "a.toml: field `link.length_m`: must be positive"
        );
        assert!(e.names_its_source());
        // A file already named is kept.
        assert!(e.in_file("b.toml").to_string().starts_with("a.toml"));
        let singular = Error::Singular {
            reason: "a mechanism".into(),
        };
        let e = singular.while_doing("optimising", std::path::Path::new("par.toml"));
        assert_eq!(
            e.to_string(),
            "optimising par.toml: singular model: a mechanism"
        );
        // Context is added once.
        let again = e.while_doing("reading", std::path::Path::new("other.toml"));
        assert!(again.to_string().starts_with("optimising par.toml: "));
        let e = Error::argument("--elements", "must be at least 1");
        assert_eq!(e.to_string(), "argument --elements: must be at least 1");
    }
}
