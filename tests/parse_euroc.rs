//! Generated bad input for the EuRoC reader (issue 17): `sensor.yaml` (EuRoC V1_01_easy's, as
//! shipped) and `data.csv` with one value, list element, row or line spoiled, their bytes
//! edited, cut anywhere. Each case rewrites one file of a folder and opens it with
//! [`EurocStereo::open`], which reads all four: the result is the sequence, or an
//! [`EurocError`] naming the file and the line (and key) the spoiled text is on. A bad row of
//! `data.csv` refuses the folder at that row; a folder that opens has every row intact.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

#[path = "support/fuzz.rs"]
mod fuzz;

use dsloc::dataset::{EurocError, EurocStereo};
use proptest::prelude::*;
use proptest::sample::Index;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// `mav0/cam0/sensor.yaml` of EuRoC V1_01_easy, verbatim.
const CAM0: &str = "%YAML:1.0
# General sensor definitions.
sensor_type: camera
comment: VI-Sensor cam0 (MT9M034)

# Sensor extrinsics wrt. the body-frame.
T_BS:
  cols: 4
  rows: 4
  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
         0.0, 0.0, 0.0, 1.0]

# Camera specific definitions.
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]

";

/// `mav0/cam1/sensor.yaml` of EuRoC V1_01_easy, verbatim.
const CAM1: &str = "%YAML:1.0
# General sensor definitions.
sensor_type: camera
comment: VI-Sensor cam1 (MT9M034)

# Sensor extrinsics wrt. the body-frame.
T_BS:
  cols: 4
  rows: 4
  data: [0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
         0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024,
        -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
         0.0, 0.0, 0.0, 1.0]

# Camera specific definitions.
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [457.587, 456.134, 379.999, 255.238] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.28368365,  0.07451284, -0.00010473, -3.55590700e-05]

";

/// Frames of both cameras.
const ROWS: u64 = 24;

fn stamp(i: u64) -> u64 {
    1_403_715_273_262_142_976 + i * 50_000_000
}

/// `data.csv` as EuRoC writes it: a header comment, then `stamp,file` rows.
static CSV: LazyLock<String> = LazyLock::new(|| {
    let rows: String = (0..ROWS).map(|i| format!("{},{}.png\n", stamp(i), stamp(i))).collect();
    format!("#timestamp [ns],filename\n{rows}")
});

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

/// A folder with both cameras, where each test thread's cases rewrite one file.
struct Folder {
    dir: tempfile::TempDir,
    /// The file of cam0 the last case rewrote.
    spoiled: std::cell::Cell<Option<&'static str>>,
}

impl Folder {
    fn new() -> Folder {
        let dir = tempfile::tempdir().unwrap();
        for (cam, yaml) in [("cam0", CAM0), ("cam1", CAM1)] {
            let cam = dir.path().join("mav0").join(cam);
            std::fs::create_dir_all(&cam).unwrap();
            std::fs::write(cam.join("sensor.yaml"), yaml).unwrap();
            std::fs::write(cam.join("data.csv"), &*CSV).unwrap();
        }
        Folder { dir, spoiled: None.into() }
    }

    fn file(&self, name: &str) -> PathBuf {
        self.dir.path().join("mav0/cam0").join(name)
    }
}

thread_local! {
    static FOLDER: Folder = Folder::new();
}

/// Open the folder of this test thread with cam0's `name` (`sensor.yaml` or `data.csv`)
/// replaced by `bytes`, the other file as shipped.
fn open_with(name: &'static str, bytes: &[u8]) -> (Result<EurocStereo, EurocError>, PathBuf) {
    FOLDER.with(|f| {
        if let Some(other) = f.spoiled.get().filter(|&o| o != name) {
            let valid = if other == "data.csv" { CSV.as_bytes() } else { CAM0.as_bytes() };
            fuzz::overwrite(&f.file(other), valid);
        }
        f.spoiled.set(Some(name));
        let path = f.file(name);
        fuzz::overwrite(&path, bytes);
        (EurocStereo::open(f.dir.path()), path)
    })
}

