//! Backlash mechanics: how gravity and the probe's contact force load the rods, the effector
//! joints and the ball screws (`statics.rs`: [`virtual_statics`] of the virtual link model,
//! [`rod_end_forces`] of the six physical rods, [`nut_load`] against the guide friction), and
//! which flank of its nut each carriage bears on at a trigger (`flank.rs`: [`nut_loads`],
//! [`true_bearing`], and the models that predict it, [`FlankModel`] and [`predict`]).
//!
//! Pure: a machine's masses ([`crate::mechanism::MassModel`]), its geometry
//! ([`crate::kinematics::Params`]) and a [`Contact`] (a tip, the direction of motion, the
//! surface normal) in, forces and bearing signs out. Units: N, m.

mod flank;
mod statics;

pub use flank::{
    AT_REST, Contact, FlankCompensation, FlankModel, FlankPhysics, Prediction, TriggerForce, bearing_of_load,
    carriage_velocity, nut_loads, predict, true_bearing,
};
pub use statics::{
    VirtualStatics, nut_load, rod_directions, rod_end_forces, rod_end_forces_accelerating, virtual_statics,
};
