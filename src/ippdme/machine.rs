//! The machine a session drives: homing, moves and single-point probing, in the machine's
//! coordinates (the probe-ball centre, m), with a typed failure for each way a move or a probe
//! can go wrong. [`super::AnalyticMachine`] implements it on the analytic model; the physics
//! twin implements the same trait.
//!
//! Time is the machine's own (simulated) time: a move calls its observer with samples along
//! the way, and the caller paces them (or not) against the wall clock. An abort flag, set from
//! another thread, stops a move or a probe at once, decelerating within the drives' limits.

use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use thiserror::Error;

use crate::cycle::CycleObserver;

/// One sample of a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveSample {
    /// Time since the start of the move (s, simulated).
    pub time: f64,
    /// The tip centre as the encoders read it through the machine's model (m).
    pub position: Vector3<f64>,
}

/// Path speed and acceleration of a move (m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Path speed (m/s, > 0).
    pub speed: f64,
    /// Path acceleration and deceleration (m/s², > 0).
    pub accel: f64,
}

/// What a PtMeas needs besides its nominal point (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probing {
    /// Approach distance (m): the probe starts its search at nominal + IJK·(approach + r).
    pub approach: f64,
    /// Search distance past the nominal point (m): the search ends at nominal − IJK·search.
    pub search: f64,
    /// Retract after the contact along IJK (m); negative: back to the approach point.
    pub retract: f64,
    /// The search: speed and acceleration.
    pub probing: Motion,
    /// The moves to the approach point and back: speed and acceleration.
    pub positioning: Motion,
}

/// A measured point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probed {
    /// The tip centre at the latch, as the encoders read it through the machine's model (m).
    pub centre: Vector3<f64>,
    /// The probing direction used, unit, away from the material (IJK).
    pub direction: Vector3<f64>,
    /// The effective tip radius (m): what ER() reports.
    pub radius: f64,
}

/// The range of a tool parameter and its default (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lowest allowed value.
    pub min: f64,
    /// Highest allowed value.
    pub max: f64,
    /// The default (qualification) value.
    pub default: f64,
}

impl Range {
    /// `value` clamped into the range, and whether it had to be.
    #[must_use]
    pub fn clamp(&self, value: f64) -> (f64, bool) {
        let v = value.clamp(self.min, self.max);
        (v, v != value)
    }
}

/// The parameter ranges of a tool (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolLimits {
    /// GoTo path speed.
    pub goto_speed: Range,
    /// GoTo path acceleration.
    pub goto_accel: Range,
    /// Probing speed.
    pub probing_speed: Range,
    /// Probing acceleration.
    pub probing_accel: Range,
    /// Approach distance.
    pub approach: Range,
    /// Search distance.
    pub search: Range,
    /// Retract distance (negative values: back to the approach point).
    pub retract: Range,
}

/// A tool of the machine.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolInfo {
    /// Its name (characters 32–126 other than `"`, not empty).
    pub name: String,
    /// Radius of its tip ball (m), as the machine really has it.
    pub ball_radius: f64,
    /// Its parameters' ranges and defaults.
    pub limits: ToolLimits,
}

