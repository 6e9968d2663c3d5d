//! The lab day around a calibration, as a CMM lab runs it: the stylus is qualified on a
//! certified reference sphere before the calibration touches, and the machine is accepted by
//! the ISO 10360-5 probing test after it — each through a stated machine model (the nominal
//! one before calibration, a case's identified one after). Pure: plans in, touches in,
//! figures out; the runner measures.
//!
//! - [`qualification_plan`] / [`probing_test_plan`]: the points, on the true sphere (as every
//!   plan of a run; a physics source moves them to where the user believes the sphere is);
//! - [`probe_touches`]: the latched readings through a model → ball centres and directions;
//! - [`qualify_through`] / [`probing_test_through`]: the effective radius (and map) and
//!   P_Form / P_Size through that model;
//! - [`LabOutcome`] / [`summarize`]: one repeat's figures per model, and their statistics.

use nalgebra::Vector3;
use serde::Serialize;
use thiserror::Error;

use crate::identify::Touch;
use crate::kinematics::{KinematicsError, Params, forward};
use crate::mechanics::{FlankCompensation, true_bearing};
use crate::metrology::ProbeTouch;
use crate::metrology::iso10360_5::{ProbingTest, ProbingTestError, evaluate_iso10360_5};
use crate::metrology::qualification::{
    QualificationError, QualificationSettings, QualifiedProbe, ReferenceSphere, qualify,
};
use crate::metrology::sphere_fit::SphereFitSettings;
use crate::plan::PlannedPoint;
use crate::scenario::Scenario;
use crate::scenario::lab_sections::QualificationSpec;

pub mod length;

pub use crate::scenario::plans::{PROBING_TEST_TURN_DEG, probing_test_plan, qualification_plan};
pub use length::{
    LengthFigures, LengthMiss, LengthReading, LengthReadings, length_plan, length_test_through,
    misses_by_line,
};

pub use crate::scenario::LAB_NOMINAL_MODEL;

/// Whether a run of `scenario` measures the ISO 10360-2 length test: with `mpe_e_um` (on the
/// analytic machine, or on the twin's gauges and ball bars). The runner and the viewer's
/// default layout both ask this.
#[must_use]
pub fn length_test_runs(scenario: &Scenario) -> bool {
    scenario.acceptance.as_ref().is_some_and(|a| a.mpe_e.is_some())
}

/// Whether a run of `scenario` has a lab day (`[qualification]` or `[acceptance]`).
#[must_use]
pub fn has_lab_day(scenario: &Scenario) -> bool {
    scenario.qualification.is_some() || scenario.acceptance.is_some()
}

/// Why a lab step has no figure.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LabError {
    /// A touch's readings have no tip through the model.
    #[error("touch {index}: no tip through the model: {source}")]
    Kinematics {
        /// Index of the touch among those made.
        index: usize,
        /// Why.
        source: KinematicsError,
    },
    /// A touch without an approach direction.
    #[error("touch {index} has no approach direction")]
    NoDirection {
        /// Index of the touch among those made.
        index: usize,
    },
    /// A touch's flanks could not be predicted (its compensation by a backlash-aware
    /// calibration).
    #[error("touch {index}: no flank prediction: {source}")]
    Flank {
        /// Index of the touch among those made.
        index: usize,
        /// Why.
        source: KinematicsError,
    },
    /// The qualification fit failed.
    #[error("qualification: {0}")]
    Qualification(#[from] QualificationError),
    /// The probing test could not be evaluated.
    #[error("ISO 10360-5: {0}")]
    ProbingTest(#[from] ProbingTestError),
    /// The length test could not be planned in the verification volume.
    #[error("ISO 10360-2 plan: {0}")]
    LengthPlan(String),
    /// A length could not be measured or judged.
    #[error("ISO 10360-2: {0}")]
    Length(String),
}

/// The ball centres at the latched readings through `params`, with the approach directions.
pub fn probe_touches(params: &Params, touches: &[Touch]) -> Result<Vec<ProbeTouch>, LabError> {
    touches
        .iter()
        .enumerate()
        .map(|(index, t)| {
            let centre = forward(params, &t.q).map_err(|source| LabError::Kinematics { index, source })?;
            let d = t.approach.ok_or(LabError::NoDirection { index })?;
            Ok(ProbeTouch::new(centre, Vector3::from(d)))
        })
        .collect()
}

/// Qualify the stylus (nominal radius `nominal_radius`, m) from `touches` on the reference
/// sphere of `spec`, through the machine model `params`.
pub fn qualify_through(
    spec: &QualificationSpec,
    nominal_radius: f64,
    params: &Params,
    touches: &[Touch],
) -> Result<QualifiedProbe, LabError> {
    let points = probe_touches(params, touches)?;
    let settings = QualificationSettings {
        map: spec.map.clone(),
        ..QualificationSettings::default()
    };
    Ok(qualify(&points, &spec.reference, nominal_radius, &settings)?)
}

/// The ISO 10360-5 figures of `touches` on a sphere of certified diameter `diameter` (m),
/// through the machine model `params` and the probe as qualified through it.
pub fn probing_test_through(
    diameter: f64,
    probe: &QualifiedProbe,
    params: &Params,
    touches: &[Touch],
) -> Result<ProbingTest, LabError> {
    let points = probe_touches(params, touches)?;
    let sphere = ReferenceSphere {
        diameter_m: diameter,
        u_diameter_m: 0.0,
    };
    Ok(evaluate_iso10360_5(
        &points,
        &sphere,
        probe,
        &SphereFitSettings::default(),
    )?)
}

/// One machine model's lab figures in one repeat.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFigures {
    /// "nominal" (before calibration) or the case whose identified model this is.
    pub model: String,
    /// The stylus as qualified through this model (`None` without `[qualification]`: the
    /// nominal ball is used).
    pub probe: Option<Result<QualifiedProbe, LabError>>,
    /// The ISO 10360-5 test through this model (`None` without `[acceptance]`).
    pub probing: Option<Result<ProbingTest, LabError>>,
    /// The ISO 10360-2 length test through this model (`None` without `mpe_e_um`, or where
    /// the source measures no gauges).
    pub lengths: Option<Result<LengthFigures, LabError>>,
}

