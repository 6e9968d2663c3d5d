//! The command line, end to end: run, identify from the written touches, kin, check.

use std::path::Path;

use serde_json::Value;

use crate::harness::{pcmm, pcmm_env, root, shipped, text};

/// `pcmm identify TOUCHES --scenario SCENARIO [--case CASE] --out OUT`.
fn identify(touches: &Path, scenario: &Path, case: Option<&str>, out: &Path) -> std::process::Output {
    let mut args = vec![
        "identify",
        touches.to_str().unwrap(),
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    if let Some(c) = case {
        args.extend(["--case", c]);
    }
    pcmm(&args, &root())
}

/// `pcmm run SCENARIO --out OUT`.
fn run_into(scenario: &Path, out: &Path) -> std::process::Output {
    pcmm(
        &["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    )
}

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
    // Identify from the written touches: against the truth, within 4 of the standard
    // uncertainties the identification reports (not against the run's own estimate: the same
    // solver twice would agree whatever it computed).
    let out2 = tmp.path().join("id");
    let o = identify(&out.join("touches.csv"), &scen, Some("6 parameters"), &out2);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let m = json(&out2.join("results.json"));
    let mc = &m["cases"][0];
    assert!(mc.get("true").is_none() && mc.get("verification").is_none());
    assert_eq!(mc["touches"], 36);
    assert_eq!(mc["converged"], true);
    for (name, v) in mc["identified"].as_object().unwrap() {
        let truth = cases[1]["true"][name].as_f64().unwrap();
        let std = mc["std_uncertainty"][name].as_f64().unwrap();
        assert!(std > 0.0 && std < 0.2, "{name}: σ {std} mm");
        let off = (v.as_f64().unwrap() - truth).abs();
        assert!(off <= 4.0 * std, "{name}: {v} mm vs true {truth} mm (σ {std} mm)");
    }
}

/// A scenario file from the shipped Table 2 with `edit` applied, written into `dir`.
fn scenario_with(dir: &std::path::Path, name: &str, edit: &[(&str, &str)]) -> std::path::PathBuf {
    let mut t = std::fs::read_to_string(shipped("paper_table2.toml")).unwrap();
    for (from, to) in edit {
        assert!(t.contains(from), "{from}");
        t = t.replace(from, to);
    }
    let p = dir.join(name);
    std::fs::write(&p, t).unwrap();
    p
}

/// Without noise, `run` writes exactly the carriage readings of the true machine at the planned
/// points (computed here with the IK, independently of the run), and `identify` on them finds
/// the true parameters; `--case` picks the rows and unknowns of a case in a file with several.
#[test]
fn noise_free_touches_round_trip_to_the_truth_for_each_case() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenario_with(
        tmp.path(),
        "exact.toml",
        &[
            ("q_sigma_um = 5.0", "q_sigma_um = 0.0"),
            ("repeats = 30", "repeats = 1"),
        ],
    );
    let out = tmp.path().join("run");
    let o = pcmm(
        &["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = pcmm::scenario::load_scenario(&scen).unwrap();
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 72, "two cases of 36 touches");
    for (case_index, case) in s.cases.iter().enumerate() {
        let plan = s.plan_for(case);
        let mine: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == case.name).collect();
        assert_eq!(mine.len(), plan.len());
        for (r, p) in mine.iter().zip(&plan) {
            let q = pcmm::kinematics::inverse(&s.truth, &p.tip).unwrap();
            for i in 0..3 {
                let written: f64 = r[2 + i].parse().unwrap();
                assert!(
                    (written - q[i] * 1e3).abs() <= 1e-12,
                    "{written} vs {}",
                    q[i] * 1e3
                );
            }
        }
        let out2 = tmp.path().join(format!("id{case_index}"));
        let o = identify(&out.join("touches.csv"), &scen, Some(&case.name), &out2);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let m = json(&out2.join("results.json"));
        let mc = &m["cases"][0];
        assert_eq!(mc["name"], case.name.as_str());
        assert_eq!(mc["touches"], 36);
        let unknowns: Vec<String> = case.unknowns.iter().map(ToString::to_string).collect();
        assert_eq!(mc["unknowns"], serde_json::json!(unknowns));
        let truth = s.true_model();
        for (u, name) in case.unknowns.iter().zip(&unknowns) {
            let v = mc["identified"][name].as_f64().unwrap();
            assert!((v - truth.get(*u) * 1e3).abs() <= 1e-6, "{name}: {v} mm");
        }
    }
    // A case the scenario does not have: an error listing the cases.
    let o = identify(
        &out.join("touches.csv"),
        &scen,
        Some("9 parameters"),
        &tmp.path().join("none"),
    );
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("no case named `9 parameters`") && e.contains("3 parameters, 6 parameters"),
        "{e}"
    );
}

