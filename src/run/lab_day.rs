//! The lab day's steps around a case's identification, shared by the runner
//! (`pcmm run`) and the sweep (`pcmm sweep`): the lab measurements of one repeat, the stylus
//! qualified through the nominal model, the requalify-and-identify-again rounds, and the
//! qualified probe's map along each touch's planned contact normal.

use crate::identify::Touch;
use crate::kinematics::Params;
use crate::lab::LabError;
use crate::lab::{
    LAB_NOMINAL_MODEL, LabTouches, ModelFigures, add_length_figures, compensate_lengths, model_figures,
    probing_test_plan, qualification_plan,
};
use crate::mechanics::FlankCompensation;
use crate::metrology::iso10360_2::LengthReadings;
use crate::metrology::qualification::QualifiedProbe;
use crate::plan::PlannedPoint;
use crate::scenario::Scenario;
use crate::source::{SourceError, TouchSource, TouchTruth};

/// A lab measurement of `planned` in `repeat`.
fn lab_measure(
    scenario: &Scenario,
    source: &dyn TouchSource,
    planned: Vec<PlannedPoint>,
    repeat: usize,
) -> Result<LabTouches, SourceError> {
    let m = source.measure(scenario, &planned, repeat as u64)?;
    Ok(LabTouches {
        planned,
        truth: m.truth,
        touches: m.touches,
        misses: m
            .misses
            .into_iter()
            .map(|x| (x.index, x.reason.to_string()))
            .collect(),
        locations: m.locations,
    })
}

/// The ISO 10360-2 readings of repeat `repeat`, with `[acceptance] mpe_e_um` (`None`
/// without), from `source` ([`TouchSource::measure_lengths`]): the twin probes gauges with its
/// moves planned through `controller`, the analytic machines read them as planned points. The
/// outer error is the source failing; the inner one a plan that cannot be made (kept for the
/// report, as every model's figures carry it).
pub fn length_readings(
    scenario: &Scenario,
    source: &dyn TouchSource,
    controller: &Params,
    repeat: usize,
) -> Result<Option<Result<LengthReadings, LabError>>, SourceError> {
    if !crate::lab::length_test_runs(scenario) {
        return Ok(None);
    }
    Ok(Some(match crate::lab::length_plan(scenario) {
        Ok(plan) => Ok(source.measure_lengths(scenario, &plan, controller, repeat as u64)?),
        Err(e) => Err(e),
    }))
}

/// The lab day's readings of one repeat and the stylus qualified through the nominal model.
#[derive(Debug, Clone, Default)]
pub struct LabReadings {
    /// The qualification's readings on the reference sphere (with `[qualification]`).
    pub qualification: Option<LabTouches>,
    /// The ISO 10360-5 test's readings on its sphere (with `[acceptance]`).
    pub probing: Option<LabTouches>,
    /// The probe qualified through the nominal model, when the qualification fit succeeded
    /// (the identifications then use its effective radius; else the nominal ball).
    pub qualified: Option<QualifiedProbe>,
}

impl LabReadings {
    /// Measure the scenario's lab plans (those it has) with `source` in `repeat` and qualify
    /// the stylus through the nominal model: [`LabReadings::qualify`], then
    /// [`LabReadings::measure_probing`].
    pub fn measure(
        scenario: &Scenario,
        source: &dyn TouchSource,
        repeat: usize,
    ) -> Result<Self, SourceError> {
        let mut lab = Self::qualify(scenario, source, repeat)?;
        lab.measure_probing(scenario, source, repeat)?;
        Ok(lab)
    }

    /// Measure the qualification (with `[qualification]`) in `repeat` and qualify the stylus
    /// through the nominal model (before calibration the only model there is); no probing test
    /// yet.
    pub fn qualify(
        scenario: &Scenario,
        source: &dyn TouchSource,
        repeat: usize,
    ) -> Result<Self, SourceError> {
        let qualification = qualification_plan(scenario)
            .map(|p| lab_measure(scenario, source, p, repeat))
            .transpose()?;
        let qualified = qualification.as_ref().and_then(|q| {
            let before = model_figures(
                scenario,
                LAB_NOMINAL_MODEL.into(),
                &scenario.nominal,
                Some(&q.touches),
                None,
            );
            before.probe?.ok()
        });
        Ok(Self {
            qualification,
            probing: None,
            qualified,
        })
    }

    /// Measure the ISO 10360-5 test (with `[acceptance]`) in `repeat`.
    pub fn measure_probing(
        &mut self,
        scenario: &Scenario,
        source: &dyn TouchSource,
        repeat: usize,
    ) -> Result<(), SourceError> {
        self.probing = probing_test_plan(scenario)
            .map(|p| lab_measure(scenario, source, p, repeat))
            .transpose()?;
        Ok(())
    }

    /// The qualification's touches, when measured.
    #[must_use]
    pub fn qualification_touches(&self) -> Option<&[crate::identify::Touch]> {
        self.qualification.as_ref().map(|q| q.touches.as_slice())
    }

    /// The probing test's touches, when measured.
    #[must_use]
    pub fn probing_touches(&self) -> Option<&[crate::identify::Touch]> {
        self.probing.as_ref().map(|p| p.touches.as_slice())
    }

