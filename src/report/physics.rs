//! The rows of `touches.csv` for a run, and the per-touch lines of a physics run.

use std::fmt::Write as _;

use super::csv_touches::TouchRow;
use crate::run::{CaseOutcome, RunResult};

/// One row per planned point of every case, in plan order: the touch with its truth, or the
/// miss with its reason.
#[must_use]
pub fn touch_rows(result: &RunResult) -> Vec<TouchRow<'_>> {
    let mut rows = Vec::new();
    for c in &result.cases {
        if c.truth.len() != c.touches.len() {
            rows.extend(c.touches.iter().map(|t| TouchRow::touch(&c.case.name, t)));
            continue;
        }
        for (index, p) in c.planned.iter().enumerate() {
            if let Some(m) = c.misses.iter().find(|m| m.index == index) {
                rows.push(TouchRow {
                    case: &c.case.name,
                    touch: None,
                    sphere: p.sphere,
                    truth: None,
                    planned: Some((index, p)),
                    miss: Some(&m.reason),
                });
            } else if let Some(k) = c.truth.iter().position(|t| t.index == index) {
                rows.push(TouchRow {
                    case: &c.case.name,
                    touch: Some(&c.touches[k]),
                    sphere: c.touches[k].sphere,
                    truth: Some(&c.truth[k]),
                    planned: Some((index, p)),
                    miss: None,
                });
            }
        }
    }
    rows
}

fn um3(v: &[f64; 3]) -> String {
    format!("{:+.3}/{:+.3}/{:+.3}", v[0] * 1e6, v[1] * 1e6, v[2] * 1e6)
}

/// The touches of a physics run, one line each, for every set of spheres once (cases on the
/// same spheres share their touches), then the cost: `wall` (s) for the whole run.
#[must_use]
pub fn physics_touch_lines(result: &RunResult, wall: f64) -> String {
    let mut out = String::new();
    let mut seen: Vec<&[usize]> = Vec::new();
    let mut touches = 0usize;
    let mut locating = 0usize;
    for c in &result.cases {
        if seen.contains(&c.case.spheres.as_slice()) {
            continue;
        }
        seen.push(&c.case.spheres);
        lines_of(&mut out, c);
        location_lines(&mut out, result, c);
        touches += c.touches.len();
        locating += c.locations.iter().map(|l| l.touches.len()).sum::<usize>();
    }
    let also = if locating > 0 {
        format!(" (and {locating} to locate the spheres)")
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "\nphysics: {touches} touches made on the twin{also} in {wall:.1} s of wall time ({:.1} touches/s with every case, repeat and verification included)",
        touches as f64 / wall.max(1e-9)
    );
    out
}

fn mm3(v: &nalgebra::Vector3<f64>) -> String {
    format!("({:.3}, {:.3}, {:.3})", v.x * 1e3, v.y * 1e3, v.z * 1e3)
}

/// The locations of the case's spheres before its plan, one paragraph each.
fn location_lines(out: &mut String, result: &RunResult, c: &CaseOutcome) {
    let Some(loc) = result.scenario.locate else {
        return;
    };
    for l in &c.locations {
        let k = l.sphere + 1;
        let n = l.touches.len();
        let head = format!(
            "  Location of sphere {k} before the plan: {n} of {} touches ({} mm pre-hit, {} mm search), believed at {} mm",
            crate::cycle::LOCATE_POINTS,
            loc.prehit * 1e3,
            loc.search * 1e3,
            mm3(&l.nominal)
        );
        match (l.located, l.shift()) {
            (Some(c), Some(s)) => {
                let _ = writeln!(
                    out,
                    "{head}, found at {} mm: shifted by ({:+.3}, {:+.3}, {:+.3}) mm ({:.3} mm), largest residual {:.1} µm; the plan ran from there with the {} mm pre-hit",
                    mm3(&c),
                    s.x * 1e3,
                    s.y * 1e3,
                    s.z * 1e3,
                    s.norm() * 1e3,
                    l.max_residual() * 1e6,
                    result.scenario.cycle.prehit * 1e3
                );
            }
            _ => {
                let _ = writeln!(
                    out,
                    "{head}, NOT LOCATED: {}; its plan ran from the believed centre with the location's pre-hit and search",
                    l.failure.as_deref().unwrap_or("no fit")
                );
            }
        }
        for m in &l.misses {
            let _ = writeln!(out, "    location touch {}: {}", m.index + 1, m.reason);
        }
    }
}

fn lines_of(out: &mut String, c: &CaseOutcome) {
    let spheres: Vec<String> = c.case.spheres.iter().map(|s| (s + 1).to_string()).collect();
    let _ = writeln!(
        out,
        "\nTouches on sphere(s) {} (case `{}` and every case on these spheres): {} planned, {} made, {} without a touch",
        spheres.join(", "),
        c.case.name,
        c.planned.len(),
        c.touches.len(),
        c.misses.len()
    );
    let _ = writeln!(
        out,
        "  {:>3} {:>6} {:>8} {:>32} {:>10} {:>26} {:>24}",
        "#", "sphere", "t [s]", "q0/q1/q2 [mm]", "defl [µm]", "nut − carriage [µm]", "nut load [N]"
    );
    for (index, p) in c.planned.iter().enumerate() {
        if let Some(m) = c.misses.iter().find(|m| m.index == index) {
            let _ = writeln!(out, "  {index:>3} {:>6}  {}", p.sphere + 1, m.reason);
            continue;
        }
        let Some(k) = c.truth.iter().position(|t| t.index == index) else {
            continue;
        };
        let (t, tr) = (&c.touches[k], &c.truth[k]);
        let f = tr.screw_force.unwrap_or([0.0; 3]);
        let _ = writeln!(
            out,
            "  {index:>3} {:>6} {:>8.3} {:>32} {:>10.3} {:>26} {:>24}",
            t.sphere + 1,
            tr.time.unwrap_or(0.0),
            format!("{:.4}/{:.4}/{:.4}", t.q[0] * 1e3, t.q[1] * 1e3, t.q[2] * 1e3),
            tr.deflection.unwrap_or(0.0) * 1e6,
            um3(&tr.flank),
            format!("{:.3}/{:.3}/{:.3}", f[0], f[1], f[2]),
        );
    }
}
