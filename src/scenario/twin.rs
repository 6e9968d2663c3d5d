//! The scenario's `[twin]`, resolved: the URDF and the overrides of its imperfections.

use super::ScenarioError;
use super::section::path_name;
use crate::loader::key_lines::KeyLines;
use crate::loader::spans::Seg;
use crate::mechanism::{Mechanism, Override};
use crate::urdf::UrdfSource;

/// One override of the twin's machine description, with where it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinOverride {
    /// Joint or closure name.
    pub name: String,
    /// What to set.
    pub what: Override,
    /// Dotted key in the scenario file.
    pub key: String,
    /// Its line.
    pub line: usize,
}

/// The twin section, resolved.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TwinSettings {
    /// The machine description: `[twin] urdf`, relative to the scenario file's folder once read
    /// from a file ([`load_scenario`](super::load_scenario)); the built-in machine when absent.
    pub urdf: UrdfSource,
    /// Overrides, applied in order.
    pub overrides: Vec<TwinOverride>,
    /// The scenario file (for messages).
    pub file: String,
    /// The lines of the file's keys, for messages (the file's text is not kept).
    pub(crate) lines: KeyLines,
}

impl TwinSettings {
    /// Line of the scenario's key at `path` (or of its table, when the key is not in the
    /// file; 0 when neither is).
    pub(crate) fn line(&self, path: &[Seg<'_>]) -> usize {
        self.lines.line(path)
    }

    /// An error of the scenario's key at `path`, with its [line](Self::line).
    pub(crate) fn invalid(&self, path: &[Seg<'_>], message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.clone(),
            line: self.line(path),
            key: path_name(path),
            message: message.into(),
        }
    }

    /// Apply the overrides to `mech`; an unknown joint or a wrong kind names the key and line.
    pub fn apply(&self, mech: &mut Mechanism) -> Result<(), ScenarioError> {
        for o in &self.overrides {
            mech.apply(&o.name, o.what)
                .map_err(|message| ScenarioError::Invalid {
                    file: self.file.clone(),
                    line: o.line,
                    key: o.key.clone(),
                    message,
                })?;
        }
        Ok(())
    }
}
