//! The physics twin: a rapier3d-f64 world built from the [`crate::mechanism::Mechanism`], with
//! ball-screw drives (servo, screw, encoder, homing offset), nut–carriage backlash, guide
//! friction, bearing clearance in the effector joints and gravity; a controller that moves
//! the probe tip through the nominal inverse kinematics; fidelity checks against the analytic
//! model.
//!
//! Stepping: coarse solver settings while the axes move, fine ones where readings are taken
//! ([`Phase`], [`TwinConfig`]).

mod build;
mod clearance;
mod controller;
mod drive;
mod fidelity;

pub use controller::{CommandedPath, Phase, Reading, Twin, TwinConfig, TwinError, TwinObserver};
pub use drive::Trapezoid;
pub use fidelity::{
    BACKLASH_RATIO_TOLERANCE, BACKLASH_TIP_TOLERANCE, BacklashCheck, BacklashPose, CLEARANCE_ABSOLUTE_BAND,
    CLEARANCE_MIN_AXIAL_FORCE, CLEARANCE_RELATIVE_BAND, ClearanceCheck, ClearancePose, FidelityOptions,
    FidelityReport, PRELOAD_MARGIN, PRELOAD_TOLERANCE, PreloadAxis, PreloadCheck, ZERO_BOUND, ZeroCheck,
    backlash_check, clearance_check, clearance_prediction, fidelity_poses, fidelity_report, preload_check,
    with_backlash, with_clearance, zero_check,
};
