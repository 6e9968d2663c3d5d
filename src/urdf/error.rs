use thiserror::Error;

use crate::loader::text::line_part;
use crate::mechanism::MechanismError;

/// A machine description that cannot be used, naming the element and what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The file is not UTF-8 text.
    #[error("{file}:{line}: not UTF-8 text (invalid byte at offset {offset}): save the file as UTF-8")]
    NotUtf8 {
        /// The file.
        file: String,
        /// 1-based line of the first invalid byte.
        line: usize,
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
    /// Not XML, or not URDF as urdf-rs reads it.
    #[error("{file}: not a valid URDF: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// An element or attribute is wrong.
    #[error("{file}{}: <{element}>: {message}", line_part(*.line))]
    Element {
        /// The file.
        file: String,
        /// 1-based line of the element (0 when not known).
        line: usize,
        /// The element, e.g. `joint axis_0_screw` or `pcmm:clearance`.
        element: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The mechanism as a whole is inconsistent (tree, closures, virtual-link geometry).
    #[error("{file}: {message}")]
    Mechanism {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl From<MechanismError> for UrdfError {
    /// The description's own checks (tree, closures), as the loader's errors of the same kind.
    fn from(e: MechanismError) -> Self {
        match e {
            MechanismError::Element {
                file,
                line,
                element,
                message,
            } => Self::Element {
                file,
                line,
                element,
                message,
            },
            MechanismError::Inconsistent { file, message } => Self::Mechanism { file, message },
        }
    }
}
