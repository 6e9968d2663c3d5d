//! The masses that load the mechanism, derived from the description: the input of the
//! statics ([`crate::mechanics`]).

use nalgebra::Vector3;

use super::{Mechanism, MechanismError};

/// One physical rod of the machine, at the home pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodMass {
    /// The axis (carriage) it belongs to.
    pub axis: usize,
    /// Its carriage-end joint point at the home pose (m, world).
    pub carriage_end_home: Vector3<f64>,
    /// Its effector-end joint point relative to the effector's virtual vertex P (m).
    pub effector_anchor: Vector3<f64>,
    /// The part of the rod's (and its end links') mass carried by the effector end (kg).
    pub effector_end_mass: f64,
    /// Its whole mass, links at both ends included (kg).
    pub mass: f64,
}

/// The masses that load the mechanism, derived from the machine description.
#[derive(Debug, Clone, PartialEq)]
pub struct MassModel {
    /// Mass of the effector and everything rigidly attached to it (probe, stylus, ball) (kg).
    pub effector_mass: f64,
    /// Its centre of mass relative to the virtual vertex P (m).
    pub effector_com: Vector3<f64>,
    /// The six physical rods.
    pub rods: Vec<RodMass>,
    /// Virtual carriage position of each axis at the home pose (m).
    pub q_home: [f64; 3],
    /// Coulomb friction of each carriage guide (N).
    pub guide_friction: [f64; 3],
    /// Gravitational acceleration along −z (m/s²).
    pub gravity: f64,
}

impl MassModel {
    /// Total weight the effector side carries: effector plus the effector-end shares of the
    /// rods (N).
    #[must_use]
    pub fn effector_side_weight(&self) -> f64 {
        (self.effector_mass + self.rods.iter().map(|r| r.effector_end_mass).sum::<f64>()) * self.gravity
    }
}

impl Mechanism {
    /// The masses that load the mechanism (for [`crate::mechanics`]): the effector with all that
    /// is rigidly attached to it, and per rod the links between its carriage-end joint and the
    /// effector, each split between the two ends by the lever rule along the rod. `gravity` in
    /// m/s².
    pub fn mass_model(&self, gravity: f64) -> Result<MassModel, MechanismError> {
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
            rods.push(RodMass {
                axis,
                carriage_end_home: c,
                effector_anchor: anchor,
                effector_end_mass: end,
                mass,
            });
        }
        Ok(MassModel {
            effector_mass,
            effector_com,
            rods,
            q_home: vl.q_home,
            guide_friction: std::array::from_fn(|i| self.joints[vl.guide_joint[i]].friction),
            gravity,
        })
    }
}
