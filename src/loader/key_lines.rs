//! The lines of every key of a TOML document, kept instead of its text: a validated value can
//! name the line of a key in a later message (a check against the machine) without holding
//! the file.

use std::collections::BTreeMap;

use toml::de::{DeTable, DeValue};

use super::spans::{Seg, line_of_offset};

/// The 1-based line of every key, table and array item of a document, by its dotted path
/// (`artifact[1].center_mm[0]`).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct KeyLines(BTreeMap<String, usize>);

impl KeyLines {
    /// The lines of `text` (none when it does not parse).
    pub(crate) fn of(text: &str) -> Self {
        let mut map = BTreeMap::new();
        if let Ok(root) = DeTable::parse(text) {
            walk_table(text, root.get_ref(), "", &mut map);
        }
        Self(map)
    }

    /// Line of the deepest element of `path` present in the document (0 if none), as
    /// [`super::spans::line_of`] finds it in the text.
    pub(crate) fn line(&self, path: &[Seg<'_>]) -> usize {
        let mut name = String::new();
        let mut line = 0;
        for seg in path {
            match seg {
                Seg::Key(k) => {
                    if !name.is_empty() {
                        name.push('.');
                    }
                    name.push_str(k);
                }
                Seg::Index(i) => name.push_str(&format!("[{i}]")),
            }
            match self.0.get(&name) {
                Some(&l) => line = l,
                None => break,
            }
        }
        line
    }
}

fn walk_table(text: &str, table: &DeTable<'_>, prefix: &str, map: &mut BTreeMap<String, usize>) {
    for (key, value) in table {
        let name = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        map.insert(name.clone(), line_of_offset(text, key.span().start));
        walk_value(text, value.get_ref(), &name, map);
    }
}

fn walk_value(text: &str, value: &DeValue<'_>, name: &str, map: &mut BTreeMap<String, usize>) {
    match value {
        DeValue::Table(t) => walk_table(text, t, name, map),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                let item_name = format!("{name}[{i}]");
                map.insert(item_name.clone(), line_of_offset(text, item.span().start));
                walk_value(text, item.get_ref(), &item_name, map);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loader::spans::line_of;

    #[test]
    fn agrees_with_the_text_search_on_present_and_absent_keys() {
        let text = "a = 1\n[b]\nc = [1.0,\n  2.0]\nt = { u = 3 }\n[[d]]\ne = 1\n[[d]]\ne = 2\n[f.g]\nh = [[1, 2], [3]]\n";
        let lines = KeyLines::of(text);
        let k = Seg::Key;
        let i = Seg::Index;
        let paths: Vec<Vec<Seg<'_>>> = vec![
            vec![k("a")],
            vec![k("b"), k("c")],
            vec![k("b"), k("c"), i(1)],
            vec![k("b"), k("c"), i(7)],
            vec![k("b"), k("t"), k("u")],
            vec![k("b"), k("zz")],
            vec![k("d"), i(1), k("e")],
            vec![k("d"), i(2), k("e")],
            vec![k("f"), k("g"), k("h"), i(0), i(1)],
            vec![k("f"), k("g"), k("x")],
            vec![k("nope")],
            vec![k("a"), k("deeper")],
        ];
        for p in &paths {
            assert_eq!(lines.line(p), line_of(text, p), "{p:?}");
        }
        assert_eq!(lines.line(&[k("d"), i(1), k("e")]), 9);
        assert_eq!(lines.line(&[k("f"), k("g"), k("h"), i(0), i(1)]), 11);
        assert_eq!(KeyLines::of("not = = toml").line(&[k("not")]), 0);
    }
}
