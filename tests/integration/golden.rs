//! Golden outputs: what every shipped scenario writes, byte for byte, against the copies in
//! `tests/golden/`.
//!
//! `pcmm run` of each shipped scenario (its `results.json` and `touches.csv`) and the backlash
//! study's `--quick` sweep (`sweep.csv`, `summary.json`, `summary.md`, the SVG plots, and the
//! PNG plots' pixels) must not change unless the change is meant: a refactoring leaves every
//! byte as it was. Only the provenance differs from build to build (the git commit the binary
//! was built from, in the sweep files and the plots' metadata); it is masked before comparing.
//! A PNG is compared by the SHA-256 of its decoded pixels (its text chunk holds the
//! provenance), listed in `png-pixels.sha256`.
//!
//! When numbers are meant to change, regenerate the copies with
//! `PCMM_UPDATE_GOLDEN=1 cargo test --release --test integration golden` and commit them
//! together with the change, saying in the commit which numbers changed and why.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::harness::{pcmm, root, text};

fn golden_dir(name: &str) -> PathBuf {
    root().join("tests").join("golden").join(name)
}

fn updating() -> bool {
    std::env::var_os("PCMM_UPDATE_GOLDEN").is_some_and(|v| v == "1")
}

/// `bytes` with every 40-hex-digit git commit replaced by `<commit>`, so that outputs of
/// binaries built from different commits compare equal when nothing else differs.
fn mask_commits(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let run = bytes[i..].iter().take_while(|b| b.is_ascii_hexdigit()).count();
        let boundary_before = i == 0 || !bytes[i - 1].is_ascii_alphanumeric();
        let boundary_after = bytes.get(i + run).is_none_or(|b| !b.is_ascii_alphanumeric());
        if run == 40 && boundary_before && boundary_after {
            out.extend_from_slice(b"<commit>");
            i += run;
        } else if run > 0 {
            out.extend_from_slice(&bytes[i..i + run]);
            i += run;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    out
}

/// SHA-256 (hex) of the decoded pixels of a PNG, with its size and colour type.
fn png_pixels_sha256(path: &Path) -> String {
    use sha2::Digest;
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let mut h = sha2::Sha256::new();
    h.update(format!(
        "{}x{} {:?} {:?}\n",
        info.width, info.height, info.color_type, info.bit_depth
    ));
    h.update(&buf[..info.buffer_size()]);
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Compare the files `names` of `out` (and the PNG pixels of `pngs`) with the golden folder
/// `name`, or write them there when updating. Every difference is collected before failing.
fn check(name: &str, out: &Path, names: &[String], pngs: &[String]) {
    let dir = golden_dir(name);
    let mut files: BTreeMap<String, Vec<u8>> = names
        .iter()
        .map(|n| (n.clone(), mask_commits(&std::fs::read(out.join(n)).unwrap())))
        .collect();
    if !pngs.is_empty() {
        let list: String = pngs
            .iter()
            .map(|n| format!("{}  {n}\n", png_pixels_sha256(&out.join(n))))
            .collect();
        files.insert("png-pixels.sha256".into(), list.into_bytes());
    }
    if updating() {
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        std::fs::create_dir_all(&dir).unwrap();
        for (n, b) in &files {
            std::fs::write(dir.join(n), b).unwrap();
        }
        return;
    }
    let mut expected: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e} (PCMM_UPDATE_GOLDEN=1 writes it)", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    expected.sort();
    let got: Vec<String> = files.keys().cloned().collect();
    let mut problems = Vec::new();
    if expected != got {
        problems.push(format!("files: golden {expected:?}, written {got:?}"));
    }
    for (n, b) in &files {
        let Ok(g) = std::fs::read(dir.join(n)) else {
            continue;
        };
        if &g != b {
            let (gt, bt) = (text(&g), text(b));
            let line = gt
                .lines()
                .zip(bt.lines())
                .position(|(x, y)| x != y)
                .unwrap_or_else(|| gt.lines().count().min(bt.lines().count()));
            problems.push(format!(
                "{n} differs from {} from line {}:\n  golden:  {}\n  written: {}",
                dir.join(n).display(),
                line + 1,
                gt.lines().nth(line).unwrap_or("<end>"),
                bt.lines().nth(line).unwrap_or("<end>"),
            ));
        }
    }
    assert!(problems.is_empty(), "{name}:\n{}", problems.join("\n"));
}

/// `pcmm run` of a shipped scenario into a scratch folder, from the repository root (where the
/// scenarios' URDF path points); every exit status but 2 is a finished run (1: a case whose
/// reported fit did not converge, which is an output too).
fn run_shipped(file: &str) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let scenario = format!("scenarios/{file}");
    let o = pcmm(&["run", &scenario, "--out", out.to_str().unwrap()], &root());
    assert_ne!(o.status.code(), Some(2), "{file}: {}", text(&o.stderr));
    tmp
}

fn check_run(stem: &str) {
    let tmp = run_shipped(&format!("{stem}.toml"));
    let files = ["results.json".to_string(), "touches.csv".to_string()];
    check(stem, &tmp.path().join("out"), &files, &[]);
}

#[test]
fn golden_paper_table2() {
    check_run("paper_table2");
}

#[test]
fn golden_paper_table3() {
    check_run("paper_table3");
}

#[test]
fn golden_paper_table1_analytic() {
    check_run("paper_table1_analytic");
}

#[test]
fn golden_paper_table1_physics() {
    check_run("paper_table1_physics");
}

#[test]
fn golden_backlash_study_quick_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = pcmm(
        &[
            "sweep",
            "scenarios/backlash_study.toml",
            "--quick",
            "--out",
            out.to_str().unwrap(),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mut names = Vec::new();
    let mut pngs = Vec::new();
    for e in std::fs::read_dir(&out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        // The records, the manifest and the wall times are the sweep's bookkeeping, not its
        // results (records.jsonl's order follows the threads' finishing order).
        if ["records.jsonl", "manifest.json", "timing.json", ".pcmm.lock"].contains(&n.as_str()) {
            continue;
        }
        if n.ends_with(".png") {
            pngs.push(n);
        } else {
            names.push(n);
        }
    }
    names.sort();
    pngs.sort();
    assert!(
        names.contains(&"sweep.csv".to_string()) && !pngs.is_empty(),
        "{names:?}"
    );
    check("backlash_study-quick", &out, &names, &pngs);
}

#[test]
fn commit_masking_replaces_only_whole_40_digit_hex_words() {
    let c = "0123456789abcdef0123456789abcdef01234567";
    let s = format!("commit {c}), x{c} {c}0 {c}");
    assert_eq!(
        text(&mask_commits(s.as_bytes())),
        format!("commit <commit>), x{c} {c}0 <commit>")
    );
}
