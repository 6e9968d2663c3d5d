//! The same machine built to other dimensions ([`Mechanism::with_geometry`]): what a
//! scenario's `[machine.true]` and `[probe]` say the real machine is.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{JointKind, Mechanism, MechanismError, ShapeKind};
use crate::kinematics::Params;

impl Mechanism {
    /// The same machine built to other dimensions: virtual rod lengths `rod` (m) per axis, probe
    /// length `probe` (m) and, when given, stylus ball radius `ball_radius` (m) — what a
    /// scenario's `[machine.true]` and `[probe]` say the real machine is.
    ///
    /// The carriages stay where the homing switches put them (the virtual carriage positions at
    /// home do not change); the effector's home pose moves to where rods of the new lengths put
    /// it (the forward kinematics at home), every rod is turned onto its new direction and
    /// stretched to its new length, the probe's ball moved along the stylus. The loop closures
    /// then coincide at the new home pose, and the derived virtual-link model has the asked
    /// lengths.
    pub fn with_geometry(
        &self,
        rod: [f64; 3],
        probe: f64,
        ball_radius: Option<f64>,
    ) -> Result<Self, MechanismError> {
        if !(rod.iter().all(|l| l.is_finite() && *l > 0.0) && probe.is_finite() && probe > 0.0) {
            return Err(self.err(format!(
                "rod lengths {rod:?} m and probe length {probe} m must be positive and finite"
            )));
        }
        let vl = self.virtual_link()?;
        let home = self.home_poses();
        let mut m = self.clone();
        // The probe: move the ball (and the tip below it) along the world z.
        let ball = self
            .ball_link(vl.tip)
            .ok_or_else(|| self.err("no stylus ball (a sphere collision shape at or above `tip`)".into()))?;
        let dlp = probe - vl.params.probe;
        if dlp != 0.0 {
            let j = self
                .parent_joint(ball)
                .ok_or_else(|| self.err("the stylus ball has no parent joint".into()))?;
            let parent_rot = home[self.joints[j].parent].rotation;
            m.joints[j].origin.translation.vector += parent_rot.inverse() * Vector3::new(0.0, 0.0, -dlp);
        }
        if let Some(r) = ball_radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(self.err(format!("ball radius {r} m must be positive")));
            }
            let link = &mut m.links[ball];
            for s in link.visuals.iter_mut().chain(link.collisions.iter_mut()) {
                if let ShapeKind::Sphere { radius } = &mut s.kind {
                    *radius = r;
                }
            }
            if let Some(p) = &mut m.probe {
                p.ball_radius = r;
            }
        }
        // The rods: the effector's new home vertex P' by the virtual model at the home carriage
        // positions, then every rod turned from its old direction to its new one.
        let new = Params {
            rod,
            dq: [0.0; 3],
            probe,
        };
        let p_old = home[vl.effector].translation.vector;
        let p_new = crate::kinematics::forward_virtual(&new, &vl.q_home).map_err(|e| {
            self.err(format!(
                "rods of {rod:?} m do not assemble at the home carriage positions: {e}"
            ))
        })? + Vector3::new(0.0, 0.0, probe);
        for &(top, anchor) in &vl.rods {
            let c = home[top].translation.vector;
            let d_old = (p_old + anchor - c).normalize();
            let d_new = (p_new + anchor - c).normalize();
            let turn = nalgebra::UnitQuaternion::rotation_between(&d_old, &d_new)
                .unwrap_or_else(nalgebra::UnitQuaternion::identity);
            let j = self.parent_joint(top).ok_or_else(|| {
                self.err(format!("rod link `{}` has no parent joint", self.links[top].name))
            })?;
            let parent_rot = home[self.joints[j].parent].rotation;
            m.joints[j].origin.rotation =
                parent_rot.inverse() * turn * parent_rot * self.joints[j].origin.rotation;
        }
        // The effector's own joint (floating, or the tree joint of one rod end) to the new pose.
        let je = self
            .parent_joint(vl.effector)
            .ok_or_else(|| self.err("the effector has no parent joint".into()))?;
        if self.joints[je].kind != JointKind::Floating {
            return Err(self.err(
                "rebuilding rod lengths needs the effector on a floating joint, every rod end a loop closure"
                    .into(),
            ));
        }
        let parent_pose = home[self.joints[je].parent];
        let eff_new = Isometry3::from_parts(nalgebra::Translation3::from(p_new), home[vl.effector].rotation);
        m.joints[je].origin = parent_pose.inverse() * eff_new;
        // Stretch each rod to its new length: its effector-end point where the new pose puts it.
        let pose = m.home_poses();
        for c in &mut m.closures {
            let end = pose[c.child] * Point3::from(c.child_anchor);
            let old = c.parent_anchor.norm();
            c.parent_anchor = (pose[c.parent].inverse() * end).coords;
            let scale = c.parent_anchor.norm() / old;
            // The tube's mass and shapes along the rod scale with it.
            let link = &mut m.links[c.parent];
            link.inertial_origin.translation.vector.x *= scale;
            for s in link.visuals.iter_mut().chain(link.collisions.iter_mut()) {
                s.origin.translation.vector.x *= scale;
                if let ShapeKind::Cylinder { length, .. } = &mut s.kind {
                    *length *= scale;
                }
            }
        }
        m.check_closures()?;
        Ok(m)
    }
}
