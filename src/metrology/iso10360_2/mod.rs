//! ISO 10360-2 length measurement test, adapted to this parallel CMM's cylindrical
//! verification volume (docs/metrology.md, "ISO 10360-2 on a cylinder").
//!
//! - [`measuring_lines`]: the 7 positions — the 4 space diagonals of the square prism
//!   inscribed in the cylinder (longest segments of the cylinder, like a box's diagonals) and
//!   3 others along x, y (rim to rim at mid-height) and the axis (bottom to top);
//! - [`plan_length_test`]: 5 test lengths per line, centred on it, the longest the line allows
//!   with the probe's (and a ball bar's) size; whether it reaches 66 % of the longest space
//!   diagonal is stated per line (the vertical line of a short cylinder cannot);
//! - [`LengthGauge`] (a block: faces probed from outside in opposite directions, so that probe
//!   size and reversal errors show; or, on the vertical line, whose lower face a hanging
//!   stylus cannot probe, a step gauge probed on faces looking the same way) and [`BallBar`],
//!   measured by [`measure_gauge`] and [`measure_ball_bar`];
//! - [`judge_lengths`]: E = L_meas − L_calibrated against `MPE_E = A + L/K`, E0 figures and
//!   the worst case.

mod gauge;
mod lines;
mod readings;
mod verdict;

use thiserror::Error;

pub use gauge::{
    BallBar, BallBarLength, GaugeFace, LengthError, LengthGauge, measure_ball_bar, measure_gauge,
};
pub use lines::{
    LineKind, MeasuringLine, longest_space_diagonal_m, measuring_lines, volume_contains, volume_is_valid,
};
pub use readings::{Bearing, LengthMiss, LengthReading, LengthReadings, LengthTruth, misses_by_line};
pub use verdict::{LengthRecord, LengthResult, LengthTestReport, Mpe, VerdictError, judge_lengths};

use crate::plan::VerificationVolume;

/// The share of the longest space diagonal the longest test length should reach (ISO 10360-2).
pub const LONGEST_SHARE: f64 = 0.66;

/// Settings of a length-test plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthPlanSettings {
    /// Test lengths per line.
    pub lengths_per_line: usize,
    /// Repetitions of each length.
    pub repetitions: usize,
    /// The shortest test length (m); the others are spread evenly up to the longest the line
    /// allows, each rounded down to a whole millimetre.
    pub shortest_m: f64,
    /// Radius of the stylus ball (m): the touches stay on the line inside the volume.
    pub ball_radius_m: f64,
    /// Plan a ball bar of this ball diameter (m) beside each gauge, at the same lengths.
    pub ball_bar_diameter_m: Option<f64>,
    /// The largest polar angle from the stylus axis (+z) a gauge face's outward normal may
    /// have and still be probed by the hanging stylus (rad). A line whose lower face would look
    /// further down gets a unidirectional step gauge (both faces facing its upper end) instead
    /// of a block: the vertical line always (its lower face looks straight down, where a
    /// kinematic probe does not sense and a hanging stylus cannot reach).
    pub max_face_polar_rad: f64,
}

impl Default for LengthPlanSettings {
    fn default() -> Self {
        Self {
            lengths_per_line: 5,
            repetitions: 3,
            shortest_m: 0.030,
            ball_radius_m: 1e-3,
            ball_bar_diameter_m: None,
            max_face_polar_rad: 135f64.to_radians(),
        }
    }
}

/// The test lengths on one line.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlan {
    /// The line.
    pub line: MeasuringLine,
    /// The longest length it allows: its length less the probe's (and the ball bar's) size
    /// at both ends (m).
    pub longest_allowed_m: f64,
    /// The test lengths, shortest first (m).
    pub lengths_m: Vec<f64>,
    /// Whether the longest reaches [`LONGEST_SHARE`] of the longest space diagonal.
    pub reaches_longest_share: bool,
    /// Whether its gauges are probed bidirectionally (a block) or not (a step gauge probed on
    /// faces looking the same way: see [`LengthPlanSettings::max_face_polar_rad`]).
    pub bidirectional: bool,
}

/// One planned length: a gauge (and a ball bar) centred on a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedLength {
    /// The line.
    pub line: LineKind,
    /// Index of the length on the line (0 = shortest).
    pub length_index: usize,
    /// The gauge block, faces across the line, probed from outside along the line.
    pub gauge: LengthGauge,
    /// The ball bar, when planned.
    pub ball_bar: Option<BallBar>,
}

/// A length-test plan.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthPlan {
    /// The verification volume.
    pub volume: VerificationVolume,
    /// Per line, its lengths.
    pub lines: Vec<LinePlan>,
    /// Every planned length, line by line, shortest first.
    pub lengths: Vec<PlannedLength>,
    /// Repetitions of each.
    pub repetitions: usize,
    /// The longest space diagonal of the volume (m).
    pub longest_space_diagonal_m: f64,
    /// What the plan could not do as ISO 10360-2 asks (e.g. a line shorter than 66 % of the
    /// longest diagonal), in words.
    pub notes: Vec<String>,
}

