//! Scenario files: TOML read with serde (unknown keys rejected, units in key names), validated
//! into an SI [`Scenario`]; and the runner that executes them.
//!
//! Parsing (`file`) is the I/O edge: [`parse_scenario`] takes the text and a name for messages,
//! [`load_scenario`] reads a file. Every error names the file, the line and the key.

mod attribution;
mod error;
mod file;
pub mod limits;
mod load;
mod machine;
mod mode;
mod notes;
mod physics;
mod probe;
pub(crate) mod runner;
mod section;
pub mod sweep;
mod twin;
mod types;

pub use attribution::{Attribution, AttributionCase, AttributionRow, attribution};
pub use error::ScenarioError;
pub use file::ScenarioFile;
pub use load::{load_params_file, load_scenario};
pub use mode::Mode;
pub use physics::{PhysicsSource, true_machine, visiting_order};
pub use probe::ProbeOverrides;
pub use runner::{
    AnalyticSource, CaseOutcome, CaseSummary, Measured, ParamSummary, RunObserver, RunResult, SourceError,
    TouchSource, TouchTruth, VERIFICATION_STREAM, identify_case, run, run_with,
};
pub use section::{parse_params_file, parse_scenario};
pub use twin::{TwinOverride, TwinSettings};
pub use types::{Artifact, Case, Scenario};
