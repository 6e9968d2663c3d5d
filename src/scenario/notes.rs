//! What a run of a scenario in its mode leaves out that the file asks for.

use super::{Mode, Scenario};
use crate::cycle::CycleSettings;

impl Scenario {
    /// What a run in the scenario's mode ignores that the file asks for: physics-mode settings
    /// in an analytic run, the analytic reading noise in a physics run (one sentence each).
    #[must_use]
    pub fn ignored_by_mode(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.mode != Mode::Analytic {
            if self.sigma_q > 0.0 {
                out.push(format!(
                    "[noise] q_sigma_um = {} acts in analytic mode only; in physics mode the readings are the twin's encoders and probe",
                    self.sigma_q * 1e6
                ));
            }
            return out;
        }
        if !self.twin.overrides.is_empty() {
            let keys: Vec<&str> = self.twin.overrides.iter().map(|o| o.key.as_str()).collect();
            out.push(format!(
                "the [twin] imperfections ({}) act in physics mode only (`--mode physics`); the analytic run ignores them",
                keys.join(", ")
            ));
        }
        if self.cycle != CycleSettings::default() {
            out.push("the [cycle] settings act in physics mode only; the analytic run ignores them".into());
        }
        if self.attribution {
            out.push("`attribution = true` acts in physics mode only; the analytic run makes none".into());
        }
        out
    }
}
