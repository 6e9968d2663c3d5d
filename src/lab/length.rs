//! ISO 10360-2 (adapted to the cylindrical verification volume, `metrology::iso10360_2`) on
//! the analytic machine: every planned gauge face and ball-bar point is read by the true
//! machine's inverse kinematics with the scenario's encoder noise, then measured through a
//! model with the probe qualified through it. On the twin the same plan is set up one gauge
//! (and one ball bar) at a time and probed by the cycle (`PhysicsSource::length_test`);
//! what the cycle refuses or misses is kept as a [`LengthMiss`].

use rand::Rng;
use rand_distr::StandardNormal;

use super::{LabError, probe_touches};
use crate::identify::Touch;
use crate::kinematics::{Params, inverse};
use crate::metrology::ProbeTouch;
pub use crate::metrology::iso10360_2::{LengthMiss, LengthReading, LengthReadings, misses_by_line};
use crate::metrology::iso10360_2::{
    LengthPlan, LengthPlanSettings, LengthRecord, LengthTestReport, Mpe, judge_lengths, measure_ball_bar,
    measure_gauge, plan_length_test,
};
use crate::metrology::qualification::QualifiedProbe;
use crate::metrology::sphere_fit::SphereFitSettings;
use crate::scenario::Scenario;

/// Diameter of the ball bar's balls planned beside each gauge (m).
pub const BALL_BAR_DIAMETER_M: f64 = 0.0254;
/// ... on the twin (m): its probe body (Ø 13.2 mm on a 6 mm stylus) meets a Ø 25.4 mm ball
/// past ~60° from the pole, and clears a Ø 10 mm ball at its equator (the lab spheres' size).
pub const TWIN_BALL_BAR_DIAMETER_M: f64 = 0.010;
/// The ball-bar points stay this far (rad) from the direction of the other ball, where the
/// bar meets the ball.
pub const BALL_BAR_STEM_CLEARANCE_RAD: f64 = 35.0 * std::f64::consts::PI / 180.0;

/// The length test's plan for `s`: 5 lengths on each of the 7 lines of its verification volume,
/// 3 repetitions, a ball bar beside each gauge ([`BALL_BAR_DIAMETER_M`], on the twin
/// [`TWIN_BALL_BAR_DIAMETER_M`]).
pub fn length_plan(s: &Scenario) -> Result<LengthPlan, LabError> {
    let bar = match s.mode {
        crate::scenario::Mode::Physics => TWIN_BALL_BAR_DIAMETER_M,
        _ => BALL_BAR_DIAMETER_M,
    };
    let settings = LengthPlanSettings {
        ball_radius_m: s.ball_radius,
        ball_bar_diameter_m: Some(bar),
        ..LengthPlanSettings::default()
    };
    plan_length_test(&s.volume, &settings).map_err(|e| LabError::LengthPlan(e.to_string()))
}

/// The readings of the planned touch `t` on the true machine `truth` with Gaussian encoder
/// noise σ; why not when the true machine cannot reach its ball centre.
fn read(truth: &Params, sigma: f64, t: &ProbeTouch, rng: &mut impl Rng) -> Result<Touch, String> {
    let qm = inverse(truth, &t.centre)
        .map_err(|e| format!("the true machine cannot reach its ball centre: {e}"))?;
    let mut noise = || -> f64 { sigma * rng.sample::<f64, _>(StandardNormal) };
    Ok(Touch {
        q: [qm[0] + noise(), qm[1] + noise(), qm[2] + noise()],
        sphere: 0,
        approach: Some(t.direction.into()),
    })
}

/// Read every planned touch of `plan` on the true machine of `s` (exact probe, Gaussian
/// encoder noise σ_q per axis from `rng`). A touch out of the true machine's reach is kept as a
/// miss of its line, as the twin's are ([`LengthMiss`]): a gauge without both faces, a ball-bar
/// point (a ball of fewer than [`crate::source::MIN_BALL_POINTS`] points: the ball bar).
pub fn read_lengths_analytic(
    s: &Scenario,
    plan: LengthPlan,
    rng: &mut impl Rng,
) -> Result<LengthReadings, LabError> {
    let r = s.ball_radius;
    let mut readings = Vec::with_capacity(plan.lengths.len());
    let mut misses = Vec::new();
    for (length, planned) in plan.lengths.iter().enumerate() {
        let mut reps = Vec::with_capacity(plan.repetitions);
        for repetition in 0..plan.repetitions {
            let miss = |what: &'static str, reason: String| LengthMiss {
                length,
                line: planned.line,
                repetition,
                what,
                reason,
            };
            let [a, b] = planned.gauge.planned_touches(r);
            let gauge = match (
                read(&s.truth, s.sigma_q, &a, rng),
                read(&s.truth, s.sigma_q, &b, rng),
            ) {
                (Ok(a), Ok(b)) => Some([a, b]),
                (Err(e), _) => {
                    misses.push(miss("gauge", format!("face A: {e}")));
                    None
                }
                (_, Err(e)) => {
                    misses.push(miss("gauge", format!("face B: {e}")));
                    None
                }
            };
            let mut bar = [Vec::new(), Vec::new()];
            if let Some(b) = &planned.ball_bar {
                let mut lacking = Vec::new();
                for (ball, touches) in b
                    .planned_touches(r, BALL_BAR_STEM_CLEARANCE_RAD)
                    .iter()
                    .enumerate()
                {
                    for t in touches {
                        match read(&s.truth, s.sigma_q, t, rng) {
                            Ok(t) => bar[ball].push(t),
                            Err(e) => lacking.push(format!("ball {}: {e}", ['A', 'B'][ball])),
                        }
                    }
                }
                let few = bar.iter().map(Vec::len).min().unwrap_or(0);
                if few < crate::source::MIN_BALL_POINTS {
                    let first = lacking.first().cloned().unwrap_or_default();
                    misses.push(miss(
                        "ball bar",
                        format!(
                            "{few} points on a ball, fewer than {} (first miss: {first})",
                            crate::source::MIN_BALL_POINTS
                        ),
                    ));
                    bar = [Vec::new(), Vec::new()];
                } else {
                    misses.extend(lacking.into_iter().map(|e| miss("ball-bar point", e)));
                }
            }
            if gauge.is_some() || !bar[0].is_empty() {
                reps.push(LengthReading {
                    repetition,
                    gauge,
                    bar,
                });
            }
        }
        readings.push(reps);
    }
    Ok(LengthReadings {
        plan,
        readings,
        misses,
    })
}

