//! The physics twin: a rapier3d-f64 world built from the [`crate::mechanism::Mechanism`], with
//! ball-screw drives (servo, screw, encoder, homing offset), nut–carriage backlash, guide
//! friction, bearing clearance in the effector joints and gravity; a controller that moves
//! the probe tip through the nominal inverse kinematics; fidelity checks against the analytic
//! model.
//!
//! Stepping: coarse solver settings while the axes move, fine ones where readings are taken
//! ([`Phase`], [`TwinConfig`]).
//!
//! Files, bottom to top: `error` (why the twin cannot go on), `config` (phases and settings),
//! `drive` (trapezoid profiles), `profile` (the servos' motions and the commanded path),
//! `build` and `clearance` (the rapier world, the ball-in-socket play), `state` (the twin:
//! its state and construction), `readings` (encoders, readings, the nuts' loads), `stepping`
//! (the stepping loop, settling, homing), `moves` (starting and running motions), `play`
//! (clearance queries), `fidelity` (the checks).

mod build;
mod clearance;
mod config;
mod drive;
mod error;
mod fidelity;
mod moves;
mod play;
mod profile;
mod readings;
mod state;
mod stepping;

pub use config::{Phase, TwinConfig};
pub use drive::Trapezoid;
pub use error::TwinError;
pub use fidelity::{
    BACKLASH_RATIO_TOLERANCE, BACKLASH_TIP_TOLERANCE, BALANCE_FORCE_BAND, BALANCE_MOMENT_BAND, BacklashCheck,
    BacklashPose, CLEARANCE_ABSOLUTE_BAND, CLEARANCE_MIN_AXIAL_FORCE, CLEARANCE_RELATIVE_BAND,
    ClearanceCheck, ClearancePose, DEFLECTION_ABSOLUTE, DEFLECTION_RELATIVE, FRICTION_ANGLE_BAND,
    FRICTION_CONE_MARGIN, FRICTION_LANDING_BAND, FRICTION_LOAD_ABSOLUTE, FRICTION_LOAD_RELATIVE,
    FRICTION_MIN_LOAD, FRICTION_STICK_BAND, FidelityOptions, FidelityReport, FrictionCase, FrictionCheck,
    FrictionJudgement, MotionCase, MotionCaseSummary, MotionJudgement, PRELOAD_MARGIN, PRELOAD_TOLERANCE,
    PROBE_FORCE_MIN_LOAD, PROBE_FORCES, PreloadAxis, PreloadCheck, ProbeForceCase, ProbeForceCheck,
    REVERSAL_CONE_MARGIN, REVERSAL_DIRECTION_BAND, REVERSAL_JERK_SHARE, REVERSAL_JERK_WINDOW,
    REVERSAL_LOAD_ABSOLUTE, REVERSAL_MIN_LOAD, REVERSAL_MOVES, REVERSAL_REST_ANGLE_BAND, REVERSAL_STICK_BAND,
    REVERSAL_TAIL_STEPS, RIGID_DEFLECTION_BAND, ReversalCheck, ReversalMove, ZERO_BOUND, ZeroCheck,
    backlash_check, clearance_check, clearance_prediction, fidelity_poses, fidelity_report, friction_check,
    preload_check, probe_force_check, reversal_check, with_backlash, with_clearance, zero_check,
};
pub use profile::CommandedPath;
pub use readings::Reading;
pub use state::Twin;
pub use stepping::TwinObserver;
