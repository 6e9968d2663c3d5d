//! Reading `touches.csv` (from a file or text): the columns checked, the rows of one case, each
//! touch with its line; the truth columns checked (each empty or what it says) but not fitted,
//! misses (rows without q) listed ([`TouchFile`]), a row with both a miss reason and readings
//! refused, and a file checked against its checksum when it has one.

use super::touch_checksum::verify_checksum;
use super::touch_file::{MissRow, TouchFile, check_truth_value};
use super::{CORE_COLUMNS, TRUTH_COLUMNS, TouchCsvError};
use crate::identify::Touch;

/// Read touches from a CSV file ([`read_touches`]); a file that cannot be read or is not
/// UTF-8 is an error naming it (and the line of the first invalid byte).
pub fn load_touches(
    path: &std::path::Path,
    case: Option<&str>,
    spheres: usize,
) -> Result<Vec<Touch>, TouchCsvError> {
    Ok(without_lines(load_touch_lines(path, case, spheres)?))
}

/// [`load_touches`] with the line of each touch in the file.
pub fn load_touch_lines(
    path: &std::path::Path,
    case: Option<&str>,
    spheres: usize,
) -> Result<Vec<(usize, Touch)>, TouchCsvError> {
    Ok(load_touch_file(path, case, spheres)?.touches)
}

/// The rows of `case` in the touches file `path` ([`read_touch_file`]), after checking the
/// file against its checksum `<path>.sha256` when it has one
/// ([`verify_checksum`]).
pub fn load_touch_file(
    path: &std::path::Path,
    case: Option<&str>,
    spheres: usize,
) -> Result<TouchFile, TouchCsvError> {
    let file = path.display().to_string();
    let text = crate::loader::text::read_utf8(path).map_err(|e| TouchCsvError {
        file: file.clone(),
        line: e.line(),
        message: e.message(),
    })?;
    verify_checksum(path, text.as_bytes())?;
    read_touch_file(&text, &file, case, spheres)
}

fn without_lines(rows: Vec<(usize, Touch)>) -> Vec<Touch> {
    rows.into_iter().map(|(_, t)| t).collect()
}

/// The distinct values of the `case` column of touches CSV text, in file order (none without
/// that column or when the text is not CSV).
#[must_use]
pub fn case_names(text: &str) -> Vec<String> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let Some(k) = rdr
        .headers()
        .ok()
        .and_then(|h| h.iter().position(|c| c == "case"))
    else {
        return Vec::new();
    };
    let mut out: Vec<String> = Vec::new();
    for r in rdr.records().flatten() {
        if let Some(c) = r.get(k)
            && !out.iter().any(|o| o == c)
        {
            out.push(c.to_string());
        }
    }
    out
}

/// Read touches from CSV text. With a `case` column, only rows of `case` are kept (all rows
/// when `case` is `None` and the file holds one case). `spheres` is the number of artifacts.
pub fn read_touches(
    text: &str,
    file: &str,
    case: Option<&str>,
    spheres: usize,
) -> Result<Vec<Touch>, TouchCsvError> {
    Ok(without_lines(read_touch_lines(text, file, case, spheres)?))
}

/// [`read_touches`] with the line of each touch in the text.
pub fn read_touch_lines(
    text: &str,
    file: &str,
    case: Option<&str>,
    spheres: usize,
) -> Result<Vec<(usize, Touch)>, TouchCsvError> {
    Ok(read_touch_file(text, file, case, spheres)?.touches)
}

