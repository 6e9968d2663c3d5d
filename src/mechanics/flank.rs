//! Which flank of its ball-screw nut each carriage bears on when the probe triggers: the truth
//! of an analytic machine with backlash, and the models that predict it from what a real
//! machine knows (its nominal geometry, masses, guide friction and probe).
//!
//! Convention (shared with the physics twin): the flank of axis `i` is nut − carriage along
//! screw `i`. The encoder reads the nut, so the virtual carriage is `q^m + Δq − flank`. The
//! bearing sign `s_i` is `+1` when the carriage presses outward on its nut (carriage − nut =
//! +b/2, flank = −b/2: the rods push every carriage outward under gravity) and `−1` inward;
//! the identification's backlash term is `s_i·b_i/2` ([`crate::identify::Backlash`]).
//!
//! The axial force of carriage `i` on its nut while it moves is the rods' load (gravity of the
//! effector, probe and rods, plus the probe's contact force, [`virtual_statics`]) minus the
//! guide friction, which opposes the motion ([`nut_load`]). What a touch is to this model is a
//! [`Contact`]: a tip, the direction of motion and the surface normal, whatever planned it.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::statics::{nut_load, virtual_statics};
use crate::kinematics::{KinematicsError, Params, inverse, joint_jacobian};
use crate::mechanism::MassModel;

/// A probing contact as the flank models need it: where the probe tip is at the trigger, the
/// direction it moves in, and the surface it touches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Probe-ball centre at the trigger (m).
    pub tip: Vector3<f64>,
    /// Unit direction of the probe's motion into the surface.
    pub direction: Vector3<f64>,
    /// Outward unit normal of the surface at the contact: the contact force on the ball is
    /// along it.
    pub normal: Vector3<f64>,
}

/// A carriage slower than this fraction of the carriages' speed is taken as at rest by the
/// direction-only model (its sign is then uncertain).
pub const AT_REST: f64 = 0.05;

/// Trigger force of a touch-trigger probe (N): lateral (perpendicular to the stylus, which
/// points along −z) and axial. A kinematic-resistive probe triggers at a low force sideways
/// (a moment about its seat) and a high one along the stylus (lifting the seat); in between
/// the force follows the ellipse `F(θ) = F_xy·F_z / sqrt((F_z sin θ)² + (F_xy cos θ)²)`, θ
/// the angle between the contact normal and the stylus axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriggerForce {
    /// Lateral trigger force (N).
    pub lateral: f64,
    /// Axial trigger force (N).
    pub axial: f64,
}

impl TriggerForce {
    /// The contact force on the probe ball at the trigger (N): along the outward surface
    /// normal `normal` (the sphere pushes the ball away), of the magnitude above.
    #[must_use]
    pub fn contact_force(&self, normal: &Vector3<f64>) -> Vector3<f64> {
        let cos = normal.z.abs().min(1.0);
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let (fx, fz) = (self.lateral, self.axial);
        let denom = ((fz * sin).powi(2) + (fx * cos).powi(2)).sqrt();
        let mag = if denom > 0.0 { fx * fz / denom } else { 0.0 };
        normal * mag
    }
}

/// What decides the flanks of a machine: its masses and guide friction, and the probe.
#[derive(Debug, Clone, PartialEq)]
pub struct FlankPhysics {
    /// Masses and guide friction ([`crate::mechanism::Mechanism::mass_model`]).
    pub mass: MassModel,
    /// The probe's trigger force.
    pub trigger: TriggerForce,
}

/// Carriage velocities (encoder coordinates, m per m of tip travel) when the tip at `tip`
/// moves along `direction`, through the joint Jacobian of `params`.
pub fn carriage_velocity(
    params: &Params,
    tip: &Vector3<f64>,
    direction: &Vector3<f64>,
) -> Result<Vector3<f64>, KinematicsError> {
    let qm = inverse(params, tip)?;
    let j = joint_jacobian(params, &qm)?;
    j.lu().solve(direction).ok_or(KinematicsError::Singular {
        what: "joint Jacobian in the flank model",
        value: j.determinant(),
        limit: 0.0,
    })
}

