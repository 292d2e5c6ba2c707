//! Why a stereo calibration could not be made.

use std::path::PathBuf;

/// What went wrong, naming the file, directory or count.
#[derive(Debug, thiserror::Error)]
pub enum StereoCalibError {
    /// The image folders could not be read (missing, unreadable, unpaired, mixed sizes,
    /// empty).
    #[error(transparent)]
    Images(#[from] super::folder::FolderError),
    /// The board was found in none of the images.
    #[error("{}: no {board} found in any of the {images} images", dir.display())]
    NoBoardFound {
        /// The image directory.
        dir: PathBuf,
        /// The board looked for, e.g. "9×6 chessboard".
        board: String,
        /// How many images were searched.
        images: usize,
    },
    /// Too few usable view pairs remain for a calibration.
    #[error("{}: only {usable} usable view pairs, at least {min} are needed ({rejected} rejected)", dir.display())]
    TooFewViews {
        /// The image directory.
        dir: PathBuf,
        /// View pairs with the board in both images and a plausible error.
        usable: usize,
        /// The minimum.
        min: usize,
        /// View pairs rejected.
        rejected: usize,
    },
    /// The board or calibration parameters are unusable.
    #[error("{key}: {reason}")]
    InvalidParams {
        /// The parameter.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// OpenCV failed in an operation.
    #[error("OpenCV {operation}: {message}")]
    OpenCv {
        /// The OpenCV function.
        operation: &'static str,
        /// OpenCV's message.
        message: String,
    },
}

/// A mapper from an OpenCV error to [`StereoCalibError::OpenCv`] for `operation`.
pub(crate) fn cv(operation: &'static str) -> impl Fn(opencv::Error) -> StereoCalibError {
    move |e| StereoCalibError::OpenCv { operation, message: e.message }
}

/// `From<StereoCalibError>` for a command's error with `OpenCv` and `InvalidParams` variants:
/// the board detectors and the solver report OpenCV failures and parameter problems (a
/// ChArUco board taken for a chessboard) as [`StereoCalibError`]s; anything else they never
/// give is kept as its message.
macro_rules! from_detection_error {
    ($ty:ident) => {
        impl From<super::error::StereoCalibError> for $ty {
            fn from(e: super::error::StereoCalibError) -> Self {
                use super::error::StereoCalibError as S;
                match e {
                    S::OpenCv { operation, message } => $ty::OpenCv { operation, message },
                    S::InvalidParams { key, reason } => $ty::InvalidParams { key, reason },
                    other => {
                        $ty::OpenCv { operation: "board detection", message: other.to_string() }
                    }
                }
            }
        }
    };
}
pub(crate) use from_detection_error;
