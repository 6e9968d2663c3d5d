//! Scenario files: TOML read with serde (unknown keys rejected, units in key names), validated
//! into an SI [`Scenario`]; and the runner that executes them.
//!
//! Parsing (`file`) is the I/O edge: [`parse_scenario`] takes the text and a name for messages,
//! [`load_scenario`] reads a file. Every error names the file, the line and the key.

mod error;
mod file;
pub mod limits;
mod resolve;
mod runner;
mod spans;

pub use error::ScenarioError;
pub use file::ScenarioFile;
pub use resolve::{
    Artifact, Case, Scenario, TwinOverride, TwinSettings, load_params_file, load_scenario, parse_params_file,
    parse_scenario,
};
pub use runner::{CaseOutcome, CaseSummary, ParamSummary, RunObserver, RunResult, identify_case, run};
