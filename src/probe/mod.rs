//! The touch-trigger probe: its model, its trigger draw, and the parry shapes of artifacts and
//! probe.
//!
//! - [`model`]: the probe in a run (TP20 class): the description's
//!   [`ProbeSpec`](crate::mechanism::ProbeSpec) (stylus stiffness, direction-dependent trigger
//!   force and pre-travel with three lobes, repeatability, latency, overtravel) after the
//!   scenario's overrides, and its contact force (pure);
//! - [`artifact`]: sphere artifacts on stems and bases, and the probe's own shapes, as parry
//!   shapes; exact contact and move checks;
//! - [`gauge`]: the ISO 10360-2 length test's gauge blocks and ball bars on their posts;
//! - [`trigger`]: the trigger draw: where in a recorded contact phase the seat opens for a
//!   draw of the scatter (the probing cycle itself is [`crate::cycle`]).

pub mod artifact;
pub mod gauge;
pub mod model;
pub mod trigger;

pub use artifact::{
    ArtifactStand, FixedPart, MovingPart, Obstacle, Part, ProbePart, fixed_parts, machine_in_stand,
    moving_parts, obstacles, obstacles_meet, probe_parts, shapes_meet, stand_in_machine,
};

pub use model::ProbeModel;
pub use trigger::{Sample, Trigger, scatter_draws, trigger_at};
