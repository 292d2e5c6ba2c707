//! Generated bad input for the parsers that read the outside world (issue 17): the case count
//! every parser's properties share, byte edits of a valid input, line edits of a valid text,
//! and the bad values they splice in. Include with `#[path = "support/fuzz.rs"] mod fuzz;`
//! (from `hal/tests`: `#[path = "../../tests/support/fuzz.rs"]`).
//!
//! Each parser runs [`parser_cases`] cases in all (10^5, or `DSLOC_FUZZ_CASES`; `make fuzz`
//! sets it large), split over its properties by their share:
//!
//! ```ignore
//! proptest! {
//!     // This block's properties run 40 % of the parser's cases each; failures are saved
//!     // to proptest-regressions/tests/parse_world.txt and replayed first on the next run.
//!     #![proptest_config(fuzz::config("parse_world", 0.4))]
//!     #[test]
//!     fn edited_bytes_give_a_named_error(edits in fuzz::edits(4)) {
//!         let (bytes, first) = fuzz::apply(WORLD.as_bytes(), &edits);
//!         ...
//!     }
//! }
//! ```
//!
//! Each case must be cheap (tens of µs): build valid fixtures once per test, not per case, and
//! write files with [`overwrite`].
#![allow(dead_code)] // each test file uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, FileFailurePersistence};
use std::io::Write;
use std::path::Path;

/// Cases per parser in `make test`.
pub const DEFAULT_PARSER_CASES: u32 = 100_000;

/// The environment variable that sets the cases per parser (`make fuzz`).
pub const CASES_VAR: &str = "DSLOC_FUZZ_CASES";

/// Cases per parser: `DSLOC_FUZZ_CASES` when set, else [`DEFAULT_PARSER_CASES`].
pub fn parser_cases() -> u32 {
    match std::env::var(CASES_VAR) {
        Ok(text) => text.trim().parse().unwrap_or_else(|_| {
            panic!("{CASES_VAR}={text:?}: expected a whole number of cases per parser")
        }),
        Err(_) => DEFAULT_PARSER_CASES,
    }
}

/// The configuration of a property that runs `share` of its parser's cases (at least one),
/// saving failures to `proptest-regressions/tests/{name}.txt` in the package (the test's
/// working directory), which the next run replays first.
pub fn config(name: &str, share: f64) -> Config {
    let cases = ((f64::from(parser_cases()) * share).ceil() as u32).max(1);
    let file: &'static str = Box::leak(format!("proptest-regressions/tests/{name}.txt").into());
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(file))),
        // Shrinking a 10^5-case failure to its smallest input is worth a little time.
        max_shrink_iters: 4096,
        ..Config::default()
    }
}

/// Replace the contents of `path` with `bytes`, writing in place: truncating a file to zero
/// and rewriting it costs ~10× more on ext4 than the parse of a small input.
pub fn overwrite(path: &Path, bytes: &[u8]) {
    let mut file =
        std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(path).unwrap();
    file.write_all(bytes).unwrap();
    file.set_len(bytes.len() as u64).unwrap();
}

/// One edit of a byte string; positions are fractions of the length at the time of the edit.
#[derive(Debug, Clone)]
pub enum Edit {
    /// Flip one bit of a byte.
    Flip { at: Index, bit: u8 },
    /// Overwrite a byte.
    Set { at: Index, byte: u8 },
    /// Insert bytes before a position.
    Insert { at: Index, bytes: Vec<u8> },
    /// Remove up to `len` bytes from a position.
    Delete { at: Index, len: usize },
    /// Cut the input at a position.
    Truncate { at: Index },
}

