//! Sweeps: a grid of scenario values (`[sweep]` in a scenario file) times Monte-Carlo repeats,
//! run in parallel, resumable, shardable over a cluster, summarised as tables and plots.
//!
//! - the `[sweep]` table and its grid points are validated with the scenario
//!   ([`crate::scenario::sweep`], re-exported here);
//! - [`source`]: the scenario at a grid point and its touch source ([`source_for`]: the
//!   analytic machine with backlash, or the physics twin's probing cycle);
//! - [`exec`]: one task (grid point × repeat): measure once per plan, fit every case with every
//!   flank model on the same touches (pure);
//! - [`summary`]: statistics over the repeats (pure);
//! - [`store`], [`output`], [`lab_output`], [`plot`]: the records file, the final files (the
//!   lab day's columns apart) and plots (I/O edge);
//! - [`run`]: running a grid (or one shard of it) on a thread pool, and merging shards.
//!
//! Determinism: repeat `r` of every grid point draws from the stream `r` of the scenario's
//! seed (common random numbers: grid points differ by the swept value, not by the draw), and
//! the verification points from the stream the runner uses; records are pure functions of
//! (grid point, repeat), and the final files are regenerated from all records in grid order,
//! so thread count, interruption and sharding do not change them. Wall times are kept in
//! `timing.json` only.

pub mod exec;
pub mod lab_output;
pub mod output;
pub mod plot;
pub mod run;
pub mod shard;
pub mod source;
pub mod store;
pub mod summary;

pub use crate::scenario::sweep::{GridPoint, Method, PlanKind, SweepSpec, parse_sweep};
pub use exec::{FitRecord, PreparedPoint, TaskRecord, plan_points, run_task, twin_touches};
pub use run::{Progress, SweepOptions, SweepOutcome, merge, prepare_point, run_sweep};
pub use shard::Shard;
pub use source::{point_scenario, source_for};
pub use store::Manifest;

use thiserror::Error;

/// A sweep that cannot run or cannot be merged.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The scenario (or its `[sweep]`) is not valid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The machine description cannot be read.
    #[error(transparent)]
    Urdf(#[from] crate::urdf::UrdfError),
    /// The machine description is not valid.
    #[error(transparent)]
    Mechanism(#[from] crate::mechanism::MechanismError),
    /// Something the grid asks for cannot be realised yet.
    #[error("{file}{}: {message}", crate::loader::text::line_part(*.line))]
    Unavailable {
        /// The scenario file.
        file: String,
        /// Line of the key (0: the file as a whole).
        line: usize,
        /// What and why.
        message: String,
    },
    /// The touch source failed.
    #[error("touch source: {0}")]
    Source(crate::source::SourceError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// A worker thread count out of range.
    #[error("--jobs {0}: expected a number of worker threads in 1..={max}", max = crate::scenario::limits::MAX_JOBS)]
    Jobs(usize),
    /// The output folder (locked by another run) or a write it may not take.
    #[error(transparent)]
    Output(#[from] crate::loader::OutputError),
    /// Records or shards that do not belong together.
    #[error("{0}")]
    Mismatch(String),
}

impl From<crate::source::SourceError> for SweepError {
    /// A scenario or machine the source cannot realise is said as such; a failure of the
    /// source itself as the source's.
    fn from(e: crate::source::SourceError) -> Self {
        use crate::source::SourceError;
        match e {
            SourceError::Scenario(e) => Self::Scenario(e),
            SourceError::Mechanism(e) => Self::Mechanism(e),
            e => Self::Source(e),
        }
    }
}

impl SweepError {
    pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}
