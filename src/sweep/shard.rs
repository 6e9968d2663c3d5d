//! Shards of a grid: which part of the grid points one process runs.

use serde::{Deserialize, Serialize};

/// One part of a grid: the points whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This part, from 0.
    pub index: usize,
    /// Number of parts (1: the whole grid).
    pub count: usize,
}

impl Shard {
    /// The whole grid.
    pub const WHOLE: Self = Self { index: 0, count: 1 };

    /// The shard to run: `--shard K/N` (`flag`); else Slurm's job-array variables; else a
    /// Kubernetes Indexed Job's `JOB_COMPLETION_INDEX` with `--shards N` (`shards`); else the
    /// whole grid. `env` reads an environment variable.
    ///
    /// Slurm's array task `SLURM_ARRAY_TASK_ID` is shard (ID − `SLURM_ARRAY_TASK_MIN`) /
    /// `SLURM_ARRAY_TASK_STEP` of `SLURM_ARRAY_TASK_COUNT` (MIN 0 and STEP 1 when unset); an
    /// array with gaps (its MIN, MAX, STEP and COUNT disagree, as for `--array=1,3,7`), an ID
    /// off the steps, an ID without a COUNT or a COUNT without an ID, and `--shards` or
    /// `JOB_COMPLETION_INDEX` beside Slurm's variables are refused, naming the variables: each
    /// would otherwise run the wrong part of the grid, or the whole grid in every task.
    pub fn resolve(
        flag: Option<&str>,
        shards: Option<usize>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, String> {
        let parse = |what: &str, v: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| format!("{what}: expected a whole number, found `{v}`"))
        };
        let checked = |index: usize, count: usize, from: &str| {
            if count == 0 || index >= count {
                Err(format!("{from}: shard {index} of {count}: expected 0 ≤ K < N"))
            } else {
                Ok(Self { index, count })
            }
        };
        if let Some(f) = flag {
            let (k, n) = f
                .split_once('/')
                .ok_or_else(|| format!("--shard {f}: expected K/N, e.g. 0/4"))?;
            return checked(parse("--shard K", k)?, parse("--shard N", n)?, "--shard");
        }
        let var = |k: &'static str| env(k).map(|v| (k, v));
        let slurm: Vec<(&str, String)> = [
            "SLURM_ARRAY_TASK_ID",
            "SLURM_ARRAY_TASK_COUNT",
            "SLURM_ARRAY_TASK_MIN",
            "SLURM_ARRAY_TASK_MAX",
            "SLURM_ARRAY_TASK_STEP",
        ]
        .into_iter()
        .filter_map(var)
        .collect();
        let k8s = env("JOB_COMPLETION_INDEX");
        if !slurm.is_empty() {
            let names: Vec<&str> = slurm.iter().map(|(k, _)| *k).collect();
            let names = names.join(", ");
            if let Some(n) = shards {
                return Err(format!(
                    "--shards {n} (a Kubernetes Indexed Job) but Slurm's {names} are set: give --shard K/N, or run outside the Slurm job array"
                ));
            }
            if k8s.is_some() {
                return Err(format!(
                    "both JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) and Slurm's {names} are set: which shard this is cannot be told; give --shard K/N"
                ));
            }
            let get = |k: &str| {
                slurm
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(n, v)| parse(n, v))
                    .transpose()
            };
            let (Some(id), Some(count)) = (get("SLURM_ARRAY_TASK_ID")?, get("SLURM_ARRAY_TASK_COUNT")?)
            else {
                let missing: Vec<&str> = ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT"]
                    .into_iter()
                    .filter(|k| !slurm.iter().any(|(n, _)| n == k))
                    .collect();
                return Err(format!(
                    "Slurm's {names} set but not {}: a shard needs both SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, or every array task would run the whole grid; give --shard K/N",
                    missing.join(" nor ")
                ));
            };
            let min = get("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = get("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
            if step == 0 {
                return Err("SLURM_ARRAY_TASK_STEP 0: expected a step ≥ 1".into());
            }
            let offset = id
                .checked_sub(min)
                .ok_or_else(|| format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"))?;
            if offset % step != 0 {
                return Err(format!(
                    "SLURM_ARRAY_TASK_ID {id} is not on the steps of SLURM_ARRAY_TASK_MIN {min} + k × SLURM_ARRAY_TASK_STEP {step}"
                ));
            }
            if let Some(max) = get("SLURM_ARRAY_TASK_MAX")? {
                let regular = max >= min && (max - min) % step == 0 && (max - min) / step + 1 == count;
                if !regular {
                    return Err(format!(
                        "a Slurm job array with gaps (SLURM_ARRAY_TASK_MIN {min}, SLURM_ARRAY_TASK_MAX {max}, SLURM_ARRAY_TASK_STEP {step}, SLURM_ARRAY_TASK_COUNT {count}): its task IDs are not shards 0..{count}; use an array min-max[:step], or --shard K/N"
                    ));
                }
            }
            return checked(offset / step, count, "Slurm job array");
        }
        match (k8s, shards) {
            (Some(i), Some(n)) => checked(parse("JOB_COMPLETION_INDEX", &i)?, n, "JOB_COMPLETION_INDEX"),
            (None, Some(n)) => Err(format!(
                "--shards {n} needs JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) or use --shard K/{n}"
            )),
            _ => Ok(Self::WHOLE),
        }
    }

