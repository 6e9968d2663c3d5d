//! One planned point on the twin: the routed move to its pre-hit point, the approach, the
//! trigger, the stop and the retract ([`Cycle::touch`]); and a routed move on its own
//! ([`Cycle::move_to`]).

use nalgebra::Vector3;

use super::Cycle;
use super::miss::{CycleMiss, CycleMissReason, MoveRefusal, StopRun, Unsensed};
use super::observer::CycleObserver;
use super::observer::CycleStage;
use super::settings::CycleSettings;
use super::trace::TouchTrace;
use crate::mechanism::ProbeSpec;
use crate::plan::PlannedPoint;
use crate::probe::artifact::{first_collision, time_of_impact};
use crate::probe::{Obstacle, ProbePart, Sample};
use crate::twin::TwinError;

/// What the cycle made of one planned point.
#[derive(Debug, Clone, PartialEq)]
pub enum Probed {
    /// The approach triggered.
    Touch(Box<TouchTrace>),
    /// No touch, with why.
    Miss(CycleMiss),
}

impl Cycle<'_> {
    /// Move the tip to `to` (m) along a routed path ([`Cycle::route`]: straight when clear,
    /// around a sphere or over the safe height), planned around the stands where the user
    /// believes them. `Ok(Err(refusal))` when no route is clear, a point on it is out of reach
    /// (nothing moved then), or the ball met a sphere on the way (the machine then stopped and
    /// backed off upwards); `Err` when the twin itself fails.
    pub fn move_to(
        &mut self,
        to: &Vector3<f64>,
        observer: &mut dyn CycleObserver,
    ) -> Result<Result<(), MoveRefusal>, TwinError> {
        let legs = match self.route(to) {
            Ok(l) => l,
            Err(why) => return Ok(Err(MoveRefusal::Blocked(why))),
        };
        observer.stage(CycleStage::Move, self.twin);
        for (k, leg) in legs.iter().enumerate() {
            match self.twin.start_line(leg, None, None) {
                Ok(_) => {}
                Err(e @ (TwinError::Kinematics(_) | TwinError::OutOfTravel { .. })) => {
                    return Ok(Err(if k + 1 == legs.len() {
                        MoveRefusal::TargetOutOfReach(e)
                    } else {
                        // A point the route goes over, around a sphere or at the safe height.
                        MoveRefusal::RouteOutOfReach {
                            at: (*leg).into(),
                            error: e,
                        }
                    }));
                }
                Err(e) => return Err(e),
            }
            let met = self.run(observer)?;
            if observer.abort().is_some() {
                return Ok(Err(MoveRefusal::Aborted));
            }
            if let Some(c) = met {
                // An unexpected trigger: stop as hard as the move accelerated (the drives'
                // limit along it, not the gentle probing deceleration: from a move's speed
                // that ran millimetres into the sphere), back off upwards.
                let a = self.twin.line_accel().unwrap_or(0.0).max(self.stop_accel());
                observer.stage(CycleStage::Stop, self.twin);
                self.twin.start_stop(self.twin.time(), a);
                let over = self.settle_stop(0.0, observer)?;
                self.recover(observer)?;
                return Ok(Err(MoveRefusal::UnexpectedTrigger {
                    sphere: c.sphere,
                    deflection: over,
                    allowance: self.probe.spec.overtravel,
                }));
            }
        }
        Ok(Ok(()))
    }

    /// Probe planned point `index`, `p` (planned on the spheres where the user believes them):
    /// the checks of its approach, the routed move to its pre-hit point, the approach, the
    /// trigger and stop, the retract to the pre-hit point. The observer sees the point start,
    /// its trigger (latched for the cycle's draw at `index`) or its miss. `Err` only when the
    /// twin itself fails.
    pub fn touch(
        &mut self,
        index: usize,
        p: &PlannedPoint,
        observer: &mut dyn CycleObserver,
    ) -> Result<Probed, TwinError> {
        observer.point_started(index, p, self.twin);
        let d = p.approach().normalize();
        let prehit = p.tip - d * self.settings.prehit;
        let end = p.tip + d * self.settings.search;
        // The approach: the ball may touch its sphere; the rest of the probe keeps the
        // approach margin from it up to an overtravel of a pre-hit distance, and the move
        // margin from everything else.
        if let Some(reason) = self.approach_blocked(p, &prehit, &d) {
            return Ok(self.miss(index, p, reason, observer));
        }
        if let Some(u) = self.unsensed(&p.normal) {
            return Ok(self.miss(index, p, CycleMissReason::Unsensed(u), observer));
        }
        if let Err(refusal) = self.move_to(&prehit, observer)? {
            let reason = match refusal {
                MoveRefusal::Blocked(why) => CycleMissReason::RouteBlocked(why),
                MoveRefusal::TargetOutOfReach(e) => CycleMissReason::PrehitOutOfReach(e),
                MoveRefusal::RouteOutOfReach { at, error } => CycleMissReason::RouteOutOfReach { at, error },
                MoveRefusal::UnexpectedTrigger {
                    sphere,
                    deflection,
                    allowance,
                } => CycleMissReason::UnexpectedTrigger {
                    sphere,
                    deflection,
                    allowance,
                },
                MoveRefusal::Aborted => CycleMissReason::Aborted,
            };
            return Ok(self.miss(index, p, reason, observer));
        }
        let out = match self.approach(index, p, &d, &end, observer)? {
            Ok(trace) => {
                // The observer is shown the trigger that was measured: the latch of the
                // observed draw (a latch that fails is not shown; the source reports it).
                let z = self.draws.get(index).copied().unwrap_or(0.0);
                if let Ok(l) = trace.latch(&self.probe, z) {
                    observer.triggered(&trace, &l, self.twin);
                }
                Probed::Touch(Box::new(trace))
            }
            Err(CycleMissReason::Aborted) => {
                // Stopped from outside: the machine stays where it stopped.
                return Ok(self.miss(index, p, CycleMissReason::Aborted, observer));
            }
            Err(reason) => self.miss(index, p, reason, observer),
        };
        // Retract to the pre-hit point (where the approach began: in reach).
        observer.stage(CycleStage::Retract, self.twin);
        if self.twin.start_line(&prehit, None, None).is_ok() {
            while self.twin.moving() {
                self.step_as(Some(0.0), false, observer)?;
            }
        }
        Ok(out)
    }

    /// The miss of point `index`, `p`, shown to the observer.
    fn miss(
        &mut self,
        index: usize,
        p: &PlannedPoint,
        reason: CycleMissReason,
        observer: &mut dyn CycleObserver,
    ) -> Probed {
        let m = CycleMiss {
            index,
            sphere: p.sphere,
            reason,
        };
        observer.missed(&m, self.twin);
        Probed::Miss(m)
    }

    /// Back off an unexpected contact: up to the safe height.
    fn recover(&mut self, observer: &mut dyn CycleObserver) -> Result<(), TwinError> {
        let c = self.twin.commanded_tip();
        let up = Vector3::new(c.x, c.y, self.safe_height().max(c.z + self.settings.prehit));
        // Out of reach up there: the machine stays where it stopped.
        observer.stage(CycleStage::Retract, self.twin);
        if self.twin.start_line(&up, None, None).is_ok() {
            while self.twin.moving() {
                self.step_as(Some(0.0), false, observer)?;
            }
        }
        Ok(())
    }

    /// Why a contact along the normal `n` (from the artifact to the ball) makes no touch, if
    /// it does not: it pulls the stylus out of its seat too close to straight down for the
    /// seat to open ([`crate::mechanism::ProbeSpec::senses`]).
    fn unsensed(&self, n: &Vector3<f64>) -> Option<Unsensed> {
        (!self.probe.spec.senses(n)).then(|| Unsensed {
            angle: n.angle(&-Vector3::z()),
            half_angle: self.probe.spec.unsensed_half_angle(),
            force: self
                .probe
                .spec
                .trigger_force_lateral
                .max(self.probe.spec.trigger_force_axial),
        })
    }

    /// Why the approach to `p` from `prehit` along `d` is refused, if it is
    /// ([`approach_refusal`]).
    fn approach_blocked(
        &self,
        p: &PlannedPoint,
        prehit: &Vector3<f64>,
        d: &Vector3<f64>,
    ) -> Option<CycleMissReason> {
        approach_refusal(
            self.parts,
            self.planned_obstacles,
            &self.settings,
            &self.probe.spec,
            p,
            prehit,
            d,
        )
    }

    fn stop_accel(&self) -> f64 {
        self.settings.probing_accel
    }

    /// The approach from the pre-hit point: `Ok(trace)` when it triggered, `Err(reason)` for a
    /// miss (the twin is then at rest at the search end).
    fn approach(
        &mut self,
        index: usize,
        p: &PlannedPoint,
        d: &Vector3<f64>,
        end: &Vector3<f64>,
        observer: &mut dyn CycleObserver,
    ) -> Result<Result<TouchTrace, CycleMissReason>, TwinError> {
        let s = self.settings;
        if let Err(e) = self
            .twin
            .start_line(end, Some(s.probing_speed), Some(s.probing_accel))
        {
            return Ok(Err(CycleMissReason::ApproachOutOfReach(e)));
        }
        observer.stage(CycleStage::Approach, self.twin);
        let path = self.twin.commanded_path();
        let mut samples: Vec<Sample> = Vec::new();
        let mut onset = None;
        let mut pretravel = 0.0;
        let mut stop_at = f64::INFINITY;
        let mut last: Option<Sample> = None;
        let mut prev_tip = self.twin.tip();
        loop {
            if !self.twin.moving() {
                if observer.abort().is_some() {
                    return Ok(Err(CycleMissReason::Aborted));
                }
                return Ok(Err(CycleMissReason::NoTrigger {
                    search: s.search,
                    sphere: p.sphere,
                }));
            }
            let before = self.twin.time();
            let contact = self.step(None, observer)?;
            let tip = self.twin.tip();
            let Some(c) = contact else {
                prev_tip = tip;
                continue;
            };
            if c.distance > self.fine_distance() {
                prev_tip = tip;
                continue;
            }
            let r = self.twin.reading();
            let sample = Sample {
                time: r.time,
                overlap: -c.distance,
                normal: c.normal.into(),
                tip: r.tip,
                contact: c.point.into(),
                flank: r.flank(),
                screw_force: std::array::from_fn(|i| self.twin.screw_force(i)),
            };
            if c.distance <= 0.0 && onset.is_none() {
                // The contact began within this step: where, by parry's time of impact.
                let target = self
                    .obstacles
                    .iter()
                    .find(|o| o.part.is_probed() && o.artifact == c.sphere);
                let frac = target
                    .and_then(|o| time_of_impact(&prev_tip, &tip, self.probe.spec.ball_radius, o))
                    .unwrap_or(1.0);
                onset = Some(before + frac * (r.time - before));
                if let Some(u) = self.unsensed(&c.normal) {
                    // Met from below where the plan had it sensed (the sphere is elsewhere):
                    // the seat stays shut; stop and say so.
                    observer.stage(CycleStage::Stop, self.twin);
                    self.twin.start_stop(self.twin.time(), self.stop_accel());
                    self.settle_stop(f64::INFINITY, observer)?;
                    return Ok(Err(CycleMissReason::UnsensedContact(u)));
                }
                pretravel = self.probe.spec.pretravel(&c.normal);
                stop_at = pretravel + 6.0 * self.probe.spec.repeatability + 1e-10;
                if let Some(l) = last {
                    samples.push(l);
                }
            }
            if onset.is_some() {
                samples.push(sample);
            }
            last = Some(sample);
            prev_tip = tip;
            if onset.is_some() && sample.overlap >= stop_at {
                if c.sphere != p.sphere {
                    // The stylus ball met another sphere: record the miss after stopping.
                    observer.stage(CycleStage::Stop, self.twin);
                    self.twin.start_stop(self.twin.time(), self.stop_accel());
                    self.settle_stop(stop_at, observer)?;
                    return Ok(Err(CycleMissReason::OtherSphere(c.sphere)));
                }
                // The controller's trigger: stop after the latency, along the line.
                observer.stage(CycleStage::Stop, self.twin);
                let t_stop = self.twin.time() + self.probe.spec.latency;
                while self.twin.time() + self.twin.config().transit.dt <= t_stop {
                    self.step_as(Some(stop_at), false, observer)?;
                }
                self.twin
                    .start_stop(t_stop.max(self.twin.time()), self.stop_accel());
                let max_overtravel = self.settle_stop(stop_at, observer)?;
                if max_overtravel > self.probe.spec.overtravel {
                    return Ok(Err(CycleMissReason::Overtravel {
                        max: max_overtravel,
                        allowance: self.probe.spec.overtravel,
                    }));
                }
                return Ok(Ok(TouchTrace {
                    index,
                    sphere: c.sphere,
                    direction: *d,
                    pretravel,
                    onset: onset.unwrap_or(r.time),
                    samples,
                    path,
                    max_overtravel,
                }));
            }
        }
    }
}

