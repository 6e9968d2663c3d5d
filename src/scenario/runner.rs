//! Runs a scenario on the paper's analytic simulation: per case, simulated touches →
//! identification → verification; Monte-Carlo repeats in parallel, deterministically.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Case, Scenario};
use crate::identify::{
    Identification, IdentifyObserver, NoiseModelCovariance, Problem, SolverSettings, Touch,
    predicted_covariance, solve,
};
use crate::plan::PlannedPoint;
use crate::simulate::{Miss, Verification, rng_for, sample_volume, simulate_touches, verify};

/// Random stream of the verification points (the repeats use streams 0, 1, 2, …).
pub(crate) const VERIFICATION_STREAM: u64 = u64::MAX;

/// Observer of a scenario run; `()` observes nothing. Only the first repeat is observed.
pub trait RunObserver {
    /// A case starts.
    fn case_started(&mut self, _index: usize, _case: &Case, _scenario: &Scenario) {}
    /// The touches of a case were simulated.
    fn touches(&mut self, _index: usize, _planned: &[PlannedPoint], _touches: &[Touch], _misses: &[Miss]) {}
    /// The observer of the case's identification, if any.
    fn identify_observer(&mut self) -> Option<&mut dyn IdentifyObserver> {
        None
    }
    /// A case ended.
    fn case_finished(&mut self, _index: usize, _outcome: &CaseOutcome, _scenario: &Scenario) {}
}

impl RunObserver for () {}

/// Everything about one case in one repeat.
#[derive(Debug, Clone)]
pub struct CaseOutcome {
    /// The case.
    pub case: Case,
    /// The planned points.
    pub planned: Vec<PlannedPoint>,
    /// The touches made.
    pub touches: Vec<Touch>,
    /// Planned points that could not be touched.
    pub misses: Vec<Miss>,
    /// The identification.
    pub identification: Identification,
    /// Uncertainty predicted from the scenario's encoder noise, when identifiable.
    pub predicted: Option<NoiseModelCovariance>,
    /// Verification against the truth.
    pub verification: Option<Verification>,
}

/// Mean and spread of one identified parameter over the repeats (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamSummary {
    /// Unknown name.
    pub name: String,
    /// True value (m).
    pub truth: f64,
    /// Mean estimate over the converged repeats (m); `None` when none converged.
    pub mean: Option<f64>,
    /// Sample standard deviation of the estimates (m); `None` with fewer than two.
    pub std: Option<f64>,
    /// Mean of the reported standard uncertainties (m); `None` when none was reported.
    pub mean_reported_std: Option<f64>,
}

/// Statistics of a case over the Monte-Carlo repeats (converged repeats only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    /// Repeats run.
    pub repeats: usize,
    /// Repeats that converged.
    pub converged: usize,
    /// Per unknown.
    pub params: Vec<ParamSummary>,
    /// Repeats whose verification was complete (every reachable point evaluated): the
    /// verification figures below are over these; the others are counted, not averaged in.
    pub verified: usize,
    /// Median over the verified repeats of the verification maximum error (m); `None` when
    /// no repeat was verified.
    pub verification_max_median: Option<f64>,
    /// Largest verification maximum error over the verified repeats (m).
    pub verification_max_max: Option<f64>,
    /// Mean over the verified repeats of the verification RMS error (m).
    pub verification_rms_mean: Option<f64>,
}

/// The result of a scenario run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Every case of the first repeat, in full.
    pub cases: Vec<CaseOutcome>,
    /// Per case, statistics over the repeats (when repeats > 1).
    pub summaries: Option<Vec<CaseSummary>>,
}

/// Identify the unknowns of `case` from `touches`, starting from (and holding the known
/// parameters at) the scenario's nominal model.
pub fn identify_case(
    scenario: &Scenario,
    case: &Case,
    touches: Vec<Touch>,
    observer: &mut dyn IdentifyObserver,
) -> Identification {
    let problem = Problem {
        touches,
        unknowns: case.unknowns.clone(),
        base: scenario.nominal_model(),
    };
    solve(&problem, &SolverSettings::default(), observer)
}

