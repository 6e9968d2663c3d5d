//! The checksum beside a written touches file: `touches.csv.sha256`, one line
//! `<SHA-256 of the file, hex>  touches.csv` (the format of `sha256sum`, so `sha256sum -c
//! touches.csv.sha256` checks it too). `pcmm run` writes it with the touches; the reader refuses
//! a file that no longer matches it (edited, cut short, or another run's checksum beside it),
//! and reads a file without one (a real machine's) as it is.

use std::path::{Path, PathBuf};

use sha2::Digest;

use super::TouchCsvError;

/// The SHA-256 of `bytes`, as lowercase hex.
#[must_use]
pub fn sha256_hex(bytes: &[u8]) -> String {
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The checksum file of the touches file `path` (`<path>.sha256`).
#[must_use]
pub fn checksum_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".sha256");
    path.with_file_name(name)
}

/// The checksum file's text for the file named `name` with contents `bytes`.
#[must_use]
pub fn checksum_line(name: &str, bytes: &[u8]) -> String {
    format!("{}  {name}\n", sha256_hex(bytes))
}

/// Check the touches file `path` (contents `bytes`) against its checksum file when it has one;
/// a checksum that does not match, or that cannot be read, is an error naming both files.
pub fn verify_checksum(path: &Path, bytes: &[u8]) -> Result<(), TouchCsvError> {
    let sum_path = checksum_path(path);
    let err = |message: String| TouchCsvError {
        file: path.display().to_string(),
        line: 0,
        message,
    };
    let text = match std::fs::read_to_string(&sum_path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(err(format!(
                "its checksum file {} cannot be read: {e}",
                sum_path.display()
            )));
        }
    };
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let remedy = format!(
        "if the change is meant, delete {} (a file without one is read as it is)",
        sum_path.display()
    );
    let mut fields = text.split_whitespace();
    let (Some(hex), Some(named), None) = (fields.next(), fields.next(), fields.next()) else {
        return Err(err(format!(
            "its checksum file {} is not one line `<sha256>  {name}`: {remedy}",
            sum_path.display()
        )));
    };
    if named.trim_start_matches('*') != name {
        return Err(err(format!(
            "its checksum file {} is the checksum of `{named}`, not of `{name}`: {remedy}",
            sum_path.display()
        )));
    }
    let got = sha256_hex(bytes);
    if !hex.eq_ignore_ascii_case(&got) {
        return Err(err(format!(
            "the file does not match its checksum {} (SHA-256 {got}, written as {hex}): it changed after `pcmm run` wrote it (edited, cut short, or copied beside another run's checksum); {remedy}",
            sum_path.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The known answer of SHA-256 ("abc", FIPS 180-2), and the sidecar's name and line.
    #[test]
    fn the_checksum_is_sha256_in_the_sha256sum_format() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            checksum_path(Path::new("out/x/touches.csv")),
            Path::new("out/x/touches.csv.sha256")
        );
        assert_eq!(
            checksum_line("touches.csv", b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad  touches.csv\n"
        );
    }

    /// A file matching its checksum, or without one, is read; one byte changed, a checksum of
    /// another file or a garbled checksum file is refused, naming both files.
    #[test]
    fn a_changed_file_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("touches.csv");
        let body = b"sphere,q0_mm,q1_mm,q2_mm\n1,250,250,250\n";
        assert!(verify_checksum(&p, body).is_ok());
        std::fs::write(checksum_path(&p), checksum_line("touches.csv", body)).unwrap();
        assert!(verify_checksum(&p, body).is_ok());
        let e = verify_checksum(&p, b"sphere,q0_mm,q1_mm,q2_mm\n1,250,250,251\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("does not match its checksum") && e.contains("touches.csv.sha256"),
            "{e}"
        );
        std::fs::write(checksum_path(&p), checksum_line("other.csv", body)).unwrap();
        let e = verify_checksum(&p, body).unwrap_err().to_string();
        assert!(e.contains("the checksum of `other.csv`"), "{e}");
        std::fs::write(checksum_path(&p), "garbage\n").unwrap();
        let e = verify_checksum(&p, body).unwrap_err().to_string();
        assert!(e.contains("is not one line"), "{e}");
    }
}
