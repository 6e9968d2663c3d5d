//! Output folders and what a command may write. Every command that writes files declares them
//! up front, with the files it reads, and [`check_writes`] decides before any work whether the
//! writes may happen: never over a file the command reads, never one output over another of
//! the same command, never over the other outputs of the earlier run an input comes from (an
//! `identify x/touches.csv --out x` would replace that run's `results.json`). Paths are compared
//! as the file system resolves them: `./`, `..`, symbolic links (dangling ones too: a write
//! follows them) and hard links name one file however they are spelt.
//!
//! The folder itself is held by an exclusive lock ([`OutDir`]) while a command writes into it,
//! whichever command it is (`run`, `identify`, `sweep`, `merge`): two of them into one folder
//! would leave files of both side by side. Temporary files that a killed write left in it are
//! removed when the folder is opened.

use std::ffi::OsStr;
use std::fs;
use std::path::{Component, Path, PathBuf};

use thiserror::Error;

/// The lock file of an output folder.
pub const LOCK_FILE: &str = ".pcmm.lock";

/// Every file name a pcmm command writes into an output folder (the lock aside): an input of
/// one of these names comes from an earlier run, whose other files in its folder must not be
/// replaced by a command that reads it.
pub const OUTPUT_FILES: &[&str] = &[
    "results.json",
    "touches.csv",
    "touches.csv.sha256",
    "lab_touches.csv",
    "manifest.json",
    "records.jsonl",
    "sweep.csv",
    "summary.json",
    "summary.md",
    "timing.json",
];

/// A file a command reads or writes, with what it is to the command (`the scenario`, `--rrd`).
/// A written file's name may be a pattern `*.ext` (every such name in its folder).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileUse {
    /// What the file is, for messages.
    pub role: String,
    /// Its path, as given.
    pub path: PathBuf,
}

impl FileUse {
    /// The file `path`, which is `role` to the command.
    pub fn new(role: impl Into<String>, path: impl Into<PathBuf>) -> Self {
        Self {
            role: role.into(),
            path: path.into(),
        }
    }
}

/// An output folder or file that cannot be made, or may not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The folder cannot be created.
    #[error("cannot create output folder {}", .dir.display())]
    CreateDir {
        /// The folder.
        dir: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The lock file cannot be created.
    #[error("cannot create {}", .path.display())]
    CreateLock {
        /// The lock file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The lock cannot be taken.
    #[error("cannot lock {}", .path.display())]
    Lock {
        /// The lock file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Another run holds the folder.
    #[error(
        "another pcmm run is writing to {} (its files and this run's would mix): wait for it to end, or give this run another --out",
        .dir.display()
    )]
    Busy {
        /// The folder.
        dir: PathBuf,
    },
    /// An output is a file the command reads.
    #[error(
        "{} ({output_role}) would write over {} ({input_role}), which this command reads: give another path",
        .output.display(), .input.display()
    )]
    OverInput {
        /// The output.
        output: PathBuf,
        /// What it is.
        output_role: String,
        /// The input it would destroy.
        input: PathBuf,
        /// What that is.
        input_role: String,
    },
    /// Two outputs of the command are one file.
    #[error(
        "{} ({first_role}) and {} ({second_role}) are one file: the command would write one over the other; give another path",
        .first.display(), .second.display()
    )]
    SameOutput {
        /// One output.
        first: PathBuf,
        /// What it is.
        first_role: String,
        /// The other.
        second: PathBuf,
        /// What that is.
        second_role: String,
    },
    /// An output would replace a file of the earlier run an input comes from.
    #[error(
        "{} ({output_role}) would replace a file of the earlier run that wrote {}, which this command reads (that run's results would be lost): give another --out, or move the file away",
        .output.display(), .input.display()
    )]
    ReplacesRunOutput {
        /// The output.
        output: PathBuf,
        /// What it is.
        output_role: String,
        /// The input, an output of that run.
        input: PathBuf,
    },
    /// A write of a file the command did not declare (a defect of the command).
    #[error("{}: not one of the files this command declared", .path.display())]
    Undeclared {
        /// The file.
        path: PathBuf,
    },
    /// A file cannot be written.
    #[error("cannot write {}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A report cannot be serialised (not expected: the report types are plain data).
    #[error("cannot serialise {what}: {message}")]
    Serialise {
        /// What.
        what: String,
        /// The serialiser's message.
        message: String,
    },
}

