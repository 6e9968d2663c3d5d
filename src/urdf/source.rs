//! Where a machine description comes from: the shipped machine built into the binary, or a
//! URDF file.

use std::fmt;
use std::path::{Path, PathBuf};

use super::{UrdfError, load_urdf, parse_urdf};
use crate::mechanism::Mechanism;

/// The shipped machine's URDF (`urdf/pcmm.urdf`), embedded in the binary: the default machine,
/// so that a scenario runs wherever it is copied.
pub const BUILT_IN_URDF: &str = include_str!("../../urdf/pcmm.urdf");

/// The name of the built-in URDF in messages.
pub const BUILT_IN_NAME: &str = "urdf/pcmm.urdf (built in)";

/// The machine description to read.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum UrdfSource {
    /// The shipped machine, [`BUILT_IN_URDF`].
    #[default]
    BuiltIn,
    /// A URDF file.
    File(PathBuf),
}

impl UrdfSource {
    /// Read and validate the description.
    pub fn load(&self) -> Result<Mechanism, UrdfError> {
        match self {
            Self::BuiltIn => parse_urdf(BUILT_IN_URDF, BUILT_IN_NAME),
            Self::File(p) => load_urdf(p),
        }
    }

    /// The file, when the description is one (the built-in machine is no file: nothing on disk
    /// to keep from being overwritten).
    #[must_use]
    pub fn file(&self) -> Option<&Path> {
        match self {
            Self::BuiltIn => None,
            Self::File(p) => Some(p),
        }
    }

    /// A relative file path taken relative to the folder `dir` (the folder of the file that
    /// names it); the built-in machine and absolute paths unchanged.
    #[must_use]
    pub fn relative_to(self, dir: &Path) -> Self {
        match self {
            Self::File(p) if p.is_relative() => Self::File(dir.join(p)),
            other => other,
        }
    }
}

impl fmt::Display for UrdfSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BuiltIn => write!(f, "the built-in machine (the shipped urdf/pcmm.urdf)"),
            Self::File(p) => write!(f, "{}", p.display()),
        }
    }
}
