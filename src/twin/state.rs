//! The twin: its state (the rapier world, the axes, the controller's model) and its
//! construction; what it is and where its bodies are.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::prelude::*;

use super::build::{Built, insert};
use super::config::{Phase, TwinConfig};
use super::error::TwinError;
use super::profile::Motion;
use crate::kinematics::{Params, forward};
use crate::mechanism::MassModel;
use crate::mechanism::{Mechanism, VirtualLink};
use crate::numerics::glam::to_iso;

#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) nut_link: usize,
    pub(super) carriage_link: usize,
    pub(super) u: Vector3<f64>,
    pub(super) nut_home: Vector3<f64>,
    pub(super) carriage_home: Vector3<f64>,
    pub(super) count_len: f64,
    /// Commanded (and, with the stiff servo, actual) motor position in counts from home.
    pub(super) counts: f64,
    /// Physical offset of the nut at count 0 (m): ramps to the homing error at start.
    pub(super) offset: f64,
    pub(super) zero_error: f64,
    pub(super) vmax: f64,
    pub(super) amax: f64,
    pub(super) travel_limits: (f64, f64),
}

/// A physics twin of the PCMM.
pub struct Twin {
    pub(super) world: PhysicsWorld,
    pub(super) mech: Mechanism,
    pub(super) vl: VirtualLink,
    pub(super) built: Built,
    pub(super) cfg: TwinConfig,
    pub(super) axes: Vec<Axis>,
    /// The controller's kinematic model (what the control software believes).
    pub(super) control: Params,
    pub(super) motion: Option<(Motion, f64)>,
    /// The controller's commanded tip after the last Cartesian motion.
    pub(super) cmd_tip: Vector3<f64>,
    /// Force on the probe ball for the next step (N, world).
    pub(super) tip_force: Vector3<f64>,
    pub(super) time: f64,
    pub(super) steps: u64,
    pub(super) last_phase: Phase,
    /// Nut loads over the last step (N).
    pub(super) screw: [f64; 3],
    /// The machine's masses, when the description gives them (always when some joint has
    /// play): the statics that load the play and that [`TwinConfig::feedforward`] applies.
    pub(super) mass: Option<MassModel>,
    /// Some joint has free play (its joint point moves under the statics' load).
    pub(super) has_play: bool,
    /// The balls' load includes the inertia of the commanded acceleration (always, but for
    /// the test that shows check (g) fails without it).
    pub(super) play_inertia: bool,
    /// The force fed forward at each joint with clearance over the last rapier step (N, world,
    /// on the socket body; zero where none was): part of the joint's load.
    pub(super) fed_forward: Vec<Vector3<f64>>,
    /// For each joint with clearance, the rod ([`VirtualLink::rods`]) whose effector end it is.
    pub(super) rod_of_clearance: Vec<Option<usize>>,
    /// Mass of the effector and what is rigidly attached to it (kg; 0 when unknown).
    pub(super) effector_mass: f64,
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
            play_inertia: true,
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

    /// World position of a point fixed in link `l` (m).
    #[must_use]
    pub fn point_of(&self, l: usize, p: &Vector3<f64>) -> Vector3<f64> {
        (self.link_pose(l) * Point3::from(*p)).coords
    }

    /// Set the force (N, world) that acts on the probe ball during the next step (a probing
    /// contact): it loads the effector and, through it, the joints' clearances.
    pub fn set_tip_force(&mut self, f: Vector3<f64>) {
        self.tip_force = f;
    }
}
