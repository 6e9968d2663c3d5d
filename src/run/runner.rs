//! Runs a scenario: per case, touches from a [`TouchSource`] (the paper's analytic
//! simulation, or the physics twin's probing cycle) → identification → verification;
//! Monte-Carlo repeats in parallel, deterministically.

use rayon::prelude::*;

use super::lab_day::{LabReadings, probe_offsets};
use super::summary::{CaseSummary, summarize};
use crate::identify::{
    Identification, IdentifyObserver, NoiseModelCovariance, Problem, SolverSettings, Touch,
    predicted_covariance, solve,
};
use crate::lab::{LabOutcome, ModelSummary, model_figures};
use crate::plan::{PlannedPoint, sample_volume};
use crate::scenario::{Case, Mode, Scenario};
use crate::simulate::{VERIFICATION_STREAM, Verification, rng_for, verify};
use crate::source::{AnalyticSource, Measured, Miss, SourceError, TouchSource, TouchTruth};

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
    /// The lab day's figures (qualification, ISO 10360-5, ISO 10360-2) per model, after every
    /// case: `cases` hold the identified models the lab figures of a case are through.
    fn lab_day(&mut self, _lab: &LabOutcome, _cases: &[CaseOutcome], _scenario: &Scenario) {}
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
    /// The locations of the case's spheres before its plan (physics mode with `[cycle]
    /// locate`): reported, not identified from (the touches above are the plan's only).
    pub locations: Vec<crate::cycle::SphereLocation>,
    /// The identification.
    pub identification: Identification,
    /// Uncertainty predicted from the scenario's encoder noise, when identifiable.
    pub predicted: Option<NoiseModelCovariance>,
    /// Verification against the truth.
    pub verification: Option<Verification>,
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
    /// The lab day's figures of the first repeat (with `[qualification]` or `[acceptance]`).
    pub lab: Option<LabOutcome>,
    /// Per model, the lab figures over the repeats (when repeats > 1).
    pub lab_summary: Option<Vec<ModelSummary>>,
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

/// Every case of one repeat, between the lab day's qualification (whose effective radius the
/// identifications then use) and its probing test. Cases that touch the same spheres share one
/// measurement (the plan depends only on the spheres), so a physics source runs once for all
/// their unknown sets. A source that probes the length test's gauges plans their moves through
/// `length_controller`, else through this repeat's first calibrated model (repeat 0's is given
/// to the others: the twin's run is then made once and re-latched per repeat).
#[allow(clippy::too_many_arguments)]
fn run_repeat(
    scenario: &Scenario,
    source: &dyn TouchSource,
    repeat: usize,
    verification_points: &[nalgebra::Vector3<f64>],
    keep_details: bool,
    observer: &mut dyn RunObserver,
    length_controller: Option<&crate::kinematics::Params>,
) -> Result<(Vec<CaseOutcome>, Option<LabOutcome>), SourceError> {
    let mut lab = LabReadings::qualify(scenario, source, repeat)?;
    let lab_on = lab.qualification.is_some() || scenario.acceptance.is_some();
    let mut measured: Vec<(&[usize], Measured)> = Vec::new();
    let mut out = Vec::with_capacity(scenario.cases.len());
    let mut requalified = Vec::new();
    for (index, case) in scenario.cases.iter().enumerate() {
        let planned = scenario.plan_for(case);
        let m = match measured.iter().find(|(k, _)| *k == case.spheres.as_slice()) {
            Some((_, m)) => m.clone(),
            None => {
                let m = source.measure(scenario, &planned, repeat as u64)?;
                measured.push((&case.spheres, m.clone()));
                m
            }
        };
        // Requalify through the calibrated model and calibrate again, `requalify` times; the
        // last calibration is the case's (and the observed one).
        let (fit, radii) = lab.requalified(scenario, |fit| {
            let o = run_case(fit, case, planned.clone(), m.clone(), &[], false, &mut (), index);
            o.identification
                .converged()
                .then(|| super::lab_day::Calibrated::plain(o.identification.model.params))
        });
        requalified.push(radii);
        observer.case_started(index, case, &fit);
        out.push(run_case(
            &fit,
            case,
            planned,
            m,
            verification_points,
            keep_details,
            observer,
            index,
        ));
    }
    if !lab_on {
        return Ok((out, None));
    }
    lab.measure_probing(scenario, source, repeat)?;
    let q_touches = lab.qualification_touches();
    let p_touches = lab.probing_touches();
    // ISO 10360-2: a source that probes gauges (the twin) measures them with the moves planned
    // through the first calibrated model (the machine as a lab accepts it), else the nominal
    // one; the analytic machine's readings are drawn.
    let controller = length_controller
        .copied()
        .unwrap_or_else(|| length_controller_of(scenario, &out));
    let lengths = super::lab_day::length_readings(scenario, source, &controller, repeat)?;
    let figures = |name: String, params: &crate::kinematics::Params| {
        let mut f = model_figures(scenario, name, params, q_touches, p_touches);
        if let Some(r) = &lengths {
            crate::lab::add_length_figures(scenario, &mut f, params, r);
        }
        f
    };
    let mut models = vec![figures(crate::lab::LAB_NOMINAL_MODEL.into(), &scenario.nominal)];
    for c in out.iter().filter(|c| c.identification.converged()) {
        models.push(figures(c.case.name.clone(), &c.identification.model.params));
    }
    let lab = LabOutcome {
        requalified: scenario
            .cases
            .iter()
            .zip(requalified)
            .map(|(c, r)| (c.name.clone(), r))
            .collect(),
        qualification: lab.qualification.clone().filter(|_| keep_details),
        probing: lab.probing.clone().filter(|_| keep_details),
        models,
    };
    Ok((out, Some(lab)))
}

