//! The nominal virtual-link model derived from the mechanism (paper Fig. 4): rod lengths,
//! virtual carriage positions and probe length, all at the home pose.

use nalgebra::{Point3, Vector3};

use super::{JointKind, Mechanism, MechanismError};
use crate::kinematics::{AXES, Params};

/// The nominal virtual-link model derived from the mechanism (paper Fig. 4).
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualLink {
    /// Virtual rod lengths, virtual probe length; Δq = 0 (m).
    pub params: Params,
    /// Virtual carriage position of each axis at the home pose (joint positions 0) (m).
    pub q_home: [f64; 3],
    /// Index into [`Mechanism::joints`] of each axis's drive (screw) joint.
    pub drive_joint: [usize; 3],
    /// Index into [`Mechanism::joints`] of each axis's carriage guide joint.
    pub guide_joint: [usize; 3],
    /// Link index of the effector.
    pub effector: usize,
    /// Link index of the tip frame.
    pub tip: usize,
    /// Effector joint radius minus carriage joint offset (m): carriage travel = q + this.
    pub joint_radius_difference: f64,
    /// Every rod: the link whose origin is its carriage-end joint point, and its effector-end
    /// joint point in the effector frame (m).
    pub rods: Vec<(usize, Vector3<f64>)>,
}

impl Mechanism {
    /// Walk up from `link` to the carriage of one of the drives; returns (carriage link, the
    /// joint just below the carriage on the way).
    pub(super) fn carriage_above(&self, mut link: usize, carriages: &[usize]) -> Option<(usize, usize)> {
        let mut below = None;
        loop {
            if carriages.contains(&link) {
                return below.map(|j| (link, j));
            }
            let j = self.parent_joint(link)?;
            below = Some(j);
            link = self.joints[j].parent;
        }
    }

