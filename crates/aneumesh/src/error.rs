//! The one error type of the library: what went wrong, in a message that names the field, the
//! value and the limit, and which kind of failure it is (front ends map the kind to an exit
//! code or an exception class).

use std::fmt;

/// A failure of a request.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// Bad input: a value out of range, a malformed file, options that contradict each other.
    /// The CLI exits with 2; Python raises `ValueError`.
    Input(String),
    /// A valid input whose geometry cannot be built (a sweep that would fold, a layer that would
    /// pinch, a boolean the rounding defeats). The CLI exits with 1; Python raises
    /// `aneumesh.GeometryError`.
    Geometry(String),
    /// A file that cannot be read or written. The CLI exits with 1; Python raises `OSError`.
    Io(String),
}

impl Error {
    /// The message, without the kind.
    pub fn message(&self) -> &str {
        match self {
            Error::Input(m) | Error::Geometry(m) | Error::Io(m) => m,
        }
    }

    /// The same kind of error with `prefix: ` before its message (the caller's context, such as
    /// the solid a sweep error came from).
    pub fn prefixed(self, prefix: &str) -> Error {
        match self {
            Error::Input(m) => Error::Input(format!("{prefix}: {m}")),
            Error::Geometry(m) => Error::Geometry(format!("{prefix}: {m}")),
            Error::Io(m) => Error::Io(format!("{prefix}: {m}")),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for Error {}

impl From<sweep::SweepError> for Error {
    fn from(e: sweep::SweepError) -> Self {
        if e.is_input() {
            Error::Input(e.to_string())
        } else {
            Error::Geometry(e.to_string())
        }
    }
}

impl From<tetmesh::MeshError> for Error {
    fn from(e: tetmesh::MeshError) -> Self {
        if e.is_input() {
            Error::Input(e.to_string())
        } else {
            Error::Geometry(e.to_string())
        }
    }
}

/// A writer refused the pipeline's own mesh: a bug, reported as a geometry that cannot be
/// written rather than as a panic.
pub(crate) fn writing(file: &str) -> impl Fn(&dyn std::fmt::Display) -> Error + '_ {
    move |e| Error::Geometry(format!("writing {file}: {e}"))
}

/// Shorthand for the library's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;
