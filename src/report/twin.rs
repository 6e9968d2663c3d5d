//! The text of `pcmm twin check` (its JSON is the report's own serialisation).

use std::fmt::Write as _;

use crate::twin::{BacklashCheck, FidelityReport};

fn verdict(ok: bool) -> &'static str {
    if ok { "pass" } else { "FAIL" }
}

fn nm(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{:.1} nm", x * 1e9))
}

fn backlash_lines(out: &mut String, label: &str, b: &BacklashCheck) {
    let _ = writeln!(out, "\n(b) backlash, {label}: {}", verdict(b.passed));
    let _ = writeln!(
        out,
        "    {:>24} {:>4} {:>8} {:>9} {:>9} {:>8} {:>7} {:>10} {:>10} {:>9}  verdict",
        "pose [mm]",
        "axis",
        "b [µm]",
        "preload",
        "friction",
        "change?",
        "ratio",
        "tip [µm]",
        "analytic",
        "switch"
    );
    for p in &b.poses {
        let change = match p.flank_must_change {
            Some(true) => "must",
            Some(false) => "must not",
            None => "either",
        };
        let switch = p
            .flank_change_after_nut_travel
            .map_or_else(|| "—".to_string(), |t| format!("{:.2} µm", t * 1e6));
        let _ = writeln!(
            out,
            "    {:>24} {:>4} {:>8.1} {:>7.3} N {:>7.3} N {:>8} {:>7.3} {:>10.3} {:>10.3} {:>9}  {}",
            format!(
                "({:.0}, {:.0}, {:.0})",
                p.at[0] * 1e3,
                p.at[1] * 1e3,
                p.at[2] * 1e3
            ),
            p.axis,
            p.backlash * 1e6,
            p.preload_statics,
            p.friction,
            change,
            p.shift_ratio,
            p.tip_shift * 1e6,
            p.tip_shift_expected * 1e6,
            switch,
            verdict(p.passed)
        );
    }
}

/// Check (f)'s lines: with and without play, the worst balance residuals (every case) and
/// deflection error (the judged cases) against their bands, the largest deflection; every
/// failed case in full.
fn probe_force_lines(out: &mut String, c: &crate::twin::ProbeForceCheck) {
    use crate::twin::{BALANCE_FORCE_BAND, BALANCE_MOMENT_BAND, PROBE_FORCE_MIN_LOAD, ProbeForceCase};
    let _ = writeln!(
        out,
        "\n(f) probe force on the machine: rod-end loads against the tip force and weight, deflection against the play's statics: {}",
        verdict(c.passed)
    );
    let worst = |cases: &[&ProbeForceCase], f: &dyn Fn(&ProbeForceCase) -> f64| {
        cases.iter().map(|k| f(k)).fold(0.0, f64::max)
    };
    let off = |k: &ProbeForceCase| {
        (nalgebra::Vector3::from(k.measured) - nalgebra::Vector3::from(k.predicted)).norm()
    };
    for (play, what) in [(true, "with play (frictionless)"), (false, "without play")] {
        let all: Vec<_> = c.cases.iter().filter(|k| k.play == play).collect();
        if all.is_empty() {
            continue;
        }
        let judged: Vec<_> = all.iter().copied().filter(|k| k.judged).collect();
        let _ = writeln!(
            out,
            "    {what}, {} cases: force balance ≤ {:.1e} N (band {:.0e}), moment ≤ {:.1e} N·m (band {:.0e}); \
             {} deflections judged{}: largest {:.3} µm, worst |measured − predicted| {:.1} nm (worst relative to its band {:.2})",
            all.len(),
            worst(&all, &|k| k.force_residual),
            BALANCE_FORCE_BAND,
            worst(&all, &|k| k.moment_residual),
            BALANCE_MOMENT_BAND,
            judged.len(),
            if judged.len() < all.len() {
                format!(" (the others have a ball under {PROBE_FORCE_MIN_LOAD} N)")
            } else {
                String::new()
            },
            worst(&judged, &|k| nalgebra::Vector3::from(k.measured).norm()) * 1e6,
            worst(&judged, &off) * 1e9,
            worst(&judged, &|k| off(k) / k.band),
        );
        for k in all.iter().filter(|k| !k.passed) {
            let _ = writeln!(out, "      FAILED: {k:?}");
        }
    }
}

