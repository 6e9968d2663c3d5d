//! The probing cycle on the physics twin, as a CMM's controller runs it: for each planned point
//! a coordinated straight move to the pre-hit point (checked against every stand, re-routed
//! over a safe height when needed, refused when that fails too), the approach along the
//! probing direction at the probing speed, the trigger, the latch, the stop, the retract.
//!
//! The contact is parry's exact query of the probe ball against the artifact after every step:
//! the overlap of the undeflected ball is the stylus deflection, its force (the probe model's
//! stiffness) acts on the effector through the ball during the next step, so it loads the
//! clearances. Near an artifact the twin steps with its fine settings (readings are taken
//! there); elsewhere coarse.
//!
//! The trigger instant is found inside the step by interpolating the deflection, and the
//! encoders are latched at the trigger plus the probe's latency from the servos' commanded
//! motion — never on the step grid. The cycle records each approach's contact phase (the fine
//! steps from the contact's onset to a deflection six repeatability σ past the mean
//! pre-travel, where this machine's controller stops), so that any draw of the trigger's
//! scatter can be latched afterwards on the same physics ([`TouchTrace::latch`]): repeats of a
//! measurement differ only by the probe's scatter, the machine's motion being deterministic.
//!
//! Per point: [`Cycle::touch`] (a planned point) and [`Cycle::move_to`] (a routed move), which
//! [`Cycle::run_plan`] runs over a plan (and a machine server can drive one by one); and
//! [`Cycle::locate`], five touches that find where a sphere really stands before its plan.

mod contact;
mod locate;
mod miss;
mod observer;
mod plan;
mod point;
mod route;
mod settings;
mod trace;

pub use locate::{
    LOCATE_MIN_TOUCHES, LOCATE_POINTS, LOCATE_RESIDUAL_LIMIT, LocateSettings, LocationTouch, SphereLocation,
    location_points,
};
pub use miss::{CycleMiss, CycleMissReason, MoveRefusal, StopRun, Unsensed};
pub use observer::{CycleObserver, CycleStage};
pub use plan::CycleRun;
pub use point::{Probed, approach_refusal};
pub use route::SAFE_HEIGHT_CLEARANCE;
pub use settings::{CycleSettings, PROBING_SPEED_RANGE_MM_S};
pub use trace::{Latched, TouchTrace};

use crate::probe::{Obstacle, ProbeModel, ProbePart};
use crate::twin::Twin;

/// The probing cycle over one plan on one twin. The moves are planned around the stands
/// where the user believes them; the probe meets them where they are.
pub struct Cycle<'a> {
    /// The twin (its controller's model plans the moves).
    pub twin: &'a mut Twin,
    /// The probe.
    pub probe: ProbeModel,
    /// The probe's shapes, relative to the tip.
    pub parts: &'a [ProbePart],
    /// Every stand in the work volume as they really are: what the probe meets.
    pub obstacles: &'a [Obstacle],
    /// The stands where the user believes them: what the moves are planned around.
    pub planned_obstacles: &'a [Obstacle],
    /// Settings.
    pub settings: CycleSettings,
    /// The draw of the trigger scatter (standard normal) per plan index that the observer's
    /// latches use: the first repeat's, the one the tables print. A point without one is shown
    /// at the mean pre-travel.
    pub draws: &'a [f64],
}

impl std::fmt::Debug for Cycle<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cycle")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}
