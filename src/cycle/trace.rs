//! One approach that triggered, as the cycle recorded it, and its latch for a draw of the
//! probe's scatter.

use nalgebra::Vector3;

use crate::probe::{ProbeModel, Sample};
use crate::twin::{CommandedPath, TwinError};

/// One approach that triggered: the contact phase and the motion to latch on.
#[derive(Debug, Clone, PartialEq)]
pub struct TouchTrace {
    /// Index in the plan.
    pub index: usize,
    /// Sphere touched (0-based).
    pub sphere: usize,
    /// Direction of the approach (unit, into the surface).
    pub direction: Vector3<f64>,
    /// Mean pre-travel along this contact's normal (m).
    pub pretravel: f64,
    /// Time the ball first touched, by parry's time of impact within its step (s).
    pub onset: f64,
    /// The fine steps from just before the contact to the controller's stop.
    pub samples: Vec<Sample>,
    /// The servos' approach motion, to latch on at any instant of it.
    pub path: CommandedPath,
    /// Largest deflection in the overtravel after the stop (m).
    pub max_overtravel: f64,
}

/// What a latch of a trace gives: the touch and its truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latched {
    /// The trigger instant (s).
    pub time: f64,
    /// The deflection at the trigger (m).
    pub deflection: f64,
    /// Encoder counts from home at the latch.
    pub counts: [i64; 3],
    /// Encoder-derived carriage positions `q^m` (m).
    pub q: [f64; 3],
    /// The rigid ball centre at the trigger (m).
    pub tip: [f64; 3],
    /// The contact point on the artifact (m).
    pub contact: [f64; 3],
    /// Nut − carriage along each screw at the trigger (m).
    pub flank: [f64; 3],
    /// Nut loads over the step of the trigger (N).
    pub screw_force: [f64; 3],
}

impl TouchTrace {
    /// Latch this approach for draw `z` (standard normal) of `probe`'s trigger scatter: the
    /// trigger the probe draws in the recorded contact phase ([`ProbeModel::trigger`]), the
    /// encoders read at that instant plus the probe's latency on the approach motion. A
    /// trigger past the recorded contact phase (more than six σ of scatter) latches at its end.
    pub fn latch(&self, probe: &ProbeModel, z: f64) -> Result<Latched, TwinError> {
        let t = probe
            .trigger(&self.samples, self.pretravel, z)
            .expect("a trace holds its contact phase");
        let counts = self.path.latch(t.time + probe.spec.latency)?;
        Ok(Latched {
            time: t.time,
            deflection: t.deflection,
            counts,
            q: self.path.q_of_counts(&counts),
            tip: t.tip,
            contact: t.contact,
            flank: t.flank,
            screw_force: t.screw_force,
        })
    }
}
