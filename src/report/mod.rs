//! Writers of results: the paper-style text tables, `results.json` and `touches.csv`.
//! These are the I/O edge for results; the math modules never format or write. Every output
//! file is written whole or not at all ([`crate::loader::write_atomic`]).

mod attribution;
mod csv_touches;
mod json;
mod lab;
pub mod output;
mod physics;
mod run;
mod table;
mod twin;

pub use attribution::attribution_text;
pub use csv_touches::{
    MissRow, TRUTH_COLUMNS, TouchCsvError, TouchFile, TouchRow, case_names, check_readings, checksum_line,
    checksum_path, load_touch_file, load_touch_lines, load_touches, read_touch_file, read_touch_lines,
    read_touches, sha256_hex, verify_checksum, write_touches,
};
pub use json::{
    CaseInput, CaseJson, QualificationUsedJson, ResultsJson, VerificationJson, case_json, results_json,
};
pub use lab::{LabJson, lab_json, lab_table};
pub use output::{Console, FileUse, OutDir, OutputError, Writes, check_writes, to_json};
pub use physics::{physics_touch_lines, touch_rows};
pub use run::RunReport;
pub use table::{identify_table, run_table};
pub use twin::twin_check_text;
