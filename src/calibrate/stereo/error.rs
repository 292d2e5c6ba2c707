//! Why a stereo calibration could not be made.

use crate::calibrate::core::{DetectionError, FolderError};
use std::path::PathBuf;

/// What went wrong, naming the file, directory or count.
#[derive(Debug, thiserror::Error)]
pub enum StereoCalibError {
    /// The image folders could not be read (missing, unreadable, unpaired, mixed sizes,
    /// empty).
    #[error(transparent)]
    Images(#[from] FolderError),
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
    /// The board's detection or OpenCV's calibration on its corners failed.
    #[error(transparent)]
    Detection(#[from] DetectionError),
}
