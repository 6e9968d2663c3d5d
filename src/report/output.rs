//! The one output path of the commands: text to the terminal (stdout: tables and figures;
//! stderr: notes and warnings) and files into a locked output folder, each written whole,
//! after the one check of what a command may write ([`check_writes`]: never over an input,
//! never one output over another). The folder, its lock and the check live in the loaders'
//! toolkit ([`crate::loader::outdir`]), below the sweep, which writes its folder through them
//! too; they are the same items here.

use std::io::Write;

pub use crate::loader::outdir::{FileUse, OUTPUT_FILES, OutDir, OutputError, Writes, check_writes};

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
