//! The final files of a sweep, regenerated from all records (I/O edge): `sweep.csv` (one row
//! per grid point × repeat × case × method), `summary.json`, `summary.md`, the plots, and
//! `timing.json` (the only file with wall times, which differ between runs).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::SweepError;
use super::exec::TaskRecord;
use super::lab_output;
use super::plot::write_plots;
use super::store::Manifest;
use super::summary::{PointSummary, Stat, rod_max_abs_error_um, summarize};
use crate::scenario::sweep::GridPoint;

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

fn um(x: f64) -> f64 {
    // µm with the float noise of the m → µm scaling removed (1e-9 µm).
    (x * 1e6 * 1e9).round() / 1e9
}

/// The grid values of a point in file units.
#[must_use]
pub fn point_json(p: &GridPoint) -> Value {
    json!({
        "index": p.index,
        "key": p.key(),
        "mode": p.mode.name(),
        "plan": p.plan.name(),
        "friction_n": p.friction,
        "clearance_um": um(p.clearance),
        "probe_repeatability_um": um(p.probe_repeatability),
        "probe_lobing_um": um(p.probe_lobing),
        "backlash_um": p.backlash.map(um),
    })
}

pub(super) fn stat_json(s: Option<Stat>) -> Value {
    s.map_or(
        Value::Null,
        |s| json!({"mean": s.mean, "std": s.std, "max": s.max}),
    )
}

/// Unknown names in order of first appearance.
fn unknown_names(records: &BTreeMap<(usize, usize), TaskRecord>) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in records.values() {
        for f in &r.fits {
            for u in &f.unknowns {
                if !names.contains(u) {
                    names.push(u.clone());
                }
            }
        }
    }
    names
}

fn write(path: &Path, bytes: &[u8]) -> Result<PathBuf, SweepError> {
    crate::loader::write_atomic(path, bytes).map_err(|e| SweepError::io(path, e))?;
    Ok(path.to_path_buf())
}

