//! One task of a sweep: one grid point, one Monte-Carlo repeat. Touches from the point's
//! source (one measurement per set of spheres, shared by every case and fit method on it),
//! then per case and method: identification, flank referee, uncertainty and verification.
//! Pure computation: the same point and repeat give the same record on any thread.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::identify::{
    Backlash, Identification, Problem, ReadingNoise, SolverSettings, Unknown, observability,
    predicted_covariance_for, solve,
};
use crate::kinematics::Params;
use crate::lab::{
    LAB_NOMINAL_MODEL, LabError, ModelFigures, add_length_figures, length_test_runs, model_figures,
    probing_test_plan, qualification_plan,
};
use crate::mechanics::{FlankCompensation, FlankPhysics, predict, true_bearing};
use crate::metrology::iso10360_2::LengthReadings;
use crate::plan::{Layout, PlannedPoint, reverse_approaches};
use crate::run::{Calibrated, LabReadings, length_readings, probe_offsets};
use crate::scenario::{Case, Scenario};
use crate::simulate::verify;
use crate::source::{Measured, Miss, SourceError, TouchSource, TouchTruth};

use super::SweepError;
use crate::scenario::Mode;
use crate::scenario::sweep::{GridPoint, Method, PlanKind, SweepSpec};

/// One fit (case × method) in one repeat. Lengths in µm or mm as the names say.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitRecord {
    /// Case name (the unknown set as written).
    pub case: String,
    /// Fit method: `none` (the case as written) or the flank model of the aware fit.
    pub method: Method,
    /// Touches measured.
    pub touches: usize,
    /// Touches left out because the flank model was not certain of them.
    pub dropped: usize,
    /// Share of the flanks (touch × axis) that the model predicted right, against the source's
    /// true flank (or, without backlash, the sign of its screw force); `None` for the paper's
    /// fit or when the source tells neither.
    pub flank_right_share: Option<f64>,
    /// Converged by a documented stopping rule.
    pub converged: bool,
    /// Why the solver stopped.
    pub termination: String,
    /// The unknowns, in order.
    pub unknowns: Vec<String>,
    /// Identified − true per unknown (µm).
    pub error_um: Vec<f64>,
    /// Cramér–Rao bound of each unknown (µm), when identifiable: for the scenario's encoder
    /// noise in analytic mode, for the probe's scatter along the normal and the encoders'
    /// quantisation in physics mode.
    pub crlb_um: Option<Vec<f64>>,
    /// Singular values of the Jacobian at the estimate (mm), largest first.
    pub singular_values_mm: Vec<f64>,
    /// σ_max/σ_min; `None` when rank-deficient.
    pub condition_number: Option<f64>,
    /// Observability index O1 (mm).
    pub o1_mm: Option<f64>,
    /// Observability index O3, σ_min (mm).
    pub o3_mm: Option<f64>,
    /// Observability index O4, σ_min²/σ_max (mm).
    pub o4_mm: Option<f64>,
    /// Largest verification error over the volume (µm), when converged.
    pub verification_max_um: Option<f64>,
    /// RMS verification error (µm), when converged.
    pub verification_rms_um: Option<f64>,
    /// With `[qualification]`: the effective stylus radius the fit used (mm), after the
    /// requalification rounds through this fit's models; `None` when the stylus was not
    /// qualified (the nominal ball).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_eff_mm: Option<f64>,
    /// With `[acceptance]`: ISO 10360-5 P_Form through this fit's model (µm), the probe
    /// qualified through it, when converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_form_um: Option<f64>,
    /// With `[acceptance]`: ISO 10360-5 P_Size through this fit's model (µm), when converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_size_um: Option<f64>,
    /// With `[acceptance] mpe_e_um`: ISO 10360-2 E0, the largest |E| of the gauges (measured
    /// bidirectionally where the stylus allows) through this fit's model (µm), when converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e0_um: Option<f64>,
    /// With `[acceptance] mpe_e_um`: the largest |E| of the ball bars (centre to centre)
    /// through this fit's model (µm), when converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_bar_e_um: Option<f64>,
}

