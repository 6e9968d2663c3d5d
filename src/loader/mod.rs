//! The loaders' toolkit, with no domain types: reading text files as UTF-8 and showing
//! positions and numbers in messages ([`text`]), the arrays serde read shorter than written
//! (`arrays`), the line and key path of a TOML key
//! ([`spans`]) and of every key of a document, kept instead of its text (`key_lines`),
//! whole-file writes that no reader sees half done ([`write_atomic`]), folder creation that
//! names a file in the way ([`create_folder`]), and output folders under a lock with the one
//! check of what a command may write ([`outdir`]).

pub(crate) mod arrays;
mod atomic;
mod folder;
pub(crate) mod key_lines;
pub mod outdir;
pub(crate) mod spans;
pub(crate) mod text;

pub use atomic::write_atomic;
pub use folder::create_folder;
pub use outdir::{FileUse, OutDir, OutputError, Writes, check_writes};
