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
    /// `lab_touches.csv` (the qualification's and the ISO 10360-5 test's readings, cases
    /// `qualification` and `iso10360-5`), when the run had a lab day.
    pub lab_touches_csv: Option<Vec<u8>>,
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
        let lab_touches_csv = match &result.lab {
            Some(lab) => {
                let mut rows = Vec::new();
                for (name, t) in [
                    ("qualification", &lab.qualification),
                    ("iso10360-5", &lab.probing),
                ] {
                    if let Some(t) = t {
                        rows.extend(t.touches.iter().map(|x| super::TouchRow::touch(name, x)));
                    }
                }
                let mut csv = Vec::new();
                write_touches(&mut csv, &rows, false)?;
                Some(csv)
            }
            None => None,
        };
        Ok(Self {
            results,
            touches_csv,
            failed_cases,
            lab_touches_csv,
        })
    }

    /// Write `results.json` and `touches.csv` (and `lab_touches.csv` after a lab day) into
    /// `dir`; their paths. The checksum of the touches goes beside them (`touches.csv.sha256`,
    /// [`verify_checksum`](super::verify_checksum)): an old one is removed first, the new one
    /// written after the touches, so that no checksum ever vouches for another file.
    pub fn write(&self, dir: &OutDir) -> Result<Vec<PathBuf>, OutputError> {
        let json = to_json(&self.results, "results.json")?;
        let touches = dir.dir().join("touches.csv");
        let sum = super::checksum_path(&touches);
        match std::fs::remove_file(&sum) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(OutputError::Write { path: sum, source: e });
            }
            _ => {}
        }
        let mut out = vec![
            dir.write("results.json", json.as_bytes())?,
            dir.write("touches.csv", &self.touches_csv)?,
        ];
        dir.write(
            "touches.csv.sha256",
            super::checksum_line("touches.csv", &self.touches_csv).as_bytes(),
        )?;
        if let Some(csv) = &self.lab_touches_csv {
            out.push(dir.write("lab_touches.csv", csv)?);
        }
        Ok(out)
    }
}
