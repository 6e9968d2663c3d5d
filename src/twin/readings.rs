//! Readings: what the twin reads at an instant (the true tip, the encoders and the true
//! carriage and nut positions), latches, and the nuts' loads.

use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::TwinError;
use super::state::Twin;
use crate::numerics::glam::to_na;

/// What the twin reads at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    /// Simulated time (s).
    pub time: f64,
    /// True probe-ball centre from the world (m): where the rigid stylus puts it.
    pub tip: [f64; 3],
    /// Encoder-derived virtual carriage positions `q^m` (m), with the nominal zero.
    pub q: [f64; 3],
    /// True virtual carriage positions from the carriages' bodies (m).
    pub q_true: [f64; 3],
    /// True virtual position of each nut (m): where the carriage would be without backlash.
    pub q_nut: [f64; 3],
    /// Encoder counts from home.
    pub counts: [i64; 3],
}

impl Reading {
    /// Nut minus carriage along each screw (m).
    #[must_use]
    pub fn flank(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.q_nut[i] - self.q_true[i])
    }

    /// The reading a fraction `s` ∈ [0, 1] of the way from `self` to `next` (positions linear in
    /// time; counts from `self`, the caller latches its own).
    #[must_use]
    pub fn lerp(&self, next: &Reading, s: f64) -> Reading {
        let l = |a: f64, b: f64| a + (b - a) * s;
        Reading {
            time: l(self.time, next.time),
            tip: std::array::from_fn(|i| l(self.tip[i], next.tip[i])),
            q: self.q,
            q_true: std::array::from_fn(|i| l(self.q_true[i], next.q_true[i])),
            q_nut: std::array::from_fn(|i| l(self.q_nut[i], next.q_nut[i])),
            counts: self.counts,
        }
    }
}

impl Twin {
    /// The encoder counts a latch at time `t` reads (whole counts from home).
    pub fn latch(&self, t: f64) -> Result<[i64; 3], TwinError> {
        Ok(self.counts_at(t)?.map(|c| c.floor() as i64))
    }

    /// The encoder-derived carriage positions `q^m` (m) of whole counts.
    #[must_use]
    pub fn q_of_counts(&self, counts: &[i64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.vl.q_home[i] + counts[i] as f64 * self.axes[i].count_len)
    }

    /// The current reading.
    #[must_use]
    pub fn reading(&self) -> Reading {
        let tip = self.tip();
        let mut q = [0.0; 3];
        let mut q_true = [0.0; 3];
        let mut q_nut = [0.0; 3];
        let mut counts = [0i64; 3];
        for (i, a) in self.axes.iter().enumerate() {
            counts[i] = a.counts.floor() as i64;
            q[i] = self.vl.q_home[i] + counts[i] as f64 * a.count_len;
            let c = to_na(self.world.bodies[self.built.body_of_link[a.carriage_link]].translation());
            q_true[i] = self.vl.q_home[i] + (c - a.carriage_home).dot(&a.u);
            let n = to_na(self.world.bodies[self.built.body_of_link[a.nut_link]].translation());
            q_nut[i] = self.vl.q_home[i] + (n - a.nut_home).dot(&a.u);
        }
        Reading {
            time: self.time,
            tip: tip.into(),
            q,
            q_true,
            q_nut,
            counts,
        }
    }

    /// The axial force (N) that the carriage of `axis` exerts on its nut along the screw,
    /// positive outward (along `u_i`), over the last step: the preload that decides which flank
    /// the nut bears on. From the impulses of the nut–carriage joint (its lock, or the limit of
    /// its dead band): averaged over the step's substeps in a split phase, the last substep's
    /// otherwise.
    #[must_use]
    pub fn screw_force(&self, axis: usize) -> f64 {
        self.screw[axis]
    }

    pub(super) fn last_substep_screw_force(&self, axis: usize) -> f64 {
        let dj = self.vl.drive_joint[axis];
        let h = self.world.integration_parameters.dt
            / self.world.integration_parameters.num_solver_iterations.max(1) as f64;
        self.built
            .backlash_joints
            .iter()
            .find(|(j, _)| *j == dj)
            .and_then(|(_, h)| self.world.impulse_joints.get(*h))
            .map_or(0.0, |j| {
                let limit = j.data.limits(JointAxis::LinX).map_or(0.0, |l| l.impulse);
                (j.impulses[0] + limit) / h
            })
    }
}
