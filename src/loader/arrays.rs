//! Arrays read shorter than written. serde reads a fixed-size array (`[f64; 3]`) by taking
//! as many elements as it holds, and toml does not refuse the ones left over: `[5, 150, -1]`
//! read as `[f64; 2]` is `[5, 150]`, silently. The value read, written back as TOML, has every
//! array the document has, at the same key path; one shorter than the document's lost
//! elements. So one check after reading covers every fixed-size array of any file type,
//! without a list of them.

use serde::Serialize;
use toml::de::{DeTable, DeValue};

use super::spans::line_of_offset;

/// An array of the document longer than the value read from it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct DroppedItems {
    /// Dotted key path of the array (`artifact[1].center_mm`).
    pub(crate) key: String,
    /// 1-based line of its key.
    pub(crate) line: usize,
    /// Elements of the value read: what the type holds.
    pub(crate) expected: usize,
    /// Elements written.
    pub(crate) found: usize,
}

/// The first array of the TOML document `text` of which `read`, the value deserialized from
/// it, holds fewer elements; `None` when there is none (or the text does not parse, or `read`
/// cannot be written as TOML: then nothing is known to be lost).
pub(crate) fn dropped_items<T: Serialize>(text: &str, read: &T) -> Option<DroppedItems> {
    let root = DeTable::parse(text).ok()?;
    let toml::Value::Table(read) = toml::Value::try_from(read).ok()? else {
        return None;
    };
    in_table(text, root.get_ref(), &read, "")
}

fn in_table(text: &str, doc: &DeTable<'_>, read: &toml::Table, prefix: &str) -> Option<DroppedItems> {
    doc.iter().find_map(|(key, value)| {
        let name = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        let line = line_of_offset(text, key.span().start);
        in_value(
            text,
            value.get_ref(),
            read.get(key.get_ref().as_ref())?,
            &name,
            line,
        )
    })
}

fn in_value(
    text: &str,
    doc: &DeValue<'_>,
    read: &toml::Value,
    name: &str,
    line: usize,
) -> Option<DroppedItems> {
    match (doc, read) {
        (DeValue::Table(d), toml::Value::Table(r)) => in_table(text, d, r, name),
        (DeValue::Array(d), toml::Value::Array(r)) => {
            if d.len() > r.len() {
                return Some(DroppedItems {
                    key: name.to_string(),
                    line,
                    expected: r.len(),
                    found: d.len(),
                });
            }
            d.iter().zip(r).enumerate().find_map(|(i, (d, r))| {
                let line = line_of_offset(text, d.span().start);
                in_value(text, d.get_ref(), r, &format!("{name}[{i}]"), line)
            })
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    use super::*;

    #[derive(Debug, Serialize, Deserialize)]
    struct Inner {
        xyz: [f64; 3],
    }

    #[derive(Debug, Serialize, Deserialize)]
    struct File {
        pair: Option<[f64; 2]>,
        list: Vec<f64>,
        #[serde(rename = "item", default)]
        items: Vec<Inner>,
    }

    fn dropped(text: &str) -> Option<DroppedItems> {
        let read: File = toml::from_str(text).unwrap();
        dropped_items(text, &read)
    }

    #[test]
    fn finds_the_elements_a_fixed_array_dropped_at_any_depth() {
        assert_eq!(
            dropped("pair = [1, 2]\nlist = [1, 2, 3, 4]\n[[item]]\nxyz = [1, 2, 3]\n"),
            None
        );
        assert_eq!(dropped("list = []\n"), None);
        assert_eq!(
            dropped("pair = [1, 2, -1]\nlist = [1]\n"),
            Some(DroppedItems {
                key: "pair".into(),
                line: 1,
                expected: 2,
                found: 3
            })
        );
        assert_eq!(
            dropped("list = [1]\n[[item]]\nxyz = [1, 2, 3]\n[[item]]\nxyz = [\n1, 2, 3, 4]\n"),
            Some(DroppedItems {
                key: "item[1].xyz".into(),
                line: 5,
                expected: 3,
                found: 4
            })
        );
    }
}
