//! The CLI's output-path check (`check_writes`: may a command that reads these files write
//! those?) on a small real file tree made from the input: files, folders, symbolic links (some
//! dangling) and hard links, and paths spelt with `.`, `..` and links. No panic; and the answer
//! is checked against the file system itself: when the writes are allowed, writing every
//! output (as a command would, creating its folder) leaves every input as it was and every
//! output holding its own bytes; when they are refused as one file, writing through the two
//! paths shows they are one. Everything happens inside a scratch folder of this process, and
//! no path can climb out of it (a path whose `..` would is skipped, and links only point down).
#![no_main]

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use libfuzzer_sys::fuzz_target;
use pcmm::loader::outdir::OUTPUT_FILES;
use pcmm::loader::{FileUse, OutputError, check_writes};

/// Path components the input chooses from.
const PARTS: &[&str] = &[
    "a",
    "b",
    "s.toml",
    "touches.csv",
    "results.json",
    ".",
    "..",
    "l",
    "m",
    "h",
];
/// Folders of the tree and link targets (relative to the scratch root, all below it).
const DIRS: &[&str] = &["a", "b", "a/b"];
const FILES: &[&str] = &[
    "s.toml",
    "a/touches.csv",
    "a/results.json",
    "b/s.toml",
    "a/b/touches.csv",
];

static NEXT: AtomicU64 = AtomicU64::new(0);

fn scratch() -> PathBuf {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    // A memory file system when there is one (some 30 times the inputs per second).
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    base.join(format!("pcmm-fuzz-output-paths-{}", std::process::id()))
        .join("deep")
        .join("down")
        .join(n.to_string())
}

/// A relative path of up to 4 components from `bytes`, or `None` when its `..` would climb
/// above the root.
fn path_from(bytes: &[u8]) -> Option<PathBuf> {
    let len = usize::from(bytes.first()? % 4) + 1;
    let mut p = PathBuf::new();
    let mut depth: i32 = 0;
    for &b in bytes.iter().skip(1).take(len) {
        let part = PARTS[usize::from(b) % PARTS.len()];
        depth += match part {
            "." => 0,
            ".." => -1,
            _ => 1,
        };
        if depth < 0 {
            return None;
        }
        p.push(part);
    }
    Some(p)
}

fn write_through(path: &Path, bytes: &[u8]) -> bool {
    path.parent().is_none_or(|d| fs::create_dir_all(d).is_ok()) && fs::write(path, bytes).is_ok()
}

fuzz_target!(|data: &[u8]| {
    let Some((&setup, rest)) = data.split_first() else {
        return;
    };
    let root = scratch();
    if fs::create_dir_all(&root).is_err() {
        return;
    }
    for d in DIRS {
        let _ = fs::create_dir_all(root.join(d));
    }
    for (k, f) in FILES.iter().enumerate() {
        let _ = fs::write(root.join(f), format!("input {k}"));
    }
    // Links at the root, pointing down: `l` to a folder, `m` to a file or nowhere, `h` a hard
    // link to a file.
    let l_target = DIRS[usize::from(setup & 3) % DIRS.len()];
    let _ = std::os::unix::fs::symlink(root.join(l_target), root.join("l"));
    let m_target = if setup & 4 == 0 { "s.toml" } else { "a/b/none.csv" };
    let _ = std::os::unix::fs::symlink(root.join(m_target), root.join("m"));
    let h_target = FILES[usize::from(setup >> 3) % FILES.len()];
    let _ = fs::hard_link(root.join(h_target), root.join("h"));

    // Paths: 5 bytes each; the first bit of each path's first byte says input or output.
    let mut inputs = Vec::new();
    let mut outputs = Vec::new();
    for chunk in rest.chunks(5).take(6) {
        let Some(rel) = path_from(chunk) else {
            continue;
        };
        let path = root.join(&rel);
        if chunk[0] & 0x80 == 0 {
            // An input is a file that exists.
            if fs::metadata(&path).is_ok_and(|m| m.is_file()) {
                inputs.push(FileUse::new(format!("input {}", inputs.len()), path));
            }
        } else {
            outputs.push(FileUse::new(format!("output {}", outputs.len()), path));
        }
    }
    let before: Vec<Option<Vec<u8>>> = inputs.iter().map(|i| fs::read(&i.path).ok()).collect();
    match check_writes(&inputs, &outputs) {
        Ok(()) => {
            let mut written = Vec::new();
            for (k, o) in outputs.iter().enumerate() {
                let bytes = format!("output {k} of a pcmm command");
                if write_through(&o.path, bytes.as_bytes()) {
                    written.push((o, bytes));
                }
            }
            for (i, b) in inputs.iter().zip(&before) {
                assert_eq!(
                    &fs::read(&i.path).ok(),
                    b,
                    "allowed, but {} was written over",
                    i.path.display()
                );
            }
            for (o, bytes) in &written {
                assert_eq!(
                    fs::read(&o.path).ok().as_deref(),
                    Some(bytes.as_bytes()),
                    "allowed, but {} was written over by another output",
                    o.path.display()
                );
            }
        }
        Err(OutputError::OverInput { output, input, .. }) => {
            if write_through(&output, b"marker") {
                assert_eq!(
                    fs::read(&input).ok().as_deref(),
                    Some(&b"marker"[..]),
                    "refused, but {} is not {}",
                    output.display(),
                    input.display()
                );
            }
        }
        Err(OutputError::SameOutput { first, second, .. }) => {
            if write_through(&first, b"first") && write_through(&second, b"second") {
                assert_eq!(
                    fs::read(&first).ok().as_deref(),
                    Some(&b"second"[..]),
                    "refused, but {} and {} are two files",
                    first.display(),
                    second.display()
                );
            }
        }
        Err(OutputError::ReplacesRunOutput { output, input, .. }) => {
            let name = input.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            let resolved_name = fs::canonicalize(&input)
                .ok()
                .and_then(|p| p.file_name().and_then(|n| n.to_str()).map(str::to_string))
                .unwrap_or_default();
            assert!(
                OUTPUT_FILES.contains(&name) || OUTPUT_FILES.contains(&resolved_name.as_str()),
                "{name}"
            );
            // As the command would reach it: after creating its folder.
            if let Some(d) = output.parent() {
                let _ = fs::create_dir_all(d);
            }
            assert!(
                fs::metadata(&output).is_ok_and(|m| m.is_file()),
                "refused over {}, which is no file",
                output.display()
            );
        }
        Err(e) => panic!("unexpected refusal: {e}"),
    }
    let _ = fs::remove_dir_all(&root);
});