/// The lab figures of one repeat: the qualification's and the probing test's touches, and
/// per model what they give.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LabOutcome {
    /// The qualification's planned points and touches (repeat 0 only; empty otherwise).
    pub qualification: Option<LabTouches>,
    /// The probing test's planned points and touches (repeat 0 only; empty otherwise).
    pub probing: Option<LabTouches>,
    /// Per model, first the nominal one, then each case's that converged.
    pub models: Vec<ModelFigures>,
    /// Per case, the effective radius of each requalify-and-recalibrate round (m): the
    /// radius each round's calibration was followed by (empty without rounds).
    pub requalified: Vec<(String, Vec<f64>)>,
}

/// The planned points of a lab measurement and what the source made of them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LabTouches {
    /// Planned points.
    pub planned: Vec<PlannedPoint>,
    /// Touches made (plan order, misses left out).
    pub touches: Vec<Touch>,
    /// Planned points (indices) without a touch, with why.
    pub misses: Vec<(usize, String)>,
    /// What the source knew behind each touch (in the order of `touches`; empty when it gave
    /// none): the oracle of a flank compensation.
    pub truth: Vec<crate::source::TouchTruth>,
    /// The locations of the measurement's spheres before its points (physics mode with
    /// `[cycle] locate`; empty otherwise), as the source made them.
    pub locations: Vec<crate::cycle::SphereLocation>,
}

impl LabTouches {
    /// The touches with their readings compensated by `flanks` (each touch's flanks predicted
    /// from its readings and approach, [`FlankCompensation::compensate`]; the oracle's from
    /// the truth the source gave).
    pub fn compensated(&self, flanks: &FlankCompensation) -> Result<Vec<Touch>, LabError> {
        compensate_touches(&self.touches, &self.truth, flanks)
    }
}

/// `touches` with their readings compensated by `flanks`; `truth` (aligned with the touches, or
/// empty) serves the oracle.
pub fn compensate_touches(
    touches: &[Touch],
    truth: &[crate::source::TouchTruth],
    flanks: &FlankCompensation,
) -> Result<Vec<Touch>, LabError> {
    touches
        .iter()
        .enumerate()
        .map(|(index, t)| {
            let bearing = truth
                .get(index)
                .filter(|_| truth.len() == touches.len())
                .map_or([None; 3], |tr| true_bearing(&tr.flank, tr.screw_force.as_ref()));
            compensate_one(flanks, t, &bearing, index).map(|q| Touch { q, ..*t })
        })
        .collect()
}

/// The compensated readings of touch `t` (`index` names it in an error).
fn compensate_one(
    flanks: &FlankCompensation,
    t: &Touch,
    bearing: &[Option<f64>; 3],
    index: usize,
) -> Result<[f64; 3], LabError> {
    let approach = t.approach.ok_or(LabError::NoDirection { index })?;
    flanks
        .compensate(&t.q, &approach, bearing)
        .map_err(|source| LabError::Flank { index, source })
}

/// The length test's readings compensated by `flanks` (every gauge face and ball-bar point as
/// [`LabTouches::compensated`]'s; the plan and the misses as they are). An error names the
/// touch by its order in the readings.
pub fn compensate_lengths(
    readings: &LengthReadings,
    flanks: &FlankCompensation,
) -> Result<LengthReadings, LabError> {
    let mut index = 0;
    readings.map_q(|t, bearing| {
        let q = compensate_one(flanks, t, bearing, index);
        index += 1;
        q
    })
}

