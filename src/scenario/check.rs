//! What a scenario asks of its machine, checked in one place ([`Scenario::check_against`]):
//! the twin's overrides on the URDF, and for a command that runs the twin (physics mode, or a
//! physics point of the `[sweep]` grid) the probe, the stands against the machine's fixed
//! parts, the sweep's probe values and the stop after a trigger against the stylus's
//! overtravel. `check`, `run` and `sweep` all call it; the physics source is built from its
//! result ([`PhysicsMachine`]).

use nalgebra::Vector3;

use super::{Mode, Scenario, ScenarioError, URDF_KEY};
use crate::cycle::approach_refusal;
use crate::kinematics::{forward, inverse};
use crate::loader::spans::Seg;
use crate::loader::text::shown;
use crate::mechanism::{Mechanism, Override, ProbeSpec, VirtualLink};
use crate::probe::{
    ArtifactStand, FixedPart, MovingPart, Obstacle, ProbeModel, ProbePart, fixed_parts, machine_in_stand,
    moving_parts, obstacles, probe_parts, stand_in_machine,
};

/// The machine of physics mode, checked: what the twin and its probing cycle are built from.
#[derive(Debug, Clone)]
pub struct PhysicsMachine {
    /// The true machine ([`true_machine`]).
    pub machine: Mechanism,
    /// The probe: the URDF's, with the scenario's `[probe]` values.
    pub probe: ProbeModel,
    /// The probe's shapes (stylus ball, stylus, body) on the machine.
    pub parts: Vec<ProbePart>,
    /// The artifacts' spheres and stands where they really are.
    pub obstacles: Vec<Obstacle>,
    /// The same where the program believes them (on the nominal centres).
    pub planned_obstacles: Vec<Obstacle>,
}

/// The result of [`Scenario::check_against`].
#[derive(Debug, Clone)]
pub struct MachineCheck {
    /// The physics machine, when a command of the scenario runs the twin (physics mode, or a
    /// physics point of its `[sweep]`); `None` for an analytic scenario.
    pub physics: Option<PhysicsMachine>,
    /// What makes the runs fail though they run (e.g. a stop after the trigger past the
    /// stylus's overtravel: every touch a miss), each naming its key and line: `check` refuses
    /// the scenario over them, `run` warns and runs it (its misses say why).
    pub cannot_work: Vec<ScenarioError>,
}

/// The machine of physics mode: `urdf` rebuilt to `scenario`'s true dimensions and ball, its
/// true Δq as homing errors, then the `[twin]` overrides (which come last and win).
pub fn true_machine(scenario: &Scenario, urdf: &Mechanism) -> Result<Mechanism, ScenarioError> {
    let invalid = |message: String| {
        scenario
            .twin
            .invalid(&[Seg::Key("machine"), Seg::Key("true")], message)
    };
    let t = scenario.truth;
    let mut m = urdf
        .with_geometry(t.rod, t.probe, Some(scenario.ball_radius).filter(|r| *r > 0.0))
        .map_err(|e| invalid(e.to_string()))?;
    let vl = m.virtual_link().map_err(|e| invalid(e.to_string()))?;
    for axis in 0..3 {
        let name = m.joints[vl.drive_joint[axis]].name.clone();
        m.apply(&name, Override::ZeroOffsetError(t.dq[axis]))
            .map_err(invalid)?;
    }
    scenario.twin.apply(&mut m)?;
    Ok(m)
}

