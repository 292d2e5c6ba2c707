//! A reader for the YAML subset of EuRoC's `sensor.yaml` (OpenCV's `FileStorage` dialect,
//! which starts with the directive `%YAML:1.0` that YAML 1.2 parsers reject).
//!
//! Understood: `#` comments, a leading `%` directive and `---`, top-level `key: value`
//! scalars, inline lists `[a, b, ...]` that may span lines, and one level of nested map
//! (`T_BS:` followed by indented `key: value` lines). Anything else is a syntax error that
//! names the line.

use super::EurocError;
use std::path::{Path, PathBuf};

/// A value: a scalar, an inline list, or (at the top level only) a map.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    /// A plain or quoted scalar, unquoted.
    Scalar(String),
    /// The elements of an inline list, each with the line it starts on.
    List(Vec<(String, usize)>),
    /// A nested map, in file order.
    Map(Vec<Entry>),
}

/// One `key: value` and the line of its key.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    pub key: String,
    pub line: usize,
    pub value: Value,
}

/// A parsed `sensor.yaml`, with typed accessors whose errors name the file, key and line.
#[derive(Debug)]
pub(crate) struct Document {
    path: PathBuf,
    entries: Vec<Entry>,
}

/// An inline list still waiting for its `]`.
struct OpenList {
    key: String,
    line: usize,
    nested: bool,
    elements: Vec<(String, usize)>,
    current: String,
    current_line: usize,
    saw_comma: bool,
}

impl Document {
    /// Parse `text`, the contents of the file at `path` (used in errors only).
    pub fn parse(text: &str, path: &Path) -> Result<Document, EurocError> {
        let syntax = |line: usize, message: String| EurocError::Syntax {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut entries: Vec<Entry> = Vec::new();
        // The indentation of the open map's keys: None when the last top-level key is no map,
        // Some(0) right after `key:` until its first child sets it.
        let mut map_indent: Option<usize> = None;
        let mut open: Option<OpenList> = None;
        let mut started = false;
        for (number, raw) in text.lines().enumerate() {
            let line_no = number + 1;
            let line = strip_comment(raw);
            if let Some(mut list) = open.take() {
                if list.feed(line, line_no).map_err(|(l, m)| syntax(l, m))? {
                    push(&mut entries, list.finish()).map_err(|(l, m)| syntax(l, m))?;
                } else {
                    open = Some(list);
                }
                continue;
            }
            let content = line.trim();
            if content.is_empty() || (!started && (content.starts_with('%') || content == "---")) {
                continue;
            }
            started = true;
            let indent = line.len() - line.trim_start().len();
            if line[..indent].contains('\t') {
                return Err(syntax(line_no, "tabs are not allowed in indentation".into()));
            }
            let (key, rest) = split_key(content).ok_or_else(|| {
                syntax(line_no, format!("expected `key: value`, found `{content}`"))
            })?;
            let nested = indent > 0;
            if nested {
                let Some(expected) = map_indent else {
                    return Err(syntax(line_no, format!("unexpected indentation before `{key}`")));
                };
                if expected == 0 {
                    map_indent = Some(indent);
                } else if expected != indent {
                    return Err(syntax(line_no, format!("`{key}` is not aligned with its map")));
                }
                if rest.is_empty() {
                    return Err(syntax(line_no, format!("`{key}`: maps nest one level only")));
                }
            } else {
                map_indent = None;
            }
            let entry = |value| Entry { key: key.to_string(), line: line_no, value };
            if rest.is_empty() {
                push(&mut entries, (entry(Value::Map(Vec::new())), false))
                    .map_err(|(l, m)| syntax(l, m))?;
                map_indent = Some(0);
            } else if let Some(list_text) = rest.strip_prefix('[') {
                let mut list = OpenList {
                    key: key.to_string(),
                    line: line_no,
                    nested,
                    elements: Vec::new(),
                    current: String::new(),
                    current_line: line_no,
                    saw_comma: false,
                };
                if list.feed(list_text, line_no).map_err(|(l, m)| syntax(l, m))? {
                    push(&mut entries, list.finish()).map_err(|(l, m)| syntax(l, m))?;
                } else {
                    open = Some(list);
                }
            } else if let Some(c) = rest.chars().next().filter(|c| "{|>!&*".contains(*c)) {
                let what = "flow maps, block scalars, tags and anchors are not supported";
                return Err(syntax(line_no, format!("`{key}`: `{c}`: {what}")));
            } else {
                push(&mut entries, (entry(Value::Scalar(unquote(rest))), nested))
                    .map_err(|(l, m)| syntax(l, m))?;
            }
        }
        if let Some(list) = open {
            let message = format!("`{}`: list opened here is never closed with `]`", list.key);
            return Err(syntax(list.line, message));
        }
        Ok(Document { path: path.to_path_buf(), entries })
    }

    /// The file the document was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The entry at `key`; nested keys are joined by `.` (`T_BS.data`).
    pub fn entry(&self, key: &str) -> Result<&Entry, EurocError> {
        let missing =
            |line| EurocError::MissingKey { path: self.path.clone(), key: key.into(), line };
        let (first, child) = match key.split_once('.') {
            Some((first, child)) => (first, Some(child)),
            None => (key, None),
        };
        let top = self.entries.iter().find(|e| e.key == first).ok_or_else(|| missing(None))?;
        let Some(child) = child else { return Ok(top) };
        match &top.value {
            Value::Map(children) => {
                children.iter().find(|e| e.key == child).ok_or_else(|| missing(Some(top.line)))
            }
            _ => Err(self.value_error(first, top.line, "expected a map of keys".into())),
        }
    }

    /// The scalar at `key` and its line.
    pub fn scalar(&self, key: &str) -> Result<(&str, usize), EurocError> {
        let entry = self.entry(key)?;
        match &entry.value {
            Value::Scalar(s) => Ok((s, entry.line)),
            other => Err(self.value_error(
                key,
                entry.line,
                format!("expected a value, found {}", kind(other)),
            )),
        }
    }

    /// The list of exactly `N` numbers at `key`, and the line of the key.
    pub fn numbers<const N: usize>(&self, key: &str) -> Result<([f64; N], usize), EurocError> {
        let entry = self.entry(key)?;
        let Value::List(elements) = &entry.value else {
            let found = kind(&entry.value);
            let message = format!("expected a list of {N} numbers, found {found}");
            return Err(self.value_error(key, entry.line, message));
        };
        if elements.len() != N {
            let message = format!("expected {N} numbers, found {}", elements.len());
            return Err(self.value_error(key, entry.line, message));
        }
        let mut out = [0.0; N];
        for (i, (slot, (text, line))) in out.iter_mut().zip(elements).enumerate() {
            *slot = self.parse_number(key, text, *line, i + 1)?;
        }
        Ok((out, entry.line))
    }

    /// `value` as a whole number in `0..=u32::MAX`; `line` is the line of the value.
    pub fn whole(&self, key: &str, value: f64, line: usize) -> Result<u32, EurocError> {
        if value.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&value) {
            Ok(value as u32)
        } else {
            Err(self.value_error(key, line, format!("{value} is not a whole number ≥ 0")))
        }
    }

