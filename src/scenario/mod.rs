//! Scenario files: TOML read with serde (unknown keys rejected, units in key names), validated
//! into an SI [`Scenario`] (the runner that executes them is [`crate::run`]).
//!
//! Parsing (`file`) is the I/O edge: [`parse_scenario`] takes the text and a name for messages,
//! [`load_scenario`] reads a file. Every error names the file, the line and the key.

mod error;
mod file;
pub mod limits;
mod resolve;

pub use error::ScenarioError;
pub use file::{ModeName, ScenarioFile};
pub use resolve::{
    Artifact, Case, ProbeOverrides, Scenario, TwinOverride, TwinSettings, load_params_file, load_scenario,
    parse_params_file, parse_scenario,
};
