//! The probing cycle on the physics twin, as a CMM's controller runs it: for each planned point
//! a coordinated straight move to the pre-hit point (checked against every stand, re-routed
//! over a safe height when needed, refused when that fails too), the approach along the
//! probing direction at the probing speed, the trigger, the latch, the stop, the retract.
//!
//! The contact is parry's exact query of the probe ball against the artifact after every step:
//! the overlap of the undeflected ball is the stylus deflection, its force (the probe model's
//! stiffness) acts on the effector through the ball during the next step, so it loads the
//! clearances. Near an artifact the twin steps with its fine settings (readings are taken
//! there); elsewhere coarse.
//!
//! The trigger instant is found inside the step by interpolating the deflection, and the
//! encoders are latched at the trigger plus the probe's latency from the servos' commanded
//! motion — never on the step grid. The cycle records each approach's contact phase (the fine
//! steps from the contact's onset to a deflection six repeatability σ past the mean
//! pre-travel, where this machine's controller stops), so that any draw of the trigger's
//! scatter can be latched afterwards on the same physics ([`TouchTrace::latch`]): repeats of a
//! measurement differ only by the probe's scatter, the machine's motion being deterministic.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::artifact::{Obstacle, Part, ProbePart, ball_contact, first_collision, time_of_impact};
use super::model::ProbeModel;
use crate::plan::PlannedPoint;
use crate::twin::{CommandedPath, Phase, Twin, TwinError, TwinObserver};

/// Probing speeds of a touch-trigger probe (mm/s): TP20-class probes are specified for
/// 0.1 … 50 mm/s or so; above, the stop after a trigger outruns the stylus's overtravel and
/// the pre-travel's speed dependence grows (the `[cycle] probing_speed_mm_s` key's range).
pub const PROBING_SPEED_RANGE_MM_S: (f64, f64) = (0.1, 50.0);

/// Settings of the probing cycle (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CycleSettings {
    /// Path speed of the approach (m/s).
    pub probing_speed: f64,
    /// Path acceleration to and from the probing speed (m/s²).
    pub probing_accel: f64,
    /// Pre-hit distance before the nominal contact, along the approach (m).
    pub prehit: f64,
    /// How far past the nominal contact the approach searches before a miss (m).
    pub search: f64,
    /// Clearance every move keeps from every obstacle (m); less than `prehit`, so that the
    /// moves between pre-hit points near one sphere stay straight.
    pub margin: f64,
    /// Clearance the stylus, probe body and effector keep from the sphere being probed on its
    /// approach, up to `prehit` past the nominal contact (m).
    pub approach_margin: f64,
    /// Height of the tip for re-routed moves (m); default 10 mm over the highest sphere.
    pub safe_height: Option<f64>,
    /// The fine phase of an approach begins when the ball is this close to an artifact (m).
    /// 100 µm. A switch of solver settings disturbs the machine (a carriage held by its guide
    /// friction inside its backlash dead band most), which must be over before the contact. On
    /// the Table 1 machine (backlash, clearance, probe) with the present cycle (transit
    /// retracts and stops, moves around the sphere, unsplit fine steps until just before the
    /// contact) 30, 50, 100, 150 and 300 µm change no latched count by more than one against
    /// the half-step run; with an earlier cycle 25 µm moved the rods by 53 µm and 50 µm moved
    /// counts by up to 16 (docs/twin.md, known limits). Retracts, stops after a trigger and
    /// moves run with the transit settings: no reading is taken on them.
    pub fine_distance: f64,
}

/// How far a move around a sphere lifts a leg's middle above the farther end's distance from
/// the sphere's centre (m), tried in turn; when none clears, the move goes over the safe height.
const AROUND_LIFTS: [f64; 4] = [0.5e-3, 1e-3, 2e-3, 4e-3];

/// A contact force held over a transit step is used only while ω·dt of the stylus spring on
/// the effector's mass stays below this (an explicit spring is unstable from ω·dt = 2).
const MAX_EXPLICIT_OMEGA_DT: f64 = 0.5;

/// How many times a move around a sphere may halve its legs.
const AROUND_DEPTH: usize = 3;

/// The fine steps of an approach split each substep into a rapier step of its own from this
/// many steps' travel at the probing speed before the contact on ...
const SPLIT_STEPS: f64 = 8.0;
/// ... and at least from this distance (m).
const SPLIT_DISTANCE: f64 = 10e-6;

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            probing_speed: 5e-3,
            probing_accel: 0.5,
            prehit: 0.5e-3,
            search: 1.0e-3,
            margin: 0.2e-3,
            approach_margin: 0.1e-3,
            safe_height: None,
            fine_distance: 100e-6,
        }
    }
}

