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
mod lengths;
mod measured;
mod miss;
mod physics;
mod progress;

pub use crate::scenario::true_machine;
pub use analytic::AnalyticSource;
pub use backlash::{AnalyticBacklashSource, declared_physics, machine_physics};
pub use error::SourceError;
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

    /// The ISO 10360-2 length test of `plan` in Monte-Carlo repeat `repeat`, the moves planned
    /// through the model `controller`, when this source probes gauges itself (the twin);
    /// `None` when it does not (the analytic machine's readings are drawn by the runner).
    fn measure_lengths(
        &self,
        _scenario: &Scenario,
        _plan: &crate::metrology::iso10360_2::LengthPlan,
        _controller: &crate::kinematics::Params,
        _repeat: u64,
    ) -> Option<Result<crate::metrology::iso10360_2::LengthReadings, SourceError>> {
        None
    }
}