/// Bytes worth inserting: structure characters of the text formats, a CR, invalid UTF-8,
/// and anything.
fn inserted_bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::sample::select(
            [
                &b"\n"[..],
                b"\r\n",
                b"\r",
                b",",
                b":",
                b"=",
                b"[",
                b"]",
                b"{",
                b"}",
                b"\"",
                b"'",
                b"#",
                b"\t",
                b" ",
                b"-",
                b".",
                b"0",
                b"9",
                b"e",
                b"\xff",
                b"\xc3",
                b"\xe2\x82",
                b"\0",
                b"nan",
                b"inf",
                b"[[",
                b"\"\"\"",
                b"99999999999999999999"
            ]
            .to_vec()
        )
        .prop_map(<[u8]>::to_vec),
        proptest::collection::vec(any::<u8>(), 1..8),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        3 => (any::<Index>(), 0..8u8).prop_map(|(at, bit)| Edit::Flip { at, bit }),
        2 => (any::<Index>(), any::<u8>()).prop_map(|(at, byte)| Edit::Set { at, byte }),
        2 => (any::<Index>(), inserted_bytes()).prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        2 => (any::<Index>(), 1..16usize).prop_map(|(at, len)| Edit::Delete { at, len }),
        1 => any::<Index>().prop_map(|at| Edit::Truncate { at }),
    ]
}

/// One to `max` edits.
pub fn edits(max: usize) -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec(edit(), 1..=max)
}

/// `input` with `edits` applied in order, and the first byte offset an edit touched (every
/// byte before it is as in `input`).
pub fn apply(input: &[u8], edits: &[Edit]) -> (Vec<u8>, usize) {
    let mut out = input.to_vec();
    let mut first = input.len();
    for edit in edits {
        // A position in 0..len (0..=len for an insertion or a cut).
        let at = |i: &Index, len: usize| if len == 0 { 0 } else { i.index(len) };
        let touched = match edit {
            Edit::Flip { at: i, bit } if !out.is_empty() => {
                let k = at(i, out.len());
                out[k] ^= 1 << bit;
                k
            }
            Edit::Set { at: i, byte } if !out.is_empty() => {
                let k = at(i, out.len());
                out[k] = *byte;
                k
            }
            Edit::Insert { at: i, bytes } => {
                let k = at(i, out.len() + 1);
                out.splice(k..k, bytes.iter().copied());
                k
            }
            Edit::Delete { at: i, len } if !out.is_empty() => {
                let k = at(i, out.len());
                out.drain(k..(k + len).min(out.len()));
                k
            }
            Edit::Truncate { at: i } => {
                let k = at(i, out.len() + 1);
                out.truncate(k);
                k
            }
            _ => continue,
        };
        first = first.min(touched);
    }
    (out, first)
}