/// The lab figures through the nominal model (before calibration), once per task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NominalLabRecord {
    /// The effective stylus radius qualified through the nominal model (mm).
    pub r_eff_mm: Option<f64>,
    /// ISO 10360-5 P_Form through the nominal model (µm).
    pub p_form_um: Option<f64>,
    /// ISO 10360-5 P_Size through the nominal model (µm).
    pub p_size_um: Option<f64>,
    /// ISO 10360-2 E0 through the nominal model (µm), with `mpe_e_um`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e0_um: Option<f64>,
    /// The largest ball-bar |E| through the nominal model (µm), with `mpe_e_um`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_bar_e_um: Option<f64>,
    /// Gauge measurements made of those the length test planned (`[made, planned]`), with
    /// `mpe_e_um`: the same readings feed every model's E0, so one count per task.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauges_measured: Option<[usize; 2]>,
}

/// Everything one task produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskRecord {
    /// Grid point index.
    pub point: usize,
    /// Grid point key ([`GridPoint::key`]).
    pub key: String,
    /// Monte-Carlo repeat.
    pub repeat: usize,
    /// One per case × method, in the order of the spec.
    pub fits: Vec<FitRecord>,
    /// With `[qualification]` or `[acceptance]`: the lab figures through the nominal model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_lab: Option<NominalLabRecord>,
    /// Wall time of the task (s): not deterministic, kept out of the compared outputs.
    pub wall_s: f64,
}

/// A grid point ready to run: its scenario, source, plans and what the flank models know.
pub struct PreparedPoint {
    /// The point.
    pub point: GridPoint,
    /// The scenario realised at the point.
    pub scenario: Scenario,
    /// The touch source.
    pub source: Box<dyn TouchSource>,
    /// What the load model knows: the URDF's declared masses and an assumed guide friction,
    /// the data-sheet trigger force in analytic mode only ([`crate::source::declared_physics`];
    /// the geometry it combines them with is the nominal one), never the twin's true values.
    pub predictor: FlankPhysics,
    /// True backlash width per screw (m).
    pub true_backlash: [f64; 3],
    /// Length of one encoder count per axis (m), from the machine's drives (0 where an axis
    /// has no drive element).
    pub count_length: [f64; 3],
    /// Per case of the spec: its planned points.
    pub plans: Vec<Vec<PlannedPoint>>,
    /// Verification points (m).
    pub verification: Vec<Vector3<f64>>,
}

/// The planned points of `case` for plan `kind` on `scenario` (nominal geometry for the
/// reversing approaches).
#[must_use]
pub fn plan_points(scenario: &Scenario, case: &Case, kind: PlanKind, spec: &SweepSpec) -> Vec<PlannedPoint> {
    let mut s = scenario.clone();
    let cap = match scenario.layout {
        Layout::Cap { max_polar } => max_polar,
        _ => 80f64.to_radians(),
    };
    s.layout = match kind {
        PlanKind::Cap | PlanKind::Bidirectional => Layout::Cap { max_polar: cap },
        PlanKind::Full | PlanKind::BidirectionalFull => Layout::Full,
        PlanKind::Iso10360 => Layout::Iso10360,
    };
    let twice = matches!(kind, PlanKind::Bidirectional | PlanKind::BidirectionalFull);
    if twice {
        // Half as many points, each touched twice: the same number of touches.
        s.points_total = s.points_total.map(|n| n.div_ceil(2));
        s.points_per_sphere = s.points_per_sphere.map(|n| n.div_ceil(2));
        if s.points_total.is_none() && s.points_per_sphere.is_none() {
            s.points_per_sphere = Some(13);
        }
    }
    let points = s.plan_for(case);
    if twice {
        reverse_approaches(&points, &scenario.nominal, spec.reverse_max_angle).points
    } else {
        points
    }
}

fn truth_of(p: &PreparedPoint, u: Unknown) -> f64 {
    match u {
        Unknown::Backlash(i) => p.true_backlash[i],
        _ => p.scenario.true_model().get(u),
    }
}

/// The noise the Cramér–Rao bound of a fit at `p` is computed for: in analytic mode the
/// scenario's `[noise]` (Gaussian on every carriage reading, what the analytic machine draws);
/// in physics mode, where `[noise]` does not act, the twin's: the probe's trigger scatter
/// along the contact normal (the point's repeatability) and the encoders' quantisation (one
/// count, uniform).
fn reading_noise(p: &PreparedPoint) -> ReadingNoise {
    match p.point.mode {
        Mode::Analytic => ReadingNoise::encoder(p.scenario.sigma_q),
        Mode::Physics => ReadingNoise {
            sigma_q: 0.0,
            count: p.count_length,
            sigma_normal: p.point.probe_repeatability,
        },
    }
}

