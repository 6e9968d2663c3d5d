//! Paper-style text tables: one row per parameter, the set (true) values, then one column per
//! case, followed by the verification errors and the statistics that explain them.

use std::fmt::Write as _;

use crate::identify::{Identification, Model, Unknown};
use crate::run::{CaseOutcome, RunResult};
use crate::scenario::{Mode, Scenario};
use crate::simulate::Verification;

fn order_key(u: &Unknown) -> (u8, usize, u8) {
    match *u {
        Unknown::Rod(i) => (0, i, 0),
        Unknown::Dq(i) => (1, i, 0),
        Unknown::Probe => (2, 0, 0),
        Unknown::Radius(k) => (3, k, 0),
        Unknown::SphereX(k) => (4, k, 0),
        Unknown::SphereY(k) => (4, k, 1),
        Unknown::SphereZ(k) => (4, k, 2),
        Unknown::Backlash(i) => (5, i, 0),
    }
}

fn all_unknowns<'a>(ids: impl Iterator<Item = &'a Identification>) -> Vec<Unknown> {
    let mut v: Vec<Unknown> = ids.flat_map(|i| i.unknowns.iter().copied()).collect();
    v.sort_by_key(order_key);
    v.dedup();
    v
}

struct Table {
    rows: Vec<Vec<String>>,
}