/// Why a move, a probe or homing did not happen or did not finish.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MachineError {
    /// The machine has not been homed.
    #[error("the machine is not homed")]
    NotHomed,
    /// A target (or a point of the path to it) is outside the machine's reach; nothing moved.
    #[error("({:.6}, {:.6}, {:.6}) mm is out of reach: {why}", .x * 1e3, .y * 1e3, .z * 1e3)]
    OutOfReach {
        /// x of the point (m).
        x: f64,
        /// y (m).
        y: f64,
        /// z (m).
        z: f64,
        /// Which limit.
        why: String,
    },
    /// The path would run into an obstacle; nothing moved.
    #[error("the move would hit {obstacle}")]
    Collision {
        /// The obstacle, e.g. "the stem of sphere 1".
        obstacle: String,
    },
    /// The search ran its whole length without a contact; the machine went back to the
    /// approach point.
    #[error("no contact within the search of {searched:.6} m")]
    NoContact {
        /// Length of the search (m).
        searched: f64,
    },
    /// A PtMeas without IJK whose nominal point is the present position.
    #[error("no probing direction: the nominal point is where the machine stands")]
    NoDirection,
    /// Stopped by the abort flag; the machine stands where it stopped.
    #[error("aborted")]
    Aborted,
    /// At the PtMeasPar speed and acceleration the probe would stop further past the contact
    /// than its stylus's overtravel (pre-travel, latency and v²/(2a)); nothing moved.
    #[error(
        "at this Tool.PtMeasPar Speed and Accel the probe stops up to {:.4} mm past the contact, beyond the stylus's overtravel of {:.4} mm: lower Speed or raise Accel",
        .stop * 1e3,
        .overtravel * 1e3
    )]
    PastOvertravel {
        /// The stop past the contact (m).
        stop: f64,
        /// The stylus's overtravel (m).
        overtravel: f64,
    },
    /// Something the model cannot answer (a pose without a solution, a non-finite value).
    #[error("{0}")]
    Internal(String),
}

/// A machine a session drives.
pub trait Machine: Send {
    /// Its tools (at least one).
    fn tools(&self) -> Vec<ToolInfo>;

    /// Whether it has been homed.
    fn is_homed(&self) -> bool;

    /// The tip centre as the encoders read it through the machine's model (m).
    fn position(&self) -> Vector3<f64>;

    /// Where the controller last put the tip (m): the reference for the coordinates a GoTo or
    /// PtMeas leaves out (§6.3.2.12).
    fn commanded(&self) -> Vector3<f64>;

    /// Move to the home position and zero the axes.
    fn home(&mut self, observer: &mut dyn FnMut(&MoveSample), abort: &AtomicBool)
    -> Result<(), MachineError>;

    /// A coordinated straight move of the tip to `target` (m). Checked before it starts: a
    /// target or path out of reach, or through an artifact or its stand, is an error and the
    /// machine stays put.
    fn goto(
        &mut self,
        target: &Vector3<f64>,
        motion: Motion,
        observer: &mut dyn FnMut(&MoveSample),
        abort: &AtomicBool,
    ) -> Result<(), MachineError>;

    /// Measure one point (§6.3.2.13): move to nominal + IJK·(approach + r) (a checked move),
    /// search along −IJK up to `search` past `nominal`, latch at the trigger, retract by
    /// `retract` along IJK from the contact (or back to the approach point). Without `ijk`
    /// the direction is from `nominal` to the commanded position.
    fn ptmeas(
        &mut self,
        nominal: &Vector3<f64>,
        ijk: Option<Vector3<f64>>,
        params: &Probing,
        observer: &mut dyn FnMut(&MoveSample),
        abort: &AtomicBool,
    ) -> Result<Probed, MachineError>;

    /// Show the twin's steps and the probing cycle to `observer` (rerun logging); a machine
    /// without a twin ignores it.
    fn set_twin_observer(&mut self, _observer: Box<dyn CycleObserver + Send>) {}

    /// The client is gone (the session ended with its connection): flush what observers
    /// gathered.
    fn session_closed(&mut self) {}
}

/// The probing direction of a PtMeas: `ijk` normalised, or from `nominal` towards `from` (the
/// commanded position) when there is none.
pub fn probing_direction(
    nominal: &Vector3<f64>,
    ijk: Option<Vector3<f64>>,
    from: &Vector3<f64>,
) -> Result<Vector3<f64>, MachineError> {
    let d = ijk.unwrap_or(from - nominal);
    let n = d.norm();
    if n.is_finite() && n > 1e-12 {
        Ok(d / n)
    } else {
        Err(MachineError::NoDirection)
    }
}