/// Why the approach to the planned point `p` from `prehit` along `d` is refused, if it is: a
/// part of the probe (`parts`) that would come within the approach margin of the sphere being
/// probed before the ball stops past the contact ([`CycleSettings::overrun`]), or within the
/// move margin of another obstacle before the search's end; on the
/// obstacles where the program believes them (`planned`). Pure geometry: the cycle asks it
/// before every approach, and `check` of every planned point.
#[must_use]
pub fn approach_refusal(
    parts: &[ProbePart],
    planned: &[Obstacle],
    s: &CycleSettings,
    spec: &ProbeSpec,
    p: &PlannedPoint,
    prehit: &Vector3<f64>,
    d: &Vector3<f64>,
) -> Option<CycleMissReason> {
    let run = s.overrun(spec);
    let end = p.tip + d * run;
    let (target, others): (Vec<Obstacle>, Vec<Obstacle>) = planned
        .iter()
        .cloned()
        .partition(|o| o.part.is_probed() && o.artifact == p.sphere);
    let say = |part: &ProbePart, o: &Obstacle, m: f64, stop| CycleMissReason::ApproachBlocked {
        part: part.link.clone(),
        obstacle: o.name(),
        margin: m,
        stop,
    };
    if let Some((part, o, _)) =
        first_collision(parts, &target, prehit, &end, s.approach_margin, Some(p.sphere))
    {
        // Say what makes the stop so long when it is the cycle's settings, not the layout.
        let stop = (run > s.prehit).then_some(StopRun {
            run,
            speed: s.probing_speed,
            latency: spec.latency,
            accel: s.probing_accel,
        });
        return Some(say(part, o, s.approach_margin, stop));
    }
    let search_end = p.tip + d * s.search;
    first_collision(parts, &others, prehit, &search_end, s.margin, None)
        .map(|(part, o, _)| say(part, o, s.margin, None))
}
