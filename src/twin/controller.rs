//! The twin: world, drives, controller, stepping and readings.

use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::build::{Built, insert, to_iso, to_na, to_vec};
use super::drive::Trapezoid;
use crate::kinematics::{KinematicsError, inverse};
use crate::urdf::{Mechanism, UrdfError, VirtualLink};

/// Solver settings for one phase: rapier substeps per step × PGS iterations per substep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stepping {
    /// `IntegrationParameters::num_solver_iterations` (substeps).
    pub substeps: usize,
    /// `IntegrationParameters::num_internal_pgs_iterations`.
    pub iterations: usize,
}

/// Twin settings. Defaults: 1 ms steps with 4 substeps × 1 iteration in transit (closures held
/// to a few µm, enough to move), 0.25 ms steps with 16 × 16 while settling for 0.1 s (the
/// static error scales with the substep squared; measured ≤ 50 nm over the verification
/// volume, see the README).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwinConfig {
    /// Time step in transit (s).
    pub dt: f64,
    /// Time step while settling (s): the static closure error scales with the substep
    /// squared, so the readings are taken at a finer step.
    pub settle_dt: f64,
    /// Solver settings while the axes move.
    pub transit: Stepping,
    /// Solver settings while settling at a pose (where readings are taken).
    pub settle: Stepping,
    /// Settling time after a move (s).
    pub settle_time: f64,
    /// Gravitational acceleration along −z (m/s²).
    pub gravity: f64,
}

impl Default for TwinConfig {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            settle_dt: 0.25e-3,
            transit: Stepping {
                substeps: 16,
                iterations: 4,
            },
            settle: Stepping {
                substeps: 16,
                iterations: 16,
            },
            settle_time: 0.1,
            gravity: 9.81,
        }
    }
}

/// Why the twin cannot go on.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TwinError {
    /// The machine description is unusable.
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    /// The commanded tip is not reachable by the nominal model.
    #[error("target not reachable: {0}")]
    Kinematics(#[from] KinematicsError),
    /// A carriage target is outside the guide's travel.
    #[error(
        "axis {axis}: target carriage travel {travel_mm:.3} mm is outside the guide [{min_mm:.3}, {max_mm:.3}] mm"
    )]
    OutOfTravel {
        /// Axis.
        axis: usize,
        /// Requested travel from home (mm).
        travel_mm: f64,
        /// Lower limit (mm).
        min_mm: f64,
        /// Upper limit (mm).
        max_mm: f64,
    },
    /// The simulation produced non-finite values.
    #[error("the physics became non-finite at t = {time:.4} s")]
    Unstable {
        /// Simulated time (s).
        time: f64,
    },
}

/// What the twin reads at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    /// Simulated time (s).
    pub time: f64,
    /// True probe-ball centre from the world (m).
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

/// Observer of the twin's stepping (rerun logging implements it); `()` observes nothing.
pub trait TwinObserver {
    /// After every step.
    fn observe_step(&mut self, _twin: &Twin) {}
}

impl TwinObserver for () {}

#[derive(Debug, Clone)]
struct Axis {
    nut_link: usize,
    carriage_link: usize,
    u: Vector3<f64>,
    nut_home: Vector3<f64>,
    carriage_home: Vector3<f64>,
    count_len: f64,
    /// Commanded (and, with the stiff servo, actual) motor position in counts from home.
    counts: f64,
    /// Physical offset of the nut at count 0 (m): ramps to the homing error at start.
    offset: f64,
    zero_error: f64,
    profile: Option<(Trapezoid, f64)>,
    vmax_counts: f64,
    amax_counts: f64,
    travel_limits: (f64, f64),
}

/// A physics twin of the PCMM.
pub struct Twin {
    world: PhysicsWorld,
    mech: Mechanism,
    vl: VirtualLink,
    built: Built,
    cfg: TwinConfig,
    axes: Vec<Axis>,
    time: f64,
    steps: u64,
}

