//! Poses and link groups of the machine: the poses of the analytic model at a tip position
//! (for drawing), the links rigidly attached to a link, and the stylus ball.

use nalgebra::{Isometry3, Vector3};

use super::{JointKind, Mechanism, ShapeKind, VirtualLink};

impl Mechanism {
    /// World poses of every link for the analytic model at tip `tip` (m) with carriage
    /// positions `q` (virtual, m): carriages and nuts translated along their axes, the effector
    /// subtree translated with the tip, each rod's links turned by the smallest rotation from
    /// its home direction to the new one. For drawing the analytic simulation (the twin has
    /// its own poses); the rod turn is not the universal joints' exact decomposition.
    #[must_use]
    pub fn analytic_poses(&self, vl: &VirtualLink, q: &[f64; 3], tip: &Vector3<f64>) -> Vec<Isometry3<f64>> {
        let home = self.home_poses();
        let mut pose = home.clone();
        let p_home = home[vl.effector].translation.vector;
        let p_new = tip + Vector3::new(0.0, 0.0, vl.params.probe);
        // Which "mover" each link follows: 0 = fixed, 1..=3 = carriage/nut of axis, 10+k = rod k,
        // 100 = effector.
        let mut mover = vec![0usize; self.links.len()];
        let mut shift = [Vector3::zeros(); 3];
        for axis in 0..3 {
            let dj = &self.joints[vl.drive_joint[axis]];
            let u = home[dj.parent].rotation * dj.origin.rotation * dj.axis;
            shift[axis] = u * (q[axis] - vl.q_home[axis]);
            mover[dj.child] = 1 + axis;
            mover[self.joints[vl.guide_joint[axis]].child] = 1 + axis;
        }
        for (k, (c, _)) in vl.rods.iter().enumerate() {
            mover[*c] = 10 + k;
        }
        mover[vl.effector] = 100;
        // Propagate down the tree (joints are ordered parents first); the effector wins over a rod.
        for j in &self.joints {
            if mover[j.child] == 0 || (mover[j.parent] == 100) {
                mover[j.child] = mover[j.parent];
            }
        }
        for (l, m) in mover.iter().enumerate() {
            pose[l] = match *m {
                0 => home[l],
                1..=3 => nalgebra::Translation3::from(shift[m - 1]) * home[l],
                100 => nalgebra::Translation3::from(p_new - p_home) * home[l],
                k => {
                    let (c, anchor) = vl.rods[k - 10];
                    let axis = (0..3).find(|&a| {
                        let mut x = c;
                        loop {
                            if mover[x] == 1 + a {
                                return true;
                            }
                            match self.parent_joint(x) {
                                Some(j) => x = self.joints[j].parent,
                                None => return false,
                            }
                        }
                    });
                    let s = axis.map_or(Vector3::zeros(), |a| shift[a]);
                    let c_home = home[c].translation.vector;
                    let e_home = p_home + anchor;
                    let c_new = c_home + s;
                    let e_new = p_new + anchor;
                    let rot =
                        nalgebra::UnitQuaternion::rotation_between(&(e_home - c_home), &(e_new - c_new))
                            .unwrap_or_else(nalgebra::UnitQuaternion::identity);
                    let rel = home[l].translation.vector - c_home;
                    Isometry3::from_parts(
                        nalgebra::Translation3::from(c_new + rot * rel),
                        rot * home[l].rotation,
                    )
                }
            };
        }
        pose
    }

    /// Links rigidly attached to `link` through fixed joints (both ways), `link` included.
    #[must_use]
    pub fn rigid_group(&self, link: usize) -> Vec<usize> {
        let mut group = vec![link];
        let mut k = 0;
        while k < group.len() {
            let l = group[k];
            for j in self.joints.iter().filter(|j| j.kind == JointKind::Fixed) {
                for (a, b) in [(j.parent, j.child), (j.child, j.parent)] {
                    if a == l && !group.contains(&b) {
                        group.push(b);
                    }
                }
            }
            k += 1;
        }
        group
    }

    /// The link of the stylus ball: the probe element's, else the nearest link at or above the
    /// tip with a sphere collision shape.
    #[must_use]
    pub fn ball_link(&self, tip: usize) -> Option<usize> {
        if let Some(p) = &self.probe {
            return Some(p.ball);
        }
        let mut l = tip;
        loop {
            if self.links[l]
                .collisions
                .iter()
                .any(|c| matches!(c.kind, ShapeKind::Sphere { .. }))
            {
                return Some(l);
            }
            l = self.joints[self.parent_joint(l)?].parent;
        }
    }
}