/// The axial force of each carriage on its nut (N, positive outward) at the trigger of contact
/// `p` on a machine of geometry `params`: statics under gravity and the probe's contact
/// force, minus the guide friction against each carriage's motion along `p.direction`.
pub fn nut_loads(physics: &FlankPhysics, params: &Params, p: &Contact) -> Result<[f64; 3], KinematicsError> {
    let v = carriage_velocity(params, &p.tip, &p.direction)?;
    let statics = virtual_statics(
        &physics.mass,
        params,
        &p.tip,
        &physics.trigger.contact_force(&p.normal),
    )?;
    let motion: [i8; 3] = std::array::from_fn(|i| {
        if v[i] > 0.0 {
            1
        } else if v[i] < 0.0 {
            -1
        } else {
            0
        }
    });
    Ok(nut_load(&physics.mass, &statics, motion))
}

/// The bearing sign of a load: outward (`+1`) for a load ≥ 0.
#[must_use]
pub fn bearing_of_load(load: f64) -> f64 {
    if load >= 0.0 { 1.0 } else { -1.0 }
}

/// A model that predicts the bearing signs of a touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlankModel {
    /// The carriage lags its nut: `s = −sign(v)` with `v` its velocity during the approach
    /// (nominal joint Jacobian); uncertain where the carriage is nearly at rest ([`AT_REST`]).
    Direction,
    /// The sign of the predicted nut load ([`nut_loads`] on the nominal geometry); uncertain
    /// where |load| is below the margin.
    Load,
    /// The source's true flank (an oracle: no real machine has it; the bound of what a perfect
    /// flank model would give).
    Truth,
}

impl FlankModel {
    /// Name as written in scenario files and reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Direction => "direction",
            Self::Load => "load",
            Self::Truth => "truth",
        }
    }
}

/// The prediction for one touch: the bearing sign per axis, and whether it is trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Predicted `s_i` per axis.
    pub bearing: [f64; 3],
    /// `false` when any axis is within the model's margin (the touch is left out of the fit).
    pub certain: bool,
}

/// The true bearing sign of each axis at a touch, from what the source recorded: the flank
/// (nut − carriage = −s·b/2) where there is backlash, else the sign of the carriage's axial
/// force on its nut; `None` where neither tells.
#[must_use]
pub fn true_bearing(flank: &[f64; 3], screw_force: Option<&[f64; 3]>) -> [Option<f64>; 3] {
    std::array::from_fn(|i| {
        if flank[i] != 0.0 {
            Some(if flank[i] < 0.0 { 1.0 } else { -1.0 })
        } else {
            screw_force.map(|f| bearing_of_load(f[i]))
        }
    })
}

/// Predict the bearing signs of contact `p` with `model` from the nominal geometry
/// `nominal`; `truth` ([`true_bearing`]) serves the oracle (an axis it cannot tell counts as
/// outward). `margin` is the load margin (N) of [`FlankModel::Load`].
pub fn predict(
    model: FlankModel,
    physics: &FlankPhysics,
    nominal: &Params,
    p: &Contact,
    truth: &[Option<f64>; 3],
    margin: f64,
) -> Result<Prediction, KinematicsError> {
    Ok(match model {
        FlankModel::Direction => {
            let v = carriage_velocity(nominal, &p.tip, &p.direction)?;
            let speed = v.norm();
            Prediction {
                bearing: std::array::from_fn(|i| if v[i] > 0.0 { -1.0 } else { 1.0 }),
                certain: (0..3).all(|i| v[i].abs() >= AT_REST * speed),
            }
        }
        FlankModel::Load => {
            let load = nut_loads(physics, nominal, p)?;
            Prediction {
                bearing: load.map(bearing_of_load),
                certain: load.iter().all(|l| l.abs() >= margin),
            }
        }
        FlankModel::Truth => Prediction {
            bearing: truth.map(|s| s.unwrap_or(1.0)),
            certain: true,
        },
    })
}

