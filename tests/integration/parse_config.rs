//! Generated bad input for the configuration reader (issue 17): config/dsloc.toml with one
//! value, key or line spoiled, its bytes edited, and included fragments spoiled the same way.
//! Every result is the configuration or a [`ConfigError`] naming the file, and the key and the
//! line the spoiled text is on. The cases run by table group of the shipped file (`[devices]`,
//! `[sim.*]`, ...), each group a document of its own, so that a case costs tens of µs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use crate::support::{fuzz, temp_dir, TestDir};

use dsloc::config::{Config, ConfigError};
use proptest::prelude::*;
use proptest::sample::Index;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// The simulator's world for these documents: one wall, so that validation reads it fast.
const WORLD: &str = "name = \"fuzz\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\n\
                     closed = false\npolygon = [[2000, 1000], [2000, -1000]]\ntop_mm = 2400\n";

/// The shipped file cut into documents, one per table (the `[calibration.*]` tables together,
/// which the format wants whole; the preamble with `include` goes with the first), each valid
/// on its own.
struct Group {
    text: String,
    outline: fuzz::TomlOutline,
}

static GROUPS: LazyLock<Vec<Group>> = LazyLock::new(|| {
    let path = repo().join("config/dsloc.toml");
    let text = std::fs::read_to_string(path).unwrap();
    // (the document's last table, its text)
    let mut texts: Vec<(Option<String>, String)> = vec![(None, String::new())];
    for line in text.split_inclusive('\n') {
        let (last, body) = texts.last_mut().unwrap();
        let Some(h) = header(line) else {
            body.push_str(line);
            continue;
        };
        // The calibration is read whole, and a nested table such as [fusion.odometry.model]
        // is required by its parent.
        let together = last.as_deref().is_some_and(|l| {
            (l.starts_with("calibration.") && h.starts_with("calibration."))
                || (l.contains('.') && h.starts_with(&format!("{l}.")))
        });
        if last.is_none() || together {
            *last = Some(h.to_string());
            body.push_str(line);
        } else {
            texts.push((Some(h.to_string()), line.to_string()));
        }
    }
    texts.into_iter().map(|(_, text)| Group { outline: fuzz::toml_outline(&text), text }).collect()
});

impl std::fmt::Debug for Group {
    /// Its first table: the whole text would drown a failure's report.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let first = self.outline.headers.first().map_or("(no table)", |(_, t)| t.as_str());
        write!(f, "the group of [{first}]")
    }
}

/// The dotted name of a `[table]` header line.
fn header(line: &str) -> Option<&str> {
    let t = line.split('#').next().unwrap_or("").trim();
    t.strip_prefix('[')?.strip_suffix(']').filter(|h| !h.starts_with('['))
}

/// A folder with the world the documents name, and where each case writes its files.
struct Folder {
    _dir: TestDir,
    config: PathBuf,
}

fn folder() -> Folder {
    let dir = temp_dir("parse_config");
    std::fs::create_dir(dir.path().join("worlds")).unwrap();
    std::fs::write(dir.path().join("worlds/lab.toml"), WORLD).unwrap();
    let config = dir.path().join("dsloc.toml");
    Folder { _dir: dir, config }
}

/// Every group parses as it is: the base every case spoils.
#[test]
fn each_group_of_the_shipped_file_is_valid_alone() {
    let f = folder();
    let config = &f.config;
    assert!(GROUPS.len() >= 30, "{} groups", GROUPS.len());
    for g in GROUPS.iter() {
        if let Err(e) = Config::from_toml_str(&g.text, config) {
            panic!("{e}\n{}", g.text);
        }
        assert!(!g.outline.keys.is_empty());
    }
}

/// The error names the file.
fn check_names_the_file(e: &ConfigError, file: &Path) -> Result<(), TestCaseError> {
    let text = e.to_string();
    let name = file.file_name().unwrap().to_string_lossy();
    prop_assert!(text.contains(&*name), "{text}");
    Ok(())
}

/// `e`, for the value of `key` on line `line` spoiled: a parse error names the key and its
/// line, or is TOML's own syntax error there or later (an unclosed `[` is found where the text
/// stops making sense); an invalid value is listed under the key or one that names it.
fn check_blames(e: &ConfigError, key: &str, line: usize) -> Result<(), TestCaseError> {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    match e {
        ConfigError::Parse { key: k, line: Some(l), .. } if k == "(file)" => {
            prop_assert!(*l >= line, "{e}: before line {line}");
        }
        ConfigError::Parse { key: k, line: l, .. } => {
            prop_assert!(k.starts_with(key), "{e}: not {key}");
            prop_assert_eq!(*l, Some(line), "{}", e);
        }
        // The key, a key in its table (a list's element), a table holding it (a check of the
        // table's keys together), or a key whose check names it.
        ConfigError::Invalid { problems, .. } => prop_assert!(
            problems.iter().any(|p| {
                p.key.starts_with(key) || fuzz::within(key, &p.key) || p.reason.contains(leaf)
            }),
            "{e}: not {key}"
        ),
        ConfigError::Read { .. } => return Err(TestCaseError::fail(format!("{e}"))),
    }
    Ok(())
}

