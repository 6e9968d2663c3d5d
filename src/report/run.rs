//! The report of a run: `results.json` (typed, with the attribution when one was made) and
//! `touches.csv`, and which cases failed.

use std::path::PathBuf;

use super::output::{OutDir, OutputError, to_json};
use super::{ResultsJson, results_json, touch_rows, write_touches};
use crate::run::{Attribution, RunResult};

/// What a run leaves: the contents of its files and the cases whose reported identification
/// failed.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// `results.json`.
    pub results: ResultsJson,
    /// `touches.csv`, as written.
    pub touches_csv: Vec<u8>,
    /// The cases whose identification (the first repeat, the one in the tables) did not
    /// converge or converged on data that cannot see every unknown.
    pub failed_cases: Vec<String>,
}

impl RunReport {
    /// The report of `result` (touches from the physics twin when `physics`: `touches.csv`
    /// then has the truth columns), with the `attribution` when one was made.
    pub fn new(
        result: &RunResult,
        physics: bool,
        attribution: Option<Attribution>,
    ) -> Result<Self, csv::Error> {
        let mut results = results_json(result);
        results.attribution = attribution;
        let mut touches_csv = Vec::new();
        write_touches(&mut touches_csv, &touch_rows(result), physics)?;
        let failed_cases = result
            .cases
            .iter()
            .filter(|c| {
                let id = &c.identification;
                !id.converged() || !id.statistics.as_ref().is_some_and(|s| s.identifiable)
            })
            .map(|c| c.case.name.clone())
            .collect();
        Ok(Self {
            results,
            touches_csv,
            failed_cases,
        })
    }

    /// Write `results.json` and `touches.csv` into `dir`; their paths.
    pub fn write(&self, dir: &OutDir) -> Result<[PathBuf; 2], OutputError> {
        let json = to_json(&self.results, "results.json")?;
        Ok([
            dir.write("results.json", json.as_bytes())?,
            dir.write("touches.csv", &self.touches_csv)?,
        ])
    }
}
