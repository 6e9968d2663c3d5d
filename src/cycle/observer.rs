//! The observer of the probing cycle.

use super::miss::CycleMiss;
use super::trace::{Latched, TouchTrace};
use crate::plan::PlannedPoint;
use crate::twin::{Twin, TwinObserver};

/// Observer of the probing cycle (rerun logging implements it); also sees every twin step.
pub trait CycleObserver: TwinObserver {
    /// The cycle goes for planned point `index`.
    fn point_started(&mut self, _index: usize, _point: &PlannedPoint, _twin: &Twin) {}
    /// An approach triggered; `latched` is its latch for the cycle's observed draw of the
    /// trigger scatter ([`super::Cycle::draws`]: the first repeat's, the one the tables print).
    fn triggered(&mut self, _trace: &TouchTrace, _latched: &Latched, _twin: &Twin) {}
    /// A planned point got no touch.
    fn missed(&mut self, _miss: &CycleMiss, _twin: &Twin) {}
    /// The plan is done (flush what was gathered).
    fn done(&mut self) {}
}

impl CycleObserver for () {}
