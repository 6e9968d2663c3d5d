//! Statistics of every grid point × case × method over its Monte-Carlo repeats (pure).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::exec::{FitRecord, NominalLabRecord, TaskRecord};
use super::store::Manifest;
use crate::scenario::sweep::GridPoint;

/// Mean, sample standard deviation and largest value of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub std: f64,
    /// Largest value.
    pub max: f64,
}

impl Stat {
    /// The statistics of `v`; `None` when empty or not finite.
    #[must_use]
    pub fn of(v: &[f64]) -> Option<Self> {
        if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let (mean, std) = crate::run::mean_std(v);
        Some(Self {
            mean: mean?,
            // One value has no spread: 0, as documented.
            std: std.unwrap_or(0.0),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    }
}

fn mean(v: &[f64]) -> Option<f64> {
    Stat::of(v).map(|s| s.mean)
}

/// One unknown's identification error over the converged repeats (µm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamSummary {
    /// Unknown name.
    pub name: String,
    /// Mean of identified − true (µm): the bias.
    pub mean_error_um: f64,
    /// Standard deviation of the estimates (µm): the Monte-Carlo spread.
    pub std_error_um: f64,
    /// Largest |identified − true| (µm).
    pub max_abs_error_um: f64,
    /// Mean Cramér–Rao bound (µm), when identifiable: for the scenario's encoder noise in
    /// analytic mode, for the probe's scatter along the normal and the encoders' quantisation
    /// in physics mode ([`crate::identify::ReadingNoise`]).
    pub cramer_rao_um: Option<f64>,
}

/// The statistics of one grid point, case and method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointSummary {
    /// The grid point.
    pub point: GridPoint,
    /// Case name.
    pub case: String,
    /// Fit method.
    pub method: super::Method,
    /// Repeats run.
    pub repeats: usize,
    /// Share of the repeats that converged.
    pub converged_share: f64,
    /// Touches measured per repeat (mean).
    pub touches: f64,
    /// Touches the flank model left out per repeat (mean).
    pub dropped_touches: f64,
    /// Share of flanks predicted right (mean over repeats), when judged.
    pub flank_right_share: Option<f64>,
    /// Per unknown, over the converged repeats.
    pub params: Vec<ParamSummary>,
    /// Per repeat, the largest |rod length error| of l0 l1 l2 (µm).
    pub rod_error_um: Option<Stat>,
    /// Per rod of the case (l0 l1 l2, those among the unknowns), its signed error
    /// identified − true over the converged repeats (µm): the bias and its spread, which the
    /// largest |·| above hides when the errors cross zero.
    pub rod_signed_um: Vec<(String, Stat)>,
    /// Per repeat, the verification's largest tip error (µm).
    pub verification_max_um: Option<Stat>,
    /// Per repeat, the verification's RMS tip error (µm).
    pub verification_rms_um: Option<Stat>,
    /// Median condition number of the Jacobian at the estimate.
    pub condition_number: Option<f64>,
    /// Mean observability index O1 (mm).
    pub o1_mm: Option<f64>,
    /// Mean observability index O3 = σ_min (mm).
    pub o3_mm: Option<f64>,
    /// Mean observability index O4 = σ_min²/σ_max (mm).
    pub o4_mm: Option<f64>,
    /// Mean singular values (mm), largest first.
    pub singular_values_mm: Vec<f64>,
    /// The effective stylus radius the converged fits used (mm), with `[qualification]`.
    pub r_eff_mm: Option<Stat>,
    /// ISO 10360-5 P_Form through the converged fits' models (µm), with `[acceptance]`.
    pub p_form_um: Option<Stat>,
    /// ISO 10360-5 P_Size through the converged fits' models (µm), with `[acceptance]`.
    pub p_size_um: Option<Stat>,
    /// ISO 10360-2 E0 through the converged fits' models (µm), with `mpe_e_um`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e0_um: Option<Stat>,
    /// The largest ball-bar |E| through the converged fits' models (µm), with `mpe_e_um`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_bar_e_um: Option<Stat>,
    /// The lab figures through the nominal model over the repeats (the grid point's, the
    /// same for every case and method), with a lab day.
    pub nominal_lab: Option<NominalLabSummary>,
}

/// The lab figures through the nominal model (before calibration) over the repeats.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NominalLabSummary {
    /// Effective stylus radius (mm).
    pub r_eff_mm: Option<Stat>,
    /// P_Form (µm).
    pub p_form_um: Option<Stat>,
    /// P_Size (µm).
    pub p_size_um: Option<Stat>,
    /// ISO 10360-2 E0 (µm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e0_um: Option<Stat>,
    /// The largest ball-bar |E| (µm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_bar_e_um: Option<Stat>,
    /// Gauge measurements made per repeat (of `gauges_planned`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauges_measured: Option<Stat>,
    /// Gauge measurements the length test planned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauges_planned: Option<usize>,
}

