//! The touch-trigger probe and the probing cycle on the physics twin.
//!
//! - [`model`]: the probe in a run (TP20 class): the description's
//!   [`ProbeSpec`](crate::mechanism::ProbeSpec) (stylus stiffness, direction-dependent trigger
//!   force and pre-travel with three lobes, repeatability, latency, overtravel) after the
//!   scenario's overrides, and its contact force (pure);
//! - [`artifact`]: sphere artifacts on stems and bases, and the probe's own shapes, as parry
//!   shapes; exact contact and move checks;
//! - [`cycle`]: the cycle over a plan: routed moves, approach, trigger, latch, stop, retract.

pub mod artifact;
pub mod cycle;
pub mod model;

pub use artifact::{
    ArtifactStand, FixedPart, Obstacle, Part, ProbePart, fixed_parts, obstacles, probe_parts,
    stand_in_machine,
};
pub use cycle::{
    Cycle, CycleMiss, CycleObserver, CycleRun, CycleSettings, CycleStage, Latched, PROBING_SPEED_RANGE_MM_S,
    Sample, TouchTrace,
};
pub use model::ProbeModel;
