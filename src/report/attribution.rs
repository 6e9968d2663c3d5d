//! The attribution table of a physics run (see [`crate::run::attribution`]).

use std::fmt::Write as _;

use crate::run::Attribution;
use crate::scenario::Scenario;

fn um(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{x:+.1}"))
}

/// The table: per run and case the rod errors and the verification error; then, per
/// imperfection, the rod error per µm of it and the size that would give a publication's rods.
#[must_use]
pub fn attribution_text(a: &Attribution, s: &Scenario) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nAttribution: the same plan on the machine with each imperfection alone, and all together"
    );
    let _ = writeln!(
        out,
        "(mean over {} repeat(s); identified − true rods in µm; verification: median of the maximum error over {} points)",
        s.repeats, s.verification_points
    );
    if s.acceptance.is_some() {
        let _ = writeln!(
            out,
            "(the runs identify and verify only: no acceptance test, ISO 10360-5 or ISO 10360-2, is measured in them; the lab figures above are the scenario's run's)"
        );
    }
    for (ci, case) in s.cases.iter().enumerate() {
        let _ = writeln!(out, "\n  case `{}`", case.name);
        let _ = writeln!(
            out,
            "  {:<62} {:>10} {:>10} {:>10} {:>14} {:>8}",
            "run", "l0 [µm]", "l1 [µm]", "l2 [µm]", "verif. [µm]", "misses"
        );
        for row in &a.rows {
            let c = &row.cases[ci];
            let label = match row.magnitude_um {
                Some(m) => format!("{} ({m:.1} µm)", row.label),
                None => row.label.clone(),
            };
            let _ = writeln!(
                out,
                "  {:<62} {:>10} {:>10} {:>10} {:>14} {:>8}",
                label,
                um(c.rod_error_um[0]),
                um(c.rod_error_um[1]),
                um(c.rod_error_um[2]),
                c.verification_max_um
                    .map_or_else(|| "—".into(), |v| format!("{v:.1}")),
                c.misses
            );
        }
        // Sensitivities against the ideal run.
        let ideal = &a.rows[0].cases[ci];
        let paper = case.paper_rods.map(|p| {
            p.iter()
                .zip(&s.nominal.rod)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                * 1e6
        });
        for row in a.rows.iter().filter(|r| r.magnitude_um.is_some_and(|m| m > 0.0)) {
            let c = &row.cases[ci];
            let worst = (0..3)
                .filter_map(|k| Some((c.rod_error_um[k]? - ideal.rod_error_um[k]?).abs()))
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
            let Some(worst) = worst else { continue };
            let mag = row.magnitude_um.unwrap_or(1.0);
            let per = worst / mag;
            let _ = write!(
                out,
                "    {}: {:.3} µm of rod error per µm",
                row.label.trim_end_matches(" alone"),
                per
            );
            if let Some(p) = paper
                && per > 0.0
            {
                let need = p / per;
                let _ = write!(
                    out,
                    "; the publication's rods ({:.2} mm off the design) would need {:.0} µm of it, {:.0}× the scenario's (if linear)",
                    p / 1e3,
                    need,
                    need / mag
                );
            }
            let _ = writeln!(out);
        }
    }
    out
}