/// Check (e)'s lines: per case, how many rod ends and the worst deviation against its band;
/// every failed judgement in full.
fn friction_lines(out: &mut String, f: &crate::twin::FrictionCheck) {
    use crate::twin::FrictionCase;
    let mus: Vec<f64> = f.sites.iter().map(|s| s.3).collect();
    let (lo, hi) = mus.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), m| {
        (a.min(*m), b.max(*m))
    });
    let _ = writeln!(
        out,
        "\n(e) socket friction (μ {}), each ball against Coulomb's law after every tip-load change: {}",
        if mus.is_empty() {
            "none".to_string()
        } else if lo == hi {
            format!("{lo}")
        } else {
            format!("{lo} … {hi}")
        },
        verdict(f.passed)
    );
    for (case, what, unit, scale) in [
        (
            FrictionCase::Stick,
            "load inside the cone: did not move",
            "nm",
            1e9,
        ),
        (
            FrictionCase::Slide,
            "load outside the cone: slid to its edge",
            "°",
            1.0,
        ),
        (
            FrictionCase::CrossAndStick,
            "load pulling off the wall: crossed the play, stuck where it landed",
            "nm",
            1e9,
        ),
        (
            FrictionCase::CrossAndSlide,
            "crossed the play, landed outside the cone, slid to its edge",
            "°",
            1.0,
        ),
        (
            FrictionCase::Rest,
            "at rest on its wall inside the cone (case not classified)",
            "°",
            1.0,
        ),
    ] {
        let js: Vec<_> = f.judgements.iter().filter(|j| j.case == case).collect();
        if js.is_empty() {
            let _ = writeln!(out, "    {what}: none");
            continue;
        }
        // The judgement nearest its band (bands differ: a small load is known to a wider angle).
        let worst = js
            .iter()
            .max_by(|a, b| (a.error / a.band).total_cmp(&(b.error / b.band)))
            .map_or((0.0, 0.0, 0.0), |j| (j.error, j.band, j.load));
        let failed = js.iter().filter(|j| !j.passed).count();
        let _ = writeln!(
            out,
            "    {what}: {} rod ends, nearest its band {:.3} {unit} (band {:.3} {unit}, load {:.2} N){}",
            js.len(),
            worst.0 * scale,
            worst.1 * scale,
            worst.2,
            if failed == 0 {
                String::new()
            } else {
                format!(", {failed} FAILED")
            }
        );
    }
    for j in f.judgements.iter().filter(|j| !j.passed) {
        let _ = writeln!(
            out,
            "    FAILED at ({:.0}, {:.0}, {:.0}) mm, tip force ({:+.1}, {:+.1}, {:+.1}) N, rod {}: load {:.3} N at {:.3}° from the normal (cone {:.3}°, before {}), moved {:.2} nm, {:?}",
            j.at[0] * 1e3,
            j.at[1] * 1e3,
            j.at[2] * 1e3,
            j.tip_force[0],
            j.tip_force[1],
            j.tip_force[2],
            j.rod,
            j.load,
            j.angle_deg,
            j.cone_deg,
            j.angle_before_deg.map_or("—".to_string(), |a| format!("{a:.3}°")),
            j.moved * 1e9,
            j.case
        );
    }
    if f.unjudged > 0 {
        let _ = writeln!(
            out,
            "    {} rod ends not judged: load under {:.2} N",
            f.unjudged,
            crate::twin::FRICTION_MIN_LOAD
        );
    }
}

