//! `pcmm identify --qualification`: the stylus a lab day qualified (a `pcmm run`'s
//! `results.json`, `lab.models[].probe`), applied to an identification from measured touches
//! as the run's calibrations apply it: its effective radius in every sphere radius
//! ([`Scenario::fit_probe`]); its pre-travel map per touch
//! ([`crate::identify::Model::probe_offsets`]) only when it was qualified through a calibrated
//! model, never through the nominal one (there the map holds the uncalibrated model's
//! distortion of the reference sphere: docs/lab.md).

use std::path::Path;

use nalgebra::Vector3;

use super::CommandError;
use crate::identify::Touch;
use crate::ippdme::{CalibrationError, lab_probe};
use crate::kinematics::forward;
use crate::lab::LAB_NOMINAL_MODEL;
use crate::metrology::qualification::QualifiedProbe;
use crate::report::QualificationUsedJson;
use crate::scenario::{Case, Scenario};

/// The qualified stylus an identification uses, and what the operator is told of it.
#[derive(Debug, Clone)]
pub(super) struct Applied {
    /// The stylus as [`Scenario::fit_probe`]: without its map through the nominal model.
    pub probe: QualifiedProbe,
    /// Per touch, the map's radius along its contact normal less the effective radius (m);
    /// empty when no map is applied.
    pub offsets: Vec<f64>,
    /// What `results.json` records.
    pub record: QualificationUsedJson,
    /// Notes for the console (a scenario of another name).
    pub notes: Vec<String>,
}

impl Applied {
    /// One line for the console and the table: which stylus, from where, map or not and why.
    pub fn line(&self) -> String {
        let r = &self.record;
        format!(
            "stylus: r_eff = {:.6} mm ± {:.3} µm, qualified through model {:?} of {} (lab.models[{}].probe); pre-travel map: {}",
            r.effective_radius_mm, r.u_effective_radius_um, r.model, r.file, r.lab_models_index, r.map
        )
    }
}

/// The stylus of `file` qualified through `model`, for the case `case` of `s` measured by
/// `touches` (their plan indices `indices`, when the file gives them).
pub(super) fn apply(
    file: &Path,
    model: &str,
    s: &Scenario,
    case: &Case,
    touches: &[Touch],
    indices: &[Option<usize>],
) -> Result<Applied, CommandError> {
    let name = file.display().to_string();
    let text = crate::loader::text::read_utf8(file).map_err(|e| CalibrationError::Read {
        file: name.clone(),
        message: e.message(),
    })?;
    let found = lab_probe(&text, &name, model, s.ball_radius)?;
    let mut notes = Vec::new();
    if let Some(other) = found.scenario.as_ref().filter(|n| **n != s.name) {
        notes.push(format!(
            "warning: {name} is a lab day of scenario {other:?}, used here on {:?}: its stylus is that lab day's",
            s.name
        ));
    }
    let mut probe = found.probe;
    let mut offsets = Vec::new();
    let map = match (&probe.map, model == LAB_NOMINAL_MODEL) {
        (None, _) => "none in the file (the lab day qualified r_eff alone)".to_string(),
        (Some(_), true) => {
            probe.map = None;
            format!(
                "not applied: qualified through the {LAB_NOMINAL_MODEL} (uncalibrated) model, it holds that model's distortion of the reference sphere, not the probe's lobing (docs/lab.md); as the run's first calibration, r_eff alone"
            )
        }
        (Some(_), false) => {
            let (normals, whose, warning) = contact_normals(s, case, touches, indices);
            notes.extend(warning);
            offsets = normals
                .iter()
                .map(|n| probe.radius_along(n) - probe.effective_radius_m)
                .collect();
            let [lo, hi] = offsets
                .iter()
                .fold([f64::MAX, f64::MIN], |[a, b], &o| [a.min(o), b.max(o)]);
            format!(
                "applied per touch along {whose}, {:+.4} … {:+.4} µm from r_eff",
                lo * 1e6,
                hi * 1e6
            )
        }
    };
    let record = QualificationUsedJson {
        file: name,
        model: model.into(),
        lab_models_index: found.index,
        effective_radius_mm: probe.effective_radius_m * 1e3,
        u_effective_radius_um: probe.u_effective_radius_m * 1e6,
        map_applied: !offsets.is_empty(),
        map,
        stylus_sensitivity_um: serde_json::Map::new(),
    };
    Ok(Applied {
        probe,
        offsets,
        record,
        notes,
    })
}