fn run_case(
    scenario: &Scenario,
    case: &Case,
    repeat: usize,
    verification_points: &[nalgebra::Vector3<f64>],
    keep_details: bool,
    observer: &mut dyn RunObserver,
    index: usize,
) -> CaseOutcome {
    observer.case_started(index, case, scenario);
    let planned = scenario.plan_for(case);
    let mut rng = rng_for(scenario.seed, repeat as u64);
    let (touches, misses) = simulate_touches(
        &scenario.truth,
        &scenario.stroke,
        &scenario.limits,
        &planned,
        scenario.sigma_q,
        &mut rng,
    );
    observer.touches(index, &planned, &touches, &misses);
    let problem = Problem {
        touches: touches.clone(),
        unknowns: case.unknowns.clone(),
        base: scenario.nominal_model(),
    };
    let identification = match observer.identify_observer() {
        Some(o) => solve(&problem, &SolverSettings::default(), o),
        None => solve(&problem, &SolverSettings::default(), &mut ()),
    };
    let predicted = (keep_details && scenario.sigma_q > 0.0)
        .then(|| {
            predicted_covariance(
                &problem,
                &identification.model,
                scenario.sigma_q,
                SolverSettings::default().rank_tolerance,
            )
        })
        .flatten();
    let verification = identification.converged().then(|| {
        let mut v = verify(&scenario.truth, &identification.model.params, verification_points);
        if !keep_details {
            v.errors = Vec::new();
        }
        v
    });
    let mut outcome = CaseOutcome {
        case: case.clone(),
        planned,
        touches,
        misses,
        identification,
        predicted,
        verification,
    };
    observer.case_finished(index, &outcome, scenario);
    if !keep_details {
        // A repeat only feeds the statistics: keep its memory to the estimate (repeats × touches
        // would otherwise hold every plan, touch, residual and Jacobian of the run).
        outcome.planned = Vec::new();
        outcome.touches = Vec::new();
        outcome.misses = Vec::new();
        outcome.identification.residuals = None;
        outcome.identification.jacobian = None;
        outcome.identification.history = Vec::new();
    }
    outcome
}

/// Mean (none of no values) and sample standard deviation (none of fewer than two).
fn mean_std(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = (v.len() > 1).then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (Some(mean), std)
}

fn summarize(scenario: &Scenario, case: &Case, runs: &[&CaseOutcome]) -> CaseSummary {
    let ok: Vec<&&CaseOutcome> = runs.iter().filter(|o| o.identification.converged()).collect();
    let truth = scenario.true_model();
    let params = case
        .unknowns
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let est: Vec<f64> = ok.iter().map(|o| o.identification.estimate[i]).collect();
            let rep: Vec<f64> = ok
                .iter()
                .filter_map(|o| {
                    o.identification
                        .statistics
                        .as_ref()?
                        .std_uncertainty
                        .as_ref()
                        .map(|s| s[i])
                })
                .collect();
            let (mean, std) = mean_std(&est);
            ParamSummary {
                name: u.to_string(),
                truth: truth.get(*u),
                mean,
                std,
                mean_reported_std: mean_std(&rep).0,
            }
        })
        .collect();
    // Only complete verifications: a maximum over the points where the model happened to work
    // would understate the error.
    let verified: Vec<(f64, f64)> = ok
        .iter()
        .filter_map(|o| o.verification.as_ref())
        .filter(|v| v.complete())
        .filter_map(|v| Some((v.max_error?, v.rms_error?)))
        .collect();
    let mut vmax: Vec<f64> = verified.iter().map(|v| v.0).collect();
    vmax.sort_by(f64::total_cmp);
    let vrms: Vec<f64> = verified.iter().map(|v| v.1).collect();
    CaseSummary {
        repeats: runs.len(),
        converged: ok.len(),
        params,
        verified: verified.len(),
        verification_max_median: vmax.get(vmax.len() / 2).copied(),
        verification_max_max: vmax.last().copied(),
        verification_rms_mean: mean_std(&vrms).0,
    }
}

/// Run every case of `scenario`; the first repeat is observed and kept in full, the others
/// (in parallel, each with its own random stream, so the result does not depend on the thread
/// count) feed the per-case statistics.
pub fn run(scenario: &Scenario, observer: &mut dyn RunObserver) -> RunResult {
    let mut vrng = rng_for(scenario.seed, VERIFICATION_STREAM);
    let points = sample_volume(&scenario.volume, scenario.verification_points, &mut vrng);
    let cases: Vec<CaseOutcome> = scenario
        .cases
        .iter()
        .enumerate()
        .map(|(i, c)| run_case(scenario, c, 0, &points, true, observer, i))
        .collect();
    let summaries = (scenario.repeats > 1).then(|| {
        let others: Vec<Vec<CaseOutcome>> = (1..scenario.repeats)
            .into_par_iter()
            .map(|r| {
                scenario
                    .cases
                    .iter()
                    .enumerate()
                    .map(|(i, c)| run_case(scenario, c, r, &points, false, &mut (), i))
                    .collect()
            })
            .collect();
        scenario
            .cases
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let runs: Vec<&CaseOutcome> = std::iter::once(&cases[i])
                    .chain(others.iter().map(|o| &o[i]))
                    .collect();
                summarize(scenario, c, &runs)
            })
            .collect()
    });
    RunResult {
        scenario: scenario.clone(),
        cases,
        summaries,
    }
}