/// The refusal of an artifact whose stand meets a fixed part of the machine: named by the key
/// that sets the stand's length when the file has one (`stem_length_mm`, `base_size_mm`), else
/// its centre.
fn stand_error(scenario: &Scenario, all: &[Obstacle], hit: &Obstacle, part: &FixedPart) -> ScenarioError {
    let k = hit.artifact;
    let lowest = all
        .iter()
        .filter(|o| o.artifact == k)
        .map(|o| o.shape.compute_aabb(&o.pose).mins.z)
        .fold(f64::INFINITY, f64::min);
    let top = part.shape.compute_aabb(&part.pose).maxs.z;
    let what = if part.link == 0 {
        format!("the machine's base plate (link `{}`)", part.name)
    } else {
        format!("the machine's link `{}`", part.name)
    };
    let twin = &scenario.twin;
    let entry = [Seg::Key("artifact"), Seg::Index(k)];
    let key = ["stem_length_mm", "base_size_mm", "center_mm"]
        .into_iter()
        .map(|key| [entry[0], entry[1], Seg::Key(key)])
        .find(|path| twin.line(path) != twin.line(&entry))
        .unwrap_or([entry[0], entry[1], Seg::Key("center_mm")]);
    twin.invalid(
        &key,
        format!(
            "{} would go into {what}: the stand of sphere {} reaches down to z = {:.1} mm, the part's top is at z = {:.1} mm; raise the sphere or shorten its stand (stem_length_mm, base_size_mm)",
            hit.name(),
            k + 1,
            lowest * 1e3,
            top * 1e3
        ),
    )
}

/// How close a moving part of the machine (a rod, a carriage, a nut) may come to an artifact
/// or its stand at a planned point (m): a rod sags and swings by tenths of a millimetre in a
/// real machine, and an artifact is placed to a millimetre or so; a layout that needs less is
/// one a lab would not set up.
pub const MOVING_PART_CLEARANCE: f64 = 1e-3;

/// `v` in mm, rounded to the nm (for messages).
pub(super) fn mm(v: f64) -> String {
    shown((v * 1e9).round() / 1e6)
}

impl Scenario {
    /// Whether a command of this scenario runs the physics twin: its mode, or a physics point
    /// of its `[sweep]` grid (full or quick).
    #[must_use]
    pub fn uses_physics(&self) -> bool {
        self.mode == Mode::Physics
            || self.sweep.as_ref().is_some_and(|s| {
                [&s.full, &s.quick]
                    .iter()
                    .any(|a| a.mode.contains(&Mode::Physics))
            })
    }

    /// Whether a command of this scenario needs its machine description: physics (see
    /// [`Scenario::uses_physics`]), or `[twin]` overrides to check.
    #[must_use]
    pub fn needs_machine(&self) -> bool {
        self.uses_physics() || !self.twin.overrides.is_empty()
    }

    /// Every check of the scenario that needs its machine `urdf` (as read by
    /// [`Scenario::load_machine`]), as every command would make it; each refusal names the
    /// key and its line. With [`Scenario::needs_machine`] the physics machine is built and
    /// checked ([`Scenario::physics_machine`]), with the sweep's probe values; the stop after a
    /// trigger is reported in [`MachineCheck::cannot_work`].
    pub fn check_against(&self, urdf: &Mechanism) -> Result<MachineCheck, ScenarioError> {
        if !self.needs_machine() {
            return Ok(MachineCheck {
                physics: None,
                cannot_work: Vec::new(),
            });
        }
        let physics = self.physics_machine(urdf)?;
        self.check_sweep_probe(urdf)?;
        let mut cannot_work: Vec<ScenarioError> =
            self.check_stop(&physics.probe.spec).err().into_iter().collect();
        if cannot_work.is_empty() && self.uses_physics() {
            cannot_work.extend(self.check_approaches(&physics));
        }
        if cannot_work.is_empty() {
            cannot_work.extend(self.check_locations(&physics)?);
        }
        Ok(MachineCheck {
            physics: Some(physics),
            cannot_work,
        })
    }

