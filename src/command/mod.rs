//! The commands of the `pcmm` binary as library functions: each reads its inputs once (the
//! scenario, the URDF), does its work through the rooms below, writes its report through the
//! one output path ([`crate::report::output`]: the [`Console`] for text, an [`OutDir`] for
//! files; the rerun target is opened here too) and returns the report, from which the binary
//! takes its exit status. The binary parses the arguments and calls one of these.
//!
//! This room sits above [`crate::viz`] (a run may be recorded), so it is built with the `viz`
//! feature, as the binary is.
//!
//! [`Console`]: crate::report::Console
//! [`OutDir`]: crate::report::OutDir

mod check;
mod identify;
mod qualified;
mod run;
mod serve;
mod twin;

pub use check::{CheckReport, check};
pub use identify::{IdentifyReport, IdentifyRequest, identify_measured};
pub use run::{RunRequest, run_scenario, run_scenario_with};
pub use serve::{ServeRequest, serve};
pub use twin::{TwinCheckRequest, twin_check};

use thiserror::Error;

/// Why a command could not do its work (its report says how the work went).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CommandError {
    /// The scenario (or what it asks of the machine).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The machine description.
    #[error(transparent)]
    Urdf(#[from] crate::urdf::UrdfError),
    /// The touch source failed.
    #[error(transparent)]
    Source(#[from] crate::source::SourceError),
    /// A sweep's grid point cannot be prepared.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// The twin.
    #[error(transparent)]
    Twin(#[from] crate::twin::TwinError),
    /// The touches file.
    #[error(transparent)]
    Touches(#[from] crate::report::TouchCsvError),
    /// `touches.csv` could not be formatted.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// An output folder or file.
    #[error(transparent)]
    Output(#[from] crate::report::OutputError),
    /// A lab day's results file (`identify --qualification`).
    #[error(transparent)]
    Qualification(#[from] crate::ippdme::CalibrationError),
    /// The machine to serve.
    #[error(transparent)]
    Serve(#[from] crate::ippdme::ServeError),
    /// The server's socket.
    #[error("cannot listen on {addr}: {source}")]
    Listen {
        /// The address.
        addr: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// The rerun recording.
    #[error(transparent)]
    Viz(#[from] crate::viz::VizError),
    /// The case asked for is not in the scenario.
    #[error("{file}: no case named `{name}` (cases: {})", .cases.join(", "))]
    NoCase {
        /// The scenario file.
        file: String,
        /// The name asked for.
        name: String,
        /// The scenario's cases.
        cases: Vec<String>,
    },
    /// A measured touch on a sphere the case does not use.
    #[error("{file}:{line}: the touch is on sphere {sphere}, which case `{case}` does not use")]
    SphereNotInCase {
        /// The touches file.
        file: String,
        /// Its line.
        line: usize,
        /// The sphere (from 1).
        sphere: usize,
        /// The case.
        case: String,
    },
    /// An option out of its range.
    #[error("{name} must be {expected}, found {value}")]
    Option {
        /// The option.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
        /// What it is.
        value: f64,
    },
}