/// `identify` exits 1 (not 0) when the fit does not converge, and says so; its results.json
/// records it.
#[test]
fn identify_exit_code_says_not_converged() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table2.toml");
    let out = tmp.path().join("run");
    let o = pcmm(
        &["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    // Believed rods of 100 mm: no touch assembles at the start.
    let bad = scenario_with(
        tmp.path(),
        "short.toml",
        &[(
            "rod_length_mm = [290.0, 290.0, 290.0]",
            "rod_length_mm = [100.0, 100.0, 100.0]",
        )],
    );
    let out2 = tmp.path().join("id");
    let o = identify(&out.join("touches.csv"), &bad, None, &out2);
    assert_eq!(o.status.code(), Some(1), "{}{}", text(&o.stdout), text(&o.stderr));
    assert!(
        text(&o.stdout).contains("NOT CONVERGED: the model cannot be evaluated"),
        "{}",
        text(&o.stdout)
    );
    let m = json(&out2.join("results.json"));
    assert_eq!(m["cases"][0]["converged"], false);
    assert_eq!(m["cases"][0]["name"], "3 parameters");
    // The library refuses to guess a case in a file with several.
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    let e = pcmm::report::read_touches(&csv, "t.csv", None, 1).unwrap_err();
    assert!(
        e.message.contains("several cases (3 parameters, 6 parameters)"),
        "{e}"
    );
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
    let scen = shipped("paper_table3.toml");
    assert_eq!(
        text(&o.stdout),
        format!(
            "{}: ok — scenario `paper_table3`, 4 artifact(s), 4 case(s), 20 repeat(s)\n",
            scen.display()
        )
    );
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    let t = std::fs::read_to_string(shipped("paper_table2.toml"))
        .unwrap()
        .replace("q_sigma_um = 5.0", "q_sigma_um = -5.0");
    std::fs::write(&bad, t).unwrap();
    let o = pcmm(&["check", bad.to_str().unwrap()], &root());
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let e = text(&o.stderr);
    let line = std::fs::read_to_string(&bad)
        .unwrap()
        .lines()
        .position(|l| l.contains("q_sigma_um = -5.0"))
        .unwrap()
        + 1;
    assert!(
        e.starts_with(&format!(
            "error: {}:{line}: key `noise.q_sigma_um`:",
            bad.display()
        )) && e.contains("-5"),
        "{e}"
    );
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
    // In the unit the command takes.
    assert!(
        err.contains("tip (0.000000, 0.000000, -190.000000) mm puts the effector -170.000000 mm"),
        "{err}"
    );
    for bad in ["nan", "inf"] {
        let o = pcmm(&["kin", "ik", "0", bad, "150"], &root());
        assert_eq!(o.status.code(), Some(2));
        assert!(text(&o.stderr).contains("not finite"), "{}", text(&o.stderr));
    }
    // A finite input whose squares overflow says so (it was called "non-finite").
    let o = pcmm(&["kin", "fk", "1e308", "200", "200"], &root());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("so large that the rod equations overflow"),
        "{}",
        text(&o.stderr)
    );
    let o = pcmm(&["kin", "fk", "900", "200", "200"], &root());
    assert!(
        text(&o.stderr)
            .contains("carriage positions (900.000000, 200.000000, 200.000000) mm admit no tip position"),
        "{}",
        text(&o.stderr)
    );
}

