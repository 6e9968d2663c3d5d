//! Map a key path to its line in the TOML text, for validation messages.

use toml::de::{DeTable, DeValue};

/// One step of a key path.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

/// 1-based line of the byte offset `pos` in `text`.
pub(crate) fn line_of_offset(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

/// Line of the deepest element of `path` present in the document (0 if none).
pub(crate) fn line_of(text: &str, path: &[Seg<'_>]) -> usize {
    let Ok(root) = DeTable::parse(text) else { return 0 };
    let mut line = 0;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut value: Option<&DeValue<'_>> = None;
    for seg in path {
        match *seg {
            Seg::Key(k) => {
                let Some(t) = table.or(match value {
                    Some(DeValue::Table(t)) => Some(t),
                    _ => None,
                }) else {
                    break;
                };
                let Some((key, v)) = t.iter().find(|(key, _)| key.get_ref().as_ref() == k) else {
                    break;
                };
                line = line_of_offset(text, key.span().start);
                table = None;
                value = Some(v.get_ref());
            }
            Seg::Index(i) => {
                let Some(DeValue::Array(a)) = value else { break };
                let Some(item) = a.get(i) else { break };
                line = line_of_offset(text, item.span().start);
                table = None;
                value = Some(item.get_ref());
            }
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_keys_and_array_items() {
        let text = "a = 1\n[b]\nc = [1.0,\n  2.0]\n[[d]]\ne = 1\n[[d]]\ne = 2\n";
        assert_eq!(line_of(text, &[Seg::Key("a")]), 1);
        assert_eq!(line_of(text, &[Seg::Key("b"), Seg::Key("c")]), 3);
        assert_eq!(line_of(text, &[Seg::Key("b"), Seg::Key("c"), Seg::Index(1)]), 4);
        assert_eq!(line_of(text, &[Seg::Key("d"), Seg::Index(1), Seg::Key("e")]), 8);
        // Absent key: the deepest present parent.
        assert_eq!(line_of(text, &[Seg::Key("b"), Seg::Key("zz")]), 2);
    }
}
