//! Scenario files: TOML read with serde (unknown keys rejected, units in key names), validated
//! into an SI [`Scenario`] (the runner that executes them is [`crate::run`]).
//!
//! Parsing (`file`) is the I/O edge: [`parse_scenario`] takes the text and a name for messages,
//! [`load_scenario`] reads a file. Every error names the file, the line and the key.

mod check;
mod check_locate;
mod error;
mod file;
pub mod lab_sections;
pub mod limits;
mod load;
mod machine;
mod mode;
mod notes;
pub mod plans;
mod probe;
mod section;
pub mod sweep;
mod twin;
mod types;

pub use check::{MachineCheck, PhysicsMachine, true_machine};
pub use error::ScenarioError;
pub use file::ScenarioFile;
pub use load::{load_params_file, load_scenario, parse_scenario_file};
pub(crate) use machine::URDF_KEY;
pub use mode::Mode;
pub use probe::ProbeOverrides;
pub use section::{parse_params_file, parse_scenario};
pub use twin::{TwinOverride, TwinSettings};
pub use types::{Artifact, Case, Scenario};

/// The name of the uncalibrated model among a lab day's models (results.json
/// `lab.models[].model`, beside the cases' names); no case may take it.
pub const LAB_NOMINAL_MODEL: &str = "nominal";
