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