/// A path as the file system resolves it: its folder (symbolic links followed, `.` and `..`
/// applied), its name (or `*.ext` pattern), and the file's identity when it exists; or
/// nowhere, when it goes on past a file (no write reaches it, so it is no other path's file).
#[derive(Debug)]
struct Resolved {
    dir: PathBuf,
    name: std::ffi::OsString,
    file: Option<(u64, u64)>,
    nowhere: bool,
}

impl Resolved {
    fn nowhere() -> Self {
        Self {
            dir: PathBuf::new(),
            name: std::ffi::OsString::new(),
            file: None,
            nowhere: true,
        }
    }
}

/// The longest existing ancestor of `path`, canonical, then the rest applied lexically (a
/// folder that does not exist has no links to follow; a write creates it first, so its `..`
/// is its parent), and again while that climbed; a dangling symbolic link is followed to its
/// target, as a write would follow it. `None` when the path goes on past an existing file
/// (`a/results.json/../touches.csv`): the kernel resolves no such path (ENOTDIR), so it names
/// no file and a write to it fails.
fn resolve_path(path: &Path) -> Option<PathBuf> {
    let mut path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    // Bounded as the kernel bounds link chains (ELOOP after 40).
    for _ in 0..40 {
        let comps: Vec<Component> = path.components().collect();
        let mut relinked = None;
        for k in (0..=comps.len()).rev() {
            let prefix: PathBuf = comps[..k].iter().collect();
            if let Ok(base) = prefix.canonicalize() {
                if k < comps.len() && !base.is_dir() {
                    return None;
                }
                let mut out = base;
                let mut climbed = false;
                for c in &comps[k..] {
                    match c {
                        Component::ParentDir => {
                            out.pop();
                            climbed = true;
                        }
                        Component::Normal(n) => out.push(n),
                        _ => {}
                    }
                }
                // A `..` out of a folder still to be made can land among existing ones again
                // (`new/../link/x`): resolve the result once more (it has fewer `..`).
                if !climbed {
                    return Some(out);
                }
                relinked = Some(out);
                break;
            }
            let dangling = fs::symlink_metadata(&prefix).is_ok_and(|m| m.file_type().is_symlink());
            if dangling && let Ok(target) = fs::read_link(&prefix) {
                let parent = prefix.parent().map_or_else(PathBuf::new, Path::to_path_buf);
                let mut next = parent.join(target);
                next.extend(&comps[k..]);
                relinked = Some(next);
                break;
            }
        }
        match relinked {
            Some(next) => path = next,
            None => return Some(path),
        }
    }
    Some(path)
}

