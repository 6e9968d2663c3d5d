//! ISO 10360-2 (adapted to the cylindrical verification volume, `metrology::iso10360_2`):
//! the plan, and every reading measured through a model with the probe qualified through it.
//! The readings come from the source (`TouchSource::measure_lengths`): on the analytic
//! machines every planned gauge face and ball-bar point is a planned point of the source
//! (`source::measure_length_points`: the true machine's inverse kinematics, the encoder noise
//! and, with backlash, the flanks); on the twin the plan is set up one gauge (and one ball bar)
//! at a time and probed by the cycle (`PhysicsSource::length_test`). What a source refuses or
//! misses is kept as a [`LengthMiss`].

use super::{LabError, probe_touches};
use crate::kinematics::Params;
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