/// `pcmm check` validates a physics scenario's twin overrides against the URDF, as `run`
/// would: an unknown joint is named with its key and line (it used to say "ok").
#[test]
fn check_validates_the_twin_overrides_of_a_physics_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let file_text = std::fs::read_to_string(shipped("paper_table1_physics.toml")).unwrap();
    assert!(file_text.contains("axis_0_screw = 10.0"));
    let bad = tmp.path().join("bad.toml");
    std::fs::write(
        &bad,
        file_text.replace("axis_0_screw = 10.0", "axis_3_screw = 10.0"),
    )
    .unwrap();
    let o = pcmm(&["check", bad.to_str().unwrap()], &root());
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("bad.toml:") && err.contains("twin.backlash_um.axis_3_screw"),
        "{err}"
    );
    let o = pcmm(
        &["check", shipped("paper_table1_physics.toml").to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success() && text(&o.stdout).contains("physics: the twin's overrides"));
}

/// `run` exits 1 (as `identify` does) when the identification reported for a case did not
/// converge, after printing the tables and writing every output; it used to exit 0.
#[test]
fn run_exit_code_says_a_case_did_not_converge() {
    let tmp = tempfile::tempdir().unwrap();
    // Believed rods of 100 mm: no touch assembles at the start, so no case can converge.
    let bad = scenario_with(
        tmp.path(),
        "short.toml",
        &[
            (
                "rod_length_mm = [290.0, 290.0, 290.0]",
                "rod_length_mm = [100.0, 100.0, 100.0]",
            ),
            ("repeats = 30", "repeats = 2"),
        ],
    );
    let out = tmp.path().join("run");
    let o = run_into(&bad, &out);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(1), "{stdout}{stderr}");
    assert!(
        stdout.contains("Set values") && stdout.contains("NOT CONVERGED: the model cannot be evaluated"),
        "{stdout}"
    );
    assert!(
        stderr.contains("did not converge")
            && stderr.contains("`3 parameters`")
            && stderr.contains("`6 parameters`"),
        "{stderr}"
    );
    let r = json(&out.join("results.json"));
    for c in r["cases"].as_array().unwrap() {
        assert_eq!(c["converged"], false);
    }
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 72, "{csv}");
}

/// Runs into one output folder at the same time, with a reader polling it: a run that finds the
/// folder taken by another refuses at once, saying so (before the lock, both wrote, and the
/// folder could hold results.json of one run and touches.csv of the other); every
/// `results.json` the reader finds is whole JSON; afterwards both files are those of a run
/// alone, to the bit, and no temporary file is left (outputs go through a temporary file in the
/// folder, renamed into place).
#[test]
fn concurrent_runs_into_one_folder_leave_complete_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table3.toml");
    let alone = tmp.path().join("alone");
    assert!(run_into(&scen, &alone).status.success());
    let shared = tmp.path().join("shared");
    let mut runs: Vec<std::process::Child> = (0..4)
        .map(|_| {
            std::process::Command::new(env!("CARGO_BIN_EXE_pcmm"))
                .args(["run", scen.to_str().unwrap(), "--out", shared.to_str().unwrap()])
                .current_dir(root())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut status = vec![None; runs.len()];
    while status.iter().any(Option::is_none) {
        for (r, s) in runs.iter_mut().zip(&mut status) {
            if s.is_none() {
                *s = r.try_wait().unwrap();
            }
        }
        if let Ok(t) = std::fs::read_to_string(shared.join("results.json")) {
            serde_json::from_str::<Value>(&t).expect("a whole results.json");
        }
    }
    let mut done = 0;
    for (r, s) in runs.into_iter().zip(status) {
        let err = text(&r.wait_with_output().unwrap().stderr);
        if s.unwrap().success() {
            done += 1;
        } else {
            assert!(err.contains("another pcmm run is writing to"), "{err}");
        }
    }
    assert!(done >= 1);
    for f in ["results.json", "touches.csv"] {
        assert!(
            std::fs::read(shared.join(f)).unwrap() == std::fs::read(alone.join(f)).unwrap(),
            "{f} differs from a run alone"
        );
    }
    let mut names: Vec<String> = std::fs::read_dir(&shared)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [".pcmm.lock", "results.json", "touches.csv", "touches.csv.sha256"]
    );
}