fn file_id(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        // Files only: a folder is never an input, and cannot be written over as a file.
        fs::metadata(path)
            .ok()
            .filter(fs::Metadata::is_file)
            .map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

fn spelt_as_folder(path: &Path) -> bool {
    let raw = path.as_os_str().as_encoded_bytes();
    raw.ends_with(b"/") || raw.ends_with(b"/.") || raw.ends_with(b"/..") || raw == b"." || raw == b".."
}

fn resolve(path: &Path) -> Resolved {
    let name = path.file_name().map(OsStr::to_os_string);
    match name.filter(|n| n.to_string_lossy().starts_with("*.")) {
        Some(pattern) => match resolve_path(path.parent().unwrap_or(Path::new("."))) {
            Some(dir) => Resolved {
                dir,
                name: pattern,
                file: None,
                nowhere: false,
            },
            None => Resolved::nowhere(),
        },
        None => {
            let Some(full) = resolve_path(path) else {
                return Resolved::nowhere();
            };
            Resolved {
                dir: full.parent().map_or_else(PathBuf::new, Path::to_path_buf),
                name: full.file_name().map(OsStr::to_os_string).unwrap_or_default(),
                // A path spelt as a folder (`results.json/.`, `x/`, `x/..`) is no file (the
                // components drop a trailing `.` and `/`; the kernel does not). Otherwise the
                // file the resolved path names, also through folders a write will create
                // first (`x/new/../touches.csv` is `x/touches.csv` once `x/new` exists).
                file: (!spelt_as_folder(path)).then(|| file_id(&full)).flatten(),
                nowhere: false,
            }
        }
    }
}

impl Resolved {
    fn pattern(&self) -> Option<String> {
        let n = self.name.to_string_lossy();
        n.strip_prefix('*').map(str::to_string)
    }

    /// Whether `self` and `other` can be one file.
    fn same(&self, other: &Self) -> bool {
        if self.nowhere || other.nowhere {
            return false;
        }
        match (self.pattern(), other.pattern()) {
            (Some(a), Some(b)) => self.dir == other.dir && a == b,
            (Some(ext), None) => self.dir == other.dir && other.name.to_string_lossy().ends_with(&ext),
            (None, Some(ext)) => self.dir == other.dir && self.name.to_string_lossy().ends_with(&ext),
            (None, None) => {
                (self.dir == other.dir && self.name == other.name)
                    || self.file.is_some() && self.file == other.file
            }
        }
    }
}

/// Whether a command that reads `inputs` may write `outputs` (the one place that decides it):
/// refused when an output is an input, when two outputs are one file, or when an output would
/// replace an existing file in the folder of an input that an earlier pcmm run wrote (an input
/// named as one of [`OUTPUT_FILES`]); the lock file is exempt from the last. Each refusal names
/// both paths.
pub fn check_writes(inputs: &[FileUse], outputs: &[FileUse]) -> Result<(), OutputError> {
    let ins: Vec<Resolved> = inputs.iter().map(|f| resolve(&f.path)).collect();
    let outs: Vec<Resolved> = outputs.iter().map(|f| resolve(&f.path)).collect();
    for (o, ro) in outputs.iter().zip(&outs) {
        for (i, ri) in inputs.iter().zip(&ins) {
            if ro.same(ri) {
                return Err(OutputError::OverInput {
                    output: o.path.clone(),
                    output_role: o.role.clone(),
                    input: i.path.clone(),
                    input_role: i.role.clone(),
                });
            }
        }
    }
    for (k, (a, ra)) in outputs.iter().zip(&outs).enumerate() {
        for (b, rb) in outputs.iter().zip(&outs).skip(k + 1) {
            if ra.same(rb) {
                return Err(OutputError::SameOutput {
                    first: a.path.clone(),
                    first_role: a.role.clone(),
                    second: b.path.clone(),
                    second_role: b.role.clone(),
                });
            }
        }
    }
    for (i, ri) in inputs.iter().zip(&ins) {
        if !OUTPUT_FILES.iter().any(|n| ri.name == OsStr::new(n)) {
            continue;
        }
        for (o, ro) in outputs.iter().zip(&outs) {
            let exists = ro.file.is_some()
                || ro.pattern().is_some_and(|ext| {
                    fs::read_dir(&ro.dir).is_ok_and(|rd| {
                        rd.flatten()
                            .any(|e| e.file_name().to_string_lossy().ends_with(&ext))
                    })
                });
            if !ro.nowhere && ro.dir == ri.dir && ro.name != OsStr::new(LOCK_FILE) && exists {
                return Err(OutputError::ReplacesRunOutput {
                    output: o.path.clone(),
                    output_role: o.role.clone(),
                    input: i.path.clone(),
                });
            }
        }
    }
    Ok(())
}

/// What a command writes into its output folder and elsewhere, and what it reads.
#[derive(Debug, Clone, Default)]
pub struct Writes {
    /// The file names it writes in the folder (`*.ext`: every such name); the lock is added.
    pub files: Vec<String>,
    /// The files it reads.
    pub inputs: Vec<FileUse>,
    /// What it writes outside the folder's files (a `--rrd` recording).
    pub others: Vec<FileUse>,
}

/// An output folder, created, with an exclusive lock on it held while this value lives: two
/// runs into one folder would otherwise leave files of different runs side by side (each
/// whole, but `results.json` of one and `touches.csv` of the other). The lock is the
/// operating system's (released when the process ends, however it ends) on `.pcmm.lock`.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    files: Vec<String>,
    _lock: fs::File,
}

