//! A planned point that gave no touch, and why: the analytic machine's reasons or the probing
//! cycle's. `Display` gives the text `touches.csv` and `results.json` carry.

use crate::cycle::{CycleMiss, CycleMissReason};
use crate::simulate::{AnalyticMiss, AnalyticMissReason};

/// A planned touch that could not be made, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct Miss {
    /// Index in the plan.
    pub index: usize,
    /// Sphere index (0-based).
    pub sphere: usize,
    /// Why it was not made.
    pub reason: MissReason,
}

/// Why a source made no touch at a planned point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissReason {
    /// The analytic machine's: out of reach, out of stroke, singular, or no noise model.
    #[error(transparent)]
    Analytic(#[from] AnalyticMissReason),
    /// The probing cycle's: refused before moving, or a miss on the twin.
    #[error("{0}")]
    Cycle(CycleMissReason),
}

impl From<CycleMissReason> for MissReason {
    fn from(r: CycleMissReason) -> Self {
        Self::Cycle(r)
    }
}

impl MissReason {
    /// Whether the probing cycle refused the point before its approach.
    #[must_use]
    pub fn is_refusal(&self) -> bool {
        matches!(self, Self::Cycle(r) if r.is_refusal())
    }
}

impl From<AnalyticMiss> for Miss {
    fn from(m: AnalyticMiss) -> Self {
        Self {
            index: m.index,
            sphere: m.sphere,
            reason: m.reason.into(),
        }
    }
}

impl From<CycleMiss> for Miss {
    fn from(m: CycleMiss) -> Self {
        Self {
            index: m.index,
            sphere: m.sphere,
            reason: m.reason.into(),
        }
    }
}
