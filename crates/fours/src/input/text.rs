//! The scene text: `--set` overrides applied to it, and the line a key or an offset is on.

use crate::registry::KeyError;

fn key_error(key: &str, message: String) -> KeyError {
    KeyError {
        key: key.to_string(),
        message,
    }
}

/// The text with each `key=value` of `--set` written in; an error names the override's key
/// (empty when the text itself is not TOML).
pub(super) fn apply_overrides(raw: &str, overrides: &[String]) -> Result<String, KeyError> {
    if overrides.is_empty() {
        return Ok(raw.to_string());
    }
    let mut doc: toml_edit::DocumentMut = raw
        .parse()
        .map_err(|e: toml_edit::TomlError| key_error("", e.to_string()))?;
    for o in overrides {
        let (key, value) = o.split_once('=').ok_or_else(|| {
            key_error(
                o,
                "an override is written key=value, e.g. --set sampling.eta_s=500".into(),
            )
        })?;
        let key = key.trim();
        let value: toml_edit::Value = value
            .trim()
            .parse()
            .unwrap_or_else(|_| toml_edit::Value::from(value.trim()));
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = doc.as_table_mut() as &mut dyn toml_edit::TableLike;
        for p in &parts[..parts.len() - 1] {
            let entry = table.entry(p).or_insert(toml_edit::table());
            table = entry
                .as_table_like_mut()
                .ok_or_else(|| key_error(key, format!("`{p}` is not a table")))?;
        }
        let last = parts[parts.len() - 1];
        match table.get_mut(last) {
            Some(item) => *item = toml_edit::Item::Value(value.decorated(" ", "")),
            None => {
                table.insert(last, toml_edit::Item::Value(value));
            }
        }
    }
    Ok(doc.to_string())
}

pub(crate) fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The line of a dotted key (`plant.m1`, `disturbance.components.1.eta_d`) in the text.
pub(crate) fn line_of_key(text: &str, key: &str) -> Option<usize> {
    enum Node<'a> {
        Item(&'a toml_edit::Item),
        Table(&'a dyn toml_edit::TableLike),
    }
    let doc = toml_edit::Document::parse(text).ok()?;
    let mut node = Node::Item(doc.as_item());
    let mut span = None;
    for part in key.split('.') {
        let table = match node {
            Node::Table(t) => t,
            Node::Item(item) => match (part.parse::<usize>(), item) {
                (Ok(i), toml_edit::Item::ArrayOfTables(a)) => {
                    let t = a.get(i)?;
                    span = t.span().or(span);
                    node = Node::Table(t);
                    continue;
                }
                (Ok(i), _) => {
                    let v = item.as_array()?.get(i)?;
                    span = v.span().or(span);
                    node = Node::Table(v.as_inline_table()?);
                    continue;
                }
                _ => item.as_table_like()?,
            },
        };
        let (k, v) = table.get_key_value(part)?;
        span = k.span().or(span);
        node = Node::Item(v);
    }
    span.map(|s| line_of_offset(text, s.start))
}
