//! `touches.csv`: the measured (or simulated) touches, the interface to a real machine.
//!
//! Columns: `sphere,q0_mm,q1_mm,q2_mm` (sphere numbered from 1; q the encoder-derived carriage
//! positions), optionally `dir_x,dir_y,dir_z` (unit approach direction, into the surface) and
//! `case` (the case a row belongs to, as written by `pcmm run`).
//!
//! A physics run adds what the twin knows that a machine would not ([`TRUTH_COLUMNS`]): the
//! plan index and point, the latched counts, the true ball centre and contact point at the
//! trigger, the deflection, each nut's flank and load, the time, and for a planned point
//! without a touch its reason in `miss` with empty q. The reader checks those columns (each
//! empty or what it says), does not fit them, and lists the misses ([`TouchFile`]); a row with
//! both a miss reason and readings is refused.
//!
//! [`write_touches`] (in `writer`) writes it; [`read_touches`] and [`load_touches`] (in
//! `reader`) read it back for `pcmm identify`; [`check_readings`] (in `check`) refuses readings
//! the machine cannot give. `pcmm run` writes a checksum beside the file (`touches.csv.sha256`,
//! in `touch_checksum`), which the reader checks when it is there.

mod check;
mod reader;
mod touch_checksum;
mod touch_file;
mod writer;

use thiserror::Error;

pub use check::check_readings;
pub use reader::{
    case_names, load_touch_file, load_touch_lines, load_touches, read_touch_file, read_touch_lines,
    read_touches,
};
pub use touch_checksum::{checksum_line, checksum_path, sha256_hex, verify_checksum};
pub use touch_file::{MissRow, TouchFile};
pub use writer::{TouchRow, write_touches};

/// A touches file that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{file}{}: {message}", if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct TouchCsvError {
    /// The file.
    pub file: String,
    /// 1-based line (1 is the header; 0 when unknown).
    pub line: usize,
    /// What is wrong and what was expected.
    pub message: String,
}

/// The columns a physics run adds (units in the names).
pub const TRUTH_COLUMNS: [&str; 25] = [
    "index",
    "planned_x_mm",
    "planned_y_mm",
    "planned_z_mm",
    "plan_dir_x",
    "plan_dir_y",
    "plan_dir_z",
    "counts0",
    "counts1",
    "counts2",
    "true_tip_x_mm",
    "true_tip_y_mm",
    "true_tip_z_mm",
    "contact_x_mm",
    "contact_y_mm",
    "contact_z_mm",
    "deflection_um",
    "flank0_um",
    "flank1_um",
    "flank2_um",
    "screw_force0_n",
    "screw_force1_n",
    "screw_force2_n",
    "time_s",
    "miss",
];

const CORE_COLUMNS: [&str; 8] = [
    "case", "sphere", "q0_mm", "q1_mm", "q2_mm", "dir_x", "dir_y", "dir_z",
];
