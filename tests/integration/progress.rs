//! `pcmm run` of a physics scenario shows its progress (plain lines when stderr is not a
//! terminal, as here) for the run and each attribution run, and `--jobs` changes nothing in
//! the results.

use crate::harness::{pcmm, root, shipped, text};

#[test]
fn physics_runs_show_progress_and_jobs_do_not_change_results() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = shipped("paper_table1_physics.toml");
    let mut outs = Vec::new();
    for jobs in ["1", "2"] {
        let out = tmp.path().join(format!("j{jobs}"));
        let o = pcmm(
            &[
                "run",
                scen.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--jobs",
                jobs,
            ],
            &root(),
        );
        let err = text(&o.stderr);
        assert!(o.status.success(), "{err}");
        // The run's own plan, then the attribution's six runs, each from start to end with
        // its quarters in between (36 points: 9, 18 and 27 touches), and no plan 2.
        assert!(!err.contains(", plan 2:"), "{err}");
        let labels = [
            "run",
            "ideal machine (true rods; probe pre-travel, encoder counts)",
            "zero-offset errors Δq alone",
            "ball-screw backlash alone",
            "bearing clearance alone",
            "probe lobing and scatter alone",
            "all together (the scenario)",
        ];
        for l in labels {
            assert_eq!(
                err.matches(&format!("physics: {l}, plan 1: 36 planned points\n"))
                    .count(),
                1,
                "{l}: {err}"
            );
            for k in [9, 18, 27] {
                assert!(
                    err.contains(&format!("physics: {l}, plan 1: {k}/36 touches, ")),
                    "{l} {k}: {err}"
                );
            }
            assert!(
                err.contains(&format!("physics: {l}, plan 1: 36 points done in ")),
                "{l}: {err}"
            );
        }
        outs.push((
            std::fs::read(out.join("results.json")).unwrap(),
            std::fs::read(out.join("touches.csv")).unwrap(),
        ));
    }
    assert!(outs[0] == outs[1], "--jobs 1 and --jobs 2 differ");
    // Plans that run at the same time (Table 3 in physics mode: four plans on two threads)
    // each count their own points: every plan that starts ends with all its points done.
    let out = tmp.path().join("t3");
    // (With sphere 4 off the centre: on the twin the rods pass through it there.)
    let t3 = tmp.path().join("t3.toml");
    let text3 = std::fs::read_to_string(shipped("paper_table3.toml"))
        .unwrap()
        .replace("center_mm = [0.0, 0.0, 120.0]", "center_mm = [0.0, -60.0, 120.0]");
    std::fs::write(&t3, text3).unwrap();
    let o = pcmm(
        &[
            "run",
            t3.to_str().unwrap(),
            "--mode",
            "physics",
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
        ],
        &root(),
    );
    let err = text(&o.stderr);
    let started: Vec<&str> = err.lines().filter(|l| l.ends_with(" planned points")).collect();
    assert!(started.len() >= 2, "{err}");
    for line in started {
        let (head, n) = line.rsplit_once(": ").unwrap();
        let n = n.trim_end_matches(" planned points");
        assert_eq!(
            err.matches(&format!("{head}: {n} points done in ")).count(),
            1,
            "{line}: {err}"
        );
    }
    // --jobs is bounded as the sweep's is.
    let o = pcmm(&["run", scen.to_str().unwrap(), "--jobs", "0"], &root());
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--jobs"), "{}", text(&o.stderr));
}
