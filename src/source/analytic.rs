//! The paper's simulation as a touch source, and the one measuring body both analytic sources
//! share.

use super::{Measured, SourceError, TouchSource, TouchTruth};
use crate::kinematics::KinematicsError;
use crate::plan::PlannedPoint;
use crate::scenario::Scenario;
use crate::simulate::{rng_for, simulate_flanked_touches};

/// The paper's simulation (§5): inverse kinematics of the true machine plus Gaussian encoder
/// noise ([`crate::simulate::simulate_touches`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct AnalyticSource;

impl TouchSource for AnalyticSource {
    fn measure(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        repeat: u64,
    ) -> Result<Measured, SourceError> {
        // Zero flanks give the plain simulation's touches bit for bit.
        Ok(measure_analytic(scenario, planned, repeat, |_| {
            Ok(([0.0; 3], None))
        }))
    }
}

/// The analytic machine's touches of `planned` in repeat `repeat`: `flank(p)` gives, per axis,
/// nut − carriage (m) at planned touch `p` and the nut loads (N) when modelled.
pub(super) fn measure_analytic(
    scenario: &Scenario,
    planned: &[PlannedPoint],
    repeat: u64,
    flank: impl Fn(&PlannedPoint) -> Result<([f64; 3], Option<[f64; 3]>), KinematicsError>,
) -> Measured {
    let mut rng = rng_for(scenario.seed, repeat);
    let (touches, misses, flanks) = simulate_flanked_touches(
        &scenario.truth,
        &scenario.stroke,
        &scenario.limits,
        planned,
        scenario.sigma_q,
        &mut rng,
        |p| flank(p).map(|(f, _)| f),
    );
    let missed: Vec<usize> = misses.iter().map(|m| m.index).collect();
    let truth = planned
        .iter()
        .enumerate()
        .filter(|(i, _)| !missed.contains(i))
        .zip(&flanks)
        .map(|((index, p), f)| TouchTruth {
            flank: *f,
            screw_force: flank(p).ok().and_then(|(_, load)| load),
            ..TouchTruth::planned(index, p.tip.into())
        })
        .collect();
    Measured {
        touches,
        misses: misses.into_iter().map(Into::into).collect(),
        truth,
        locations: Vec::new(),
    }
}
