//! The owned, validated machine description. SI units; poses as nalgebra isometries.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use crate::kinematics::{AXES, Params};

/// Kind of a tree joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid.
    Fixed,
    /// One rotation about `axis`, limited.
    Revolute,
    /// One rotation about `axis`, unlimited.
    Continuous,
    /// One translation along `axis`.
    Prismatic,
    /// No constraint: the child moves freely (held by loop closures).
    Floating,
}

/// Shape of a visual or collision element (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// Box with full side lengths.
    Box {
        /// Side lengths (m).
        size: [f64; 3],
    },
    /// Cylinder along the local z axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// A visual or collision shape of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeDesc {
    /// Geometry.
    pub kind: ShapeKind,
    /// Pose in the link frame.
    pub origin: Isometry3<f64>,
    /// RGBA colour, when the URDF gives one.
    pub rgba: Option<[f64; 4]>,
}

/// A link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkDesc {
    /// Name.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass and principal frame of the inertia, in the link frame.
    pub inertial_origin: Isometry3<f64>,
    /// Inertia tensor about the centre of mass in the inertial frame (kg·m²).
    pub inertia: Matrix3<f64>,
    /// Visual shapes.
    pub visuals: Vec<ShapeDesc>,
    /// Collision shapes.
    pub collisions: Vec<ShapeDesc>,
}

/// Bearing free play of a joint (m): across its axis (radial) and along it (axial).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Clearance {
    /// Radial clearance: total play across the joint axis (m).
    pub radial: f64,
    /// Axial clearance: total play along the joint axis (m).
    pub axial: f64,
}

/// A ball-screw drive on a prismatic joint whose child is the nut.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// Link index of the carriage the nut pushes.
    pub carriage: usize,
    /// Screw lead (m per revolution).
    pub lead: f64,
    /// Encoder counts per motor revolution (lines × quadrature).
    pub counts_per_rev: u32,
    /// Homing error: the nut's true position at encoder count 0 minus the nominal (m); the
    /// paper's Δq.
    pub zero_offset_error: f64,
    /// Profile speed limit (m/s).
    pub max_speed: f64,
    /// Profile acceleration limit (m/s²).
    pub max_accel: f64,
    /// Nut–carriage dead band, total width (m).
    pub backlash: f64,
    /// Line of the `<pcmm:drive>` element (for messages).
    pub line: usize,
}

impl Drive {
    /// Length of one encoder count (m).
    #[must_use]
    pub fn count_length(&self) -> f64 {
        self.lead / f64::from(self.counts_per_rev)
    }
}

/// A tree joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDesc {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Child frame in the parent frame at joint position 0.
    pub origin: Isometry3<f64>,
    /// Unit axis in the child (joint) frame.
    pub axis: Vector3<f64>,
    /// Lower limit (m or rad).
    pub lower: f64,
    /// Upper limit (m or rad).
    pub upper: f64,
    /// Coulomb friction of the joint (N or N·m), from `<dynamics friction>`.
    pub friction: f64,
    /// Free play, when the joint has `<pcmm:clearance>`.
    pub clearance: Option<Clearance>,
    /// The ball-screw drive, when the joint has `<pcmm:drive>`.
    pub drive: Option<Drive>,
}

/// A loop-closing joint (spherical), between a point of `parent` and a point of `child`.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureDesc {
    /// Name.
    pub name: String,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Joint point in the parent link frame (m).
    pub parent_anchor: Vector3<f64>,
    /// Joint point in the child link frame (m).
    pub child_anchor: Vector3<f64>,
    /// Free play.
    pub clearance: Option<Clearance>,
    /// Line of the `<pcmm:loop_closure>` element (for messages).
    pub line: usize,
}

/// The machine: links, tree joints (parents before children), closures.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    /// Robot name.
    pub name: String,
    /// Links; index 0 is the root.
    pub links: Vec<LinkDesc>,
    /// Tree joints, ordered so that every parent link is reached before its children.
    pub joints: Vec<JointDesc>,
    /// Loop closures.
    pub closures: Vec<ClosureDesc>,
    /// The touch-trigger probe, when the URDF declares one (`<pcmm:probe>`).
    pub probe: Option<ProbeElement>,
    /// Where the description came from (for messages).
    pub source: String,
}

