//! `sensor.yaml`: a value, a list element, a line or bytes spoiled, a cut anywhere.

use super::*;
use dsloc::dataset::EurocError;
use proptest::prelude::*;
use proptest::sample::Index;
use std::path::Path;

/// A `key: value` of the YAML: its lines (a list may span several) and key path.
#[derive(Debug, Clone)]
struct Entry {
    line: usize,
    end: usize,
    key: String,
    indent: usize,
}

/// The entries of `CAM0`.
static ENTRIES: LazyLock<Vec<Entry>> = LazyLock::new(|| {
    let mut out: Vec<Entry> = Vec::new();
    let (mut map, mut open) = (String::new(), false);
    for (i, raw) in CAM0.lines().enumerate() {
        let code = raw.split(" #").next().unwrap();
        if open {
            out.last_mut().unwrap().end = i + 1;
            open = !code.contains(']');
            continue;
        }
        let Some((key, rest)) = code.split_once(':').filter(|_| !code.starts_with(['#', '%']))
        else {
            continue;
        };
        let indent = key.len() - key.trim_start().len();
        let key = key.trim();
        let path = if indent > 0 { format!("{map}.{key}") } else { key.to_string() };
        if indent == 0 {
            map = key.to_string();
        }
        out.push(Entry { line: i + 1, end: i + 1, key: path, indent });
        open = rest.contains('[') && !rest.contains(']');
    }
    out
});

/// The entry whose lines hold `line`, for the line an error at `line` may be reported on (a
/// list's key line).
fn statement_start(line: usize) -> usize {
    ENTRIES.iter().find(|e| (e.line..=e.end).contains(&line)).map_or(line, |e| e.line)
}

/// Whether `e` is a missing nested key reported at its map's line, which precedes an edit on
/// line `edited` (and so is where it was in `CAM0`).
fn at_its_map(e: &EurocError, edited: usize) -> bool {
    let EurocError::MissingKey { key, line: Some(l), .. } = e else { return false };
    let map = key.split('.').next().unwrap_or("");
    *l < edited && ENTRIES.iter().any(|e| e.key == map && e.line == *l)
}

#[test]
fn the_entries_are_found() {
    assert!(ENTRIES.iter().any(|e| e.key == "T_BS.data" && e.end == e.line + 3), "{:?}", *ENTRIES);
    assert_eq!(ENTRIES.len(), 12, "{:?}", *ENTRIES);
    assert_eq!(LISTS.len(), 4, "{:?}", *LISTS);
}

/// The line of a `sensor.yaml` error, when it has one.
fn yaml_line(e: &EurocError) -> Option<usize> {
    match e {
        EurocError::Syntax { line, .. }
        | EurocError::Value { line, .. }
        | EurocError::Unsupported { line, .. }
        | EurocError::NotRigid { line, .. } => Some(*line),
        EurocError::MissingKey { line, .. } => *line,
        _ => None,
    }
}

/// A `sensor.yaml` error: one of the reader's, naming the file.
fn check_yaml_error(e: &EurocError, path: &Path) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(text.contains(&path.display().to_string()), "{text}");
    let yaml = matches!(
        e,
        EurocError::Syntax { .. }
            | EurocError::Value { .. }
            | EurocError::Unsupported { .. }
            | EurocError::NotRigid { .. }
            | EurocError::MissingKey { .. }
            | EurocError::InvalidIntrinsics { .. }
    );
    prop_assert!(yaml, "{text}");
    Ok(())
}

/// The intrinsics keys, which `InvalidIntrinsics` checks together.
const INTRINSICS: [&str; 3] = ["resolution", "intrinsics", "distortion_coefficients"];

/// `e` for the value of `entry` spoiled, its element on `line` when given: a syntax error
/// there or later; a bad value of that key on that line; a rigid-transform or intrinsics
/// problem of the value's kind.
fn check_blames(e: &EurocError, entry: &Entry, line: Option<usize>) -> Result<(), TestCaseError> {
    match e {
        EurocError::Syntax { line: l, .. } => prop_assert!(*l >= entry.line, "{e}"),
        EurocError::Value { key, line: l, .. } | EurocError::Unsupported { key, line: l, .. } => {
            prop_assert_eq!(key, &entry.key, "{}", e);
            prop_assert_eq!(*l, line.unwrap_or(entry.line), "{}", e);
        }
        EurocError::NotRigid { line: l, .. } => {
            prop_assert!(entry.key.starts_with("T_BS"), "{e}");
            prop_assert!(*l == 10, "{e}");
        }
        EurocError::InvalidIntrinsics { problems, .. } => {
            prop_assert!(!problems.is_empty() && INTRINSICS.contains(&entry.key.as_str()), "{e}");
        }
        _ => return Err(TestCaseError::fail(format!("{e}"))),
    }
    Ok(())
}

fn any_entry() -> impl Strategy<Value = &'static Entry> {
    any::<Index>().prop_map(|i| &ENTRIES[i.index(ENTRIES.len())])
}

/// The entries whose value is a list.
static LISTS: LazyLock<Vec<&'static Entry>> = LazyLock::new(|| {
    ENTRIES
        .iter()
        .filter(|e| CAM0.lines().nth(e.line - 1).is_some_and(|l| l.contains('[')))
        .collect()
});

fn any_list() -> impl Strategy<Value = &'static Entry> {
    any::<Index>().prop_map(|i| LISTS[i.index(LISTS.len())])
}

