//! `results.json`: the machine-readable results, lengths in mm (keys say so where a key
//! holds another unit).

use serde::Serialize;
use serde_json::{Map, Value};

use crate::identify::{Identification, Model, NoiseModelCovariance};
use crate::run::{Attribution, CaseSummary};
use crate::scenario::{Case, Scenario};
use crate::simulate::Verification;
use crate::source::Miss;

/// A planned touch that was not made.
#[derive(Debug, Clone, Serialize)]
pub struct MissJson {
    /// Index in the plan (always known in a run; a touches file may not give it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub index: Option<usize>,
    /// Sphere (from 1).
    pub sphere: usize,
    /// Why.
    pub reason: String,
}

/// The JSON of `misses` (spheres from 1).
fn misses_json(misses: &[Miss]) -> Vec<MissJson> {
    misses
        .iter()
        .map(|m| MissJson {
            index: Some(m.index),
            sphere: m.sphere + 1,
            reason: m.reason.to_string(),
        })
        .collect()
}

/// One touch of a sphere's location, as the controller read it.
#[derive(Debug, Clone, Serialize)]
pub struct LocationTouchJson {
    /// Index among the location's points (0 the pole).
    pub index: usize,
    /// Encoder-derived carriage positions (mm).
    pub q_mm: [f64; 3],
    /// The ball centre the controller's (nominal) model reads (mm).
    pub tip_mm: [f64; 3],
    /// Radial residual about the fitted sphere (µm; 0 without a fit).
    pub residual_um: f64,
}