    /// Derive the nominal virtual-link model: rod lengths from the joint points of each
    /// parallelogram, the virtual carriage positions and the probe length, all at the home
    /// pose. The effector is the link that the closures' children and the rods meet in; the
    /// tip is the link named `tip`.
    pub fn virtual_link(&self) -> Result<VirtualLink, MechanismError> {
        let pose = self.home_poses();
        let drives: Vec<usize> = (0..self.joints.len())
            .filter(|&j| self.joints[j].drive.is_some())
            .collect();
        if drives.len() != 3 {
            let mut lines: Vec<usize> = drives.iter().map(|&j| self.drive_site(j).0).collect();
            lines.sort_unstable();
            let at = if lines.is_empty() {
                String::new()
            } else {
                let l: Vec<String> = lines.iter().map(ToString::to_string).collect();
                format!(", at line{} {}", if l.len() > 1 { "s" } else { "" }, l.join(", "))
            };
            return Err(self.err(format!(
                "expected 3 ball-screw drives (<pcmm:drive>), found {}{at}",
                drives.len()
            )));
        }
        let tip = self
            .link_index("tip")
            .ok_or_else(|| self.err("no link named `tip` (the probe-ball centre)".into()))?;
        let effector = match self.closures.first() {
            Some(c) => c.child,
            None => return Err(self.err("no <pcmm:loop_closure>: cannot find the effector".into())),
        };
        if let Some(c) = self.closures.iter().find(|c| c.child != effector) {
            return Err(self.err_at(
                c.line,
                format!("pcmm:loop_closure {}", c.name),
                "every loop closure must end on the same link (the effector)".into(),
            ));
        }
        let carriages: Vec<usize> = drives
            .iter()
            .map(|&j| self.joints[j].drive.as_ref().map_or(0, |d| d.carriage))
            .collect();
        // Connection points on the effector: each closure, and the tree joint into the effector.
        let mut ends: Vec<(usize, Point3<f64>)> = Vec::new(); // (link the rod end belongs to, world point)
        for c in &self.closures {
            ends.push((c.parent, pose[c.child] * Point3::from(c.child_anchor)));
        }
        // A tree joint into the effector from one rod (a joint other than a floating one) ends
        // that rod there: the rod end is the origin of the link just above the effector.
        let into_eff = self
            .parent_joint(effector)
            .ok_or_else(|| self.err("the effector has no parent joint".into()))?;
        if self.joints[into_eff].kind != JointKind::Floating {
            let tree_end_link = self.joints[into_eff].parent;
            ends.push((
                tree_end_link,
                Point3::from(pose[tree_end_link].translation.vector),
            ));
        }
        let p = Point3::from(pose[effector].translation.vector);
        let mut per_axis: Vec<Vec<(Point3<f64>, Point3<f64>)>> = vec![Vec::new(); 3];
        let mut rods = Vec::new();
        for (link, e) in ends {
            let (carriage, below) = self.carriage_above(link, &carriages).ok_or_else(|| {
                self.err(format!(
                    "rod link `{}` is not below a carriage",
                    self.links[link].name
                ))
            })?;
            let c = Point3::from(pose[self.joints[below].child].translation.vector);
            rods.push((self.joints[below].child, (pose[effector].inverse() * e).coords));
            let axis = carriages.iter().position(|&k| k == carriage).unwrap_or(0);
            per_axis[axis].push((c, e));
        }
        let mut rod = [0.0; 3];
        let mut q_home = [0.0; 3];
        let mut drive_joint = [0; 3];
        let mut guide_joint = [0; 3];
        let mut radius_diff = 0.0;
        for (k, &dj) in drives.iter().enumerate() {
            // Which of the paper's axes this drive is: by the rail direction in the world.
            let jd = &self.joints[dj];
            let u = pose[jd.parent].rotation * jd.origin.rotation * jd.axis;
            let axis = (0..3)
                .find(|&i| {
                    (u.x - AXES[i][0]).abs() < 1e-9 && (u.y - AXES[i][1]).abs() < 1e-9 && u.z.abs() < 1e-9
                })
                .ok_or_else(|| {
                    let (line, element) = self.drive_site(dj);
                    self.err_at(
                        line,
                        element,
                        format!(
                            "drive `{}` is not along one of the paper's axes u_0, u_1, u_2 (its axis is {u:?})",
                            jd.name
                        ),
                    )
                })?;
            let pairs = &per_axis[k];
            let (line, element) = self.drive_site(dj);
            if pairs.len() != 2 {
                return Err(self.err_at(
                    line,
                    element,
                    format!("axis {axis}: expected a pair of rods, found {}", pairs.len()),
                ));
            }
            let d0 = pairs[0].1 - pairs[0].0;
            let d1 = pairs[1].1 - pairs[1].0;
            if (d0 - d1).norm() > 1e-9 {
                return Err(self.err_at(
                    line,
                    element,
                    format!(
                        "axis {axis}: the two rods are not an equal parallel pair (differ by {:.3} µm)",
                        (d0 - d1).norm() * 1e6
                    ),
                ));
            }
            rod[axis] = 0.5 * (d0.norm() + d1.norm());
            let c_mid = Point3::from((pairs[0].0.coords + pairs[1].0.coords) / 2.0);
            let e_mid = Point3::from((pairs[0].1.coords + pairs[1].1.coords) / 2.0);
            let qv = (c_mid - (e_mid - p)).coords;
            let along = qv.x * AXES[axis][0] + qv.y * AXES[axis][1];
            let off = (qv - Vector3::new(along * AXES[axis][0], along * AXES[axis][1], 0.0)).norm();
            if off > 1e-9 {
                return Err(self.err_at(
                    line,
                    element,
                    format!(
                        "axis {axis}: the virtual carriage point is {:.3} µm off the axis line in the base plane",
                        off * 1e6
                    ),
                ));
            }
            q_home[axis] = along;
            let carriage = jd.drive.as_ref().map_or(0, |d| d.carriage);
            let gj = self
                .parent_joint(carriage)
                .ok_or_else(|| self.err("carriage without guide joint".into()))?;
            if self.joints[gj].kind != JointKind::Prismatic {
                return Err(self.err_at(
                    jd.drive.as_ref().map_or(0, |d| d.line),
                    "pcmm:drive".into(),
                    format!(
                        "the guide of carriage `{}` (joint `{}`, driven by `{}`) must be prismatic, found {:?}",
                        self.links[carriage].name, self.joints[gj].name, self.joints[dj].name, self.joints[gj].kind
                    ),
                ));
            }
            guide_joint[axis] = gj;
            drive_joint[axis] = dj;
            // Carriage travel along the rail (from the rail frame) = q + this difference.
            let travel = self.joints[gj]
                .origin
                .translation
                .vector
                .dot(&self.joints[gj].axis);
            radius_diff = travel - along;
        }
        let t = pose[tip].translation.vector;
        if (t.x - p.x).abs() > 1e-9 || (t.y - p.y).abs() > 1e-9 {
            return Err(self.err("the tip is not straight below the effector's reference point".into()));
        }
        Ok(VirtualLink {
            params: Params {
                rod,
                dq: [0.0; 3],
                probe: p.z - t.z,
            },
            q_home,
            drive_joint,
            guide_joint,
            effector,
            tip,
            joint_radius_difference: radius_diff,
            rods,
        })
    }
}
