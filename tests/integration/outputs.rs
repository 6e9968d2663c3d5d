//! What the commands may write: never over a file they read, never one output over another of
//! the same run, never the other outputs of the run an input came from; one lock per output
//! folder, whichever command writes it.

use std::path::Path;

use crate::harness::{pcmm, root, shipped, text};

/// A copy of the shipped `paper_table3.toml` (a quick analytic run) in `dir`.
fn scenario_copy(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(shipped("paper_table3.toml")).unwrap();
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Asserts that `o` is a refusal (exit 2) whose message names both `a` and `b`.
fn refused_naming(o: &std::process::Output, a: &Path, b: &Path) {
    let err = text(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "stdout {}\nstderr {err}",
        text(&o.stdout)
    );
    for p in [a, b] {
        assert!(
            err.contains(&p.display().to_string()),
            "{} not named in: {err}",
            p.display()
        );
    }
}

/// `run --rrd` over the scenario it reads, over the touches it writes or their checksum, over
/// its results, over the lock, through `./`, `..`, a symbolic link and a hard link: each refused naming both
/// paths, before any work, the files left as they were.
#[test]
fn run_never_writes_over_its_inputs_or_its_other_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenario_copy(tmp.path());
    let before = std::fs::read(&scen).unwrap();
    let out = tmp.path().join("x");
    std::fs::create_dir_all(tmp.path().join("sub")).unwrap();
    std::os::unix::fs::symlink(&scen, tmp.path().join("link.toml")).unwrap();
    std::fs::hard_link(&scen, tmp.path().join("hard.toml")).unwrap();
    let over_input = [
        scen.clone(),
        tmp.path().join("./s.toml"),
        tmp.path().join("sub/../s.toml"),
        tmp.path().join("link.toml"),
        tmp.path().join("hard.toml"),
    ];
    for rrd in &over_input {
        let o = pcmm(&["run", s(&scen), "--out", s(&out), "--rrd", s(rrd)], &root());
        refused_naming(&o, rrd, &scen);
        assert_eq!(
            std::fs::read(&scen).unwrap(),
            before,
            "{} replaced the scenario",
            rrd.display()
        );
    }
    // The same, with the scenario given relative to the working folder.
    let o = pcmm(&["run", "s.toml", "--out", "x", "--rrd", "./s.toml"], tmp.path());
    refused_naming(&o, Path::new("./s.toml"), Path::new("s.toml"));
    for name in ["touches.csv", "touches.csv.sha256", "results.json", ".pcmm.lock"] {
        let rrd = out.join(name);
        let o = pcmm(&["run", s(&scen), "--out", s(&out), "--rrd", s(&rrd)], &root());
        refused_naming(&o, &rrd, &rrd);
        assert!(!out.join("results.json").exists(), "--rrd {name}: the run ran");
    }
    assert_eq!(std::fs::read(&scen).unwrap(), before);
    // A recording beside them is fine.
    let o = pcmm(
        &[
            "run",
            s(&scen),
            "--out",
            s(&out),
            "--rrd",
            s(&out.join("run.rrd")),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// `identify x/touches.csv --out x` would replace the results.json of the run that wrote the
/// touches (its Monte-Carlo figures lost): refused, naming both; into another folder it runs.
/// An output over the touches file itself is refused too.
#[test]
fn identify_never_replaces_the_outputs_of_the_run_it_reads() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenario_copy(tmp.path());
    let x = tmp.path().join("x");
    let o = pcmm(&["run", s(&scen), "--out", s(&x)], &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    let results = std::fs::read(x.join("results.json")).unwrap();
    let touches = x.join("touches.csv");
    let o = pcmm(
        &["identify", s(&touches), "--scenario", s(&scen), "--out", s(&x)],
        &root(),
    );
    refused_naming(&o, &x.join("results.json"), &touches);
    assert_eq!(std::fs::read(x.join("results.json")).unwrap(), results);
    let y = tmp.path().join("y");
    let o = pcmm(
        &["identify", s(&touches), "--scenario", s(&scen), "--out", s(&y)],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    // A touches file named results.json in the output folder: identify would write over it.
    let z = tmp.path().join("z");
    std::fs::create_dir_all(&z).unwrap();
    std::fs::copy(&touches, z.join("results.json")).unwrap();
    let o = pcmm(
        &[
            "identify",
            s(&z.join("results.json")),
            "--scenario",
            s(&scen),
            "--out",
            s(&z),
        ],
        &root(),
    );
    refused_naming(&o, &z.join("results.json"), &z.join("results.json"));
}

/// `twin check --rrd` over the URDF or the scenario it reads is refused.
#[test]
fn twin_check_never_writes_over_its_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = tmp.path().join("m.urdf");
    std::fs::copy(root().join("urdf/pcmm.urdf"), &urdf).unwrap();
    let before = std::fs::read(&urdf).unwrap();
    let o = pcmm(&["twin", "check", "--urdf", s(&urdf), "--rrd", s(&urdf)], &root());
    refused_naming(&o, &urdf, &urdf);
    assert_eq!(std::fs::read(&urdf).unwrap(), before);
}

/// `serve --rrd` over the scenario or the calibration it reads is refused before it listens
/// (a server runs until it is stopped: the test stops one that did not refuse).
#[test]
fn serve_never_records_over_its_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenario_copy(tmp.path());
    let out = tmp.path().join("cal");
    let o = pcmm(&["run", s(&scen), "--out", s(&out)], &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cal = out.join("results.json");
    let serve = |extra: &[&str], rrd: &Path| {
        let mut args = vec!["serve", s(&scen), "--listen", "127.0.0.1:0", "--rrd", s(rrd)];
        args.extend_from_slice(extra);
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pcmm"))
            .args(&args)
            .current_dir(root())
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        for _ in 0..200 {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
        }
        child.wait_with_output().unwrap()
    };
    for (extra, input) in [(vec![], &scen), (vec!["--calibration", s(&cal)], &cal)] {
        let before = std::fs::read(input).unwrap();
        let o = serve(&extra, input);
        refused_naming(&o, input, input);
        assert!(text(&o.stdout).is_empty(), "it listened: {}", text(&o.stdout));
        assert_eq!(
            &std::fs::read(input).unwrap(),
            &before,
            "{} was written",
            input.display()
        );
    }
}
