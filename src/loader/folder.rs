//! Creating an output folder, with a message a user can act on when a file stands in the way.

use std::io;
use std::path::Path;

/// Create the folder `dir` and its parents. When `dir`, or a folder on its way, is an existing
/// file, the error says so, naming it ("`<path>` is a file, not a folder"), where the operating
/// system says only "File exists" or "Not a directory".
pub fn create_folder(dir: &Path) -> io::Result<()> {
    match std::fs::create_dir_all(dir) {
        Ok(()) => Ok(()),
        Err(e) => {
            let file = dir
                .ancestors()
                .filter(|p| !p.as_os_str().is_empty())
                .find(|p| p.exists() && !p.is_dir());
            match file {
                Some(f) => Err(io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    format!("{} is a file, not a folder: give a folder", f.display()),
                )),
                None => Err(e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file in the way is named, at the folder itself or above it; a new folder is made.
    #[test]
    fn a_file_in_the_way_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("f");
        std::fs::write(&f, "x").unwrap();
        for dir in [f.clone(), f.join("a/b")] {
            let e = create_folder(&dir).unwrap_err().to_string();
            assert_eq!(
                e,
                format!("{} is a file, not a folder: give a folder", f.display())
            );
        }
        create_folder(&tmp.path().join("n/m")).unwrap();
        assert!(tmp.path().join("n/m").is_dir());
        create_folder(&tmp.path().join("n/m")).unwrap();
    }
}