/// The state at one fine step of an approach in contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Overlap of the undeflected ball with the artifact: the stylus deflection (m).
    pub overlap: f64,
    /// Contact normal, from the artifact to the ball.
    pub normal: [f64; 3],
    /// The rigid ball centre (m).
    pub tip: [f64; 3],
    /// Contact point on the artifact (m).
    pub contact: [f64; 3],
    /// Nut minus carriage along each screw (m).
    pub flank: [f64; 3],
    /// Axial force of each carriage on its nut (N, + outward), over the step.
    pub screw_force: [f64; 3],
}

/// One approach that triggered: the contact phase and the motion to latch on.
#[derive(Debug, Clone, PartialEq)]
pub struct TouchTrace {
    /// Index in the plan.
    pub index: usize,
    /// Sphere touched (0-based).
    pub sphere: usize,
    /// Direction of the approach (unit, into the surface).
    pub direction: Vector3<f64>,
    /// Mean pre-travel along this contact's normal (m).
    pub pretravel: f64,
    /// Time the ball first touched, by parry's time of impact within its step (s).
    pub onset: f64,
    /// The fine steps from just before the contact to the controller's stop.
    pub samples: Vec<Sample>,
    /// The servos' approach motion, to latch on at any instant of it.
    pub path: CommandedPath,
    /// Largest deflection in the overtravel after the stop (m).
    pub max_overtravel: f64,
}

/// What a latch of a trace gives: the touch and its truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latched {
    /// The trigger instant (s).
    pub time: f64,
    /// The deflection at the trigger (m).
    pub deflection: f64,
    /// Encoder counts from home at the latch.
    pub counts: [i64; 3],
    /// Encoder-derived carriage positions `q^m` (m).
    pub q: [f64; 3],
    /// The rigid ball centre at the trigger (m).
    pub tip: [f64; 3],
    /// The contact point on the artifact (m).
    pub contact: [f64; 3],
    /// Nut − carriage along each screw at the trigger (m).
    pub flank: [f64; 3],
    /// Nut loads over the step of the trigger (N).
    pub screw_force: [f64; 3],
}

impl TouchTrace {
    /// Latch this approach for a trigger at deflection `threshold` (m): the instant where the
    /// recorded deflection reaches it (linear within the step), the encoders read at that
    /// instant plus `latency` (s) on the approach motion, the truth interpolated there. A
    /// threshold past the recorded contact phase (more than six σ of scatter) latches at its
    /// end.
    pub fn latch(&self, threshold: f64, latency: f64) -> Result<Latched, TwinError> {
        let s = &self.samples;
        let k = s
            .iter()
            .position(|x| x.overlap >= threshold)
            .unwrap_or(s.len().saturating_sub(1));
        let (a, b, f) = if k == 0 {
            (s[0], s[0], 0.0)
        } else {
            let (a, b) = (s[k - 1], s[k]);
            let f = if b.overlap > a.overlap {
                ((threshold - a.overlap) / (b.overlap - a.overlap)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (a, b, f)
        };
        let l = |x: f64, y: f64| x + (y - x) * f;
        let l3 = |x: [f64; 3], y: [f64; 3]| std::array::from_fn(|i| l(x[i], y[i]));
        let time = l(a.time, b.time);
        let counts = self.path.latch(time + latency)?;
        Ok(Latched {
            time,
            deflection: l(a.overlap, b.overlap),
            counts,
            q: self.path.q_of_counts(&counts),
            tip: l3(a.tip, b.tip),
            contact: l3(a.contact, b.contact),
            flank: l3(a.flank, b.flank),
            screw_force: b.screw_force,
        })
    }
}

/// A planned point without a touch, with why (refused before moving, or a miss).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleMiss {
    /// Index in the plan.
    pub index: usize,
    /// Sphere (0-based).
    pub sphere: usize,
    /// What happened.
    pub reason: String,
}

/// Everything one run of the cycle over a plan produced.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRun {
    /// The approaches that triggered, in the order they were made.
    pub traces: Vec<TouchTrace>,
    /// The planned points without a touch.
    pub misses: Vec<CycleMiss>,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Twin steps taken.
    pub steps: u64,
}