impl std::fmt::Debug for Twin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Twin")
            .field("time", &self.time)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl Twin {
    /// Build the world from `mech` at its home pose, then home the axes (apply each drive's
    /// zero-offset error through a slow move) and settle.
    pub fn new(mech: Mechanism, cfg: TwinConfig) -> Result<Self, TwinError> {
        let vl = mech.virtual_link()?;
        let mut world = PhysicsWorld::new();
        world.gravity = rapier3d_f64::math::Vector::new(0.0, 0.0, -cfg.gravity);
        world.integration_parameters.dt = cfg.dt;
        let built = insert(&mech, &mut world);
        let home = mech.home_poses();
        let mut axes = Vec::new();
        for axis in 0..3 {
            let j = &mech.joints[vl.drive_joint[axis]];
            let d = j.drive.as_ref().expect("drive joint");
            let g = &mech.joints[vl.guide_joint[axis]];
            let u = home[j.parent].rotation * j.origin.rotation * j.axis;
            axes.push(Axis {
                nut_link: j.child,
                carriage_link: d.carriage,
                u,
                nut_home: home[j.child].translation.vector,
                carriage_home: home[d.carriage].translation.vector,
                count_len: d.count_length(),
                counts: 0.0,
                offset: 0.0,
                zero_error: d.zero_offset_error,
                profile: None,
                vmax_counts: d.max_speed / d.count_length(),
                amax_counts: d.max_accel / d.count_length(),
                travel_limits: (g.lower, g.upper),
            });
        }
        let mut twin = Self {
            world,
            mech,
            vl,
            built,
            cfg,
            axes,
            time: 0.0,
            steps: 0,
        };
        twin.home(&mut ())?;
        Ok(twin)
    }

    /// The description the twin was built from.
    #[must_use]
    pub fn mechanism(&self) -> &Mechanism {
        &self.mech
    }

    /// The nominal virtual-link model derived from the description.
    #[must_use]
    pub fn virtual_link(&self) -> &VirtualLink {
        &self.vl
    }

    /// Settings.
    #[must_use]
    pub fn config(&self) -> &TwinConfig {
        &self.cfg
    }

    /// Simulated time (s).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// World pose of link `l` (its URDF frame).
    #[must_use]
    pub fn link_pose(&self, l: usize) -> Isometry3<f64> {
        let body = &self.world.bodies[self.built.body_of_link[l]];
        to_iso(body.position()) * self.built.link_in_body[l]
    }

    fn apply_homing(&mut self, observer: &mut dyn TwinObserver) -> Result<(), TwinError> {
        let errs: Vec<f64> = self.axes.iter().map(|a| a.zero_error).collect();
        if errs.iter().all(|e| *e == 0.0) {
            return Ok(());
        }
        // Ramp the physical nut offsets to the homing errors (counts stay 0).
        let ramps: Vec<Trapezoid> = self
            .axes
            .iter()
            .map(|a| Trapezoid::new(0.0, a.zero_error, 0.01, 0.1))
            .collect();
        let duration = ramps.iter().map(Trapezoid::duration).fold(0.0, f64::max);
        let t0 = self.time;
        while self.time - t0 < duration {
            let t = self.time + self.cfg.dt - t0;
            for (a, r) in self.axes.iter_mut().zip(&ramps) {
                a.offset = r.position(t);
            }
            self.step(self.cfg.transit, observer)?;
        }
        for a in &mut self.axes {
            a.offset = a.zero_error;
        }
        Ok(())
    }

    /// Homing: apply the drives' zero-offset errors, then settle.
    pub fn home(&mut self, observer: &mut dyn TwinObserver) -> Result<Reading, TwinError> {
        self.apply_homing(observer)?;
        self.settle(observer)
    }

    /// One step of `dt` with the given solver settings: drives advance, then physics.
    pub fn step(&mut self, stepping: Stepping, observer: &mut dyn TwinObserver) -> Result<(), TwinError> {
        self.step_dt(self.cfg.dt, stepping, observer)
    }

    /// One step of `dt` (s) with the given solver settings.
    pub fn step_dt(
        &mut self,
        dt: f64,
        stepping: Stepping,
        observer: &mut dyn TwinObserver,
    ) -> Result<(), TwinError> {
        let t_next = self.time + dt;
        for a in &mut self.axes {
            if let Some((p, t0)) = a.profile {
                a.counts = p.position(t_next - t0);
                if t_next - t0 >= p.duration() {
                    a.profile = None;
                }
            }
            let s = a.counts * a.count_len + a.offset;
            let target = a.nut_home + a.u * s;
            let h = self.built.body_of_link[a.nut_link];
            if let Some(b) = self.world.bodies.get_mut(h) {
                b.set_next_kinematic_translation(to_vec(&target));
            }
        }
        let ip = &mut self.world.integration_parameters;
        // Warm-starting reuses the last step's impulses; after a change of step they would be
        // applied over the wrong duration (a kick of dt_old/dt_new), so skip it once.
        ip.warmstart_coefficient = if ip.dt == dt { 1.0 } else { 0.0 };
        ip.dt = dt;
        ip.num_solver_iterations = stepping.substeps.max(1);
        ip.num_internal_pgs_iterations = stepping.iterations.max(1);
        self.world.step();
        self.time = t_next;
        self.steps += 1;
        let eff = self.world.bodies[self.built.body_of_link[self.vl.effector]].translation();
        if !(eff.x.is_finite() && eff.y.is_finite() && eff.z.is_finite()) {
            return Err(TwinError::Unstable { time: self.time });
        }
        observer.observe_step(self);
        Ok(())
    }

    /// Settle for the configured time with the fine solver settings, then read.
    pub fn settle(&mut self, observer: &mut dyn TwinObserver) -> Result<Reading, TwinError> {
        let n = (self.cfg.settle_time / self.cfg.settle_dt).round() as usize;
        for _ in 0..n {
            self.step_dt(self.cfg.settle_dt, self.cfg.settle, observer)?;
        }
        Ok(self.reading())
    }

    /// Start moves of the motors to `targets` (counts from home) and step in transit until
    /// every axis has arrived; then settle and read.
    pub fn move_counts(
        &mut self,
        targets: [i64; 3],
        observer: &mut dyn TwinObserver,
    ) -> Result<Reading, TwinError> {
        for (axis, a) in self.axes.iter().enumerate() {
            let travel = targets[axis] as f64 * a.count_len + a.zero_error;
            if travel < a.travel_limits.0 || travel > a.travel_limits.1 {
                return Err(TwinError::OutOfTravel {
                    axis,
                    travel_mm: travel * 1e3,
                    min_mm: a.travel_limits.0 * 1e3,
                    max_mm: a.travel_limits.1 * 1e3,
                });
            }
        }
        for (a, &t) in self.axes.iter_mut().zip(&targets) {
            let p = Trapezoid::new(a.counts, t as f64, a.vmax_counts, a.amax_counts);
            a.profile = Some((p, self.time));
        }
        while self.axes.iter().any(|a| a.profile.is_some()) {
            self.step(self.cfg.transit, observer)?;
        }
        self.settle(observer)
    }

    /// Encoder targets that put the tip at `tip` (m) according to the nominal model.
    pub fn counts_for(&self, tip: &Vector3<f64>) -> Result<[i64; 3], TwinError> {
        let qm = inverse(&self.vl.params, tip)?;
        let mut c = [0i64; 3];
        for i in 0..3 {
            c[i] = ((qm[i] - self.vl.q_home[i]) / self.axes[i].count_len).round() as i64;
        }
        Ok(c)
    }

    /// Move the tip to `tip` (m) through the nominal inverse kinematics, settle and read.
    pub fn move_to(
        &mut self,
        tip: &Vector3<f64>,
        observer: &mut dyn TwinObserver,
    ) -> Result<Reading, TwinError> {
        let c = self.counts_for(tip)?;
        self.move_counts(c, observer)
    }

    /// The current reading.
    #[must_use]
    pub fn reading(&self) -> Reading {
        let tip = self.link_pose(self.vl.tip).translation.vector;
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

    /// Constraint force (N) that the backlash joint of `axis` transmits along the screw, from
    /// its last impulse: the axial preload of the carriage against the nut.
    #[must_use]
    pub fn screw_force(&self, axis: usize) -> f64 {
        let dj = self.vl.drive_joint[axis];
        self.built
            .backlash_joints
            .iter()
            .find(|(j, _)| *j == dj)
            .and_then(|(_, h)| self.world.impulse_joints.get(*h))
            .map_or(0.0, |j| j.impulses[0] / self.world.integration_parameters.dt)
    }
}
