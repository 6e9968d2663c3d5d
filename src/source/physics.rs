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
//!
//! With `[cycle] locate` each sphere the plan touches is first located on the same twin (five
//! touches with the location's pre-hit and search, [`Cycle::locate`]; their scatter drawn from
//! their own stream per sphere, [`LOCATE_STREAM`], so the plan's draws do not move), and the
//! plan's points on it run shifted by the located − believed centre, the moves planned around
//! its stand where it was located, with the cycle's own pre-hit; a sphere whose location failed
//! is measured from its believed centre with the location's pre-hit and search. The location
//! is made once per plan, like its motion: the repeats differ by the plan's scatter only.

use std::sync::{Arc, Mutex, OnceLock};

use super::progress::{Counted, TouchProgress};
use super::{Measured, Miss, SourceError, TouchSource, TouchTruth};
use nalgebra::Vector3;

use crate::cycle::{Cycle, CycleObserver, CycleRun, LOCATE_POINTS, SphereLocation};
use crate::identify::Touch;
use crate::mechanism::Mechanism;
use crate::plan::PlannedPoint;
use crate::probe::{Obstacle, ProbeModel, ProbePart, scatter_draws};
use crate::scenario::{PhysicsMachine, Scenario, ScenarioError};
use crate::simulate::rng_for;
use crate::twin::{Twin, TwinConfig};

pub(crate) use crate::scenario::URDF_KEY;

/// Random stream of the location's scatter on sphere k (0-based): this + k. Far from the
/// repeats' streams (0, 1, …) and the verification's and length readings' (near `u64::MAX`).
pub const LOCATE_STREAM: u64 = 1 << 62;

/// A plan's run: the spheres' locations (with `[cycle] locate`), then the plan.
#[derive(Debug, Clone)]
struct PlanRun {
    locations: Vec<SphereLocation>,
    run: CycleRun,
}

/// A plan's run, made once (concurrent callers wait for it) and kept for the repeats.
type Slot = Arc<OnceLock<Result<PlanRun, SourceError>>>;
type Cached = (Vec<u64>, Slot);

/// Touches from the physics twin's probing cycle.
pub struct PhysicsSource {
    mech: Mechanism,
    cfg: TwinConfig,
    probe: ProbeModel,
    parts: Vec<ProbePart>,
    obstacles: Vec<Obstacle>,
    planned_obstacles: Vec<Obstacle>,
    runs: Mutex<Vec<Cached>>,
    length_runs: Mutex<Vec<super::lengths::LengthRuns>>,
    observer: Mutex<Option<Box<dyn CycleObserver + Send>>>,
    progress: Option<(Arc<dyn TouchProgress>, String)>,
    /// Plans run so far (their labels' numbers).
    plans_started: std::sync::atomic::AtomicUsize,
}

impl std::fmt::Debug for PhysicsSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhysicsSource")
            .field("probe", &self.probe)
            .finish_non_exhaustive()
    }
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