/// What the cycle is doing, for observers (cost accounting, logging): the steps after a
/// [`CycleObserver::stage`] call belong to that stage until the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CycleStage {
    /// A move to a pre-hit point (or up to the safe height at the end).
    Move,
    /// The approach at the probing speed, up to the trigger.
    Approach,
    /// The latency after a trigger and the stop.
    Stop,
    /// Back to the pre-hit point (or up, after an unexpected contact).
    Retract,
}

/// Observer of the probing cycle (rerun logging implements it); also sees every twin step.
pub trait CycleObserver: TwinObserver {
    /// The cycle goes for planned point `index`.
    fn point_started(&mut self, _index: usize, _point: &PlannedPoint, _twin: &Twin) {}
    /// The cycle enters `stage`.
    fn stage(&mut self, _stage: CycleStage, _twin: &Twin) {}
    /// An approach triggered.
    fn triggered(&mut self, _trace: &TouchTrace, _twin: &Twin) {}
    /// A planned point got no touch.
    fn missed(&mut self, _miss: &CycleMiss, _twin: &Twin) {}
    /// The plan is done (flush what was gathered).
    fn done(&mut self) {}
}

impl CycleObserver for () {}

/// The probing cycle over one plan on one twin. The moves are planned around the stands
/// where the user believes them; the probe meets them where they are.
pub struct Cycle<'a> {
    /// The twin (its controller's model plans the moves).
    pub twin: &'a mut Twin,
    /// The probe.
    pub probe: ProbeModel,
    /// The probe's shapes, relative to the tip.
    pub parts: &'a [ProbePart],
    /// Every stand in the work volume as they really are: what the probe meets.
    pub obstacles: &'a [Obstacle],
    /// The stands where the user believes them: what the moves are planned around.
    pub planned_obstacles: &'a [Obstacle],
    /// Settings.
    pub settings: CycleSettings,
}

impl std::fmt::Debug for Cycle<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cycle")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

/// Contact state after a step: the deepest overlap over the spheres, its normal, contact
/// point and sphere.
#[derive(Debug, Clone, Copy)]
struct Contact {
    sphere: usize,
    distance: f64,
    normal: Vector3<f64>,
    point: Vector3<f64>,
}