/// While another process holds an output folder, `run` and `identify` into it refuse with exit
/// code 2 and a message naming the folder, and write nothing; once it is free they write.
#[test]
fn a_folder_in_use_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table3.toml");
    let out = tmp.path().join("busy");
    std::fs::create_dir_all(&out).unwrap();
    let held = std::fs::File::create(out.join(".pcmm.lock")).unwrap();
    held.lock().unwrap();
    let o = run_into(&scen, &out);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stdout));
    let err = text(&o.stderr);
    assert!(
        err.contains(&format!("another pcmm run is writing to {}", out.display())),
        "{err}"
    );
    assert!(!out.join("results.json").exists());
    let free = tmp.path().join("free");
    assert!(run_into(&scen, &free).status.success());
    let o = identify(&free.join("touches.csv"), &scen, None, &out);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stdout));
    assert!(
        text(&o.stderr).contains("another pcmm run is writing to"),
        "{}",
        text(&o.stderr)
    );
    drop(held);
    assert!(run_into(&scen, &out).status.success());
    assert!(out.join("results.json").exists());
}

/// An impossible encoder reading in a touches file is refused by `identify` naming the file,
/// the line, the column and the value in mm, and why: a carriage outside its travel, or three
/// readings that no tip position of the nominal machine joins. (It used to print the solver's
/// "carriage positions (9.999000, …) m admit no tip position" as a fit that did not converge.)
#[test]
fn identify_names_an_impossible_reading_in_mm() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table2.toml");
    let out = tmp.path().join("run");
    assert!(run_into(&scen, &out).status.success());
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    // Row 4 of case `3 parameters` (line 5 of the file) with other readings: refused (exit 2),
    // with the file and line.
    let refused = |name: &str, q: [&str; 3]| {
        let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
        let mut cols: Vec<String> = lines[4].split(',').map(str::to_string).collect();
        assert_eq!(cols[0], "3 parameters");
        for (i, v) in q.iter().enumerate() {
            if !v.is_empty() {
                cols[2 + i] = (*v).to_string();
            }
        }
        lines[4] = cols.join(",");
        let p = tmp.path().join(name);
        std::fs::write(&p, lines.join("\n") + "\n").unwrap();
        let o = identify(&p, &scen, Some("3 parameters"), &tmp.path().join("id"));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}{err}", text(&o.stdout));
        let at = format!("{}:5: ", p.display());
        assert!(err.contains(&at), "{err}");
        err.split_once(&at).unwrap().1.to_string()
    };
    let err = refused("far.csv", ["", "9999", ""]);
    assert!(
        err.starts_with("column `q1_mm` = 9999 mm is outside the carriage travel")
            && err.contains("stroke [0, 360] mm"),
        "{err}"
    );
    assert!(!err.contains(" m)") && !err.contains("9.999"), "{err}");
    // In the stroke, but the carriages are too far apart for the nominal rods.
    let err = refused("apart.csv", ["0", "360", "360"]);
    assert!(
        err.starts_with("readings q = (0, 360, 360) mm: no tip position") && err.contains("290 mm"),
        "{err}"
    );
    assert!(!err.contains(" m²"), "{err}");
}

/// Two touches for six unknowns: the fit converges but cannot see every unknown, so its
/// numbers are not the machine's: `run` exits 1 and names the cases (it used to exit 0).
#[test]
fn run_exit_code_says_a_case_is_not_identifiable() {
    let tmp = tempfile::tempdir().unwrap();
    let few = scenario_with(
        tmp.path(),
        "few.toml",
        &[
            ("points_total = 36", "points_total = 2"),
            ("repeats = 30", "repeats = 1"),
        ],
    );
    let out = tmp.path().join("run");
    let o = run_into(&few, &out);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(1), "{stdout}{stderr}");
    assert!(
        stdout.contains("identifiable") && stderr.contains("not identifiable"),
        "{stdout}{stderr}"
    );
    assert!(out.join("results.json").exists() && out.join("touches.csv").exists());
}