/// The 1-based line holding byte `offset` of `bytes` (the line count + 1 past the end of a
/// text ending in a newline).
pub fn line_at(bytes: &[u8], offset: usize) -> usize {
    bytes[..offset.min(bytes.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Values to put where a valid one stood: wrong types, non-finite and out-of-range numbers,
/// empty and very long text, in the spellings of TOML, YAML and CSV.
pub fn bad_value() -> impl Strategy<Value = String> {
    let fixed = [
        "nan",
        "-nan",
        "+nan",
        "NaN",
        ".nan",
        ".inf",
        "inf",
        "-inf",
        "+inf",
        "Infinity",
        "1e309",
        "-1e309",
        "1e-400",
        "0",
        "-0",
        "-1",
        "-0.0",
        "0.0",
        "1",
        "2",
        "-1e-300",
        "1e300",
        "-1e300",
        "4294967295",
        "4294967296",
        "-2147483649",
        "9223372036854775807",
        "9223372036854775808",
        "18446744073709551616",
        "-9223372036854775809",
        "99999999999999999999999999999",
        "0x10",
        "0o7",
        "0b1",
        "1_000",
        "1e3",
        "1.",
        ".5",
        "+5",
        "5e",
        "true",
        "false",
        "yes",
        "~",
        "null",
        "\"text\"",
        "\"\"",
        "'x'",
        "\"nan\"",
        "\"1\"",
        "[]",
        "[1, 2, 3]",
        "[\"a\"]",
        "[[1, 2], [3, 4]]",
        "[1, \"a\"]",
        "[nan, inf]",
        "{}",
        "{ a = 1 }",
        "{ mean = 0.0 }",
        "1979-05-27T07:32:00Z",
        "",
        "\"unterminated",
        "[1, 2",
        "1, 2",
        "a b c",
        "\u{e9}",
        "\"\u{e9}\u{1f600}\"",
    ];
    prop_oneof![
        4 => proptest::sample::select(fixed.to_vec()).prop_map(str::to_string),
        1 => any::<f64>().prop_map(|v| format!("{v:?}")),
        1 => any::<i64>().prop_map(|v| v.to_string()),
        1 => any::<u64>().prop_map(|v| v.to_string()),
        1 => "[ -~]{0,16}",
        1 => (1000..20_000usize).prop_map(|n| "9".repeat(n)),
        1 => (1000..20_000usize).prop_map(|n| format!("\"{}\"", "x".repeat(n))),
    ]
}

/// Whether `value` is a non-finite number in some spelling (`nan`, `-inf`, `.inf`, `1e309`,
/// ...): what a parser of finite quantities must refuse.
pub fn is_non_finite(value: &str) -> bool {
    let v = value.trim().trim_start_matches(['+', '-']).trim_start_matches('.');
    let lower = v.to_ascii_lowercase();
    lower == "nan"
        || lower == "inf"
        || lower == "infinity"
        || value.parse::<f64>().is_ok_and(|x| !x.is_finite())
}

/// How a line of a valid text is changed.
#[derive(Debug, Clone)]
pub enum LineEdit {
    /// The line is removed.
    Delete,
    /// The line is written twice.
    Duplicate,
    /// The line is cut after this many characters.
    Cut(Index),
    /// Invalid UTF-8 is put into the line.
    BadUtf8(Index),
    /// The line ends in `\r\n`.
    CrLf,
    /// The line is padded with this many spaces before its end (a very long line).
    Long(usize),
}

pub fn line_edit() -> impl Strategy<Value = LineEdit> {
    prop_oneof![
        Just(LineEdit::Delete),
        Just(LineEdit::Duplicate),
        any::<Index>().prop_map(LineEdit::Cut),
        any::<Index>().prop_map(LineEdit::BadUtf8),
        Just(LineEdit::CrLf),
        (1000..50_000usize).prop_map(LineEdit::Long),
    ]
}

/// `text` with its 1-based line `line` changed by `edit`, as bytes.
pub fn edit_line(text: &str, line: usize, edit: &LineEdit) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len() + 16);
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 != line {
            out.extend_from_slice(l.as_bytes());
            continue;
        }
        let body = l.strip_suffix('\n').unwrap_or(l);
        let newline = if l.ends_with('\n') { "\n" } else { "" };
        let at = |i: &Index| {
            let ends: Vec<usize> =
                body.char_indices().map(|(k, _)| k).chain([body.len()]).collect();
            ends[i.index(ends.len())]
        };
        match edit {
            LineEdit::Delete => {}
            LineEdit::Duplicate => {
                out.extend_from_slice(l.as_bytes());
                out.extend_from_slice(body.as_bytes());
                out.extend_from_slice(b"\n");
            }
            LineEdit::Cut(i) => {
                out.extend_from_slice(body[..at(i)].as_bytes());
                out.extend_from_slice(newline.as_bytes());
            }
            LineEdit::BadUtf8(i) => {
                let k = at(i);
                out.extend_from_slice(body[..k].as_bytes());
                out.extend_from_slice(b"\xff\xfe");
                out.extend_from_slice(body[k..].as_bytes());
                out.extend_from_slice(newline.as_bytes());
            }
            LineEdit::CrLf => {
                out.extend_from_slice(body.as_bytes());
                out.extend_from_slice(b"\r\n");
            }
            LineEdit::Long(n) => {
                out.extend_from_slice(body.as_bytes());
                out.extend(std::iter::repeat_n(b' ', *n));
                out.extend_from_slice(newline.as_bytes());
            }
        }
    }
    out
}

/// `text` with line `line` (1-based) replaced by `with` (which may hold several lines).
pub fn replace_line(text: &str, line: usize, with: &str) -> String {
    replace_lines(text, line..=line, with)
}

/// `text` with the 1-based lines `lines` replaced by `with`.
pub fn replace_lines(text: &str, lines: std::ops::RangeInclusive<usize>, with: &str) -> String {
    let mut out = String::with_capacity(text.len() + with.len());
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == *lines.start() {
            out.push_str(with);
            if l.ends_with('\n') && !with.ends_with('\n') {
                out.push('\n');
            }
        } else if !lines.contains(&(i + 1)) {
            out.push_str(l);
        }
    }
    out
}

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

/// `text` with every line ending in `\r\n`.
pub fn crlf(text: &str) -> String {
    text.replace('\n', "\r\n")
}
