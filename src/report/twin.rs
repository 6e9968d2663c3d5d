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
