//! `include = [FILE, ...]`: configuration fragments (the ones `dsloc calibrate` writes, say)
//! merged over the file that names them, table by table: a fragment's key replaces the file's,
//! its tables merge into the file's, later fragments win. Errors name the file a key came from.

use super::error::{line_of, parse_toml, read_text, ConfigError};
use std::path::{Path, PathBuf};

/// The fragment files `table` (the text `text` of `path`) includes, resolved against `path`'s
/// folder; `None` when it includes none.
pub(super) fn includes(
    table: &toml::Table,
    text: &str,
    path: &Path,
) -> Result<Option<Vec<PathBuf>>, ConfigError> {
    let Some(value) = table.get("include") else { return Ok(None) };
    let bad = |message: String| ConfigError::Parse {
        path: path.to_path_buf(),
        key: "include".into(),
        line: key_line(text, "include"),
        message,
    };
    let list = value.as_array().ok_or_else(|| bad("expected an array of file names".into()))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let files = list
        .iter()
        .map(|v| {
            v.as_str().map(|s| dir.join(s)).ok_or_else(|| bad(format!("{v} is not a file name")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((!files.is_empty()).then_some(files))
}

/// A fragment read and parsed: its path, text and table.
pub(super) struct Fragment {
    pub(super) path: PathBuf,
    text: String,
    table: toml::Table,
}

impl Fragment {
    /// Its keys.
    pub(super) fn table(&self) -> &toml::Table {
        &self.table
    }
}

/// Read and parse each fragment; a fragment may not include others.
pub(super) fn read_fragments(files: &[PathBuf]) -> Result<Vec<Fragment>, ConfigError> {
    files
        .iter()
        .map(|path| {
            let text = read_text(path)?;
            let table: toml::Table = parse_toml(&text, path)?;
            if table.contains_key("include") {
                return Err(ConfigError::Parse {
                    path: path.clone(),
                    key: "include".into(),
                    line: key_line(&text, "include"),
                    message: "an included file cannot include others".into(),
                });
            }
            Ok(Fragment { path: path.clone(), text, table })
        })
        .collect()
}

/// Merge `over` into `base`: tables merge key by key, any other value replaces.
pub(super) fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (key, value) in over {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

/// The last fragment that sets `key` (a key path, `a.b[0].c`) itself.
pub(super) fn origin<'a>(fragments: &'a [Fragment], key: &str) -> Option<&'a Fragment> {
    fragments.iter().rev().find(|f| depth(&f.table, key) == steps(key).len())
}

/// How many leading steps of `key` `table` holds.
fn depth(table: &toml::Table, key: &str) -> usize {
    let steps = steps(key);
    let mut value: Option<&toml::Value> = None;
    for (i, step) in steps.iter().enumerate() {
        let next = match (value, step) {
            (None, Step::Key(k)) => table.get(*k),
            (Some(toml::Value::Table(t)), Step::Key(k)) => t.get(*k),
            (Some(toml::Value::Array(a)), Step::Index(n)) => a.get(*n),
            _ => None,
        };
        match next {
            Some(v) => value = Some(v),
            None => return i,
        }
    }
    steps.len()
}

/// One step of a key path as serde_path_to_error writes it: `a.b[0].c`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Step<'k> {
    Key(&'k str),
    Index(usize),
}

fn steps(key: &str) -> Vec<Step<'_>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        out.push(Step::Key(name));
        while let Some((index, after)) = rest.split_once(']') {
            match index.parse() {
                Ok(n) => out.push(Step::Index(n)),
                Err(_) => return out,
            }
            rest = after.strip_prefix('[').unwrap_or(after);
        }
    }
    out
}

/// A deserialization error of the merged configuration, named after the file that set the
/// key (the including file `path` when no fragment did), with the key's line if found there.
pub(super) fn merged_error(
    fragments: &[Fragment],
    path: &Path,
    text: &str,
    key: String,
    message: String,
) -> ConfigError {
    // A key missing from a table the including file has is its fault (it must be complete),
    // not that of a fragment that overrides part of the table.
    let own_table = || toml::from_str::<toml::Table>(text).ok();
    let own = message.starts_with("missing field")
        && own_table().is_some_and(|t| depth(&t, &key) == steps(&key).len());
    let from = if own { None } else { origin(fragments, &key) };
    match from {
        Some(f) => {
            ConfigError::Parse { path: f.path.clone(), line: key_line(&f.text, &key), key, message }
        }
        None => ConfigError::Parse {
            path: path.to_path_buf(),
            line: key_line(text, &key),
            key,
            message,
        },
    }
}

/// The 1-based line in `text` where `key` (a key path, `a.b[0].c`) is set, or of the deepest
/// part of it that `text` sets (the table that lacks a key, say).
fn key_line(text: &str, key: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut table: Option<&DeTable> = Some(root.get_ref());
    let mut array: Option<&[toml::Spanned<DeValue>]> = None;
    let mut line = None;
    for step in steps(key) {
        let (start, value) = match (step, table, array) {
            (Step::Key(k), Some(t), _) => match t.get_key_value(k) {
                Some((k, v)) => (k.span().start, v.get_ref()),
                None => break,
            },
            (Step::Index(n), _, Some(items)) => match items.get(n) {
                Some(v) => (v.span().start, v.get_ref()),
                None => break,
            },
            _ => break,
        };
        line = Some(line_of(text, start));
        (table, array) = match value {
            DeValue::Table(t) => (Some(t), None),
            DeValue::Array(a) => (None, Some(&a[..])),
            _ => (None, None),
        };
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn tables_merge_and_values_replace() {
        let mut base = table("a = 1\n[t]\nx = 1\ny = [1, 2]\n[t.u]\nz = 1\n");
        merge(&mut base, &table("[t]\ny = [3]\n[t.u]\nw = 2\n"));
        assert_eq!(base, table("a = 1\n[t]\nx = 1\ny = [3]\n[t.u]\nz = 1\nw = 2\n"));
    }

    #[test]
    fn the_key_is_found_where_it_is_set() {
        let f = |name: &str, text: &str| Fragment {
            path: name.into(),
            text: text.into(),
            table: table(text),
        };
        let frags = [f("a.toml", "[t]\nx = 1\n"), f("b.toml", "[t.u]\nz = 1\n")];
        assert_eq!(origin(&frags, "t.x").map(|f| f.path.clone()), Some("a.toml".into()));
        assert_eq!(origin(&frags, "t.u.z").map(|f| f.path.clone()), Some("b.toml".into()));
        assert!(origin(&frags, "t.y").is_none());
        assert_eq!(key_line("# c\n[t]\nx = 1\n", "t.x"), Some(3));
        assert_eq!(key_line("[a.b]\n", "a.b"), Some(1));
        assert_eq!(key_line("xy = 1\n", "x"), None);
    }

    /// Found by tests/parse_config.rs: a key named like one of another table was reported at
    /// that table's line, and one in an array was blamed on the including file.
    #[test]
    fn the_key_is_found_in_its_own_table_and_array() {
        let text = "[a]\nx = 1\n[b]\nx = 2\ny = [\n  { z = 1 },\n  { z = 2 },\n]\n";
        assert_eq!(key_line(text, "b.x"), Some(4));
        assert_eq!(key_line(text, "b.y[1].z"), Some(7));
        assert_eq!(key_line(text, "b.y[5]"), Some(5), "the deepest part the text has");
        assert_eq!(key_line(text, "b.w"), Some(3), "the table that lacks the key");
        assert_eq!(key_line("include = 3\n", "include"), Some(1));
        let frags = [Fragment { path: "f.toml".into(), text: text.into(), table: table(text) }];
        assert!(origin(&frags, "b.y[1].z").is_some());
        assert!(origin(&frags, "b.y[2].z").is_none());
    }
}
