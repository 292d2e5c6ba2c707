//! The keys and tables of a TOML text, line by line, named as the readers name them.

/// A `key = value` of a TOML text.
#[derive(Debug, Clone)]
pub struct TomlKey {
    /// The 1-based line of the key.
    pub line: usize,
    /// The last line of its value (an array may span lines).
    pub end: usize,
    /// Its key path as the readers report it: `objects[2].polygon`.
    pub key: String,
}

/// The keys and table headers of a TOML text (one key per line, `[table]` and `[[array]]`
/// headers, values that may span lines; no multi-line strings), as [`toml_outline`] finds them.
#[derive(Debug, Clone, Default)]
pub struct TomlOutline {
    pub keys: Vec<TomlKey>,
    /// Each header's 1-based line and table path (`floor`, `objects[2]`).
    pub headers: Vec<(usize, String)>,
}

impl TomlOutline {
    /// The first line of the key whose value spans `line` (`line` itself outside values that
    /// span lines): TOML reports an unclosed `[` where it opens.
    pub fn statement_start(&self, line: usize) -> usize {
        self.keys.iter().find(|k| (k.line..=k.end).contains(&line)).map_or(line, |k| k.line)
    }
}

/// The outline of `text`.
pub fn toml_outline(text: &str) -> TomlOutline {
    let mut out = TomlOutline::default();
    let mut table = String::new();
    let mut arrays: std::collections::HashMap<String, usize> = Default::default();
    let mut depth = 0i32;
    for (i, line) in text.lines().enumerate() {
        let code = strip_toml_comment(line).trim();
        if depth > 0 {
            // Inside a value that spans lines.
            depth += bracket_balance(code);
            if let Some(k) = out.keys.last_mut() {
                k.end = i + 1;
            }
            continue;
        }
        if let Some(name) = code.strip_prefix("[[").and_then(|c| c.strip_suffix("]]")) {
            let n = arrays.entry(name.to_string()).or_default();
            table = format!("{name}[{n}]");
            *n += 1;
            out.headers.push((i + 1, table.clone()));
        } else if let Some(name) = code.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
            table = name.to_string();
            out.headers.push((i + 1, table.clone()));
        } else if let Some((key, value)) = code.split_once('=') {
            let key = key.trim();
            let key = if table.is_empty() { key.to_string() } else { format!("{table}.{key}") };
            out.keys.push(TomlKey { line: i + 1, end: i + 1, key });
            depth = bracket_balance(value);
        }
    }
    out
}

/// The line without its `#` comment (outside quotes).
fn strip_toml_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (None, '"' | '\'') => quote = Some(c),
            (None, '#') => return &line[..i],
            _ => {}
        }
    }
    line
}

/// Brackets and braces opened minus closed, outside quotes.
fn bracket_balance(code: &str) -> i32 {
    let mut quote = None;
    let mut balance = 0;
    for c in code.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => balance += 1,
            (None, ']' | '}') => balance -= 1,
            _ => {}
        }
    }
    balance
}

/// Whether `key` lies in the table or list `table`: `a.b.c` in `a.b`, `a.b[2]` in `a.b`.
pub fn within(key: &str, table: &str) -> bool {
    !table.is_empty()
        && key
            .strip_prefix(table)
            .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}