impl Table {
    fn render(&self, out: &mut String) {
        let ncol = self.rows.iter().map(Vec::len).max().unwrap_or(0);
        let width: Vec<usize> = (0..ncol)
            .map(|c| {
                self.rows
                    .iter()
                    .filter_map(|r| r.get(c))
                    .map(|s| s.chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for r in &self.rows {
            let mut line = String::new();
            for (c, cell) in r.iter().enumerate() {
                let pad = width[c] - cell.chars().count();
                if c == 0 {
                    line.push_str(cell);
                    line.push_str(&" ".repeat(pad));
                } else {
                    line.push_str("  ");
                    line.push_str(&" ".repeat(pad));
                    line.push_str(cell);
                }
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }
}

fn value_in(id: &Identification, u: Unknown) -> Option<f64> {
    id.unknowns.iter().position(|x| *x == u).map(|i| id.estimate[i])
}

fn std_in(id: &Identification, u: Unknown) -> Option<f64> {
    let i = id.unknowns.iter().position(|x| *x == u)?;
    id.statistics.as_ref()?.std_uncertainty.as_ref().map(|s| s[i])
}

const DASH: &str = "—";

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or_else(|| DASH.to_string(), f)
}

fn yes_no(b: bool) -> String {
    if b { "yes".into() } else { "NO".into() }
}

/// Common body: parameter rows, fit quality, per-case notes.
fn body(
    out: &mut String,
    names: &[String],
    ids: &[&Identification],
    reference: (&str, &Model),
    truth_known: bool,
    verification: &[Option<&Verification>],
) {
    let unknowns = all_unknowns(ids.iter().copied());
    let mut t = Table { rows: Vec::new() };
    let mut head = vec![String::new(), reference.0.to_string()];
    head.extend(names.iter().cloned());
    t.rows.push(head);
    for &u in &unknowns {
        let mut r = vec![format!("{u} [mm]"), format!("{:.4}", reference.1.get(u) * 1e3)];
        r.extend(
            ids.iter()
                .map(|id| opt(value_in(id, u), |v| format!("{:.4}", v * 1e3))),
        );
        t.rows.push(r);
    }
    t.rows.push(vec![]);
    if truth_known {
        t.rows.push(vec!["identified − set [µm]".into()]);
        for &u in &unknowns {
            let mut r = vec![format!("  {u}"), String::new()];
            r.extend(ids.iter().map(|id| {
                opt(value_in(id, u), |v| {
                    format!("{:.3}", (v - reference.1.get(u)) * 1e6)
                })
            }));
            t.rows.push(r);
        }
    }
    t.rows.push(vec!["standard uncertainty [µm]".into()]);
    for &u in &unknowns {
        let mut r = vec![format!("  {u}"), String::new()];
        r.extend(ids.iter().map(|id| {
            if value_in(id, u).is_none() {
                DASH.to_string()
            } else {
                opt(std_in(id, u), |v| format!("{:.3}", v * 1e6))
            }
        }));
        t.rows.push(r);
    }
    t.rows.push(vec![]);
    let row = |label: &str, f: &dyn Fn(&Identification) -> String| {
        let mut r = vec![label.to_string(), String::new()];
        r.extend(ids.iter().map(|id| f(id)));
        r
    };
    t.rows.push(row("touches", &|id| {
        id.residuals.as_ref().map_or(DASH.into(), |r| r.len().to_string())
    }));
    t.rows.push(row("converged", &|id| yes_no(id.converged())));
    t.rows.push(row("identifiable", &|id| {
        yes_no(id.statistics.as_ref().is_some_and(|s| s.identifiable))
    }));
    t.rows.push(row("iterations", &|id| id.iterations.to_string()));
    t.rows.push(row("condition number", &|id| {
        opt(id.statistics.as_ref().and_then(|s| s.condition_number), |c| {
            format!("{c:.1}")
        })
    }));
    t.rows.push(row("residual RMS [mm²]", &|id| {
        opt(id.residual_rms, |r| format!("{:.3e}", r * 1e6))
    }));
    if truth_known {
        // A figure only over a complete verification: with model failures the maximum over the
        // other points would understate the error (the notes give the counts).
        fn complete<'v>(v: &Option<&'v Verification>) -> Option<&'v Verification> {
            v.filter(|v| v.complete())
        }
        let mut r = vec!["verification points evaluated".to_string(), String::new()];
        r.extend(
            verification
                .iter()
                .map(|v| v.map_or(DASH.into(), |v| format!("{}/{}", v.points, v.requested))),
        );
        t.rows.push(r);
        let mut r = vec!["verification max error [µm]".to_string(), String::new()];
        r.extend(verification.iter().map(|v| {
            opt(complete(v).and_then(|v| v.max_error), |x| {
                format!("{:.3}", x * 1e6)
            })
        }));
        t.rows.push(r);
        let mut r = vec!["verification RMS error [µm]".to_string(), String::new()];
        r.extend(verification.iter().map(|v| {
            opt(complete(v).and_then(|v| v.rms_error), |x| {
                format!("{:.3}", x * 1e6)
            })
        }));
        t.rows.push(r);
    }
    t.render(out);
    for (i, (name, id)) in names.iter().zip(ids).enumerate() {
        let mut notes = Vec::new();
        if !id.converged() {
            notes.push(format!(
                "NOT CONVERGED: {}; the values in its column are where the solver stopped",
                id.termination
            ));
        }
        if let Some(v) = verification.get(i).copied().flatten() {
            notes.extend(verification_notes(v));
        } else if truth_known && id.converged() {
            notes.push("not verified".into());
        } else if truth_known {
            notes.push("not verified: the fit did not converge".into());
        }
        if let Some(s) = &id.statistics {
            for combo in s.null_space_text() {
                notes.push(format!("not identifiable: the data cannot see {combo}"));
            }
            if let Some(corr) = &s.correlation {
                let mut strong = Vec::new();
                for (i, row) in corr.iter().enumerate() {
                    for (j, &c) in row.iter().enumerate().skip(i + 1) {
                        if c.abs() >= 0.95 {
                            strong.push(format!("{}~{} {:+.3}", id.unknowns[i], id.unknowns[j], c));
                        }
                    }
                }
                if !strong.is_empty() {
                    notes.push(format!("strong correlations (|ρ| ≥ 0.95): {}", strong.join(", ")));
                }
            }
        }
        if !notes.is_empty() {
            let _ = writeln!(out, "[{name}]");
            for n in notes {
                let _ = writeln!(out, "  {n}");
            }
        }
    }
}

/// What a verification could not do, in words (nothing when it was complete).
fn verification_notes(v: &Verification) -> Vec<String> {
    let mut notes = Vec::new();
    if v.unreachable > 0 {
        notes.push(format!(
            "verification: {} of {} points are out of the true machine's reach and were not evaluated",
            v.unreachable, v.requested
        ));
    }
    if v.model_failures > 0 {
        let over = v.max_error.map_or(String::new(), |m| {
            format!(
                " (the maximum over the {} others is {:.3} µm: a lower bound)",
                v.points,
                m * 1e6
            )
        });
        notes.push(format!(
            "VERIFICATION INCOMPLETE: at {} of {} reachable points the identified model has no forward solution, so no maximum or RMS error is given{over}",
            v.model_failures,
            v.model_failures + v.points
        ));
    } else if v.points == 0 {
        notes.push("VERIFICATION EMPTY: no point was evaluated, so no maximum or RMS error is given".into());
    }
    notes
}

/// The table of an analytic run, with Monte-Carlo statistics when repeats > 1.
#[must_use]
pub fn run_table(result: &RunResult) -> String {
    let s: &Scenario = &result.scenario;
    let mut out = String::new();
    let physics = s.mode == Mode::Physics;
    let _ = writeln!(
        out,
        "Scenario `{}` — {}",
        s.name,
        if physics {
            "physics twin (probing cycle on the simulated machine)"
        } else {
            "analytic simulation (IK + noise, paper §5)"
        }
    );
    if !s.description.is_empty() {
        let _ = writeln!(out, "{}", s.description.trim());
    }
    // In physics mode the encoder readings come from the twin's latches: σ_q is not used.
    let noise = if physics {
        "touches from the twin's latched encoders".to_string()
    } else {
        format!("σ_q = {:.3} µm per axis", s.sigma_q * 1e6)
    };
    let _ = writeln!(
        out,
        "{noise}, seed {}, {} repeat(s); verification: {} points, r ≤ {:.1} mm, z ∈ [{:.1}, {:.1}] mm\n",
        s.seed,
        s.repeats,
        s.verification_points,
        s.volume.radius * 1e3,
        s.volume.z_min * 1e3,
        s.volume.z_max * 1e3
    );
    let names: Vec<String> = result.cases.iter().map(|c| c.case.name.clone()).collect();
    let ids: Vec<&Identification> = result.cases.iter().map(|c| &c.identification).collect();
    let ver: Vec<Option<&Verification>> = result.cases.iter().map(|c| c.verification.as_ref()).collect();
    body(
        &mut out,
        &names,
        &ids,
        ("Set values", &s.true_model()),
        true,
        &ver,
    );
    for c in &result.cases {
        misses_note(&mut out, c);
        if let Some(p) = c.case.paper_rods {
            let _ = writeln!(
                out,
                "[{}] the publication identified l0/l1/l2 = {:.2}/{:.2}/{:.2} mm on its machine",
                c.case.name,
                p[0] * 1e3,
                p[1] * 1e3,
                p[2] * 1e3
            );
        }
        if let Some(p) = &c.predicted {
            let parts: Vec<String> = c
                .identification
                .unknowns
                .iter()
                .zip(p.std_least_squares.iter().zip(&p.std_cramer_rao))
                .map(|(u, (ls, cr))| format!("{u} {:.3}/{:.3}", ls * 1e6, cr * 1e6))
                .collect();
            let _ = writeln!(
                out,
                "[{}] predicted std from σ_q, least squares/Cramér–Rao [µm]: {}",
                c.case.name,
                parts.join(", ")
            );
        }
    }
    if let Some(sums) = &result.summaries {
        let _ = writeln!(
            out,
            "\nMonte-Carlo over {} repeats (converged repeats only):",
            s.repeats
        );
        let um = |v: Option<f64>| opt(v, |x| format!("{:.3} µm", x * 1e6));
        for (c, sm) in result.cases.iter().zip(sums) {
            let verification = if sm.verified == 0 {
                "no repeat has a complete verification".to_string()
            } else {
                format!(
                    "verification (over {} repeat(s)) max error median {}, worst {}; RMS mean {}",
                    sm.verified,
                    um(sm.verification_max_median),
                    um(sm.verification_max_max),
                    um(sm.verification_rms_mean)
                )
            };
            let _ = writeln!(
                out,
                "[{}] converged {}/{}; {verification}",
                c.case.name, sm.converged, sm.repeats
            );
            for p in &sm.params {
                let cell = |v: Option<f64>| opt(v, |x| format!("{:.3}", x * 1e6));
                let _ = writeln!(
                    out,
                    "    {:<11} mean − set {:>10} µm   spread {:>9} µm   mean reported σ {:>9} µm",
                    p.name,
                    cell(p.mean.map(|m| m - p.truth)),
                    cell(p.std),
                    cell(p.mean_reported_std)
                );
            }
        }
    }
    out
}

fn misses_note(out: &mut String, c: &CaseOutcome) {
    if !c.misses.is_empty() {
        let _ = writeln!(
            out,
            "[{}] {} planned touch(es) missed:",
            c.case.name,
            c.misses.len()
        );
        for m in &c.misses {
            let _ = writeln!(
                out,
                "  point {} on sphere {}: {}",
                m.index,
                m.sphere + 1,
                m.reason
            );
        }
    }
}

/// The table of an identification from measured touches (no truth, no verification); `stylus`
/// says which stylus radius it used.
#[must_use]
pub fn identify_table(
    scenario: &Scenario,
    case_name: &str,
    id: &Identification,
    source: &str,
    stylus: &str,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Scenario `{}` — identification from measured touches ({source})\n{stylus}\n",
        scenario.name
    );
    body(
        &mut out,
        &[case_name.to_string()],
        &[id],
        ("Nominal", &scenario.nominal_model()),
        false,
        &[None],
    );
    out
}
