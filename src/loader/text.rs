//! Reading the text files the loaders parse (scenarios, parameter files, URDF, touches):
//! every one must be UTF-8, and a file that is not is told apart from one that cannot be read;
//! and numbers as their messages show them.

use std::path::Path;

/// Why a text file could not be had.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum ReadError {
    /// The operating system's message.
    Io(String),
    /// Not UTF-8: the 1-based line and the byte offset of the first invalid byte.
    NotUtf8 { line: usize, offset: usize },
}

impl ReadError {
    /// The message after the file name, e.g. `not UTF-8 text (…)`.
    pub(crate) fn message(&self) -> String {
        match self {
            Self::Io(m) => format!("cannot read: {m}"),
            Self::NotUtf8 { offset, .. } => {
                format!("not UTF-8 text (invalid byte at offset {offset}): save the file as UTF-8")
            }
        }
    }

    /// The line to report (0 when there is none).
    pub(crate) fn line(&self) -> usize {
        match self {
            Self::Io(_) => 0,
            Self::NotUtf8 { line, .. } => *line,
        }
    }
}

/// `:N` after a file name for a known line, nothing for 0 (no line: a key the file does not
/// contain, or no position).
pub(crate) fn line_part(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}")
    }
}

/// A number as written in a message: plain, or in exponent form when huge or tiny.
pub(crate) fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The contents of `path` as UTF-8 text.
pub(crate) fn read_utf8(path: &Path) -> Result<String, ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError::Io(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..offset].iter().filter(|&&b| b == b'\n').count() + 1;
        ReadError::NotUtf8 { line, offset }
    })
}

/// The 1-based line of each byte offset in a text, counting `\n`, `\r\n` and a lone `\r` each as
/// one line break (so files written on any system name the lines an editor shows).
pub(crate) struct LineIndex {
    /// Byte offsets at which the lines after the first begin.
    starts: Vec<usize>,
}

impl LineIndex {
    pub(crate) fn new(text: &str) -> Self {
        let b = text.as_bytes();
        let starts = b
            .iter()
            .enumerate()
            .filter(|&(i, &c)| c == b'\n' || (c == b'\r' && b.get(i + 1) != Some(&b'\n')))
            .map(|(i, _)| i + 1)
            .collect();
        Self { starts }
    }

    /// The line holding byte `offset`.
    pub(crate) fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset) + 1
    }
}
