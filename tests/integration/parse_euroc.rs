//! Generated bad input for the EuRoC reader (issue 17): `sensor.yaml` (EuRoC V1_01_easy's, as
//! shipped) and `data.csv` with one value, list element, row or line spoiled, their bytes
//! edited, cut anywhere. Each case rewrites one file of a folder and opens it with
//! [`EurocStereo::open`], which reads all four: the result is the sequence, or an
//! [`EurocError`] naming the file and the line (and key) the spoiled text is on. A bad row of
//! `data.csv` refuses the folder at that row; a folder that opens has every row intact.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{fuzz, temp_dir, TestDir};

mod csv;
mod yaml;

use dsloc::dataset::{EurocError, EurocStereo};
use std::path::PathBuf;
use std::sync::LazyLock;

/// `mav0/cam0/sensor.yaml` of EuRoC V1_01_easy, verbatim.
const CAM0: &str = include_str!("../data/euroc/cam0-sensor.yaml");

/// `mav0/cam1/sensor.yaml` of EuRoC V1_01_easy, verbatim.
const CAM1: &str = include_str!("../data/euroc/cam1-sensor.yaml");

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

/// A folder with both cameras, where each test thread's cases rewrite one file.
struct Folder {
    dir: TestDir,
    /// The file of cam0 the last case rewrote.
    spoiled: std::cell::Cell<Option<&'static str>>,
}

impl Folder {
    fn new() -> Folder {
        let dir = temp_dir("parse_euroc");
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
