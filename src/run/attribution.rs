//! Which imperfection does what: the plan of a physics scenario run on its machine with each
//! imperfection alone, and with all of them (the scenario as written), identified with every
//! case; per run the rod errors and the verification error, and per imperfection the rod error
//! per micrometre of it — and, where a case states the rods a publication found, the size of
//! the imperfection that would explain them if the effect stayed linear.
//!
//! The runs compute the identification only: no acceptance test (`[acceptance]`'s ISO
//! 10360-5 and ISO 10360-2 figures are the scenario's run's), the qualification kept.
//!
//! "Imperfections" are what the unknowns do not model: the carriages' zero-offset errors Δq
//! (when the case does not identify them), ball-screw backlash, bearing clearance, the probe's
//! lobing and scatter. The ideal row keeps the true rods (they are what is identified), the
//! probe's direction-dependent pre-travel and the encoders' resolution: what no machine is
//! without.

use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use super::runner::{RunResult, run_with};
use crate::identify::Unknown;
use crate::mechanism::{ClearanceOverride, Mechanism, Override};
use crate::scenario::{Scenario, ScenarioError, TwinOverride};
use crate::source::{PhysicsSource, SourceError, TouchProgress, URDF_KEY};
use crate::twin::TwinConfig;

/// One case of one attribution run (µm).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AttributionCase {
    /// Case name.
    pub case: String,
    /// Identified − true rod length per axis (µm), mean over the repeats; `None` when the case
    /// does not identify that rod or no repeat converged.
    pub rod_error_um: [Option<f64>; 3],
    /// Median over repeats of the verification maximum error (µm).
    pub verification_max_um: Option<f64>,
    /// Repeats that converged, of those run.
    pub converged: (usize, usize),
    /// Planned touches of this case without a touch.
    pub misses: usize,
}

/// One run: which imperfections it has.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AttributionRow {
    /// What is on.
    pub label: String,
    /// Its size as the scenario gives it (µm), for a row of one imperfection.
    pub magnitude_um: Option<f64>,
    /// Per case.
    pub cases: Vec<AttributionCase>,
}

/// The whole attribution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attribution {
    /// The runs: ideal, each imperfection alone, all together.
    pub rows: Vec<AttributionRow>,
}

/// An imperfection that can be switched off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Imperfection {
    ZeroOffset,
    Backlash,
    Clearance,
    ProbeScatter,
}

impl Imperfection {
    fn label(self) -> &'static str {
        match self {
            Self::ZeroOffset => "zero-offset errors Δq alone",
            Self::Backlash => "ball-screw backlash alone",
            Self::Clearance => "bearing clearance alone",
            Self::ProbeScatter => "probe lobing and scatter alone",
        }
    }
}

/// A URDF that the twin loaded but whose virtual links fail, as an error of the scenario.
fn urdf_error(s: &Scenario, e: impl std::fmt::Display) -> ScenarioError {
    s.twin.invalid(URDF_KEY, e.to_string())
}

/// `s` with only the imperfections in `on` (the rest as on an ideal machine): zero Δq, no
/// backlash or clearance anywhere (URDF defaults included), a probe without lobing or scatter.
fn variant(s: &Scenario, machine: &Mechanism, on: &[Imperfection]) -> Result<Scenario, ScenarioError> {
    let mut v = s.clone();
    let keep = |o: &TwinOverride| match o.what {
        Override::Backlash(_) => on.contains(&Imperfection::Backlash),
        Override::Clearance(_) => on.contains(&Imperfection::Clearance),
        Override::ZeroOffsetError(_) => on.contains(&Imperfection::ZeroOffset),
        Override::Friction(_) => true,
    };
    let vl = machine.virtual_link().map_err(|e| urdf_error(s, e))?;
    let mut off = Vec::new();
    let line = s.twin.line(&[crate::loader::spans::Seg::Key("attribution")]);
    let mut push = |name: &str, what: Override| {
        off.push(TwinOverride {
            name: name.to_string(),
            what,
            key: "attribution".into(),
            line,
        });
    };
    if !on.contains(&Imperfection::Backlash) {
        for axis in 0..3 {
            push(
                &machine.joints[vl.drive_joint[axis]].name,
                Override::Backlash(0.0),
            );
        }
    }
    if !on.contains(&Imperfection::Clearance) {
        for site in machine.clearance_sites() {
            push(&site, Override::Clearance(ClearanceOverride::play(0.0, 0.0)));
        }
    }
    if !on.contains(&Imperfection::ZeroOffset) {
        v.truth.dq = [0.0; 3];
    }
    // The URDF's values off first, then the scenario's own overrides that stay.
    let kept: Vec<TwinOverride> = s.twin.overrides.iter().filter(|o| keep(o)).cloned().collect();
    v.twin.overrides = off.into_iter().chain(kept).collect();
    if !on.contains(&Imperfection::ProbeScatter) {
        v.probe.lobing = Some(0.0);
        v.probe.repeatability = Some(0.0);
    }
    // The runs are of the identification (rods and verification, all a row holds): no
    // acceptance test after it, whose figures no row shows (the ISO 10360-2 length test alone
    // probes every gauge and ball bar on the twin, minutes per run). The qualification stays:
    // its radius is what the cases fit with.
    v.acceptance = None;
    Ok(v)
}

