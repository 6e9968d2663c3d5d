//! The runner of a scenario: per case, touches from a [`crate::source::TouchSource`] →
//! identification → verification, Monte-Carlo repeats in parallel and their statistics; and
//! the attribution of a physics run's error to the machine's imperfections.

mod attribution;
mod lab_day;
mod runner;
mod summary;

pub use attribution::{Attribution, AttributionCase, AttributionRow, attribution, attribution_with};
pub use lab_day::{Calibrated, LabReadings, length_readings, probe_offsets};
pub use runner::{CaseOutcome, RunObserver, RunResult, identify_case, run, run_with};
pub(crate) use summary::mean_std;
pub use summary::{CaseSummary, ParamSummary};