fn sweep_csv(
    manifest: &Manifest,
    records: &BTreeMap<(usize, usize), TaskRecord>,
) -> Result<Vec<u8>, SweepError> {
    let names = unknown_names(records);
    let mut head: Vec<String> = [
        "point",
        "repeat",
        "mode",
        "plan",
        "friction_n",
        "clearance_um",
        "probe_repeatability_um",
        "probe_lobing_um",
        "backlash0_um",
        "backlash1_um",
        "backlash2_um",
        "case",
        "method",
        "touches",
        "dropped_touches",
        "flank_right_share",
        "converged",
        "termination",
        "condition_number",
        "o1_mm",
        "o3_mm",
        "o4_mm",
        "verification_max_um",
        "verification_rms_um",
        "rod_max_abs_error_um",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    let lab = manifest.lab_day.as_ref();
    head.extend(lab_output::csv_head(lab));
    head.extend(names.iter().map(|n| format!("error_{n}_um")));
    head.extend(names.iter().map(|n| format!("cramer_rao_{n}_um")));
    let mut out = format!("# {}\n", manifest.provenance.line()).into_bytes();
    {
        let mut w = csv::Writer::from_writer(&mut out);
        let e = |e: csv::Error| SweepError::Mismatch(format!("sweep.csv: {e}"));
        w.write_record(&head).map_err(e)?;
        for r in records.values() {
            let p = &manifest.points[r.point];
            for f in &r.fits {
                let mut row = vec![
                    p.index.to_string(),
                    r.repeat.to_string(),
                    p.mode.name().to_string(),
                    p.plan.name().to_string(),
                    opt(p.friction),
                    format!("{}", um(p.clearance)),
                    format!("{}", um(p.probe_repeatability)),
                    format!("{}", um(p.probe_lobing)),
                    format!("{}", um(p.backlash[0])),
                    format!("{}", um(p.backlash[1])),
                    format!("{}", um(p.backlash[2])),
                    f.case.clone(),
                    f.method.name().to_string(),
                    f.touches.to_string(),
                    f.dropped.to_string(),
                    opt(f.flank_right_share),
                    f.converged.to_string(),
                    f.termination.clone(),
                    opt(f.condition_number),
                    opt(f.o1_mm),
                    opt(f.o3_mm),
                    opt(f.o4_mm),
                    opt(f.verification_max_um),
                    opt(f.verification_rms_um),
                    opt(rod_max_abs_error_um(f)),
                ];
                row.extend(lab_output::csv_cells(lab, r, f));
                let at = |n: &String| f.unknowns.iter().position(|u| u == n);
                row.extend(names.iter().map(|n| opt(at(n).map(|i| f.error_um[i]))));
                row.extend(
                    names
                        .iter()
                        .map(|n| opt(at(n).and_then(|i| f.crlb_um.as_ref().map(|c| c[i])))),
                );
                w.write_record(&row).map_err(e)?;
            }
        }
        w.flush()
            .map_err(|e| SweepError::Mismatch(format!("sweep.csv: {e}")))?;
    }
    Ok(out)
}

/// What the Cramér–Rao bounds of the sweep's modes are computed for, and what the
/// Monte-Carlo spread beside them samples.
fn cramer_rao_noise(manifest: &Manifest) -> String {
    use crate::scenario::Mode;
    let has = |m: Mode| manifest.points.iter().any(|p| p.mode == m);
    let mut parts = Vec::new();
    if has(Mode::Analytic) {
        parts.push(
            "analytic points: the [noise] q_sigma_um Gaussian noise on every carriage reading, \
             which each repeat redraws",
        );
    }
    if has(Mode::Physics) {
        parts.push(
            "physics points: the probe's trigger scatter along the contact normal (the point's \
             probe_repeatability_um) and the encoders' quantisation (uniform over one count); \
             [noise] does not act there. The repeats redraw only the trigger scatter on one \
             deterministic run of the machine, so their spread leaves out the quantisation \
             (the scatter moves a latch by a fraction of a count) and every systematic effect \
             (backlash, clearance, lobing), which the bias shows",
        );
    }
    parts.join("; ")
}

/// Why a summary has no error figures: none of its repeats converged. The solvers' reasons,
/// each with its count (e.g. `too_few_touches (20 of 20)` when the flank model dropped every
/// touch); `None` when some repeat converged.
fn no_fit(s: &PointSummary, records: &BTreeMap<(usize, usize), TaskRecord>) -> Option<String> {
    if s.converged_share > 0.0 {
        return None;
    }
    let mut why: BTreeMap<&str, usize> = BTreeMap::new();
    for r in records.values().filter(|r| r.point == s.point.index) {
        for f in r.fits.iter().filter(|f| f.case == s.case && f.method == s.method) {
            let reason = if f.termination.is_empty() {
                "unknown"
            } else {
                &f.termination
            };
            *why.entry(reason).or_default() += 1;
        }
    }
    let parts: Vec<String> = why
        .iter()
        .map(|(w, n)| format!("{w} ({n} of {})", s.repeats))
        .collect();
    Some(parts.join(", "))
}

fn summary_json(
    manifest: &Manifest,
    summaries: &[PointSummary],
    records: &BTreeMap<(usize, usize), TaskRecord>,
) -> Value {
    let points: Vec<Value> = summaries
        .iter()
        .map(|s| {
            let why = no_fit(s, records);
            // Over no converged repeat there is no error to give: null, and `no_fit` says why.
            let fig = |x: f64| if why.is_some() { Value::Null } else { json!(x) };
            let params: serde_json::Map<String, Value> = s
                .params
                .iter()
                .map(|p| {
                    (
                        p.name.clone(),
                        json!({
                            "mean_error_um": fig(p.mean_error_um),
                            "std_error_um": fig(p.std_error_um),
                            "max_abs_error_um": fig(p.max_abs_error_um),
                            "cramer_rao_um": p.cramer_rao_um,
                        }),
                    )
                })
                .collect();
            let mut v = json!({
                "point": point_json(&s.point),
                "case": s.case,
                "method": s.method,
                "repeats": s.repeats,
                "converged_share": s.converged_share,
                "touches": s.touches,
                "dropped_touches": s.dropped_touches,
                "flank_right_share": s.flank_right_share,
                "params": params,
                "rod_error_um": stat_json(s.rod_error_um),
                "rod_signed_error_um": s
                    .rod_signed_um
                    .iter()
                    .map(|(n, st)| (n.clone(), json!({"mean": fig(st.mean), "std": fig(st.std)})))
                    .collect::<serde_json::Map<String, Value>>(),
                "verification_max_um": stat_json(s.verification_max_um),
                "verification_rms_um": stat_json(s.verification_rms_um),
                "condition_number": s.condition_number,
                "o1_mm": s.o1_mm,
                "o3_mm": s.o3_mm,
                "o4_mm": s.o4_mm,
                "singular_values_mm": s.singular_values_mm,
            });
            if let (Some(l), Some(m)) = (
                lab_output::summary_json(manifest.lab_day.as_ref(), s),
                v.as_object_mut(),
            ) {
                m.insert("lab".into(), l);
            }
            if let (Some(w), Some(m)) = (why, v.as_object_mut()) {
                m.insert("no_fit".into(), json!(format!("no repeat converged: {w}")));
            }
            v
        })
        .collect();
    let mut out = json!({
        "provenance": manifest.provenance,
        "scenario": manifest.scenario,
        "quick": manifest.quick,
        "repeats": manifest.repeats,
        "cases": manifest.cases,
        "methods": manifest.methods,
        "wall_times": "timing.json",
        "cramer_rao_noise": cramer_rao_noise(manifest),
        "load_model": manifest.load_model,
        "points": points,
    });
    if let (Some(l), Some(m)) = (&manifest.lab_day, out.as_object_mut()) {
        m.insert("lab_day".into(), json!(l));
    }
    out
}

/// Which grid values vary (a column each in the table).
struct Varying {
    mode: bool,
    plan: bool,
    friction: bool,
    clearance: bool,
    repeatability: bool,
    lobing: bool,
}

impl Varying {
    fn of(points: &[GridPoint]) -> Self {
        let differs = |f: &dyn Fn(&GridPoint) -> String| points.iter().any(|p| f(p) != f(&points[0]));
        Self {
            mode: differs(&|p| p.mode.name().into()),
            plan: differs(&|p| p.plan.name().into()),
            friction: differs(&|p| format!("{:?}", p.friction)),
            clearance: differs(&|p| format!("{}", p.clearance)),
            repeatability: differs(&|p| format!("{}", p.probe_repeatability)),
            lobing: differs(&|p| format!("{}", p.probe_lobing)),
        }
    }
}

fn pm(s: Option<Stat>) -> String {
    s.map_or_else(|| "—".into(), |s| format!("{:.2} ± {:.2}", s.mean, s.std))
}

/// The header of the grid values that vary (`v`): the tables' first columns.
fn grid_head(v: &Varying) -> Vec<&'static str> {
    let mut head = vec!["backlash µm"];
    let cols: [(bool, &'static str); 6] = [
        (v.mode, "mode"),
        (v.plan, "plan"),
        (v.friction, "friction N"),
        (v.clearance, "clearance µm"),
        (v.repeatability, "probe σ µm"),
        (v.lobing, "lobing µm"),
    ];
    head.extend(cols.iter().filter(|c| c.0).map(|c| c.1));
    head
}

/// The grid values of `p` that vary (`v`), as the table's first cells.
fn grid_cells(p: &GridPoint, v: &Varying) -> Vec<String> {
    let b = p.backlash.map(um);
    let mut row = vec![if b[0] == b[1] && b[1] == b[2] {
        format!("{}", b[0])
    } else {
        format!("{}/{}/{}", b[0], b[1], b[2])
    }];
    if v.mode {
        row.push(p.mode.name().into());
    }
    if v.plan {
        row.push(p.plan.name().into());
    }
    if v.friction {
        row.push(opt(p.friction));
    }
    if v.clearance {
        row.push(format!("{}", um(p.clearance)));
    }
    if v.repeatability {
        row.push(format!("{}", um(p.probe_repeatability)));
    }
    if v.lobing {
        row.push(format!("{}", um(p.probe_lobing)));
    }
    row
}

/// The second table: every machine parameter's signed error (identified − true, mean ± std
/// over the converged repeats) beside the verification's largest and RMS error; the grid
/// columns as in the first table (`v`).
fn signed_table(
    t: &mut String,
    summaries: &[PointSummary],
    records: &BTreeMap<(usize, usize), TaskRecord>,
    v: &Varying,
) {
    if summaries.is_empty() {
        return;
    }
    let mut names: Vec<&str> = Vec::new();
    for s in summaries {
        for q in &s.params {
            if !q.name.starts_with("sphere") && !names.contains(&q.name.as_str()) {
                names.push(&q.name);
            }
        }
    }
    let _ = writeln!(
        t,
        "\nSigned errors, identified − true (µm), mean ± standard deviation over the converged \
         repeats, beside the verification's largest and RMS tip error (sphere centres: \
         `summary.json`, per repeat: `sweep.csv`):\n"
    );
    let mut head: Vec<String> = grid_head(v).iter().map(|h| (*h).to_string()).collect();
    head.extend(["case".into(), "flank model".into()]);
    head.extend(names.iter().map(|n| format!("{n} µm")));
    head.extend(["verification max µm".into(), "verification RMS µm".into()]);
    let _ = writeln!(t, "| {} |", head.join(" | "));
    let _ = writeln!(t, "|{}", "---|".repeat(head.len()));
    for s in summaries {
        let mut row = grid_cells(&s.point, v);
        row.extend([s.case.clone(), s.method.name().to_string()]);
        if let Some(w) = no_fit(s, records) {
            // No figure over no fit: one cell says why, the others are empty.
            row.push(format!("no fit: {w}"));
            row.extend((1..names.len() + 2).map(|_| "—".to_string()));
            let _ = writeln!(t, "| {} |", row.join(" | "));
            continue;
        }
        row.extend(names.iter().map(|n| {
            s.params.iter().find(|q| q.name == *n).map_or_else(
                || "—".into(),
                |q| format!("{:+.2} ± {:.2}", q.mean_error_um, q.std_error_um),
            )
        }));
        row.extend([pm(s.verification_max_um), pm(s.verification_rms_um)]);
        let _ = writeln!(t, "| {} |", row.join(" | "));
    }
}

fn summary_md(
    manifest: &Manifest,
    summaries: &[PointSummary],
    records: &BTreeMap<(usize, usize), TaskRecord>,
) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Sweep `{}`{}\n",
        manifest.scenario,
        if manifest.quick { " (--quick)" } else { "" }
    );
    let _ = writeln!(
        t,
        "{} repeats per grid point; errors are identified − true over the converged repeats, \
         mean ± standard deviation. Rod error: per repeat the largest |error| of l0 l1 l2. \
         b error: the largest |mean error| of b0 b1 b2 (aware fits). Verification: largest tip \
         error over the verification volume of the identified geometry (l, Δq, l_p) against the \
         true one, from backlash-free readings. Condition: median over the repeats; \
         rank-deficient: some combination of the unknowns (e.g. b_i with Δq_i when carriage i \
         never changes flank) is not determined. Flanks right: share of the flanks (touch × axis) \
         the model predicted as the source's truth. Dropped: touches per repeat left out as \
         uncertain.\n",
        manifest.repeats
    );
    if let Some(l) = &manifest.load_model {
        let _ = writeln!(t, "{}\n", l.line());
    }
    let v = Varying::of(&manifest.points);
    let mut head = grid_head(&v);
    head.extend([
        "case",
        "flank model",
        "rod error µm",
        "b error µm",
        "verification max µm",
        "condition",
        "O1 mm",
        "flanks right",
        "dropped",
        "converged",
    ]);
    let lab = manifest.lab_day.as_ref();
    head.extend(lab_output::md_head(lab));
    let _ = writeln!(t, "| {} |", head.join(" | "));
    let _ = writeln!(t, "|{}", "---|".repeat(head.len()));
    for s in summaries {
        let mut row = grid_cells(&s.point, &v);
        let why = no_fit(s, records);
        let b_err = s
            .params
            .iter()
            .filter(|q| q.name.starts_with('b'))
            .map(|q| q.mean_error_um.abs())
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
            .filter(|_| why.is_none());
        row.extend([
            s.case.clone(),
            s.method.name().to_string(),
            pm(s.rod_error_um),
            b_err.map_or_else(|| "—".into(), |x| format!("{x:.2}")),
            pm(s.verification_max_um),
            // "rank-deficient" only where a fit ran.
            match (&why, s.condition_number) {
                (Some(w), _) => format!("no fit: {w}"),
                (None, Some(c)) => format!("{c:.0}"),
                (None, None) => "rank-deficient".into(),
            },
            s.o1_mm.map_or_else(|| "—".into(), |o| format!("{o:.3e}")),
            s.flank_right_share
                .map_or_else(|| "—".into(), |f| format!("{:.1} %", 100.0 * f)),
            format!("{:.1}", s.dropped_touches),
            format!("{:.0} %", 100.0 * s.converged_share),
        ]);
        row.extend(lab_output::md_cells(lab, s));
        let _ = writeln!(t, "| {} |", row.join(" | "));
    }
    lab_output::nominal_table(
        &mut t,
        lab,
        summaries,
        (&grid_head(&v), &|s: &PointSummary| grid_cells(&s.point, &v)),
    );
    signed_table(&mut t, summaries, records, &v);
    let _ = writeln!(
        t,
        "\nIdentifiability (O1, O3, O4, singular values) and the Cramér–Rao bound of every \
         parameter next to its Monte-Carlo spread: `summary.json`. Per repeat: `sweep.csv`. Wall \
         times: `timing.json`.\n\nThe Cramér–Rao bounds are for the noise of {}.\n\nProvenance: {}",
        cramer_rao_noise(manifest),
        manifest.provenance.line()
    );
    t
}

