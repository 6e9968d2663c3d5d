//! Physics mode: touches from the twin's probing cycle ([`PhysicsSource`]).
//!
//! One scenario describes one machine in both modes. Here the twin is the URDF rebuilt to the
//! scenario's `[machine.true]` (rod lengths, probe length, and its Δq as the drives' homing
//! errors) and `[probe]` ball, with the `[twin]` imperfections; its controller believes
//! `[machine.nominal]`; the probing program is planned on the spheres' nominal centres, the
//! spheres stand where they really are.
//!
//! A plan runs once on the twin (the machine's motion is deterministic); each Monte-Carlo
//! repeat draws the probe's trigger scatter from its own stream and latches the recorded
//! approaches at the drawn deflections ([`crate::cycle::TouchTrace::latch`]); the cycle's
//! observer is shown the first repeat's latches.

use std::sync::{Arc, Mutex, OnceLock};

use super::{Measured, Miss, SourceError, TouchSource, TouchTruth};
use crate::cycle::{Cycle, CycleObserver, CycleRun};
use crate::identify::Touch;
use crate::loader::spans::Seg;
use crate::mechanism::{Mechanism, Override};
use crate::plan::PlannedPoint;
use crate::probe::{
    ArtifactStand, FixedPart, Obstacle, ProbeModel, ProbePart, fixed_parts, obstacles, probe_parts,
    scatter_draws, stand_in_machine,
};
use crate::scenario::{Scenario, ScenarioError};
use crate::simulate::rng_for;
use crate::twin::{Twin, TwinConfig};

pub(crate) use crate::scenario::URDF_KEY;

/// A plan's run, made once (concurrent callers wait for it) and kept for the repeats.
type Cached = (Vec<u64>, Arc<OnceLock<Result<CycleRun, SourceError>>>);

/// Touches from the physics twin's probing cycle.
pub struct PhysicsSource {
    mech: Mechanism,
    cfg: TwinConfig,
    probe: ProbeModel,
    parts: Vec<ProbePart>,
    obstacles: Vec<Obstacle>,
    planned_obstacles: Vec<Obstacle>,
    runs: Mutex<Vec<Cached>>,
    observer: Mutex<Option<Box<dyn CycleObserver + Send>>>,
}

impl std::fmt::Debug for PhysicsSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhysicsSource")
            .field("probe", &self.probe)
            .finish_non_exhaustive()
    }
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

/// A key of a plan: its points' bits.
fn key(planned: &[PlannedPoint]) -> Vec<u64> {
    planned
        .iter()
        .flat_map(|p| {
            [p.sphere as u64]
                .into_iter()
                .chain(p.tip.iter().chain(p.direction.iter()).map(|v| v.to_bits()))
        })
        .collect()
}

/// The order to visit `points` in: nearest first from the first point (deterministic).
#[must_use]
pub fn visiting_order(points: &[PlannedPoint]) -> Vec<usize> {
    let mut left: Vec<usize> = (0..points.len()).collect();
    let mut order = Vec::with_capacity(points.len());
    let mut at = match left.first() {
        Some(_) => points[0].tip,
        None => return order,
    };
    while !left.is_empty() {
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, &i)| (k, (points[i].tip - at).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("points left");
        let i = left.remove(k);
        at = points[i].tip;
        order.push(i);
    }
    order
}

impl PhysicsSource {
    /// The source of `scenario` on the machine description `urdf` (as read by
    /// [`Scenario::load_machine`]), with the default twin settings.
    pub fn new(scenario: &Scenario, urdf: &Mechanism) -> Result<Self, ScenarioError> {
        Self::with_machine(scenario, urdf, TwinConfig::default())
    }