/// An identification of one case with one method, and the touches it left out.
struct Solved {
    problem: Problem,
    id: Identification,
    dropped: usize,
    flank_right_share: Option<f64>,
}

/// Identify `case` with `method` on the measured touches `m` of plan `planned`, fitting with
/// the scenario `fs` (the point's, with the qualified probe as its [`Scenario::fit_probe`]).
#[allow(clippy::too_many_arguments)]
fn solve_fit(
    p: &PreparedPoint,
    spec: &SweepSpec,
    fs: &Scenario,
    case: &Case,
    method: Method,
    planned: &[PlannedPoint],
    m: &Measured,
) -> Result<Solved, SweepError> {
    let mut unknowns = case.unknowns.clone();
    let mut base = fs.nominal_model();
    base.probe_offsets = probe_offsets(fs, planned, &m.truth, m.touches.len());
    let mut touches = m.touches.clone();
    let mut dropped = 0;
    let mut flank_right_share = None;
    if let Method::Aware(model) = method {
        unknowns.extend((0..3).map(Unknown::Backlash));
        let (mut right, mut judged) = (0usize, 0usize);
        let mut kept = Vec::with_capacity(touches.len());
        let mut offsets = Vec::with_capacity(base.probe_offsets.len());
        let mut bearing = Vec::with_capacity(touches.len());
        for (k, (t, truth)) in m.touches.iter().zip(&m.truth).enumerate() {
            let pp = &planned[truth.index];
            let real = true_bearing(&truth.flank, truth.screw_force.as_ref());
            let pred = predict(
                model,
                &p.predictor,
                &p.scenario.nominal,
                &pp.contact(),
                &real,
                spec.load_margin,
            )
            .map_err(|error| {
                SweepError::Source(SourceError::FlankModel {
                    index: truth.index,
                    error,
                })
            })?;
            for (s, r) in pred.bearing.iter().zip(real) {
                if let Some(r) = r {
                    judged += 1;
                    right += usize::from(*s == r);
                }
            }
            if pred.certain {
                kept.push(*t);
                offsets.extend(base.probe_offsets.get(k));
                bearing.push(pred.bearing);
            } else {
                dropped += 1;
            }
        }
        if judged > 0 {
            flank_right_share = Some(right as f64 / judged as f64);
        }
        touches = kept;
        base.probe_offsets = offsets;
        base.backlash = Backlash {
            width: [0.0; 3],
            bearing,
        };
    }
    let problem = Problem {
        touches,
        unknowns,
        base,
    };
    let id = solve(&problem, &SolverSettings::default(), &mut ());
    Ok(Solved {
        problem,
        id,
        dropped,
        flank_right_share,
    })
}

/// µm of a length in m, when finite.
fn finite_um(x: f64) -> Option<f64> {
    Some(x * 1e6).filter(|v| v.is_finite())
}

/// The ISO 10360-2 figures of `f` (E0, the largest ball-bar |E| in µm, and the gauge
/// measurements made and planned), when its length test gave them.
fn length_cells(f: &ModelFigures) -> (Option<f64>, Option<f64>, Option<[usize; 2]>) {
    match f.lengths.as_ref().and_then(|l| l.as_ref().ok()) {
        None => (None, None, None),
        Some(l) => (
            finite_um(l.report.e0_max_m),
            l.ball_bar_e_max_m.and_then(finite_um),
            Some([l.report.results.len(), l.planned]),
        ),
    }
}

