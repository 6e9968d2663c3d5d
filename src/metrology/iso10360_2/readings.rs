//! The length test's readings, whatever made them (the analytic machine's inverse kinematics
//! or the twin's cycle): per planned length and repetition the latched readings of the gauge's
//! two faces and of the ball bar's points, and what was planned and not measured.

use super::{LengthPlan, LineKind};
use crate::identify::Touch;

/// The readings of one repetition of one planned length.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthReading {
    /// Which repetition (0-based).
    pub repetition: usize,
    /// Face A and face B of the gauge (`None` when the gauge was not measured in this
    /// repetition).
    pub gauge: Option<[Touch; 2]>,
    /// The ball bar's ball A and ball B points (both empty when the bar was not measured in
    /// this repetition).
    pub bar: [Vec<Touch>; 2],
    /// What the source knew of the flanks at these touches (the oracle of a flank
    /// compensation).
    pub truth: LengthTruth,
}

/// The true bearing sign of each carriage on its nut at a touch (`+1` outward, `−1` inward;
/// `None` where the source did not know: `crate::mechanics::true_bearing`).
pub type Bearing = [Option<f64>; 3];

/// The true bearings at a reading's touches, in the order of [`LengthReading::gauge`] and
/// [`LengthReading::bar`] (an oracle: a real machine has none; empty where the source gave
/// none).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LengthTruth {
    /// At the gauge's faces A and B.
    pub gauge: Option<[Bearing; 2]>,
    /// At ball A's and ball B's points.
    pub bar: [Vec<Bearing>; 2],
}

impl LengthReading {
    /// The reading with every touch's readings `q` replaced by `f(touch, its true bearing)`
    /// (`[None; 3]` where the source gave none), in the same places.
    pub fn map_q<E>(&self, mut f: impl FnMut(&Touch, &Bearing) -> Result<[f64; 3], E>) -> Result<Self, E> {
        const UNKNOWN: Bearing = [None; 3];
        let mut one = |t: &Touch, b: Option<&Bearing>| f(t, b.unwrap_or(&UNKNOWN)).map(|q| Touch { q, ..*t });
        let gauge = match &self.gauge {
            None => None,
            Some([a, b]) => {
                let truth = self.truth.gauge.as_ref();
                Some([one(a, truth.map(|t| &t[0]))?, one(b, truth.map(|t| &t[1]))?])
            }
        };
        let mut bar: [Vec<Touch>; 2] = [Vec::new(), Vec::new()];
        for (k, ball) in self.bar.iter().enumerate() {
            for (j, t) in ball.iter().enumerate() {
                bar[k].push(one(t, self.truth.bar[k].get(j))?);
            }
        }
        Ok(Self {
            repetition: self.repetition,
            gauge,
            bar,
            truth: self.truth.clone(),
        })
    }
}

/// A planned measurement of the length test without a reading, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthMiss {
    /// Index of the planned length.
    pub length: usize,
    /// Its line.
    pub line: LineKind,
    /// The repetition (0-based).
    pub repetition: usize,
    /// What was not measured: "gauge", "ball bar", or "ball-bar point" (one point of a ball
    /// bar measured from its other points).
    pub what: &'static str,
    /// Why, in words.
    pub reason: String,
}

/// The length test's plan and readings (per planned length, per repetition).
#[derive(Debug, Clone, PartialEq)]
pub struct LengthReadings {
    /// The plan.
    pub plan: LengthPlan,
    /// `readings[length]`: the repetitions with a reading of the gauge or of the ball bar (a
    /// repetition with neither is left out).
    pub readings: Vec<Vec<LengthReading>>,
    /// What was planned and not measured.
    pub misses: Vec<LengthMiss>,
}

impl LengthReadings {
    /// The readings with every touch's `q` replaced by `f(touch, its true bearing)`
    /// ([`LengthReading::map_q`]): the plan and the misses as they are.
    pub fn map_q<E>(&self, mut f: impl FnMut(&Touch, &Bearing) -> Result<[f64; 3], E>) -> Result<Self, E> {
        Ok(Self {
            plan: self.plan.clone(),
            readings: self
                .readings
                .iter()
                .map(|reps| {
                    reps.iter()
                        .map(|r| r.map_q(&mut f))
                        .collect::<Result<Vec<_>, E>>()
                })
                .collect::<Result<Vec<_>, E>>()?,
            misses: self.misses.clone(),
        })
    }
}

/// The misses of a length test grouped by line and standard, in plan order: (line, "gauge"
/// or "ball bar", how many measurements, the first one's reason).
#[must_use]
pub fn misses_by_line(misses: &[LengthMiss]) -> Vec<(LineKind, &'static str, usize, String)> {
    let mut out: Vec<(LineKind, &'static str, usize, String)> = Vec::new();
    for m in misses {
        match out.iter_mut().find(|(l, w, _, _)| *l == m.line && *w == m.what) {
            Some(g) => g.2 += 1,
            None => out.push((m.line, m.what, 1, m.reason.clone())),
        }
    }
    out
}
