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

    /// The shard to run: `--shard K/N` (`flag`); else Slurm's job-array variables
    /// (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`, of `SLURM_ARRAY_TASK_COUNT`); else a
    /// Kubernetes Indexed Job's `JOB_COMPLETION_INDEX` with `--shards N` (`shards`); else the
    /// whole grid. `env` reads an environment variable.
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
        if let (Some(id), Some(count)) = (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT")) {
            let min = env("SLURM_ARRAY_TASK_MIN").map_or(Ok(0), |m| parse("SLURM_ARRAY_TASK_MIN", &m))?;
            let id = parse("SLURM_ARRAY_TASK_ID", &id)?;
            let index = id
                .checked_sub(min)
                .ok_or_else(|| format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"))?;
            return checked(index, parse("SLURM_ARRAY_TASK_COUNT", &count)?, "Slurm job array");
        }
        match (env("JOB_COMPLETION_INDEX"), shards) {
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
}
