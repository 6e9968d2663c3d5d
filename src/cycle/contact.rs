//! Stepping the twin with the probe's contact: the contact query after every step, the force
//! of the overlap on the effector, fine settings near an artifact; runs of a motion watching
//! for an unexpected trigger, and stops.

use nalgebra::Vector3;

use super::Cycle;
use super::observer::CycleObserver;
use crate::probe::Obstacle;
use crate::probe::artifact::ball_contact;
use crate::twin::{Phase, Twin, TwinError};

/// A contact force held over a transit step is used only while ω·dt of the stylus spring on
/// the effector's mass stays below this (an explicit spring is unstable from ω·dt = 2).
const MAX_EXPLICIT_OMEGA_DT: f64 = 0.5;

/// The fine steps of an approach split each substep into a rapier step of its own from this
/// many steps' travel at the probing speed before the contact on ...
const SPLIT_STEPS: f64 = 8.0;
/// ... and at least from this distance (m).
const SPLIT_DISTANCE: f64 = 10e-6;

/// Contact state after a step: the deepest overlap over the spheres, its normal, contact
/// point and sphere.
#[derive(Debug, Clone, Copy)]
pub(super) struct Contact {
    pub(super) sphere: usize,
    pub(super) distance: f64,
    pub(super) normal: Vector3<f64>,
    pub(super) point: Vector3<f64>,
}

/// The nearest sphere of `obstacles` within `prediction` of a ball of `radius` at `tip`
/// (parry's contact query).
fn nearest_contact(
    tip: &Vector3<f64>,
    radius: f64,
    obstacles: &[Obstacle],
    prediction: f64,
) -> Option<Contact> {
    obstacles
        .iter()
        .filter(|o| o.part.is_probed())
        .filter_map(|o| {
            ball_contact(tip, radius, o, prediction).map(|(d, n, p)| Contact {
                sphere: o.artifact,
                distance: d,
                normal: n,
                point: p,
            })
        })
        .min_by(|a, b| a.distance.total_cmp(&b.distance))
}