impl OutDir {
    /// The folder `explicit`, else `out/<default>`: the writes of `writes` checked
    /// ([`check_writes`]), then the folder created and locked, and the temporary files of
    /// killed writes removed from it.
    pub fn open(explicit: Option<&Path>, default: &str, writes: &Writes) -> Result<Self, OutputError> {
        let dir = explicit.map_or_else(|| PathBuf::from("out").join(default), Path::to_path_buf);
        let mut files = writes.files.clone();
        files.push(LOCK_FILE.to_string());
        let mut outputs: Vec<FileUse> = files
            .iter()
            .map(|n| FileUse::new(format!("the output {n}"), dir.join(n)))
            .collect();
        outputs.extend(writes.others.iter().cloned());
        check_writes(&writes.inputs, &outputs)?;
        super::create_folder(&dir).map_err(|source| OutputError::CreateDir {
            dir: dir.clone(),
            source,
        })?;
        let path = dir.join(LOCK_FILE);
        let lock = fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|source| OutputError::CreateLock {
                path: path.clone(),
                source,
            })?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => return Err(OutputError::Busy { dir }),
            Err(fs::TryLockError::Error(source)) => return Err(OutputError::Lock { path, source }),
        }
        // Held: no other pcmm process writes here, so every temporary file is a dead one's.
        super::atomic::remove_stale_temps(&dir);
        Ok(Self {
            dir,
            files,
            _lock: lock,
        })
    }

    /// The folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Write the file `name` (one of those declared) in the folder atomically (a reader, or
    /// another run into the same folder, sees the old file or the new one, never a partial
    /// one); its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        let path = self.dir.join(name);
        let declared = self.files.iter().any(|f| match f.strip_prefix('*') {
            Some(ext) => name.ends_with(ext) && !name.contains('/'),
            None => f == name,
        });
        if !declared {
            return Err(OutputError::Undeclared { path });
        }
        super::write_atomic(&path, bytes).map_err(|source| OutputError::Write {
            path: path.clone(),
            source,
        })?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(inputs: &[&Path], outputs: &[&Path]) -> Result<(), OutputError> {
        let ins: Vec<FileUse> = inputs.iter().map(|p| FileUse::new("in", *p)).collect();
        let outs: Vec<FileUse> = outputs.iter().map(|p| FileUse::new("out", *p)).collect();
        check_writes(&ins, &outs)
    }

    /// The spellings the fuzz target found misjudged, each as the kernel resolves it.
    #[test]
    fn paths_compare_as_the_file_system_resolves_them() {
        let tmp = tempfile::tempdir().unwrap();
        let r = tmp.path();
        fs::create_dir_all(r.join("a/b")).unwrap();
        fs::write(r.join("a/touches.csv"), b"t").unwrap();
        fs::write(r.join("a/results.json"), b"r").unwrap();
        fs::hard_link(r.join("a/touches.csv"), r.join("h")).unwrap();
        std::os::unix::fs::symlink(r.join("a"), r.join("l")).unwrap();
        std::os::unix::fs::symlink(r.join("a/new.csv"), r.join("m")).unwrap();
        // Through a folder a write creates first, onto a hard link of the input.
        let e = one(&[&r.join("h")], &[&r.join("a/x/../touches.csv")]);
        assert!(matches!(e, Err(OutputError::OverInput { .. })), "{e:?}");
        // Out of a folder still to be made, back through a link: two outputs, one file.
        let e = one(&[], &[&r.join("nofile/../l/o.csv"), &r.join("a/o.csv")]);
        assert!(matches!(e, Err(OutputError::SameOutput { .. })), "{e:?}");
        // A dangling link: the write makes its target.
        let e = one(&[], &[&r.join("m"), &r.join("a/new.csv")]);
        assert!(matches!(e, Err(OutputError::SameOutput { .. })), "{e:?}");
        // Spelt as a folder, or a folder: no file of an earlier run is replaced.
        assert!(one(&[&r.join("a/touches.csv")], &[&r.join("a/results.json/.")]).is_ok());
        assert!(one(&[&r.join("a/touches.csv")], &[&r.join("a/b")]).is_ok());
        // But the file itself is.
        let e = one(&[&r.join("a/touches.csv")], &[&r.join("l/./results.json")]);
        assert!(matches!(e, Err(OutputError::ReplacesRunOutput { .. })), "{e:?}");
        // Past a file, `..` does not climb back (the kernel says ENOTDIR): no file is
        // replaced, and the write itself fails.
        let past = r.join("a/results.json/../touches.csv");
        assert!(one(&[&r.join("a/results.json")], &[&past]).is_ok());
        assert!(fs::write(&past, b"x").is_err());
        assert!(
            one(
                &[&r.join("a/touches.csv")],
                &[&past, &r.join("a/touches.csv/../x")]
            )
            .is_ok()
        );
        // And the lock is exempt.
        fs::write(r.join("a").join(LOCK_FILE), b"").unwrap();
        assert!(one(&[&r.join("a/touches.csv")], &[&r.join("a").join(LOCK_FILE)]).is_ok());
    }
}
