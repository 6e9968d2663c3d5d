use thiserror::Error;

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
    /// Not valid TOML, or not of the expected shape (wrong type, unknown or missing key).
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line of the offending text (0 when the parser gave no position).
        line: usize,
        /// The parser's message, naming the key and what was expected.
        message: String,
    },
    /// Well-formed but not meaningful (negative radius, unreachable sphere, bad unknown …).
    #[error("{file}:{line}: key `{key}`: {message}")]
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
