//! Touch sources: where the touches of a plan come from, behind one trait ([`TouchSource`]).
//!
//! - [`AnalyticSource`]: the paper's simulation (inverse kinematics of the true machine plus
//!   Gaussian encoder noise);
//! - [`AnalyticBacklashSource`]: the same with the encoders on the ball-screw nuts, each
//!   carriage on the flank the true machine's statics decide;
//! - [`PhysicsSource`]: the physics twin's probing cycle.
//!
//! Each gives a [`Measured`]: the touches, the planned points it could not touch ([`Miss`],
//! with a [`MissReason`]) and the truth behind each touch ([`TouchTruth`]).

mod analytic;
mod backlash;
mod error;
mod length_points;
mod lengths;
mod measured;
mod miss;
mod physics;
mod progress;

pub use crate::scenario::true_machine;
pub use analytic::AnalyticSource;
pub use backlash::{AnalyticBacklashSource, declared_physics, machine_physics};
pub use error::SourceError;
pub use length_points::{BALL_BAR_STEM_CLEARANCE_RAD, LENGTH_STREAM, measure_length_points};
pub use lengths::{LENGTH_TWIN_STREAM, MIN_BALL_POINTS, TWIN_BALL_BAR_STEM_CLEARANCE_RAD};
pub use measured::{Measured, TouchTruth};
pub use miss::{Miss, MissReason};
pub(crate) use physics::URDF_KEY;
pub use physics::{PhysicsSource, visiting_order};
pub use progress::TouchProgress;

use crate::plan::PlannedPoint;
use crate::scenario::Scenario;

/// Where touches come from: the analytic simulation ([`AnalyticSource`]), the analytic machine
/// with backlash ([`AnalyticBacklashSource`]) or the physics twin ([`PhysicsSource`]).
/// Implementations must be deterministic: the same scenario, plan and repeat give the same
/// touches on every run and thread count.
pub trait TouchSource: Sync {
    /// Get ready to measure each of `plans` (a source that runs a machine may run them all now,
    /// in parallel); the default does nothing.
    fn prepare(&self, _scenario: &Scenario, _plans: &[Vec<PlannedPoint>]) -> Result<(), SourceError> {
        Ok(())
    }

    /// Measure the planned points of one case in Monte-Carlo repeat `repeat` (each repeat an
    /// independent random stream).
    fn measure(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        repeat: u64,
    ) -> Result<Measured, SourceError>;

    /// The ISO 10360-2 length test of `plan` in Monte-Carlo repeat `repeat`. A source that
    /// probes gauges itself (the twin) plans its moves through the model `controller`; the
    /// default measures every gauge face and ball-bar point as planned points of this source
    /// ([`measure_length_points`]: the analytic machines, with their noise and flanks), and
    /// ignores `controller`.
    fn measure_lengths(
        &self,
        scenario: &Scenario,
        plan: &crate::metrology::iso10360_2::LengthPlan,
        _controller: &crate::kinematics::Params,
        repeat: u64,
    ) -> Result<crate::metrology::iso10360_2::LengthReadings, SourceError> {
        measure_length_points(self, scenario, plan.clone(), repeat)
    }
}
