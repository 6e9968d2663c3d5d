//! The validator's toolkit: ranges with units, counts, identifiers; errors with key and line.

use crate::loader::key_lines::KeyLines;
use crate::loader::spans::Seg;
use crate::loader::text::shown;
use crate::scenario::ScenarioError;
use crate::scenario::limits::{MAX_LENGTH_MM, MAX_NAME_CHARS};

const MM: f64 = 1e-3;

/// The checks of one file's values: each error names the file, the key and its line.
pub(crate) struct Validator<'a> {
    pub(crate) file: &'a str,
    pub(crate) lines: &'a KeyLines,
}

/// The dotted name of `path` (`case[1].unknowns[0]`).
pub(crate) fn path_name(path: &[Seg<'_>]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

impl Validator<'_> {
    pub(crate) fn err(&self, path: &[Seg<'_>], message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            line: self.lines.line(path),
            key: path_name(path),
            message: message.into(),
        }
    }

    /// A positive length in mm, at most [`MAX_LENGTH_MM`]; returned in m.
    pub(crate) fn positive_mm(&self, path: &[Seg<'_>], v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 && v <= MAX_LENGTH_MM {
            Ok(v * MM)
        } else {
            Err(self.err(
                path,
                format!(
                    "expected a positive length in mm, at most {MAX_LENGTH_MM}, found {}",
                    shown(v)
                ),
            ))
        }
    }

    /// A coordinate or signed length in mm, |v| ≤ [`MAX_LENGTH_MM`]; returned in m.
    pub(crate) fn coordinate_mm(&self, path: &[Seg<'_>], v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v.abs() <= MAX_LENGTH_MM {
            Ok(v * MM)
        } else {
            Err(self.err(
                path,
                format!(
                    "expected a value in mm within ±{MAX_LENGTH_MM}, found {}",
                    shown(v)
                ),
            ))
        }
    }

    /// A positive number in `unit`, at most `max`; returned as given.
    pub(crate) fn positive_upto(
        &self,
        path: &[Seg<'_>],
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(v)
        } else {
            Err(self.err(
                path,
                format!(
                    "expected a positive number of {unit}, at most {max}, found {}",
                    shown(v)
                ),
            ))
        }
    }

    /// A number in `unit` in `[min, max]` (a physical range); returned as given.
    pub(crate) fn within(
        &self,
        path: &[Seg<'_>],
        v: f64,
        (min, max): (f64, f64),
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        if v.is_finite() && (min..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(
                path,
                format!("expected a value in [{min}, {max}] {unit}, found {}", shown(v)),
            ))
        }
    }

    /// A number in `unit` in `[0, max]`; returned as given.
    pub(crate) fn non_negative_upto(
        &self,
        path: &[Seg<'_>],
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        if v.is_finite() && (0.0..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(path, format!("expected {unit} in [0, {max}], found {}", shown(v))))
        }
    }

    /// A count in `1..=max`.
    pub(crate) fn count(
        &self,
        path: &[Seg<'_>],
        v: usize,
        max: usize,
        what: &str,
    ) -> Result<usize, ScenarioError> {
        if (1..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(path, format!("expected 1 … {max} {what}, found {v}")))
        }
    }

    /// A name that is also a folder name: letters, digits, `_`, `-`, `.`, not starting with
    /// `.` (no path separator, no `..`, no absolute path), at most [`MAX_NAME_CHARS`].
    pub(crate) fn identifier(
        &self,
        path: &[Seg<'_>],
        name: &str,
        used_for: &str,
    ) -> Result<(), ScenarioError> {
        let ok = !name.is_empty()
            && name.chars().count() <= MAX_NAME_CHARS
            && !name.starts_with('.')
            && name
                .chars()
                .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if ok {
            Ok(())
        } else {
            Err(self.err(
                path,
                format!(
                    "expected an identifier of 1 … {MAX_NAME_CHARS} letters, digits, `_`, `-` or `.`, not starting with `.` ({used_for}), found {name:?}"
                ),
            ))
        }
    }
}
