//! An identified model from a run's `results.json` (as the report module writes it: per case
//! its `identified` values in mm, named `l0 l1 l2 dq0 dq1 dq2 lp …`): the model a calibrated
//! machine moves and reports through; and the stylus its lab day qualified through that model
//! (`lab.models[].probe`: the effective radius and, when qualified, the pre-travel map), which
//! its ER() reports.

use serde::Deserialize;
use thiserror::Error;

use crate::identify::Unknown;
use crate::kinematics::Params;
use crate::metrology::map_record::read_map;
use crate::metrology::qualification::QualifiedProbe;

/// Directions over the sphere at which a results file's pre-travel map is checked to be a
/// radius of the stylus (the served ER() may be asked along any of them).
pub const MAP_CHECK_DIRECTIONS: usize = 4096;

/// Why a results file gives no model.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CalibrationError {
    /// Not the JSON of a results file.
    #[error("{file}: not a results.json of `pcmm run`: {message}")]
    Format {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// No case of that name.
    #[error("{file}: no case {case:?}; the cases are {names}")]
    NoCase {
        /// The file.
        file: String,
        /// The case asked for.
        case: String,
        /// The cases it has.
        names: String,
    },
    /// The file cannot be read (or is not UTF-8).
    #[error("{file}: {message}")]
    Read {
        /// The file.
        file: String,
        /// Why (`cannot read: <the system's message>`, or not UTF-8).
        message: String,
    },
    /// No `lab` section: not a lab day's results.
    #[error(
        "{file}: no `lab` section: not the results.json of a lab day (`pcmm run` of a scenario with [qualification]), so no qualified stylus"
    )]
    NoLab {
        /// The file.
        file: String,
    },
    /// The lab day has no model of that name.
    #[error("{file}: lab.models has no model {model:?}; it has {models}")]
    NoModel {
        /// The file.
        file: String,
        /// The model asked for.
        model: String,
        /// The models it has.
        models: String,
    },
    /// The model has no qualified stylus.
    #[error(
        "{file}: lab.models[{index}] (model {model:?}) has no `probe`: no stylus was qualified through it{why}"
    )]
    NoProbe {
        /// The file.
        file: String,
        /// The model.
        model: String,
        /// Its index in `lab.models`.
        index: usize,
        /// Why, when the file says (its `qualification_error`), with a leading space.
        why: String,
    },
    /// The stylus qualified through a model is not one of this machine's.
    #[error("{file}: model {model:?}: {message}")]
    Model {
        /// The file.
        file: String,
        /// The model.
        model: String,
        /// Why.
        message: String,
    },
    /// The identification of the case did not converge, or a value is missing.
    #[error("{file}: case {case:?}: {message}")]
    Unusable {
        /// The file.
        file: String,
        /// The case.
        case: String,
        /// Why.
        message: String,
    },
}

#[derive(Deserialize)]
struct ResultsFile {
    #[serde(default)]
    scenario: Option<String>,
    cases: Vec<CaseFile>,
    #[serde(default)]
    lab: Option<LabFile>,
}

#[derive(Deserialize)]
struct LabFile {
    #[serde(default)]
    qualification: Option<LabQualificationFile>,
    #[serde(default)]
    models: Vec<LabModelFile>,
}

#[derive(Deserialize)]
struct LabQualificationFile {
    #[serde(default)]
    nominal_ball_radius_mm: Option<f64>,
}

/// What a results file says of where it comes from, for the operator: the scenario it ran,
/// and whether it has a lab day.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResultsOrigin {
    /// Its `scenario` (the scenario's `name`), when it has one.
    pub scenario: Option<String>,
    /// It has a `lab` section.
    pub lab_day: bool,
}

/// [`ResultsOrigin`] of a results file's text (what [`calibrated_model`] reads).
pub fn results_origin(text: &str, file: &str) -> Result<ResultsOrigin, CalibrationError> {
    let r = parse(text, file)?;
    Ok(ResultsOrigin {
        scenario: r.scenario,
        lab_day: r.lab.is_some(),
    })
}

#[derive(Deserialize)]
struct LabModelFile {
    model: String,
    probe: Option<LabProbeFile>,
    #[serde(default)]
    qualification_error: Option<String>,
}

#[derive(Deserialize)]
struct LabProbeFile {
    /// Checked by [`check_probe`], which names the key (null or a string is not a radius).
    #[serde(default)]
    effective_radius_mm: serde_json::Value,
    #[serde(default)]
    u_effective_radius_um: Option<f64>,
    /// Read by [`read_map`], which names the key of what is wrong.
    #[serde(default)]
    map: Option<serde_json::Value>,
}

/// The stylus's effective radius (m) the lab day of a results file qualified through the
/// model of case `case`, if it has one: [`qualified_probe`]'s effective radius.
pub fn qualified_radius(
    text: &str,
    file: &str,
    case: &str,
    ball_radius: f64,
) -> Result<Option<f64>, CalibrationError> {
    Ok(qualified_probe(text, file, case, ball_radius)?.map(|p| p.effective_radius_m))
}

