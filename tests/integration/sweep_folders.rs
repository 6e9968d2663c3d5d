//! Sweep folders: the lock every writer takes, no litter after a kill, and a manifest that
//! identifies the grid (not the scenario file's bytes), so that only a real change blocks a
//! resume, and the refusal says what to do.

use std::path::Path;

use crate::harness::{pcmm, root, shipped, text};

/// The study scenario with its `[sweep]` replaced by a small analytic grid.
fn small_study(dir: &Path) -> std::path::PathBuf {
    let t = std::fs::read_to_string(shipped("backlash_study.toml")).unwrap();
    let head = &t[..t.find("[sweep]").unwrap()];
    let p = dir.join("study.toml");
    std::fs::write(&p, format!("{head}[sweep]\nbacklash_um = [0, 5]\nrepeats = 2\n")).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn sweep(scen: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sweep", s(scen), "--out", s(out)];
    args.extend(extra);
    pcmm(&args, &root())
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn busy(o: &std::process::Output, dir: &Path) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("another pcmm run is writing to {}", dir.display())),
        "{err}"
    );
}

/// Issue 19.8: two sweeps into one `--out` both ran every task (records twice). While a
/// folder is held (by a sweep, a run, or anything holding its lock) a sweep, a shard and a
/// merge into it are refused, naming it, and write nothing; a real second sweep started while
/// the first runs is refused and the first's records hold each task once.
#[test]
fn a_sweep_takes_the_folder_lock() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = small_study(tmp.path());
    let out = tmp.path().join("x");
    std::fs::create_dir_all(&out).unwrap();
    let held = std::fs::File::create(out.join(".pcmm.lock")).unwrap();
    held.lock().unwrap();
    busy(&sweep(&scen, &out, &[]), &out);
    assert_eq!(names(&out), [".pcmm.lock"]);
    let shard = out.join("shard-0-of-2");
    std::fs::create_dir_all(&shard).unwrap();
    let held_shard = std::fs::File::create(shard.join(".pcmm.lock")).unwrap();
    held_shard.lock().unwrap();
    busy(&sweep(&scen, &out, &["--shard", "0/2"]), &shard);
    assert_eq!(names(&shard), [".pcmm.lock"]);
    drop(held_shard);
    // Both shards done, the merge into the held folder refused.
    for k in ["0/2", "1/2"] {
        assert!(sweep(&scen, &out, &["--shard", k]).status.success());
    }
    let o = pcmm(
        &["merge", s(&shard), s(&out.join("shard-1-of-2")), "--out", s(&out)],
        &root(),
    );
    busy(&o, &out);
    drop(held);
    // A sweep running (2000 analytic tasks on one thread: many seconds) holds its folder.
    let big = tmp.path().join("big.toml");
    let t = std::fs::read_to_string(&scen).unwrap();
    std::fs::write(&big, t.replace("repeats = 2\n", "repeats = 1000\n")).unwrap();
    let y = tmp.path().join("y");
    let mut first = std::process::Command::new(env!("CARGO_BIN_EXE_pcmm"))
        .args(["sweep", s(&big), "--out", s(&y), "--jobs", "1"])
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let records = y.join("records.jsonl");
    let t0 = std::time::Instant::now();
    while std::fs::read(&records).map_or(0, |b| b.len()) == 0 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = sweep(&big, &y, &["--jobs", "1"]);
    let running = first.try_wait().unwrap().is_none();
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(
        running,
        "the first sweep ended before the second started: a larger grid needed"
    );
    busy(&second, &y);
    // Each record once.
    let text = std::fs::read_to_string(&records).unwrap();
    let mut keys: Vec<(u64, u64)> = text
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["point"].as_u64().unwrap(), v["repeat"].as_u64().unwrap())
        })
        .collect();
    let n = keys.len();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), n, "a task recorded twice");
}

/// Issue 19.9: a write cut by Ctrl-C left `.summary.json.<pid>.<n>.tmp` forever. The next
/// sweep or run into the folder removes such files (and nothing else).
#[test]
fn dead_temporary_files_are_removed() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = small_study(tmp.path());
    let out = tmp.path().join("x");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".summary.json.4242.0.tmp"), b"partial").unwrap();
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    assert!(sweep(&scen, &out, &[]).status.success());
    let left = names(&out);
    assert!(!left.iter().any(|n| n.ends_with(".tmp")), "{left:?}");
    assert!(left.contains(&"notes.txt".to_string()), "{left:?}");
    let r = tmp.path().join("r");
    std::fs::create_dir_all(&r).unwrap();
    std::fs::write(r.join(".results.json.77.3.tmp"), b"partial").unwrap();
    let o = pcmm(
        &["run", s(&shipped("paper_table3.toml")), "--out", s(&r)],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        names(&r),
        [".pcmm.lock", "results.json", "touches.csv", "touches.csv.sha256"]
    );
}

/// Issue 19.9: a manifest written by a sweep that recorded no task (it failed at start) made
/// the fixed rerun refuse; a comment edit made a resume refuse; the refusal said nothing of
/// what to do. Now: a folder with no records takes the new sweep; a comment, blank lines or
/// key order change nothing (the sweep resumes, running no task); a changed value is refused
/// naming the folder and saying to give another --out or remove the folder.
#[test]
fn the_manifest_identifies_the_grid_not_the_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = small_study(tmp.path());
    let out = tmp.path().join("x");
    let original = std::fs::read_to_string(&scen).unwrap();
    // Another sweep's manifest, no task recorded: replaced.
    std::fs::write(&scen, original.replace("seed = 9", "seed = 10")).unwrap();
    assert!(original.contains("seed = 9"));
    assert!(sweep(&scen, &out, &[]).status.success());
    std::fs::remove_file(out.join("records.jsonl")).unwrap();
    std::fs::write(&scen, &original).unwrap();
    let o = sweep(&scen, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("4 tasks run now, 0 found done"),
        "{}",
        text(&o.stdout)
    );
    // Comments and layout: resumed, nothing run.
    let edited = format!("# a note\n\n{}\n# the end\n", original.replace(" = ", "   =   "));
    std::fs::write(&scen, &edited).unwrap();
    let o = sweep(&scen, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("0 tasks run now, 4 found done"),
        "{}",
        text(&o.stdout)
    );
    // A value: refused, saying what to do.
    for changed in [
        original.replace("seed = 9", "seed = 11"),
        original.replace("rod_length_mm = [290.20", "rod_length_mm = [290.25"),
        original.replace("repeats = 2", "repeats = 3"),
    ] {
        assert_ne!(changed, original);
        std::fs::write(&scen, &changed).unwrap();
        let o = sweep(&scen, &out, &[]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("{} belongs to another sweep", out.display())),
            "{err}"
        );
        assert!(err.contains("another --out") && err.contains("remove"), "{err}");
    }
}