/// How a backlash-aware calibration corrects what the machine reads after it, as a controller
/// with backlash compensation does: each reading's flanks predicted by the calibration's flank
/// model (from the direction of the probe's motion, on the calibrated geometry), the
/// identified widths applied. The virtual carriage of a reading
/// is then `q^m + s_i·b_i/2` (the identification's backlash term, [`crate::identify::Backlash`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FlankCompensation {
    /// The flank model of the calibration.
    pub model: FlankModel,
    /// What the load model knows of the machine (the fit's predictor).
    pub physics: FlankPhysics,
    /// The geometry the predictions are made on: the calibrated one (the fit predicted its own
    /// touches' flanks on the nominal geometry, all it had; after it the controller knows
    /// better).
    pub geometry: Params,
    /// The identified width of each screw's dead band (m).
    pub width: [f64; 3],
    /// The load margin of [`FlankModel::Load`] (N).
    pub margin: f64,
}

impl FlankCompensation {
    /// The contact of a reading as the controller knows it: the tip where the readings `q`
    /// put it through [`FlankCompensation::geometry`], moving along `approach`, on a surface facing it
    /// (normal −approach: every probing move of a plan is along the surface normal).
    pub fn contact_of(&self, q: &[f64; 3], approach: &[f64; 3]) -> Result<Contact, KinematicsError> {
        let direction = Vector3::from(*approach);
        Ok(Contact {
            tip: crate::kinematics::forward(&self.geometry, q)?,
            direction,
            normal: -direction,
        })
    }

    /// The virtual-carriage offset `s_i·b_i/2` (m) of a reading at contact `p` (`truth`, the
    /// source's true bearing, serves the oracle). A test reading cannot be left out as an
    /// uncertain calibration touch is: the controller applies the model's sign on every axis,
    /// also within the model's margin (its best guess; the margin only says the fit should not
    /// rely on it). Only the oracle has nothing to guess from where the source did not know a
    /// flank: that axis is put mid-band (offset 0, an error of at most `b_i/2`).
    pub fn offset(&self, p: &Contact, truth: &[Option<f64>; 3]) -> Result<[f64; 3], KinematicsError> {
        let bearing: [f64; 3] = match self.model {
            FlankModel::Truth => truth.map(|s| s.unwrap_or(0.0)),
            model => predict(model, &self.physics, &self.geometry, p, truth, self.margin)?.bearing,
        };
        Ok(std::array::from_fn(|i| bearing[i] * self.width[i] * 0.5))
    }