    /// The source of `scenario` on the machine description `urdf`, with twin settings `cfg`.
    pub fn with_machine(
        scenario: &Scenario,
        urdf: &Mechanism,
        cfg: TwinConfig,
    ) -> Result<Self, ScenarioError> {
        let mech = true_machine(scenario, urdf)?;
        let vl = mech
            .virtual_link()
            .map_err(|e| scenario.twin.invalid(URDF_KEY, e.to_string()))?;
        let element = mech.probe.as_ref().ok_or_else(|| {
            scenario.twin.invalid(
                URDF_KEY,
                format!(
                    "{}: physics mode needs a <pcmm:probe> element (the touch-trigger probe)",
                    mech.source
                ),
            )
        })?;
        let probe = ProbeModel::new(scenario.probe.apply(*element));
        // The scenario's overrides made the probe so: the key named when the file has it (a
        // sweep sets the lobing too), else its [probe] as a whole.
        let probe_key = |name: &'static str| {
            let key = [Seg::Key("probe"), Seg::Key(name)];
            let twin = &scenario.twin;
            let n = if twin.line(&key) == twin.line(&key[..1]) {
                1
            } else {
                2
            };
            key[..n].to_vec()
        };
        if !probe.spec.is_valid() {
            return Err(scenario.twin.invalid(
                &probe_key("lobing_um"),
                "the lobing is as large as the smallest pre-travel: the probe would trigger on touch in some direction",
            ));
        }
        if let Some(m) = probe.spec.scatter_problem() {
            return Err(scenario.twin.invalid(&probe_key("repeatability_sigma_um"), m));
        }
        let parts = probe_parts(&mech, vl.tip, Some(element.ball));
        let stands: Vec<_> = scenario.artifacts.iter().map(|a| a.stand).collect();
        let real = obstacles(&stands);
        if let Some((o, f)) = stand_in_machine(&real, &fixed_parts(&mech)) {
            return Err(stand_error(scenario, &real, o, f));
        }
        let believed: Vec<_> = scenario
            .artifacts
            .iter()
            .map(|a| ArtifactStand {
                center: a.nominal_center,
                ..a.stand
            })
            .collect();
        Ok(Self {
            obstacles: real,
            planned_obstacles: obstacles(&believed),
            parts,
            probe,
            cfg,
            mech,
            runs: Mutex::new(Vec::new()),
            observer: Mutex::new(None),
        })
    }

    /// Watch the next runs (rerun logging); plans then run one after another.
    pub fn set_observer(&self, observer: Box<dyn CycleObserver + Send>) {
        *self.observer.lock().expect("observer lock") = Some(observer);
    }

    /// Take the observer back.
    pub fn take_observer(&self) -> Option<Box<dyn CycleObserver + Send>> {
        self.observer.lock().expect("observer lock").take()
    }

    /// The probe as built (URDF and scenario).
    #[must_use]
    pub fn probe(&self) -> &ProbeModel {
        &self.probe
    }

    /// The machine as built.
    #[must_use]
    pub fn machine(&self) -> &Mechanism {
        &self.mech
    }

    /// The plan as the user's program has it: the points on the spheres' nominal centres.
    fn nominal_plan(scenario: &Scenario, planned: &[PlannedPoint]) -> Vec<PlannedPoint> {
        planned
            .iter()
            .map(|p| {
                let a = &scenario.artifacts[p.sphere];
                PlannedPoint {
                    tip: p.tip - a.center + a.nominal_center,
                    ..*p
                }
            })
            .collect()
    }

    /// Run `planned` on a fresh twin (homed) with `observer`.
    fn run_plan(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        observer: &mut dyn CycleObserver,
    ) -> Result<CycleRun, SourceError> {
        let err = SourceError::Twin;
        let mut twin = Twin::with_controller(self.mech.clone(), self.cfg, scenario.nominal).map_err(err)?;
        let points = Self::nominal_plan(scenario, planned);
        let order = visiting_order(&points);
        // The observer is shown the first repeat's triggers (the ones the tables print).
        let draws = scatter_draws(&mut rng_for(scenario.seed, 0), planned.len());
        let mut cycle = Cycle {
            twin: &mut twin,
            probe: self.probe,
            parts: &self.parts,
            obstacles: &self.obstacles,
            planned_obstacles: &self.planned_obstacles,
            settings: scenario.cycle,
            draws: &draws,
        };
        cycle.run_plan(&points, &order, observer).map_err(err)
    }

    /// The slot of `planned` in the cache (made empty when new).
    fn slot(&self, planned: &[PlannedPoint]) -> Arc<OnceLock<Result<CycleRun, SourceError>>> {
        let k = key(planned);
        let mut cache = self.runs.lock().expect("cache lock");
        if let Some((_, r)) = cache.iter().find(|(kk, _)| *kk == k) {
            return r.clone();
        }
        let slot = Arc::new(OnceLock::new());
        cache.push((k, slot.clone()));
        slot
    }

    /// The run of `planned`, from the cache or made now (once, whoever asks at the same time).
    fn run(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
    ) -> Arc<OnceLock<Result<CycleRun, SourceError>>> {
        let slot = self.slot(planned);
        slot.get_or_init(|| {
            let mut obs = self.take_observer();
            let run = match obs.as_mut() {
                Some(o) => self.run_plan(scenario, planned, o.as_mut()),
                None => self.run_plan(scenario, planned, &mut ()),
            };
            if let Some(o) = obs {
                self.set_observer(o);
            }
            run
        });
        slot
    }
}

impl TouchSource for PhysicsSource {
    fn prepare(&self, scenario: &Scenario, plans: &[Vec<PlannedPoint>]) -> Result<(), SourceError> {
        // Without an observer the plans run in parallel (each on its own twin).
        if self.observer.lock().expect("observer lock").is_some() {
            return Ok(());
        }
        use rayon::prelude::*;
        plans.par_iter().for_each(|p| {
            self.run(scenario, p);
        });
        Ok(())
    }

    fn measure(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        repeat: u64,
    ) -> Result<Measured, SourceError> {
        let slot = self.run(scenario, planned);
        let run = match slot.get().expect("made by run") {
            Ok(r) => r,
            Err(e) => return Err(e.clone()),
        };
        // One standard normal per planned point, in plan order, whether touched or not.
        let mut rng = rng_for(scenario.seed, repeat);
        let z = scatter_draws(&mut rng, planned.len());
        let mut traces: Vec<_> = run.traces.iter().collect();
        traces.sort_by_key(|t| t.index);
        let mut touches = Vec::with_capacity(traces.len());
        let mut truth = Vec::with_capacity(traces.len());
        for t in traces {
            let l = t
                .latch(&self.probe, z[t.index])
                .map_err(|error| SourceError::Latch {
                    index: t.index,
                    error,
                })?;
            touches.push(Touch {
                q: l.q,
                sphere: t.sphere,
                approach: Some(t.direction.into()),
            });
            truth.push(TouchTruth {
                index: t.index,
                tip: l.tip,
                flank: l.flank,
                contact: Some(l.contact),
                deflection: Some(l.deflection),
                screw_force: Some(l.screw_force),
                time: Some(l.time),
                counts: Some(l.counts),
            });
        }
        let mut misses: Vec<Miss> = run.misses.iter().cloned().map(Into::into).collect();
        misses.sort_by_key(|m| m.index);
        Ok(Measured {
            touches,
            misses,
            truth,
        })
    }
}