/// A physics scenario that also sets the analytic reading noise is told that the noise does not
/// act there (`--mode physics` on an analytic scenario used to ignore it silently).
#[test]
fn check_notes_the_analytic_noise_in_a_physics_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(shipped("paper_table1_physics.toml")).unwrap();
    let p = tmp.path().join("noisy.toml");
    std::fs::write(&p, format!("{base}\n[noise]\nq_sigma_um = 5.0\n")).unwrap();
    let o = pcmm(&["check", p.to_str().unwrap()], &root());
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    assert!(
        stdout.contains("q_sigma_um = 5 acts in analytic mode only"),
        "{stdout}"
    );
}

/// A physics scenario copied alone (no URDF beside it) into a folder elsewhere and run from a
/// third working directory runs on the built-in machine (the shipped `urdf/pcmm.urdf`, embedded
/// in the binary), says so, and touches exactly as the shipped scenario does: its touches.csv is
/// the golden one to the byte (with one repeat and no attribution, the rest of the shipped run).
/// Before, the default was `urdf/pcmm.urdf` relative to the working directory, and it failed.
#[test]
fn a_scenario_copied_elsewhere_runs_on_the_built_in_machine() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, c) = (tmp.path().join("a"), tmp.path().join("c"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&c).unwrap();
    let base = std::fs::read_to_string(shipped("paper_table1_physics.toml")).unwrap();
    assert!(!base.contains("urdf ="));
    let one = base
        .replace("repeats = 20", "repeats = 1")
        .replace("attribution = true", "attribution = false");
    assert_ne!(one, base);
    let scen = a.join("t1.toml");
    std::fs::write(&scen, &one).unwrap();
    let o = pcmm(&["check", scen.to_str().unwrap()], &c);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    assert!(stdout.contains("the built-in machine"), "{stdout}");
    let out = c.join("out");
    let o = pcmm(&["run", scen.to_str().unwrap(), "--out", "out"], &c);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    assert!(stdout.contains("the built-in machine"), "{stdout}");
    assert_eq!(
        std::fs::read(out.join("touches.csv")).unwrap(),
        std::fs::read(root().join("tests/golden/paper_table1_physics/touches.csv")).unwrap()
    );
    assert!(!c.join("urdf").exists() && !a.join("urdf").exists());
}

/// `[twin] urdf` is read relative to the scenario file (as Cargo reads the paths in
/// Cargo.toml), not to the working directory; a missing one names the path it tried.
#[test]
fn a_scenario_urdf_path_is_relative_to_the_scenario_file() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, c) = (tmp.path().join("a"), tmp.path().join("c"));
    std::fs::create_dir_all(a.join("machines")).unwrap();
    std::fs::create_dir_all(&c).unwrap();
    std::fs::copy(root().join("urdf/pcmm.urdf"), a.join("machines/m.urdf")).unwrap();
    let base = std::fs::read_to_string(shipped("paper_table1_physics.toml")).unwrap();
    let with = |urdf: &str| {
        base.replace(
            "[twin.backlash_um]",
            &format!("[twin]\nurdf = \"{urdf}\"\n\n[twin.backlash_um]"),
        )
    };
    let scen = a.join("t1.toml");
    std::fs::write(&scen, with("machines/m.urdf")).unwrap();
    let o = pcmm(&["check", scen.to_str().unwrap()], &c);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    let expected = a.join("machines").join("m.urdf");
    assert!(
        stdout.contains(&format!("valid on {}", expected.display())),
        "{stdout}"
    );
    // The same relative path, from the scenario's folder as the working directory.
    let o = pcmm(&["check", "t1.toml"], &a);
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::write(&scen, with("machines/missing.urdf")).unwrap();
    let o = pcmm(&["check", scen.to_str().unwrap()], &c);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    let missing = a.join("machines").join("missing.urdf");
    assert!(
        err.contains("twin.urdf") && err.contains(&missing.display().to_string()),
        "{err}"
    );
}

