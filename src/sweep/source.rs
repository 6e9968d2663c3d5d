//! The touch source of a grid point: the scenario realised at the point (its values as `[twin]`
//! overrides, so that either source reads the same machine), and the one function that picks
//! the source by mode.

use crate::mechanics::{FlankPhysics, TriggerForce, bearing_of_load, nut_loads};
use crate::mechanism::{Clearance, Mechanism, Override};
use crate::plan::PlannedPoint;
use crate::scenario::{Measured, Scenario, SourceError, TouchSource, TouchTruth, TwinOverride};
use crate::simulate::{rng_for, simulate_flanked_touches};

use super::SweepError;
use crate::scenario::Mode;
use crate::scenario::sweep::{GridPoint, SweepSpec};

/// The scenario at grid point `point`: `base` with the point's backlash, guide friction and
/// clearance appended to its `[twin]` overrides (and, in physics mode, its probe repeatability
/// and lobing as `[probe]` values) (on every drive, guide and clearance site of
/// `machine`, the URDF as read), so that the analytic source and the physics twin build the
/// same machine.
pub fn point_scenario(
    base: &Scenario,
    point: &GridPoint,
    machine: &Mechanism,
    spec: &SweepSpec,
) -> Result<Scenario, SweepError> {
    let vl = machine.virtual_link()?;
    let mut s = base.clone();
    let mut push = |name: &str, what: Override, key: &str| {
        s.twin.overrides.push(TwinOverride {
            name: name.to_string(),
            what,
            key: key.to_string(),
            line: spec.line(key),
        });
    };
    for axis in 0..3 {
        let drive = &machine.joints[vl.drive_joint[axis]].name;
        push(
            drive,
            Override::Backlash(point.backlash[axis]),
            "sweep.backlash_um",
        );
        if let Some(f) = point.friction {
            let guide = &machine.joints[vl.guide_joint[axis]].name;
            push(guide, Override::Friction(f), "sweep.friction_n");
        }
    }
    // The probe of the twin: the point's repeatability and lobing (the analytic machine has
    // no probe model; its grid refuses values other than 0).
    if point.mode == Mode::Physics {
        s.probe.repeatability = Some(point.probe_repeatability);
        s.probe.lobing = Some(point.probe_lobing);
    }
    if point.clearance > 0.0 {
        for site in machine.clearance_sites() {
            let c = Clearance {
                radial: point.clearance,
                axial: point.clearance,
            };
            push(&site, Override::Clearance(c), "sweep.clearance_um");
        }
    }
    Ok(s)
}

/// The analytic machine with ball-screw backlash: the paper's simulation (inverse kinematics of
/// the true machine, Gaussian encoder noise) with the encoders on the nuts, each carriage
/// `b_i/2` off its nut on the flank that the true machine's statics decide: gravity of the
/// effector, probe and rods, the probe's trigger force along the contact normal, and the guide
/// friction against the carriage's motion along the approach (true geometry). The reference
/// the physics twin is compared with.
#[derive(Debug, Clone)]
pub struct AnalyticBacklashSource {
    /// Backlash width of each screw (m).
    pub width: [f64; 3],
    /// Masses, friction and probe of the true machine.
    pub physics: FlankPhysics,
}

/// What decides the flanks on `scenario`'s machine: `machine` (the URDF as read) with the
/// scenario's `[twin]` overrides applied gives the masses, the guide friction and the backlash
/// width of every screw (m); `trigger` is the probe's.
pub fn machine_physics(
    scenario: &Scenario,
    machine: &Mechanism,
    trigger: TriggerForce,
) -> Result<(FlankPhysics, [f64; 3]), SweepError> {
    let mut m = machine.clone();
    scenario.twin.apply(&mut m)?;
    let vl = m.virtual_link()?;
    let width = std::array::from_fn(|i| {
        m.joints[vl.drive_joint[i]]
            .drive
            .as_ref()
            .map_or(0.0, |d| d.backlash)
    });
    let physics = FlankPhysics {
        // The twin's gravity, so that both sources load the machine alike.
        mass: m.mass_model(crate::twin::TwinConfig::default().gravity)?,
        trigger,
    };
    Ok((physics, width))
}

impl AnalyticBacklashSource {
    /// The source for `scenario`'s machine ([`machine_physics`]).
    pub fn new(scenario: &Scenario, machine: &Mechanism, trigger: TriggerForce) -> Result<Self, SweepError> {
        let (physics, width) = machine_physics(scenario, machine, trigger)?;
        Ok(Self { width, physics })
    }

    /// The true nut loads (N) and flanks (nut − carriage, m) of planned touch `p`.
    fn flank(
        &self,
        scenario: &Scenario,
        p: &PlannedPoint,
    ) -> Result<([f64; 3], [f64; 3]), crate::kinematics::KinematicsError> {
        let load = nut_loads(&self.physics, &scenario.truth, &p.contact())?;
        let flank = std::array::from_fn(|i| -bearing_of_load(load[i]) * self.width[i] * 0.5);
        Ok((load, flank))
    }
}

impl TouchSource for AnalyticBacklashSource {
    fn measure(
        &self,
        scenario: &Scenario,
        planned: &[PlannedPoint],
        repeat: u64,
    ) -> Result<Measured, SourceError> {
        let mut rng = rng_for(scenario.seed, repeat);
        let (touches, misses, flanks) = simulate_flanked_touches(
            &scenario.truth,
            &scenario.stroke,
            &scenario.limits,
            planned,
            scenario.sigma_q,
            &mut rng,
            |p| self.flank(scenario, p).map(|(_, f)| f),
        );
        let missed: Vec<usize> = misses.iter().map(|m| m.index).collect();
        let truth = planned
            .iter()
            .enumerate()
            .filter(|(i, _)| !missed.contains(i))
            .zip(&flanks)
            .map(|((index, p), flank)| TouchTruth {
                flank: *flank,
                screw_force: self.flank(scenario, p).ok().map(|(load, _)| load),
                ..TouchTruth::planned(index, p.tip.into())
            })
            .collect();
        Ok(Measured {
            touches,
            misses,
            truth,
        })
    }
}

/// The touch source of a grid point whose scenario is `scenario` ([`point_scenario`]). The one
/// place where a mode becomes a source: the analytic machine with backlash, or the physics
/// twin's probing cycle ([`crate::scenario::PhysicsSource`]).
pub fn source_for(
    mode: Mode,
    scenario: &Scenario,
    machine: &Mechanism,
    spec: &SweepSpec,
) -> Result<Box<dyn TouchSource>, SweepError> {
    match mode {
        Mode::Analytic => Ok(Box::new(AnalyticBacklashSource::new(
            scenario,
            machine,
            spec.trigger,
        )?)),
        Mode::Physics => Ok(Box::new(crate::scenario::PhysicsSource::with_machine(
            scenario,
            machine,
            crate::twin::TwinConfig::default(),
        )?)),
    }
}
