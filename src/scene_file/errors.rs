//! Error reporting: a fault placed at its file, line and column and its key path, and a raw
//! table typed by its schema with the key at fault named.

use super::schema::RawTable;
use super::{strict, Loader, Result};
use crate::error::{line_column, SceneError};

impl Loader<'_> {
    pub(super) fn invalid(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> SceneError {
        let key = key.into();
        let location = span.map_or(String::new(), |s| {
            let at = key_position(self.source, s.clone(), &key).unwrap_or(s.start);
            let (line, column) = line_column(self.source, at);
            format!(":{line}:{column}")
        });
        SceneError::Invalid {
            path: self.path.clone(),
            location,
            key,
            message: message.into(),
        }
    }

    /// Types a [`schema::RawTable`] by its schema `T`. On an error the message names the key at
    /// fault and its line: the one an unknown-field message names, or else the one key that fails
    /// on its own (each key is tried alone beside `type`; the others then only go missing).
    pub(super) fn typed<T: serde::de::DeserializeOwned>(
        &self,
        key: &str,
        raw: &RawTable,
    ) -> Result<T> {
        let table = raw.get_ref();
        let error = match T::deserialize(strict::Strict(toml::Value::Table(table.clone()))) {
            Ok(value) => return Ok(value),
            Err(error) => error.message().trim_end().to_string(),
        };
        let culprit = if let Some(variant) = backquoted_after(&error, "unknown variant ") {
            // the key that holds the unknown name: a table's `type`, a setting such as
            // `[render] sampler`, or an inline table's `type` (`kd = { type = "…" }`)
            holding(table, &variant).or_else(|| table.contains_key("type").then(|| "type".into()))
        } else if let Some(name) = backquoted_after(&error, "unknown field ") {
            Some(name)
        } else if error.starts_with("missing field") {
            None
        } else {
            table
                .iter()
                .filter(|(name, _)| name.as_str() != "type")
                .find(|(name, value)| {
                    let mut alone = toml::Table::new();
                    if let Some(kind) = table.get("type") {
                        alone.insert("type".into(), kind.clone());
                    }
                    alone.insert(name.to_string(), (*value).clone());
                    match T::deserialize(strict::Strict(toml::Value::Table(alone))) {
                        Ok(_) => false,
                        Err(e) => !e.message().starts_with("missing field"),
                    }
                })
                .map(|(name, _)| name.clone())
        };
        let key = match &culprit {
            Some(name) => format!("{key}.{name}"),
            None => key.to_string(),
        };
        Err(self.invalid(Some(raw.span()), key, error))
    }
}

/// Where the last key of the path `key` (`radius` of `objects[2].radius`) is written inside the
/// table at `span`: the start of `radius =` at the beginning of a line or after `{` or `,` (inline
/// tables). `None` when the path ends in an index or the key is not found (e.g. quoted).
pub(super) fn key_position(source: &str, span: std::ops::Range<usize>, key: &str) -> Option<usize> {
    let last = key.rsplit('.').next()?;
    if last.is_empty() || last.ends_with(']') {
        return None;
    }
    // a table's span may cover its header only: search on to the next header
    let end = table_end(source, span.start).max(span.end);
    let text = source.get(span.start..end)?;
    let mut from = 0;
    while let Some(found) = text[from..].find(last) {
        let at = from + found;
        let before = text[..at].trim_end_matches([' ', '\t']);
        let after = text[at + last.len()..].trim_start_matches([' ', '\t']);
        let starts_key = before.is_empty() || before.ends_with(['\n', '{', ',']);
        if starts_key && after.starts_with('=') {
            return Some(span.start + at);
        }
        from = at + last.len();
    }
    None
}

/// The end of the table whose header (or first key) is at `start`: the beginning of the next line
/// that opens a table (`[name` or `[[name`; array rows such as `[0, 1]` do not count), or the end.
fn table_end(source: &str, start: usize) -> usize {
    let mut offset = source[start..]
        .find('\n')
        .map_or(source.len(), |i| start + i + 1);
    for line in source[offset..].split_inclusive('\n') {
        let head = line.trim_start().trim_start_matches('[').trim_start();
        let opens = line.trim_start().starts_with('[')
            && head.starts_with(|c: char| c.is_ascii_alphabetic() || matches!(c, '_' | '"' | '\''));
        if opens {
            return offset;
        }
        offset += line.len();
    }
    source.len()
}

/// The dotted path of the key in `table` (or in an inline table inside it) whose value is the
/// string `name`, `type` first.
fn holding(table: &toml::Table, name: &str) -> Option<String> {
    if table.get("type").and_then(toml::Value::as_str) == Some(name) {
        return Some("type".into());
    }
    table.iter().find_map(|(key, value)| match value {
        toml::Value::String(text) if text == name => Some(key.clone()),
        toml::Value::Table(inner) => holding(inner, name).map(|path| format!("{key}.{path}")),
        _ => None,
    })
}

/// The text between backquotes right after `prefix` in `message` (serde's "unknown field `x`").
fn backquoted_after(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}
