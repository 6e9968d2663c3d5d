//! The twin: world, drives, controller, stepping and readings.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::build::{Built, insert, to_iso, to_na, to_vec};
use super::drive::Trapezoid;
use crate::kinematics::{KinematicsError, Params, forward, inverse, joint_jacobian};
use crate::mechanics::rod_end_forces;
use crate::mechanism::MassModel;
use crate::mechanism::{Mechanism, MechanismError, VirtualLink};

/// One stepping regime: step length and rapier's solver effort per step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// Step length (s).
    pub dt: f64,
    /// Solver substeps per step (`IntegrationParameters::num_solver_iterations`).
    pub substeps: usize,
    /// PGS iterations per substep (`IntegrationParameters::num_internal_pgs_iterations`).
    pub iterations: usize,
    /// Run each substep as a rapier step of its own: the servos, the clearance planes and the
    /// force readings then follow every substep (the nut's load is averaged over them, where
    /// rapier keeps only the last substep's impulse, which alternates on a limit at rest).
    /// Costs a little per substep; used where readings are taken.
    pub split: bool,
}

impl Phase {
    /// Length of one solver substep (s): the constraint error under load grows with its square.
    #[must_use]
    pub fn substep(&self) -> f64 {
        self.dt / self.substeps.max(1) as f64
    }
}

/// Twin settings.
///
/// The static error of rapier's soft constraints under gravity grows with the substep length
/// squared and falls with the PGS iterations; the cost is ~17 µs per substep plus ~0.6 µs per
/// iteration here. So moves run coarse (`transit`, a few hundred nm of closure error) and
/// readings are taken fine (`fine`, ≈ 10-30 nm); after a switch to fine the error settles in
/// about 2 ms. Measured figures: README, "Fidelity versus speed".
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwinConfig {
    /// While the axes move.
    pub transit: Phase,
    /// The last stretch of a probing approach before its fine steps (from
    /// `CycleSettings::fine_distance` on): a substep between the transit's and the fine one, so
    /// that neither switch of settings is too large a step for a carriage held by its guide
    /// friction inside its backlash dead band (docs/twin.md).
    pub approach: Phase,
    /// Where readings are taken: settling at a pose, the last stretch of a probing approach.
    pub fine: Phase,
    /// Settling ends when the tip has moved less than this per second over the last
    /// `settle_window` (m/s).
    pub settle_speed: f64,
    /// See `settle_speed` (s).
    pub settle_window: f64,
    /// Settling never takes longer than this (s); a reading is still taken.
    pub settle_max: f64,
    /// Gravitational acceleration along −z (m/s²).
    pub gravity: f64,
    /// Longest move the controller accepts (s of simulated time).
    pub max_move_time: f64,
    /// Feed the statics' rod-end forces forward: before every rapier step each closure
    /// joint's load from the statics of the true machine at the current tip position and
    /// force (the effector's and rods' weights, the tip force) is applied as an equal and
    /// opposite pair of forces on the rod and the effector at the joint point. A bilateral
    /// joint takes any such internal pair, so the motion is the same; the solver only has to
    /// find the rest (the inertial loads). rapier does not warm-start joints on multibody links,
    /// and its solver starts every substep from zero impulses: without this, the loop closures
    /// sag under the gravity load by ~3.5·g·h² per PGS shortfall (docs/rapier-facts.md).
    pub feedforward: bool,
}

impl Default for TwinConfig {
    fn default() -> Self {
        Self {
            transit: Phase {
                dt: 0.5e-3,
                substeps: 4,
                iterations: 24,
                split: false,
            },
            approach: Phase {
                dt: 0.25e-3,
                substeps: 8,
                iterations: 16,
                split: false,
            },
            fine: Phase {
                dt: 0.25e-3,
                substeps: 8,
                iterations: 16,
                split: true,
            },
            settle_speed: 2e-6,
            settle_window: 3e-3,
            settle_max: 0.1,
            gravity: 9.81,
            max_move_time: 30.0,
            feedforward: true,
        }
    }
}

