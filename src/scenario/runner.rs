//! Runs a scenario: per case, touches from a [`TouchSource`] (the paper's analytic
//! simulation, or the physics twin's probing cycle) → identification → verification;
//! Monte-Carlo repeats in parallel, deterministically.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Case, Scenario};
use crate::identify::{
    Identification, IdentifyObserver, NoiseModelCovariance, Problem, SolverSettings, Touch,
    predicted_covariance, solve,
};
use crate::plan::{PlannedPoint, sample_volume};
use crate::simulate::{Miss, Verification, rng_for, simulate_touches, verify};

/// What a source knows about one touch that a real machine would not: the truth behind the
/// reading. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TouchTruth {
    /// Index of the touch in the plan.
    pub index: usize,
    /// True probe-ball centre at the latch (m).
    pub tip: [f64; 3],
    /// Nut minus carriage along each screw at the latch (m): which flank each nut bears on
    /// (0 without backlash).
    pub flank: [f64; 3],
    /// Contact point on the artifact (m), when the source models the contact.
    pub contact: Option<[f64; 3]>,
    /// Stylus deflection at the trigger (m), when modelled.
    pub deflection: Option<f64>,
    /// Axial force of each carriage on its nut (N, positive outward), when modelled.
    pub screw_force: Option<[f64; 3]>,
    /// Simulated time of the trigger (s), when there is a clock.
    pub time: Option<f64>,
    /// Latched encoder counts from home, when there are encoders.
    pub counts: Option<[i64; 3]>,
}

impl TouchTruth {
    /// The truth of a touch exactly at its planned tip (m): no flank, nothing else modelled.
    #[must_use]
    pub fn planned(index: usize, tip: [f64; 3]) -> Self {
        Self {
            index,
            tip,
            flank: [0.0; 3],
            contact: None,
            deflection: None,
            screw_force: None,
            time: None,
            counts: None,
        }
    }
}

/// The touches a source made for one plan, in plan order, with the planned points it could
/// not touch and the truth behind each touch (same order as `touches`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Measured {
    /// The touches made.
    pub touches: Vec<Touch>,
    /// Planned points that gave no touch, with why.
    pub misses: Vec<Miss>,
    /// Per touch, the truth behind it.
    pub truth: Vec<TouchTruth>,
}

/// A source that cannot go on (a failure of the source itself, not a miss).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SourceError(pub String);

/// Where touches come from: the analytic simulation ([`AnalyticSource`]) or the physics twin.
/// Implementations must be deterministic: the same scenario, plan and repeat give the same
/// touches on every run and thread count.
pub trait TouchSource: Sync {
    /// Get ready to measure each of `plans` (a source that runs a machine may run them all now,
    /// in parallel); the default does nothing.
    fn prepare(&self, _scenario: &Scenario, _plans: &[Vec<PlannedPoint>]) -> Result<(), SourceError> {
        Ok(())
    }

    /// Measure the planned points of one case in Monte-Carlo repeat `repeat` (each repeat an
    /// independent random stream).
    fn measure(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        repeat: u64,
    ) -> Result<Measured, SourceError>;
}

/// The paper's simulation (§5): inverse kinematics of the true machine plus Gaussian encoder
/// noise ([`simulate_touches`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct AnalyticSource;

impl TouchSource for AnalyticSource {
    fn measure(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        repeat: u64,
    ) -> Result<Measured, SourceError> {
        let mut rng = rng_for(scenario.seed, repeat);
        let (touches, misses) = simulate_touches(
            &scenario.truth,
            &scenario.stroke,
            &scenario.limits,
            planned,
            scenario.sigma_q,
            &mut rng,
        );
        let missed: Vec<usize> = misses.iter().map(|m| m.index).collect();
        let truth = planned
            .iter()
            .enumerate()
            .filter(|(i, _)| !missed.contains(i))
            .map(|(index, p)| TouchTruth::planned(index, p.tip.into()))
            .collect();
        Ok(Measured {
            touches,
            misses,
            truth,
        })
    }
}

/// Random stream of the verification points (the repeats use streams 0, 1, 2, …).
pub const VERIFICATION_STREAM: u64 = u64::MAX;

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
    /// The truth behind each touch (same order as `touches`).
    pub truth: Vec<TouchTruth>,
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

