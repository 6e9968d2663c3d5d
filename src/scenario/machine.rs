//! The scenario's machine description: its URDF, read once per command.

use std::path::Path;

use super::{Scenario, ScenarioError};
use crate::loader::spans::Seg;
use crate::mechanism::Mechanism;
use crate::urdf::load_urdf;

/// The scenario's key of the URDF.
pub(crate) const URDF_KEY: &[Seg<'static>] = &[Seg::Key("twin"), Seg::Key("urdf")];

impl Scenario {
    /// Read the scenario's URDF (`[twin] urdf`, default `urdf/pcmm.urdf` from the working
    /// directory); an unreadable or invalid one names the key and its line, or explains the
    /// default when the file has no `urdf` key.
    pub fn load_machine(&self) -> Result<Mechanism, ScenarioError> {
        load_urdf(Path::new(&self.twin.urdf)).map_err(|e| {
            let t = &self.twin;
            if t.line(URDF_KEY) == t.line(&URDF_KEY[..1]) {
                // Not in the file: the default, which names a path from the project folder.
                let here = std::env::current_dir().map_or_else(|_| "?".into(), |d| d.display().to_string());
                t.invalid(
                    &URDF_KEY[..1],
                    format!(
                        "no `urdf` key, so the default {} relative to the working directory {here}: {e} (run from the project folder, or set [twin] urdf = \"path/to/machine.urdf\")",
                        t.urdf
                    ),
                )
            } else {
                t.invalid(URDF_KEY, e.to_string())
            }
        })
    }
}
