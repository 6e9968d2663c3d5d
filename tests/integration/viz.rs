//! Rerun logging: a memory recording, and a real .rrd checked with the rerun CLI.

use std::collections::BTreeMap;
use std::process::Command;

use pcmm::scenario::{load_scenario, run};
use pcmm::urdf::load_urdf;
use pcmm::viz::Recorder;
use rerun::log::{Chunk, LogMsg};

use crate::harness::{pcmm, root, shipped, text};

fn rows_by_entity(msgs: &[LogMsg]) -> BTreeMap<String, usize> {
    let mut rows = BTreeMap::new();
    for m in msgs {
        if let LogMsg::ArrowMsg(_, a) = m {
            let c = Chunk::from_arrow_msg(a).unwrap();
            *rows.entry(c.entity_path().to_string()).or_insert(0) += c.num_rows();
        }
    }
    rows
}

/// A run logged to a memory recording holds the machine, the artifacts, one trigger per touch
/// and one residual row per iteration.
#[test]
fn memory_recording_holds_touches_and_iterations() {
    let mut s = load_scenario(&shipped("paper_table2.toml")).unwrap();
    s.repeats = 1;
    s.verification_points = 100;
    let (mut rec, storage) = Recorder::memory("test").unwrap();
    rec.log_machine(&load_urdf(&root().join("urdf/pcmm.urdf")).unwrap())
        .unwrap();
    rec.log_artifacts(&s).unwrap();
    let r = run(&s, &mut rec);
    rec.finish().unwrap();
    let rows = rows_by_entity(&storage.take());
    for c in &r.cases {
        let slug: String = c
            .case
            .name
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
            .collect();
        assert_eq!(
            rows.get(&format!("/cases/{slug}/trigger")).copied(),
            Some(c.touches.len()),
            "{rows:?}"
        );
        assert_eq!(
            rows.get(&format!("/cases/{slug}/identify/residual_rms_mm2"))
                .copied(),
            Some(c.identification.iterations + 1)
        );
        assert!(rows.contains_key(&format!("/cases/{slug}/verification/points")));
        let max_error = c.verification.as_ref().unwrap().max_error.unwrap();
        let mag = pcmm::viz::magnification(max_error);
        assert!(
            max_error * mag <= pcmm::viz::ERROR_ARROW_MAX
                && max_error * mag * 10.0 > pcmm::viz::ERROR_ARROW_MAX
        );
        assert!(
            rows.contains_key(&format!("/cases/{slug}/verification/errors_x{}", mag as i64)),
            "{rows:?}"
        );
    }
    for e in [
        "/machine/effector",
        "/machine/carriage_0",
        "/machine/rod_2_b",
        "/artifacts/sphere1",
        "/artifacts/sphere1/stem",
        "/events",
    ] {
        assert!(
            rows.contains_key(e),
            "missing {e}: {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    // The machine moves: one pose per touch over both cases (plus its static home pose).
    let touches: usize = r.cases.iter().map(|c| c.touches.len()).sum();
    assert_eq!(rows["/machine/effector"], touches + 1);
}

fn rerun_cli() -> Option<String> {
    if let Ok(p) = std::env::var("RERUN_CLI") {
        return Some(p);
    }
    Command::new("rerun")
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|_| "rerun".to_string())
}

/// `pcmm run --rrd` writes a file that the real rerun tooling accepts, with the expected
/// entities, one trigger per touch and one residual-RMS row per iteration.
#[test]
fn rrd_file_passes_the_rerun_cli() {
    let Some(cli) = rerun_cli() else {
        assert!(
            std::env::var("PCMM_REQUIRE_RERUN_CLI").is_err(),
            "PCMM_REQUIRE_RERUN_CLI is set but no rerun CLI was found"
        );
        eprintln!(
            "rerun CLI not found (pip install rerun-sdk==0.36.3, or set RERUN_CLI): skipping the file check"
        );
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let rrd = tmp.path().join("t2.rrd");
    let out = tmp.path().join("out");
    let o = pcmm(
        &[
            "run",
            shipped("paper_table2.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v = Command::new(&cli)
        .args(["rrd", "verify", rrd.to_str().unwrap()])
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(v.status.success(), "verify: {}", text(&v.stderr));
    let p = Command::new(&cli)
        .args(["rrd", "print", rrd.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(p.status.success());
    let printed = text(&p.stdout);
    let mut rows: BTreeMap<String, usize> = BTreeMap::new();
    for line in printed.lines().filter(|l| l.starts_with("Chunk(")) {
        // Chunk(…) with N rows (…) - /entity/path - data columns: [...]
        let n: usize = line
            .split(" with ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        let entity = line.split(" - ").nth(1).unwrap().trim().to_string();
        *rows.entry(entity).or_insert(0) += n;
    }
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    for c in results["cases"].as_array().unwrap() {
        let slug: String = c["name"]
            .as_str()
            .unwrap()
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
            .collect();
        assert_eq!(
            rows.get(&format!("/cases/{slug}/trigger")).copied(),
            Some(c["touches"].as_u64().unwrap() as usize),
            "{rows:?}"
        );
        assert_eq!(
            rows.get(&format!("/cases/{slug}/identify/residual_rms_mm2"))
                .copied(),
            Some(c["iterations"].as_u64().unwrap() as usize + 1)
        );
    }
    for e in [
        "/machine/effector",
        "/machine/base",
        "/artifacts/sphere1",
        "/events",
    ] {
        assert!(rows.contains_key(e), "missing {e}");
    }
    assert!(
        printed.contains("Points3D:positions")
            && printed.contains("Transform3D:translation")
            && printed.contains("Scalars:scalars")
    );
}

/// A bad output path is an error naming it.
#[test]
fn bad_rrd_path_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let scen = shipped("paper_table2.toml");
    let run_with = |rrd: &str| {
        pcmm(
            &[
                "run",
                scen.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--rrd",
                rrd,
            ],
            &root(),
        )
    };
    let o = run_with(tmp.path().to_str().unwrap());
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains(tmp.path().to_str().unwrap()) && e.contains("directory"),
        "{e}"
    );
    let o = run_with("/proc/nope/x.rrd");
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("/proc/nope/x.rrd"));
}