/// Why a length test could not be planned.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LengthPlanError {
    /// The volume is not a proper cylinder.
    #[error(
        "the verification volume (radius {radius_m} m, z {z_min_m}…{z_max_m} m) is not a cylinder of positive size"
    )]
    InvalidVolume {
        /// Radius (m).
        radius_m: f64,
        /// Lowest z (m).
        z_min_m: f64,
        /// Highest z (m).
        z_max_m: f64,
    },
    /// A setting is out of range.
    #[error("length plan: {0}")]
    InvalidSetting(String),
    /// A line is too short for the lengths asked.
    #[error(
        "{line}: it allows lengths up to {longest_m:.4} m, below the shortest test length {shortest_m:.4} m"
    )]
    LineTooShort {
        /// The line.
        line: LineKind,
        /// The longest length it allows (m).
        longest_m: f64,
        /// The shortest asked (m).
        shortest_m: f64,
    },
}

/// Plan the length test in `volume`.
pub fn plan_length_test(
    volume: &VerificationVolume,
    settings: &LengthPlanSettings,
) -> Result<LengthPlan, LengthPlanError> {
    if !volume_is_valid(volume) {
        return Err(LengthPlanError::InvalidVolume {
            radius_m: volume.radius,
            z_min_m: volume.z_min,
            z_max_m: volume.z_max,
        });
    }
    let s = settings;
    let bar = s.ball_bar_diameter_m.unwrap_or(0.0);
    if s.lengths_per_line < 2 || s.repetitions == 0 {
        return Err(LengthPlanError::InvalidSetting(format!(
            "{} lengths per line and {} repetitions: at least 2 and 1 are needed",
            s.lengths_per_line, s.repetitions
        )));
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(s.shortest_m)
        && positive(s.ball_radius_m)
        && (s.ball_bar_diameter_m.is_none() || positive(bar)))
    {
        return Err(LengthPlanError::InvalidSetting(
            "the shortest length, the ball radius and the ball bar's diameter must be positive lengths (m)"
                .into(),
        ));
    }
    if !(positive(s.max_face_polar_rad) && s.max_face_polar_rad <= std::f64::consts::PI) {
        return Err(LengthPlanError::InvalidSetting(format!(
            "the largest face polar angle {} rad is not within (0, π]",
            s.max_face_polar_rad
        )));
    }
    let diagonal = longest_space_diagonal_m(volume);
    let required = LONGEST_SHARE * diagonal;
    let (mut lines, mut lengths, mut notes) = (Vec::new(), Vec::new(), Vec::new());
    for line in measuring_lines(volume) {
        let longest_allowed_m = line.length_m() - 2.0 * (s.ball_radius_m + bar / 2.0);
        if longest_allowed_m < s.shortest_m {
            return Err(LengthPlanError::LineTooShort {
                line: line.kind,
                longest_m: longest_allowed_m,
                shortest_m: s.shortest_m,
            });
        }
        let n = s.lengths_per_line;
        let span = longest_allowed_m - s.shortest_m;
        let lengths_m: Vec<f64> = (0..n)
            .map(|k| {
                let l = s.shortest_m + span * k as f64 / (n - 1) as f64;
                if k == 0 {
                    l
                } else {
                    ((l * 1e3).floor() / 1e3).max(s.shortest_m)
                }
            })
            .collect();
        let longest = lengths_m[n - 1];
        let reaches_longest_share = longest >= required;
        if !reaches_longest_share {
            notes.push(format!(
                "{}: its longest test length is {:.1} mm, below {:.0} % of the longest space diagonal ({:.1} mm of {:.1} mm): the volume allows no more along it",
                line.kind,
                longest * 1e3,
                LONGEST_SHARE * 100.0,
                required * 1e3,
                diagonal * 1e3
            ));
        }
        // Lines run upwards or level: the lower face is the start's, facing −u.
        let (mid, u) = (line.midpoint_m(), line.direction());
        let lower_polar = (-u.z).clamp(-1.0, 1.0).acos();
        let bidirectional = lower_polar <= s.max_face_polar_rad;
        if !bidirectional {
            notes.push(format!(
                "{}: a block's lower face would look {:.0}° from the stylus axis (beyond {:.0}°): a step gauge probed on faces looking along the line instead, unidirectional, so probe size and reversal errors do not show on this line",
                line.kind,
                lower_polar.to_degrees(),
                s.max_face_polar_rad.to_degrees()
            ));
        }
        for (length_index, &l) in lengths_m.iter().enumerate() {
            lengths.push(PlannedLength {
                line: line.kind,
                length_index,
                gauge: if bidirectional {
                    LengthGauge::block(&mid, &u, l)
                } else {
                    LengthGauge::unidirectional(&mid, &u, l, &u)
                },
                ball_bar: s.ball_bar_diameter_m.map(|d| BallBar::centred(&mid, &u, l, d)),
            });
        }
        lines.push(LinePlan {
            line,
            longest_allowed_m,
            lengths_m,
            reaches_longest_share,
            bidirectional,
        });
    }
    Ok(LengthPlan {
        volume: *volume,
        lines,
        lengths,
        repetitions: s.repetitions,
        longest_space_diagonal_m: diagonal,
        notes,
    })
}