/// Length of the straight legs from `from` through `legs` (m).
fn path_length(from: &Vector3<f64>, legs: &[Vector3<f64>]) -> f64 {
    let mut a = from;
    let mut l = 0.0;
    for b in legs {
        l += (b - a).norm();
        a = b;
    }
    l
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
        .filter(|o| o.part == Part::Sphere)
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
    fn contact(&self, prediction: f64) -> Option<Contact> {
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
    fn step(
        &mut self,
        triggered_at: Option<f64>,
        observer: &mut dyn CycleObserver,
    ) -> Result<Option<Contact>, TwinError> {
        self.step_as(triggered_at, true, observer)
    }

    /// [`Cycle::step`], with the fine settings near an artifact only when `fine_near` (a
    /// motion on which no reading is taken, a retract, runs with the transit settings).
    fn step_as(
        &mut self,
        triggered_at: Option<f64>,
        fine_near: bool,
        observer: &mut dyn CycleObserver,
    ) -> Result<Option<Contact>, TwinError> {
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
    fn fine_distance(&self) -> f64 {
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
    fn split_distance(&self) -> f64 {
        let c = self.twin.config();
        let v = self.settings.probing_speed;
        (SPLIT_STEPS * v * c.fine.dt)
            .max(SPLIT_DISTANCE)
            .max(v * (c.approach.dt + c.fine.dt))
    }

    /// Run the current motion to its end with contact forces, watching for an unexpected
    /// trigger (a ball contact past the pre-travel band), which is returned.
    fn run(&mut self, observer: &mut dyn CycleObserver) -> Result<Option<Contact>, TwinError> {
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

    fn safe_height(&self) -> f64 {
        self.settings.safe_height.unwrap_or_else(|| {
            self.planned_obstacles
                .iter()
                .filter(|o| o.part == Part::Sphere)
                .map(|o| o.pose.translation.z + o.shape.as_ball().map_or(0.0, |b| b.radius))
                .fold(f64::NEG_INFINITY, f64::max)
                + self.probe.spec.ball_radius
                + 0.010
        })
    }

    /// The legs from the commanded position to `to`: straight when clear, else around the
    /// sphere in the way when that is no detour against the safe height ([`Cycle::around`]),
    /// else over the safe height; `Err` names the part and obstacle that block every route.
    fn route(&self, to: &Vector3<f64>) -> Result<Vec<Vector3<f64>>, String> {
        let from = self.twin.commanded_tip();
        let m = self.settings.margin;
        let blocked = |a: &Vector3<f64>, b: &Vector3<f64>| {
            first_collision(self.parts, self.planned_obstacles, a, b, m, None)
                .map(|(part, o, _)| format!("the {} would hit {}", part.link, o.name()))
        };
        let Some(why) = blocked(&from, to) else {
            return Ok(vec![*to]);
        };
        // A chord between two pre-hit points on one sphere that cuts too close to it: around
        // the sphere, over points lifted radially above the chords' middles.
        let mut around = self.around(&from, to, AROUND_DEPTH);
        let z = self.safe_height();
        let up = Vector3::new(from.x, from.y, z.max(from.z));
        let over = Vector3::new(to.x, to.y, z.max(to.z));
        let legs = vec![up, over, *to];
        // Around only when that is no detour against going over the safe height: a sphere
        // met between two distant points (another artifact's) is passed far above it, since the
        // lift is taken from the farther end's distance to its centre.
        if let Some(a) = around.take_if(|a| {
            path_length(&from, a) <= path_length(&from, &legs)
                && a.iter().all(|p| p.z <= z.max(from.z).max(to.z))
        }) {
            return Ok(a);
        }
        let mut a = from;
        for b in &legs {
            if let Some(w) = blocked(&a, b) {
                return match around {
                    // The safe height blocked: around, even if longer.
                    Some(a) => Ok(a),
                    None => Err(format!(
                        "{why}, and over the safe height z = {:.1} mm {w}",
                        z * 1e3
                    )),
                };
            }
            a = *b;
        }
        Ok(legs)
    }

    /// Legs from `from` to `to` that keep the move margin from every obstacle, going around
    /// the sphere a straight move would cut: over a point above the chord's middle, lifted
    /// radially by the first of [`AROUND_LIFTS`] that clears, each half again so up to
    /// `depth` times. `None` when the straight move is blocked by something else or nothing
    /// clears.
    fn around(&self, from: &Vector3<f64>, to: &Vector3<f64>, depth: usize) -> Option<Vec<Vector3<f64>>> {
        let m = self.settings.margin;
        let Some((_, o, _)) = first_collision(self.parts, self.planned_obstacles, from, to, m, None) else {
            return Some(vec![*to]);
        };
        if depth == 0 || o.part != Part::Sphere {
            return None;
        }
        let c = Vector3::new(o.pose.translation.x, o.pose.translation.y, o.pose.translation.z);
        let mid = (from + to) / 2.0 - c;
        if mid.norm() < 1e-9 {
            return None;
        }
        let r = (from - c).norm().max((to - c).norm());
        AROUND_LIFTS.iter().find_map(|lift| {
            let via = c + mid.normalize() * (r + lift);
            let mut legs = self.around(from, &via, depth - 1)?;
            legs.extend(self.around(&via, to, depth - 1)?);
            Some(legs)
        })
    }

    fn miss(
        &mut self,
        index: usize,
        p: &PlannedPoint,
        reason: String,
        misses: &mut Vec<CycleMiss>,
        observer: &mut dyn CycleObserver,
    ) {
        let m = CycleMiss {
            index,
            sphere: p.sphere,
            reason,
        };
        observer.missed(&m, self.twin);
        misses.push(m);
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

    /// Probe every planned point (`points[i]` planned on the spheres where the user believes
    /// them; `order` the sequence to visit them in), then return to the safe height.
    pub fn run_plan(
        &mut self,
        points: &[PlannedPoint],
        order: &[usize],
        observer: &mut dyn CycleObserver,
    ) -> Result<CycleRun, TwinError> {
        let t0 = self.twin.time();
        let s0 = self.twin.steps();
        let mut traces = Vec::new();
        let mut misses = Vec::new();
        for &index in order {
            let p = &points[index];
            observer.point_started(index, p, self.twin);
            let d = p.approach().normalize();
            let prehit = p.tip - d * self.settings.prehit;
            let end = p.tip + d * self.settings.search;
            // The approach: the ball may touch its sphere; the rest of the probe keeps the
            // approach margin from it up to an overtravel of a pre-hit distance, and the move
            // margin from everything else.
            if let Some(reason) = self.approach_blocked(p, &prehit, &d) {
                self.miss(index, p, reason, &mut misses, observer);
                continue;
            }
            if let Some(reason) = self.unsensed(&p.normal) {
                self.miss(index, p, format!("refused: {reason}"), &mut misses, observer);
                continue;
            }
            let legs = match self.route(&prehit) {
                Ok(l) => l,
                Err(why) => {
                    self.miss(
                        index,
                        p,
                        format!("refused: the move to the pre-hit point: {why}"),
                        &mut misses,
                        observer,
                    );
                    continue;
                }
            };
            let mut failed = None;
            observer.stage(CycleStage::Move, self.twin);
            for (k, leg) in legs.iter().enumerate() {
                match self.twin.start_line(leg, None, None) {
                    Ok(_) => {}
                    Err(e @ (TwinError::Kinematics(_) | TwinError::OutOfTravel { .. })) => {
                        failed = Some(if k + 1 == legs.len() {
                            format!("refused: the pre-hit point is out of reach: {e}")
                        } else {
                            // A point the route goes over, around a sphere or at the safe height.
                            format!(
                                "refused: the route to the pre-hit point goes out of reach at ({:.3}, {:.3}, {:.3}) mm: {e}",
                                leg.x * 1e3,
                                leg.y * 1e3,
                                leg.z * 1e3
                            )
                        });
                        break;
                    }
                    Err(e) => return Err(e),
                }
                if let Some(c) = self.run(observer)? {
                    // An unexpected trigger: stop as hard as the move accelerated (the drives'
                    // limit along it, not the gentle probing deceleration: from a move's speed
                    // that ran millimetres into the sphere), back off upwards.
                    let a = self.twin.line_accel().unwrap_or(0.0).max(self.stop_accel());
                    observer.stage(CycleStage::Stop, self.twin);
                    self.twin.start_stop(self.twin.time(), a);
                    let over = self.settle_stop(0.0, observer)?;
                    self.recover(observer)?;
                    failed = Some(format!(
                        "unexpected trigger on sphere {} during the move (stylus deflection up to {:.3} mm in the stop{})",
                        c.sphere + 1,
                        over * 1e3,
                        if over > self.probe.spec.overtravel {
                            format!(
                                ", beyond the {:.3} mm allowance",
                                self.probe.spec.overtravel * 1e3
                            )
                        } else {
                            String::new()
                        }
                    ));
                    break;
                }
            }
            if let Some(reason) = failed {
                self.miss(index, p, reason, &mut misses, observer);
                continue;
            }
            match self.approach(index, p, &d, &end, observer)? {
                Ok(trace) => {
                    observer.triggered(&trace, self.twin);
                    traces.push(trace);
                }
                Err(reason) => self.miss(index, p, reason, &mut misses, observer),
            }
            // Retract to the pre-hit point (where the approach began: in reach).
            observer.stage(CycleStage::Retract, self.twin);
            if self.twin.start_line(&prehit, None, None).is_ok() {
                while self.twin.moving() {
                    self.step_as(Some(0.0), false, observer)?;
                }
            }
        }
        // Finally up to the safe height, when that is clear and in reach.
        let c = self.twin.commanded_tip();
        let up = Vector3::new(c.x, c.y, self.safe_height().max(c.z));
        if self.route(&up).is_ok() && self.twin.start_line(&up, None, None).is_ok() {
            observer.stage(CycleStage::Move, self.twin);
            self.run(observer)?;
        }
        observer.done();
        Ok(CycleRun {
            traces,
            misses,
            sim_time: self.twin.time() - t0,
            steps: self.twin.steps() - s0,
        })
    }

    /// How far past the contact the probe goes before it stops: the pre-travel band, the
    /// latency at the probing speed and the stopping distance, plus 50 µm.
    fn overrun(&self) -> f64 {
        let s = self.settings;
        self.probe.spec.pretravel_band(6.0).1
            + s.probing_speed * self.probe.spec.latency
            + s.probing_speed * s.probing_speed / (2.0 * self.stop_accel())
            + 50e-6
    }

    /// Why a contact along the normal `n` (from the artifact to the ball) makes no touch, if
    /// it does not: it pulls the stylus out of its seat too close to straight down for the
    /// seat to open ([`crate::mechanism::ProbeSpec::senses`]).
    fn unsensed(&self, n: &Vector3<f64>) -> Option<String> {
        (!self.probe.spec.senses(n)).then(|| {
            format!(
                "the contact would pull the stylus out of its seat {:.1}° from straight down (the probe senses no pull within {:.1}° of it: its seat would take more than {} N to open, if at all)",
                n.angle(&-Vector3::z()).to_degrees(),
                self.probe.spec.unsensed_half_angle().to_degrees(),
                self.probe.spec.trigger_force_lateral.max(self.probe.spec.trigger_force_axial)
            )
        })
    }

    /// Why the approach to `p` from `prehit` along `d` is refused, if it is.
    fn approach_blocked(&self, p: &PlannedPoint, prehit: &Vector3<f64>, d: &Vector3<f64>) -> Option<String> {
        let s = self.settings;
        let end = p.tip + d * self.overrun();
        let (target, others): (Vec<Obstacle>, Vec<Obstacle>) = self
            .planned_obstacles
            .iter()
            .cloned()
            .partition(|o| o.part == Part::Sphere && o.artifact == p.sphere);
        let say = |part: &ProbePart, o: &Obstacle, m: f64| {
            format!(
                "refused: on the approach the {} would come within {:.1} mm of {}",
                part.link,
                m * 1e3,
                o.name()
            )
        };
        if let Some((part, o, _)) = first_collision(
            self.parts,
            &target,
            prehit,
            &end,
            s.approach_margin,
            Some(p.sphere),
        ) {
            let mut why = say(part, o, s.approach_margin);
            let run = self.overrun();
            if run > s.prehit {
                // Say what makes the stop so long when it is the cycle's settings, not the layout.
                why.push_str(&format!(
                    " (the stop after a trigger runs {:.3} mm past the contact: pre-travel, {:.1} mm/s × {:.0} µs of latency and v²/2a = {:.3} mm at {:.0} mm/s²)",
                    run * 1e3,
                    s.probing_speed * 1e3,
                    self.probe.spec.latency * 1e6,
                    s.probing_speed * s.probing_speed / (2.0 * self.stop_accel()) * 1e3,
                    self.stop_accel() * 1e3
                ));
            }
            return Some(why);
        }
        let search_end = p.tip + d * s.search;
        first_collision(self.parts, &others, prehit, &search_end, s.margin, None)
            .map(|(part, o, _)| say(part, o, s.margin))
    }

    /// Deceleration of a stop: the drives' limit along the probing direction (what the
    /// controller uses for the approach, at most).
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
    ) -> Result<Result<TouchTrace, String>, TwinError> {
        let s = self.settings;
        if let Err(e) = self
            .twin
            .start_line(end, Some(s.probing_speed), Some(s.probing_accel))
        {
            return Ok(Err(format!("refused: the approach is out of reach: {e}")));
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
                return Ok(Err(format!(
                    "miss: no trigger within {:.2} mm past the nominal contact (is sphere {} where the scenario says?)",
                    s.search * 1e3,
                    p.sphere + 1
                )));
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
                    .find(|o| o.part == Part::Sphere && o.artifact == c.sphere);
                let frac = target
                    .and_then(|o| time_of_impact(&prev_tip, &tip, self.probe.spec.ball_radius, o))
                    .unwrap_or(1.0);
                onset = Some(before + frac * (r.time - before));
                if let Some(reason) = self.unsensed(&c.normal) {
                    // Met from below where the plan had it sensed (the sphere is elsewhere):
                    // the seat stays shut; stop and say so.
                    observer.stage(CycleStage::Stop, self.twin);
                    self.twin.start_stop(self.twin.time(), self.stop_accel());
                    self.settle_stop(f64::INFINITY, observer)?;
                    return Ok(Err(format!("miss: {reason}")));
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
                    return Ok(Err(format!(
                        "miss: the ball touched sphere {} instead",
                        c.sphere + 1
                    )));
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
                    return Ok(Err(format!(
                        "stylus overtravel {:.3} mm exceeds the allowance {:.3} mm",
                        max_overtravel * 1e3,
                        self.probe.spec.overtravel * 1e3
                    )));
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

    /// Step the stop to its end, the stylus off its seat since deflection `triggered_at` (m);
    /// the largest deflection on the way (m).
    fn settle_stop(&mut self, triggered_at: f64, observer: &mut dyn CycleObserver) -> Result<f64, TwinError> {
        let mut max: f64 = 0.0;
        while self.twin.moving() {
            if let Some(c) = self.step_as(Some(triggered_at), false, observer)? {
                max = max.max(-c.distance);
            }
        }
        Ok(max)
    }
}