impl NominalLabSummary {
    /// Over the tasks' nominal lab records; `None` when no task has one.
    fn of(tasks: &[&TaskRecord]) -> Option<Self> {
        let labs: Vec<&NominalLabRecord> = tasks.iter().filter_map(|t| t.nominal_lab.as_ref()).collect();
        if labs.is_empty() {
            return None;
        }
        let stat = |g: fn(&NominalLabRecord) -> Option<f64>| {
            Stat::of(&labs.iter().filter_map(|l| g(l)).collect::<Vec<_>>())
        };
        Some(Self {
            r_eff_mm: stat(|l| l.r_eff_mm),
            p_form_um: stat(|l| l.p_form_um),
            p_size_um: stat(|l| l.p_size_um),
            e0_um: stat(|l| l.e0_um),
            ball_bar_e_um: stat(|l| l.ball_bar_e_um),
            gauges_measured: stat(|l| l.gauges_measured.map(|g| g[0] as f64)),
            gauges_planned: labs.iter().find_map(|l| l.gauges_measured.map(|g| g[1])),
        })
    }
}

/// The slots of l0 l1 l2 among the unknowns of `f`.
fn rod_slots(f: &FitRecord) -> Vec<usize> {
    f.unknowns
        .iter()
        .enumerate()
        .filter(|(_, n)| matches!(n.as_str(), "l0" | "l1" | "l2"))
        .map(|(i, _)| i)
        .collect()
}

/// The largest |rod length error| of l0 l1 l2 in one fit (µm); `None` when no rod length is
/// an unknown.
#[must_use]
pub fn rod_max_abs_error_um(f: &FitRecord) -> Option<f64> {
    let rods = rod_slots(f);
    (!rods.is_empty()).then(|| rods.iter().map(|&i| f.error_um[i].abs()).fold(0.0, f64::max))
}

