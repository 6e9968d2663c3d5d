//! An identified model from a run's `results.json` (as the report module writes it: per case
//! its `identified` values in mm, named `l0 l1 l2 dq0 dq1 dq2 lp …`): the model a calibrated
//! machine moves and reports through.

use serde::Deserialize;
use thiserror::Error;

use crate::identify::Unknown;
use crate::kinematics::Params;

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
    cases: Vec<CaseFile>,
    #[serde(default)]
    lab: Option<LabFile>,
}

#[derive(Deserialize)]
struct LabFile {
    #[serde(default)]
    models: Vec<LabModelFile>,
}

#[derive(Deserialize)]
struct LabModelFile {
    model: String,
    probe: Option<LabProbeFile>,
}

#[derive(Deserialize)]
struct LabProbeFile {
    effective_radius_mm: f64,
}

/// The stylus's effective radius (m) the lab day of a results file qualified through the
/// model of case `case` (its `lab.models` entry of that name), if it has one: what a
/// calibrated machine's ER() reports. It must be a radius of the machine's stylus, whose
/// ball has the radius `ball_radius` (m): positive and under twice it.
pub fn qualified_radius(
    text: &str,
    file: &str,
    case: &str,
    ball_radius: f64,
) -> Result<Option<f64>, CalibrationError> {
    let r: ResultsFile = serde_json::from_str(text).map_err(|e| CalibrationError::Format {
        file: file.into(),
        message: e.to_string(),
    })?;
    let Some(probe) = r
        .lab
        .iter()
        .flat_map(|l| &l.models)
        .find(|m| m.model == case)
        .and_then(|m| m.probe.as_ref())
    else {
        return Ok(None);
    };
    let v = probe.effective_radius_mm;
    let ball_mm = ball_radius * 1e3;
    if !(v.is_finite() && v > 0.0 && v < 2.0 * ball_mm) {
        return Err(CalibrationError::Unusable {
            file: file.into(),
            case: case.into(),
            message: format!(
                "lab: qualified effective_radius_mm = {}: expected a radius of this machine's stylus, > 0 and under {} mm (twice its ball's)",
                crate::loader::text::shown(v),
                crate::loader::text::shown(2.0 * ball_mm)
            ),
        });
    }
    Ok(Some(v * 1e-3))
}

#[derive(Deserialize)]
struct CaseFile {
    name: String,
    converged: bool,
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
    let r: ResultsFile = serde_json::from_str(text).map_err(|e| CalibrationError::Format {
        file: file.into(),
        message: e.to_string(),
    })?;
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
mod tests {
    use super::*;

    const RESULTS: &str = r#"{"scenario": "s", "cases": [
        {"name": "rods", "converged": true, "identified": {"l0": 290.01, "l1": 289.99, "l2": 290.0, "sphere1.x": 1.0}},
        {"name": "all", "converged": true, "identified": {"l0": 290.0, "dq1": 0.7, "lp": 20.002, "R": 13.7}},
        {"name": "bad", "converged": false, "identified": {"l0": 291.0}}
    ]}"#;

    /// The qualified radius is the lab day's for the case named, through its model; none
    /// without a lab day or for a case it did not qualify through.
    #[test]
    fn the_qualified_radius_is_the_lab_days_through_the_case() {
        let with_lab = r#"{"cases": [{"name": "rods", "converged": true, "identified": {}}],
            "lab": {"models": [
                {"model": "nominal", "probe": {"effective_radius_mm": 0.9986}},
                {"model": "rods", "probe": {"effective_radius_mm": 0.99981}},
                {"model": "other", "probe": null}]}}"#;
        let q = |text: &str, case: &str| qualified_radius(text, "r.json", case, 1e-3);
        assert_eq!(q(with_lab, "rods").unwrap(), Some(0.99981e-3));
        assert_eq!(q(with_lab, "other").unwrap(), None);
        assert_eq!(q(RESULTS, "rods").unwrap(), None);
        // Not a radius of this stylus (its ball 1 mm): named in mm, with the file and case.
        for bad in ["-1", "50", "1e308"] {
            let e = q(&with_lab.replace("0.99981", bad), "rods")
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("r.json: case \"rods\": lab: qualified effective_radius_mm = ")
                    && e.contains("under 2 mm")
                    && e.len() < 200,
                "{e}"
            );
        }
    }

    #[test]
    fn identified_parameters_replace_the_nominal_ones() {
        let n = Params::nominal();
        let (p, name) = calibrated_model(RESULTS, "r.json", None, n).unwrap();
        assert_eq!(name, "rods");
        assert_eq!(p.rod, [0.29001, 0.28999, 0.29]);
        assert_eq!(p.probe, n.probe);
        let (p, _) = calibrated_model(RESULTS, "r.json", Some("all"), n).unwrap();
        assert!((p.dq[1] - 0.7e-3).abs() < 1e-15 && (p.probe - 0.020002).abs() < 1e-15);
        let e = calibrated_model(RESULTS, "r.json", Some("x"), n)
            .unwrap_err()
            .to_string();
        assert_eq!(e, r#"r.json: no case "x"; the cases are "rods", "all", "bad""#);
        let e = calibrated_model(RESULTS, "r.json", Some("bad"), n)
            .unwrap_err()
            .to_string();
        assert!(e.contains("did not converge"), "{e}");
        assert!(
            calibrated_model("{}", "r.json", None, n)
                .unwrap_err()
                .to_string()
                .starts_with("r.json: not a results.json")
        );
        let null = r#"{"cases": [{"name": "c", "converged": true, "identified": {"l0": null}}]}"#;
        assert!(
            calibrated_model(null, "r.json", None, n)
                .unwrap_err()
                .to_string()
                .contains("`l0` = null")
        );
    }
}