/// `pcmm run` writes the checksum of its touches beside them (`touches.csv.sha256`, in the
/// format of `sha256sum`); `identify` reads the file while it matches, refuses it with both
/// names once a byte changed (it read an edited file without a word), and reads it again once
/// the checksum is deleted (as a real machine's file, which has none).
#[test]
fn identify_checks_the_touches_against_their_checksum() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table2.toml");
    let out = tmp.path().join("run");
    assert!(run_into(&scen, &out).status.success());
    let csv = out.join("touches.csv");
    let sum = out.join("touches.csv.sha256");
    let line = std::fs::read_to_string(&sum).unwrap();
    assert_eq!(
        line,
        pcmm::report::checksum_line("touches.csv", &std::fs::read(&csv).unwrap())
    );
    let o = identify(&csv, &scen, None, &tmp.path().join("id1"));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let body = std::fs::read_to_string(&csv).unwrap();
    let second = body.lines().nth(1).unwrap();
    // One digit of an approach direction (renormalised on reading: the fit is as good).
    let last = second.chars().last().unwrap().to_digit(10).unwrap();
    let edited = format!("{}{}", &second[..second.len() - 1], (last + 1) % 10);
    std::fs::write(&csv, body.replacen(second, &edited, 1)).unwrap();
    let o = identify(&csv, &scen, None, &tmp.path().join("id2"));
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("touches.csv")
            && err.contains("does not match its checksum")
            && err.contains("touches.csv.sha256"),
        "{err}"
    );
    std::fs::remove_file(&sum).unwrap();
    let o = identify(&csv, &scen, None, &tmp.path().join("id3"));
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// `identify` of a physics touches file lists in results.json the misses it read (index,
/// sphere, reason; it said `misses: []`), and says how many rows belong to no case (they were
/// dropped without a count).
#[test]
fn identify_lists_the_misses_it_read() {
    let tmp = tempfile::tempdir().unwrap();
    let golden =
        std::fs::read_to_string(root().join("tests/golden/paper_table1_physics/touches.csv")).unwrap();
    let header = golden.lines().next().unwrap();
    let cols: Vec<&str> = header.split(',').collect();
    let row = golden.lines().nth(3).unwrap();
    let mut f: Vec<String> = row.split(',').map(String::from).collect();
    assert_eq!(f.len(), cols.len());
    let at = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    // Row 3 (plan index 2) as a miss: no q, no truth at the trigger, a reason.
    for name in [
        "q0_mm", "q1_mm", "q2_mm", "dir_x", "dir_y", "dir_z", "counts0", "counts1", "counts2",
    ] {
        f[at(name)].clear();
    }
    for (k, c) in cols.iter().enumerate() {
        if c.starts_with("true_tip")
            || c.starts_with("contact")
            || c.starts_with("flank")
            || c.starts_with("screw")
            || ["deflection_um", "time_s"].contains(c)
        {
            f[k].clear();
        }
    }
    f[at("miss")] = "no contact within the search".into();
    let index = f[at("index")].clone();
    let blank = golden.lines().nth(5).unwrap().replacen("6 parameters", "", 1);
    let text_csv = golden
        .replacen(row, &f.join(","), 1)
        .replacen(golden.lines().nth(6).unwrap(), &blank, 1);
    let csv = tmp.path().join("touches.csv");
    std::fs::write(&csv, &text_csv).unwrap();
    let out = tmp.path().join("id");
    let o = identify(
        &csv,
        &shipped("paper_table1_physics.toml"),
        Some("6 parameters"),
        &out,
    );
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert_ne!(o.status.code(), Some(2), "{stdout}{stderr}");
    assert!(stderr.contains("1 row(s) with an empty `case`"), "{stderr}");
    assert!(
        stderr.contains("1 planned point(s) of case `6 parameters` without a touch"),
        "{stderr}"
    );
    let r = json(&out.join("results.json"));
    let c = &r["cases"][0];
    assert_eq!(c["touches"], 34);
    let misses = c["misses"].as_array().unwrap();
    assert_eq!(misses.len(), 1, "{misses:?}");
    assert_eq!(misses[0]["index"].to_string(), index);
    assert_eq!(misses[0]["sphere"], 1);
    assert_eq!(misses[0]["reason"], "no contact within the search");
}

/// Finding 13's messages. A scenario without `[sweep]` given to `sweep` says the section is
/// missing and names the file, without a line 0.
#[test]
fn sweep_without_a_sweep_section_names_the_file_not_line_0() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table2.toml");
    let o = pcmm(
        &[
            "sweep",
            scen.to_str().unwrap(),
            "--out",
            tmp.path().join("s").to_str().unwrap(),
        ],
        &root(),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains(&format!("{}: no [sweep] section", scen.display())) && !err.contains(":0:"),
        "{err}"
    );
}