#[test]
fn the_folder_opens_as_shipped() {
    let (result, _) = open_with("data.csv", CSV.as_bytes());
    let e = result.unwrap();
    assert_eq!((e.pairs.len(), e.unpaired), (ROWS as usize, 0));
    assert_eq!(e.calibration.left.width, 752);
    assert!(ENTRIES.iter().any(|e| e.key == "T_BS.data" && e.end == e.line + 3), "{:?}", *ENTRIES);
    assert_eq!(ENTRIES.len(), 12, "{:?}", *ENTRIES);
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
        entry in any_entry().prop_filter("a list", |e| CAM0.lines().nth(e.line - 1).unwrap().contains('[')),
        element in any::<Index>(),
        value in fuzz::bad_value().prop_filter("one element", |v| !v.contains([',', '[', ']', '#'])),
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

/// Rows to put where a valid one stood.
fn bad_row() -> impl Strategy<Value = String> {
    prop_oneof![
        fuzz::bad_value().prop_map(|v| format!("{v},x.png")),
        fuzz::bad_value().prop_map(|v| format!("{},{v}", stamp(0) + 7)),
        fuzz::bad_value(),
        (0..ROWS).prop_map(|i| format!("{},dup.png", stamp(i))),
        Just(format!("{},a.png,extra", stamp(0) + 7)),
        Just(format!("{};a.png", stamp(0) + 7)),
        Just(format!("{},", stamp(0) + 7)),
        Just(format!(" {} , a.png ", stamp(0) + 7)),
    ]
}

/// A `data.csv` that opened: every valid row of `text` before line `intact_before` is a pair.
fn check_rows_kept(
    opened: &EurocStereo,
    text: &[u8],
    intact_before: usize,
) -> Result<(), TestCaseError> {
    let text = String::from_utf8_lossy(text);
    for (i, row) in text.lines().enumerate().take(intact_before.saturating_sub(1)).skip(1) {
        if row.trim().is_empty() || row.trim().starts_with('#') {
            continue;
        }
        // A stamp cam1 has too is a pair.
        let stamp: u64 = row.split(',').next().unwrap().trim().parse().unwrap();
        let both = (0..ROWS).any(|i| self::stamp(i) == stamp);
        prop_assert!(
            !both || opened.pairs.iter().any(|p| p.stamp_ns == stamp),
            "row {} lost",
            i + 1
        );
    }
    Ok(())
}

/// A `data.csv` error, at a line, naming the file.
fn check_csv_error(e: &EurocError, path: &Path) -> Result<usize, TestCaseError> {
    let EurocError::Csv { path: p, line, .. } = e else {
        return Err(TestCaseError::fail(format!("{e}: not a data.csv error")));
    };
    prop_assert_eq!(p, path);
    prop_assert!(e.to_string().contains(&format!("data.csv:{line}:")), "{e}");
    Ok(*line)
}

proptest! {
    #![proptest_config(fuzz::config("parse_euroc_csv", 0.5))]

    /// One row replaced by a bad stamp or file name, a repeated stamp, too many or too few
    /// fields: the folder is refused at that row (or, for a stamp listed twice, at the second
    /// of the two), or it opens with every other row.
    #[test]
    fn a_bad_row_is_named_by_its_line(row in 2..=ROWS as usize + 1, with in bad_row()) {
        let text = fuzz::replace_line(&CSV, row, &with);
        let (result, path) = open_with("data.csv", text.as_bytes());
        match result {
            Ok(opened) => check_rows_kept(&opened, text.as_bytes(), usize::MAX)?,
            Err(e) => {
                let line = check_csv_error(&e, &path)?;
                let twice = e.to_string().contains("listed twice");
                prop_assert!(line == row || (twice && line > row), "{e}: row {row} spoiled");
            }
        }
    }

    /// Bytes flipped, set, inserted, deleted or cut anywhere: the folder is refused at a line
    /// no earlier than the first edit, or opens with every row before it.
    #[test]
    fn edited_csv_bytes_give_a_named_error(edits in fuzz::edits(4)) {
        let (bytes, first) = fuzz::apply(CSV.as_bytes(), &edits);
        let (result, path) = open_with("data.csv", &bytes);
        let first_line = fuzz::line_at(&bytes, first);
        match result {
            Ok(opened) => check_rows_kept(&opened, &bytes, first_line)?,
            Err(e) => {
                let line = check_csv_error(&e, &path)?;
                prop_assert!(line >= first_line, "{e}: edit at byte {first}");
            }
        }
    }
}

/// `sensor.yaml` and `data.csv` cut at every byte: an error naming the file and a line that
/// exists, or (data.csv) the rows before the cut.
#[test]
fn a_cut_anywhere_gives_a_named_error() {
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
    for cut in 0..=CSV.len() {
        let bytes = &CSV.as_bytes()[..cut];
        let complete = fuzz::line_at(bytes, cut);
        match open_with("data.csv", bytes).0 {
            // A row cut short may still be a row: every one before it is there.
            Ok(opened) => assert!(opened.pairs.len() >= complete.saturating_sub(2), "cut at {cut}"),
            Err(EurocError::Csv { line, .. }) => assert_eq!(line, complete, "cut at {cut}"),
            Err(e) => panic!("cut at {cut}: {e}"),
        }
    }
}

/// CRLF line ends read as LF ones.
#[test]
fn crlf_reads_as_lf() {
    let lf = open_with("sensor.yaml", CAM0.as_bytes()).0.unwrap();
    let crlf = open_with("sensor.yaml", fuzz::crlf(CAM0).as_bytes()).0.unwrap();
    assert_eq!(lf.calibration, crlf.calibration);
    let crlf = open_with("data.csv", fuzz::crlf(&CSV).as_bytes()).0.unwrap();
    assert_eq!(lf.pairs, crlf.pairs);
}

/// Found by this file: a `sensor.yaml` or `data.csv` that is not UTF-8 was refused with the
/// I/O error's message, without its line.
#[test]
fn a_file_that_is_not_utf8_is_refused_at_its_line() {
    let yaml = CAM0.replace("VI-Sensor", "VI-Sens\u{fffd}r").replace('\u{fffd}', "\u{1}");
    let mut bytes = yaml.into_bytes();
    let at = bytes.iter().position(|&b| b == 1).unwrap();
    bytes[at] = 0xff;
    let e = open_with("sensor.yaml", &bytes).0.unwrap_err();
    assert!(matches!(e, EurocError::Syntax { line: 4, .. }), "{e:?}");
    assert!(e.to_string().contains("sensor.yaml:4: not UTF-8 text: byte 0xff at column 17"), "{e}");
    let csv = CSV.replacen(".png", ".p\u{1}g", 3);
    let mut bytes = csv.into_bytes();
    for b in bytes.iter_mut().filter(|b| **b == 1) {
        *b = 0xc3;
    }
    let e = open_with("data.csv", &bytes).0.unwrap_err();
    assert!(matches!(e, EurocError::Csv { line: 2, .. }), "{e:?}");
}