    /// Whether grid point `point` belongs to this shard.
    #[must_use]
    pub fn owns(&self, point: usize) -> bool {
        point % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| vars.iter().find(|(n, _)| *n == k).map(|(_, v)| (*v).to_string())
    }

    #[test]
    fn shard_from_flag_slurm_and_kubernetes() {
        let s = |index, count| Shard { index, count };
        assert_eq!(Shard::resolve(None, None, env(&[])), Ok(Shard::WHOLE));
        assert_eq!(Shard::resolve(Some("2/4"), None, env(&[])), Ok(s(2, 4)));
        // The flag wins over the environment.
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(Shard::resolve(Some("0/1"), None, env(&slurm)), Ok(Shard::WHOLE));
        assert_eq!(Shard::resolve(None, None, env(&slurm)), Ok(s(1, 4)));
        let k8s = [("JOB_COMPLETION_INDEX", "3")];
        assert_eq!(Shard::resolve(None, Some(5), env(&k8s)), Ok(s(3, 5)));
        for bad in [
            Shard::resolve(Some("4/4"), None, env(&[])),
            Shard::resolve(Some("1-4"), None, env(&[])),
            Shard::resolve(Some("a/4"), None, env(&[])),
            Shard::resolve(None, Some(2), env(&[])),
            Shard::resolve(None, Some(3), env(&k8s)),
        ] {
            assert!(bad.is_err(), "{bad:?}");
        }
        // Every point in exactly one of N shards.
        for p in 0..20 {
            assert_eq!((0..3).filter(|&k| s(k, 3).owns(p)).count(), 1);
        }
    }

    /// Issue 19.10: a half-set Slurm array ran the whole grid in every task; `--shards` with
    /// JOB_COMPLETION_INDEX was silently overridden by Slurm's variables; STEP was ignored.
    #[test]
    fn half_set_conflicting_and_stepped_environments() {
        let s = |index, count| Shard { index, count };
        // --array=0-15:4 → IDs 0, 4, 8, 12: shards 0..4.
        for (id, k) in [("0", 0), ("4", 1), ("8", 2), ("12", 3)] {
            let v = [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "12"),
                ("SLURM_ARRAY_TASK_STEP", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ];
            assert_eq!(Shard::resolve(None, None, env(&v)), Ok(s(k, 4)), "id {id}");
        }
        // --array=3-9:3 → 3, 6, 9 (MAX unset too).
        let v = [
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_STEP", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(Shard::resolve(None, None, env(&v)), Ok(s(2, 3)));
        let refused = |vars: &[(&str, &str)], shards: Option<usize>, names: &[&str]| {
            let e = Shard::resolve(None, shards, env(vars)).unwrap_err();
            for n in names {
                assert!(e.contains(n), "{n} not named: {e}");
            }
        };
        refused(
            &[("SLURM_ARRAY_TASK_ID", "1")],
            None,
            &["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT"],
        );
        refused(
            &[("SLURM_ARRAY_TASK_COUNT", "4")],
            None,
            &["SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_ID"],
        );
        refused(
            &[("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "3")],
            None,
            &["SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_ID"],
        );
        let slurm = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "4")];
        let both = [slurm[0], slurm[1], ("JOB_COMPLETION_INDEX", "1")];
        refused(&both, Some(4), &["--shards 4", "SLURM_ARRAY_TASK_ID"]);
        refused(&slurm, Some(4), &["--shards 4", "SLURM_ARRAY_TASK_COUNT"]);
        refused(&both, None, &["JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID"]);
        // Off the steps; a list with gaps (--array=1,3,7); a zero step.
        refused(
            &[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_STEP", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            None,
            &["SLURM_ARRAY_TASK_ID 5", "SLURM_ARRAY_TASK_STEP 4"],
        );
        refused(
            &[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
            None,
            &["SLURM_ARRAY_TASK_MAX 7", "SLURM_ARRAY_TASK_COUNT 3"],
        );
        refused(
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_STEP", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
            None,
            &["SLURM_ARRAY_TASK_STEP"],
        );
        // Every point in exactly one of N shards.
        for p in 0..20 {
            assert_eq!((0..3).filter(|&k| s(k, 3).owns(p)).count(), 1);
        }
    }
}