/// The contact normal (surface to ball centre) of each touch, whose they are, and a warning
/// when the file's plan indices point into a plan that is not the one it was measured with.
/// In order of preference: the planned normals of the scenario's plan for the case, by the
/// file's plan index when every touch has one and each touch's approach direction (when the
/// file gives it) is that planned point's; or when the touches are the plan's points in order
/// (as `pcmm run` writes an analytic run's); or each touch matched to the one planned point of
/// its sphere with its approach direction; else the normals through the nominal model (tip
/// less the nominal sphere centre).
fn contact_normals(
    s: &Scenario,
    case: &Case,
    touches: &[Touch],
    indices: &[Option<usize>],
) -> (Vec<Vector3<f64>>, &'static str, Option<String>) {
    let plan = s.plan_for(case);
    let same_direction = |t: &Touch, p: &crate::plan::PlannedPoint| {
        t.approach
            .is_none_or(|d| (Vector3::from(d) - p.direction).norm() < 1e-9)
    };
    let mut warning = None;
    if touches.len() == indices.len() && indices.iter().all(Option::is_some) {
        let by_index: Option<Vec<Vector3<f64>>> = touches
            .iter()
            .zip(indices)
            .enumerate()
            .map(|(k, (t, i))| {
                let p = plan.get((*i)?);
                match p {
                    Some(p) if p.sphere == t.sphere && same_direction(t, p) => Some(p.normal),
                    _ => {
                        warning.get_or_insert_with(|| {
                            format!(
                                "warning: touch {} (plan index {}) is not point {} of the scenario's plan for case {:?} (another sphere or approach direction): the plan was changed since the touches were measured, so the planned normals are not used",
                                k + 1,
                                i.unwrap_or(0),
                                i.unwrap_or(0),
                                case.name
                            )
                        });
                        None
                    }
                }
            })
            .collect();
        if let Some(n) = by_index {
            return (
                n,
                "the planned contact normals (the file's `index` column into the scenario's plan)",
                None,
            );
        }
    }
    let in_order = touches.len() == plan.len()
        && touches
            .iter()
            .zip(&plan)
            .all(|(t, p)| t.sphere == p.sphere && same_direction(t, p));
    if in_order && warning.is_none() {
        return (
            plan.iter().map(|p| p.normal).collect(),
            "the planned contact normals (the touches are the scenario's plan, in order)",
            None,
        );
    }
    // Each touch matched to the planned point of its sphere with its approach direction (a
    // file in another order, or with rows left out).
    let by_direction: Option<Vec<Vector3<f64>>> = touches
        .iter()
        .map(|t| {
            t.approach?;
            let mut matching = plan
                .iter()
                .filter(|p| p.sphere == t.sphere && same_direction(t, p));
            let first = matching.next()?;
            matching
                .all(|p| (p.normal - first.normal).norm() < 1e-12)
                .then_some(first.normal)
        })
        .collect();
    if let Some(n) = by_direction.filter(|_| warning.is_none()) {
        return (
            n,
            "the planned contact normals (each touch matched to the plan's point of its sphere and approach direction)",
            None,
        );
    }
    let normals = touches
        .iter()
        .map(|t| {
            forward(&s.nominal, &t.q)
                .map(|tip| tip - s.artifacts[t.sphere].nominal_center)
                .unwrap_or_else(|_| Vector3::zeros())
        })
        .collect();
    (
        normals,
        "the contact normals through the nominal model (the touches are not the scenario's plan: by index, order or approach direction)",
        warning,
    )
}