/// The figures of one model through its readings: the qualification (when `qual` has
/// touches) and the probing test (when `probing` has), the probe qualified through `params`.
#[must_use]
pub fn model_figures(
    scenario: &Scenario,
    model: String,
    params: &Params,
    qual: Option<&[Touch]>,
    probing: Option<&[Touch]>,
) -> ModelFigures {
    let probe = match (scenario.qualification.as_ref(), qual) {
        (Some(spec), Some(t)) => Some(qualify_through(spec, scenario.ball_radius, params, t)),
        _ => None,
    };
    let mut figures = ModelFigures {
        model,
        probe,
        probing: None,
        lengths: None,
    };
    if let (Some(a), Some(t)) = (scenario.acceptance.as_ref(), probing) {
        figures.probing = Some(match &figures.probe {
            Some(Err(e)) => Err(e.clone()),
            Some(Ok(p)) => probing_test_through(a.probing_diameter, p, params, t),
            None => probing_test_through(
                a.probing_diameter,
                &QualifiedProbe::nominal(scenario.ball_radius),
                params,
                t,
            ),
        });
    }
    figures
}

/// Add the ISO 10360-2 figures of `readings` through `params` to `figures` (the probe qualified
/// through the same model, or the nominal ball without a qualification).
pub fn add_length_figures(
    scenario: &Scenario,
    figures: &mut ModelFigures,
    params: &Params,
    readings: &Result<LengthReadings, LabError>,
) {
    let Some(mpe) = scenario.acceptance.as_ref().and_then(|a| a.mpe_e) else {
        return;
    };
    figures.lengths = Some(match (readings, &figures.probe) {
        (Err(e), _) | (_, Some(Err(e))) => Err(e.clone()),
        (Ok(r), Some(Ok(p))) => length_test_through(r, p, params, &mpe),
        (Ok(r), None) => length_test_through(r, &QualifiedProbe::nominal(scenario.ball_radius), params, &mpe),
    });
}

/// Mean, sample standard deviation and maximum of values (none of none; std of ≥ 2).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Spread {
    /// Values counted.
    pub count: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation.
    pub std: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

impl Spread {
    /// The spread of `v`.
    #[must_use]
    pub fn of(v: &[f64]) -> Self {
        let n = v.len();
        if n == 0 {
            return Self::default();
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let std =
            (n > 1).then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
        Self {
            count: n,
            mean: Some(mean),
            std,
            max: v.iter().copied().reduce(f64::max),
        }
    }
}

/// One model's lab figures over the repeats.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSummary {
    /// The model (as [`ModelFigures::model`]).
    pub model: String,
    /// Repeats that have this model.
    pub repeats: usize,
    /// Effective stylus radius (m), over the qualifications that succeeded.
    pub effective_radius: Spread,
    /// P_Form (m).
    pub form: Spread,
    /// Signed size error, fitted − certified diameter (m).
    pub size_error: Spread,
    /// P_Size = |size error| (m).
    pub size: Spread,
    /// ISO 10360-2 E0, the largest |E| of the gauges (m).
    pub e0: Spread,
    /// The largest |E| of the ball bars (m).
    pub ball_bar: Spread,
}

/// Per model (by name, in the order of the first repeat), the figures over `repeats`.
#[must_use]
pub fn summarize(repeats: &[&LabOutcome]) -> Vec<ModelSummary> {
    let Some(first) = repeats.first() else {
        return Vec::new();
    };
    first
        .models
        .iter()
        .map(|m| {
            let rows: Vec<&ModelFigures> = repeats
                .iter()
                .filter_map(|r| r.models.iter().find(|x| x.model == m.model))
                .collect();
            let radius: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.probe.as_ref()?.as_ref().ok())
                .map(|p| p.effective_radius_m)
                .collect();
            let tests: Vec<&ProbingTest> = rows
                .iter()
                .filter_map(|r| r.probing.as_ref()?.as_ref().ok())
                .collect();
            let form: Vec<f64> = tests.iter().map(|t| t.form_m).collect();
            let size_error: Vec<f64> = tests.iter().map(|t| t.size_error_m).collect();
            let size: Vec<f64> = tests.iter().map(|t| t.size_m).collect();
            let lengths: Vec<&LengthFigures> = rows
                .iter()
                .filter_map(|r| r.lengths.as_ref()?.as_ref().ok())
                .collect();
            let e0: Vec<f64> = lengths.iter().map(|l| l.report.e0_max_m).collect();
            let bar: Vec<f64> = lengths.iter().filter_map(|l| l.ball_bar_e_max_m).collect();
            ModelSummary {
                e0: Spread::of(&e0),
                ball_bar: Spread::of(&bar),
                model: m.model.clone(),
                repeats: rows.len(),
                effective_radius: Spread::of(&radius),
                form: Spread::of(&form),
                size_error: Spread::of(&size_error),
                size: Spread::of(&size),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
