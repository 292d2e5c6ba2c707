//! Generated bad input for the CARMEN reader (issue 17): a small log with every kind of line it
//! reads (PARAM, FLASER, ROBOTLASER1, ODOM, comments, messages it skips), with one field
//! spoiled, one line edited, its bytes edited and cut anywhere, and its gzip stream cut
//! anywhere. [`CarmenLog::open`] gives the log or a [`CarmenError`] naming the file and the
//! line; a log that reads has every scan and reading before the damage as written, and finite
//! poses and profiles; an error is never at a line before the damage; a cut gzip stream gives
//! the scans of its complete lines and says it was cut.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{fuzz, temp_dir, TestDir};

use dsloc::dataset::{CarmenError, CarmenLog};
use proptest::prelude::*;
use proptest::sample::Index;
use std::io::{Read, Write};
use std::path::Path;
use std::sync::LazyLock;

/// A log of 6 FLASER and 3 ROBOTLASER1 scans (7 beams), ODOM readings between them, at epoch
/// seconds, as real logs mix them.
static TEXT: LazyLock<String> = LazyLock::new(|| {
    let mut s = String::from(
        "# CARMEN Logfile\n# file format is one message per line\n\
         PARAM robot_frontlaser_offset 0.15 nohost 0.0\n\
         SYNC 1134864000.0 nohost 1134864000.0\n",
    );
    for k in 0..9 {
        let t = 1_134_864_000.0 + k as f64 * 0.4;
        let (x, y, th) = (k as f64 * 0.3, (k as f64 * 0.4).sin(), k as f64 * 0.2);
        s += &format!("ODOM {x:.4} {y:.4} {th:.4} 0.3 0.0 0.0 {t:.6} host {t:.6}\n");
        let ranges: Vec<String> =
            (0..7).map(|b| format!("{:.3}", 1.0 + 0.1 * b as f64 + 0.01 * k as f64)).collect();
        let ranges = ranges.join(" ");
        let t = t + 0.2;
        if k % 3 == 2 {
            s += &format!(
                "ROBOTLASER1 0 -1.5708 3.1416 0.5236 30.0 0.01 0 7 {ranges} 0 {:.4} {y:.4} {th:.4} \
                 {x:.4} {y:.4} {th:.4} 0.3 0.0 0.55 0.55 1.0 {t:.6} host {t:.6}\n",
                x + 0.1
            );
        } else {
            s += &format!(
                "FLASER 7 {ranges} {x:.4} {y:.4} {th:.4} {x:.4} {y:.4} {th:.4} {t:.6} host {t:.6}\n"
            );
        }
    }
    s
});

static VALID: LazyLock<CarmenLog> =
    LazyLock::new(|| CarmenLog::parse(&TEXT, Path::new("valid.log")).unwrap());

/// The gzip of [`TEXT`].
static GZIP: LazyLock<Vec<u8>> = LazyLock::new(|| {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(TEXT.as_bytes()).unwrap();
    e.finish().unwrap()
});

/// The folder of the files read, one per property (they run in parallel).
static DIR: LazyLock<TestDir> = LazyLock::new(|| temp_dir("parse_carmen"));

/// What every log that reads must be: finite poses, finite profiles.
fn check_finite(log: &CarmenLog) -> Result<(), TestCaseError> {
    for s in &log.scans {
        for p in [s.laser_pose, s.odom_pose, s.mount] {
            prop_assert!(
                p.z_mm.is_finite() && p.y_mm.is_finite() && p.theta_rad.is_finite(),
                "line {}: {p:?}",
                s.line
            );
        }
        prop_assert!(s.timestamp.is_finite(), "line {}", s.line);
        for q in &s.profile(s.max_range_m).points {
            prop_assert!(q.z_mm.is_finite() && q.y_mm.is_finite(), "line {}: {q:?}", s.line);
        }
    }
    for o in &log.odometry {
        prop_assert!(o.pose.z_mm.is_finite() && o.pose.y_mm.is_finite(), "line {}", o.line);
    }
    Ok(())
}

