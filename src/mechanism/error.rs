//! What is wrong with a machine description, naming the source, the element and what was
//! expected.

use thiserror::Error;

use super::Mechanism;
use crate::loader::text::line_part;

/// A machine description that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MechanismError {
    /// An element is wrong (a drive, a closure).
    #[error("{file}{}: <{element}>: {message}", line_part(*.line))]
    Element {
        /// Where the description came from ([`Mechanism::source`]).
        file: String,
        /// 1-based line of the element in the source (0 when not known).
        line: usize,
        /// The element, e.g. `pcmm:drive in joint axis_0_screw`.
        element: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The mechanism as a whole is inconsistent (tree, closures, virtual-link geometry).
    #[error("{file}: {message}")]
    Inconsistent {
        /// Where the description came from.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl Mechanism {
    /// An error of the mechanism as a whole.
    pub(super) fn err(&self, message: String) -> MechanismError {
        MechanismError::Inconsistent {
            file: self.source.clone(),
            message,
        }
    }

    /// An error of the element `element` at `line` of the source.
    pub(super) fn err_at(&self, line: usize, element: String, message: String) -> MechanismError {
        MechanismError::Element {
            file: self.source.clone(),
            line,
            element,
            message,
        }
    }

    /// The drive of joint `j` and its element's name, for [`Self::err_at`].
    pub(super) fn drive_site(&self, j: usize) -> (usize, String) {
        let line = self.joints[j].drive.as_ref().map_or(0, |d| d.line);
        (line, format!("pcmm:drive in joint {}", self.joints[j].name))
    }
}