/// The lab figures through the nominal model, when the scenario has a lab day.
fn nominal_lab(
    p: &PreparedPoint,
    lab: &LabReadings,
    lengths: Option<&Result<LengthReadings, LabError>>,
) -> Option<NominalLabRecord> {
    if lab.qualification.is_none() && lab.probing.is_none() && lengths.is_none() {
        return None;
    }
    let mut f = model_figures(
        &p.scenario,
        LAB_NOMINAL_MODEL.into(),
        &p.scenario.nominal,
        lab.qualification_touches(),
        lab.probing_touches(),
    );
    if let Some(r) = lengths {
        add_length_figures(&p.scenario, &mut f, &p.scenario.nominal, r);
    }
    let test = f.probing.as_ref().and_then(|t| t.as_ref().ok());
    let (e0_um, ball_bar_e_um, gauges_measured) = length_cells(&f);
    Some(NominalLabRecord {
        r_eff_mm: f
            .probe
            .as_ref()
            .and_then(|q| q.as_ref().ok())
            .map(|q| q.effective_radius_m * 1e3)
            .filter(|v| v.is_finite()),
        p_form_um: test.and_then(|t| finite_um(t.form_m)),
        p_size_um: test.and_then(|t| finite_um(t.size_m)),
        e0_um,
        ball_bar_e_um,
        gauges_measured,
    })
}

/// A fit's record and what the length test needs of it.
struct FitOutcome {
    record: FitRecord,
    /// The identified model and its flank compensation, when converged.
    calibrated: Option<Calibrated>,
    /// Converged and identifiable: a model a lab would plan the length test's moves through.
    accepted: bool,
    /// The lab figures through the model (the probe qualified through it), when converged and
    /// the scenario has a probing or a length test; the length test's added by [`run_task`].
    figures: Option<ModelFigures>,
}

/// One fit of `case` with `method` on the measured touches `m` of plan `planned`: with the
/// stylus qualified through the nominal model and requalified through this fit's models
/// (`lab`; the nominal ball without `[qualification]`), then its ISO 10360-5 figures.
#[allow(clippy::too_many_arguments)]
fn fit(
    p: &PreparedPoint,
    spec: &SweepSpec,
    lab: &LabReadings,
    case: &Case,
    method: Method,
    planned: &[PlannedPoint],
    m: &Measured,
) -> Result<FitOutcome, SweepError> {
    // An aware fit compensates the readings after it with its widths only when it determines
    // them: where b_i and Δq_i are one combination (a carriage that never changes flank over
    // the plan) the pseudo-inverse's split is arbitrary, and its widths would corrupt every
    // reading and, through the requalification, the next fit.
    let calibrated = |id: &Identification| Calibrated {
        params: id.model.params,
        flanks: match method {
            Method::Aware(model) if id.statistics.as_ref().is_some_and(|s| s.identifiable) => {
                Some(FlankCompensation {
                    model,
                    physics: p.predictor.clone(),
                    geometry: id.model.params,
                    width: id.model.backlash.width,
                    margin: spec.load_margin,
                })
            }
            Method::Aware(_) | Method::Paper => None,
        },
    };
    let (fs, _) = lab.requalified(&p.scenario, |s| {
        let solved = solve_fit(p, spec, s, case, method, planned, m).ok()?;
        solved.id.converged().then(|| calibrated(&solved.id))
    });
    let Solved {
        problem,
        id,
        dropped,
        flank_right_share,
    } = solve_fit(p, spec, &fs, case, method, planned, m)?;
    let settings = SolverSettings::default();
    let converged = id.converged();
    let error_um = id
        .unknowns
        .iter()
        .zip(id.estimate.iter())
        .map(|(u, v)| (v - truth_of(p, *u)) * 1e6)
        .collect();
    let noise = reading_noise(p);
    let crlb_um = (noise != ReadingNoise::default())
        .then(|| predicted_covariance_for(&problem, &id.model, &noise, settings.rank_tolerance))
        .flatten()
        .map(|c| c.std_cramer_rao.iter().map(|s| s * 1e6).collect());
    let obs = id.jacobian.as_ref().and_then(observability);
    let verification = converged.then(|| verify(&p.scenario.truth, &id.model.params, &p.verification));
    // The probing test through this fit's model, the probe qualified through it (as the
    // runner's lab day: converged models only); the length test's figures are added once its
    // readings are made, after every fit ([`run_task`]).
    let cal = converged.then(|| calibrated(&id));
    let figures = cal
        .as_ref()
        .filter(|_| lab.probing.is_some() || length_test_runs(&p.scenario))
        .map(|c| c.figures(&p.scenario, case.name.clone(), lab));
    let test = figures
        .as_ref()
        .and_then(|f| f.probing.as_ref())
        .and_then(|t| t.as_ref().ok());
    let accepted = converged && id.statistics.as_ref().is_some_and(|s| s.identifiable);
    let termination = serde_json::to_value(&id.termination)
        .ok()
        .and_then(|v| v.get("reason").and_then(|r| r.as_str()).map(str::to_string))
        .unwrap_or_default();
    let record = FitRecord {
        case: case.name.clone(),
        method,
        touches: m.touches.len(),
        dropped,
        flank_right_share,
        converged,
        termination,
        unknowns: id.unknowns.iter().map(ToString::to_string).collect(),
        error_um,
        crlb_um,
        singular_values_mm: obs
            .as_ref()
            .map(|o| o.singular_values.iter().map(|s| s * 1e3).collect())
            .unwrap_or_default(),
        condition_number: obs.as_ref().and_then(|o| o.condition_number),
        o1_mm: obs.as_ref().map(|o| o.o1 * 1e3),
        o3_mm: obs.as_ref().map(|o| o.o3 * 1e3),
        o4_mm: obs.as_ref().map(|o| o.o4 * 1e3),
        verification_max_um: verification.as_ref().and_then(|v| v.max_error).map(|m| m * 1e6),
        verification_rms_um: verification.as_ref().and_then(|v| v.rms_error).map(|m| m * 1e6),
        r_eff_mm: fs
            .fit_probe
            .as_ref()
            .map(|q| q.effective_radius_m * 1e3)
            .filter(|v| v.is_finite()),
        p_form_um: test.and_then(|t| finite_um(t.form_m)),
        p_size_um: test.and_then(|t| finite_um(t.size_m)),
        e0_um: None,
        ball_bar_e_um: None,
    };
    Ok(FitOutcome {
        record,
        calibrated: cal,
        accepted,
        figures,
    })
}