    /// The machine of physics mode on the machine description `urdf`: the true machine, its
    /// probe, the probe's shapes and the artifacts' stands, each checked (a probe whose lobing
    /// or scatter reaches its pre-travel, a stand through a fixed part of the machine, a rod
    /// through a stand at a planned point).
    pub fn physics_machine(&self, urdf: &Mechanism) -> Result<PhysicsMachine, ScenarioError> {
        let mech = true_machine(self, urdf)?;
        let vl = mech
            .virtual_link()
            .map_err(|e| self.twin.invalid(URDF_KEY, e.to_string()))?;
        let element = mech.probe.as_ref().ok_or_else(|| {
            self.twin.invalid(
                URDF_KEY,
                format!(
                    "{}: physics mode needs a <pcmm:probe> element (the touch-trigger probe)",
                    mech.source
                ),
            )
        })?;
        let probe = ProbeModel::new(self.probe.apply(*element));
        // The scenario's overrides made the probe so: the key named when the file has it (a
        // sweep sets the lobing too), else its [probe] as a whole.
        let probe_key = |name: &'static str| {
            let key = [Seg::Key("probe"), Seg::Key(name)];
            let twin = &self.twin;
            let n = if twin.line(&key) == twin.line(&key[..1]) {
                1
            } else {
                2
            };
            key[..n].to_vec()
        };
        if !probe.spec.is_valid() {
            return Err(self.twin.invalid(
                &probe_key("lobing_um"),
                "the lobing is as large as the smallest pre-travel: the probe would trigger on touch in some direction",
            ));
        }
        if let Some(m) = probe.spec.scatter_problem() {
            return Err(self.twin.invalid(&probe_key("repeatability_sigma_um"), m));
        }
        let parts = probe_parts(&mech, vl.tip, Some(element.ball));
        let stands: Vec<_> = self.artifacts.iter().map(|a| a.stand).collect();
        let real = obstacles(&stands);
        if let Some((o, f)) = stand_in_machine(&real, &fixed_parts(&mech)) {
            return Err(stand_error(self, &real, o, f));
        }
        let believed: Vec<_> = self
            .artifacts
            .iter()
            .map(|a| ArtifactStand {
                center: a.nominal_center,
                ..a.stand
            })
            .collect();
        let physics = PhysicsMachine {
            obstacles: real,
            planned_obstacles: obstacles(&believed),
            parts,
            probe,
            machine: mech,
        };
        if self.uses_physics() {
            self.check_moving_parts(&physics)?;
        }
        Ok(physics)
    }

    /// The machine's moving parts (rods, carriages, nuts) against the artifacts and their
    /// stands, with the tip at every planned contact and at its pre-hit point (where the probe
    /// waits before it probes) of every plan a run probes ([`Scenario::plans`]): the twin's
    /// rods do not collide with the stands, so a layout in which a rod would pass through a
    /// stem (or within [`MOVING_PART_CLEARANCE`] of it) is refused here, naming the artifact,
    /// the link and the point. The machine is posed where the uncalibrated controller puts it
    /// for the commanded point (the nominal model's readings on the true machine: the true tip
    /// is millimetres from the commanded one when Δq and the rods are off), its rods by the
    /// analytic model's pose there (their axes exact; a rod is round about its axis). The moves
    /// between points are not posed (the probe's own shapes are checked along them).
    fn check_moving_parts(&self, physics: &PhysicsMachine) -> Result<(), ScenarioError> {
        let mech = &physics.machine;
        let Ok(vl) = mech.virtual_link() else {
            return Ok(());
        };
        let parts = moving_parts(mech, vl.effector);
        for plan in self.plans() {
            for (index, p) in plan.iter().enumerate() {
                // Where the program commands the tip (the plan on the nominal centres, as the
                // physics source runs it), and where the machine then is: the controller's
                // readings for that tip through the nominal model, the true carriages those
                // readings are (+ the true Δq), the true tip they carry.
                let commanded = self.commanded(p).tip;
                let prehit = commanded - p.direction * self.cycle.prehit;
                for (what, tip) in [("contact", commanded), ("pre-hit point", prehit)] {
                    let Some((part, o, d)) = self.moving_part_near_stand(physics, &parts, &vl, &tip) else {
                        continue;
                    };
                    let target = p.sphere + 1;
                    let how = if d > 0.0 {
                        format!("would pass {} mm from", mm(d))
                    } else {
                        "would pass through".to_string()
                    };
                    return Err(self.twin.invalid(
                        &[Seg::Key("artifact"), Seg::Index(o.artifact), Seg::Key("center_mm")],
                        format!(
                            "the machine's link `{}` {how} {} (a moving part keeps {} mm from every artifact) with the probe at the {what} of planned point {} of its plan, on sphere {target} (commanded tip ({}, {}, {}) mm): the twin's rods do not stop at stands, so this layout cannot be measured; move sphere {} or that sphere, or turn its stand (stem_direction)",
                            part.name,
                            o.name(),
                            mm(MOVING_PART_CLEARANCE),
                            index + 1,
                            mm(tip.x),
                            mm(tip.y),
                            mm(tip.z),
                            o.artifact + 1,
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The moving part of the machine (a rod, a carriage, a nut) among `parts` within
    /// [`MOVING_PART_CLEARANCE`] of an artifact or its stand with the tip commanded to `tip`,
    /// the obstacle and their distance: the machine posed where the uncalibrated controller
    /// puts it (the nominal model's readings for `tip` on the true machine, see
    /// [`Scenario::check_moving_parts`]). `None` when clear, or out of reach (a point out of
    /// reach is reported by the run as such).
    pub(super) fn moving_part_near_stand<'a>(
        &self,
        physics: &'a PhysicsMachine,
        parts: &'a [MovingPart],
        vl: &VirtualLink,
        tip: &Vector3<f64>,
    ) -> Option<(&'a MovingPart, &'a Obstacle, f64)> {
        let qm = inverse(&self.nominal, tip).ok()?;
        let true_tip = forward(&self.truth, &qm).ok()?;
        let q = [
            qm[0] + self.truth.dq[0],
            qm[1] + self.truth.dq[1],
            qm[2] + self.truth.dq[2],
        ];
        let poses = physics.machine.analytic_poses(vl, &q, &true_tip);
        machine_in_stand(parts, &poses, &physics.obstacles, MOVING_PART_CLEARANCE)
    }

    /// A plan of which the cycle would refuse every point before it moves (its approach
    /// blocked: a part of the probe within the approach margin of the sphere before the ball
    /// stops past the contact, e.g. the undeflected stylus reaching the sphere during a long
    /// stop; [`crate::cycle::approach_refusal`], on the obstacles where the program believes
    /// them): named by the `[cycle]` key that sets the stop (as [`Scenario::check_stop`]), with
    /// the first point's reason. A plan with some points refused runs (a full-sphere plan is
    /// meant to lose its unreachable points).
    fn check_approaches(&self, physics: &PhysicsMachine) -> Option<ScenarioError> {
        let cycle = &self.cycle;
        for (k, plan) in self.plans().iter().enumerate() {
            let mut first = None;
            let all = plan.iter().all(|p| {
                let commanded = self.commanded(p);
                let d = commanded.approach();
                let prehit = commanded.tip - d * cycle.prehit;
                let why = approach_refusal(
                    &physics.parts,
                    &physics.planned_obstacles,
                    cycle,
                    &physics.probe.spec,
                    &commanded,
                    &prehit,
                    &d,
                );
                if first.is_none() {
                    first.clone_from(&why);
                }
                why.is_some()
            });
            if all && !plan.is_empty() {
                let why = first.map(|w| w.to_string()).unwrap_or_default();
                return Some(self.twin.invalid(
                    &self.stop_key(),
                    format!(
                        "the cycle would refuse every one of the {} planned points of plan {} before it moves (the first: {why}); the stop after a trigger runs up to {} mm past the contact: lower probing_speed_mm_s or raise probing_accel_mm_s2, or move the plan's points",
                        plan.len(),
                        k + 1,
                        mm(cycle.stop_past_contact(&physics.probe.spec))
                    ),
                ));
            }
        }
        None
    }

    /// The `[cycle]` key a refusal of the stop names: the speed when the file sets it (or
    /// sets neither), else the acceleration.
    fn stop_key(&self) -> Vec<Seg<'static>> {
        let key = |k: &'static str| [Seg::Key("cycle"), Seg::Key(k)];
        let twin = &self.twin;
        let set = |k: &'static str| twin.line(&key(k)) != twin.line(&key(k)[..1]);
        if set("probing_speed_mm_s") || !set("probing_accel_mm_s2") {
            key("probing_speed_mm_s").to_vec()
        } else {
            key("probing_accel_mm_s2").to_vec()
        }
    }

    /// How far the ball goes past the contact before it stops
    /// ([`crate::cycle::CycleSettings::stop_past_contact`]: the largest pre-travel, the latency at the
    /// probing speed and v²/(2a)) must stay within the stylus's overtravel: else every touch is
    /// refused as an overtravel miss. Named by the `[cycle]` key the file sets (the speed when
    /// it sets both).
    fn check_stop(&self, probe: &ProbeSpec) -> Result<(), ScenarioError> {
        let (v, a) = (self.cycle.probing_speed, self.cycle.probing_accel);
        let stop = self.cycle.stop_past_contact(probe);
        if stop <= probe.overtravel {
            return Ok(());
        }
        let path = self.stop_key();
        Err(self.twin.invalid(
            &path,
            format!(
                "probing at {} mm/s with {} mm/s² stops up to {} mm past the contact (pre-travel up to {} mm, latency {} ms at the probing speed, then v²/(2a) = {} mm), beyond the probe's overtravel of {} mm: every touch would be an overtravel miss; lower probing_speed_mm_s or raise probing_accel_mm_s2",
                mm(v),
                mm(a),
                mm(stop),
                mm(probe.pretravel_band(6.0).1),
                shown((probe.latency * 1e9).round() / 1e6),
                mm(v * v / (2.0 * a)),
                mm(probe.overtravel)
            ),
        ))
    }

    /// The probe of every physics point of the `[sweep]` grid: the URDF's with the scenario's
    /// `[probe]` and the point's repeatability and lobing, refused by the sweep's key and line.
    fn check_sweep_probe(&self, urdf: &Mechanism) -> Result<(), ScenarioError> {
        let (Some(sweep), Some(element)) = (&self.sweep, urdf.probe.as_ref()) else {
            return Ok(());
        };
        let base = self.probe.apply(*element);
        let twin = &self.twin;
        for (axes, table) in [(&sweep.full, None), (&sweep.quick, Some("quick"))] {
            if !axes.mode.contains(&Mode::Physics) {
                continue;
            }
            // The key in [sweep.quick] when written there, else the one it inherits.
            let path = |key: &'static str| -> Vec<Seg<'static>> {
                let mut p = vec![Seg::Key("sweep")];
                if let Some(t) = table {
                    let q = [Seg::Key("sweep"), Seg::Key(t), Seg::Key(key)];
                    if twin.line(&q) != twin.line(&q[..2]) {
                        p.push(Seg::Key(t));
                    }
                }
                p.push(Seg::Key(key));
                p
            };
            for (i, &r) in axes.probe_repeatability.iter().enumerate() {
                let spec = ProbeSpec {
                    repeatability: r,
                    ..base
                };
                if let Some(m) = spec.scatter_problem() {
                    let mut p = path("probe_repeatability_um");
                    p.push(Seg::Index(i));
                    return Err(twin.invalid(&p, m));
                }
            }
            for (i, &l) in axes.probe_lobing.iter().enumerate() {
                let spec = ProbeSpec { lobing: l, ..base };
                if !spec.is_valid() {
                    let mut p = path("probe_lobing_um");
                    p.push(Seg::Index(i));
                    return Err(twin.invalid(
                        &p,
                        "the lobing is as large as the smallest pre-travel: the probe would trigger on touch in some direction",
                    ));
                }
            }
        }
        Ok(())
    }
}
