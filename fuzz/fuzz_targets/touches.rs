//! Touches CSV reader: text → touches, or an error naming the file and line. No panic; what
//! is read is finite, on an existing sphere, and survives a write/read round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pcmm::report::{TouchRow, read_touches, write_touches};

fuzz_target!(|data: &[u8]| {
    // First byte: how many spheres the scenario has (1 … 8) and whether a case is named.
    let Some((&head, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let spheres = usize::from(head % 8) + 1;
    let case = (head & 0x80 != 0).then_some("6 parameters");
    match read_touches(text, "fuzz.csv", case, spheres) {
        Ok(touches) => {
            assert!(!touches.is_empty());
            for t in &touches {
                assert!(t.sphere < spheres);
                assert!(t.q.iter().all(|v| v.is_finite()));
                if let Some(d) = t.approach {
                    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    assert!((n - 1.0).abs() < 1e-9, "{d:?}");
                }
            }
            let rows: Vec<TouchRow<'_>> = touches.iter().map(|touch| TouchRow::touch("c", touch)).collect();
            let mut csv = Vec::new();
            write_touches(&mut csv, &rows, false).expect("writing to memory");
            let back = read_touches(
                std::str::from_utf8(&csv).expect("utf-8"),
                "back.csv",
                Some("c"),
                spheres,
            )
            .expect("what was written reads back");
            assert_eq!(back.len(), touches.len());
            for (a, b) in touches.iter().zip(&back) {
                assert_eq!(a.sphere, b.sphere);
                for i in 0..3 {
                    assert!(
                        (a.q[i] - b.q[i]).abs() <= 1e-15 * a.q[i].abs().max(1e-3),
                        "{a:?} {b:?}"
                    );
                }
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.csv:"), "{msg}");
        }
    }
});