/// Every case of one repeat. Cases that touch the same spheres share one measurement (the
/// plan depends only on the spheres), so a physics source runs once for all their unknown sets.
fn run_repeat(
    scenario: &Scenario,
    source: &dyn TouchSource,
    repeat: usize,
    verification_points: &[nalgebra::Vector3<f64>],
    keep_details: bool,
    observer: &mut dyn RunObserver,
) -> Result<Vec<CaseOutcome>, SourceError> {
    let mut measured: Vec<(&[usize], Measured)> = Vec::new();
    let mut out = Vec::with_capacity(scenario.cases.len());
    for (index, case) in scenario.cases.iter().enumerate() {
        observer.case_started(index, case, scenario);
        let planned = scenario.plan_for(case);
        let m = match measured.iter().find(|(k, _)| *k == case.spheres.as_slice()) {
            Some((_, m)) => m.clone(),
            None => {
                let m = source.measure(scenario, &planned, repeat as u64)?;
                measured.push((&case.spheres, m.clone()));
                m
            }
        };
        out.push(run_case(
            scenario,
            case,
            planned,
            m,
            verification_points,
            keep_details,
            observer,
            index,
        ));
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn run_case(
    scenario: &Scenario,
    case: &Case,
    planned: Vec<PlannedPoint>,
    measured: Measured,
    verification_points: &[nalgebra::Vector3<f64>],
    keep_details: bool,
    observer: &mut dyn RunObserver,
    index: usize,
) -> CaseOutcome {
    let Measured {
        touches,
        misses,
        truth,
    } = measured;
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
    // σ_q is the analytic simulation's noise; the twin's readings carry their own (encoder
    // counts, probe scatter), so no prediction from σ_q is made for them.
    let predicted = (keep_details && scenario.sigma_q > 0.0 && scenario.mode == super::Mode::Analytic)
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
        truth,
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
pub(crate) fn mean_std(v: &[f64]) -> (Option<f64>, Option<f64>) {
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
        verification_max_median: median_of_sorted(&vmax),
        verification_max_max: vmax.last().copied(),
        verification_rms_mean: mean_std(&vrms).0,
    }
}

/// The median of sorted values (the mean of the middle two for an even count); `None` for none.
fn median_of_sorted(v: &[f64]) -> Option<f64> {
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

/// Run every case of `scenario` on the paper's analytic simulation ([`run_with`] and
/// [`AnalyticSource`]).
pub fn run(scenario: &Scenario, observer: &mut dyn RunObserver) -> RunResult {
    run_with(scenario, &AnalyticSource, observer).expect("the analytic source does not fail")
}

/// Run every case of `scenario` with touches from `source`; the first repeat is observed and
/// kept in full, the others (in parallel, each with its own random stream, so the result does
/// not depend on the thread count) feed the per-case statistics.
pub fn run_with(
    scenario: &Scenario,
    source: &dyn TouchSource,
    observer: &mut dyn RunObserver,
) -> Result<RunResult, SourceError> {
    let mut plans: Vec<Vec<PlannedPoint>> = Vec::new();
    for c in &scenario.cases {
        let p = scenario.plan_for(c);
        if !plans.contains(&p) {
            plans.push(p);
        }
    }
    source.prepare(scenario, &plans)?;
    let mut vrng = rng_for(scenario.seed, VERIFICATION_STREAM);
    let points = sample_volume(&scenario.volume, scenario.verification_points, &mut vrng);
    let cases = run_repeat(scenario, source, 0, &points, true, observer)?;
    let summaries = if scenario.repeats > 1 {
        let others: Vec<Vec<CaseOutcome>> = (1..scenario.repeats)
            .into_par_iter()
            .map(|r| run_repeat(scenario, source, r, &points, false, &mut ()))
            .collect::<Result<_, _>>()?;
        Some(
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
                .collect(),
        )
    } else {
        None
    };
    Ok(RunResult {
        scenario: scenario.clone(),
        cases,
        summaries,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_an_even_count_is_the_mean_of_the_middle_two() {
        assert_eq!(super::median_of_sorted(&[]), None);
        assert_eq!(super::median_of_sorted(&[1.0, 2.0, 7.0]), Some(2.0));
        assert_eq!(super::median_of_sorted(&[1.0, 2.0, 4.0, 7.0]), Some(3.0));
    }
}
