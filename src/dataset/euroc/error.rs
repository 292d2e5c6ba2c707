//! The one error type of the EuRoC reader: every variant names the file (and, where there is
//! one, the line and the key) so the user can find the problem.

use dsloc_hal::image::PngError;
use std::path::{Path, PathBuf};

/// Why a EuRoC folder, or one pair of it, could not be read.
#[derive(Debug, thiserror::Error)]
pub enum EurocError {
    /// Neither the folder nor a `mav0/` inside it holds a `cam0/` folder.
    #[error("{}: not a EuRoC folder (no `mav0/cam0/` or `cam0/` in it)", path.display())]
    NotEuroc {
        /// The folder given to [`EurocStereo::open`](super::EurocStereo::open).
        path: PathBuf,
    },
    /// A file or folder is missing or cannot be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// `sensor.yaml` is not in the YAML subset the reader understands.
    #[error("{}:{line}: {message}", path.display())]
    Syntax {
        /// The `sensor.yaml` file.
        path: PathBuf,
        /// 1-based line of the problem.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A key the reader needs is not in `sensor.yaml`.
    #[error("{}: missing key `{key}`", at(path, *line))]
    MissingKey {
        /// The `sensor.yaml` file.
        path: PathBuf,
        /// The key, nested keys joined by `.` (e.g. `T_BS.data`).
        key: String,
        /// For a nested key, the line of the map that lacks it.
        line: Option<usize>,
    },
    /// A value in `sensor.yaml` has the wrong shape or is not a number.
    #[error("{}:{line}: key `{key}`: {message}", path.display())]
    Value {
        /// The `sensor.yaml` file.
        path: PathBuf,
        /// 1-based line of the value (of the bad element, in a list).
        line: usize,
        /// The key, nested keys joined by `.`.
        key: String,
        /// What is wrong, e.g. `expected 4 numbers, found 3`.
        message: String,
    },
    /// A camera or distortion model the reader does not implement (e.g. `equidistant`).
    #[error("{}:{line}: key `{key}`: `{found}` is not supported (only `{supported}`)", path.display())]
    Unsupported {
        /// The `sensor.yaml` file.
        path: PathBuf,
        /// 1-based line of the value.
        line: usize,
        /// The key: `camera_model`, `distortion_model` or `sensor_type`.
        key: String,
        /// The value in the file.
        found: String,
        /// The one value the reader accepts.
        supported: &'static str,
    },
    /// `T_BS` is not a rigid transform: its rotation is not orthonormal, or its last row is not
    /// `0 0 0 1`.
    #[error("{}:{line}: key `T_BS`: not a rigid transform: {message}", path.display())]
    NotRigid {
        /// The `sensor.yaml` file.
        path: PathBuf,
        /// 1-based line of `T_BS.data`.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The intrinsics parse but make no sense (e.g. the principal point outside the image).
    #[error("{}: {} problem(s):\n{}", path.display(), problems.len(), list(problems))]
    InvalidIntrinsics {
        /// The `sensor.yaml` file.
        path: PathBuf,
        /// Each problem as (key, reason); keys are `cam0.fx` and the like.
        problems: Vec<(String, String)>,
    },
    /// A line of `data.csv` is not `timestamp,filename`, or repeats a timestamp.
    #[error("{}:{line}: {message}", path.display())]
    Csv {
        /// The `data.csv` file.
        path: PathBuf,
        /// 1-based line of the problem.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// [`EurocStereo::load_pair`](super::EurocStereo::load_pair) was asked for a pair past
    /// the last one.
    #[error("no pair {index}: the folder has {count} pair(s)")]
    NoSuchPair {
        /// The index asked for.
        index: usize,
        /// How many pairs there are.
        count: usize,
    },
    /// An image cannot be read or decoded.
    #[error("cannot read image: {source}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// The decoder's error (its message names the file too).
        source: PngError,
    },
    /// An image's size differs from the resolution in its camera's `sensor.yaml`.
    #[error(
        "{}: image is {}x{}, but {camera}'s sensor.yaml says {}x{}",
        path.display(), found[0], found[1], expected[0], expected[1]
    )]
    ImageSize {
        /// The image file.
        path: PathBuf,
        /// `cam0` or `cam1`.
        camera: &'static str,
        /// `[width, height]` from the calibration.
        expected: [u32; 2],
        /// `[width, height]` of the image.
        found: [u32; 2],
    },
}

/// `path` or `path:line`.
fn at(path: &Path, line: Option<usize>) -> String {
    match line {
        Some(line) => format!("{}:{line}", path.display()),
        None => path.display().to_string(),
    }
}

fn list(problems: &[(String, String)]) -> String {
    problems.iter().map(|(k, r)| format!("  {k}: {r}")).collect::<Vec<_>>().join("\n")
}