impl Cycle<'_> {
    /// The nearest sphere within `prediction` of the ball (parry's contact query).
    pub(super) fn contact(&self, prediction: f64) -> Option<Contact> {
        nearest_contact(
            &self.twin.tip(),
            self.probe.spec.ball_radius,
            self.obstacles,
            prediction,
        )
    }

    /// One step: the contact force of the overlap acts on the ball during it, re-evaluated
    /// before every substep of the fine phase (with the trigger state `triggered_at`, the
    /// deflection at which the seat opened); fine settings near an artifact.
    pub(super) fn step(
        &mut self,
        triggered_at: Option<f64>,
        observer: &mut dyn CycleObserver,
    ) -> Result<Option<Contact>, TwinError> {
        self.step_as(triggered_at, true, observer)
    }

    /// [`Cycle::step`], with the fine settings near an artifact only when `fine_near` (a
    /// motion on which no reading is taken, a retract, runs with the transit settings).
    pub(super) fn step_as(
        &mut self,
        triggered_at: Option<f64>,
        fine_near: bool,
        observer: &mut dyn CycleObserver,
    ) -> Result<Option<Contact>, TwinError> {
        // The abort hook: stop at once (a stop already under way keeps its profile).
        if self.twin.moving()
            && !self.twin.stopping()
            && let Some(a) = observer.abort()
        {
            let a = self.twin.line_accel().unwrap_or(0.0).max(a);
            self.twin.start_stop(self.twin.time(), a);
        }
        let fine_distance = self.fine_distance();
        let prediction = fine_distance.max(self.probe.spec.overtravel);
        let near = self.contact(prediction);
        // The contact force is explicit: held over a rapier step. Where the stylus spring is
        // too stiff for a transit step against the effector's mass, a motion without readings
        // steps fine too (the seated stylus on a retract, a contact from below, a stiff stylus).
        let stiff = near.is_some_and(|c| {
            c.distance < 0.0 && {
                let k = match triggered_at {
                    Some(t) if -c.distance > t => self.probe.spec.overtravel_stiffness,
                    _ => self.probe.spec.stiffness(&c.normal),
                };
                let (m, dt) = (self.twin.effector_mass(), self.twin.config().transit.dt);
                !(m > 0.0 && k * dt * dt / m <= MAX_EXPLICIT_OMEGA_DT * MAX_EXPLICIT_OMEGA_DT)
            }
        });
        // Near an artifact: the approach settings, then from a few steps before the contact the
        // fine ones, each substep a rapier step of its own (the contact force follows the
        // overlap, the nut's load is averaged). A stiff contact away from that (fine settings,
        // not split) steps fine too.
        let cfg = *self.twin.config();
        let split_from = self.split_distance();
        let within = |d: f64| fine_near && near.is_some_and(|c| c.distance <= d);
        let phase: Phase = if within(split_from) || stiff {
            let mut p = cfg.fine;
            if near.is_some_and(|c| c.distance > split_from) {
                p.split = false;
            }
            p
        } else if within(fine_distance) {
            cfg.approach
        } else {
            cfg.transit
        };
        let (probe, obstacles) = (&self.probe, self.obstacles);
        // Within the step the seat opens where the controller stops at the latest (six σ past
        // the mean pre-travel along the normal): an overlap that grows past the trigger inside
        // a step is not pushed back by the seated stylus's stiffness.
        let mut force = |twin: &Twin| {
            nearest_contact(&twin.tip(), probe.spec.ball_radius, obstacles, prediction).map_or(
                Vector3::zeros(),
                |c| {
                    let opens = triggered_at.unwrap_or_else(|| {
                        probe.spec.pretravel(&c.normal) + 6.0 * probe.spec.repeatability + 1e-10
                    });
                    c.normal * probe.contact_force(&c.normal, -c.distance, Some(opens))
                },
            )
        };
        self.twin.step_with(phase, observer, &mut force)?;
        Ok(self.contact(prediction))
    }

    /// Where the approach settings begin (m), and the steps are recorded: `fine_distance`, but
    /// not after the fine steps begin ([`Cycle::split_distance`]) and at least a transit and an
    /// approach step's travel at the probing speed out.
    pub(super) fn fine_distance(&self) -> f64 {
        let c = self.twin.config();
        self.settings
            .fine_distance
            .max(self.split_distance())
            .max(self.settings.probing_speed * (c.transit.dt + c.approach.dt))
    }

    /// Where the fine steps of an approach begin, each substep a rapier step of its own (m):
    /// [`SPLIT_STEPS`] fine steps' travel at the probing speed, at least [`SPLIT_DISTANCE`], and
    /// at least an approach and a fine step's travel, so that the approach can never step from
    /// beyond it into the contact: the last step before the contact is then a fine one and
    /// recorded, and the trigger is interpolated between it and the first step in contact (a
    /// fine phase that began closer latched past the drawn trigger deflection, by up to a
    /// transit step's travel).
    pub(super) fn split_distance(&self) -> f64 {
        let c = self.twin.config();
        let v = self.settings.probing_speed;
        (SPLIT_STEPS * v * c.fine.dt)
            .max(SPLIT_DISTANCE)
            .max(v * (c.approach.dt + c.fine.dt))
    }

    /// Run the current motion to its end with contact forces, watching for an unexpected
    /// trigger (a ball contact past the pre-travel band), which is returned.
    pub(super) fn run(&mut self, observer: &mut dyn CycleObserver) -> Result<Option<Contact>, TwinError> {
        let limit = self.probe.spec.pretravel_band(6.0).0;
        while self.twin.moving() {
            if let Some(c) = self.step(None, observer)?
                && -c.distance >= limit
            {
                return Ok(Some(c));
            }
        }
        Ok(None)
    }

    /// Step the stop to its end, the stylus off its seat since deflection `triggered_at` (m);
    /// the largest deflection on the way (m).
    pub(super) fn settle_stop(
        &mut self,
        triggered_at: f64,
        observer: &mut dyn CycleObserver,
    ) -> Result<f64, TwinError> {
        let mut max: f64 = 0.0;
        while self.twin.moving() {
            if let Some(c) = self.step_as(Some(triggered_at), false, observer)? {
                max = max.max(-c.distance);
            }
        }
        Ok(max)
    }
}
