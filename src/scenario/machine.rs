//! The scenario's machine description: its URDF, read once per command.

use super::{Scenario, ScenarioError};
use crate::loader::spans::Seg;
use crate::mechanism::Mechanism;
use crate::urdf::UrdfSource;

/// The scenario's key of the URDF.
pub(crate) const URDF_KEY: &[Seg<'static>] = &[Seg::Key("twin"), Seg::Key("urdf")];

impl Scenario {
    /// Read the scenario's machine description ([`TwinSettings::urdf`](super::TwinSettings)):
    /// the built-in machine, or the URDF file `[twin] urdf` names; an unreadable or invalid
    /// file names the key and its line.
    pub fn load_machine(&self) -> Result<Mechanism, ScenarioError> {
        let t = &self.twin;
        t.urdf.load().map_err(|e| match t.urdf {
            UrdfSource::BuiltIn => t.invalid(&URDF_KEY[..1], e.to_string()),
            UrdfSource::File(_) => t.invalid(URDF_KEY, e.to_string()),
        })
    }
}
