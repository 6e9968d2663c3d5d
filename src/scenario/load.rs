//! Reading scenario and parameter files: the text, then [`section`](super::section)'s
//! validators.

use std::path::Path;

use super::section::{parse_params_file, parse_scenario};
use super::{Scenario, ScenarioError};
use crate::kinematics::Params;
use crate::loader::text::ReadError;

/// Read a text file: its contents, or why not (I/O error, or not UTF-8, with the line).
fn read_text(path: &Path) -> Result<String, ScenarioError> {
    let file = path.display().to_string();
    crate::loader::text::read_utf8(path).map_err(|e| match e {
        ReadError::Io(message) => ScenarioError::Io { file, message },
        ReadError::NotUtf8 { line, offset } => ScenarioError::NotUtf8 { file, line, offset },
    })
}

/// Read and validate a scenario file ([`parse_scenario_file`]).
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = read_text(path)?;
    parse_scenario_file(&text, path)
}

/// Validate `text`, the contents of the scenario file at `path`: [`parse_scenario`], then the
/// paths the file names taken relative to its folder, as Cargo reads the paths in Cargo.toml
/// (text without a file, given to [`parse_scenario`], keeps them relative to the working
/// directory).
pub fn parse_scenario_file(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    let mut s = parse_scenario(text, &path.display().to_string())?;
    let dir = path.parent().unwrap_or_else(|| Path::new(""));
    s.twin.urdf = std::mem::take(&mut s.twin.urdf).relative_to(dir);
    Ok(s)
}

/// Read and validate a parameter file ([`parse_params_file`]).
pub fn load_params_file(path: &Path) -> Result<Params, ScenarioError> {
    let text = read_text(path)?;
    parse_params_file(&text, &path.display().to_string())
}