fn parse(text: &str, file: &str) -> Result<ResultsFile, CalibrationError> {
    serde_json::from_str(text).map_err(|e| CalibrationError::Format {
        file: file.into(),
        message: e.to_string(),
    })
}

/// The stylus the lab day of a results file qualified through the model of case `case` (its
/// `lab.models` entry of that name), if it has one: what a calibrated machine's ER() reports.
/// Its effective radius (`probe.effective_radius_mm`) must be a radius of the machine's
/// stylus, whose ball has the radius `ball_radius` (m): positive and under twice it; so must
/// its pre-travel map (`probe.map`, [`crate::metrology::map_record`]), when the lab day
/// qualified one: r0 and the map's radius along every direction
/// ([`MAP_CHECK_DIRECTIONS`] over the sphere). The probe's nominal radius is `ball_radius`;
/// it has no sphere fit (the file does not keep the touches).
pub fn qualified_probe(
    text: &str,
    file: &str,
    case: &str,
    ball_radius: f64,
) -> Result<Option<QualifiedProbe>, CalibrationError> {
    let r = parse(text, file)?;
    let Some((index, probe)) = r
        .lab
        .iter()
        .flat_map(|l| l.models.iter().enumerate())
        .find(|(_, m)| m.model == case)
        .and_then(|(i, m)| Some((i, m.probe.as_ref()?)))
    else {
        return Ok(None);
    };
    let unusable = |message: String| CalibrationError::Unusable {
        file: file.into(),
        case: case.into(),
        message,
    };
    check_ball(&r, ball_radius).map_err(unusable)?;
    check_probe(index, probe, ball_radius).map(Some).map_err(unusable)
}

/// A stylus a lab day qualified, as [`lab_probe`] finds it.
#[derive(Debug, Clone)]
pub struct LabProbe {
    /// The stylus ([`qualified_probe`]).
    pub probe: QualifiedProbe,
    /// Its model's index in `lab.models`.
    pub index: usize,
    /// The results file's `scenario`, when it has one.
    pub scenario: Option<String>,
}

