//! `data.csv`: a row or bytes spoiled, a cut anywhere. A bad row refuses the folder at that
//! row; a folder that opens has every row intact.

use super::*;
use proptest::prelude::*;
use std::path::Path;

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

/// `data.csv` cut at every byte: the rows before the cut, or an error at the row cut short.
#[test]
fn a_cut_anywhere_in_data_csv_keeps_the_rows_before() {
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
