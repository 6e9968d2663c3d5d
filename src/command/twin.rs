//! `pcmm twin check`: the virtual-link model derived from the URDF and the twin's fidelity
//! figures, as text or JSON.

use std::path::PathBuf;

use super::CommandError;
use crate::report::{Console, FileUse, check_writes, to_json, twin_check_text};
use crate::scenario::load_scenario;
use crate::twin::{FidelityOptions, FidelityReport, TwinConfig, fidelity_report};
use crate::urdf::UrdfSource;
use crate::viz::{Recorder, Target, ViewerLayout};

/// What to check.
#[derive(Debug, Clone)]
pub struct TwinCheckRequest {
    /// The URDF (default: the scenario's, else the built-in machine).
    pub urdf: Option<PathBuf>,
    /// The scenario whose `[twin]` overrides to apply.
    pub scenario: Option<PathBuf>,
    /// One JSON object instead of text.
    pub json: bool,
    /// Poses of check (a).
    pub poses: usize,
    /// Poses of checks (b)-(d).
    pub check_poses: usize,
    /// Backlash width for check (b) when the machine has none, µm.
    pub backlash_um: f64,
    /// Clearance for check (c) when the machine has none, µm.
    pub clearance_um: f64,
    /// Where to send a rerun recording.
    pub viz: Option<Target>,
}

/// Check the twin of `req`; the report through `console` (its `passed()` gives the exit
/// status).
pub fn twin_check(req: &TwinCheckRequest, console: &mut Console) -> Result<FidelityReport, CommandError> {
    let scenario = req.scenario.as_deref().map(load_scenario).transpose()?;
    let urdf = req.urdf.clone().map_or_else(
        || scenario.as_ref().map(|s| s.twin.urdf.clone()).unwrap_or_default(),
        UrdfSource::File,
    );
    if let Some(Target::File(rrd)) = &req.viz {
        let mut inputs = Vec::new();
        if let UrdfSource::File(p) = &urdf {
            inputs.push(FileUse::new("the machine description", p));
        }
        inputs.extend(req.scenario.iter().map(|p| FileUse::new("the scenario", p)));
        check_writes(&inputs, &[FileUse::new("--rrd", rrd)])?;
    }
    let mut mech = urdf.load()?;
    if let Some(s) = &scenario {
        s.twin.apply(&mut mech)?;
    }
    for (name, value) in [
        ("--backlash-um", req.backlash_um),
        ("--clearance-um", req.clearance_um),
    ] {
        if !(value.is_finite() && value > 0.0 && value <= 1000.0) {
            return Err(CommandError::Option {
                name,
                expected: "a positive number of µm up to 1000",
                value,
            });
        }
    }
    let opts = FidelityOptions {
        zero_poses: req.poses,
        check_poses: req.check_poses,
        default_backlash: req.backlash_um * 1e-6,
        default_clearance: req.clearance_um * 1e-6,
        ..FidelityOptions::default()
    };
    let cfg = TwinConfig::default();
    let name = urdf.to_string();
    let report = match &req.viz {
        None => fidelity_report(&mech, &name, cfg, &opts, &mut ())?,
        Some(target) => {
            let mut rec = Recorder::open(target, "twin check", &ViewerLayout::default())?;
            rec.log_machine(&mech)?;
            let r = fidelity_report(&mech, &name, cfg, &opts, &mut rec)?;
            rec.finish()?;
            r
        }
    };
    if req.json {
        console.line(&to_json(&report, "the twin check")?);
    } else {
        console.print(&twin_check_text(&report));
    }
    Ok(report)
}