/// The stylus the lab day of a results file qualified through model `model` (a
/// `lab.models[].model`: [`crate::lab::LAB_NOMINAL_MODEL`] or a case's name), checked as
/// [`qualified_probe`] checks it; where it has none, an error that says why: the file has no
/// lab day ([`CalibrationError::NoLab`]), no such model ([`CalibrationError::NoModel`], with
/// the models it has), or no stylus through it ([`CalibrationError::NoProbe`]).
pub fn lab_probe(
    text: &str,
    file: &str,
    model: &str,
    ball_radius: f64,
) -> Result<LabProbe, CalibrationError> {
    let r = parse(text, file)?;
    let lab = r
        .lab
        .as_ref()
        .ok_or_else(|| CalibrationError::NoLab { file: file.into() })?;
    let unusable = |message: String| CalibrationError::Model {
        file: file.into(),
        model: model.into(),
        message,
    };
    check_ball(&r, ball_radius).map_err(unusable)?;
    let (index, m) = lab
        .models
        .iter()
        .enumerate()
        .find(|(_, m)| m.model == model)
        .ok_or_else(|| CalibrationError::NoModel {
            file: file.into(),
            model: model.into(),
            models: lab
                .models
                .iter()
                .map(|m| format!("{:?}", m.model))
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    // A stylus requalified through a calibration that is not one is no qualification.
    if let Some((k, c)) = r.cases.iter().enumerate().find(|(_, c)| c.name == model)
        && (!c.converged || c.identifiable == Some(false))
    {
        return Err(unusable(format!(
            "cases[{k}] (case {:?}) {}: the stylus requalified through it is not a qualification",
            c.name,
            if c.converged {
                "is not identifiable (`identifiable` false)"
            } else {
                "did not converge"
            }
        )));
    }
    let probe = m.probe.as_ref().ok_or_else(|| CalibrationError::NoProbe {
        file: file.into(),
        model: model.into(),
        index,
        why: m
            .qualification_error
            .as_ref()
            .map_or_else(String::new, |e| format!(" (its qualification_error: {e})")),
    })?;
    Ok(LabProbe {
        probe: check_probe(index, probe, ball_radius).map_err(unusable)?,
        index,
        scenario: r.scenario.clone(),
    })
}

/// A stylus qualified on another machine's ball is not this one's (`ball_radius`, m).
fn check_ball(r: &ResultsFile, ball_radius: f64) -> Result<(), String> {
    let ball_mm = ball_radius * 1e3;
    if let Some(q) = r
        .lab
        .as_ref()
        .and_then(|l| l.qualification.as_ref())
        .and_then(|q| q.nominal_ball_radius_mm)
        && ((q - ball_mm).abs() > 1e-9 * ball_mm || q.is_nan())
    {
        return Err(format!(
            "lab.qualification.nominal_ball_radius_mm = {}: the lab day qualified a stylus whose ball is not this machine's ({} mm): a calibration of another stylus",
            crate::loader::text::shown(q),
            crate::loader::text::shown(ball_mm)
        ));
    }
    Ok(())
}

/// The stylus of `lab.models[index].probe`, checked to be one of this machine's (its ball's
/// radius `ball_radius`, m); why not, naming the key.
fn check_probe(index: usize, probe: &LabProbeFile, ball_radius: f64) -> Result<QualifiedProbe, String> {
    let ball_mm = ball_radius * 1e3;
    let stylus = |what: &str, shown: String| {
        format!(
            "{what} {shown}: expected a radius of this machine's stylus, > 0 and under {} mm (twice its ball's)",
            crate::loader::text::shown(2.0 * ball_mm)
        )
    };
    let one = |v: f64| format!("= {}", crate::loader::text::shown(v));
    let is_radius = |mm: f64| mm.is_finite() && mm > 0.0 && mm < 2.0 * ball_mm;
    let key = |k: &str| {
        let base = format!("lab.models[{index}].probe");
        if k.is_empty() { base } else { format!("{base}.{k}") }
    };
    let v = match &probe.effective_radius_mm {
        serde_json::Value::Null => {
            return Err(format!(
                "{}: missing or null: expected the qualified radius",
                key("effective_radius_mm")
            ));
        }
        n => match n.as_f64() {
            Some(v) if is_radius(v) => v,
            Some(v) => return Err(stylus(&key("effective_radius_mm"), one(v))),
            None => return Err(stylus(&key("effective_radius_mm"), format!("= {n}"))),
        },
    };
    let u = match probe.u_effective_radius_um {
        None => 0.0,
        // An uncertainty as large as the radius is no qualification.
        Some(u) if u.is_finite() && u >= 0.0 && u * 1e-3 < v => u * 1e-6,
        Some(u) => {
            return Err(format!(
                "{} = {}: expected a standard uncertainty, finite, ≥ 0 and smaller than the radius",
                key("u_effective_radius_um"),
                crate::loader::text::shown(u)
            ));
        }
    };
    let map = match probe.map.as_ref().filter(|m| !m.is_null()) {
        None => None,
        Some(m) => {
            let map = read_map(m).map_err(|e| {
                let k = if e.key.is_empty() {
                    key("map")
                } else {
                    key(&format!("map.{}", e.key))
                };
                format!("{k}: {}", e.message)
            })?;
            // (As the file has it: mm to m and back may round.)
            let r0 = m["r0_mm"].as_f64().unwrap_or(map.radius_m * 1e3);
            if !is_radius(r0) {
                return Err(stylus(&key("map.r0_mm"), one(r0)));
            }
            let [lo, hi] = map.radius_extremes(MAP_CHECK_DIRECTIONS).map(|r| r * 1e3);
            if !(is_radius(lo) && is_radius(hi)) {
                return Err(stylus(
                    &format!("{}: the map's radius", key("map.terms")),
                    format!(
                        "ranges {}…{} mm over the directions",
                        crate::loader::text::shown(lo),
                        crate::loader::text::shown(hi)
                    ),
                ));
            }
            Some(map)
        }
    };
    Ok(QualifiedProbe {
        nominal_radius_m: ball_radius,
        effective_radius_m: v * 1e-3,
        u_effective_radius_m: u,
        sphere_fit: None,
        map,
    })
}

#[derive(Deserialize)]
struct CaseFile {
    name: String,
    converged: bool,
    /// Whether every unknown was identifiable (older files do not say).
    #[serde(default)]
    identifiable: Option<bool>,
    identified: serde_json::Map<String, serde_json::Value>,
}

/// `nominal` with the kinematic parameters the case identified (rods, Δq, probe length;
/// artifact centres, radius and backlash are not the machine's model and are left out), and
/// the case's name. Without `case`, the first case.
pub fn calibrated_model(
    text: &str,
    file: &str,
    case: Option<&str>,
    nominal: Params,
) -> Result<(Params, String), CalibrationError> {
    let r = parse(text, file)?;
    let names = || {
        r.cases
            .iter()
            .map(|c| format!("{:?}", c.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let c = match case {
        Some(n) => r.cases.iter().find(|c| c.name == n),
        None => r.cases.first(),
    }
    .ok_or_else(|| CalibrationError::NoCase {
        file: file.into(),
        case: case.unwrap_or("(the first)").into(),
        names: names(),
    })?;
    let unusable = |message: String| CalibrationError::Unusable {
        file: file.into(),
        case: c.name.clone(),
        message,
    };
    if !c.converged {
        return Err(unusable(
            "its identification did not converge: no model to use".into(),
        ));
    }
    let mut p = nominal;
    for (name, value) in &c.identified {
        let Ok(u) = name.parse::<Unknown>() else {
            return Err(unusable(format!("unknown parameter `{name}`")));
        };
        let slot = match u {
            Unknown::Rod(i) => &mut p.rod[i],
            Unknown::Dq(i) => &mut p.dq[i],
            Unknown::Probe => &mut p.probe,
            _ => continue,
        };
        let v = value
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| unusable(format!("`{name}` = {value} is not a number")))?;
        *slot = v * 1e-3;
    }
    if !p.is_valid() {
        return Err(unusable(format!("the identified model is not a machine: {p:?}")));
    }
    Ok((p, c.name.clone()))
}

#[cfg(test)]
mod tests;