/// ISO 10360-2 figures through one model.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthFigures {
    /// The gauges' (bidirectional where the stylus allows) errors against the MPE.
    pub report: LengthTestReport,
    /// Largest |E| of the ball bars (centre to centre, which hides the probe's size) (m).
    pub ball_bar_e_max_m: Option<f64>,
    /// Ball-bar measurements made.
    pub ball_bars: usize,
    /// Gauge measurements planned (lengths × repetitions).
    pub planned: usize,
    /// The planned measurements without a reading, with why.
    pub misses: Vec<LengthMiss>,
    /// What the plan could not do as ISO 10360-2 asks, in words (the plan's notes).
    pub notes: Vec<String>,
    /// Each ball-bar measurement (centre to centre), in the gauges' order: E = measured −
    /// calibrated per line, length and repetition (the rerun plot of E against length).
    pub ball_bar_records: Vec<LengthRecord>,
}

impl LengthFigures {
    /// Whether every planned gauge measurement was made (a verdict otherwise judges only
    /// those that were).
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.report.results.len() == self.planned
    }
}

/// Measure every length of `readings` through `params` with `probe`, judged against `mpe`.
pub fn length_test_through(
    readings: &LengthReadings,
    probe: &QualifiedProbe,
    params: &Params,
    mpe: &Mpe,
) -> Result<LengthFigures, LabError> {
    let mut records = Vec::new();
    let mut bars: Vec<LengthRecord> = Vec::new();
    for (planned, reps) in readings.plan.lengths.iter().zip(&readings.readings) {
        for rd in reps {
            if let Some(gauge) = &rd.gauge {
                let t = probe_touches(params, gauge)?;
                let measured = measure_gauge(&planned.gauge, &t[0], &t[1], probe)
                    .map_err(|e| LabError::Length(e.to_string()))?;
                records.push(LengthRecord {
                    line: planned.line,
                    length_index: planned.length_index,
                    repetition: rd.repetition,
                    calibrated_length_m: planned.gauge.calibrated_length_m,
                    measured_length_m: measured,
                });
            }
            if let Some(bar) = planned
                .ball_bar
                .as_ref()
                .filter(|_| rd.bar.iter().all(|b| !b.is_empty()))
            {
                let a = probe_touches(params, &rd.bar[0])?;
                let b = probe_touches(params, &rd.bar[1])?;
                let l = measure_ball_bar(&a, &b, &SphereFitSettings::default())
                    .map_err(|e| LabError::Length(e.to_string()))?;
                bars.push(LengthRecord {
                    line: planned.line,
                    length_index: planned.length_index,
                    repetition: rd.repetition,
                    calibrated_length_m: bar.calibrated_length_m,
                    measured_length_m: l.length_m,
                });
            }
        }
    }
    if records.is_empty() && !readings.misses.is_empty() {
        let why: Vec<String> = misses_by_line(&readings.misses)
            .into_iter()
            .map(|(line, what, count, reason)| format!("{line}: {count} {what}(s): {reason}"))
            .collect();
        return Err(LabError::Length(format!(
            "no gauge was measured; {}",
            why.join("; ")
        )));
    }
    let report = judge_lengths(&records, mpe).map_err(|e| LabError::Length(e.to_string()))?;
    Ok(LengthFigures {
        report,
        ball_bar_e_max_m: bars
            .iter()
            .map(|b| (b.measured_length_m - b.calibrated_length_m).abs())
            .reduce(f64::max),
        ball_bars: bars.len(),
        ball_bar_records: bars,
        planned: readings.plan.lengths.len() * readings.plan.repetitions,
        misses: readings.misses.clone(),
        notes: readings.plan.notes.clone(),
    })
}
