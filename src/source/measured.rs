//! What a source measured for one plan: the touches, the misses and the truth behind each touch.

use serde::{Deserialize, Serialize};

use super::Miss;
use crate::identify::Touch;

/// What a source knows about one touch that a real machine would not: the truth behind the
/// reading. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TouchTruth {
    /// Index of the touch in the plan.
    pub index: usize,
    /// True probe-ball centre at the latch (m).
    pub tip: [f64; 3],
    /// Nut minus carriage along each screw at the latch (m): which flank each nut bears on
    /// (0 without backlash).
    pub flank: [f64; 3],
    /// Contact point on the artifact (m), when the source models the contact.
    pub contact: Option<[f64; 3]>,
    /// Stylus deflection at the trigger (m), when modelled.
    pub deflection: Option<f64>,
    /// Axial force of each carriage on its nut (N, positive outward), when modelled.
    pub screw_force: Option<[f64; 3]>,
    /// Simulated time of the trigger (s), when there is a clock.
    pub time: Option<f64>,
    /// Latched encoder counts from home, when there are encoders.
    pub counts: Option<[i64; 3]>,
}

impl TouchTruth {
    /// The truth of a touch exactly at its planned tip (m): no flank, nothing else modelled.
    #[must_use]
    pub fn planned(index: usize, tip: [f64; 3]) -> Self {
        Self {
            index,
            tip,
            flank: [0.0; 3],
            contact: None,
            deflection: None,
            screw_force: None,
            time: None,
            counts: None,
        }
    }
}

/// The touches a source made for one plan, in plan order, with the planned points it could
/// not touch and the truth behind each touch (same order as `touches`), and the spheres'
/// locations when the plan was run from located centres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Measured {
    /// The touches made.
    pub touches: Vec<Touch>,
    /// Planned points that gave no touch, with why.
    pub misses: Vec<Miss>,
    /// Per touch, the truth behind it.
    pub truth: Vec<TouchTruth>,
    /// The locations of the plan's spheres before its points (physics mode with `[cycle]
    /// locate`; empty otherwise): reported beside the touches, not among them.
    pub locations: Vec<crate::cycle::SphereLocation>,
}
