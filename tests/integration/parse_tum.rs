//! Generated bad input for the TUM reader (issue 17): a trajectory as `dsloc scanmatch` writes
//! it (the `# dsloc-scans:` header, comments, 40 poses) with one field spoiled, one line
//! edited, or its bytes edited and cut anywhere. [`read_trajectory`] gives the trajectory or a
//! [`TumError`] naming the file and the line; a file that reads has every pose before the
//! damage as written, each finite, and an error is never at a line before the damage.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{fuzz, temp_dir, TestDir};

use dsloc::eval::{
    format_trajectory, parse_trajectory, read_trajectory, ScanIndex, StampedPose, Trajectory,
    TumError,
};
use dsloc_hal::Pose2;
use proptest::prelude::*;
use proptest::sample::Index;
use std::path::Path;
use std::sync::LazyLock;

const POSES: usize = 40;

/// A planar loop, stamped as a CARMEN log at epoch seconds.
static TEXT: LazyLock<String> = LazyLock::new(|| {
    let poses: Vec<StampedPose> = (0..POSES)
        .map(|k| {
            let a = k as f64 * 0.3;
            StampedPose {
                t: 1_134_864_000.25 + k as f64 * 0.5,
                pose: Pose2::new(2000.0 * a.cos(), 1500.0 * a.sin(), a + 1.0),
            }
        })
        .collect();
    let index = ScanIndex {
        first: 0,
        every: 1,
        count: POSES,
        log_scans: POSES,
        log_id: 0x0123_4567_89ab_cdef,
        log: "x.log".into(),
    };
    format_trajectory(&poses, Some(&index))
});

static VALID: LazyLock<Trajectory> =
    LazyLock::new(|| dsloc::eval::parse_trajectory(&TEXT, Path::new("valid.tum")).unwrap());

/// The folder of the files read, one per property (they run in parallel).
static DIR: LazyLock<TestDir> = LazyLock::new(|| temp_dir("parse_tum"));

/// Read `bytes` as the file `name` and check what the reader promises, the damage starting at
/// line `damaged`; the trajectory when it reads. Text is parsed as [`read_trajectory`] parses it after reading; only bytes that
/// are not UTF-8 go through a file (a write costs more than the parse).
fn check(name: &str, bytes: &[u8], damaged: usize) -> Result<Option<Trajectory>, TestCaseError> {
    let path = DIR.path().join(name);
    let read = match std::str::from_utf8(bytes) {
        Ok(text) => parse_trajectory(text, &path),
        Err(_) => {
            fuzz::overwrite(&path, bytes);
            read_trajectory(&path)
        }
    };
    match read {
        Ok(t) => {
            prop_assert_eq!(t.poses.len(), t.lines.len());
            for (p, &line) in t.poses.iter().zip(&t.lines) {
                prop_assert!(p.t.is_finite(), "line {line}: t {}", p.t);
                let q = p.pose;
                prop_assert!(
                    q.z_mm.is_finite() && q.y_mm.is_finite() && q.theta_rad.is_finite(),
                    "line {line}: {q:?}"
                );
            }
            // The poses before the damage, as written.
            for (k, &line) in VALID.lines.iter().enumerate().filter(|(_, &l)| l < damaged) {
                prop_assert_eq!(t.lines.get(k), Some(&line));
                prop_assert_eq!(t.poses[k], VALID.poses[k]);
            }
            return Ok(Some(t));
        }
        Err(TumError::Line { path: p, line, message }) => {
            prop_assert_eq!(&p, &path);
            prop_assert!(line >= damaged, "line {line} before the damage at {damaged}: {message}");
            prop_assert!(!message.is_empty());
        }
        // The file was just written: it reads.
        Err(e @ TumError::Io { .. }) => prop_assert!(false, "{e}"),
    }
    Ok(None)
}

/// A pose line of the text: its 1-based number.
fn pose_line() -> impl Strategy<Value = usize> {
    (0..POSES).prop_map(|k| VALID.lines[k])
}

proptest! {
    #![proptest_config(fuzz::config("parse_tum", 0.4))]

    #[test]
    fn a_spoiled_field_is_refused_at_its_line(
        line in pose_line(),
        field in 0..8usize,
        value in fuzz::bad_value(),
    ) {
        let mut fields: Vec<&str> = TEXT.lines().nth(line - 1).unwrap().split(' ').collect();
        fields[field] = &value;
        let spoiled = fields.join(" ");
        let text = fuzz::replace_line(&TEXT, line, &spoiled);
        let read = check("field.tum", text.as_bytes(), line)?;
        // A line that is not 8 finite numbers is refused (a comment is no pose: it is left out).
        let numbers = spoiled.split_whitespace().filter(|f| f.parse::<f64>().is_ok_and(f64::is_finite));
        let comment = spoiled.trim_start().starts_with('#');
        if numbers.count() != 8 && !comment {
            prop_assert!(read.is_none(), "line {line} read: {spoiled:?}");
        }
    }

    #[test]
    fn an_edited_line_is_refused_at_it_or_read_as_before(
        line in 1..=VALID.lines[POSES - 1],
        edit in fuzz::line_edit(),
    ) {
        check("line.tum", &fuzz::edit_line(&TEXT, line, &edit), line)?;
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_tum", 0.2))]

    #[test]
    fn edited_bytes_give_the_poses_before_or_a_named_error(edits in fuzz::edits(4)) {
        let (bytes, first) = fuzz::apply(TEXT.as_bytes(), &edits);
        check("bytes.tum", &bytes, fuzz::line_at(TEXT.as_bytes(), first))?;
    }

    #[test]
    fn a_file_cut_anywhere_keeps_the_poses_before_the_cut(at in any::<Index>()) {
        let k = at.index(TEXT.len() + 1);
        check("cut.tum", &TEXT.as_bytes()[..k], fuzz::line_at(TEXT.as_bytes(), k))?;
    }
}