    /// The reading `q` (m) of a touch moving along `approach`, compensated: `q + offset`.
    pub fn compensate(
        &self,
        q: &[f64; 3],
        approach: &[f64; 3],
        truth: &[Option<f64>; 3],
    ) -> Result<[f64; 3], KinematicsError> {
        let o = self.offset(&self.contact_of(q, approach)?, truth)?;
        Ok(std::array::from_fn(|i| q[i] + o[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanism::RodMass;

    fn physics(friction: f64) -> FlankPhysics {
        // The symmetric test machine of the statics module: 0.2 kg effector, 6 rods.
        let q_home = (0.29f64.powi(2) - 0.17f64.powi(2)).sqrt();
        let rods = (0..6)
            .map(|k| {
                let a = crate::kinematics::AXES[k / 2];
                let u = Vector3::new(a[0], a[1], 0.0);
                RodMass {
                    axis: k / 2,
                    carriage_end_home: u * (q_home + 0.05),
                    effector_anchor: u * 0.05,
                    effector_end_mass: 0.015,
                    mass: 0.03,
                }
            })
            .collect();
        FlankPhysics {
            mass: MassModel {
                effector_mass: 0.2,
                effector_com: Vector3::zeros(),
                rods,
                q_home: [q_home; 3],
                guide_friction: [friction; 3],
                gravity: 9.81,
            },
            trigger: TriggerForce {
                lateral: 0.05,
                axial: 0.6,
            },
        }
    }

    fn point(normal: Vector3<f64>, direction: Vector3<f64>) -> Contact {
        let c = Vector3::new(0.0, 0.0, 0.12);
        Contact {
            normal,
            tip: c + normal * 0.0137,
            direction,
        }
    }

    #[test]
    fn trigger_force_is_lateral_sideways_and_axial_along_the_stylus() {
        let t = TriggerForce {
            lateral: 0.05,
            axial: 0.6,
        };
        assert!((t.contact_force(&Vector3::z()) - Vector3::new(0.0, 0.0, 0.6)).norm() < 1e-15);
        assert!((t.contact_force(&Vector3::x()) - Vector3::new(0.05, 0.0, 0.0)).norm() < 1e-15);
        let n = Vector3::new(1.0, 0.0, 1.0).normalize();
        let m = t.contact_force(&n).norm();
        assert!(m > 0.05 && m < 0.6 && (m - 0.05 * 0.6 / (0.5f64 * (0.36 + 0.0025)).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn at_the_pole_friction_decides_between_the_flanks() {
        let p = Params::nominal();
        // Moving straight down onto the pole: every carriage moves outward.
        let down = point(Vector3::z(), -Vector3::z());
        let v = carriage_velocity(&p, &down.tip, &down.direction).unwrap();
        assert!(v.iter().all(|&x| x > 0.0));
        // By hand: the rods' outward load at the pole, 3 f sinε = W − F_z, load = f cosε.
        let ph = physics(2.0);
        let q = crate::kinematics::inverse_virtual(&p, &down.tip).unwrap();
        let h = down.tip.z + p.probe;
        let sin = h / (h * h + q[0] * q[0]).sqrt();
        let cos = (1.0 - sin * sin).sqrt();
        let w = ph.mass.effector_side_weight() - 0.6;
        let rod_load = w / (3.0 * sin) * cos;
        let load = nut_loads(&ph, &p, &down).unwrap();
        for l in load {
            assert!((l - (rod_load - 2.0)).abs() < 1e-9, "{l} vs {}", rod_load - 2.0);
        }
        // Friction 2 N above the ~1.5 N preload: the carriage lags, on the inner flank, as the
        // direction-only model says; without friction the preload holds it outward.
        let d = predict(FlankModel::Direction, &ph, &p, &down, &[None; 3], 0.1).unwrap();
        let l = predict(FlankModel::Load, &ph, &p, &down, &[None; 3], 0.1).unwrap();
        assert_eq!(d.bearing, [-1.0; 3]);
        assert_eq!(l.bearing, [-1.0; 3]);
        assert!(d.certain && l.certain);
        let l0 = predict(FlankModel::Load, &physics(0.0), &p, &down, &[None; 3], 0.1).unwrap();
        assert_eq!(l0.bearing, [1.0; 3]);
        // Friction equal to the load within the margin: uncertain.
        let near = predict(
            FlankModel::Load,
            &physics(rod_load - 0.05),
            &p,
            &down,
            &[None; 3],
            0.1,
        )
        .unwrap();
        assert!(!near.certain);
        // The oracle reads the flank: nut − carriage = −b/2 is the outward bearing; without
        // backlash, the sign of the screw force.
        let truth = true_bearing(&[-5e-6, 5e-6, 0.0], Some(&[0.0, 0.0, -0.3]));
        assert_eq!(truth, [Some(1.0), Some(-1.0), Some(-1.0)]);
        assert_eq!(true_bearing(&[0.0; 3], None), [None; 3]);
        let t = predict(FlankModel::Truth, &ph, &p, &down, &truth, 0.1).unwrap();
        assert_eq!(t.bearing, [1.0, -1.0, -1.0]);
    }
}
