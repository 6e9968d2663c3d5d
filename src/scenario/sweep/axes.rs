//! The axis keys of `[sweep]` and `[sweep.quick]`.

use toml::Value;

use super::file::AxisValues;
use super::grid::{Axes, PlanKind};
use super::values::{Ctx, um};
use crate::scenario::limits::{
    MAX_FORCE_N, MAX_PLAY_UM, MAX_PROBE_SCATTER_UM, MAX_REPEATS, MAX_SWEEP_POINTS, MAX_SWEEP_TASKS,
};
use crate::scenario::{Mode, ScenarioError};

impl Ctx<'_> {
    /// The axes `table` (of the table at `path`), each falling back to `base`.
    pub(crate) fn axes(
        &self,
        path: &[&str],
        table: AxisValues<'_>,
        base: &Axes,
    ) -> Result<Axes, ScenarioError> {
        let mut a = base.clone();
        for (key, v) in table {
            let Some(v) = v else {
                continue;
            };
            let kp: Vec<&str> = path.iter().copied().chain(std::iter::once(key)).collect();
            match key {
                "repeats" => {
                    a.repeats = match v {
                        Value::Integer(n) if *n >= 1 && n.unsigned_abs() <= MAX_REPEATS as u64 => *n as usize,
                        other => {
                            return Err(self.err(
                                &kp,
                                None,
                                format!(
                                    "expected a whole number of repeats ≥ 1 and at most {MAX_REPEATS}, found {other}"
                                ),
                            ));
                        }
                    }
                }
                "mode" => {
                    a.mode = self.choice(&kp, v, "mode", Mode::parse, "\"analytic\", \"physics\"")?;
                    self.once(&kp, &a.mode)?;
                }
                "plan" => {
                    a.plan = self.choice(
                        &kp,
                        v,
                        "plan",
                        |s| PlanKind::ALL.into_iter().find(|p| p.name() == s),
                        "\"cap\", \"full\", \"iso10360\", \"bidirectional\", \"bidirectional_full\"",
                    )?;
                    self.once(&kp, &a.plan)?;
                }
                "friction_n" => {
                    a.friction = self
                        .bounded_numbers(&kp, v, "a guide friction in N", MAX_FORCE_N, "N")?
                        .into_iter()
                        .map(Some)
                        .collect();
                }
                "clearance_um" => {
                    a.clearance = um(self.bounded_numbers(&kp, v, "a clearance in µm", MAX_PLAY_UM, "µm")?);
                }
                "probe_repeatability_um" => {
                    a.probe_repeatability = um(self.bounded_numbers(
                        &kp,
                        v,
                        "a repeatability σ in µm",
                        MAX_PROBE_SCATTER_UM,
                        "µm",
                    )?);
                }
                "probe_lobing_um" => {
                    a.probe_lobing = um(self.bounded_numbers(
                        &kp,
                        v,
                        "a lobing amplitude in µm",
                        MAX_PROBE_SCATTER_UM,
                        "µm",
                    )?);
                }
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
                                    let x = self.number(&kp, Some(i), y, what)?;
                                    b[k] = self.at_most(&kp, Some(i), x, MAX_PLAY_UM, what, "µm")? * 1e-6;
                                }
                                b
                            }
                            x => {
                                let x = self.number(&kp, Some(i), x, what)?;
                                [self.at_most(&kp, Some(i), x, MAX_PLAY_UM, what, "µm")? * 1e-6; 3]
                            }
                        });
                    }
                    // To 10⁻⁶ µm, as the grid point's key shows them.
                    let shown: Vec<Vec<f64>> = out
                        .iter()
                        .map(|b| super::values::key_resolution(&b.map(|x| x * 1e6)))
                        .collect();
                    self.once(&kp, &shown)?;
                    a.backlash = out;
                }
                _ => unreachable!("the axis keys of AxisValues"),
            }
        }
        self.bounded(path, &a)?;
        Ok(a)
    }

    /// The grid of `a` (at `path`) within [`MAX_SWEEP_POINTS`] points and [`MAX_SWEEP_TASKS`]
    /// tasks, counted before any point is enumerated.
    fn bounded(&self, path: &[&str], a: &Axes) -> Result<(), ScenarioError> {
        let lens = [
            a.mode.len(),
            a.plan.len(),
            a.friction.len(),
            a.clearance.len(),
            a.probe_repeatability.len(),
            a.probe_lobing.len(),
            a.backlash.len(),
        ];
        let points = lens.iter().try_fold(1usize, |p, &n| p.checked_mul(n));
        let names = "mode × plan × friction_n × clearance_um × probe_repeatability_um × probe_lobing_um × backlash_um";
        match points {
            Some(p) if p <= MAX_SWEEP_POINTS => {}
            _ => {
                let shown: Vec<String> = lens.iter().map(usize::to_string).collect();
                return Err(self.err(
                    path,
                    None,
                    format!(
                        "expected at most {MAX_SWEEP_POINTS} grid points, found {} ({names})",
                        shown.join(" × ")
                    ),
                ));
            }
        }
        let points = points.unwrap_or(usize::MAX);
        if points.checked_mul(a.repeats).is_none_or(|t| t > MAX_SWEEP_TASKS) {
            return Err(self.err(
                path,
                None,
                format!(
                    "expected at most {MAX_SWEEP_TASKS} tasks (grid points × repeats), found {points} × {}",
                    a.repeats
                ),
            ));
        }
        Ok(())
    }
}