/// Check (g)'s lines: per move the largest load turn and ball travel; per case in motion how
/// many judgements and the one nearest its band; the rest after each move as (e) reports it;
/// every failure in full.
fn reversal_lines(out: &mut String, c: &crate::twin::ReversalCheck) {
    use crate::twin::{
        FrictionCase, MotionCase, REVERSAL_JERK_SHARE, REVERSAL_JERK_WINDOW, REVERSAL_LOAD_ABSOLUTE,
    };
    let mus: Vec<f64> = c.sites.iter().map(|s| s.3).collect();
    let mu = mus.iter().copied().fold(f64::NAN, f64::max);
    let _ = writeln!(
        out,
        "\n(g) load reversal in motion (μ {mu}), each ball against Coulomb's law at every step on the loads of the equations of motion \
         (known to {REVERSAL_LOAD_ABSOLUTE} N + {REVERSAL_JERK_SHARE} × moving mass × the largest change of acceleration within ±{REVERSAL_JERK_WINDOW} steps), and at rest after each move: {}",
        verdict(c.passed)
    );
    for mv in &c.moves {
        let (rod, turn) =
            mv.load_turn_deg.iter().enumerate().fold(
                (0, 0.0f64),
                |(k, t), (i, x)| if *x > t { (i, *x) } else { (k, t) },
            );
        let travel = mv.travel.iter().copied().fold(0.0, f64::max);
        let slid = mv.rest.iter().filter(|j| j.case != FrictionCase::Stick).count();
        let _ = writeln!(
            out,
            "    ({:.0}, {:.0}, {:.0}) → ({:.0}, {:.0}, {:.0}) mm, {} steps, |a| ≤ {:.2} m/s²: a load turned by {:.1}° (rod {rod}), a ball travelled {:.2} µm; \
             at rest {} loaded balls, {} moved after the motion, nearest its band {:.2}{}",
            mv.from[0] * 1e3,
            mv.from[1] * 1e3,
            mv.from[2] * 1e3,
            mv.to[0] * 1e3,
            mv.to[1] * 1e3,
            mv.to[2] * 1e3,
            mv.steps,
            mv.max_accel,
            turn,
            travel * 1e6,
            mv.rest.len(),
            slid,
            mv.rest
                .iter()
                .map(|j| if j.band > 0.0 { j.error / j.band } else { 0.0 })
                .fold(0.0, f64::max),
            if mv.rest.iter().all(|j| j.passed) {
                ""
            } else {
                ", FAILED"
            }
        );
        for j in mv.rest.iter().filter(|j| !j.passed) {
            let _ = writeln!(out, "      FAILED at rest: {j:?}");
        }
    }
    for (case, what, unit, scale) in [
        (MotionCase::Stick, "load inside the cone: did not move", "nm", 1e9),
        (
            MotionCase::Slide,
            "load outside the cone, pressing: slid along the load's tangential part, not past the edge",
            "°",
            1.0,
        ),
        (
            MotionCase::Cross,
            "off the wall or pulling off it: moved along the load",
            "°",
            1.0,
        ),
    ] {
        let Some(s) = c.cases.iter().find(|s| s.case == case) else {
            continue;
        };
        match &s.worst {
            Some(w) => {
                let _ = writeln!(
                    out,
                    "    {what}: {} steps, nearest its band {:.3} {unit} (band {:.3} {unit}, load {:.2} N)",
                    s.count,
                    w.error * scale,
                    w.band * scale,
                    w.load
                );
            }
            None => {
                let _ = writeln!(out, "    {what}: none");
            }
        }
    }
    if let Some(s) = c.cases.iter().find(|s| s.case == MotionCase::Unclassified) {
        let _ = writeln!(
            out,
            "    not classified (within the margins of the cone's edge or the tangent plane, or under the minimum load): {} steps",
            s.count
        );
    }
    let _ = writeln!(
        out,
        "    bodies against the clearance model's joint anchor in motion (the solver's joint error, not judged): ≤ {:.0} nm",
        c.joint_error * 1e9
    );
    if c.failed > 0 {
        let _ = writeln!(out, "    {} steps FAILED; the first:", c.failed);
        for j in &c.failures {
            let _ = writeln!(out, "      {j:?}");
        }
    }
}