/// Read `bytes` as the file `name` and check what the reader promises, the damage starting at
/// line `damaged`. Text is parsed as [`CarmenLog::open`] parses it after reading; other bytes
/// (not UTF-8, gzip) go through a file (a write costs more than the parse).
fn check(name: &str, bytes: &[u8], damaged: usize) -> Result<(), TestCaseError> {
    let path = DIR.path().join(name);
    let read = match std::str::from_utf8(bytes) {
        Ok(text) if !bytes.starts_with(&[0x1f, 0x8b]) => CarmenLog::parse(text, &path),
        _ => {
            fuzz::overwrite(&path, bytes);
            CarmenLog::open(&path)
        }
    };
    match read {
        Ok(log) => {
            check_finite(&log)?;
            prop_assert!(log.cut.is_none() || bytes.starts_with(&[0x1f, 0x8b]));
            // The scans and readings before the damage, as written.
            let before = VALID.scans.iter().take_while(|s| s.line < damaged);
            for (got, want) in log.scans.iter().zip(before.clone()) {
                prop_assert_eq!(got, want);
            }
            prop_assert!(log.scans.len() >= before.count());
            let before = VALID.odometry.iter().take_while(|o| o.line < damaged);
            for (got, want) in log.odometry.iter().zip(before) {
                prop_assert_eq!(got, want);
            }
        }
        Err(CarmenError::Line { path: p, line, message }) => {
            prop_assert_eq!(&p, &path);
            prop_assert!(line >= damaged, "line {line} before the damage at {damaged}: {message}");
            prop_assert!(!message.is_empty());
        }
        Err(CarmenError::NoScans { path: p }) => {
            prop_assert_eq!(&p, &path);
            prop_assert!(damaged <= VALID.scans[0].line, "the first scan was intact");
        }
        Err(CarmenError::Io { path: p, source }) => {
            // Only a gzip stream that is not deflate (text that is not UTF-8 is a line's error).
            prop_assert_eq!(&p, &path);
            prop_assert!(bytes.starts_with(&[0x1f, 0x8b]), "{source}");
        }
    }
    Ok(())
}

/// A message line of the log (after the comments): its 1-based number.
fn message_line() -> impl Strategy<Value = usize> {
    3..=TEXT.lines().count()
}

proptest! {
    #![proptest_config(fuzz::config("parse_carmen", 0.3))]

    #[test]
    fn a_spoiled_field_is_refused_at_its_line_or_read_as_before(
        line in message_line(),
        field in any::<Index>(),
        value in fuzz::bad_value(),
    ) {
        let mut fields: Vec<&str> = TEXT.lines().nth(line - 1).unwrap().split(' ').collect();
        let k = 1 + field.index(fields.len() - 1); // not the message name
        fields[k] = &value;
        let text = fuzz::replace_line(&TEXT, line, &fields.join(" "));
        check("field.log", text.as_bytes(), line)?;
    }

    #[test]
    fn an_edited_line_is_refused_at_it_or_read_as_before(
        line in 1..=TEXT.lines().count(),
        edit in fuzz::line_edit(),
    ) {
        check("line.log", &fuzz::edit_line(&TEXT, line, &edit), line)?;
    }

    #[test]
    fn edited_bytes_give_the_scans_before_or_a_named_error(edits in fuzz::edits(4)) {
        let (bytes, first) = fuzz::apply(TEXT.as_bytes(), &edits);
        check("bytes.log", &bytes, fuzz::line_at(TEXT.as_bytes(), first))?;
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_carmen", 0.1))]

    #[test]
    fn a_gzip_stream_cut_anywhere_gives_the_scans_of_its_complete_lines(at in any::<Index>()) {
        let path = DIR.path().join("cut.log.gz");
        let k = at.index(GZIP.len());
        fuzz::overwrite(&path, &GZIP[..k]);
        match CarmenLog::open(&path) {
            Ok(log) => {
                let cut = log.cut.expect("a cut stream is reported");
                prop_assert!(cut.used_bytes <= TEXT.len() && cut.compressed_bytes == k);
                let kept: Vec<_> = VALID.scans.iter().filter(|s| s.line <= cut.lines).collect();
                prop_assert_eq!(log.scans.iter().collect::<Vec<_>>(), kept);
            }
            // Cut before the first scan's line was complete (or inside the gzip header).
            Err(CarmenError::NoScans { .. }) => {
                let mut text = Vec::new();
                let _ = flate2::read::MultiGzDecoder::new(&GZIP[..k]).read_to_end(&mut text);
                let complete = text.iter().filter(|&&b| b == b'\n').count();
                prop_assert!(complete < VALID.scans[0].line, "{complete} lines decompressed");
            }
            Err(CarmenError::Io { source, .. }) => {
                prop_assert!(k < 32, "cut at {k} of {}: {source}", GZIP.len());
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}
