//! The physics twin: a rapier3d-f64 world built from the [`crate::urdf::Mechanism`], with
//! ball-screw drives (servo, screw, encoder, homing offset), nut–carriage backlash, guide
//! friction, bearing clearance in the effector joints and gravity; a controller that moves
//! the probe tip through the nominal inverse kinematics; fidelity checks against the analytic
//! model.
//!
//! Stepping: 1 ms steps; coarse solver settings in transit and fine ones while settling at a
//! pose, where the readings are taken ([`Stepping`]).

mod build;
mod controller;
mod drive;
mod fidelity;

pub use controller::{Reading, Stepping, Twin, TwinConfig, TwinError, TwinObserver};
pub use drive::Trapezoid;
pub use fidelity::{
    BacklashCheck, ClearanceCheck, FidelityReport, ZeroCheck, backlash_check, clearance_check,
    fidelity_poses, zero_check,
};
