//! Writing `touches.csv`: one row per touch or planned point without one, the truth columns
//! of a physics run on request.

use std::io::Write;

use super::{CORE_COLUMNS, TRUTH_COLUMNS};
use crate::identify::Touch;
use crate::plan::PlannedPoint;
use crate::source::{MissReason, TouchTruth};

/// One row to write: a touch, or a planned point without one.
#[derive(Debug, Clone, Copy)]
pub struct TouchRow<'a> {
    /// Case name.
    pub case: &'a str,
    /// The touch; `None` for a miss.
    pub touch: Option<&'a Touch>,
    /// Sphere (0-based; that of the touch when there is one).
    pub sphere: usize,
    /// The truth behind it (physics runs).
    pub truth: Option<&'a TouchTruth>,
    /// The planned point.
    pub planned: Option<(usize, &'a PlannedPoint)>,
    /// Why there is no touch.
    pub miss: Option<&'a MissReason>,
}

impl<'a> TouchRow<'a> {
    /// A row of the core format.
    #[must_use]
    pub fn touch(case: &'a str, touch: &'a Touch) -> Self {
        Self {
            case,
            touch: Some(touch),
            sphere: touch.sphere,
            truth: None,
            planned: None,
            miss: None,
        }
    }
}

fn mm3(v: &[f64; 3]) -> [String; 3] {
    v.map(|x| format!("{}", x * 1e3))
}

/// Write touches as CSV (q in mm at full precision; round-trips through [`super::read_touches`]);
/// `with_truth` adds [`TRUTH_COLUMNS`].
pub fn write_touches(out: impl Write, rows: &[TouchRow<'_>], with_truth: bool) -> csv::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    let mut header: Vec<&str> = CORE_COLUMNS.to_vec();
    if with_truth {
        header.extend(TRUTH_COLUMNS);
    }
    w.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.case.to_string(), (r.sphere + 1).to_string()];
        match r.touch {
            Some(t) => {
                rec.extend(t.q.iter().map(|q| format!("{}", q * 1e3)));
                match t.approach {
                    Some(d) => rec.extend(d.iter().map(|v| format!("{v}"))),
                    None => rec.extend(["", "", ""].map(String::from)),
                }
            }
            None => rec.extend(std::iter::repeat_n(String::new(), 6)),
        }
        if with_truth {
            let blank3 = || ["", "", ""].map(String::from);
            let tr = r.truth;
            rec.push(
                r.planned
                    .map(|(i, _)| i.to_string())
                    .or(tr.map(|t| t.index.to_string()))
                    .unwrap_or_default(),
            );
            match r.planned {
                Some((_, p)) => {
                    rec.extend(mm3(&p.tip.into()));
                    rec.extend(p.direction.iter().map(|v| format!("{v}")));
                }
                None => {
                    rec.extend(blank3());
                    rec.extend(blank3());
                }
            }
            rec.extend(
                tr.and_then(|t| t.counts)
                    .map_or_else(blank3, |c| c.map(|x| x.to_string())),
            );
            rec.extend(tr.map_or_else(blank3, |t| mm3(&t.tip)));
            rec.extend(tr.and_then(|t| t.contact).map_or_else(blank3, |c| mm3(&c)));
            rec.push(
                tr.and_then(|t| t.deflection)
                    .map(|d| format!("{}", d * 1e6))
                    .unwrap_or_default(),
            );
            rec.extend(tr.map_or_else(blank3, |t| t.flank.map(|f| format!("{}", f * 1e6))));
            rec.extend(
                tr.and_then(|t| t.screw_force)
                    .map_or_else(blank3, |f| f.map(|x| format!("{x}"))),
            );
            rec.push(
                tr.and_then(|t| t.time)
                    .map(|x| format!("{x}"))
                    .unwrap_or_default(),
            );
            rec.push(r.miss.map(ToString::to_string).unwrap_or_default());
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::read_touches;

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
        let rows: Vec<_> = t.iter().map(|touch| TouchRow::touch("a", touch)).collect();
        let mut buf = Vec::new();
        write_touches(&mut buf, &rows, false).unwrap();
        let back = read_touches(std::str::from_utf8(&buf).unwrap(), "t.csv", Some("a"), 2).unwrap();
        for (a, b) in t.iter().zip(&back) {
            assert_eq!(a.sphere, b.sphere);
            for i in 0..3 {
                assert!((a.q[i] - b.q[i]).abs() < 1e-16);
            }
        }
        assert_eq!(back[1].approach, None);
    }
}
