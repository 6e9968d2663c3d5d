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
        if self.cycle != CycleSettings::default() || self.locate.is_some() {
            out.push("the [cycle] settings act in physics mode only; the analytic run ignores them".into());
        }
        if self.attribution {
            out.push("`attribution = true` acts in physics mode only; the analytic run makes none".into());
        }
        out
    }

    /// What every command of the scenario ignores that the file asks for (`check`): those of
    /// [`Scenario::ignored_by_mode`], less the physics settings a physics point of the
    /// `[sweep]` uses (the `[cycle]` and `[twin]` imperfections).
    #[must_use]
    pub fn ignored_by_every_command(&self) -> Vec<String> {
        let mut out = self.ignored_by_mode();
        if self.mode == Mode::Analytic && self.uses_physics() {
            out.retain(|n| {
                !n.starts_with("the [cycle] settings") && !n.starts_with("the [twin] imperfections")
            });
        }
        out
    }

    /// Plans that cannot work, though a run runs them (one sentence each): a case with fewer
    /// planned touches than unknowns cannot be identified.
    #[must_use]
    pub fn plan_warnings(&self) -> Vec<String> {
        self.cases
            .iter()
            .filter_map(|c| {
                let n = self.plan_for(c).len();
                (n < c.unknowns.len()).then(|| {
                    format!(
                        "case `{}`: {n} planned touch(es) for {} unknowns: the identification cannot see every unknown (raise [plan] points_total or points_per_sphere)",
                        c.name,
                        c.unknowns.len()
                    )
                })
            })
            .collect()
    }
}