fn summarize_fits(point: GridPoint, fits: &[&FitRecord]) -> PointSummary {
    let ok: Vec<&&FitRecord> = fits.iter().filter(|f| f.converged).collect();
    let first = fits[0];
    let params = first
        .unknowns
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let e: Vec<f64> = ok.iter().map(|f| f.error_um[i]).collect();
            let s = Stat::of(&e);
            let abs: Vec<f64> = e.iter().map(|x| x.abs()).collect();
            let crlb: Vec<f64> = ok
                .iter()
                .filter_map(|f| f.crlb_um.as_ref().map(|c| c[i]))
                .collect();
            ParamSummary {
                name: name.clone(),
                mean_error_um: s.map_or(0.0, |s| s.mean),
                std_error_um: s.map_or(0.0, |s| s.std),
                max_abs_error_um: Stat::of(&abs).map_or(0.0, |s| s.max),
                cramer_rao_um: mean(&crlb),
            }
        })
        .collect();
    let rods = rod_slots(first);
    let rod_err: Vec<f64> = ok.iter().filter_map(|f| rod_max_abs_error_um(f)).collect();
    let rod_signed_um = rods
        .iter()
        .filter_map(|&i| {
            let e: Vec<f64> = ok.iter().map(|f| f.error_um[i]).collect();
            Stat::of(&e).map(|s| (first.unknowns[i].clone(), s))
        })
        .collect();
    let vmax: Vec<f64> = ok.iter().filter_map(|f| f.verification_max_um).collect();
    let vrms: Vec<f64> = ok.iter().filter_map(|f| f.verification_rms_um).collect();
    let mut cond: Vec<f64> = ok.iter().filter_map(|f| f.condition_number).collect();
    cond.sort_by(f64::total_cmp);
    let n_sv = first.singular_values_mm.len();
    let sv: Vec<f64> = (0..n_sv)
        .filter_map(|k| {
            mean(
                &ok.iter()
                    .filter_map(|f| f.singular_values_mm.get(k).copied())
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let pick = |g: fn(&FitRecord) -> Option<f64>| mean(&ok.iter().filter_map(|f| g(f)).collect::<Vec<_>>());
    let stat =
        |g: fn(&FitRecord) -> Option<f64>| Stat::of(&ok.iter().filter_map(|f| g(f)).collect::<Vec<_>>());
    let n = fits.len() as f64;
    PointSummary {
        point,
        case: first.case.clone(),
        method: first.method,
        repeats: fits.len(),
        converged_share: ok.len() as f64 / n,
        touches: fits.iter().map(|f| f.touches as f64).sum::<f64>() / n,
        dropped_touches: fits.iter().map(|f| f.dropped as f64).sum::<f64>() / n,
        flank_right_share: mean(
            &fits
                .iter()
                .filter_map(|f| f.flank_right_share)
                .collect::<Vec<_>>(),
        ),
        params,
        rod_error_um: Stat::of(&rod_err),
        rod_signed_um,
        verification_max_um: Stat::of(&vmax),
        verification_rms_um: Stat::of(&vrms),
        condition_number: (!cond.is_empty()).then(|| cond[cond.len() / 2]),
        o1_mm: pick(|f| f.o1_mm),
        o3_mm: pick(|f| f.o3_mm),
        o4_mm: pick(|f| f.o4_mm),
        singular_values_mm: sv,
        r_eff_mm: stat(|f| f.r_eff_mm),
        p_form_um: stat(|f| f.p_form_um),
        p_size_um: stat(|f| f.p_size_um),
        e0_um: stat(|f| f.e0_um),
        ball_bar_e_um: stat(|f| f.ball_bar_e_um),
        nominal_lab: None,
    }
}

/// Summaries in grid order, then case, then method; only points whose every repeat is in
/// `records`.
#[must_use]
pub fn summarize(manifest: &Manifest, records: &BTreeMap<(usize, usize), TaskRecord>) -> Vec<PointSummary> {
    let mut out = Vec::new();
    for p in &manifest.points {
        let tasks: Vec<&TaskRecord> = (0..manifest.repeats)
            .filter_map(|r| records.get(&(p.index, r)))
            .collect();
        if tasks.len() < manifest.repeats || tasks.is_empty() {
            continue;
        }
        for slot in 0..tasks[0].fits.len() {
            let fits: Vec<&FitRecord> = tasks.iter().map(|t| &t.fits[slot]).collect();
            out.push(PointSummary {
                nominal_lab: NominalLabSummary::of(&tasks),
                ..summarize_fits(*p, &fits)
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_of_a_known_sample() {
        let s = Stat::of(&[1.0, 2.0, 4.0]).unwrap();
        assert!((s.mean - 7.0 / 3.0).abs() < 1e-15);
        // Sample variance: ((4/3)² + (1/3)² + (5/3)²)/2 = 7/3.
        assert!((s.std - (7.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.max, 4.0);
        assert!(Stat::of(&[]).is_none());
        assert!(Stat::of(&[1.0, f64::NAN]).is_none());
    }

    fn fit(errors: [f64; 4], converged: bool) -> FitRecord {
        FitRecord {
            case: "c".into(),
            method: crate::scenario::sweep::Method::Paper,
            touches: 10,
            dropped: 0,
            flank_right_share: None,
            converged,
            termination: String::new(),
            unknowns: ["dq0", "l0", "l1", "l2"].map(String::from).to_vec(),
            error_um: errors.to_vec(),
            crlb_um: None,
            singular_values_mm: Vec::new(),
            condition_number: None,
            o1_mm: None,
            o3_mm: None,
            o4_mm: None,
            verification_max_um: Some(1.0),
            verification_rms_um: Some(0.5),
            r_eff_mm: None,
            p_form_um: None,
            p_size_um: None,
            e0_um: None,
            ball_bar_e_um: None,
        }
    }

    #[test]
    fn signed_rod_errors_keep_the_sign_that_the_largest_magnitude_hides() {
        // Rod l0 crosses zero over the repeats (+30, −30: mean 0, spread 42.4), l1 is a pure
        // bias (−20), l2 grows; the non-converged repeat is left out of both figures.
        let fits = [
            fit([5.0, 30.0, -20.0, 1.0], true),
            fit([5.0, -30.0, -20.0, 3.0], true),
            fit([5.0, 1e3, 1e3, 1e3], false),
        ];
        let point = GridPoint {
            index: 0,
            mode: crate::scenario::Mode::Analytic,
            plan: crate::scenario::sweep::PlanKind::Cap,
            friction: None,
            clearance: 0.0,
            probe_repeatability: 0.0,
            probe_lobing: 0.0,
            backlash: [0.0; 3],
        };
        let s = summarize_fits(point, &fits.iter().collect::<Vec<_>>());
        assert_eq!(rod_max_abs_error_um(&fits[1]), Some(30.0));
        assert_eq!(s.rod_error_um.map(|r| (r.mean, r.std)), Some((30.0, 0.0)));
        let names: Vec<&str> = s.rod_signed_um.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["l0", "l1", "l2"]);
        let l0 = s.rod_signed_um[0].1;
        assert_eq!(l0.mean, 0.0);
        assert!((l0.std - 1800f64.sqrt()).abs() < 1e-12, "{}", l0.std);
        assert_eq!(
            (s.rod_signed_um[1].1.mean, s.rod_signed_um[1].1.std),
            (-20.0, 0.0)
        );
        assert_eq!(s.rod_signed_um[2].1.mean, 2.0);
        let mut no_rods = fit([1.0, 2.0, 3.0, 4.0], true);
        no_rods.unknowns = ["dq0", "dq1", "dq2", "lp"].map(String::from).to_vec();
        assert_eq!(rod_max_abs_error_um(&no_rods), None);
    }
}
