//! Generated bad input for the world reader (issue 17): config/worlds/lab.toml cut into small
//! worlds (its name, sky and floor, and one object each; a ChArUco board), each with one value,
//! key or line spoiled or its bytes edited. Every result is the world or a [`WorldError`]
//! naming the file, the key, and the line the spoiled text is on where the error has one.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

#[path = "../../tests/integration/support/fuzz/mod.rs"]
mod fuzz;
#[path = "../../tests/integration/support/temp.rs"]
mod temp;

use dsloc_hal::sim::world::{World, WorldError};
use proptest::prelude::*;
use proptest::sample::Index;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// A board, which the lab has none of.
const BOARD: &str = "\n[[boards]]\nname = \"charuco\"\ncols = 5\nrows = 4\nsquare_mm = 40.0\n\
                     margin_mm = 20.0\ncenter_mm = [1500.0, 0.0, 600.0]\nyaw_deg = 180.0\n\
                     pitch_deg = 5.0\nroll_deg = 1.0\nblack = 30\nwhite = 220\nmarker_mm = 30.0\n";

/// A small world: its text and outline.
struct Doc {
    text: String,
    outline: fuzz::TomlOutline,
}

impl std::fmt::Debug for Doc {
    /// Its last table: the text would drown a failure's report.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = self.text.lines().rev().find(|l| l.starts_with("name =")).unwrap_or("");
        write!(f, "the world of {name}")
    }
}

/// The lab's preamble (name, sky, floor) with each of its objects, and with the board.
static DOCS: LazyLock<Vec<Doc>> = LazyLock::new(|| {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/lab.toml");
    let lab = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = lab.split_inclusive('\n').collect();
    let objects: Vec<usize> = fuzz::toml_outline(&lab)
        .headers
        .iter()
        .filter(|(_, t)| t.starts_with("objects["))
        .map(|(l, _)| l - 1)
        .collect();
    let start = lines.iter().position(|l| l.starts_with("name =")).unwrap();
    let preamble: String = lines[start..objects[0]].concat();
    let ends = objects.iter().skip(1).copied().chain([lines.len()]);
    let texts =
        objects.iter().zip(ends).map(|(&a, b)| format!("{preamble}{}", lines[a..b].concat()));
    texts
        .chain([format!("{preamble}{BOARD}")])
        .map(|text| Doc { outline: fuzz::toml_outline(&text), text })
        .collect()
});

#[test]
fn each_world_is_valid() {
    assert!(DOCS.len() >= 30, "{} worlds", DOCS.len());
    for d in DOCS.iter() {
        if let Err(e) = World::from_toml_str(&d.text, "w.toml") {
            panic!("{e}\n{}", d.text);
        }
    }
}

/// Where each test thread writes its world file (the cases of a property run on its thread).
struct Folder {
    _dir: temp::TestDir,
    world: PathBuf,
}

thread_local! {
    static FOLDER: Folder = {
        let dir = temp::temp_dir("parse_world");
        let world = dir.path().join("world.toml");
        Folder { _dir: dir, world }
    };
}

fn case_world() -> PathBuf {
    FOLDER.with(|f| f.world.clone())
}

fn any_doc() -> impl Strategy<Value = &'static Doc> {
    (0..DOCS.len()).prop_map(|i| &DOCS[i])
}

fn any_key() -> impl Strategy<Value = (&'static Doc, &'static fuzz::TomlKey)> {
    (any_doc(), any::<Index>())
        .prop_map(|(d, i)| (d, &d.outline.keys[i.index(d.outline.keys.len())]))
}

fn check_names_the_file(e: &WorldError, name: &str) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(text.contains(name), "{text}");
    if let WorldError::Parse { line, .. } = e {
        prop_assert!(*line > 0, "{text}: no line");
    }
    Ok(())
}

