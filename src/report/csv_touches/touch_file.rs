//! What a touches file holds for one case beyond its touches: the planned points without a
//! touch (misses, as a physics run writes them), the rows that belong to no case, and the check
//! of the truth columns ([`TRUTH_COLUMNS`](super::TRUTH_COLUMNS)) of every row read.

use crate::identify::Touch;
use crate::report::CaseJson;
use crate::report::json::MissJson;

/// A planned point without a touch, as the file gives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissRow {
    /// Its line in the file.
    pub line: usize,
    /// Its plan index (the `index` column), when given.
    pub index: Option<usize>,
    /// Sphere (0-based).
    pub sphere: usize,
    /// Why (the `miss` column; empty when the file has none).
    pub reason: String,
}

/// The rows of one case of a touches file.
#[derive(Debug, Clone, PartialEq)]
pub struct TouchFile {
    /// The touches, with their lines.
    pub touches: Vec<(usize, Touch)>,
    /// Per touch (as `touches`), its plan index (the `index` column), when the file gives it.
    pub plan_indices: Vec<Option<usize>>,
    /// The case's planned points without a touch.
    pub misses: Vec<MissRow>,
    /// Rows with an empty `case` when a case was asked for: they belong to no case and are not
    /// used.
    pub blank_case_rows: usize,
}

impl CaseJson {
    /// List the misses `misses` read from a touches file as this case's.
    pub fn set_read_misses(&mut self, misses: &[MissRow]) {
        self.misses = misses
            .iter()
            .map(|m| MissJson {
                index: m.index,
                sphere: m.sphere + 1,
                reason: m.reason.clone(),
            })
            .collect();
    }
}

/// What a truth column holds.
enum Kind {
    /// A plan index.
    Index,
    /// Encoder counts (an integer, signed).
    Counts,
    /// A finite number in the column's unit.
    Number,
    /// Free text (the miss reason).
    Text,
}

fn kind(column: &str) -> Kind {
    match column {
        "index" => Kind::Index,
        "counts0" | "counts1" | "counts2" => Kind::Counts,
        "miss" => Kind::Text,
        _ => Kind::Number,
    }
}

/// Check the truth column `name` (column number `number`, from 1) of a row, value `value`:
/// empty, or what the column holds; the message says which column and what was expected.
pub(super) fn check_truth_value(name: &str, number: usize, value: &str) -> Result<(), String> {
    if value.is_empty() {
        return Ok(());
    }
    let (ok, expected) = match kind(name) {
        Kind::Index => (value.parse::<usize>().is_ok(), "a plan index (0, 1, 2 …)"),
        Kind::Counts => (value.parse::<i64>().is_ok(), "a whole number of encoder counts"),
        Kind::Number => (value.parse::<f64>().is_ok_and(f64::is_finite), "a finite number"),
        Kind::Text => (true, ""),
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "column {number} `{name}`: expected {expected} or nothing, found `{value}`"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::read_touch_file;

    const HEAD: &str = "case,sphere,q0_mm,q1_mm,q2_mm,index,true_tip_x_mm,counts0,miss";

    /// A truth column that is not what it says is refused with its line and column (it was not
    /// read at all).
    #[test]
    fn truth_columns_are_checked() {
        let ok = format!("{HEAD}\nA,1,250,250,250,0,1.5,-120,\n");
        assert_eq!(
            read_touch_file(&ok, "t.csv", Some("A"), 1).unwrap().touches.len(),
            1
        );
        for (row, column) in [
            ("A,1,250,250,250,0,banana,-120,", "column 7 `true_tip_x_mm`"),
            ("A,1,250,250,250,0,inf,-120,", "column 7 `true_tip_x_mm`"),
            ("A,1,250,250,250,-1,1.5,-120,", "column 6 `index`"),
            ("A,1,250,250,250,0,1.5,1.5,", "column 8 `counts0`"),
        ] {
            let text = format!("{HEAD}\nA,1,250,250,250,0,1.5,-120,\n{row}\n");
            let e = read_touch_file(&text, "t.csv", Some("A"), 1)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("t.csv:3: ") && e.contains(column), "{row}: {e}");
        }
    }

    /// A row with a miss reason and readings is neither a touch nor a miss: refused with its line
    /// (it was used as a touch).
    #[test]
    fn a_miss_with_readings_is_refused() {
        let text = format!("{HEAD}\nA,1,250,250,250,0,1.5,-120,\nA,1,251,250,250,1,,,no contact\n");
        let e = read_touch_file(&text, "t.csv", Some("A"), 1)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:3: ") && e.contains("`no contact`") && e.contains("readings"),
            "{e}"
        );
    }

    /// Misses are listed with their line, index, sphere and reason; rows with an empty case are
    /// counted (they were dropped without a word).
    #[test]
    fn misses_and_rows_of_no_case_are_counted() {
        let text = format!(
            "{HEAD}\nA,1,250,250,250,0,1.5,-120,\nA,2,,,,1,,,no contact in the search\n,1,250,250,250,,,,\nB,1,250,250,250,,,,\n,1,250,250,250,,,,\n"
        );
        let f = read_touch_file(&text, "t.csv", Some("A"), 2).unwrap();
        assert_eq!(f.touches.len(), 1);
        assert_eq!(f.blank_case_rows, 2);
        assert_eq!(f.misses.len(), 1);
        let m = &f.misses[0];
        assert_eq!(
            (m.line, m.index, m.sphere, m.reason.as_str()),
            (3, Some(1), 1, "no contact in the search")
        );
        let e = read_touch_file(&text.replace("A,2,,,,1,", "A,3,,,,1,"), "t.csv", Some("A"), 2)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:3: ") && e.contains("sphere"), "{e}");
    }
}