fn timing_json(manifest: &Manifest, records: &BTreeMap<(usize, usize), TaskRecord>) -> Value {
    let mut per_point = vec![0.0f64; manifest.points.len()];
    for r in records.values() {
        per_point[r.point] += r.wall_s;
    }
    json!({
        "note": "wall times of the tasks, summed per grid point (s); they differ between runs and are kept out of the other files",
        "task_wall_s_total": per_point.iter().sum::<f64>(),
        "points": manifest.points.iter().zip(&per_point).map(|(p, w)| json!({"key": p.key(), "wall_s": w})).collect::<Vec<_>>(),
    })
}

/// Write every final file into `dir` from `records` (which must hold the whole grid).
pub fn write_outputs(
    dir: &Path,
    manifest: &Manifest,
    records: &BTreeMap<(usize, usize), TaskRecord>,
) -> Result<Vec<PathBuf>, SweepError> {
    let missing = manifest.points.len() * manifest.repeats - records.len();
    if missing > 0 {
        return Err(SweepError::Mismatch(format!(
            "{}: {missing} tasks are missing: cannot write the final files",
            dir.display()
        )));
    }
    let summaries = summarize(manifest, records);
    let pretty = |v: &Value| serde_json::to_string_pretty(v).map(|s| s + "\n");
    let mut out = vec![
        write(&dir.join("sweep.csv"), &sweep_csv(manifest, records)?)?,
        write(
            &dir.join("summary.json"),
            pretty(&summary_json(manifest, &summaries, records))
                .map_err(|e| SweepError::io(dir, e))?
                .as_bytes(),
        )?,
        write(
            &dir.join("summary.md"),
            summary_md(manifest, &summaries, records).as_bytes(),
        )?,
        write(
            &dir.join("timing.json"),
            pretty(&timing_json(manifest, records))
                .map_err(|e| SweepError::io(dir, e))?
                .as_bytes(),
        )?,
    ];
    out.extend(write_plots(dir, manifest, &summaries)?);
    Ok(out)
}