fn any_group() -> impl Strategy<Value = &'static Group> {
    (0..GROUPS.len()).prop_map(|i| &GROUPS[i])
}

/// A group and one of its keys.
fn key_line() -> impl Strategy<Value = (&'static Group, &'static fuzz::TomlKey)> {
    (any_group(), any::<Index>())
        .prop_map(|(g, i)| (g, &g.outline.keys[i.index(g.outline.keys.len())]))
}

proptest! {
    #![proptest_config(fuzz::config("parse_config", 0.3))]

    /// One value replaced by a wrong type, a non-finite or out-of-range number, empty or very
    /// long text: the configuration, or an error naming the key and its line.
    #[test]
    fn a_bad_value_is_named_by_key_and_line((g, k) in key_line(), value in fuzz::bad_value()) {
        let config = &case_config();
        let leaf = k.key.rsplit('.').next().unwrap();
        let text = fuzz::replace_lines(&g.text, k.line..=k.end, &format!("{leaf} = {value}"));
        match Config::from_toml_str(&text, config) {
            Ok(_) => {}
            // A fragment the value names, which cannot be read: the error names that file.
            Err(e @ ConfigError::Read { .. }) => prop_assert_eq!(&k.key, "include", "{}", e),
            Err(e) => {
                check_names_the_file(&e, config)?;
                check_blames(&e, &k.key, k.line)?;
            }
        }
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_config", 0.2))]

    /// A line deleted, doubled, cut, with bad UTF-8, a CR or 50 kB of blanks, read from the
    /// file: the configuration, or an error naming the file and that line.
    #[test]
    fn an_edited_line_is_named_by_its_line(
        g in any_group(),
        line in any::<Index>(),
        edit in fuzz::line_edit(),
    ) {
        let config = &case_config();
        let lines = g.text.lines().count();
        let line = line.index(lines) + 1;
        let edited = g.text.lines().nth(line - 1).unwrap();
        let bytes = fuzz::edit_line(&g.text, line, &edit);
        fuzz::overwrite(config, &bytes);
        match Config::load(config) {
            Ok(_) => {}
            Err(e) => {
                check_names_the_file(&e, config)?;
                match (&e, &edit) {
                    // A missing key is reported at the table that lacks it.
                    (ConfigError::Parse { message, .. }, _) if message.starts_with("missing field") => {}
                    // Without a header, its keys land in the table before: the first that does
                    // not fit there is reported.
                    (ConfigError::Parse { line: Some(l), .. }, fuzz::LineEdit::Delete) => {
                        prop_assert!(*l >= line, "{}", e);
                    }
                    (ConfigError::Parse { line: Some(l), .. }, fuzz::LineEdit::Cut(_))
                        if header(edited).is_some() =>
                    {
                        prop_assert!(*l >= line, "{}", e);
                    }
                    // The second of two is the duplicate.
                    (ConfigError::Parse { line: l, .. }, fuzz::LineEdit::Duplicate) => {
                        prop_assert_eq!(*l, Some(line + 1), "{}", e);
                    }
                    // TOML's own error may come where an unclosed `[` stops making sense.
                    (ConfigError::Parse { key, line: Some(l), .. }, _) if key == "(file)" => {
                        prop_assert!(*l >= line, "{}", e);
                    }
                    (ConfigError::Parse { line: l, .. }, _) => prop_assert_eq!(*l, Some(line), "{}", e),
                    (ConfigError::Invalid { .. }, _) => {}
                    (ConfigError::Read { .. }, _) => {
                        return Err(TestCaseError::fail(format!("{e}: a file that exists")));
                    }
                }
            }
        }
    }

}

proptest! {
    #![proptest_config(fuzz::config("parse_config", 0.1))]

    /// A key the format does not have, anywhere in a table: an error naming it and its line.
    #[test]
    fn an_unknown_key_is_named_by_key_and_line(
        g in any_group(),
        at in any::<Index>(),
        name in "[a-z][a-z_]{0,12}",
    ) {
        let config = &case_config();
        // Just after a header, or after one of its keys: the table the new key lands in.
        let o = &g.outline;
        let after: Vec<(usize, &str)> = o.headers.iter().map(|(h, t)| (*h, t.as_str()))
            .chain(o.keys.iter().filter_map(|k| Some((k.end, k.key.rsplit_once('.')?.0))))
            .collect();
        let (line, table) = after[at.index(after.len())];
        let name = format!("x{name}");
        let original = g.text.lines().nth(line - 1).unwrap();
        let text = fuzz::replace_line(&g.text, line, &format!("{original}\n{name} = 1"));
        let e = Config::from_toml_str(&text, config).unwrap_err();
        check_names_the_file(&e, config)?;
        let ConfigError::Parse { key, line: l, .. } = &e else {
            return Err(TestCaseError::fail(format!("{e}")));
        };
        prop_assert_eq!(key, &format!("{table}.{name}"), "{}", e);
        prop_assert_eq!(*l, Some(line + 1), "{}", e);
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_config", 0.25))]

    /// Bytes flipped, set, inserted, deleted or cut anywhere: the configuration, or an error
    /// naming the file, and a line no earlier than the first edit.
    #[test]
    fn edited_bytes_give_a_named_error(g in any_group(), edits in fuzz::edits(4)) {
        let config = &case_config();
        let (bytes, first) = fuzz::apply(g.text.as_bytes(), &edits);
        fuzz::overwrite(config, &bytes);
        match Config::load(config) {
            Ok(_) => {}
            Err(e) => {
                check_names_the_file(&e, config)?;
                if let ConfigError::Parse { line: Some(l), message, .. } = &e {
                    if !message.starts_with("missing field") {
                        // An unclosed `[` is reported where it opens.
                        let start = g.outline.statement_start(fuzz::line_at(&bytes, first));
                        prop_assert!(*l >= start, "{e}: edit at byte {first}");
                    }
                    prop_assert!(*l <= fuzz::line_at(&bytes, bytes.len()), "{e}");
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_config", 0.15))]

    /// A fragment (`include`) with one value spoiled: the error names the fragment, the key and
    /// the fragment's line.
    #[test]
    fn a_fragments_bad_value_is_named_in_the_fragment(
        (g, k) in key_line().prop_filter("a fragment cannot include", |(_, k)| k.key != "include"),
        value in fuzz::bad_value(),
    ) {
        let config = &case_config();
        let leaf = k.key.rsplit('.').next().unwrap();
        let mut fragment =
            fuzz::replace_lines(&g.text, k.line..=k.end, &format!("{leaf} = {value}"));
        if let Some(include) = g.outline.keys.iter().find(|k| k.key == "include") {
            fragment = fuzz::replace_line(&fragment, include.line, "");
        }
        let fragment_path = config.with_file_name("fragment.toml");
        fuzz::overwrite(&fragment_path, fragment.as_bytes());
        fuzz::overwrite(config, b"include = [\"fragment.toml\"]\n");
        match Config::load(config) {
            Ok(_) => {}
            Err(e) => {
                if matches!(e, ConfigError::Parse { .. }) {
                    check_names_the_file(&e, &fragment_path)?;
                }
                check_blames(&e, &k.key, k.line)?;
            }
        }
    }
}

thread_local! {
    /// Each test thread's folder, made once: the cases of a property run on its thread.
    static FOLDER: Folder = folder();
}

/// The configuration file of this test thread's folder.
fn case_config() -> PathBuf {
    FOLDER.with(|f| f.config.clone())
}

/// Every prefix of every group, cut at each byte: the configuration or an error naming the
/// file and a line that exists.
#[test]
fn a_cut_anywhere_gives_a_named_error() {
    let f = folder();
    let config = &f.config;
    let mut cuts = 0;
    for g in GROUPS.iter() {
        for cut in (0..=g.text.len()).filter(|&c| g.text.is_char_boundary(c)) {
            let text = &g.text[..cut];
            cuts += 1;
            if let Err(e) = Config::from_toml_str(text, config) {
                assert!(e.to_string().contains("dsloc.toml"), "{e}");
                if let ConfigError::Parse { line: Some(l), .. } = &e {
                    assert!(*l <= text.lines().count() + 1, "cut at {cut}: {e}");
                }
            }
        }
    }
    eprintln!("{cuts} cuts");
}

/// CRLF line ends read as LF ones.
#[test]
fn crlf_reads_as_lf() {
    let f = folder();
    let config = &f.config;
    for g in GROUPS.iter() {
        let mut lf = Config::from_toml_str(&g.text, config).unwrap();
        let mut crlf = Config::from_toml_str(&fuzz::crlf(&g.text), config).unwrap();
        (lf.source, crlf.source) = (None, None);
        assert_eq!(lf, crlf);
    }
}