/// The human-readable report of the fidelity checks.
#[must_use]
pub fn twin_check_text(r: &FidelityReport) -> String {
    let mut out = String::new();
    let p = r.nominal;
    let _ = writeln!(
        out,
        "Twin of {} — virtual-link model derived from the URDF",
        r.urdf
    );
    let _ = writeln!(
        out,
        "  l0 = {:.9} mm, l1 = {:.9} mm, l2 = {:.9} mm, lp = {:.9} mm",
        p.rod[0] * 1e3,
        p.rod[1] * 1e3,
        p.rod[2] * 1e3,
        p.probe * 1e3
    );
    let _ = writeln!(
        out,
        "  home q = {:.6} / {:.6} / {:.6} mm; carriage travel = q + {:.6} mm",
        r.q_home[0] * 1e3,
        r.q_home[1] * 1e3,
        r.q_home[2] * 1e3,
        r.joint_radius_difference * 1e3
    );
    let _ = writeln!(out, "  run with:");
    for n in &r.notes {
        let _ = writeln!(out, "    {n}");
    }
    let z = &r.zero;
    let _ = writeln!(
        out,
        "\n(a) all imperfections zero, {} poses over the verification volume, after settling: {}",
        z.errors.len(),
        verdict(z.passed)
    );
    let _ = writeln!(
        out,
        "    |tip − FK(encoder q)| max {}, median {} (bound {:.0} nm; {} steps, {:.1} s wall)",
        nm(z.max_error),
        nm(z.median_error),
        z.bound * 1e9,
        z.steps,
        r.zero_wall_s
    );
    backlash_lines(&mut out, "the machine's guide friction", &r.backlash);
    backlash_lines(&mut out, "no guide friction", &r.backlash_frictionless);
    let c = &r.clearance;
    let _ = writeln!(
        out,
        "\n(c) clearance ({} sites), tip error against the linearised prediction: {}",
        c.sites.len(),
        verdict(c.passed)
    );
    for pose in &c.poses {
        let m = nalgebra::Vector3::from(pose.measured);
        let pr = nalgebra::Vector3::from(pose.predicted);
        let _ = writeln!(
            out,
            "    at ({:.0}, {:.0}, {:.0}) mm (least rod force {:.2} N): measured ({:+.3}, {:+.3}, {:+.3}) µm, predicted ({:+.3}, {:+.3}, {:+.3}) µm, |difference| {:.3} µm (band {:.3} µm) {}",
            pose.at[0] * 1e3,
            pose.at[1] * 1e3,
            pose.at[2] * 1e3,
            pose.min_axial_force,
            m.x * 1e6,
            m.y * 1e6,
            m.z * 1e6,
            pr.x * 1e6,
            pr.y * 1e6,
            pr.z * 1e6,
            (m - pr).norm() * 1e6,
            pose.band * 1e6,
            if pose.judged {
                verdict(pose.passed)
            } else {
                "not judged: a rod is nearly unloaded, its joint may rest anywhere in the play"
            }
        );
    }
    let _ = writeln!(
        out,
        "\n(d) screw preload (axial force of each carriage on its nut, N, outward +), twin against statics: {}",
        verdict(r.preload.iter().all(|p| p.passed))
    );
    for pc in &r.preload {
        let axes: Vec<String> = pc
            .axes
            .iter()
            .map(|a| format!("axis {} {:.4} vs {:.4}", a.axis, a.twin, a.statics))
            .collect();
        let _ = writeln!(
            out,
            "    at ({:.0}, {:.0}, {:.0}) mm: {} {}",
            pc.at[0] * 1e3,
            pc.at[1] * 1e3,
            pc.at[2] * 1e3,
            axes.join("; "),
            verdict(pc.passed)
        );
    }
    friction_lines(&mut out, &r.friction);
    probe_force_lines(&mut out, &r.probe_force);
    reversal_lines(&mut out, &r.reversal);
    let _ = writeln!(
        out,
        "\n{}",
        if r.passed() {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        }
    );
    out
}