/// The slot of the longest plan of `plans` that holds every point of `plans[slot]` (bit for
/// bit; `slot` itself when none is longer).
/// The touches the twin makes at a physics point for all its repeats (the repeats reuse each
/// plan's run, [`run_task`]): the points of each distinct plan its cases measure and of the
/// lab day's plans; 0 at an analytic point.
#[must_use]
pub fn twin_touches(p: &PreparedPoint) -> usize {
    if p.point.mode != Mode::Physics {
        return 0;
    }
    let mut runs: Vec<&Vec<PlannedPoint>> = Vec::new();
    for slot in 0..p.plans.len() {
        let whole = &p.plans[superset(&p.plans, slot)];
        if !runs.contains(&whole) {
            runs.push(whole);
        }
    }
    let lab = [qualification_plan(&p.scenario), probing_test_plan(&p.scenario)];
    runs.iter().map(|r| r.len()).sum::<usize>() + lab.iter().flatten().map(Vec::len).sum::<usize>()
}

fn superset(plans: &[Vec<PlannedPoint>], slot: usize) -> usize {
    let part = &plans[slot];
    plans
        .iter()
        .enumerate()
        .filter(|(_, w)| w.len() > part.len() && part.iter().all(|p| w.contains(p)))
        .max_by_key(|(k, w)| (w.len(), std::cmp::Reverse(*k)))
        .map_or(slot, |(k, _)| k)
}

/// The touches and misses of `m` (measured on plan `whole`) at the points of `part`, indexed
/// in `part`.
fn restrict(m: &Measured, whole: &[PlannedPoint], part: &[PlannedPoint]) -> Measured {
    let at = |i: usize| part.iter().position(|p| *p == whole[i]);
    let mut out = Measured::default();
    for (t, truth) in m.touches.iter().zip(&m.truth) {
        if let Some(k) = at(truth.index) {
            out.touches.push(*t);
            out.truth.push(TouchTruth { index: k, ..*truth });
        }
    }
    for miss in &m.misses {
        if let Some(k) = at(miss.index) {
            out.misses.push(Miss {
                index: k,
                ..miss.clone()
            });
        }
    }
    out.locations = m
        .locations
        .iter()
        .filter(|l| part.iter().any(|p| p.sphere == l.sphere))
        .cloned()
        .collect();
    out
}

