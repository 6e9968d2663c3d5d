//! The lab day's part of a sweep's final files (I/O edge): what the lab day was (the
//! manifest's `lab_day`), and its columns in `sweep.csv`, `summary.json` and `summary.md`:
//! per fit the effective stylus radius it used and the ISO 10360-5 figures through its model,
//! per grid point the nominal model's. A sweep without `[qualification]` and `[acceptance]`
//! has none of them (its files are as before).

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::exec::{FitRecord, NominalLabRecord, TaskRecord};
use super::output::stat_json;
use super::summary::{NominalLabSummary, PointSummary, Stat};
use crate::scenario::Scenario;

/// The lab day around every fit of a sweep, as the manifest records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabDayRecord {
    /// The reference sphere the stylus is qualified on (artifact number, from 1), with
    /// `[qualification]`.
    pub qualification_sphere: Option<usize>,
    /// Its certified diameter (mm).
    pub reference_diameter_mm: Option<f64>,
    /// Requalify-and-identify-again rounds after the first identification.
    pub requalify: usize,
    /// The ISO 10360-5 test sphere (artifact number, from 1), with `[acceptance]`.
    pub probing_sphere: Option<usize>,
    /// MPE of P_Form (µm), when given.
    pub mpe_p_form_um: Option<f64>,
    /// MPE of P_Size (µm), when given.
    pub mpe_p_size_um: Option<f64>,
    /// With the ISO 10360-2 length test: MPE_E = A + L/K as `[A_um, K]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mpe_e_um: Option<[f64; 2]>,
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

impl LabDayRecord {
    /// The lab day of `s`; `None` without `[qualification]` and `[acceptance]`.
    #[must_use]
    pub fn of(s: &Scenario) -> Option<Self> {
        if s.qualification.is_none() && s.acceptance.is_none() {
            return None;
        }
        let q = s.qualification.as_ref();
        let a = s.acceptance.as_ref();
        Some(Self {
            qualification_sphere: q.map(|q| q.artifact + 1),
            reference_diameter_mm: q.map(|q| q.reference.diameter_m * 1e3),
            requalify: q.map_or(0, |q| q.requalify),
            probing_sphere: a.map(|a| a.probing_sphere + 1),
            mpe_p_form_um: a.and_then(|a| a.mpe_p_form).map(|m| m * 1e6),
            mpe_p_size_um: a.and_then(|a| a.mpe_p_size).map(|m| m * 1e6),
            mpe_e_um: a.and_then(|a| a.mpe_e).map(|m| [m.a_um, m.k]),
        })
    }

    fn qualified(&self) -> bool {
        self.qualification_sphere.is_some()
    }

    fn probing(&self) -> bool {
        self.probing_sphere.is_some()
    }

    fn lengths(&self) -> bool {
        self.mpe_e_um.is_some()
    }

    /// One line for a summary: what the lab day did around every fit.
    #[must_use]
    pub fn line(&self) -> String {
        let mut parts = Vec::new();
        match (self.qualification_sphere, self.reference_diameter_mm) {
            (Some(k), Some(d)) => parts.push(format!(
                "every fit used the stylus qualified on sphere {k} (Ø {d} mm, the ISO 10360-5 \
                 pattern, measured once per repeat with the point's own source) through the \
                 nominal model, then requalified through that fit's calibrated model and \
                 identified again {} time(s); r_eff is the radius the last identification used",
                self.requalify
            )),
            _ => parts.push("the stylus was not qualified (the nominal ball)".into()),
        }
        if let Some(k) = self.probing_sphere {
            parts.push(format!(
                "the ISO 10360-5 probing test on sphere {k} through each converged fit's model \
                 (the probe qualified through it) and through the nominal model (before)"
            ));
        }
        if let Some([a, k]) = self.mpe_e_um {
            parts.push(format!(
                "the ISO 10360-2 length test (adapted to this machine: gauges probed \
                 bidirectionally where the stylus allows, ball bars centre to centre), measured \
                 once per repeat with the point's own source and evaluated through the same \
                 models; E0 is the largest |E| of the gauges (MPE_E = {a} µm + L/{k})"
            ));
        }
        if self.probing_sphere.is_some() || self.lengths() || self.qualification_sphere.is_some() {
            parts.push(
                "a backlash-aware fit whose widths are identifiable reads these readings (its \
                 requalification's too) compensated by its flank model and widths, as a \
                 controller with backlash compensation would; the paper's fit, a rank-deficient \
                 aware fit and the nominal model read them as the machine gives them"
                    .into(),
            );
        }
        format!("Lab day: {}.", parts.join("; "))
    }
}

/// The lab figures, `(key, heading, digits)`: the `sweep.csv` / `summary.json` key, the
/// heading in `summary.md` and its digits there; a figure's values are at its index in
/// [`fit_of`], [`nominal_of`], [`stat_of`] and [`nominal_stat_of`].
const COLUMNS: [(&str, &str, usize); 5] = [
    ("r_eff_mm", "r_eff mm", 5),
    ("p_form_um", "P_Form µm", 2),
    ("p_size_um", "P_Size µm", 2),
    ("e0_um", "E0 µm", 2),
    ("ball_bar_e_um", "ball bar µm", 2),
];

fn fit_of(f: &FitRecord) -> [Option<f64>; 5] {
    [f.r_eff_mm, f.p_form_um, f.p_size_um, f.e0_um, f.ball_bar_e_um]
}

fn nominal_of(n: Option<&NominalLabRecord>) -> [Option<f64>; 5] {
    n.map_or([None; 5], |n| {
        [n.r_eff_mm, n.p_form_um, n.p_size_um, n.e0_um, n.ball_bar_e_um]
    })
}