/// A sphere located before its plan (physics mode with `[cycle] locate`): where it was
/// believed and found, in the controller's frame (mm).
#[derive(Debug, Clone, Serialize)]
pub struct LocationJson {
    /// Sphere (from 1).
    pub sphere: usize,
    /// Whether it was located (else its plan ran from the believed centre with the
    /// location's pre-hit and search, and `failure` says why).
    pub located: bool,
    /// Believed centre (mm).
    pub nominal_centre_mm: [f64; 3],
    /// Fitted centre (mm), when located.
    pub located_centre_mm: Option<[f64; 3]>,
    /// Located − believed (mm), by which the plan's points were shifted.
    pub shift_mm: Option<[f64; 3]>,
    /// Largest |radial residual| of the touches about the fitted sphere (µm), when fitted.
    pub max_residual_um: Option<f64>,
    /// The touches made.
    pub touches: Vec<LocationTouchJson>,
    /// The location's points without a touch.
    pub misses: Vec<MissJson>,
    /// Why the location failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// The JSON of `locations`.
#[must_use]
pub fn locations_json(locations: &[crate::cycle::SphereLocation]) -> Vec<LocationJson> {
    let mm = |v: &nalgebra::Vector3<f64>| [v.x * 1e3, v.y * 1e3, v.z * 1e3];
    let mm3 = |v: &[f64; 3]| [v[0] * 1e3, v[1] * 1e3, v[2] * 1e3];
    locations
        .iter()
        .map(|l| LocationJson {
            sphere: l.sphere + 1,
            located: l.located.is_some(),
            nominal_centre_mm: mm(&l.nominal),
            located_centre_mm: l.located.as_ref().map(mm),
            shift_mm: l.shift().as_ref().map(mm),
            max_residual_um: l.located.map(|_| l.max_residual() * 1e6),
            touches: l
                .touches
                .iter()
                .map(|t| LocationTouchJson {
                    index: t.index,
                    q_mm: mm3(&t.q),
                    tip_mm: mm3(&t.tip),
                    residual_um: t.residual * 1e6,
                })
                .collect(),
            misses: misses_json(&l.misses.iter().cloned().map(Miss::from).collect::<Vec<_>>()),
            failure: l.failure.clone(),
        })
        .collect()
}

/// The whole file.
#[derive(Debug, Clone, Serialize)]
pub struct ResultsJson {
    /// Scenario name.
    pub scenario: String,
    /// Scenario description.
    pub description: String,
    /// `"analytic"` (simulated touches) or `"measured"` (touches from a CSV).
    pub source: String,
    /// Seed.
    pub seed: u64,
    /// Repeats.
    pub repeats: usize,
    /// Encoder noise σ (µm).
    pub q_sigma_um: f64,
    /// One entry per case.
    pub cases: Vec<CaseJson>,
    /// Which imperfection produces what (a physics run with `attribution = true`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attribution: Option<Attribution>,
    /// The lab day: qualification and ISO 10360-5 per model (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lab: Option<super::lab::LabJson>,
    /// The qualified stylus an identification from measured touches used (`pcmm identify
    /// --qualification`; absent without: the nominal ball).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qualification: Option<QualificationUsedJson>,
}

/// The stylus a lab day qualified, as `pcmm identify --qualification` used it.
#[derive(Debug, Clone, Serialize)]
pub struct QualificationUsedJson {
    /// The results file of the lab day.
    pub file: String,
    /// The model it was qualified through (`nominal` or a case's).
    pub model: String,
    /// Its index in that file's `lab.models`.
    pub lab_models_index: usize,
    /// Effective radius used in every sphere radius (mm).
    pub effective_radius_mm: f64,
    /// Its standard uncertainty (µm).
    pub u_effective_radius_um: f64,
    /// Whether its pre-travel map was applied per touch.
    pub map_applied: bool,
    /// The map: none in the file, not applied and why, or applied along which normals.
    pub map: String,
    /// Per identified unknown, how far it moves when the effective radius is one standard
    /// uncertainty larger (µm; the fit again from the same touches): the stylus's share of
    /// each unknown's uncertainty, to add in quadrature to the fit's own (`std_uncertainty`,
    /// which knows only the readings). Empty when the uncertainty is 0 or the fit did not
    /// converge.
    pub stylus_sensitivity_um: Map<String, Value>,
}

/// Verification figures.
#[derive(Debug, Clone, Serialize)]
pub struct VerificationJson {
    /// Points requested.
    pub requested: usize,
    /// Points evaluated.
    pub points: usize,
    /// Points the true machine cannot reach.
    pub unreachable: usize,
    /// Points where the identified model has no forward solution.
    pub model_failures: usize,
    /// Every reachable point evaluated (no model failure, at least one point): only then are
    /// the errors below given.
    pub complete: bool,
    /// Largest tip error (µm); null unless complete.
    pub max_error_um: Option<f64>,
    /// RMS tip error (µm); null unless complete.
    pub rms_error_um: Option<f64>,
}

/// One case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseJson {
    /// Case name.
    pub name: String,
    /// Unknown names in order.
    pub unknowns: Vec<String>,
    /// Spheres touched (from 1).
    pub spheres: Vec<usize>,
    /// Touches used.
    pub touches: usize,
    /// Planned touches that could not be made (spheres numbered from 1, as everywhere else in
    /// the outputs).
    pub misses: Vec<MissJson>,
    /// The spheres located before the plan ran (physics mode with `[cycle] locate`; absent
    /// otherwise). Their touches are not among `touches`: the identification is the plan's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub locations: Vec<LocationJson>,
    /// True values (mm), when known.
    #[serde(rename = "true", skip_serializing_if = "Option::is_none")]
    pub truth: Option<Map<String, Value>>,
    /// Starting values (mm).
    pub initial: Map<String, Value>,
    /// Identified values (mm).
    pub identified: Map<String, Value>,
    /// Identified − true (µm), when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_um: Option<Map<String, Value>>,
    /// Standard uncertainties σ̂·sqrt(diag((JᵀJ)⁻¹)) (mm); null entries when not identifiable.
    pub std_uncertainty: Map<String, Value>,
    /// Predicted from the encoder noise σ_q: unweighted least-squares std (mm), when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predicted_std: Option<Map<String, Value>>,
    /// Cramér–Rao bound for σ_q (mm), when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cramer_rao_std: Option<Map<String, Value>>,
    /// Converged by a documented stopping rule.
    pub converged: bool,
    /// Why the solver stopped.
    pub termination: Value,
    /// Full column rank.
    pub identifiable: bool,
    /// The combinations of unknowns the data cannot determine.
    pub not_identifiable: Vec<String>,
    /// Accepted iterations.
    pub iterations: usize,
    /// RMS of the evaluating equations at the estimate (mm²); null when not evaluable.
    pub residual_rms_mm2: Option<f64>,
    /// Residual RMS per iteration (mm²).
    pub residual_rms_history_mm2: Vec<f64>,
    /// σ_max/σ_min of J; null when rank-deficient.
    pub condition_number: Option<f64>,
    /// Singular values of J (mm).
    pub singular_values_mm: Vec<f64>,
    /// Correlation matrix of the unknowns (empty when not identifiable).
    pub correlation: Vec<Vec<f64>>,
    /// Verification against the truth, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verification: Option<VerificationJson>,
    /// Statistics over the Monte-Carlo repeats (when repeats > 1), lengths in mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub statistics: Option<Value>,
}

fn mm_map(names: &[String], values: impl IntoIterator<Item = Option<f64>>, scale: f64) -> Map<String, Value> {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| {
            (
                n.clone(),
                v.filter(|x| x.is_finite())
                    .map_or(Value::Null, |x| Value::from(x * scale)),
            )
        })
        .collect()
}

/// What one case's JSON is made of; `truth`, `verification` and `summary` are absent for
/// measured touches.
#[derive(Debug, Clone, Copy)]
pub struct CaseInput<'a> {
    /// The case.
    pub case: &'a Case,
    /// Touches used.
    pub touches: usize,
    /// Planned touches that could not be made.
    pub misses: &'a [Miss],
    /// The identification.
    pub id: &'a Identification,
    /// The true model, when known.
    pub truth: Option<&'a Model>,
    /// Uncertainty predicted from the encoder noise.
    pub predicted: Option<&'a NoiseModelCovariance>,
    /// Verification against the truth.
    pub verification: Option<&'a Verification>,
    /// Monte-Carlo statistics.
    pub summary: Option<&'a CaseSummary>,
}

