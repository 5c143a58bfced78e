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
    /// A file that cannot be written (or a run folder that cannot be prepared). The CLI exits
    /// with 3; Python raises `OSError`.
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
            Error::Input(short_numbers(&e.to_string()))
        } else {
            Error::Geometry(short_numbers(&e.to_string()))
        }
    }
}

impl From<branch::BranchError> for Error {
    fn from(e: branch::BranchError) -> Self {
        if e.is_input() {
            Error::Input(short_numbers(&e.to_string()))
        } else {
            Error::Geometry(short_numbers(&e.to_string()))
        }
    }
}

impl From<tetmesh::MeshError> for Error {
    fn from(e: tetmesh::MeshError) -> Self {
        if e.is_input() {
            Error::Input(short_numbers(&e.to_string()))
        } else {
            Error::Geometry(short_numbers(&e.to_string()))
        }
    }
}

/// `msg` with every long decimal number shortened for reading: numbers are formatted with
/// Rust's shortest round trip (`{}`), which spells 1e300 with 301 digits and 240 - 1e-14 as
/// 239.99999999999997. A number of more than 12 characters is rewritten with at most 6
/// significant digits after the point (`{:.6}`, trailing zeros dropped) or, when it is huge
/// or tiny, in exponent form (`1e300`). Shorter numbers, and digits inside words or names
/// (`case_12`, `a5`), are kept as they are.
pub fn short_numbers(msg: &str) -> String {
    let b = msg.as_bytes();
    let mut out = String::with_capacity(msg.len());
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if !starts {
            let ch = msg[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
            continue;
        }
        let mut j = i;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j + 1 < b.len() && b[j] == b'.' && b[j + 1].is_ascii_digit() {
            j += 1;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
        }
        if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
            let mut k = j + 1;
            if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                k += 1;
            }
            if k < b.len() && b[k].is_ascii_digit() {
                while k < b.len() && b[k].is_ascii_digit() {
                    k += 1;
                }
                j = k;
            }
        }
        let token = &msg[i..j];
        let glued = j < b.len() && (b[j].is_ascii_alphabetic() || b[j] == b'_');
        match token.parse::<f64>() {
            Ok(v) if token.len() > 12 && !glued => out.push_str(&short(v)),
            _ => out.push_str(token),
        }
        i = j;
    }
    out
}

/// One number in a short form (see [`short_numbers`]).
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-4..1e9).contains(&a) {
        let e = format!("{v:.5e}");
        // 1.00000e300 -> 1e300, 2.50000e-7 -> 2.5e-7
        return match e.split_once('e') {
            Some((m, x)) => format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.')),
            None => e,
        };
    }
    let f = format!("{v:.6}");
    f.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A writer refused the pipeline's own mesh: a bug, reported as a geometry that cannot be
/// written rather than as a panic.
pub(crate) fn writing(file: &str) -> impl Fn(&dyn std::fmt::Display) -> Error + '_ {
    move |e| Error::Geometry(format!("writing {file}: {e}"))
}

/// Shorthand for the library's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_are_shortened_and_names_kept() {
        let huge = format!("length = {}: too long", 1e300);
        assert_eq!(short_numbers(&huge), "length = 1e300: too long");
        assert_eq!(short_numbers("ilt_width = 239.99999999999997 deg"), "ilt_width = 240 deg");
        assert_eq!(short_numbers("x = 0.000000000012345678901"), "x = 1.23457e-11");
        assert_eq!(
            short_numbers("a5.radii[0] = 1.5, case_123456789012345 at 12.25 mm"),
            "a5.radii[0] = 1.5, case_123456789012345 at 12.25 mm"
        );
        assert_eq!(short(-2.5e-7), "-2.5e-7");
    }
}
