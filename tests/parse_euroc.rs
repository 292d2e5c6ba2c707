//! Generated bad input for the EuRoC reader (issue 17): `sensor.yaml` (EuRoC V1_01_easy's, as
//! shipped) and `data.csv` with one value, list element, row or line spoiled, their bytes
//! edited, cut anywhere. Each case rewrites one file of a folder and opens it with
//! [`EurocStereo::open`], which reads all four: the result is the sequence, or an
//! [`EurocError`] naming the file and the line (and key) the spoiled text is on. A bad row of
//! `data.csv` refuses the folder at that row; a folder that opens has every row intact.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

#[path = "support/fuzz/mod.rs"]
mod fuzz;

#[path = "parse_euroc/csv.rs"]
mod csv;
#[path = "parse_euroc/yaml.rs"]
mod yaml;

use dsloc::dataset::{EurocError, EurocStereo};
use std::path::PathBuf;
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

/// A folder with both cameras, where each test thread's cases rewrite one file.
struct Folder {
    dir: tempfile::TempDir,
    /// The file of cam0 the last case rewrote.
    spoiled: std::cell::Cell<Option<&'static str>>,
}

impl Folder {
    fn new() -> Folder {
        let dir = fuzz::temp_dir();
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
