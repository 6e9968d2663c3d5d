use thiserror::Error;

use crate::loader::text::line_part;

fn key_prefix(key: Option<&str>) -> String {
    key.map_or_else(String::new, |k| format!("key `{k}`: "))
}

/// A scenario (or parameter) file that cannot be used, with where and why.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The file is not UTF-8 text (TOML must be).
    #[error("{file}:{line}: not UTF-8 text (invalid byte at offset {offset}): save the file as UTF-8")]
    NotUtf8 {
        /// The file.
        file: String,
        /// 1-based line of the first invalid byte.
        line: usize,
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
    /// Not valid TOML, or not of the expected shape (wrong type, unknown or missing key).
    #[error("{file}{}: {}{message}", line_part(*.line), key_prefix(.key.as_deref()))]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line of the offending text (0 when the parser gave no position).
        line: usize,
        /// Dotted path of the key the error is in, e.g. `case[0].unknowns[1]`, when known.
        key: Option<String>,
        /// The parser's message: what was found and what was expected.
        message: String,
    },
    /// Well-formed but not meaningful (negative radius, unreachable sphere, bad unknown …).
    #[error("{file}{}: key `{key}`: {message}", line_part(*.line))]
    Invalid {
        /// The file.
        file: String,
        /// 1-based line of the key (0 when absent from the file).
        line: usize,
        /// Dotted path of the key, e.g. `artifact[2].diameter_mm`.
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
}
