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

/// Line of the deepest element of `path` present in the document (0 if none), by searching
/// the text: the reference that [`super::key_lines::KeyLines`] is tested against.
#[cfg(test)]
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

/// Dotted key path (`case[1].unknowns[0]`) of the deepest key, value or array item that holds
/// byte offset `pos` (a table's own span is its header); `None` when no key holds it (or the
/// text does not parse).
pub(crate) fn path_at(text: &str, pos: usize) -> Option<String> {
    let root = DeTable::parse(text).ok()?;
    find_in_table(root.get_ref(), pos, "")
}

fn holds(span: &std::ops::Range<usize>, pos: usize) -> bool {
    span.start <= pos && pos < span.end.max(span.start + 1)
}

fn find_in_table(table: &DeTable<'_>, pos: usize, prefix: &str) -> Option<String> {
    for (key, value) in table {
        let name = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        if holds(&key.span(), pos) {
            return Some(name);
        }
        if let Some(p) = find_in_value(value.get_ref(), &value.span(), pos, &name) {
            return Some(p);
        }
    }
    None
}

fn find_in_value(
    value: &DeValue<'_>,
    span: &std::ops::Range<usize>,
    pos: usize,
    name: &str,
) -> Option<String> {
    match value {
        DeValue::Table(t) => {
            find_in_table(t, pos, name).or_else(|| holds(span, pos).then(|| name.to_string()))
        }
        DeValue::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, item)| find_in_value(item.get_ref(), &item.span(), pos, &format!("{name}[{i}]")))
            .or_else(|| holds(span, pos).then(|| name.to_string())),
        _ => holds(span, pos).then(|| name.to_string()),
    }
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

    #[test]
    fn finds_the_key_path_of_an_offset() {
        let text = "a = 1\n[b]\nc = [1.0,\n  2.0]\n[[d]]\ne = 1\n[[d]]\ne = \"x\"\n";
        let at = |needle: &str| path_at(text, text.find(needle).unwrap());
        assert_eq!(at("1\n").as_deref(), Some("a"));
        assert_eq!(at("2.0").as_deref(), Some("b.c[1]"));
        assert_eq!(at("\"x\"").as_deref(), Some("d[1].e"));
        assert_eq!(path_at(text, text.len() + 5), None);
    }
}
