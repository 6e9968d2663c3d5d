//! Whole-file writes that no reader sees half done. Two runs into one output folder, or a
//! viewer reading `results.json` while a run rewrites it, see the old file or the new one,
//! never a mix or a truncated file: the bytes go to a temporary file in the same folder (so on
//! the same file system), which is then renamed over the target — an atomic replacement on
//! POSIX systems, and a replacing move on Windows.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Numbers the temporary files of this process (with the process id: unique on the machine).
static NEXT: AtomicU64 = AtomicU64::new(0);

/// Write `bytes` to `path` atomically: to `.<name>.<pid>.<n>.tmp` beside it, flushed to disk,
/// then renamed over `path`. On any error the temporary file is removed and `path` is left as
/// it was. The new file has the permissions a new file gets (as with [`std::fs::write`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: not a file name", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (tmp, mut file) = create_temp(dir, &name.to_string_lossy())?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    let result = written.and_then(|()| fs::rename(&tmp, path));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// A new temporary file in `dir` for the target `name` (never one that exists already).
fn create_temp(dir: &Path, name: &str) -> io::Result<(PathBuf, File)> {
    loop {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            // Left by a killed process of the same id: take the next number.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
}

/// Whether `name` is one of [`write_atomic`]'s temporary files (`.<name>.<pid>.<n>.tmp`).
fn is_temp_name(name: &str) -> bool {
    let Some(stem) = name.strip_prefix('.').and_then(|s| s.strip_suffix(".tmp")) else {
        return false;
    };
    let mut fields = stem.rsplitn(3, '.');
    let digits = |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
    digits(fields.next()) && digits(fields.next()) && fields.next().is_some_and(|n| !n.is_empty())
}

/// Remove the temporary files of [`write_atomic`] that a killed process left in `dir` (a write
/// cut by Ctrl-C or a kill between the temporary file and its rename). Only for a folder no
/// other writer uses at the time (an output folder under its lock). What cannot be removed
/// stays (it is never read).
pub(crate) fn remove_stale_temps(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        if name.to_str().is_some_and(is_temp_name) && e.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_and_replaces_the_whole_file_and_leaves_no_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("results.json");
        write_atomic(&p, b"first, longer contents").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"first, longer contents");
        write_atomic(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert_eq!(names(tmp.path()), ["results.json"]);
    }

    /// A write that fails removes its temporary file and leaves the target as it was.
    #[test]
    fn a_failed_write_removes_its_temporary_and_keeps_the_target() {
        let tmp = tempfile::tempdir().unwrap();
        // The rename fails: the target is a non-empty folder.
        let target = tmp.path().join("touches.csv");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"x").unwrap();
        assert!(write_atomic(&target, b"data").is_err());
        assert_eq!(names(tmp.path()), ["touches.csv"]);
        assert_eq!(names(&target), ["keep"]);
        // No folder to write in: an error, nothing made.
        assert!(write_atomic(&tmp.path().join("missing/results.json"), b"data").is_err());
        assert_eq!(names(tmp.path()), ["touches.csv"]);
    }

    /// A temporary file left by a killed write is removed; files of other names, even close
    /// ones, stay.
    #[test]
    fn stale_temporaries_are_removed_and_nothing_else() {
        let tmp = tempfile::tempdir().unwrap();
        let keep = [
            "summary.json",
            ".pcmm.lock",
            ".summary.json.tmp",
            ".summary.json.12.tmp",
            ".summary.json.x.3.tmp",
            "summary.json.12.3.tmp",
        ];
        for n in keep {
            fs::write(tmp.path().join(n), b"x").unwrap();
        }
        fs::write(tmp.path().join(".summary.json.4242.7.tmp"), b"partial").unwrap();
        fs::write(tmp.path().join(".touches.csv.1.0.tmp"), b"partial").unwrap();
        remove_stale_temps(tmp.path());
        let mut want: Vec<String> = keep.iter().map(|s| (*s).to_string()).collect();
        want.sort();
        assert_eq!(names(tmp.path()), want);
    }

    /// While one thread rewrites a file again and again, a reader sees a whole version each
    /// time it finds the file (with `fs::write`, which truncates and then writes, it sees
    /// empty and partial files).
    #[test]
    fn a_reader_never_sees_a_partial_file() {
        const LEN: usize = 4 << 20;
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("results.json");
        write_atomic(&p, &vec![b'a'; LEN]).unwrap();
        let done = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| {
                for i in 0..40 {
                    let fill = if i % 2 == 0 { b'b' } else { b'a' };
                    write_atomic(&p, &vec![fill; LEN]).unwrap();
                }
                done.store(true, Ordering::SeqCst);
            });
            let mut reads = 0;
            while !done.load(Ordering::SeqCst) {
                let bytes = fs::read(&p).expect("the target always exists");
                assert_eq!(bytes.len(), LEN, "a partial file after {reads} reads");
                assert!(bytes.iter().all(|&b| b == bytes[0]), "a mixed file");
                reads += 1;
            }
        });
        assert_eq!(names(tmp.path()), ["results.json"]);
    }
}
