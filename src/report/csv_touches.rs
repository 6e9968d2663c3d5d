//! `touches.csv`: the measured (or simulated) touches, the interface to a real machine.
//!
//! Columns: `sphere,q0_mm,q1_mm,q2_mm` (sphere numbered from 1; q the encoder-derived carriage
//! positions), optionally `dir_x,dir_y,dir_z` (unit approach direction, into the surface) and
//! `case` (the case a row belongs to, as written by `pcmm run`).

use std::io::Write;

use thiserror::Error;

use crate::identify::Touch;

/// A touches file that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{file}:{line}: {message}")]
pub struct TouchCsvError {
    /// The file.
    pub file: String,
    /// 1-based line (1 is the header; 0 when unknown).
    pub line: usize,
    /// What is wrong and what was expected.
    pub message: String,
}

/// One row to write.
#[derive(Debug, Clone, Copy)]
pub struct TouchRow<'a> {
    /// Case name.
    pub case: &'a str,
    /// The touch.
    pub touch: &'a Touch,
}

/// Write touches as CSV (q in mm at full precision; round-trips through [`read_touches`]).
pub fn write_touches(out: impl Write, rows: &[TouchRow<'_>]) -> csv::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record([
        "case", "sphere", "q0_mm", "q1_mm", "q2_mm", "dir_x", "dir_y", "dir_z",
    ])?;
    for r in rows {
        let t = r.touch;
        let mut rec = vec![r.case.to_string(), (t.sphere + 1).to_string()];
        rec.extend(t.q.iter().map(|q| format!("{}", q * 1e3)));
        match t.approach {
            Some(d) => rec.extend(d.iter().map(|v| format!("{v}"))),
            None => rec.extend(["", "", ""].map(String::from)),
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

/// Read touches from a CSV file ([`read_touches`]); a file that cannot be read or is not
/// UTF-8 is an error naming it (and the line of the first invalid byte).
pub fn load_touches(
    path: &std::path::Path,
    case: Option<&str>,
    spheres: usize,
) -> Result<Vec<Touch>, TouchCsvError> {
    let file = path.display().to_string();
    let text = crate::text::read_utf8(path).map_err(|e| TouchCsvError {
        file: file.clone(),
        line: e.line(),
        message: e.message(),
    })?;
    read_touches(&text, &file, case, spheres)
}

/// Read touches from CSV text. With a `case` column, only rows of `case` are kept (all rows
/// when `case` is `None` and the file holds one case). `spheres` is the number of artifacts.
pub fn read_touches(
    text: &str,
    file: &str,
    case: Option<&str>,
    spheres: usize,
) -> Result<Vec<Touch>, TouchCsvError> {
    let err = |line: usize, message: String| TouchCsvError {
        file: file.to_string(),
        line,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| err(1, format!("cannot read the header: {e}")))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            err(
                1,
                format!(
                    "missing column `{name}` (expected sphere,q0_mm,q1_mm,q2_mm[,dir_x,dir_y,dir_z][,case])"
                ),
            )
        })
    };
    let (cs, c0, c1, c2) = (need("sphere")?, need("q0_mm")?, need("q1_mm")?, need("q2_mm")?);
    let dirs = [col("dir_x"), col("dir_y"), col("dir_z")];
    let dir_cols = match dirs {
        [Some(x), Some(y), Some(z)] => Some([x, y, z]),
        [None, None, None] => None,
        _ => return Err(err(1, "give all three of dir_x,dir_y,dir_z or none".into())),
    };
    for h in headers.iter() {
        if ![
            "case", "sphere", "q0_mm", "q1_mm", "q2_mm", "dir_x", "dir_y", "dir_z",
        ]
        .contains(&h)
        {
            return Err(err(1, format!("unknown column `{h}`")));
        }
    }
    let case_col = col("case");
    let mut out = Vec::new();
    let mut cases_seen: Vec<String> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| err(e.position().map_or(0, |p| p.line() as usize), e.to_string()))?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        if let Some(cc) = case_col {
            let name = rec.get(cc).unwrap_or("");
            if !cases_seen.iter().any(|c| c == name) {
                cases_seen.push(name.to_string());
            }
            if case.is_some_and(|c| c != name) {
                continue;
            }
        }
        let num = |c: usize, what: &str| -> Result<f64, TouchCsvError> {
            let s = rec.get(c).unwrap_or("");
            s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                err(
                    line,
                    format!("column `{what}`: expected a finite number, found `{s}`"),
                )
            })
        };
        let s_raw = rec.get(cs).unwrap_or("");
        let sphere: usize = s_raw
            .parse()
            .ok()
            .filter(|&k| k >= 1 && k <= spheres)
            .ok_or_else(|| {
                err(
                    line,
                    format!("column `sphere`: expected a sphere number 1 … {spheres}, found `{s_raw}`"),
                )
            })?;
        let q = [
            num(c0, "q0_mm")? * 1e-3,
            num(c1, "q1_mm")? * 1e-3,
            num(c2, "q2_mm")? * 1e-3,
        ];
        let approach = match dir_cols {
            Some(dc) if dc.iter().all(|&c| rec.get(c).is_some_and(|s| !s.is_empty())) => {
                let d = [num(dc[0], "dir_x")?, num(dc[1], "dir_y")?, num(dc[2], "dir_z")?];
                // Scaled by the largest component first: the squares of huge or tiny
                // components would overflow or underflow (a direction of 1e200 came out as −0).
                let m = d.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
                if m == 0.0 {
                    return Err(err(line, "approach direction is the zero vector".into()));
                }
                let s = d.map(|v| v / m);
                let n = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                Some(s.map(|v| v / n))
            }
            _ => None,
        };
        out.push(Touch {
            q,
            sphere: sphere - 1,
            approach,
        });
    }
    if case.is_none() && cases_seen.len() > 1 {
        return Err(err(
            0,
            format!(
                "the file holds several cases ({}): name one",
                cases_seen.join(", ")
            ),
        ));
    }
    if out.is_empty() {
        return Err(err(
            0,
            match case {
                Some(c) if case_col.is_some() => format!(
                    "no touch rows for case `{c}` (cases in file: {})",
                    cases_seen.join(", ")
                ),
                _ => "no touch rows".to_string(),
            },
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_to_rounding() {
        let t = [
            Touch {
                q: [0.2501234567891, 0.21, 0.2699999],
                sphere: 0,
                approach: Some([0.0, 0.6, -0.8]),
            },
            Touch {
                q: [0.3, 0.1, 0.2],
                sphere: 1,
                approach: None,
            },
        ];
        let rows: Vec<_> = t.iter().map(|touch| TouchRow { case: "a", touch }).collect();
        let mut buf = Vec::new();
        write_touches(&mut buf, &rows).unwrap();
        let back = read_touches(std::str::from_utf8(&buf).unwrap(), "t.csv", Some("a"), 2).unwrap();
        for (a, b) in t.iter().zip(&back) {
            assert_eq!(a.sphere, b.sphere);
            for i in 0..3 {
                assert!((a.q[i] - b.q[i]).abs() < 1e-16);
            }
        }
        assert_eq!(back[1].approach, None);
    }

    /// Found by the `touches` fuzz target: a direction of huge (or tiny) components came out
    /// as (−0, −0, −0), the squares overflowing. Any non-zero direction reads as a unit vector.
    #[test]
    fn extreme_directions_normalise_to_unit_vectors() {
        for (dir, expect) in [
            ("-1e200,-1e200,0", [-0.5f64.sqrt(), -0.5f64.sqrt(), 0.0]),
            ("3e-320,0,-4e-320", [0.6, 0.0, -0.8]),
            ("0,2,0", [0.0, 1.0, 0.0]),
        ] {
            let t = read_touches(
                &format!("sphere,q0_mm,q1_mm,q2_mm,dir_x,dir_y,dir_z\n1,250,250,250,{dir}\n"),
                "d.csv",
                None,
                1,
            )
            .unwrap();
            let d = t[0].approach.unwrap();
            for i in 0..3 {
                assert!((d[i] - expect[i]).abs() < 1e-15, "{dir}: {d:?}");
            }
        }
    }

    #[test]
    fn bad_rows_name_the_line_and_column() {
        let e = read_touches(
            "sphere,q0_mm,q1_mm,q2_mm\n1,250,250,250\n1,x,250,250\n",
            "m.csv",
            None,
            1,
        )
        .unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.message.contains("q0_mm"), "{e}");
        let e = read_touches("sphere,q0_mm,q1_mm,q2_mm\n2,250,250,250\n", "m.csv", None, 1).unwrap_err();
        assert!(e.message.contains("sphere"), "{e}");
        let e = read_touches("sphere,q0_mm,q1_mm\n", "m.csv", None, 1).unwrap_err();
        assert!(e.message.contains("q2_mm"), "{e}");
    }
}
