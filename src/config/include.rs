//! `include = [FILE, ...]`: configuration fragments (the ones `dsloc calibrate` writes, say)
//! merged over the file that names them, table by table: a fragment's key replaces the file's,
//! its tables merge into the file's, later fragments win. Errors name the file a key came from.

use super::error::{line_of, parse_toml, ConfigError};
use std::path::{Path, PathBuf};

/// The fragment files `table` includes, resolved against `path`'s folder; `None` when it
/// includes none.
pub(super) fn includes(
    table: &toml::Table,
    path: &Path,
) -> Result<Option<Vec<PathBuf>>, ConfigError> {
    let Some(value) = table.get("include") else { return Ok(None) };
    let bad = |message: String| ConfigError::Parse {
        path: path.to_path_buf(),
        key: "include".into(),
        line: None,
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
            let text = std::fs::read_to_string(path)
                .map_err(|source| ConfigError::Read { path: path.clone(), source })?;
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

/// The last fragment that sets `key` (dotted; its deepest table that exists counts).
pub(super) fn origin<'a>(fragments: &'a [Fragment], key: &str) -> Option<&'a Fragment> {
    fragments.iter().rev().find(|f| depth(&f.table, key) == key.split('.').count())
}

/// How many leading segments of `key` `table` holds.
fn depth(table: &toml::Table, key: &str) -> usize {
    let mut t = table;
    for (i, segment) in key.split('.').enumerate() {
        match t.get(segment) {
            Some(toml::Value::Table(inner)) => t = inner,
            Some(_) => return i + 1,
            None => return i,
        }
    }
    key.split('.').count()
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
    // An unknown key's path ends at its table; the message names the key itself.
    let last = key.rsplit('.').next().unwrap_or(&key).to_string();
    // A missing key is missing from the including file, which must be complete.
    let from = if message.starts_with("missing field") { None } else { origin(fragments, &key) };
    match from {
        Some(f) => ConfigError::Parse {
            path: f.path.clone(),
            line: key_line(&f.text, &last),
            key,
            message,
        },
        None => ConfigError::Parse {
            path: path.to_path_buf(),
            line: key_line(text, &last),
            key,
            message,
        },
    }
}

/// The line of the first `key = ...` (or `[... .key]` header) in `text`.
fn key_line(text: &str, key: &str) -> Option<usize> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        let is_key = t.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with('='));
        let is_header = t.starts_with('[')
            && t.trim_end().trim_end_matches(']').rsplit(['.', '[']).next() == Some(key);
        if is_key || is_header {
            return Some(line_of(text, offset));
        }
        offset += line.len();
    }
    None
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
        assert_eq!(key_line("# c\n[t]\nx = 1\n", "x"), Some(3));
        assert_eq!(key_line("[a.b]\n", "b"), Some(1));
        assert_eq!(key_line("xy = 1\n", "x"), None);
    }
}
