//! A touch source that cannot go on: a failure of the source itself, not a miss.

use crate::kinematics::KinematicsError;
use crate::mechanism::MechanismError;
use crate::scenario::ScenarioError;
use crate::twin::TwinError;

/// A source that cannot go on (a failure of the source itself, not a miss).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SourceError {
    /// The physics twin failed (built, stepped or moved).
    #[error("physics twin: {0}")]
    Twin(TwinError),
    /// A recorded approach could not be latched at the drawn trigger.
    #[error("latch of touch {index}: {error}")]
    Latch {
        /// Index of the touch in the plan.
        index: usize,
        /// Why.
        error: TwinError,
    },
    /// The flank model (the true machine's statics) failed at a touch.
    #[error("flank model at touch {index}: {error}")]
    FlankModel {
        /// Index of the touch in the plan.
        index: usize,
        /// Why.
        error: KinematicsError,
    },
    /// The scenario cannot be realised on the machine (a variant of it, an override).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The machine description is not valid.
    #[error(transparent)]
    Mechanism(#[from] MechanismError),
}
