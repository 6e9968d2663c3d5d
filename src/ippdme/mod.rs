//! An I++ DME server (specification 1.4.3, the open protocol between measurement software and
//! a coordinate measuring machine: ASCII lines over TCP, port 1294) whose machine is the
//! scenario's PCMM. docs/ippdme.md says what is supported and how.
//!
//! Rooms, bottom up:
//! - [`error`], [`syntax`], [`command`], [`response`]: the wire (pure): error codes, the line
//!   grammar, typed commands, response lines and their numbers;
//! - [`machine`]: the trait a session drives (home, moves, single-point probing), with typed
//!   failures; [`AnalyticMachine`] implements it on the analytic model, [`PhysicsMachine`] on the
//!   physics twin's probing cycle;
//! - [`props`], [`daemon`], [`session`] and its executor: the session rules (pure but for
//!   threads: no sockets);
//! - [`observer`]: a served machine observed (rerun logging of a session);
//! - [`server`]: the TCP edge; [`prepare`]: a scenario (and a calibration) into a machine.

pub mod analytic;
pub mod calibration;
pub mod command;
pub mod daemon;
pub mod error;
mod execute;
pub mod machine;
pub mod observer;
pub mod physics;
pub mod prepare;
pub mod props;
pub mod response;
pub mod server;
pub mod session;
pub mod syntax;

#[cfg(test)]
mod nist_tests;

pub use analytic::{AnalyticConfig, AnalyticMachine, DriveLimits};
pub use calibration::{
    CalibrationError, LabProbe, calibrated_model, lab_probe, qualified_probe, qualified_radius,
};
pub use machine::{Machine, MachineError, Motion, MoveSample, Probed, Probing, Range, ToolInfo, ToolLimits};
pub use observer::{Observed, PathKind, SessionObserver, SharedObserver};
pub use physics::PhysicsMachine;
pub use prepare::{Prepared, ServeError, prepare};
pub use server::{Server, StopHandle};
pub use session::{Core, Pacing, Persistent, Sink};