/// Why the twin cannot go on.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TwinError {
    /// The machine description is unusable.
    #[error(transparent)]
    Mechanism(#[from] MechanismError),
    /// The commanded tip is not reachable by the controller's model.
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
    /// A move would take longer than the configured limit.
    #[error(
        "a move of {duration_s:.1} s exceeds the limit of {limit_s:.1} s (drive speed or acceleration too low?)"
    )]
    TooLong {
        /// Its duration (s).
        duration_s: f64,
        /// The limit (s).
        limit_s: f64,
    },
}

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
    vmax: f64,
    amax: f64,
    travel_limits: (f64, f64),
}

/// What the servos are doing.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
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
    fn duration(&self) -> f64 {
        match self {
            Self::Axes(p) => p.iter().map(Trapezoid::duration).fold(0.0, f64::max),
            Self::Line { s, .. } => s.duration(),
            Self::Stop { v0, a, .. } => v0 / a,
        }
    }

    /// The commanded tip at time `tau` into the motion (Cartesian motions only).
    fn tip(&self, tau: f64) -> Option<Vector3<f64>> {
        match *self {
            Self::Axes(_) => None,
            Self::Line { start, dir, s } => Some(start + dir * s.position(tau)),
            Self::Stop { start, dir, v0, a } => {
                let t = tau.clamp(0.0, v0 / a);
                Some(start + dir * (v0 * t - 0.5 * a * t * t))
            }
        }
    }

    fn speed(&self, tau: f64) -> f64 {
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
    motion: Option<(Motion, f64)>,
    held: [f64; 3],
    control: Params,
    q_home: [f64; 3],
    count_len: [f64; 3],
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

/// A physics twin of the PCMM.
pub struct Twin {
    world: PhysicsWorld,
    mech: Mechanism,
    vl: VirtualLink,
    built: Built,
    cfg: TwinConfig,
    axes: Vec<Axis>,
    /// The controller's kinematic model (what the control software believes).
    control: Params,
    motion: Option<(Motion, f64)>,
    /// The controller's commanded tip after the last Cartesian motion.
    cmd_tip: Vector3<f64>,
    /// Force on the probe ball for the next step (N, world).
    tip_force: Vector3<f64>,
    time: f64,
    steps: u64,
    last_phase: Phase,
    /// Nut loads over the last step (N).
    screw: [f64; 3],
    /// The machine's masses, when the description gives them (always when some joint has
    /// play): the statics that load the play and that [`TwinConfig::feedforward`] applies.
    mass: Option<MassModel>,
    /// Some joint has free play (its joint point moves under the statics' load).
    has_play: bool,
    /// The force fed forward at each joint with clearance over the last rapier step (N, world,
    /// on the socket body; zero where none was): part of the joint's load.
    fed_forward: Vec<Vector3<f64>>,
    /// For each joint with clearance, the rod ([`VirtualLink::rods`]) whose effector end it is.
    rod_of_clearance: Vec<Option<usize>>,
    /// Mass of the effector and what is rigidly attached to it (kg; 0 when unknown).
    effector_mass: f64,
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
    /// zero-offset error through a slow move) and settle. The controller believes the
    /// virtual-link model derived from `mech` (see [`Twin::with_controller`]).
    pub fn new(mech: Mechanism, cfg: TwinConfig) -> Result<Self, TwinError> {
        let params = mech.virtual_link()?.params;
        Self::with_controller(mech, cfg, params)
    }

    /// As [`Twin::new`], with the controller's kinematic model `control` (e.g. the nominal
    /// design while `mech` is the true machine).
    pub fn with_controller(mech: Mechanism, cfg: TwinConfig, control: Params) -> Result<Self, TwinError> {
        let vl = mech.virtual_link()?;
        let mut world = PhysicsWorld::new();
        world.gravity = rapier3d_f64::math::Vector::new(0.0, 0.0, -cfg.gravity);
        world.integration_parameters.dt = cfg.transit.dt;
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
                vmax: d.max_speed,
                amax: d.max_accel,
                travel_limits: (g.lower, g.upper),
            });
        }
        let cmd_tip = forward(&control, &vl.q_home)?;
        let mut twin = Self {
            world,
            mech,
            vl,
            built,
            cfg,
            axes,
            control,
            motion: None,
            cmd_tip,
            tip_force: Vector3::zeros(),
            time: 0.0,
            steps: 0,
            last_phase: cfg.transit,
            screw: [0.0; 3],
            mass: None,
            has_play: false,
            fed_forward: Vec::new(),
            rod_of_clearance: Vec::new(),
            effector_mass: 0.0,
        };
        twin.effector_mass = twin.mech.mass_model(cfg.gravity).map_or(0.0, |m| m.effector_mass);
        twin.rod_of_clearance = twin.rods_of_clearances();
        twin.has_play = twin.built.clearance.iter().any(|c| !c.region.is_point());
        twin.mass = if twin.has_play {
            Some(twin.mech.mass_model(cfg.gravity)?)
        } else {
            twin.mech.mass_model(cfg.gravity).ok()
        };
        twin.fed_forward = vec![Vector3::zeros(); twin.built.clearance.len()];
        twin.home(&mut ())?;
        Ok(twin)
    }

    /// Mass of the effector and everything rigidly attached to it (probe, stylus, ball), kg;
    /// 0 when the description's masses do not give one.
    #[must_use]
    pub fn effector_mass(&self) -> f64 {
        self.effector_mass
    }

    /// The description the twin was built from.
    #[must_use]
    pub fn mechanism(&self) -> &Mechanism {
        &self.mech
    }

    /// The virtual-link model derived from the description (the machine as built).
    #[must_use]
    pub fn virtual_link(&self) -> &VirtualLink {
        &self.vl
    }

    /// The controller's kinematic model.
    #[must_use]
    pub fn controller(&self) -> &Params {
        &self.control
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

    /// The settings of the last rapier step: the phase of the last [`Twin::step`], or one
    /// substep of it (its `dt / substeps` and one substep) when that phase is split.
    #[must_use]
    pub fn last_world_phase(&self) -> Phase {
        self.last_phase
    }

    /// World pose of link `l` (its URDF frame).
    #[must_use]
    pub fn link_pose(&self, l: usize) -> Isometry3<f64> {
        let body = &self.world.bodies[self.built.body_of_link[l]];
        to_iso(body.position()) * self.built.link_in_body[l]
    }

    /// The true probe-ball centre (m).
    #[must_use]
    pub fn tip(&self) -> Vector3<f64> {
        self.link_pose(self.vl.tip).translation.vector
    }

    /// Where the controller believes the tip is commanded to be (m).
    #[must_use]
    pub fn commanded_tip(&self) -> Vector3<f64> {
        self.cmd_tip
    }

    /// Whether a motion is under way.
    #[must_use]
    pub fn moving(&self) -> bool {
        self.motion.is_some()
    }

    /// The commanded path speed of a Cartesian motion now (m/s); 0 at rest or in axis moves.
    #[must_use]
    pub fn path_speed(&self) -> f64 {
        self.motion.map_or(0.0, |(m, t0)| m.speed(self.time - t0))
    }

    /// Set the force (N, world) that acts on the probe ball during the next step (a probing
    /// contact): it loads the effector and, through it, the joints' clearances.
    pub fn set_tip_force(&mut self, f: Vector3<f64>) {
        self.tip_force = f;
    }

    fn apply_homing(&mut self, observer: &mut dyn TwinObserver) -> Result<(), TwinError> {
        if self.axes.iter().all(|a| a.zero_error == 0.0) {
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
            let t = self.time + self.cfg.transit.dt - t0;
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

    /// The current commanded motion, to evaluate later ([`CommandedPath`]).
    #[must_use]
    pub fn commanded_path(&self) -> CommandedPath {
        CommandedPath {
            motion: self.motion,
            held: std::array::from_fn(|i| self.axes[i].counts),
            control: self.control,
            q_home: self.vl.q_home,
            count_len: std::array::from_fn(|i| self.axes[i].count_len),
        }
    }

    /// Motor positions (counts from home, continuous) that the servos command at time `t` (s):
    /// the active motion evaluated there (also a little past its current step, to latch after
    /// a latency), or the held positions.
    pub fn counts_at(&self, t: f64) -> Result<[f64; 3], TwinError> {
        self.commanded_path().counts_at(t)
    }

    /// Continuous motor positions (counts from home) that put the tip at `tip` (m) by the
    /// controller's model.
    fn counts_of_tip(&self, tip: &Vector3<f64>) -> Result<[f64; 3], TwinError> {
        let qm = inverse(&self.control, tip)?;
        Ok(std::array::from_fn(|i| {
            (qm[i] - self.vl.q_home[i]) / self.axes[i].count_len
        }))
    }

    /// The encoder counts a latch at time `t` reads (whole counts from home).
    pub fn latch(&self, t: f64) -> Result<[i64; 3], TwinError> {
        Ok(self.counts_at(t)?.map(|c| c.floor() as i64))
    }

    /// The encoder-derived carriage positions `q^m` (m) of whole counts.
    #[must_use]
    pub fn q_of_counts(&self, counts: &[i64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.vl.q_home[i] + counts[i] as f64 * self.axes[i].count_len)
    }

    /// One step of `phase` (see [`Phase::split`]), then the observer.
    pub fn step(&mut self, phase: Phase, observer: &mut dyn TwinObserver) -> Result<(), TwinError> {
        let f = self.tip_force;
        self.step_with(phase, observer, &mut move |_| f)
    }

    /// [`Twin::step`] with the force on the tip taken from `tip_force` before every rapier step
    /// (every substep of a split phase): a contact force that follows the overlap within the
    /// step, where one held over the step lags it by a step's advance.
    pub fn step_with(
        &mut self,
        phase: Phase,
        observer: &mut dyn TwinObserver,
        tip_force: &mut dyn FnMut(&Twin) -> Vector3<f64>,
    ) -> Result<(), TwinError> {
        let (calls, sub) = if phase.split && phase.substeps > 1 {
            (
                phase.substeps,
                Phase {
                    dt: phase.dt / phase.substeps as f64,
                    substeps: 1,
                    split: false,
                    ..phase
                },
            )
        } else {
            (1, phase)
        };
        let mut load = [0.0; 3];
        for _ in 0..calls {
            self.tip_force = tip_force(self);
            self.world_step(sub)?;
            for (i, l) in load.iter_mut().enumerate() {
                *l += self.last_substep_screw_force(i) / calls as f64;
            }
        }
        self.screw = load;
        self.steps += 1;
        observer.observe_step(self);
        Ok(())
    }

    /// One rapier step of `phase`: the servos advance to the commanded positions at its end,
    /// the joints with clearance are re-aimed, the tip force is applied, then physics.
    fn world_step(&mut self, phase: Phase) -> Result<(), TwinError> {
        let t_next = self.time + phase.dt;
        let counts = self.counts_at(t_next)?;
        if let Some((m, t0)) = self.motion
            && t_next - t0 >= m.duration()
        {
            if let Some(tip) = m.tip(m.duration()) {
                self.cmd_tip = tip;
            }
            self.motion = None;
        }
        for (a, c) in self.axes.iter_mut().zip(counts) {
            a.counts = c;
            let s = a.counts * a.count_len + a.offset;
            let target = a.nut_home + a.u * s;
            let h = self.built.body_of_link[a.nut_link];
            if let Some(b) = self.world.bodies.get_mut(h) {
                b.set_next_kinematic_translation(to_vec(&target));
            }
        }
        // The rods' loads by the statics at the current pose and tip force (quasi-static: the
        // rods' and effector's inertia is left out).
        let loads = self
            .mass
            .as_ref()
            .filter(|_| self.has_play || self.cfg.feedforward)
            .and_then(|mass| rod_end_forces(mass, &self.vl.params, &self.tip(), &self.tip_force).ok());
        let load_of = |k: &Option<usize>| k.and_then(|k| loads.as_ref()?.get(k).copied());
        // The joint points with play move under them.
        if self.has_play {
            for (c, k) in self.built.clearance.iter_mut().zip(&self.rod_of_clearance) {
                if let Some(f) = load_of(k) {
                    let socket = to_iso(self.world.bodies[c.socket].position()).rotation;
                    c.update(&mut self.world.impulse_joints, &(socket.inverse() * f), phase.dt);
                }
            }
        }
        let tip_world = self.tip();
        let eff = self.built.body_of_link[self.vl.effector];
        if let Some(b) = self.world.bodies.get_mut(eff) {
            // The tip force of the last step goes, its moment about the centre of mass too
            // (rapier keeps a body's user torque until `reset_torques`).
            b.reset_forces(false);
            b.reset_torques(false);
            if self.tip_force != Vector3::zeros() {
                b.add_force_at_point(to_vec(&self.tip_force), to_vec(&tip_world), true);
            }
        }
        // The closures' loads fed forward (`TwinConfig::feedforward`): on the socket (the
        // effector) the rod's force, on the rod its reaction, both at the rod's joint point.
        for c in &self.built.clearance {
            if let Some(b) = self.world.bodies.get_mut(c.ball) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        for (i, (c, k)) in self
            .built
            .clearance
            .iter()
            .zip(&self.rod_of_clearance)
            .enumerate()
        {
            self.fed_forward[i] = Vector3::zeros();
            if let Some(f) = load_of(k).filter(|_| self.cfg.feedforward) {
                let ball = to_iso(self.world.bodies[c.ball].position());
                let at = to_vec(&(ball * Point3::from(c.ball_anchor)).coords);
                self.world.bodies[c.socket].add_force_at_point(to_vec(&f), at, true);
                self.world.bodies[c.ball].add_force_at_point(to_vec(&-f), at, true);
                self.fed_forward[i] = f;
            }
        }
        let ip = &mut self.world.integration_parameters;
        // Warm-starting reuses the last step's impulses; after a change of step they would be
        // applied over the wrong duration (a kick of dt_old/dt_new), so skip it once. (Without
        // effect in this world: the coefficient acts on contacts, of which there are none, and
        // rapier warm-starts joints only with `warmstart_joints`, which stays off.)
        ip.warmstart_coefficient = if ip.dt == phase.dt && self.last_phase == phase {
            1.0
        } else {
            0.0
        };
        ip.dt = phase.dt;
        ip.num_solver_iterations = phase.substeps.max(1);
        ip.num_internal_pgs_iterations = phase.iterations.max(1);
        self.last_phase = phase;
        self.world.step();
        self.time = t_next;
        let e = self.world.bodies[eff].translation();
        if !(e.x.is_finite() && e.y.is_finite() && e.z.is_finite()) {
            return Err(TwinError::Unstable { time: self.time });
        }
        Ok(())
    }

    /// Settle with the fine settings until the tip is still (see [`TwinConfig::settle_speed`])
    /// or the time limit passes, then read.
    pub fn settle(&mut self, observer: &mut dyn TwinObserver) -> Result<Reading, TwinError> {
        let fine = self.cfg.fine;
        let window = (self.cfg.settle_window / fine.dt).ceil().max(1.0) as usize;
        let max = (self.cfg.settle_max / fine.dt).ceil() as usize;
        let mut history: std::collections::VecDeque<Vector3<f64>> = std::collections::VecDeque::new();
        for k in 0..max.max(window + 1) {
            self.step(fine, observer)?;
            history.push_back(self.tip());
            if history.len() > window + 1 {
                history.pop_front();
            }
            if history.len() == window + 1 && k >= window {
                let moved = (history[window] - history[0]).norm();
                let still = history
                    .iter()
                    .zip(history.iter().skip(1))
                    .all(|(a, b)| (b - a).norm() <= self.cfg.settle_speed * fine.dt);
                if still && moved <= self.cfg.settle_speed * self.cfg.settle_window {
                    break;
                }
            }
        }
        Ok(self.reading())
    }

    /// Step with `phase` until the current motion is over.
    pub fn run_motion(&mut self, phase: Phase, observer: &mut dyn TwinObserver) -> Result<(), TwinError> {
        while self.motion.is_some() {
            self.step(phase, observer)?;
        }
        Ok(())
    }

    fn check_travel(&self, counts: &[f64; 3]) -> Result<(), TwinError> {
        for (axis, a) in self.axes.iter().enumerate() {
            let travel = counts[axis] * a.count_len + a.zero_error;
            if travel < a.travel_limits.0 || travel > a.travel_limits.1 {
                return Err(TwinError::OutOfTravel {
                    axis,
                    travel_mm: travel * 1e3,
                    min_mm: a.travel_limits.0 * 1e3,
                    max_mm: a.travel_limits.1 * 1e3,
                });
            }
        }
        Ok(())
    }

    fn start(&mut self, m: Motion) -> Result<f64, TwinError> {
        let d = m.duration();
        if d.is_nan() || d > self.cfg.max_move_time {
            return Err(TwinError::TooLong {
                duration_s: d,
                limit_s: self.cfg.max_move_time,
            });
        }
        self.motion = Some((m, self.time));
        Ok(d)
    }

    /// Start moves of the motors to `targets` (counts from home), each along its own profile.
    pub fn start_axes(&mut self, targets: [i64; 3]) -> Result<f64, TwinError> {
        self.check_travel(&targets.map(|t| t as f64))?;
        let p: [Trapezoid; 3] = std::array::from_fn(|i| {
            let a = &self.axes[i];
            Trapezoid::new(
                a.counts,
                targets[i] as f64,
                a.vmax / a.count_len,
                a.amax / a.count_len,
            )
        });
        let d = self.start(Motion::Axes(p))?;
        let q = self.q_of_counts(&targets);
        self.cmd_tip = forward(&self.control, &q).unwrap_or(self.cmd_tip);
        Ok(d)
    }

    /// Start a coordinated straight-line move of the tip from the commanded position to `to`
    /// (m), all three axes synchronised so that the tip follows the line (controller's model).
    /// The path speed is at most `speed` (m/s, default: as fast as the drives allow) and the
    /// path acceleration at most `accel` (m/s², default: the drives' limit); both are also
    /// limited so that no motor exceeds its own limits anywhere on the line. Returns the
    /// duration (s).
    pub fn start_line(
        &mut self,
        to: &Vector3<f64>,
        speed: Option<f64>,
        accel: Option<f64>,
    ) -> Result<f64, TwinError> {
        let start = self.cmd_tip;
        let delta = to - start;
        let len = delta.norm();
        if len == 0.0 {
            return Ok(0.0);
        }
        let dir = delta / len;
        // The largest motor gain |dq_i/ds| along the line (at a few points; it varies slowly).
        let mut gain = [0.0f64; 3];
        for k in 0..=4 {
            let p = start + delta * (k as f64 / 4.0);
            let qm = inverse(&self.control, &p)?;
            self.check_travel(&std::array::from_fn(|i| {
                (qm[i] - self.vl.q_home[i]) / self.axes[i].count_len
            }))?;
            let j = joint_jacobian(&self.control, &qm)?;
            let dq = j.try_inverse().ok_or(KinematicsError::Singular {
                what: "joint Jacobian on the path",
                value: j.determinant(),
                limit: 0.0,
            })? * dir;
            for i in 0..3 {
                gain[i] = gain[i].max(dq[i].abs());
            }
        }
        // 5 % margin for the variation between the sampled points.
        let limit = |lim: fn(&Axis) -> f64| {
            (0..3)
                .map(|i| lim(&self.axes[i]) / (gain[i] * 1.05).max(1e-12))
                .fold(f64::INFINITY, f64::min)
        };
        let v = limit(|a| a.vmax).min(speed.unwrap_or(f64::INFINITY));
        let a = limit(|a| a.amax).min(accel.unwrap_or(f64::INFINITY));
        let d = self.start(Motion::Line {
            start,
            dir,
            s: Trapezoid::new(0.0, len, v, a),
        })?;
        Ok(d)
    }

    /// Path acceleration of the current Cartesian line motion (m/s²): the drives' limit along
    /// its line, or the speed asked for; `None` when no line motion runs.
    #[must_use]
    pub fn line_accel(&self) -> Option<f64> {
        match self.motion {
            Some((Motion::Line { s, .. }, _)) => Some(s.accel()),
            _ => None,
        }
    }

    /// Stop the current Cartesian motion, decelerating at `accel` (m/s²) from its speed at
    /// time `from` (s, not before the last step), along its line. Returns the stopping
    /// distance (m).
    pub fn start_stop(&mut self, from: f64, accel: f64) -> f64 {
        let Some((m, t0)) = self.motion else { return 0.0 };
        let (Some(start), Some(dir)) = (
            m.tip(from - t0),
            match m {
                Motion::Line { dir, .. } | Motion::Stop { dir, .. } => Some(dir),
                Motion::Axes(_) => None,
            },
        ) else {
            return 0.0;
        };
        let v0 = m.speed(from - t0);
        if v0 <= 0.0 {
            self.motion = None;
            self.cmd_tip = start;
            return 0.0;
        }
        self.motion = Some((
            Motion::Stop {
                start,
                dir,
                v0,
                a: accel,
            },
            from,
        ));
        v0 * v0 / (2.0 * accel)
    }

    /// Move the motors to `targets` (counts from home), step in transit until every axis has
    /// arrived, then settle and read.
    pub fn move_counts(
        &mut self,
        targets: [i64; 3],
        observer: &mut dyn TwinObserver,
    ) -> Result<Reading, TwinError> {
        self.start_axes(targets)?;
        self.run_motion(self.cfg.transit, observer)?;
        self.settle(observer)
    }

    /// Encoder targets that put the tip at `tip` (m) according to the controller's model.
    pub fn counts_for(&self, tip: &Vector3<f64>) -> Result<[i64; 3], TwinError> {
        Ok(self.counts_of_tip(tip)?.map(|c| c.round() as i64))
    }

    /// Move the tip to `tip` (m) through the controller's inverse kinematics (each axis on its
    /// own profile), settle and read.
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

    fn last_substep_screw_force(&self, axis: usize) -> f64 {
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

    /// Offsets of every joint with clearance from its socket centre (m, socket frames): for
    /// checks and logging.
    #[must_use]
    pub fn clearance_offsets(&self) -> Vec<Vector3<f64>> {
        self.built
            .clearance
            .iter()
            .map(|c| c.offset(&self.world.bodies))
            .collect()
    }

    /// For each joint with clearance, the rod ([`VirtualLink::rods`]) whose effector end its
    /// socket centre is at (`None`: not a rod end, e.g. a journal of the tree).
    fn rods_of_clearances(&self) -> Vec<Option<usize>> {
        let p = self.link_pose(self.vl.effector).translation.vector;
        self.built
            .clearance
            .iter()
            .map(|c| {
                let pose = to_iso(self.world.bodies[c.socket].position());
                let centre = (pose * Point3::from(c.socket_anchor)).coords;
                self.vl
                    .rods
                    .iter()
                    .position(|(_, anchor)| (centre - (p + anchor)).norm() <= 1e-4)
            })
            .collect()
    }

    /// The play region of each rod's effector-end joint, in world axes, in the order of
    /// [`VirtualLink::rods`] (`None`: no clearance there), by the matching made at construction
    /// ([`Twin::rods_of_clearances`]).
    pub(crate) fn clearance_regions_world(&self) -> Vec<Option<super::clearance::PlayRegion>> {
        use super::clearance::PlayRegion;
        (0..self.vl.rods.len())
            .map(|k| {
                let c = &self.built.clearance[self.clearance_of_rod(k)?];
                let rot = to_iso(self.world.bodies[c.socket].position()).rotation;
                Some(match c.region {
                    PlayRegion::Ellipsoid { axis, a, r } => PlayRegion::Ellipsoid {
                        axis: rot * axis,
                        a,
                        r,
                    },
                    PlayRegion::Cylinder { axis, a, r } => PlayRegion::Cylinder {
                        axis: rot * axis,
                        a,
                        r,
                    },
                })
            })
            .collect()
    }

    /// The joint with clearance at rod `k`'s effector end, if any (index into the clearances).
    fn clearance_of_rod(&self, k: usize) -> Option<usize> {
        self.rod_of_clearance.iter().position(|r| *r == Some(k))
    }

    /// Load (N, world) each joint with clearance carried over the last substep, read from its
    /// impulses plus the statics' force fed forward at it ([`TwinConfig::feedforward`]): the
    /// force its ball presses the socket with, in the order of the joints (for checks and
    /// logging).
    #[must_use]
    pub fn clearance_forces(&self) -> Vec<Vector3<f64>> {
        let ip = &self.world.integration_parameters;
        let h = ip.dt / ip.num_solver_iterations.max(1) as f64;
        self.built
            .clearance
            .iter()
            .zip(&self.fed_forward)
            .map(|(c, fed)| {
                let socket = to_iso(self.world.bodies[c.socket].position());
                socket.rotation * c.load(&self.world.impulse_joints, h) + fed
            })
            .collect()
    }

    /// Load (N, world) the joint at each rod's effector end carried over the last substep, read
    /// from its impulses and the force fed forward ([`Twin::clearance_forces`]), in the order of
    /// [`VirtualLink::rods`] (`None`: that end has no joint with clearance).
    #[must_use]
    pub fn rod_end_loads(&self) -> Vec<Option<Vector3<f64>>> {
        let loads = self.clearance_forces();
        (0..self.vl.rods.len())
            .map(|k| self.clearance_of_rod(k).map(|c| loads[c]))
            .collect()
    }

    /// World position of a point fixed in link `l` (m).
    #[must_use]
    pub fn point_of(&self, l: usize, p: &Vector3<f64>) -> Vector3<f64> {
        (self.link_pose(l) * Point3::from(*p)).coords
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped_twin(cfg: TwinConfig) -> Twin {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/pcmm.urdf");
        let m = crate::urdf::load_urdf(&path).unwrap();
        Twin::new(m, cfg).unwrap()
    }

    /// A tip force acts for the step it is set for and no longer: neither its force nor its
    /// moment about the effector's centre of mass stays on the effector (rapier keeps a user
    /// torque until it is reset; the moment of every contact force used to pile up on the
    /// effector, 0.19 N·m after a few touches of the Table 1 plan). Without the statics fed
    /// forward, which put the rods' forces on the effector too.
    #[test]
    fn a_tip_force_leaves_nothing_on_the_effector() {
        let mut t = shipped_twin(TwinConfig {
            feedforward: false,
            ..TwinConfig::default()
        });
        let cfg = *t.config();
        let eff = t.built.body_of_link[t.vl.effector];
        t.set_tip_force(Vector3::new(0.05, -0.03, 0.02));
        for _ in 0..4 {
            t.step(cfg.fine, &mut ()).unwrap();
        }
        let b = &t.world.bodies[eff];
        assert!(b.user_torque().length() > 1e-4, "{:?}", b.user_torque());
        t.set_tip_force(Vector3::zeros());
        t.step(cfg.fine, &mut ()).unwrap();
        let b = &t.world.bodies[eff];
        assert_eq!(b.user_force(), rapier3d_f64::math::Vector::ZERO);
        assert_eq!(b.user_torque(), rapier3d_f64::math::Vector::ZERO);
    }

    /// Physics that became non-finite is reported as `Unstable` with the time, not carried on
    /// into NaN readings. (rapier clamps infinite forces and velocities, so the state is broken
    /// directly here.)
    #[test]
    fn non_finite_physics_is_reported_as_unstable() {
        let m = crate::mechanism::standard::pcmm(&Default::default()).unwrap();
        let mut t = Twin::new(m, TwinConfig::default()).unwrap();
        let eff = t.built.body_of_link[t.vl.effector];
        let b = &mut t.world.bodies[eff];
        b.set_translation(rapier3d_f64::math::Vector::new(f64::NAN, 0.0, 0.1), true);
        let cfg = *t.config();
        let e = t.step(cfg.transit, &mut ()).unwrap_err();
        assert!(matches!(e, TwinError::Unstable { time } if time > 0.0), "{e:?}");
    }
}
