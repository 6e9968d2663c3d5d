//! The length measurement errors E against MPE_E, and the test's figures.

use thiserror::Error;

use super::lines::LineKind;

/// A maximum permissible error `MPE_E = min(A + L/K, B)`: A in µm, L in mm, K unit-free
/// (so L/K is in µm), B an optional cap in µm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mpe {
    /// Constant part A (µm).
    pub a_um: f64,
    /// K: the length-dependent part is L/K µm with L in mm (unit-free).
    pub k: f64,
    /// Cap B (µm), if the specification has one.
    pub b_um: Option<f64>,
}

impl Mpe {
    /// `A + L/K` (µm, L in mm) without a cap.
    #[must_use]
    pub const fn new(a_um: f64, k: f64) -> Self {
        Self { a_um, k, b_um: None }
    }

    /// The MPE at the calibrated length `length_m` (m), in m.
    #[must_use]
    pub fn value_m(&self, length_m: f64) -> f64 {
        let um = self.a_um + length_m * 1e3 / self.k;
        self.b_um.map_or(um, |b| um.min(b)) * 1e-6
    }

    /// Whether the error `error_m` (m) at `length_m` (m) conforms: |E| ≤ MPE_E (the boundary
    /// conforms; no measurement-uncertainty guard band is applied).
    #[must_use]
    pub fn conforms(&self, error_m: f64, length_m: f64) -> bool {
        error_m.abs() <= self.value_m(length_m)
    }

    fn is_valid(&self) -> bool {
        self.a_um.is_finite()
            && self.a_um >= 0.0
            && self.k.is_finite()
            && self.k > 0.0
            && self.b_um.is_none_or(|b| b.is_finite() && b > 0.0)
    }
}

/// One measured length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthRecord {
    /// The measuring line.
    pub line: LineKind,
    /// Index of the test length on that line (0 = shortest).
    pub length_index: usize,
    /// Repetition (0-based).
    pub repetition: usize,
    /// Calibrated length (m).
    pub calibrated_length_m: f64,
    /// Measured length (m).
    pub measured_length_m: f64,
}

/// One measured length judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthResult {
    /// The record.
    pub record: LengthRecord,
    /// E = L_meas − L_calibrated (m).
    pub error_m: f64,
    /// MPE_E at the calibrated length (m).
    pub mpe_m: f64,
    /// |E| ≤ MPE_E.
    pub conforms: bool,
}

/// The figures of a length test.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthTestReport {
    /// Every record judged, in the input's order.
    pub results: Vec<LengthResult>,
    /// E0: the largest |E| over all records (m).
    pub e0_max_m: f64,
    /// The largest |E| over the records at the longest test length of their line (m).
    pub e0_longest_m: f64,
    /// Index in `results` of the largest |E| (the first of equals).
    pub worst: usize,
    /// Index in `results` of the largest |E|/MPE_E (the closest to failing, or the worst fail).
    pub worst_relative: usize,
    /// Whether every record conforms.
    pub conforms: bool,
}

impl LengthTestReport {
    /// The worst case in words: line, length, repetition and E.
    #[must_use]
    pub fn worst_case_text(&self) -> String {
        let r = &self.results[self.worst];
        format!(
            "{}, length {} ({:.3} mm), repetition {}: E = {:+.3} µm (MPE {:.3} µm)",
            r.record.line,
            r.record.length_index + 1,
            r.record.calibrated_length_m * 1e3,
            r.record.repetition + 1,
            r.error_m * 1e6,
            r.mpe_m * 1e6
        )
    }
}

/// Why a length test could not be judged.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum VerdictError {
    /// No record.
    #[error("no length to judge")]
    Empty,
    /// A record's lengths are not finite (or the calibrated length not positive).
    #[error(
        "record {index}: calibrated {calibrated_m} m and measured {measured_m} m must be finite, the calibrated positive"
    )]
    InvalidRecord {
        /// Index of the record.
        index: usize,
        /// Calibrated length (m).
        calibrated_m: f64,
        /// Measured length (m).
        measured_m: f64,
    },
    /// The MPE is not A ≥ 0, K > 0 (and B > 0), finite.
    #[error("the MPE A = {a_um} µm, K = {k} is not valid: A ≥ 0, K > 0 and B > 0, all finite, are expected")]
    InvalidMpe {
        /// A (µm).
        a_um: f64,
        /// K.
        k: f64,
    },
}

/// Judge `records` against `mpe`.
pub fn judge_lengths(records: &[LengthRecord], mpe: &Mpe) -> Result<LengthTestReport, VerdictError> {
    if !mpe.is_valid() {
        return Err(VerdictError::InvalidMpe {
            a_um: mpe.a_um,
            k: mpe.k,
        });
    }
    if records.is_empty() {
        return Err(VerdictError::Empty);
    }
    let mut results = Vec::with_capacity(records.len());
    for (index, r) in records.iter().enumerate() {
        let (cal, meas) = (r.calibrated_length_m, r.measured_length_m);
        if !(cal.is_finite() && cal > 0.0 && meas.is_finite()) {
            return Err(VerdictError::InvalidRecord {
                index,
                calibrated_m: cal,
                measured_m: meas,
            });
        }
        let error_m = meas - cal;
        results.push(LengthResult {
            record: *r,
            error_m,
            mpe_m: mpe.value_m(cal),
            conforms: mpe.conforms(error_m, cal),
        });
    }
    let argmax = |key: &dyn Fn(&LengthResult) -> f64| {
        (0..results.len()).fold(0, |best, i| {
            if key(&results[i]) > key(&results[best]) {
                i
            } else {
                best
            }
        })
    };
    let worst = argmax(&|r| r.error_m.abs());
    let worst_relative = argmax(&|r| r.error_m.abs() / r.mpe_m);
    let longest_index = |line: LineKind| {
        results
            .iter()
            .filter(|r| r.record.line == line)
            .map(|r| r.record.length_index)
            .max()
    };
    let e0_longest_m = results
        .iter()
        .filter(|r| longest_index(r.record.line) == Some(r.record.length_index))
        .map(|r| r.error_m.abs())
        .fold(0.0, f64::max);
    Ok(LengthTestReport {
        e0_max_m: results[worst].error_m.abs(),
        e0_longest_m,
        worst,
        worst_relative,
        conforms: results.iter().all(|r| r.conforms),
        results,
    })
}