/// The `<pcmm:probe>` element: which link is the stylus ball, and the probe's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeElement {
    /// Link of the stylus ball (with a sphere collision shape).
    pub ball: usize,
    /// The probe (its ball radius from that link's sphere).
    pub model: crate::probe::ProbeModel,
    /// Line of the element.
    pub line: usize,
}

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
    /// Index of the link called `name`.
    #[must_use]
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the tree joint whose child is `link`.
    #[must_use]
    pub fn parent_joint(&self, link: usize) -> Option<usize> {
        self.joints.iter().position(|j| j.child == link)
    }

    /// World pose of every link with all joints at position 0 (the home pose).
    #[must_use]
    pub fn home_poses(&self) -> Vec<Isometry3<f64>> {
        let mut pose = vec![Isometry3::identity(); self.links.len()];
        for j in &self.joints {
            pose[j.child] = pose[j.parent] * j.origin;
        }
        pose
    }

    fn err(&self, message: String) -> super::UrdfError {
        super::UrdfError::Mechanism {
            file: self.source.clone(),
            message,
        }
    }

    /// An error of the element `element` at `line` of the source.
    fn err_at(&self, line: usize, element: String, message: String) -> super::UrdfError {
        super::UrdfError::Element {
            file: self.source.clone(),
            line,
            element,
            message,
        }
    }

    /// The drive of joint `j` and its element's name, for [`Self::err_at`].
    fn drive_site(&self, j: usize) -> (usize, String) {
        let line = self.joints[j].drive.as_ref().map_or(0, |d| d.line);
        (line, format!("pcmm:drive in joint {}", self.joints[j].name))
    }

    /// Every closure's two points must coincide at the home pose (≤ 1 nm), or the physics
    /// world would start torn.
    pub fn check_closures(&self) -> Result<(), super::UrdfError> {
        let pose = self.home_poses();
        for c in &self.closures {
            let a = pose[c.parent] * Point3::from(c.parent_anchor);
            let b = pose[c.child] * Point3::from(c.child_anchor);
            let d = (a - b).norm();
            if d > 1e-9 {
                return Err(self.err_at(
                    c.line,
                    format!("pcmm:loop_closure {}", c.name),
                    format!(
                        "loop closure `{}`: its frames do not coincide at the home pose ({:.3} µm apart; expected ≤ 1 nm)",
                        c.name,
                        d * 1e6
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Walk up from `link` to the carriage of one of the drives; returns (carriage link, the
    /// joint just below the carriage on the way).
    fn carriage_above(&self, mut link: usize, carriages: &[usize]) -> Option<(usize, usize)> {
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
    pub fn virtual_link(&self) -> Result<VirtualLink, super::UrdfError> {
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

/// What an override changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Override {
    /// Clearance (m) of a joint or closure.
    Clearance(Clearance),
    /// Backlash width (m) of a drive joint.
    Backlash(f64),
    /// Homing zero-offset error (m) of a drive joint.
    ZeroOffsetError(f64),
    /// Coulomb friction (N or N·m) of a joint.
    Friction(f64),
}

impl Mechanism {
    /// Apply `what` to the joint or closure called `name`. Errors say what was expected.
    pub fn apply(&mut self, name: &str, what: Override) -> Result<(), String> {
        if let Override::Clearance(c) = what {
            if c.radial < 0.0 || c.axial < 0.0 || !c.radial.is_finite() || !c.axial.is_finite() {
                return Err(format!("clearance of `{name}` must be ≥ 0"));
            }
            if let Some(cl) = self.closures.iter_mut().find(|c| c.name == name) {
                cl.clearance = Some(c);
                return Ok(());
            }
        }
        let Some(j) = self.joints.iter_mut().find(|j| j.name == name) else {
            let closures: Vec<&str> = self.closures.iter().map(|c| c.name.as_str()).collect();
            return Err(format!(
                "no joint{} named `{name}` in {}",
                if matches!(what, Override::Clearance(_)) {
                    " or loop closure"
                } else {
                    ""
                },
                self.source
            ) + &if matches!(what, Override::Clearance(_)) {
                format!(" (closures: {})", closures.join(", "))
            } else {
                String::new()
            });
        };
        match what {
            Override::Clearance(c) => {
                if j.clearance.is_none() {
                    return Err(format!(
                        "joint `{name}` carries no <pcmm:clearance> in the URDF (only such joints are realised with free play)"
                    ));
                }
                j.clearance = Some(c);
            }
            Override::Friction(f) => {
                if !(f.is_finite() && f >= 0.0) {
                    return Err(format!("friction of `{name}` must be ≥ 0"));
                }
                // Friction acts on the tree's prismatic and revolute joints (the guides, the
                // rods' pivots); a drive's nut is moved by its servo and a fixed joint does not
                // move: friction there would be silently ignored.
                if j.drive.is_some() || !matches!(j.kind, JointKind::Prismatic | JointKind::Revolute) {
                    return Err(format!(
                        "joint `{name}` takes no friction (a {}): friction acts on prismatic and revolute joints that are not ball-screw drives, e.g. the guides `axis_i_guide`",
                        if j.drive.is_some() {
                            "ball-screw drive, moved by its servo"
                        } else {
                            "joint that does not slide or turn"
                        }
                    ));
                }
                j.friction = f;
            }
            Override::Backlash(b) | Override::ZeroOffsetError(b) => {
                let Some(d) = j.drive.as_mut() else {
                    return Err(format!("joint `{name}` is not a ball-screw drive (<pcmm:drive>)"));
                };
                match what {
                    Override::Backlash(_) => {
                        if !(b.is_finite() && b >= 0.0) {
                            return Err(format!("backlash of `{name}` must be ≥ 0"));
                        }
                        d.backlash = b;
                    }
                    _ => {
                        if !b.is_finite() {
                            return Err(format!("zero offset error of `{name}` must be finite"));
                        }
                        d.zero_offset_error = b;
                    }
                }
            }
        }
        Ok(())
    }

    /// The same machine with every clearance, backlash and homing error set to zero.
    #[must_use]
    pub fn without_imperfections(&self) -> Self {
        let mut m = self.clone();
        for j in &mut m.joints {
            if j.clearance.is_some() {
                j.clearance = Some(Clearance::default());
            }
            if let Some(d) = &mut j.drive {
                d.backlash = 0.0;
                d.zero_offset_error = 0.0;
            }
        }
        for c in &mut m.closures {
            if c.clearance.is_some() {
                c.clearance = Some(Clearance::default());
            }
        }
        m
    }

    /// Names of the joints and closures that carry a clearance element.
    #[must_use]
    pub fn clearance_sites(&self) -> Vec<String> {
        self.joints
            .iter()
            .filter(|j| j.clearance.is_some())
            .map(|j| j.name.clone())
            .chain(
                self.closures
                    .iter()
                    .filter(|c| c.clearance.is_some())
                    .map(|c| c.name.clone()),
            )
            .collect()
    }
}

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
}

impl Mechanism {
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

    /// The masses that load the mechanism (for [`crate::statics`]): the effector with all that
    /// is rigidly attached to it, and per rod the links between its carriage-end joint and the
    /// effector, each split between the two ends by the lever rule along the rod. `gravity` in
    /// m/s².
    pub fn mass_model(&self, gravity: f64) -> Result<crate::statics::MassModel, super::UrdfError> {
        let vl = self.virtual_link()?;
        let home = self.home_poses();
        let com = |l: usize| (home[l] * self.links[l].inertial_origin).translation.vector;
        let effector_group = self.rigid_group(vl.effector);
        let p = home[vl.effector].translation.vector;
        let effector_mass: f64 = effector_group.iter().map(|&l| self.links[l].mass).sum();
        let effector_com = if effector_mass > 0.0 {
            effector_group
                .iter()
                .map(|&l| com(l) * self.links[l].mass)
                .sum::<Vector3<f64>>()
                / effector_mass
                - p
        } else {
            Vector3::zeros()
        };
        let carriages: Vec<usize> = vl
            .drive_joint
            .iter()
            .map(|&j| self.joints[j].drive.as_ref().map_or(0, |d| d.carriage))
            .collect();
        // Is `l` below `top` without passing through the effector's rigid group?
        let in_chain = |mut l: usize, top: usize| loop {
            if effector_group.contains(&l) {
                return false;
            }
            if l == top {
                return true;
            }
            match self.parent_joint(l) {
                Some(j) => l = self.joints[j].parent,
                None => return false,
            }
        };
        let mut rods = Vec::with_capacity(vl.rods.len());
        for &(top, anchor) in &vl.rods {
            let (carriage, _) = self
                .carriage_above(top, &carriages)
                .ok_or_else(|| self.err(format!("rod `{}` is not below a carriage", self.links[top].name)))?;
            let axis = carriages.iter().position(|&c| c == carriage).unwrap_or(0);
            let c = home[top].translation.vector;
            let e = p + anchor;
            let len = (e - c).norm();
            let n = (e - c) / len;
            let (mut mass, mut end) = (0.0, 0.0);
            for l in (0..self.links.len()).filter(|&l| in_chain(l, top)) {
                let m = self.links[l].mass;
                let lambda = ((com(l) - c).dot(&n) / len).clamp(0.0, 1.0);
                mass += m;
                end += lambda * m;
            }
            rods.push(crate::statics::RodMass {
                axis,
                carriage_end_home: c,
                effector_anchor: anchor,
                effector_end_mass: end,
                mass,
            });
        }
        Ok(crate::statics::MassModel {
            effector_mass,
            effector_com,
            rods,
            q_home: vl.q_home,
            guide_friction: std::array::from_fn(|i| self.joints[vl.guide_joint[i]].friction),
            gravity,
        })
    }
}

impl Mechanism {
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
    ) -> Result<Self, super::UrdfError> {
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
                p.model.ball_radius = r;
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
