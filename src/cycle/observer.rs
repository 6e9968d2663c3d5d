//! The observer of the probing cycle.

use super::miss::CycleMiss;
use super::trace::{Latched, TouchTrace};
use crate::plan::PlannedPoint;
use crate::twin::{Twin, TwinObserver};

/// What the cycle is doing, for observers (cost accounting, logging): the steps after a
/// [`CycleObserver::stage`] call belong to that stage until the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CycleStage {
    /// A move to a pre-hit point (or up to the safe height at the end).
    Move,
    /// The approach at the probing speed, up to the trigger.
    Approach,
    /// The latency after a trigger and the stop.
    Stop,
    /// Back to the pre-hit point (or up, after an unexpected contact).
    Retract,
}

/// Observer of the probing cycle (rerun logging implements it); also sees every twin step.
pub trait CycleObserver: TwinObserver {
    /// The cycle goes for planned point `index`.
    fn point_started(&mut self, _index: usize, _point: &PlannedPoint, _twin: &Twin) {}
    /// The cycle enters `stage`.
    fn stage(&mut self, _stage: CycleStage, _twin: &Twin) {}
    /// An approach triggered; `latched` is its latch for the cycle's observed draw of the
    /// trigger scatter ([`super::Cycle::draws`]: the first repeat's, the one the tables print).
    fn triggered(&mut self, _trace: &TouchTrace, _latched: &Latched, _twin: &Twin) {}
    /// A planned point got no touch.
    fn missed(&mut self, _miss: &CycleMiss, _twin: &Twin) {}
    /// The plan is done (flush what was gathered).
    fn done(&mut self) {}
    /// The abort hook, asked before every step: `Some(a)` stops the motion at once,
    /// decelerating at `a` (m/s², at least the motion's own acceleration), and ends the point
    /// (a [`super::CycleMissReason::Aborted`] miss, no retract). A machine server sets it from
    /// its client's AbortE; a run never does.
    fn abort(&mut self) -> Option<f64> {
        None
    }
}

impl CycleObserver for () {}