proptest! {
    #![proptest_config(fuzz::config("parse_world", 0.3))]

    /// One value replaced by a wrong type, a non-finite or out-of-range number, empty or very
    /// long text: the world, or an error naming the key (and its line, or a later one for a
    /// TOML syntax error such as an unclosed `[`).
    #[test]
    fn a_bad_value_is_named_by_key_and_line((d, k) in any_key(), value in fuzz::bad_value()) {
        let leaf = k.key.rsplit('.').next().unwrap();
        let text = fuzz::replace_lines(&d.text, k.line..=k.end, &format!("{leaf} = {value}"));
        let Err(e) = World::from_toml_str(&text, "w.toml") else { return Ok(()) };
        check_names_the_file(&e, "w.toml")?;
        match &e {
            WorldError::Parse { key, line, .. } if key.is_empty() => {
                prop_assert!(*line >= k.line, "{e}: before line {}", k.line);
            }
            WorldError::Parse { key, line, .. } => {
                prop_assert!(key.starts_with(&k.key), "{e}: not {}", k.key);
                prop_assert_eq!(*line, k.line, "{}", e);
            }
            // The key, a part of it (a point of a polygon), the object holding it (a check of
            // its keys together), or a key whose check names it (top_mm above bottom_mm).
            WorldError::Invalid { key, reason, .. } => prop_assert!(
                key.starts_with(&k.key) || fuzz::within(&k.key, key) || reason.contains(leaf),
                "{e}: not {}", k.key
            ),
            WorldError::Read { .. } => return Err(TestCaseError::fail(format!("{e}"))),
        }
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_world", 0.2))]

    /// A line deleted, doubled, cut, with bad UTF-8, a CR or 50 kB of blanks, read from the
    /// file: the world, or an error naming the file and that line (a later one where a cut
    /// header or an unclosed `[` moves the trouble on).
    #[test]
    fn an_edited_line_is_named_by_its_line(
        d in any_doc(),
        line in any::<Index>(),
        edit in fuzz::line_edit(),
    ) {
        let path = case_world();
        let line = line.index(d.text.lines().count()) + 1;
        fuzz::overwrite(&path, &fuzz::edit_line(&d.text, line, &edit));
        let Err(e) = World::load(&path) else { return Ok(()) };
        check_names_the_file(&e, "world.toml")?;
        let edited = d.text.lines().nth(line - 1).unwrap().trim_start();
        let start = d.outline.statement_start(line);
        match (&e, &edit) {
            (WorldError::Parse { message, .. }, _) if message.starts_with("missing field") => {}
            (WorldError::Parse { line: l, .. }, fuzz::LineEdit::Duplicate) => {
                prop_assert_eq!(*l, line + 1, "{}", e);
            }
            (WorldError::Parse { line: l, .. }, fuzz::LineEdit::Delete) => {
                prop_assert!(*l >= start, "{}", e);
            }
            (WorldError::Parse { line: l, .. }, fuzz::LineEdit::Cut(_)) if edited.starts_with('[') => {
                prop_assert!(*l >= start, "{}", e);
            }
            (WorldError::Parse { key, line: l, .. }, _) if key.is_empty() => {
                prop_assert!(*l >= start, "{}", e);
            }
            (WorldError::Parse { line: l, .. }, _) => prop_assert_eq!(*l, line, "{}", e),
            (WorldError::Invalid { .. }, _) => {}
            (WorldError::Read { .. }, _) => return Err(TestCaseError::fail(format!("{e}"))),
        }
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_world", 0.15))]

    /// A key the format does not have, in any table: an error naming it and its line.
    #[test]
    fn an_unknown_key_is_named_by_key_and_line(
        d in any_doc(),
        at in any::<Index>(),
        name in "[a-z][a-z_]{0,12}",
    ) {
        let o = &d.outline;
        let table_of = |key: &str| key.rsplit_once('.').map_or(String::new(), |(t, _)| t.to_string());
        let after: Vec<(usize, String)> = o.headers.iter().cloned()
            .chain(o.keys.iter().map(|k| (k.end, table_of(&k.key))))
            .collect();
        let (line, table) = &after[at.index(after.len())];
        let name = format!("x{name}");
        let original = d.text.lines().nth(line - 1).unwrap();
        let text = fuzz::replace_line(&d.text, *line, &format!("{original}\n{name} = 1"));
        let e = World::from_toml_str(&text, "w.toml").unwrap_err();
        let WorldError::Parse { key, line: l, .. } = &e else {
            return Err(TestCaseError::fail(format!("{e}")));
        };
        let want = if table.is_empty() { name } else { format!("{table}.{name}") };
        prop_assert_eq!(key, &want, "{}", e);
        prop_assert_eq!(*l, line + 1, "{}", e);
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_world", 0.35))]

    /// Bytes flipped, set, inserted, deleted or cut anywhere, read from the file: the world,
    /// or an error naming the file, and a line no earlier than the first edit.
    #[test]
    fn edited_bytes_give_a_named_error(d in any_doc(), edits in fuzz::edits(4)) {
        let path = case_world();
        let (bytes, first) = fuzz::apply(d.text.as_bytes(), &edits);
        fuzz::overwrite(&path, &bytes);
        let Err(e) = World::load(&path) else { return Ok(()) };
        check_names_the_file(&e, "world.toml")?;
        match &e {
            WorldError::Parse { message, .. } if message.starts_with("missing field") => {}
            WorldError::Parse { line, .. } => {
                // An unclosed `[` is reported where it opens.
                        let start = d.outline.statement_start(fuzz::line_at(&bytes, first));
                        prop_assert!(*line >= start, "{e}: edit at byte {first}");
                prop_assert!(*line <= fuzz::line_at(&bytes, bytes.len()), "{e}");
            }
            WorldError::Invalid { key, .. } => prop_assert!(!key.is_empty(), "{e}"),
            WorldError::Read { .. } => return Err(TestCaseError::fail(format!("{e}"))),
        }
    }
}

/// Every prefix of every world, cut at each character: the world or an error naming the file
/// and a line that exists.
#[test]
fn a_cut_anywhere_gives_a_named_error() {
    let mut cuts = 0;
    for d in DOCS.iter() {
        for cut in (0..=d.text.len()).filter(|&c| d.text.is_char_boundary(c)) {
            let text = &d.text[..cut];
            cuts += 1;
            if let Err(e) = World::from_toml_str(text, "w.toml") {
                assert!(e.to_string().contains("w.toml"), "{e}");
                if let WorldError::Parse { line, .. } = &e {
                    assert!((1..=text.lines().count() + 1).contains(line), "cut at {cut}: {e}");
                }
            }
        }
    }
    assert!(cuts > 10_000, "{cuts} cuts");
    eprintln!("{cuts} cuts");
}

/// CRLF line ends read as LF ones.
#[test]
fn crlf_reads_as_lf() {
    for d in DOCS.iter() {
        let lf = World::from_toml_str(&d.text, "w.toml").unwrap();
        let crlf = World::from_toml_str(&fuzz::crlf(&d.text), "w.toml").unwrap();
        assert_eq!(lf, crlf);
    }
}

/// Found by this file: a world file that is not UTF-8 was refused without its line.
#[test]
fn a_file_that_is_not_utf8_is_refused_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, b"name = \"lab\"\n# caf\xe9\n").unwrap();
    let e = World::load(&path).unwrap_err();
    assert!(matches!(e, WorldError::Parse { line: 2, .. }), "{e:?}");
    assert!(e.to_string().contains("bad.toml:2: not UTF-8 text: byte 0xe9"), "{e}");
}

/// Found by this file: a face past the end of a polygon that was made shorter was reported
/// without naming the polygon.
#[test]
fn a_face_past_the_polygon_names_the_polygon() {
    let text = "name = \"w\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\nclosed = false\n\
                polygon = [[1, 2], [3000, 4]]\ntop_mm = 100\n\
                faces = [{ edge = 2, texture = { base = 10 } }]\n";
    let e = World::from_toml_str(text, "w.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "w.toml: objects[0].faces[0].edge: 2 is past the last face of its polygon (1 faces, 0..1)"
    );
}

/// Found by this file: the keys that caused a problem were missing from its message, when the
/// closing edge of a polyline made closed crosses it, and when a ChArUco board had too many
/// rows for the dictionary.
#[test]
fn the_cause_of_a_problem_is_named() {
    let zigzag = "name = \"w\"\n[[objects]]\nname = \"z\"\nkind = \"wall\"\n\
                  polygon = [[0, 0], [1000, 0], [1000, 1000], [2000, 1500]]\ntop_mm = 100\n";
    let e = World::from_toml_str(zigzag, "w.toml").unwrap_err();
    assert!(
        e.to_string().contains("edges 1 and 3 cross (edge 3 closes the polygon: closed = true)"),
        "{e}"
    );
    let board = BOARD.replace("rows = 4", "rows = 16");
    let e = World::from_toml_str(&format!("name = \"w\"\n{board}"), "w.toml").unwrap_err();
    assert!(e.to_string().contains("a 5x16 (cols x rows) ChArUco board has 51 markers"), "{e}");
}
