//! Why a recording could not be started or written.

use thiserror::Error;

/// Why a recording could not be started or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VizError {
    /// The output file cannot be created.
    #[error("cannot write the recording to {path}: {message}")]
    Path {
        /// The path.
        path: String,
        /// Why.
        message: String,
    },
    /// rerun refused.
    #[error("rerun: {0}")]
    Rerun(String),
}

pub(super) fn rr<E: std::fmt::Display>(e: E) -> VizError {
    VizError::Rerun(e.to_string())
}