/// A seed above u64 names its line and key.
#[test]
fn a_seed_above_u64_names_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(shipped("paper_table2.toml")).unwrap();
    let line = base.lines().position(|l| l.starts_with("seed = ")).unwrap() + 1;
    for big in [
        "18446744073709551616",
        "99999999999999999999999999999999999999999",
    ] {
        let p = tmp.path().join("big.toml");
        std::fs::write(&p, base.replacen("seed = 2", &format!("seed = {big}"), 1)).unwrap();
        assert!(std::fs::read_to_string(&p).unwrap().contains(big));
        let o = pcmm(&["check", p.to_str().unwrap()], &root());
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("big.toml:{line}: key `seed`")),
            "{big}: {err}"
        );
    }
}

/// `--out` naming an existing file (or a folder under one) says it is a file, not a folder, in
/// `run`, `identify` and `sweep` (it said "File exists (os error 17)").
#[test]
fn an_output_folder_that_is_a_file_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("afile");
    std::fs::write(&file, "x").unwrap();
    let t2 = shipped("paper_table2.toml");
    let touches = root().join("tests/golden/paper_table2/touches.csv");
    for out in [file.clone(), file.join("sub")] {
        let o = out.to_str().unwrap();
        for args in [
            vec!["run", t2.to_str().unwrap(), "--out", o],
            vec![
                "identify",
                touches.to_str().unwrap(),
                "--scenario",
                t2.to_str().unwrap(),
                "--case",
                "3 parameters",
                "--out",
                o,
            ],
            vec![
                "sweep",
                shipped("backlash_study.toml").to_str().unwrap(),
                "--quick",
                "--out",
                o,
            ],
        ] {
            let r = pcmm(&args, &root());
            let err = text(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains(&format!("{} is a file, not a folder", file.display()))
                    && !err.contains("os error"),
                "{args:?}: {err}"
            );
        }
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

/// A scenario with a 6 mm sphere and no stem keys is not refused over the default 8 mm stem it
/// never named (the default is thinned to half the sphere's diameter); a stem the file names
/// is still refused at its key.
#[test]
fn a_small_sphere_is_not_refused_over_the_default_stem() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(shipped("paper_table2.toml")).unwrap();
    assert!(!base.contains("stem_diameter_mm"));
    let six = base.replacen("diameter_mm = 25.4", "diameter_mm = 6.0", 1);
    assert_ne!(six, base);
    let p = tmp.path().join("six.toml");
    std::fs::write(&p, &six).unwrap();
    let o = pcmm(&["check", p.to_str().unwrap()], &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::write(
        &p,
        six.replacen(
            "diameter_mm = 6.0",
            "diameter_mm = 6.0\nstem_diameter_mm = 8.0",
            1,
        ),
    )
    .unwrap();
    let o = pcmm(&["check", p.to_str().unwrap()], &root());
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("stem_diameter_mm") && err.contains("thinner than its sphere (6 mm)"),
        "{err}"
    );
}

/// `kin ik` at a near-singular pose (rods almost in the carriages' plane) warns as `kin fk`
/// does at the same carriages; away from it neither warns.
#[test]
fn kin_ik_warns_at_a_singular_pose_as_fk_does() {
    let ik = pcmm(&["kin", "ik", "0", "0", "-19.9"], &root());
    let out = text(&ik.stdout);
    assert!(ik.status.success(), "{}", text(&ik.stderr));
    assert!(out.contains("warning:"), "{out}");
    let q: Vec<String> = numbers(&out).iter().take(3).map(|v| v.to_string()).collect();
    let fk = pcmm(&["kin", "fk", &q[0], &q[1], &q[2]], &root());
    let fk_out = text(&fk.stdout);
    assert!(fk_out.contains("warning:"), "{fk_out}");
    let warn = |s: &str| s.lines().find(|l| l.starts_with("warning:")).unwrap().to_string();
    assert_eq!(warn(&out), warn(&fk_out));
    let ok = pcmm(&["kin", "ik", "0", "0", "150"], &root());
    assert!(!text(&ok.stdout).contains("warning"), "{}", text(&ok.stdout));
}