/// The size of an imperfection in `s` (µm): the largest |Δq|, backlash width, clearance, or
/// the probe's lobing amplitude plus one scatter σ.
fn magnitude(s: &Scenario, machine: &Mechanism, what: Imperfection) -> Result<f64, ScenarioError> {
    let m = crate::source::true_machine(s, machine)?;
    let vl = m.virtual_link().map_err(|e| urdf_error(s, e))?;
    Ok(1e6
        * match what {
            Imperfection::ZeroOffset => s.truth.dq.iter().map(|d| d.abs()).fold(0.0, f64::max),
            Imperfection::Backlash => (0..3)
                .map(|i| {
                    m.joints[vl.drive_joint[i]]
                        .drive
                        .as_ref()
                        .map_or(0.0, |d| d.backlash)
                })
                .fold(0.0, f64::max),
            Imperfection::Clearance => m
                .joints
                .iter()
                .filter_map(|j| j.clearance)
                .chain(m.closures.iter().filter_map(|c| c.clearance))
                .map(|c| c.radial.max(c.axial))
                .fold(0.0, f64::max),
            Imperfection::ProbeScatter => {
                let p = s.probe.apply(
                    m.probe
                        .as_ref()
                        .map_or_else(|| crate::mechanism::ProbeSpec::tp20(0, s.ball_radius), |e| *e),
                );
                p.lobing + p.repeatability
            }
        })
}

fn summarise(label: &str, magnitude_um: Option<f64>, r: &RunResult) -> AttributionRow {
    let cases = r
        .cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let summary = r.summaries.as_ref().map(|s| &s[i]);
            let rod_error_um = std::array::from_fn(|axis| {
                let k = c.case.unknowns.iter().position(|u| *u == Unknown::Rod(axis))?;
                match summary {
                    Some(sm) => {
                        let p = &sm.params[k];
                        p.mean.map(|m| (m - p.truth) * 1e6)
                    }
                    None => c
                        .identification
                        .converged()
                        .then(|| (c.identification.estimate[k] - r.scenario.truth.rod[axis]) * 1e6),
                }
            });
            let verification_max_um = match summary {
                Some(sm) => sm.verification_max_median.map(|v| v * 1e6),
                None => c.verification.as_ref().and_then(|v| v.max_error).map(|v| v * 1e6),
            };
            AttributionCase {
                case: c.case.name.clone(),
                rod_error_um,
                verification_max_um,
                converged: summary.map_or((usize::from(c.identification.converged()), 1), |s| {
                    (s.converged, s.repeats)
                }),
                misses: c.misses.len(),
            }
        })
        .collect();
    AttributionRow {
        label: label.to_string(),
        magnitude_um,
        cases,
    }
}

/// Run the attribution of `s` (a physics scenario) on the machine description `machine` (the
/// URDF as read): the runs in parallel, each on its own twins.
pub fn attribution(s: &Scenario, machine: &Mechanism) -> Result<Attribution, SourceError> {
    attribution_with(s, machine, &(Arc::new(()) as Arc<dyn TouchProgress>))
}

/// [`attribution`], telling `progress` of each run's plans (labelled by their rows).
pub fn attribution_with(
    s: &Scenario,
    machine: &Mechanism,
    progress: &Arc<dyn TouchProgress>,
) -> Result<Attribution, SourceError> {
    use Imperfection::*;
    let all = [ZeroOffset, Backlash, Clearance, ProbeScatter];
    let mut runs: Vec<(String, Vec<Imperfection>, Option<Imperfection>)> = vec![(
        "ideal machine (true rods; probe pre-travel, encoder counts)".into(),
        vec![],
        None,
    )];
    for i in all {
        runs.push((i.label().into(), vec![i], Some(i)));
    }
    runs.push(("all together (the scenario)".into(), all.to_vec(), None));
    let err = SourceError::Scenario;
    let rows: Vec<Result<AttributionRow, SourceError>> = runs
        .par_iter()
        .map(|(label, on, single)| {
            let v = variant(s, machine, on).map_err(err)?;
            let source = PhysicsSource::with_machine(&v, machine, TwinConfig::default())
                .map_err(err)?
                .with_progress(progress.clone(), label);
            let r = run_with(&v, &source, &mut ())?;
            let mag = single
                .map(|i| magnitude(s, machine, i))
                .transpose()
                .map_err(err)?;
            Ok(summarise(label, mag, &r))
        })
        .collect();
    Ok(Attribution {
        rows: rows.into_iter().collect::<Result<_, _>>()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Review finding: with `mpe_e_um`, every attribution run measured the ISO 10360-2 length
    /// test again (on the twin, every gauge probed: minutes per run) for figures the table
    /// does not show. The runs are of the identification: no acceptance test, the
    /// qualification kept (the cases fit with its radius).
    #[test]
    fn the_runs_measure_no_acceptance_test_and_keep_the_qualification() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/acceptance.toml");
        let mut s = crate::scenario::load_scenario(std::path::Path::new(path)).unwrap();
        s.attribution = true;
        assert!(crate::lab::length_test_runs(&s) && s.qualification.is_some());
        let machine = s.load_machine().unwrap();
        use Imperfection::*;
        for on in [
            &[][..],
            &[Backlash],
            &[ZeroOffset, Backlash, Clearance, ProbeScatter],
        ] {
            let v = variant(&s, &machine, on).unwrap();
            assert!(!crate::lab::length_test_runs(&v), "{on:?}");
            assert_eq!(v.acceptance, None, "{on:?}");
            assert_eq!(v.qualification, s.qualification, "{on:?}");
        }
    }
}