/// Every fit of repeat `repeat` at `p` (case × method, in the spec's order) with the lab
/// readings `lab` of that repeat; with `first_accepted`, only up to the first fit a lab would
/// plan the length test through ([`FitOutcome::accepted`]).
fn fits_of(
    p: &PreparedPoint,
    spec: &SweepSpec,
    lab: &LabReadings,
    repeat: usize,
    first_accepted: bool,
) -> Result<Vec<FitOutcome>, SweepError> {
    let mut measured: Vec<(usize, Measured)> = Vec::new();
    let mut fits = Vec::new();
    for (slot, &ci) in spec.cases.iter().enumerate() {
        let case = &p.scenario.cases[ci];
        let planned = &p.plans[slot];
        // Cases on the same spheres have the same plan: one measurement serves them all. On
        // the physics twin a plan that is part of another case's (the same points on fewer
        // spheres) takes its touches from that plan's run: one program on the machine, every
        // unknown set fitted on its share of the touches.
        let whole = match p.point.mode {
            Mode::Physics => superset(&p.plans, slot),
            Mode::Analytic => slot,
        };
        let same = measured.iter().find(|(s, _)| p.plans[*s] == p.plans[whole]);
        let m = match same {
            Some((_, m)) => m.clone(),
            None => {
                let m = p
                    .source
                    .measure(&p.scenario, &p.plans[whole], repeat as u64)
                    .map_err(SweepError::Source)?;
                measured.push((whole, m.clone()));
                m
            }
        };
        let m = if whole == slot {
            m
        } else {
            restrict(&m, &p.plans[whole], planned)
        };
        for &method in &spec.methods {
            let f = fit(p, spec, lab, case, method, planned, &m)?;
            let done = first_accepted && f.accepted;
            fits.push(f);
            if done {
                return Ok(fits);
            }
        }
    }
    Ok(fits)
}

/// The model the twin's length test at `p` plans its moves through, the same in every repeat
/// (as `pcmm run`'s): repeat 0's first fit that converged and is identifiable, else the
/// nominal model. `fits` are repeat `repeat`'s (repeat 0's are fitted again otherwise: the
/// source's runs are cached, so that costs identifications only).
fn length_controller(
    p: &PreparedPoint,
    spec: &SweepSpec,
    repeat: usize,
    fits: &[FitOutcome],
) -> Result<Params, SweepError> {
    let first = |fits: &[FitOutcome]| {
        fits.iter()
            .find(|f| f.accepted)
            .and_then(|f| f.calibrated.as_ref())
            .map(|c| c.params)
    };
    let model = if repeat == 0 {
        first(fits)
    } else {
        let lab = LabReadings::measure(&p.scenario, p.source.as_ref(), 0).map_err(SweepError::Source)?;
        first(&fits_of(p, spec, &lab, 0, true)?)
    };
    Ok(model.unwrap_or(p.scenario.nominal))
}

/// Run repeat `repeat` of the prepared point.
pub fn run_task(p: &PreparedPoint, spec: &SweepSpec, repeat: usize) -> Result<TaskRecord, SweepError> {
    let t0 = std::time::Instant::now();
    // The lab day's readings, once for every fit of the task (the point's own source).
    let lab = LabReadings::measure(&p.scenario, p.source.as_ref(), repeat).map_err(SweepError::Source)?;
    let mut fits = fits_of(p, spec, &lab, repeat, false)?;
    // ISO 10360-2, once per task: the same readings through every converged fit's model.
    let controller = match (length_test_runs(&p.scenario), p.point.mode) {
        (true, Mode::Physics) => length_controller(p, spec, repeat, &fits)?,
        _ => p.scenario.nominal,
    };
    let lengths =
        length_readings(&p.scenario, p.source.as_ref(), &controller, repeat).map_err(SweepError::Source)?;
    if let Some(r) = &lengths {
        for f in &mut fits {
            if let (Some(cal), Some(figures)) = (&f.calibrated, &mut f.figures) {
                cal.add_lengths(&p.scenario, figures, r);
                let (e0, bar, _) = length_cells(figures);
                f.record.e0_um = e0;
                f.record.ball_bar_e_um = bar;
            }
        }
    }
    Ok(TaskRecord {
        point: p.point.index,
        key: p.point.key(),
        repeat,
        fits: fits.into_iter().map(|f| f.record).collect(),
        nominal_lab: nominal_lab(p, &lab, lengths.as_ref()),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