/// Move the stand of sphere `k` (its sphere, stem and base) among `obstacles` by `shift` (m).
fn shift_sphere(obstacles: &mut [Obstacle], k: usize, shift: &Vector3<f64>) {
    for o in obstacles.iter_mut().filter(|o| o.artifact == k) {
        o.pose.translation += crate::numerics::glam::to_vec(shift);
    }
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
        Ok(Self::checked(scenario.physics_machine(urdf)?, cfg))
    }

    /// The source on a machine [checked](Scenario::check_against) already, with twin settings
    /// `cfg`.
    #[must_use]
    pub fn checked(m: PhysicsMachine, cfg: TwinConfig) -> Self {
        Self {
            obstacles: m.obstacles,
            planned_obstacles: m.planned_obstacles,
            parts: m.parts,
            probe: m.probe,
            cfg,
            mech: m.machine,
            runs: Mutex::new(Vec::new()),
            length_runs: Mutex::new(Vec::new()),
            observer: Mutex::new(None),
            progress: None,
            plans_started: std::sync::atomic::AtomicUsize::new(0),
        }
    }

    /// Tell `progress` of every plan this source runs and of each of its points, as the run
    /// `label`; what is measured does not change.
    #[must_use]
    pub fn with_progress(mut self, progress: Arc<dyn TouchProgress>, label: &str) -> Self {
        self.progress = Some((progress, label.to_string()));
        self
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

    /// The twin settings.
    pub(super) fn config(&self) -> TwinConfig {
        self.cfg
    }

    /// The probe's shapes.
    pub(super) fn parts(&self) -> &[ProbePart] {
        &self.parts
    }

    /// The progress told of the runs, and the run's label.
    pub(super) fn progress_of(&self) -> Option<(&Arc<dyn TouchProgress>, &str)> {
        self.progress.as_ref().map(|(p, l)| (p, l.as_str()))
    }

    /// The slot of the length test's runs under `key` (made empty when new).
    pub(super) fn length_slot(
        &self,
        key: Vec<u64>,
    ) -> Arc<OnceLock<Result<Vec<super::lengths::SetupRun>, SourceError>>> {
        let mut cache = self.length_runs.lock().expect("cache lock");
        if let Some((_, r)) = cache.iter().find(|(k, _)| *k == key) {
            return r.clone();
        }
        let slot = Arc::new(OnceLock::new());
        cache.push((key, slot.clone()));
        slot
    }

    /// The plan as the user's program has it: the points on the spheres' nominal centres.
    fn nominal_plan(scenario: &Scenario, planned: &[PlannedPoint]) -> Vec<PlannedPoint> {
        planned.iter().map(|p| scenario.commanded(p)).collect()
    }

    /// The cycle on `twin` with this source's probe and stands, the moves planned around
    /// `planned_obstacles`.
    fn cycle<'a>(
        &'a self,
        twin: &'a mut Twin,
        planned_obstacles: &'a [Obstacle],
        settings: crate::cycle::CycleSettings,
        draws: &'a [f64],
    ) -> Cycle<'a> {
        Cycle {
            twin,
            probe: self.probe,
            parts: &self.parts,
            obstacles: &self.obstacles,
            planned_obstacles,
            settings,
            draws,
        }
    }

    /// Run `planned` on a fresh twin (homed) with `observer`: with `[cycle] locate`, each of
    /// its spheres located first (in the order the plan visits them; the observer does not see
    /// the location's touches), then the plan from the located centres.
    fn run_plan(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        observer: &mut dyn CycleObserver,
    ) -> Result<PlanRun, SourceError> {
        let err = SourceError::Twin;
        let mut twin = Twin::with_controller(self.mech.clone(), self.cfg, scenario.nominal).map_err(err)?;
        let mut points = Self::nominal_plan(scenario, planned);
        let mut planned_obstacles = self.planned_obstacles.clone();
        let mut locations = Vec::new();
        // The settings of the points on a sphere whose location failed: the location's.
        let mut generous: Vec<usize> = Vec::new();
        if let Some(loc) = scenario.locate {
            let settings = loc.cycle(&scenario.cycle);
            let mut spheres: Vec<usize> = Vec::new();
            for &i in &visiting_order(&points) {
                if !spheres.contains(&points[i].sphere) {
                    spheres.push(points[i].sphere);
                }
            }
            for k in spheres {
                let draws = scatter_draws(
                    &mut rng_for(scenario.seed, LOCATE_STREAM + k as u64),
                    LOCATE_POINTS,
                );
                let a = &scenario.artifacts[k];
                let mut cycle = self.cycle(&mut twin, &planned_obstacles, settings, &draws);
                let l = cycle
                    .locate(
                        k,
                        &a.nominal_center,
                        a.radius + scenario.ball_radius,
                        loc.polar,
                        &scenario.nominal,
                        &mut (),
                    )
                    .map_err(err)?;
                match l.shift() {
                    Some(shift) => {
                        shift_sphere(&mut planned_obstacles, k, &shift);
                        for p in points.iter_mut().filter(|p| p.sphere == k) {
                            p.tip += shift;
                        }
                    }
                    None => generous.push(k),
                }
                locations.push(l);
            }
        }
        let generous_settings = scenario.locate.map(|loc| loc.cycle(&scenario.cycle));
        let settings_of = |i: usize| match generous_settings {
            Some(g) if generous.contains(&points[i].sphere) => g,
            _ => scenario.cycle,
        };
        let order = visiting_order(&points);
        // The observer is shown the first repeat's triggers (the ones the tables print).
        let draws = scatter_draws(&mut rng_for(scenario.seed, 0), planned.len());
        let mut cycle = self.cycle(&mut twin, &planned_obstacles, scenario.cycle, &draws);
        let run = match &self.progress {
            None => cycle
                .run_plan_with(&points, &order, &settings_of, observer)
                .map_err(err),
            Some((progress, label)) => {
                // One label per plan: plans of one source may run at the same time.
                let n = self
                    .plans_started
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
                    + 1;
                let label = format!("{label}, plan {n}");
                progress.plan_started(&label, points.len());
                let mut counted = Counted {
                    inner: observer,
                    progress: progress.as_ref(),
                    label: &label,
                    open: false,
                };
                let run = cycle
                    .run_plan_with(&points, &order, &settings_of, &mut counted)
                    .map_err(err);
                progress.plan_finished(&label);
                run
            }
        }?;
        Ok(PlanRun { locations, run })
    }

    /// The slot of `planned` in the cache (made empty when new).
    fn slot(&self, planned: &[PlannedPoint]) -> Slot {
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
    fn run(&self, scenario: &Scenario, planned: &[PlannedPoint]) -> Slot {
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
    fn measure_lengths(
        &self,
        scenario: &Scenario,
        plan: &crate::metrology::iso10360_2::LengthPlan,
        controller: &crate::kinematics::Params,
        repeat: u64,
    ) -> Result<crate::metrology::iso10360_2::LengthReadings, SourceError> {
        self.length_test(scenario, plan, controller, repeat)
    }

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
        let (run, locations) = match slot.get().expect("made by run") {
            Ok(r) => (&r.run, &r.locations),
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
            locations: locations.clone(),
        })
    }
}
