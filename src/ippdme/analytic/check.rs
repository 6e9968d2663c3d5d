//! What the analytic machine checks before it moves: that the commanded line stays in reach of
//! the true machine, that the ball's true path meets no obstacle, and where along a search the
//! ball first touches one.

use nalgebra::Vector3;
use parry3d_f64::math::Pose;
use parry3d_f64::query;
use parry3d_f64::shape::Ball;

use super::AnalyticMachine;
use super::motion::Segment;
use crate::ippdme::machine::MachineError;
use crate::kinematics::{forward, inverse};
use crate::numerics::glam::to_vec as vec;
use crate::probe::artifact::{ball_contact, first_collision};

/// Spacing of the reach checks along a path (m): the stroke and the assembly are smooth in the
/// tip, and each end is checked exactly.
const REACH_STEP: f64 = 1e-3;

/// Spacing of the contact scan along a search (m), far below the smallest obstacle (an 8 mm
/// stem) and the ball; each crossing is then bisected to the last bit.
const CONTACT_STEP: f64 = 50e-6;

/// A ball this close to an obstacle (m) at the start of a move, moving away from it, is
/// leaving a contact (after a probing stop, or a retract of 0): not a collision.
const LEAVING: f64 = 1e-6;

fn out_of_reach(p: &Vector3<f64>, why: String) -> MachineError {
    MachineError::OutOfReach {
        x: p.x,
        y: p.y,
        z: p.z,
        why,
    }
}

impl AnalyticMachine {
    /// The carriages (encoder-derived, m) that put the model's tip at `p` (model coordinates),
    /// and the true tip there; out of reach when the model has no pose, a true carriage leaves
    /// its stroke, or the true machine does not assemble.
    pub(super) fn reach(&self, p: &Vector3<f64>) -> Result<([f64; 3], Vector3<f64>), MachineError> {
        let cfg = &self.cfg;
        let q = inverse(&cfg.model, p).map_err(|e| out_of_reach(p, e.to_string()))?;
        let virtual_q = [
            q[0] + cfg.truth.dq[0],
            q[1] + cfg.truth.dq[1],
            q[2] + cfg.truth.dq[2],
        ];
        cfg.stroke
            .check(&virtual_q)
            .map_err(|e| out_of_reach(p, e.to_string()))?;
        let tip = forward(&cfg.truth, &q).map_err(|e| out_of_reach(p, e.to_string()))?;
        Ok((q, tip))
    }

    /// Reach along the whole of `seg`.
    fn reach_along(&self, seg: &Segment, upto: f64) -> Result<(), MachineError> {
        let n = (upto / REACH_STEP).ceil().max(1.0) as usize;
        for k in 0..=n {
            self.reach(&seg.point(upto * k as f64 / n as f64))?;
        }
        Ok(())
    }

    /// A positioning move: in reach, and the ball's true straight path from where it is to the
    /// true tip at the end free of every obstacle (those it is leaving excepted).
    pub(super) fn check_move(&self, seg: &Segment) -> Result<(), MachineError> {
        self.reach_along(seg, seg.length)?;
        if seg.length == 0.0 {
            return Ok(());
        }
        let from = self.true_tip()?;
        let (_, to) = self.reach(&seg.end())?;
        let r = self.cfg.ball_radius;
        let motion = to - from;
        let blocking: Vec<_> = self
            .obstacles
            .iter()
            .filter(|o| match ball_contact(&from, r, o, LEAVING) {
                Some((dist, normal, _)) => !(dist <= LEAVING && normal.dot(&motion) > 0.0),
                None => true,
            })
            .cloned()
            .collect();
        match first_collision(std::slice::from_ref(&self.ball), &blocking, &from, &to, 0.0, None) {
            Some((_, o, _)) => Err(MachineError::Collision { obstacle: o.name() }),
            None => Ok(()),
        }
    }

    /// Whether the ball at `centre` (true, m) touches an obstacle.
    fn touches(&self, centre: &Vector3<f64>) -> bool {
        let ball = Ball::new(self.cfg.ball_radius);
        let pose = Pose::from_translation(vec(centre));
        self.obstacles.iter().any(|o| {
            query::intersection_test(&pose, &ball, &o.pose, o.shape.as_ref()).is_ok_and(|i| i.intersecting)
        })
    }

    /// The path position (m) of the first contact of a search, on the true path of the tip;
    /// `None` when the whole search is free. The search must be in reach up to its contact (or
    /// its end): §6.3.2.13 lets the end lie beyond the limits when the surface does not.
    pub(super) fn first_contact(&self, seg: &Segment) -> Result<Option<f64>, MachineError> {
        let true_at = |s: f64| self.reach(&seg.point(s)).map(|(_, tip)| tip);
        let n = (seg.length / CONTACT_STEP).ceil().max(1.0) as usize;
        let mut prev = 0.0;
        for k in 0..=n {
            let s = seg.length * k as f64 / n as f64;
            if self.touches(&true_at(s)?) {
                if k == 0 {
                    return Ok(Some(0.0));
                }
                let (mut lo, mut hi) = (prev, s);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if self.touches(&true_at(mid)?) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Ok(Some(hi));
            }
            prev = s;
        }
        Ok(None)
    }
}
