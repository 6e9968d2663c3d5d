//! Stepping settings: a phase (step length, solver substeps and iterations) and the twin's
//! settings of each regime.

use serde::{Deserialize, Serialize};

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
/// squared and falls with the PGS iterations; [`TwinConfig::feedforward`] takes the statics'
/// load off the solver, so the coarse settings hold the state where no reading is taken:
/// moves run coarse (`transit`, 3 ms × 4 × 8), the stretch before a contact at 0.5 ms × 2
/// (`approach`), readings are taken fine (`fine`, 0.25 ms × 8). The cost is ~30-40 µs per
/// substep (docs/twin.md, "Cost of a touch").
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
                dt: 3e-3,
                substeps: 4,
                iterations: 8,
                split: false,
            },
            approach: Phase {
                dt: 0.5e-3,
                substeps: 2,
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