/// One case's JSON.
#[must_use]
pub fn case_json(input: &CaseInput<'_>) -> CaseJson {
    let CaseInput {
        case,
        touches,
        misses,
        id,
        truth,
        predicted,
        verification,
        summary,
    } = *input;
    let names: Vec<String> = id.unknowns.iter().map(ToString::to_string).collect();
    let stats = id.statistics.as_ref();
    let true_vals: Option<Vec<f64>> = truth.map(|t| id.unknowns.iter().map(|u| t.get(*u)).collect());
    let std: Vec<Option<f64>> = match stats.and_then(|s| s.std_uncertainty.as_ref()) {
        Some(s) => s.iter().map(|v| Some(*v)).collect(),
        None => vec![None; names.len()],
    };
    CaseJson {
        name: case.name.clone(),
        unknowns: names.clone(),
        spheres: case.spheres.iter().map(|s| s + 1).collect(),
        touches,
        misses: misses_json(misses),
        locations: Vec::new(),
        truth: true_vals
            .as_ref()
            .map(|t| mm_map(&names, t.iter().map(|v| Some(*v)), 1e3)),
        initial: mm_map(&names, id.initial.iter().map(|v| Some(*v)), 1e3),
        identified: mm_map(&names, id.estimate.iter().map(|v| Some(*v)), 1e3),
        error_um: true_vals
            .as_ref()
            .map(|t| mm_map(&names, id.estimate.iter().zip(t).map(|(e, t)| Some(e - t)), 1e6)),
        std_uncertainty: mm_map(&names, std, 1e3),
        predicted_std: predicted.map(|p| mm_map(&names, p.std_least_squares.iter().map(|v| Some(*v)), 1e3)),
        cramer_rao_std: predicted.map(|p| mm_map(&names, p.std_cramer_rao.iter().map(|v| Some(*v)), 1e3)),
        converged: id.converged(),
        termination: serde_json::to_value(&id.termination).unwrap_or(Value::Null),
        identifiable: stats.is_some_and(|s| s.identifiable),
        not_identifiable: stats.map(|s| s.null_space_text()).unwrap_or_default(),
        iterations: id.iterations,
        residual_rms_mm2: id.residual_rms.map(|r| r * 1e6),
        residual_rms_history_mm2: id.history.iter().map(|r| r * 1e6).collect(),
        condition_number: stats.and_then(|s| s.condition_number),
        singular_values_mm: stats
            .map(|s| s.singular_values.iter().map(|v| v * 1e3).collect())
            .unwrap_or_default(),
        correlation: stats.and_then(|s| s.correlation.clone()).unwrap_or_default(),
        verification: verification.map(|v| VerificationJson {
            requested: v.requested,
            points: v.points,
            unreachable: v.unreachable,
            model_failures: v.model_failures,
            complete: v.complete(),
            max_error_um: v.max_error.filter(|_| v.complete()).map(|x| x * 1e6),
            rms_error_um: v.rms_error.filter(|_| v.complete()).map(|x| x * 1e6),
        }),
        statistics: summary.map(|s| {
            let params: Map<String, Value> = s
                .params
                .iter()
                .map(|p| {
                    (
                        p.name.clone(),
                        serde_json::json!({
                            "true_mm": p.truth * 1e3,
                            "mean_mm": p.mean.map(|v| v * 1e3),
                            "std_mm": p.std.map(|v| v * 1e3),
                            "mean_reported_std_mm": p.mean_reported_std.map(|v| v * 1e3),
                        }),
                    )
                })
                .collect();
            serde_json::json!({
                "repeats": s.repeats,
                "converged": s.converged,
                "verified": s.verified,
                "params": params,
                "verification_max_error_um_median": s.verification_max_median.map(|v| v * 1e6),
                "verification_max_error_um_max": s.verification_max_max.map(|v| v * 1e6),
                "verification_rms_error_um_mean": s.verification_rms_mean.map(|v| v * 1e6),
            })
        }),
    }
}

/// The results of an analytic run.
#[must_use]
pub fn results_json(result: &crate::run::RunResult) -> ResultsJson {
    let s: &Scenario = &result.scenario;
    let truth = s.true_model();
    ResultsJson {
        scenario: s.name.clone(),
        description: s.description.clone(),
        source: s.mode.name().into(),
        seed: s.seed,
        repeats: s.repeats,
        q_sigma_um: s.sigma_q * 1e6,
        cases: result
            .cases
            .iter()
            .enumerate()
            .map(|(i, c)| CaseJson {
                locations: locations_json(&c.locations),
                ..case_json(&CaseInput {
                    case: &c.case,
                    touches: c.touches.len(),
                    misses: &c.misses,
                    id: &c.identification,
                    truth: Some(&truth),
                    predicted: c.predicted.as_ref(),
                    verification: c.verification.as_ref(),
                    summary: result.summaries.as_ref().map(|v| &v[i]),
                })
            })
            .collect(),
        attribution: None,
        lab: super::lab::lab_json(result),
        qualification: None,
    }
}
