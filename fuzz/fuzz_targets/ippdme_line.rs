//! The I++ DME line parser: any bytes → a command line or the error it gets. No panic; what
//! parses re-formats to a line that parses to the same line and the same typed command (or
//! the same error); every error has a code of the specification and a method name fit for
//! `F3`; typed numbers are finite and an IJK is a unit vector.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pcmm::ippdme::command::{Command, type_command};
use pcmm::ippdme::syntax::parse_line;

fuzz_target!(|data: &[u8]| {
    match parse_line(data) {
        Ok(line) => {
            let text = line.to_string();
            assert!(text.bytes().all(|b| (32..=126).contains(&b)), "{text:?}");
            let back =
                parse_line(text.as_bytes()).unwrap_or_else(|e| panic!("{text:?} does not parse: {e:?}"));
            assert_eq!(back, line, "{text:?}");
            let typed = type_command(&line);
            assert_eq!(type_command(&back), typed);
            match typed {
                Ok(Command::PtMeas { ijk: Some(v), target }) => {
                    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    assert!((n - 1.0).abs() < 1e-12, "{v:?}");
                    assert!(
                        [target.x, target.y, target.z]
                            .iter()
                            .flatten()
                            .all(|x| x.is_finite())
                    );
                }
                Ok(Command::GoTo(t)) => assert!([t.x, t.y, t.z].iter().flatten().all(|x| x.is_finite())),
                Ok(_) => {}
                Err(e) => assert!(e.code.number() <= 9999),
            }
        }
        Err(e) => {
            assert!(e.code.number() <= 9999);
            if let Some(m) = &e.method {
                assert!(
                    !m.is_empty() && m.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'.'),
                    "{m:?}"
                );
            }
        }
    }
});