    /// The error `key` has a bad value at `line`.
    pub fn value_error(&self, key: &str, line: usize, message: String) -> EurocError {
        EurocError::Value { path: self.path.clone(), line, key: key.into(), message }
    }

    /// List element `element` (1-based) of `key`, at `line`, as a finite number.
    fn parse_number(
        &self,
        key: &str,
        text: &str,
        line: usize,
        element: usize,
    ) -> Result<f64, EurocError> {
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => {
                let message = format!("`{text}` is not a finite number (element {element})");
                Err(self.value_error(key, line, message))
            }
        }
    }
}

impl OpenList {
    /// Consume list text (of `line`) up to `]`; whether the list is now closed. An error has
    /// the line to report.
    fn feed(&mut self, text: &str, line: usize) -> Result<bool, (usize, String)> {
        for (i, c) in text.char_indices() {
            match c {
                ',' | ']' => {
                    let element = unquote(&self.current);
                    self.current.clear();
                    if c == ']' && element.is_empty() && self.elements.is_empty() && !self.saw_comma
                    {
                        // `[]`: an empty list.
                    } else if element.is_empty() {
                        return Err((line, format!("`{}`: empty list element", self.key)));
                    } else {
                        self.elements.push((element, self.current_line));
                    }
                    self.saw_comma |= c == ',';
                    if c == ']' {
                        let after = text[i + 1..].trim();
                        if !after.is_empty() {
                            let message = format!("`{}`: unexpected `{after}` after `]`", self.key);
                            return Err((line, message));
                        }
                        return Ok(true);
                    }
                }
                '[' if line == self.line => {
                    return Err((line, format!("`{}`: nested lists are not supported", self.key)))
                }
                // Most likely the list lacks its `]`, and the next key's list begins.
                '[' => {
                    let message = format!(
                        "`{}`: list opened here is not closed before the `[` on line {line} \
                         (nested lists are not supported)",
                        self.key
                    );
                    return Err((self.line, message));
                }
                // An element's leading blanks are dropped (unquote would trim them), so that
                // whether it has begun is `is_empty`, not a scan: a long blank line stays linear.
                c if c.is_whitespace() && self.current.is_empty() => {}
                c => {
                    if self.current.is_empty() {
                        self.current_line = line;
                    }
                    self.current.push(c);
                }
            }
        }
        if !self.current.is_empty() {
            self.current.push(' ');
        }
        Ok(false)
    }

    fn finish(self) -> (Entry, bool) {
        (Entry { key: self.key, line: self.line, value: Value::List(self.elements) }, self.nested)
    }
}

/// Add a finished entry at the top level, or (`nested`) to the map opened last.
fn push(entries: &mut Vec<Entry>, (entry, nested): (Entry, bool)) -> Result<(), (usize, String)> {
    let target = match entries.last_mut() {
        Some(Entry { value: Value::Map(children), .. }) if nested => children,
        _ => entries,
    };
    if target.iter().any(|e| e.key == entry.key) {
        return Err((entry.line, format!("duplicate key `{}`", entry.key)));
    }
    target.push(entry);
    Ok(())
}

/// `key` and the trimmed rest of `key: rest` (or `key:`); `None` without such a colon.
fn split_key(content: &str) -> Option<(&str, &str)> {
    let bytes = content.as_bytes();
    let colon = (0..bytes.len())
        .find(|&i| bytes[i] == b':' && bytes.get(i + 1).is_none_or(|b| b.is_ascii_whitespace()))?;
    let key = content[..colon].trim();
    (!key.is_empty()).then(|| (key, content[colon + 1..].trim()))
}

/// The line without its comment: `#` at the start or after white space, outside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut previous = ' ';
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            None if c == '#' && previous.is_whitespace() => return &line[..i],
            None => {}
        }
        previous = c;
    }
    line
}

/// A trimmed scalar without its surrounding quotes.
fn unquote(text: &str) -> String {
    let t = text.trim();
    for q in ['"', '\''] {
        if let Some(inner) = t.strip_prefix(q).and_then(|s| s.strip_suffix(q)) {
            return inner.to_string();
        }
    }
    t.to_string()
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Scalar(_) => "a single value",
        Value::List(_) => "a list",
        Value::Map(m) if m.is_empty() => "nothing",
        Value::Map(_) => "a map",
    }
}