/// The list entries and, for one element, the text with that element replaced by `value`
/// and the element's line.
fn replace_element(entry: &Entry, element: &Index, value: &str) -> Option<(String, usize)> {
    let lines: Vec<&str> = CAM0.split_inclusive('\n').collect();
    let span: String = lines[entry.line - 1..entry.end].concat();
    let open = span.find('[')?;
    let close = span.rfind(']')?;
    let mut starts = vec![open + 1];
    starts.extend(span[open..close].match_indices(',').map(|(i, _)| open + i + 1));
    let k = element.index(starts.len());
    let stop = starts.get(k + 1).map_or(close, |s| s - 1);
    let slot = &span[starts[k]..stop];
    // Keep the element's line: replace what is on its first non-blank line.
    let lead = slot.len() - slot.trim_start().len();
    let from = starts[k] + lead;
    let to = from + span[from..stop].trim_end().len();
    let line = entry.line + span[..from].matches('\n').count();
    let spoiled = format!("{}{value}{}", &span[..from], &span[to..]);
    Some((lines[..entry.line - 1].concat() + &spoiled + &lines[entry.end..].concat(), line))
}

proptest! {
    #![proptest_config(fuzz::config("parse_euroc_yaml", 0.3))]

    /// One value replaced by a wrong shape, a non-finite or out-of-range number, empty or very
    /// long text: the sequence, or an error naming the key and its line.
    #[test]
    fn a_bad_yaml_value_is_named_by_key_and_line(entry in any_entry(), value in fuzz::bad_value()) {
        let key = entry.key.rsplit('.').next().unwrap();
        let line = format!("{}{key}: {value}", " ".repeat(entry.indent));
        let text = fuzz::replace_lines(CAM0, entry.line..=entry.end, &line);
        let (result, path) = open_with("sensor.yaml", text.as_bytes());
        let Err(e) = result else { return Ok(()) };
        check_yaml_error(&e, &path)?;
        check_blames(&e, entry, None)?;
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_euroc_yaml", 0.15))]

    /// One element of a list replaced: the error names the list and the element's line.
    #[test]
    fn a_bad_list_element_is_named_by_its_line(
        entry in any_list(),
        element in any::<Index>(),
        // One element: no list syntax, no comment.
        value in fuzz::bad_value().prop_map(|v| v.replace([',', '[', ']', '#'], "")),
    ) {
        let (text, line) = replace_element(entry, &element, &value).unwrap();
        let (result, path) = open_with("sensor.yaml", text.as_bytes());
        let Err(e) = result else { return Ok(()) };
        check_yaml_error(&e, &path)?;
        // A bad element, or (empty, a whole new list) the list at its key.
        if matches!(e, EurocError::Value { line: l, .. } if l == entry.line) {
            check_blames(&e, entry, Some(entry.line))?;
        } else {
            check_blames(&e, entry, Some(line))?;
        }
    }

    /// A line deleted, doubled, cut, with bad UTF-8, a CR or 50 kB of blanks: the sequence, or
    /// an error naming the file and the line (or, inside a list, its key's line).
    #[test]
    fn an_edited_yaml_line_is_named_by_its_line(line in any::<Index>(), edit in fuzz::line_edit()) {
        let line = line.index(CAM0.lines().count()) + 1;
        let (result, path) = open_with("sensor.yaml", &fuzz::edit_line(CAM0, line, &edit));
        let Err(e) = result else { return Ok(()) };
        check_yaml_error(&e, &path)?;
        if let Some(l) = yaml_line(&e).filter(|_| !at_its_map(&e, line)) {
            prop_assert!((statement_start(line)..=line + 1).contains(&l), "{e}: line {line} edited");
        }
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_euroc_yaml", 0.4))]

    /// Bytes flipped, set, inserted, deleted or cut anywhere: the sequence, or an error naming
    /// the file, and a line no earlier than the first edit (or its list's key).
    #[test]
    fn edited_yaml_bytes_give_a_named_error(edits in fuzz::edits(4)) {
        let (bytes, first) = fuzz::apply(CAM0.as_bytes(), &edits);
        let (result, path) = open_with("sensor.yaml", &bytes);
        let Err(e) = result else { return Ok(()) };
        check_yaml_error(&e, &path)?;
        let first_line = fuzz::line_at(&bytes, first);
        if let Some(l) = yaml_line(&e).filter(|_| !at_its_map(&e, first_line)) {
            let start = statement_start(first_line);
            prop_assert!(l >= start, "{e}: edit at byte {first}");
            prop_assert!(l <= fuzz::line_at(&bytes, bytes.len()), "{e}");
        }
    }
}

/// `sensor.yaml` cut at every byte: an error naming the file and a line that exists.
#[test]
fn a_cut_anywhere_in_sensor_yaml_gives_a_named_error() {
    // Only a cut in the last key's value can leave a file that reads (`1.76187114e-0`).
    let last = CAM0.find("distortion_coefficients").unwrap();
    for cut in 0..=CAM0.len() {
        let bytes = &CAM0.as_bytes()[..cut];
        let (result, path) = open_with("sensor.yaml", bytes);
        let Err(e) = result else {
            assert!(cut > last, "cut at {cut}: opened");
            continue;
        };
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        if let Some(l) = yaml_line(&e) {
            assert!(l <= fuzz::line_at(bytes, cut), "cut at {cut}: {e}");
        }
    }
}
