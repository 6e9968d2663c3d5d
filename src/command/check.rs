//! `pcmm check`: validate a scenario file (and, where a physics run would need it, against
//! its machine) and say what it holds.

use std::path::Path;

use super::CommandError;
use crate::report::Console;
use crate::scenario::{Mode, Scenario, load_scenario};
use crate::source::PhysicsSource;
use crate::twin::TwinConfig;

/// A scenario that passed the check.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The validated scenario.
    pub scenario: Scenario,
    /// Whether it was checked against its machine (physics mode, or `[twin]` overrides).
    pub machine_checked: bool,
}

/// Check the scenario file `path`; what it holds through `console`.
pub fn check(path: &Path, console: &mut Console) -> Result<CheckReport, CommandError> {
    let s = load_scenario(path)?;
    let machine_checked = s.mode == Mode::Physics || !s.twin.overrides.is_empty();
    if machine_checked {
        // The twin's overrides and the probe are checked against the URDF as a physics run
        // would (an unknown joint, a probe without pre-travel, an unreadable URDF).
        PhysicsSource::with_machine(&s, &s.load_machine()?, TwinConfig::default())?;
    }
    console.line(&format!(
        "{}: ok — scenario `{}`, {} artifact(s), {} case(s), {} repeat(s)",
        path.display(),
        s.name,
        s.artifacts.len(),
        s.cases.len(),
        s.repeats
    ));
    if machine_checked {
        console.line(&format!(
            "  physics: the twin's overrides and the probe are valid on {}",
            s.twin.urdf
        ));
    }
    for note in s.ignored_by_mode() {
        console.line(&format!("  note: {note}"));
    }
    if let Some(sw) = &s.sweep {
        console.line(&format!(
            "  [sweep]: {} grid points × {} repeats ({} × {} with --quick), {} case(s) × {} fit method(s)",
            sw.full.points().len(),
            sw.full.repeats,
            sw.quick.points().len(),
            sw.quick.repeats,
            sw.cases.len(),
            sw.methods.len()
        ));
    }
    Ok(CheckReport {
        scenario: s,
        machine_checked,
    })
}
