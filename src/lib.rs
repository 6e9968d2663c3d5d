//! # pcmm — digital twin of a 3-DOF parallel coordinate measuring machine
//!
//! A linear-delta PCMM (paper "Development of 3 DOF Parallel-CMM"): three ball-screw carriages
//! at 120° drive parallelogram rod pairs up to a translating effector that carries a
//! touch-trigger probe. This crate holds the virtual link model ([`kinematics`]), measurement
//! plans on sphere artifacts ([`plan`]), the paper's sphere-artifact identification
//! ([`identify`]), its analytic simulation ([`simulate`]), scenario files and their runner
//! ([`scenario`]), the machine description ([`mechanism`]) and its URDF loader ([`urdf`]), the
//! metrology of a lab day ([`metrology`]: sphere fits, probe qualification, ISO 10360) and its
//! run around a calibration ([`lab`]), the
//! writers of results ([`report`]) and an I++ DME server that lets measurement software drive
//! the machine ([`ippdme`]).
//!
//! Units: SI inside (metres, radians, seconds); files and reports carry the unit in the key
//! or column name (`rod_length_mm`, `max_error_um`).

#![warn(missing_docs)]

mod numerics;

pub mod cycle;
pub mod identify;
pub mod ippdme;
pub mod kinematics;
pub mod lab;
pub mod loader;
pub mod mechanics;
pub mod mechanism;
pub mod metrology;
pub mod plan;
pub mod probe;
pub mod report;
pub mod run;
pub mod scenario;
pub mod simulate;
pub mod source;
pub mod sweep;
pub mod twin;
pub mod urdf;
#[cfg(feature = "viz")]
pub mod viz;

#[cfg(feature = "viz")]
pub mod command;
