//! The cycle over a whole plan: every point in the visiting order, then up to the safe height.

use nalgebra::Vector3;

use super::Cycle;
use super::miss::CycleMiss;
use super::observer::CycleObserver;
use super::point::Probed;
use super::trace::TouchTrace;
use crate::plan::PlannedPoint;
use crate::twin::TwinError;

/// Everything one run of the cycle over a plan produced.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRun {
    /// The approaches that triggered, in the order they were made.
    pub traces: Vec<TouchTrace>,
    /// The planned points without a touch.
    pub misses: Vec<CycleMiss>,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Twin steps taken.
    pub steps: u64,
}

impl Cycle<'_> {
    /// Probe every planned point (`points[i]` planned on the spheres where the user believes
    /// them; `order` the sequence to visit them in), then return to the safe height.
    pub fn run_plan(
        &mut self,
        points: &[PlannedPoint],
        order: &[usize],
        observer: &mut dyn CycleObserver,
    ) -> Result<CycleRun, TwinError> {
        let s = self.settings;
        self.run_plan_with(points, order, &|_| s, observer)
    }

    /// [`Cycle::run_plan`] with each point's own settings, `settings_of(index)` (the points of
    /// a located sphere with the cycle's pre-hit, those of a sphere whose location failed with
    /// the location's generous one); the moves between points and the final one with the
    /// settings of the point they lead to and the cycle's own.
    pub fn run_plan_with(
        &mut self,
        points: &[PlannedPoint],
        order: &[usize],
        settings_of: &dyn Fn(usize) -> super::CycleSettings,
        observer: &mut dyn CycleObserver,
    ) -> Result<CycleRun, TwinError> {
        let base = self.settings;
        let t0 = self.twin.time();
        let s0 = self.twin.steps();
        let mut traces = Vec::new();
        let mut misses = Vec::new();
        for &index in order {
            self.settings = settings_of(index);
            let probed = self.touch(index, &points[index], observer);
            self.settings = base;
            match probed? {
                Probed::Touch(trace) => traces.push(*trace),
                Probed::Miss(m) => misses.push(m),
            }
        }
        // Finally up to the safe height, when that is clear and in reach.
        let c = self.twin.commanded_tip();
        let up = Vector3::new(c.x, c.y, self.safe_height().max(c.z));
        if self.route(&up).is_ok() && self.twin.start_line(&up, None, None).is_ok() {
            observer.stage(super::CycleStage::Move, self.twin);
            self.run(observer)?;
        }
        observer.done();
        Ok(CycleRun {
            traces,
            misses,
            sim_time: self.twin.time() - t0,
            steps: self.twin.steps() - s0,
        })
    }
}
