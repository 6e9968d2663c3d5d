//! `pcmm check`: validate a scenario file (and, where a physics run would need it, against
//! its machine) and say what it holds.

use std::path::Path;

use super::CommandError;
use crate::report::Console;
use crate::scenario::{Mode, Scenario, load_scenario};

/// A scenario that passed the check.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The validated scenario.
    pub scenario: Scenario,
    /// Whether it was checked against its machine (physics mode, or `[twin]` overrides).
    pub machine_checked: bool,
}

/// Check the scenario file `path` as every command would (`run` and `sweep`), in `mode` when
/// given (as `run --mode`); what it holds through `console`, warnings of plans that cannot work
/// on its stderr.
pub fn check(path: &Path, mode: Option<Mode>, console: &mut Console) -> Result<CheckReport, CommandError> {
    let mut s = load_scenario(path)?;
    if let Some(m) = mode {
        s.mode = m;
    }
    let machine_checked = s.needs_machine();
    if machine_checked {
        // The twin's overrides, the probe, the stands and the cycle against the URDF, as a
        // physics run or sweep would check them (an unknown joint, a probe without
        // pre-travel, a stand through the base, a stop past the overtravel).
        let c = s.check_against(&s.load_machine()?)?;
        if let Some(e) = c.cannot_work.into_iter().next() {
            return Err(e.into());
        }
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
    for note in s.ignored_by_every_command() {
        console.line(&format!("  note: {note}"));
    }
    for warning in s.plan_warnings() {
        console.note(&format!("warning: {warning}"));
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
