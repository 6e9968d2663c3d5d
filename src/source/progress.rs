//! Progress of the physics runs: which run is on, how many of its planned points the probing
//! cycle has gone for. The binary draws it (a bar per run on a terminal, plain lines
//! otherwise); the library only counts.

use crate::cycle::{CycleMiss, CycleObserver, CycleStage, Latched, TouchTrace};
use crate::plan::PlannedPoint;
use crate::twin::{Twin, TwinObserver};

/// Told of every plan a physics source runs and of each point it goes for. Called from the
/// runs' threads (several at once when plans or attribution runs go in parallel); must not
/// change what is measured.
pub trait TouchProgress: Send + Sync {
    /// A plan of `points` planned points starts on the run `label` (e.g. "run", or an
    /// attribution row).
    fn plan_started(&self, _label: &str, _points: usize) {}
    /// The cycle of run `label` is done with one more planned point (touched or missed).
    fn point_done(&self, _label: &str) {}
    /// The plan of run `label` is over.
    fn plan_finished(&self, _label: &str) {}
}

impl TouchProgress for () {}

/// A cycle observer that counts the points for a [`TouchProgress`] and passes everything on
/// to `inner`.
pub(super) struct Counted<'a> {
    pub inner: &'a mut dyn CycleObserver,
    pub progress: &'a dyn TouchProgress,
    pub label: &'a str,
    /// A point has started and is not yet counted.
    pub open: bool,
}

impl Counted<'_> {
    fn close(&mut self) {
        if self.open {
            self.progress.point_done(self.label);
            self.open = false;
        }
    }
}

impl TwinObserver for Counted<'_> {
    fn observe_step(&mut self, twin: &Twin) {
        self.inner.observe_step(twin);
    }
}

impl CycleObserver for Counted<'_> {
    fn point_started(&mut self, index: usize, point: &PlannedPoint, twin: &Twin) {
        self.close();
        self.open = true;
        self.inner.point_started(index, point, twin);
    }
    fn stage(&mut self, stage: CycleStage, twin: &Twin) {
        self.inner.stage(stage, twin);
    }
    fn triggered(&mut self, trace: &TouchTrace, latched: &Latched, twin: &Twin) {
        self.inner.triggered(trace, latched, twin);
    }
    fn missed(&mut self, miss: &CycleMiss, twin: &Twin) {
        self.inner.missed(miss, twin);
    }
    fn done(&mut self) {
        self.close();
        self.inner.done();
    }
    fn abort(&mut self) -> Option<f64> {
        self.inner.abort()
    }
}
