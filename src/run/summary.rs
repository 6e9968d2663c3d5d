//! Statistics of a case over the Monte-Carlo repeats.

use serde::{Deserialize, Serialize};

use super::runner::CaseOutcome;
use crate::scenario::{Case, Scenario};

/// Mean and spread of one identified parameter over the repeats (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamSummary {
    /// Unknown name.
    pub name: String,
    /// True value (m).
    pub truth: f64,
    /// Mean estimate over the converged repeats (m); `None` when none converged.
    pub mean: Option<f64>,
    /// Sample standard deviation of the estimates (m); `None` with fewer than two.
    pub std: Option<f64>,
    /// Mean of the reported standard uncertainties (m); `None` when none was reported.
    pub mean_reported_std: Option<f64>,
}

/// Statistics of a case over the Monte-Carlo repeats (converged repeats only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    /// Repeats run.
    pub repeats: usize,
    /// Repeats that converged.
    pub converged: usize,
    /// Per unknown.
    pub params: Vec<ParamSummary>,
    /// Repeats whose verification was complete (every reachable point evaluated): the
    /// verification figures below are over these; the others are counted, not averaged in.
    pub verified: usize,
    /// Median over the verified repeats of the verification maximum error (m); `None` when
    /// no repeat was verified.
    pub verification_max_median: Option<f64>,
    /// Largest verification maximum error over the verified repeats (m).
    pub verification_max_max: Option<f64>,
    /// Mean over the verified repeats of the verification RMS error (m).
    pub verification_rms_mean: Option<f64>,
}

/// Mean (none of no values) and sample standard deviation (none of fewer than two).
pub(crate) fn mean_std(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = (v.len() > 1).then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (Some(mean), std)
}

pub(super) fn summarize(scenario: &Scenario, case: &Case, runs: &[&CaseOutcome]) -> CaseSummary {
    let ok: Vec<&&CaseOutcome> = runs.iter().filter(|o| o.identification.converged()).collect();
    let truth = scenario.true_model();
    let params = case
        .unknowns
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let est: Vec<f64> = ok.iter().map(|o| o.identification.estimate[i]).collect();
            let rep: Vec<f64> = ok
                .iter()
                .filter_map(|o| {
                    o.identification
                        .statistics
                        .as_ref()?
                        .std_uncertainty
                        .as_ref()
                        .map(|s| s[i])
                })
                .collect();
            let (mean, std) = mean_std(&est);
            ParamSummary {
                name: u.to_string(),
                truth: truth.get(*u),
                mean,
                std,
                mean_reported_std: mean_std(&rep).0,
            }
        })
        .collect();
    // Only complete verifications: a maximum over the points where the model happened to work
    // would understate the error.
    let verified: Vec<(f64, f64)> = ok
        .iter()
        .filter_map(|o| o.verification.as_ref())
        .filter(|v| v.complete())
        .filter_map(|v| Some((v.max_error?, v.rms_error?)))
        .collect();
    let mut vmax: Vec<f64> = verified.iter().map(|v| v.0).collect();
    vmax.sort_by(f64::total_cmp);
    let vrms: Vec<f64> = verified.iter().map(|v| v.1).collect();
    CaseSummary {
        repeats: runs.len(),
        converged: ok.len(),
        params,
        verified: verified.len(),
        verification_max_median: median_of_sorted(&vmax),
        verification_max_max: vmax.last().copied(),
        verification_rms_mean: mean_std(&vrms).0,
    }
}

/// The median of sorted values (the mean of the middle two for an even count); `None` for none.
fn median_of_sorted(v: &[f64]) -> Option<f64> {
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_an_even_count_is_the_mean_of_the_middle_two() {
        assert_eq!(super::median_of_sorted(&[]), None);
        assert_eq!(super::median_of_sorted(&[1.0, 2.0, 7.0]), Some(2.0));
        assert_eq!(super::median_of_sorted(&[1.0, 2.0, 4.0, 7.0]), Some(3.0));
    }
}
