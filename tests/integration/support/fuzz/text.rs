//! Bad values and line edits of a valid text.

use proptest::prelude::*;
use proptest::sample::Index;

/// Values to put where a valid one stood: wrong types, non-finite and out-of-range numbers
/// (finite ones too that a unit change, m to mm, takes past f64), empty and very long text, in
/// the spellings of TOML, YAML and CSV.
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
        "1e306",
        "-2.5e305",
        "1.7976931348623157e308",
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
                out.extend_from_slice(&body.as_bytes()[..at(i)]);
                out.extend_from_slice(newline.as_bytes());
            }
            LineEdit::BadUtf8(i) => {
                let k = at(i);
                out.extend_from_slice(&body.as_bytes()[..k]);
                out.extend_from_slice(b"\xff\xfe");
                out.extend_from_slice(&body.as_bytes()[k..]);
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

/// `text` with every line ending in `\r\n`.
pub fn crlf(text: &str) -> String {
    text.replace('\n', "\r\n")
}
