//! The touch-trigger probe in a run: the machine description's probe
//! ([`ProbeSpec`], with the seat law of its figures) after the scenario's `[probe]` overrides,
//! and the force it puts on an artifact on the twin. The law and its figures: docs/probe.md.

use nalgebra::Vector3;

use crate::mechanism::ProbeSpec;

/// The probe a run uses. Its figures and the seat law they parametrise (stiffness, trigger
/// force and pre-travel along a contact normal, the sensed directions) are the spec's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeModel {
    /// The figures: the description's, with the scenario's overrides applied.
    pub spec: ProbeSpec,
}

impl ProbeModel {
    /// The probe of `spec`.
    #[must_use]
    pub fn new(spec: ProbeSpec) -> Self {
        Self { spec }
    }

    /// Contact force (N, along `n`) at overlap `s` (m): elastic on the seat up to the trigger
    /// overlap `triggered_at`, then off the seat.
    #[must_use]
    pub fn contact_force(&self, n: &Vector3<f64>, s: f64, triggered_at: Option<f64>) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        let k = self.spec.stiffness(n);
        match triggered_at {
            Some(t) if s > t => k * t + self.spec.overtravel_stiffness * (s - t),
            _ => k * s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_elastic_to_the_trigger_then_soft() {
        let p = ProbeModel::new(ProbeSpec::tp20(0, 1e-3));
        let n = Vector3::z();
        assert_eq!(p.contact_force(&n, -1e-6, None), 0.0);
        assert!((p.contact_force(&n, 1e-6, None) - 0.3).abs() < 1e-12);
        let f = p.contact_force(&n, 11e-6, Some(1e-6));
        assert!((f - (0.3 + 100.0 * 10e-6)).abs() < 1e-12);
    }
}
