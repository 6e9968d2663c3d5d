//! The command line, end to end: run, identify from the written touches, kin, check.

use serde_json::Value;

use crate::harness::{pcmm, pcmm_env, root, shipped, text};

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn run_writes_results_and_touches_that_identify_round_trips() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t2");
    let scen = shipped("paper_table2.toml");
    let o = pcmm(
        &["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("Set values") && stdout.contains("verification max error [µm]"),
        "{stdout}"
    );
    let r = json(&out.join("results.json"));
    assert_eq!(r["scenario"], "paper_table2");
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        for key in [
            "name",
            "unknowns",
            "true",
            "identified",
            "std_uncertainty",
            "converged",
            "identifiable",
            "iterations",
            "residual_rms_mm2",
            "condition_number",
            "correlation",
            "verification",
            "statistics",
        ] {
            assert!(c.get(key).is_some(), "missing {key}");
        }
        assert!(c["verification"]["max_error_um"].as_f64().unwrap() > 0.0);
        assert_eq!(
            c["verification"]["points"].as_u64().unwrap()
                + c["verification"]["unreachable"].as_u64().unwrap(),
            1000
        );
        let n = c["unknowns"].as_array().unwrap().len();
        assert_eq!(c["correlation"].as_array().unwrap().len(), n);
    }
    assert!((cases[0]["true"]["l0"].as_f64().unwrap() - 291.0).abs() < 1e-12);
    // Identify from the written touches: the same estimates. The CSV rounds q to 1e-16
    // relative, and the least-squares minimum itself is only defined to ~1e-8 mm by the f64
    // cost (the cost is flat to 1e-12 relative there), so agreement is asked to 1e-6 mm: far
    // below the 0.1 µm printed in the tables.
    let out2 = tmp.path().join("id");
    let touches = out.join("touches.csv");
    let o = pcmm(
        &[
            "identify",
            touches.to_str().unwrap(),
            "--scenario",
            scen.to_str().unwrap(),
            "--case",
            "6 parameters",
            "--out",
            out2.to_str().unwrap(),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let m = json(&out2.join("results.json"));
    let mc = &m["cases"][0];
    assert!(mc.get("true").is_none() && mc.get("verification").is_none());
    assert_eq!(mc["touches"], 36);
    for (name, v) in mc["identified"].as_object().unwrap() {
        let sim = cases[1]["identified"][name].as_f64().unwrap();
        assert!((v.as_f64().unwrap() - sim).abs() < 1e-6, "{name}: {v} vs {sim}");
    }
}

#[test]
fn results_are_bit_identical_across_runs_and_thread_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table3.toml");
    let mut outs = Vec::new();
    for (i, threads) in ["1", "2", "2"].iter().enumerate() {
        let out = tmp.path().join(format!("r{i}"));
        let o = pcmm_env(
            &["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()],
            &root(),
            &[("RAYON_NUM_THREADS", threads)],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        outs.push((
            std::fs::read(out.join("results.json")).unwrap(),
            std::fs::read(out.join("touches.csv")).unwrap(),
        ));
    }
    assert!(outs[0] == outs[1] && outs[1] == outs[2]);
    // Another seed gives other numbers.
    let out = tmp.path().join("seed");
    let o = pcmm(
        &[
            "run",
            scen.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--seed",
            "99",
        ],
        &root(),
    );
    assert!(o.status.success());
    assert_ne!(std::fs::read(out.join("results.json")).unwrap(), outs[0].0);
}

fn numbers(stdout: &str) -> Vec<f64> {
    stdout
        .lines()
        .take(3)
        .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn kin_ik_and_fk_round_trip_with_negative_numbers() {
    let o = pcmm(&["kin", "ik", "-10", "25", "150"], &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    let q = numbers(&text(&o.stdout));
    let args: Vec<String> = q.iter().map(|v| v.to_string()).collect();
    let o = pcmm(&["kin", "fk", &args[0], &args[1], &args[2]], &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    let x = numbers(&text(&o.stdout));
    for (a, b) in x.iter().zip([-10.0, 25.0, 150.0]) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    // With a parameter file.
    let tmp = tempfile::tempdir().unwrap();
    let pf = tmp.path().join("p.toml");
    std::fs::write(&pf, "rod_length_mm = [291.0, 290.0, 289.0]\ncarriage_offset_error_mm = [-1.0, 0.8, 0.3]\nprobe_length_mm = 20.0\n").unwrap();
    let o = pcmm(
        &["kin", "ik", "0", "0", "150", "--params", pf.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let q2 = numbers(&text(&o.stdout));
    let expect0 = (291.0f64.powi(2) - 170.0f64.powi(2)).sqrt() + 1.0;
    assert!((q2[0] - expect0).abs() < 1e-9, "{} vs {expect0}", q2[0]);
    // Unreachable: an error, not NaN.
    let o = pcmm(&["kin", "ik", "0", "0", "500"], &root());
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("out of reach"), "{}", text(&o.stderr));
}

#[test]
fn check_reports_what_is_wrong() {
    let o = pcmm(
        &["check", shipped("paper_table3.toml").to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success());
    assert!(text(&o.stdout).contains("ok"));
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    let t = std::fs::read_to_string(shipped("paper_table2.toml"))
        .unwrap()
        .replace("q_sigma_um = 5.0", "q_sigma_um = -5.0");
    std::fs::write(&bad, t).unwrap();
    let o = pcmm(&["check", bad.to_str().unwrap()], &root());
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("bad.toml:") && e.contains("noise.q_sigma_um"), "{e}");
    let o = pcmm(
        &["check", tmp.path().join("missing.toml").to_str().unwrap()],
        &root(),
    );
    assert!(!o.status.success() && text(&o.stderr).contains("missing.toml"));
}

/// Regression (issue 10): `kin ik 0 1e200 150` printed NaN with exit 0, and `kin ik 0 0 -190`
/// returned the mirror root (the q of z = 150 mm). Both are errors.
#[test]
fn kin_ik_refuses_overflow_and_the_mirror_root() {
    let o = pcmm(&["kin", "ik", "0", "1e200", "150"], &root());
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(2), "{out}{err}");
    assert!(!out.contains("NaN") && !err.contains("NaN"), "{out}{err}");
    assert!(err.contains("out of reach") && err.contains("overflow"), "{err}");
    let o = pcmm(&["kin", "ik", "0", "0", "-190"], &root());
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stdout));
    assert!(err.contains("z + l_p > 0") && err.contains("mirror"), "{err}");
    for bad in ["nan", "inf"] {
        let o = pcmm(&["kin", "ik", "0", bad, "150"], &root());
        assert_eq!(o.status.code(), Some(2));
        assert!(text(&o.stderr).contains("non-finite"), "{}", text(&o.stderr));
    }
}
