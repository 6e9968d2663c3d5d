//! The axis keys of `[sweep]` and `[sweep.quick]`.

use toml::Value;

use super::grid::{Axes, PlanKind};
use super::values::{Ctx, um};
use super::{AXIS_KEYS, OTHER_KEYS};
use crate::scenario::{Mode, ScenarioError};

impl Ctx<'_> {
    /// The axes of `table` (at `path`), each falling back to `base`.
    pub(crate) fn axes(
        &self,
        path: &[&str],
        table: &toml::Table,
        base: &Axes,
        allow_quick: bool,
    ) -> Result<Axes, ScenarioError> {
        let mut a = base.clone();
        for (key, v) in table {
            let kp: Vec<&str> = path
                .iter()
                .copied()
                .chain(std::iter::once(key.as_str()))
                .collect();
            match key.as_str() {
                "repeats" => {
                    a.repeats = match v {
                        Value::Integer(n) if *n >= 1 => *n as usize,
                        other => {
                            return Err(self.err(
                                &kp,
                                None,
                                format!("expected a whole number of repeats ≥ 1, found {other}"),
                            ));
                        }
                    }
                }
                "mode" => {
                    a.mode = self.choice(&kp, v, "mode", Mode::parse, "\"analytic\", \"physics\"")?;
                }
                "plan" => {
                    a.plan = self.choice(
                        &kp,
                        v,
                        "plan",
                        |s| PlanKind::ALL.into_iter().find(|p| p.name() == s),
                        "\"cap\", \"full\", \"iso10360\", \"bidirectional\", \"bidirectional_full\"",
                    )?;
                }
                "friction_n" => {
                    a.friction = self
                        .numbers(&kp, v, "a guide friction in N")?
                        .into_iter()
                        .map(Some)
                        .collect();
                }
                "clearance_um" => a.clearance = um(self.numbers(&kp, v, "a clearance in µm")?),
                "probe_repeatability_um" => {
                    a.probe_repeatability = um(self.numbers(&kp, v, "a repeatability σ in µm")?);
                }
                "probe_lobing_um" => a.probe_lobing = um(self.numbers(&kp, v, "a lobing amplitude in µm")?),
                "backlash_um" => {
                    let what = "a backlash width in µm (one number for the three screws, or [b0, b1, b2])";
                    let mut out = Vec::new();
                    for (i, x) in self.array(&kp, v, what)?.iter().enumerate() {
                        out.push(match x {
                            Value::Array(per) => {
                                if per.len() != 3 {
                                    return Err(self.err(
                                        &kp,
                                        Some(i),
                                        format!("expected [b0, b1, b2] in µm, found {} values", per.len()),
                                    ));
                                }
                                let mut b = [0.0; 3];
                                for (k, y) in per.iter().enumerate() {
                                    b[k] = self.number(&kp, Some(i), y, what)? * 1e-6;
                                }
                                b
                            }
                            x => [self.number(&kp, Some(i), x, what)? * 1e-6; 3],
                        });
                    }
                    a.backlash = out;
                }
                "quick" if allow_quick => {}
                k if allow_quick && OTHER_KEYS.contains(&k) => {}
                k => {
                    let mut valid: Vec<&str> = AXIS_KEYS.to_vec();
                    if allow_quick {
                        valid.extend(OTHER_KEYS);
                    }
                    return Err(self.err(
                        &kp,
                        None,
                        format!(
                            "unknown key `{k}` in [{}]: expected one of {} (units in the key names)",
                            path.join("."),
                            valid.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(a)
    }
}