/// The model the length test's moves are planned through after `cases`: the first calibrated
/// one that converged and is identifiable (the machine a lab accepts), else the nominal one.
fn length_controller_of(scenario: &Scenario, cases: &[CaseOutcome]) -> crate::kinematics::Params {
    cases
        .iter()
        .find(|c| {
            c.identification.converged()
                && c.identification
                    .statistics
                    .as_ref()
                    .is_some_and(|s| s.identifiable)
        })
        .map_or(scenario.nominal, |c| c.identification.model.params)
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
        locations,
    } = measured;
    observer.touches(index, &planned, &touches, &misses);
    let mut base = scenario.nominal_model();
    base.probe_offsets = probe_offsets(scenario, &planned, &truth, touches.len());
    let problem = Problem {
        touches: touches.clone(),
        unknowns: case.unknowns.clone(),
        base,
    };
    let identification = match observer.identify_observer() {
        Some(o) => solve(&problem, &SolverSettings::default(), o),
        None => solve(&problem, &SolverSettings::default(), &mut ()),
    };
    // σ_q is the analytic simulation's noise; the twin's readings carry their own (encoder
    // counts, probe scatter), so no prediction from σ_q is made for them.
    let predicted = (keep_details && scenario.sigma_q > 0.0 && scenario.mode == Mode::Analytic)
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
        locations,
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
        outcome.locations = Vec::new();
        outcome.identification.residuals = None;
        outcome.identification.jacobian = None;
        outcome.identification.history = Vec::new();
    }
    outcome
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
    let plans = scenario.plans();
    source.prepare(scenario, &plans)?;
    let mut vrng = rng_for(scenario.seed, VERIFICATION_STREAM);
    let points = sample_volume(&scenario.volume, scenario.verification_points, &mut vrng);
    let (cases, lab) = run_repeat(scenario, source, 0, &points, true, observer, None)?;
    let controller = length_controller_of(scenario, &cases);
    if let Some(l) = &lab {
        observer.lab_day(l, &cases, scenario);
    }
    let mut lab_summary = None;
    let summaries = if scenario.repeats > 1 {
        let others: Vec<(Vec<CaseOutcome>, Option<LabOutcome>)> = (1..scenario.repeats)
            .into_par_iter()
            .map(|r| run_repeat(scenario, source, r, &points, false, &mut (), Some(&controller)))
            .collect::<Result<_, _>>()?;
        if let Some(l) = &lab {
            let all: Vec<&LabOutcome> = std::iter::once(l)
                .chain(others.iter().filter_map(|o| o.1.as_ref()))
                .collect();
            lab_summary = Some(crate::lab::summarize(&all));
        }
        Some(
            scenario
                .cases
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let runs: Vec<&CaseOutcome> = std::iter::once(&cases[i])
                        .chain(others.iter().map(|o| &o.0[i]))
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
        lab,
        lab_summary,
    })
}
