//! Why the twin cannot go on.

use thiserror::Error;

use crate::kinematics::KinematicsError;
use crate::mechanism::MechanismError;

/// Why the twin cannot go on.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TwinError {
    /// The machine description is unusable.
    #[error(transparent)]
    Mechanism(#[from] MechanismError),
    /// The commanded tip is not reachable by the controller's model.
    #[error("target not reachable: {0}")]
    Kinematics(#[from] KinematicsError),
    /// A carriage target is outside the guide's travel.
    #[error(
        "axis {axis}: target carriage travel {travel_mm:.3} mm is outside the guide [{min_mm:.3}, {max_mm:.3}] mm"
    )]
    OutOfTravel {
        /// Axis.
        axis: usize,
        /// Requested travel from home (mm).
        travel_mm: f64,
        /// Lower limit (mm).
        min_mm: f64,
        /// Upper limit (mm).
        max_mm: f64,
    },
    /// The simulation produced non-finite values.
    #[error("the physics became non-finite at t = {time:.4} s")]
    Unstable {
        /// Simulated time (s).
        time: f64,
    },
    /// A move would take longer than the configured limit.
    #[error(
        "a move of {duration_s:.1} s exceeds the limit of {limit_s:.1} s (drive speed or acceleration too low?)"
    )]
    TooLong {
        /// Its duration (s).
        duration_s: f64,
        /// The limit (s).
        limit_s: f64,
    },
}
