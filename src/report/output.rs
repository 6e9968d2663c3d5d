//! The one output path of the commands: text to the terminal (stdout: tables and figures;
//! stderr: notes and warnings) and files into a locked output folder, each written whole.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// An output folder or file that cannot be made.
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

/// An output folder, created, with an exclusive lock on it held while this value lives: two
/// runs into one folder would otherwise leave files of different runs side by side (each
/// whole, but `results.json` of one and `touches.csv` of the other). The lock is the
/// operating system's (released when the process ends, however it ends) on `.pcmm.lock`.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    _lock: fs::File,
}

impl OutDir {
    /// The folder `explicit`, else `out/<default>`, created and locked.
    pub fn open(explicit: Option<&Path>, default: &str) -> Result<Self, OutputError> {
        let dir = explicit.map_or_else(|| PathBuf::from("out").join(default), Path::to_path_buf);
        crate::loader::create_folder(&dir).map_err(|source| OutputError::CreateDir {
            dir: dir.clone(),
            source,
        })?;
        let path = dir.join(".pcmm.lock");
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
            Ok(()) => Ok(Self { dir, _lock: lock }),
            Err(fs::TryLockError::WouldBlock) => Err(OutputError::Busy { dir }),
            Err(fs::TryLockError::Error(source)) => Err(OutputError::Lock { path, source }),
        }
    }

    /// The folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Write the file `name` in the folder atomically (a reader, or another run into the same
    /// folder, sees the old file or the new one, never a partial one); its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        let path = self.dir.join(name);
        crate::loader::write_atomic(&path, bytes).map_err(|source| OutputError::Write {
            path: path.clone(),
            source,
        })?;
        Ok(path)
    }

    /// Write `value` as pretty-printed JSON to the file `name` ([`write`](Self::write)).
    pub fn write_json<T: serde::Serialize>(&self, name: &str, value: &T) -> Result<PathBuf, OutputError> {
        let json = to_json(value, name)?;
        self.write(name, json.as_bytes())
    }
}

/// `value` as pretty-printed JSON (`what` names it in the error).
pub fn to_json<T: serde::Serialize>(value: &T, what: &str) -> Result<String, OutputError> {
    serde_json::to_string_pretty(value).map_err(|e| OutputError::Serialise {
        what: what.to_string(),
        message: e.to_string(),
    })
}

/// The terminal side of the output path: the text of a report to `out` (stdout), notes and
/// warnings to `err` (stderr). A closed pipe (`pcmm run … | head`) is not an error: what
/// cannot be written is dropped.
pub struct Console {
    out: Box<dyn Write>,
    err: Box<dyn Write>,
}

impl std::fmt::Debug for Console {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Console").finish_non_exhaustive()
    }
}

impl Console {
    /// The process's stdout and stderr.
    #[must_use]
    pub fn stdio() -> Self {
        Self::new(Box::new(std::io::stdout()), Box::new(std::io::stderr()))
    }

    /// Text to `out`, notes to `err` (tests give buffers).
    #[must_use]
    pub fn new(out: Box<dyn Write>, err: Box<dyn Write>) -> Self {
        Self { out, err }
    }

    /// Text as it is (tables end their own lines).
    pub fn print(&mut self, text: &str) {
        let _ = self.out.write_all(text.as_bytes());
    }

    /// One line of text.
    pub fn line(&mut self, text: &str) {
        let _ = writeln!(self.out, "{text}");
    }

    /// One line to stderr (a note, a warning, progress).
    pub fn note(&mut self, text: &str) {
        let _ = writeln!(self.err, "{text}");
    }

    /// Flush stdout (before a long wait: a reader of the first line gets it now).
    pub fn flush(&mut self) {
        let _ = self.out.flush();
    }
}
