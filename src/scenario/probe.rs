//! The scenario's changes to the URDF's probe.

use crate::mechanism::ProbeSpec;

/// Overrides of the URDF's probe from the scenario's `[probe]` (SI; `None`: the URDF's).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProbeOverrides {
    /// Lateral trigger force (N).
    pub trigger_force_lateral: Option<f64>,
    /// Axial trigger force (N).
    pub trigger_force_axial: Option<f64>,
    /// Lateral stiffness (N/m).
    pub stiffness_lateral: Option<f64>,
    /// Axial stiffness (N/m).
    pub stiffness_axial: Option<f64>,
    /// Lobing amplitude (m).
    pub lobing: Option<f64>,
    /// Lobing phase (rad).
    pub lobing_phase: Option<f64>,
    /// Repeatability σ (m).
    pub repeatability: Option<f64>,
    /// Latency (s).
    pub latency: Option<f64>,
    /// Overtravel allowance (m).
    pub overtravel: Option<f64>,
}

impl ProbeOverrides {
    /// `base` with the overrides applied.
    #[must_use]
    pub fn apply(&self, base: ProbeSpec) -> ProbeSpec {
        ProbeSpec {
            trigger_force_lateral: self.trigger_force_lateral.unwrap_or(base.trigger_force_lateral),
            trigger_force_axial: self.trigger_force_axial.unwrap_or(base.trigger_force_axial),
            stiffness_lateral: self.stiffness_lateral.unwrap_or(base.stiffness_lateral),
            stiffness_axial: self.stiffness_axial.unwrap_or(base.stiffness_axial),
            lobing: self.lobing.unwrap_or(base.lobing),
            lobing_phase: self.lobing_phase.unwrap_or(base.lobing_phase),
            repeatability: self.repeatability.unwrap_or(base.repeatability),
            latency: self.latency.unwrap_or(base.latency),
            overtravel: self.overtravel.unwrap_or(base.overtravel),
            ..base
        }
    }
}
