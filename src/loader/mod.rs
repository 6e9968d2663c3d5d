//! The loaders' toolkit, with no domain types: reading text files as UTF-8 and showing
//! positions and numbers in messages ([`text`]), the line and key path of a TOML key
//! ([`spans`]) and of every key of a document, kept instead of its text (`key_lines`), whole-file writes that no reader sees half done ([`write_atomic`]), and output folders
//! whose creation names a file in the way ([`create_folder`]).

mod atomic;
mod folder;
pub(crate) mod key_lines;
pub(crate) mod spans;
pub(crate) mod text;

pub use atomic::write_atomic;
pub use folder::create_folder;
