//! Motion profiles: what the servos are commanded to do (axis moves, straight lines of the
//! tip, stops along a line) and the commanded path kept for a latch after the fact.

use nalgebra::Vector3;

use super::drive::Trapezoid;
use super::error::TwinError;
use crate::kinematics::{Params, inverse};

/// What the servos are doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Motion {
    /// Each motor along its own profile (counts).
    Axes([Trapezoid; 3]),
    /// The tip along a straight line of the controller's model: `start + dir·s(t)`.
    Line {
        start: Vector3<f64>,
        dir: Vector3<f64>,
        s: Trapezoid,
    },
    /// Decelerating along a line from speed `v0` at `a` until at rest.
    Stop {
        start: Vector3<f64>,
        dir: Vector3<f64>,
        v0: f64,
        a: f64,
    },
}

impl Motion {
    pub(super) fn duration(&self) -> f64 {
        match self {
            Self::Axes(p) => p.iter().map(Trapezoid::duration).fold(0.0, f64::max),
            Self::Line { s, .. } => s.duration(),
            Self::Stop { v0, a, .. } => v0 / a,
        }
    }

    /// The commanded tip at time `tau` into the motion (Cartesian motions only).
    pub(super) fn tip(&self, tau: f64) -> Option<Vector3<f64>> {
        match *self {
            Self::Axes(_) => None,
            Self::Line { start, dir, s } => Some(start + dir * s.position(tau)),
            Self::Stop { start, dir, v0, a } => {
                let t = tau.clamp(0.0, v0 / a);
                Some(start + dir * (v0 * t - 0.5 * a * t * t))
            }
        }
    }

    pub(super) fn speed(&self, tau: f64) -> f64 {
        match *self {
            Self::Axes(_) => 0.0,
            Self::Line { s, .. } => s.velocity(tau),
            Self::Stop { v0, a, .. } => (v0 - a * tau).max(0.0),
        }
    }
}

/// The servos' commanded motion at one moment, kept to evaluate the motor positions at any
/// time of it later (a latch after the fact, for another trigger instant).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandedPath {
    pub(super) motion: Option<(Motion, f64)>,
    pub(super) held: [f64; 3],
    pub(super) control: Params,
    pub(super) q_home: [f64; 3],
    pub(super) count_len: [f64; 3],
}

impl CommandedPath {
    /// Continuous motor positions (counts from home) at time `t` (s) on this motion.
    pub fn counts_at(&self, t: f64) -> Result<[f64; 3], TwinError> {
        let Some((m, t0)) = self.motion else {
            return Ok(self.held);
        };
        let tau = t - t0;
        match m {
            Motion::Axes(p) => Ok(std::array::from_fn(|i| p[i].position(tau))),
            _ => {
                let tip = m.tip(tau).expect("Cartesian motion");
                let qm = inverse(&self.control, &tip)?;
                Ok(std::array::from_fn(|i| {
                    (qm[i] - self.q_home[i]) / self.count_len[i]
                }))
            }
        }
    }

    /// The encoder counts a latch at time `t` (s) reads.
    pub fn latch(&self, t: f64) -> Result<[i64; 3], TwinError> {
        Ok(self.counts_at(t)?.map(|c| c.floor() as i64))
    }

    /// Encoder-derived carriage positions `q^m` (m) of whole counts.
    #[must_use]
    pub fn q_of_counts(&self, counts: &[i64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.q_home[i] + counts[i] as f64 * self.count_len[i])
    }
}