fn stat_of(s: &PointSummary) -> [Option<Stat>; 5] {
    [s.r_eff_mm, s.p_form_um, s.p_size_um, s.e0_um, s.ball_bar_e_um]
}

fn nominal_stat_of(n: Option<&NominalLabSummary>) -> [Option<Stat>; 5] {
    n.map_or([None; 5], |n| {
        [n.r_eff_mm, n.p_form_um, n.p_size_um, n.e0_um, n.ball_bar_e_um]
    })
}

/// The lab day's figures (indices in [`COLUMNS`]): r_eff with a qualification, P_Form and
/// P_Size with a probing test, E0 and the ball bars with a length test.
fn columns(lab: Option<&LabDayRecord>) -> Vec<usize> {
    let Some(lab) = lab else {
        return Vec::new();
    };
    (0..COLUMNS.len())
        .filter(|&i| match i {
            0 => lab.qualified(),
            1 | 2 => lab.probing(),
            _ => lab.lengths(),
        })
        .collect()
}

/// The lab day's columns of `sweep.csv`: the fit's figures, then the nominal model's.
#[must_use]
pub fn csv_head(lab: Option<&LabDayRecord>) -> Vec<String> {
    let cols = columns(lab);
    let fit = cols.iter().map(|&i| COLUMNS[i].0.to_string());
    fit.chain(cols.iter().map(|&i| format!("nominal_{}", COLUMNS[i].0)))
        .collect()
}

/// The lab day's cells of the row of fit `f` of task `r` (as [`csv_head`]).
#[must_use]
pub fn csv_cells(lab: Option<&LabDayRecord>, r: &TaskRecord, f: &FitRecord) -> Vec<String> {
    let (fit, nominal) = (fit_of(f), nominal_of(r.nominal_lab.as_ref()));
    let cols = columns(lab);
    let cells = cols.iter().map(|&i| opt(fit[i]));
    cells.chain(cols.iter().map(|&i| opt(nominal[i]))).collect()
}

/// The lab day's figures of summary `s` for `summary.json` (`None` without a lab day).
#[must_use]
pub fn summary_json(lab: Option<&LabDayRecord>, s: &PointSummary) -> Option<Value> {
    lab?;
    let (fit, nominal) = (stat_of(s), nominal_stat_of(s.nominal_lab.as_ref()));
    let keyed = |v: [Option<Stat>; COLUMNS.len()]| -> serde_json::Map<String, Value> {
        columns(lab)
            .iter()
            .map(|&i| (COLUMNS[i].0.to_string(), stat_json(v[i])))
            .collect()
    };
    let mut v = keyed(fit);
    let mut n = keyed(nominal);
    if let Some(g) = s
        .nominal_lab
        .as_ref()
        .filter(|_| lab.is_some_and(LabDayRecord::lengths))
    {
        n.insert("gauges_measured".into(), stat_json(g.gauges_measured));
        n.insert("gauges_planned".into(), serde_json::json!(g.gauges_planned));
    }
    v.insert("nominal_model".into(), Value::Object(n));
    Some(Value::Object(v))
}

fn pm(s: Option<Stat>, digits: usize) -> String {
    s.map_or_else(
        || "—".into(),
        |s| format!("{:.*} ± {:.*}", digits, s.mean, digits, s.std),
    )
}

/// The lab day's column heads of the summary table.
#[must_use]
pub fn md_head(lab: Option<&LabDayRecord>) -> Vec<&'static str> {
    columns(lab).iter().map(|&i| COLUMNS[i].1).collect()
}

/// The lab day's cells of summary `s` in the summary table (as [`md_head`]).
#[must_use]
pub fn md_cells(lab: Option<&LabDayRecord>, s: &PointSummary) -> Vec<String> {
    let st = stat_of(s);
    columns(lab).iter().map(|&i| pm(st[i], COLUMNS[i].2)).collect()
}

/// A summary table's grid columns: their head, and a summary's cells.
pub type GridColumns<'a> = (&'a [&'a str], &'a dyn Fn(&PointSummary) -> Vec<String>);

/// The table of the nominal model's lab figures, one row per grid point (`grid` gives the
/// grid columns' head and a point's cells); nothing without a lab day.
pub fn nominal_table(
    t: &mut String,
    lab: Option<&LabDayRecord>,
    summaries: &[PointSummary],
    grid: GridColumns<'_>,
) {
    let Some(lab) = lab else {
        return;
    };
    let _ = writeln!(t, "\n{}\n", lab.line());
    let _ = writeln!(
        t,
        "Through the nominal model (before calibration), mean ± standard deviation over the \
         repeats:\n"
    );
    let mut head: Vec<&str> = grid.0.to_vec();
    head.extend(md_head(Some(lab)));
    if lab.lengths() {
        head.push("gauges measured");
    }
    let _ = writeln!(t, "| {} |", head.join(" | "));
    let _ = writeln!(t, "|{}", "---|".repeat(head.len()));
    let mut seen = Vec::new();
    for s in summaries {
        if seen.contains(&s.point.index) {
            continue;
        }
        seen.push(s.point.index);
        let n = nominal_stat_of(s.nominal_lab.as_ref());
        let mut row = (grid.1)(s);
        row.extend(columns(Some(lab)).iter().map(|&i| pm(n[i], COLUMNS[i].2)));
        if lab.lengths() {
            let g = s.nominal_lab.as_ref();
            row.push(
                match (
                    g.and_then(|g| g.gauges_measured),
                    g.and_then(|g| g.gauges_planned),
                ) {
                    (Some(m), Some(p)) => format!("{:.1} of {p}", m.mean),
                    _ => "—".into(),
                },
            );
        }
        let _ = writeln!(t, "| {} |", row.join(" | "));
    }
}
