//! The stepping loop: one step of a phase (split into its substeps or not), the rapier step
//! with the servos, the clearance, the tip force and the statics fed forward; settling,
//! running a motion to its end, homing.

use nalgebra::{Point3, Vector3};

use super::config::Phase;
use super::drive::Trapezoid;
use super::error::TwinError;
use super::readings::Reading;
use super::state::Twin;
use crate::mechanics::{rod_end_forces, rod_end_forces_accelerating};
use crate::numerics::glam::{to_iso, to_vec};

/// Half-width (s) of the second difference that gives the commanded tip acceleration loading
/// the balls ([`Twin::commanded_accel`]): fixed, so that the load history does not depend on the
/// step (a ball's stick or slip is a threshold of it).
const ACCEL_WINDOW: f64 = 1e-3;

/// Observer of the twin's stepping (rerun logging implements it); `()` observes nothing.
pub trait TwinObserver {
    /// After every step.
    fn observe_step(&mut self, _twin: &Twin) {}
}

impl TwinObserver for () {}

impl Twin {
    pub(super) fn apply_homing(&mut self, observer: &mut dyn TwinObserver) -> Result<(), TwinError> {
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
    pub(super) fn world_step(&mut self, phase: Phase) -> Result<(), TwinError> {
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
        // The rods' loads by the statics at the current pose and tip force (the rods' and
        // effector's inertia left out: what is fed forward), and for the joint points with play
        // with the inertia of the commanded acceleration as well (what presses a ball on its
        // socket while the machine accelerates).
        let loads = self
            .mass
            .as_ref()
            .filter(|_| self.has_play || self.cfg.feedforward)
            .and_then(|mass| rod_end_forces(mass, &self.vl.params, &self.tip(), &self.tip_force).ok());
        let load_of = |k: &Option<usize>| k.and_then(|k| loads.as_ref()?.get(k).copied());
        // The joint points with play move under them.
        if self.has_play {
            let accel = if self.play_inertia {
                self.commanded_accel(self.time, ACCEL_WINDOW)
            } else {
                Vector3::zeros()
            };
            let moving = self.mass.as_ref().and_then(|mass| {
                rod_end_forces_accelerating(mass, &self.vl.params, &self.tip(), &self.tip_force, &accel).ok()
            });
            for (c, k) in self.built.clearance.iter_mut().zip(&self.rod_of_clearance) {
                if let Some(f) = k.and_then(|k| moving.as_ref()?.get(k).copied()) {
                    c.update(&mut self.world.impulse_joints, &self.world.bodies, &f, phase.dt);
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::twin::TwinConfig;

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

    /// The play ellipsoid of a rod end is fixed in the rod (the rod end's housing): after a move
    /// away from home its axis is the rod's direction there (by the statics' geometry of the
    /// true machine at the tip), not the direction the rod had at home, which differs by the
    /// rod's swing (several degrees here).
    #[test]
    fn the_play_ellipsoid_turns_with_its_rod() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/pcmm.urdf");
        let mut m = crate::urdf::load_urdf(&path).unwrap();
        for site in m.clearance_sites() {
            m.apply(
                &site,
                crate::mechanism::Override::Clearance(crate::mechanism::ClearanceOverride::play(8e-6, 4e-6)),
            )
            .unwrap();
        }
        let mut t = Twin::new(m, TwinConfig::default()).unwrap();
        let before = t.clearance_regions_world();
        t.move_to(&Vector3::new(0.05, -0.04, 0.11), &mut ()).unwrap();
        let after = t.clearance_regions_world();
        let mass = t.mechanism().mass_model(t.config().gravity).unwrap();
        let dirs = crate::mechanics::rod_directions(&mass, &t.vl.params, &t.tip()).unwrap();
        let axis = |r: &Option<crate::twin::clearance::PlayRegion>| match r {
            Some(crate::twin::clearance::PlayRegion::Ellipsoid { axis, .. }) => *axis,
            other => panic!("a rod end with an ellipsoid of play, found {other:?}"),
        };
        let mut swing: f64 = 0.0;
        for k in 0..6 {
            let (a0, a1) = (axis(&before[k]), axis(&after[k]));
            let off = a1.angle(&dirs[k]).to_degrees();
            assert!(off < 0.01, "rod {k}: axis {off:.4}° from the rod");
            swing = swing.max(a0.angle(&a1).to_degrees());
        }
        // The move turned the rods: the check above was not made where nothing turned.
        assert!(swing > 3.0, "largest rod swing {swing:.2}°");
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
