//! Writers of results: the paper-style text tables, `results.json` and `touches.csv`.
//! These are the I/O edge for results; the math modules never format or write.

mod csv_touches;
mod json;
mod table;

pub use csv_touches::{TouchRow, load_touches, read_touches, write_touches};
pub use json::{CaseInput, CaseJson, ResultsJson, VerificationJson, case_json, results_json};
pub use table::{identify_table, run_table};