/// The rows of `case` in touches CSV text ([`read_touches`]): the touches with their lines,
/// the misses, and the count of rows of no case.
pub fn read_touch_file(
    text: &str,
    file: &str,
    case: Option<&str>,
    spheres: usize,
) -> Result<TouchFile, TouchCsvError> {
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
    for (i, h) in headers.iter().enumerate() {
        if !(CORE_COLUMNS.contains(&h) || TRUTH_COLUMNS.contains(&h)) {
            return Err(err(1, format!("unknown column `{h}`")));
        }
        if headers.iter().take(i).any(|g| g == h) {
            return Err(err(1, format!("column `{h}` appears twice")));
        }
    }
    let case_col = col("case");
    let miss_col = col("miss");
    let index_col = col("index");
    let truth_cols: Vec<(usize, &str)> = headers
        .iter()
        .enumerate()
        .filter(|(_, h)| TRUTH_COLUMNS.contains(h))
        .collect();
    let mut out = Vec::new();
    let mut plan_indices = Vec::new();
    let mut cases_seen: Vec<String> = Vec::new();
    let mut misses: Vec<MissRow> = Vec::new();
    let mut blank_case_rows = 0usize;
    // The csv crate counts only `\n` as a line break, and after a `\r\n` it places the next
    // record at the `\n`: lines are counted here on the text, from the record's first byte.
    let lines = crate::loader::text::LineIndex::new(text);
    let line_of = |p: Option<&csv::Position>| {
        p.map_or(0, |p| {
            let at = usize::try_from(p.byte()).unwrap_or(usize::MAX);
            let skip = text.as_bytes().get(at..).map_or(0, |rest| {
                rest.iter().take_while(|&&c| c == b'\r' || c == b'\n').count()
            });
            lines.line(at.saturating_add(skip))
        })
    };
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            // csv's own message repeats its line count, which is wrong after `\r\n`.
            let m = match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => {
                    format!("{len} fields where the header has {expected_len}")
                }
                _ => e.to_string(),
            };
            err(line_of(e.position()), m)
        })?;
        let line = line_of(rec.position());
        if let Some(cc) = case_col {
            let name = rec.get(cc).unwrap_or("");
            if !cases_seen.iter().any(|c| c == name) {
                cases_seen.push(name.to_string());
            }
            if case.is_some_and(|c| c != name) {
                blank_case_rows += usize::from(name.is_empty());
                continue;
            }
        }
        for &(c, name) in &truth_cols {
            check_truth_value(name, c + 1, rec.get(c).unwrap_or("")).map_err(|m| err(line, m))?;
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
        let reason = miss_col.and_then(|c| rec.get(c)).unwrap_or("");
        // A planned point without a touch (physics runs): no q.
        if [c0, c1, c2]
            .iter()
            .all(|&c| rec.get(c).is_some_and(str::is_empty))
        {
            misses.push(MissRow {
                line,
                index: index_col.and_then(|c| rec.get(c)).and_then(|s| s.parse().ok()),
                sphere: sphere - 1,
                reason: reason.to_string(),
            });
            continue;
        }
        if !reason.is_empty() {
            return Err(err(
                line,
                format!(
                    "column `miss` says `{reason}` but the row has readings q: a row is a touch (q, no miss reason) or a miss (a reason, no q)"
                ),
            ));
        }
        let q = [
            num(c0, "q0_mm")? * 1e-3,
            num(c1, "q1_mm")? * 1e-3,
            num(c2, "q2_mm")? * 1e-3,
        ];
        let approach = match dir_cols {
            Some(dc) if dc.iter().all(|&c| rec.get(c).is_some_and(|s| !s.is_empty())) => {
                let d = [num(dc[0], "dir_x")?, num(dc[1], "dir_y")?, num(dc[2], "dir_z")?];
                // Scaled by the largest component first (a direction of 1e200 came out as −0).
                let u = crate::numerics::unit_direction(d)
                    .ok_or_else(|| err(line, "approach direction is the zero vector".into()))?;
                Some([u.x, u.y, u.z])
            }
            _ => None,
        };
        plan_indices.push(index_col.and_then(|c| rec.get(c)).and_then(|s| s.parse().ok()));
        out.push((
            line,
            Touch {
                q,
                sphere: sphere - 1,
                approach,
            },
        ));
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
        let whose = match case {
            Some(c) if case_col.is_some() => format!(" for case `{c}`"),
            _ => String::new(),
        };
        return Err(err(
            0,
            if !misses.is_empty() {
                format!(
                    "no touches{whose}: its {} row(s) are planned points the probe never touched (misses, no q)",
                    misses.len()
                )
            } else if case_col.is_some() && case.is_some() {
                format!("no touch rows{whose} (cases in file: {})", cases_seen.join(", "))
            } else {
                "no touch rows".to_string()
            },
        ));
    }
    Ok(TouchFile {
        touches: out,
        plan_indices,
        misses,
        blank_case_rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file whose rows of the case are all misses says so, without a line 0.
    #[test]
    fn a_file_of_misses_says_so() {
        let text = "sphere,q0_mm,q1_mm,q2_mm,case\n1,,,,A\n1,,,,A\n";
        let e = read_touch_lines(text, "t.csv", Some("A"), 1)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv: no touches for case `A`: its 2 row(s) are planned points the probe never touched (misses, no q)"
        );
        let e = read_touch_lines(
            "sphere,q0_mm,q1_mm,q2_mm,case\n1,250,210,270,A\n",
            "t.csv",
            Some("B"),
            1,
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "t.csv: no touch rows for case `B` (cases in file: A)");
    }

    /// A column named twice is refused: the first `q0_mm` used to be read and the second
    /// silently ignored.
    #[test]
    fn a_column_named_twice_is_refused() {
        let text = "sphere,q0_mm,q1_mm,q2_mm,q0_mm\n1,250,210,270,251\n";
        let e = read_touch_lines(text, "t.csv", None, 1).unwrap_err().to_string();
        assert!(
            e.starts_with("t.csv:1") && e.contains("`q0_mm` appears twice"),
            "{e}"
        );
        let ok = "sphere,q0_mm,q1_mm,q2_mm\n1,250,210,270\n";
        assert_eq!(read_touch_lines(ok, "t.csv", None, 1).unwrap().len(), 1);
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

    /// Files written on Windows (CRLF) and old Macs (CR) name the same lines as LF files, and
    /// so do files whose rows span lines in quotes.
    #[test]
    fn line_numbers_hold_for_every_line_ending() {
        for nl in ["\n", "\r\n", "\r"] {
            let text = [
                "sphere,q0_mm,q1_mm,q2_mm",
                "1,250,250,250",
                "1,251,250,250",
                "1,x,250,250",
                "",
            ]
            .join(nl);
            let e = read_touches(&text, "m.csv", None, 1).unwrap_err();
            assert_eq!(e.line, 4, "{nl:?}: {e}");
            let rows = read_touch_lines(&text.replace("1,x,", "1,252,"), "m.csv", None, 1).unwrap();
            assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), [2, 3, 4], "{nl:?}");
        }
        let short = "sphere,q0_mm,q1_mm,q2_mm\r\n1,250,250,250\r\n1,250,250\r\n";
        let e = read_touches(short, "m.csv", None, 1).unwrap_err();
        assert_eq!(
            (e.line, e.message.as_str()),
            (3, "3 fields where the header has 4"),
            "{e}"
        );
        let quoted = "sphere,q0_mm,q1_mm,q2_mm,case\n1,250,250,250,\"a\nb\"\n1,x,250,250,\"a\nb\"\n";
        assert_eq!(read_touches(quoted, "m.csv", None, 1).unwrap_err().line, 4);
    }
}