    /// The scenario an identification of a case fits with, after the qualification and the
    /// scenario's `requalify` rounds: `identify` fits the case with the scenario it is given
    /// (whose [`Scenario::fit_probe`] is the probe to use) and returns the calibrated machine
    /// parameters when it converged; each round requalifies through them (the same
    /// qualification readings: the machine's state is the same) and the next fit takes that
    /// probe. Returns the scenario of the last fit to make (the caller makes it) and the
    /// effective radius of each round (m).
    ///
    /// A backlash-aware calibration requalifies on its compensated readings
    /// ([`Calibrated::touches`]).
    ///
    /// A map qualified through the uncalibrated model holds that model's distortion of the
    /// reference sphere, not the probe's lobing: the first calibration takes r_eff alone.
    pub fn requalified(
        &self,
        scenario: &Scenario,
        mut identify: impl FnMut(&Scenario) -> Option<Calibrated>,
    ) -> (Scenario, Vec<f64>) {
        let mut fit = Scenario {
            fit_probe: self.qualified.clone().map(|p| QualifiedProbe { map: None, ..p }),
            ..scenario.clone()
        };
        let mut radii = Vec::new();
        if let (Some(spec), Some(q)) = (scenario.qualification.as_ref(), self.qualification.as_ref()) {
            for _ in 0..spec.requalify {
                let Some(cal) = identify(&fit) else {
                    break;
                };
                let Ok(touches) = cal.touches(q) else {
                    break;
                };
                match crate::lab::qualify_through(spec, scenario.ball_radius, &cal.params, &touches) {
                    Ok(p) => {
                        radii.push(p.effective_radius_m);
                        fit.fit_probe = Some(p);
                    }
                    Err(_) => break,
                }
            }
        }
        (fit, radii)
    }
}

/// A calibration as the lab day uses it: the identified machine model and, for a
/// backlash-aware one, how it compensates every reading after it (a controller with backlash
/// compensation: each reading's flanks predicted, the identified widths applied).
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    /// The identified machine parameters.
    pub params: Params,
    /// The compensation of a backlash-aware calibration (`None`: readings as the machine
    /// gives them).
    pub flanks: Option<FlankCompensation>,
}

impl Calibrated {
    /// A calibration without backlash compensation.
    #[must_use]
    pub fn plain(params: Params) -> Self {
        Self { params, flanks: None }
    }

    /// The touches of `lab` as this calibration reads them (compensated, or as they are).
    pub fn touches(&self, lab: &LabTouches) -> Result<Vec<Touch>, LabError> {
        match &self.flanks {
            Some(f) => lab.compensated(f),
            None => Ok(lab.touches.clone()),
        }
    }

    /// The lab figures of this calibration, named `name`: the stylus qualified through its
    /// model and the probing test through it, on the readings as it reads them (an error of
    /// the compensation is every figure's).
    #[must_use]
    pub fn figures(&self, scenario: &Scenario, name: String, lab: &LabReadings) -> ModelFigures {
        let qual = lab.qualification.as_ref().map(|q| self.touches(q)).transpose();
        let probing = lab.probing.as_ref().map(|p| self.touches(p)).transpose();
        match (qual, probing) {
            (Ok(q), Ok(p)) => model_figures(scenario, name, &self.params, q.as_deref(), p.as_deref()),
            (Err(e), _) | (_, Err(e)) => ModelFigures {
                model: name,
                probe: scenario.qualification.as_ref().map(|_| Err(e.clone())),
                probing: scenario.acceptance.as_ref().map(|_| Err(e.clone())),
                lengths: None,
            },
        }
    }

    /// Add the length test's figures of `readings` as this calibration reads them to `figures`
    /// ([`add_length_figures`]).
    pub fn add_lengths(
        &self,
        scenario: &Scenario,
        figures: &mut ModelFigures,
        readings: &Result<LengthReadings, LabError>,
    ) {
        let read = match (&self.flanks, readings) {
            (Some(f), Ok(r)) => compensate_lengths(r, f),
            _ => readings.clone(),
        };
        add_length_figures(scenario, figures, &self.params, &read);
    }
}

/// Per touch, the qualified map's radius along its planned contact normal less the effective
/// radius (m), the per-touch probe offsets of the identification; empty when the scenario's
/// fit probe has no map. The planned normal of a touch is by the truth's plan index when the
/// source gives one per touch, else the touches are the plan's points in order.
#[must_use]
pub fn probe_offsets(
    scenario: &Scenario,
    planned: &[PlannedPoint],
    truth: &[TouchTruth],
    touches: usize,
) -> Vec<f64> {
    let Some(p) = scenario.fit_probe.as_ref().filter(|p| p.map.is_some()) else {
        return Vec::new();
    };
    let normals: Vec<nalgebra::Vector3<f64>> = if truth.len() == touches {
        truth.iter().map(|t| planned[t.index].normal).collect()
    } else {
        planned.iter().take(touches).map(|p| p.normal).collect()
    };
    normals
        .iter()
        .map(|n| p.radius_along(n) - p.effective_radius_m)
        .collect()
}
