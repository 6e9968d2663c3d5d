//! ISO 10360-2 (adapted to the cylindrical verification volume, `metrology::iso10360_2`) on
//! the analytic machine: every planned gauge face and ball-bar point is read by the true
//! machine's inverse kinematics with the scenario's encoder noise, then measured through a
//! model with the probe qualified through it. The twin's cycle probes spheres only, so the
//! physics source has no gauge faces yet: physics runs report the test as not run.

use rand::Rng;
use rand_distr::StandardNormal;

use super::{LabError, probe_touches};
use crate::identify::Touch;
use crate::kinematics::{Params, inverse};
use crate::metrology::ProbeTouch;
use crate::metrology::iso10360_2::{
    LengthPlan, LengthPlanSettings, LengthRecord, LengthTestReport, Mpe, judge_lengths, measure_ball_bar,
    measure_gauge, plan_length_test,
};
use crate::metrology::qualification::QualifiedProbe;
use crate::metrology::sphere_fit::SphereFitSettings;
use crate::scenario::Scenario;

/// Diameter of the ball bar's balls planned beside each gauge (m).
pub const BALL_BAR_DIAMETER_M: f64 = 0.0254;
/// The ball-bar points stay this far (rad) from the direction of the other ball, where the
/// bar meets the ball.
pub const BALL_BAR_STEM_CLEARANCE_RAD: f64 = 35.0 * std::f64::consts::PI / 180.0;

/// The readings of one repetition of one planned length.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthReading {
    /// Face A and face B of the gauge.
    pub gauge: [Touch; 2],
    /// The ball bar's ball A and ball B points.
    pub bar: [Vec<Touch>; 2],
}

/// The length test's plan and readings (per planned length, per repetition).
#[derive(Debug, Clone, PartialEq)]
pub struct LengthReadings {
    /// The plan.
    pub plan: LengthPlan,
    /// `readings[length][repetition]`.
    pub readings: Vec<Vec<LengthReading>>,
}

/// The length test's plan for `s`: 5 lengths on each of the 7 lines of its verification volume,
/// 3 repetitions, a ball bar beside each gauge.
pub fn length_plan(s: &Scenario) -> Result<LengthPlan, LabError> {
    let settings = LengthPlanSettings {
        ball_radius_m: s.ball_radius,
        ball_bar_diameter_m: Some(BALL_BAR_DIAMETER_M),
        ..LengthPlanSettings::default()
    };
    plan_length_test(&s.volume, &settings).map_err(|e| LabError::LengthPlan(e.to_string()))
}

fn read(truth: &Params, sigma: f64, t: &ProbeTouch, rng: &mut impl Rng) -> Result<Touch, LabError> {
    let qm = inverse(truth, &t.centre).map_err(|source| LabError::Kinematics { index: 0, source })?;
    let mut noise = || -> f64 { sigma * rng.sample::<f64, _>(StandardNormal) };
    Ok(Touch {
        q: [qm[0] + noise(), qm[1] + noise(), qm[2] + noise()],
        sphere: 0,
        approach: Some(t.direction.into()),
    })
}

/// Read every planned touch of `plan` on the true machine of `s` (exact probe, Gaussian
/// encoder noise σ_q per axis from `rng`).
pub fn read_lengths_analytic(
    s: &Scenario,
    plan: LengthPlan,
    rng: &mut impl Rng,
) -> Result<LengthReadings, LabError> {
    let r = s.ball_radius;
    let mut readings = Vec::with_capacity(plan.lengths.len());
    for planned in &plan.lengths {
        let mut reps = Vec::with_capacity(plan.repetitions);
        for _ in 0..plan.repetitions {
            let [a, b] = planned.gauge.planned_touches(r);
            let gauge = [
                read(&s.truth, s.sigma_q, &a, rng)?,
                read(&s.truth, s.sigma_q, &b, rng)?,
            ];
            let bar = match &planned.ball_bar {
                Some(bar) => {
                    let [ta, tb] = bar.planned_touches(r, BALL_BAR_STEM_CLEARANCE_RAD);
                    let mut one = |v: &[ProbeTouch]| -> Result<Vec<Touch>, LabError> {
                        v.iter().map(|t| read(&s.truth, s.sigma_q, t, rng)).collect()
                    };
                    [one(&ta)?, one(&tb)?]
                }
                None => [Vec::new(), Vec::new()],
            };
            reps.push(LengthReading { gauge, bar });
        }
        readings.push(reps);
    }
    Ok(LengthReadings { plan, readings })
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
    /// Each ball-bar measurement (centre to centre), in the gauges' order: E = measured −
    /// calibrated per line, length and repetition (the rerun plot of E against length).
    pub ball_bar_records: Vec<LengthRecord>,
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
        for (repetition, rd) in reps.iter().enumerate() {
            let t = probe_touches(params, &rd.gauge)?;
            let measured = measure_gauge(&planned.gauge, &t[0], &t[1], probe)
                .map_err(|e| LabError::Length(e.to_string()))?;
            records.push(LengthRecord {
                line: planned.line,
                length_index: planned.length_index,
                repetition,
                calibrated_length_m: planned.gauge.calibrated_length_m,
                measured_length_m: measured,
            });
            if let Some(bar) = &planned.ball_bar {
                let a = probe_touches(params, &rd.bar[0])?;
                let b = probe_touches(params, &rd.bar[1])?;
                let l = measure_ball_bar(&a, &b, &SphereFitSettings::default())
                    .map_err(|e| LabError::Length(e.to_string()))?;
                bars.push(LengthRecord {
                    line: planned.line,
                    length_index: planned.length_index,
                    repetition,
                    calibrated_length_m: bar.calibrated_length_m,
                    measured_length_m: l.length_m,
                });
            }
        }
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
    })
}
