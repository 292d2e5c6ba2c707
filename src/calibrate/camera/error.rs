//! Why one camera's intrinsics could not be calibrated.

use crate::calibrate::core::{DetectionError, FolderError};
use std::path::PathBuf;

/// What went wrong, naming the folder, file, parameter or count.
#[derive(Debug, thiserror::Error)]
pub enum CameraCalibError {
    /// The camera's image folder could not be read.
    #[error(transparent)]
    Images(#[from] FolderError),
    /// The board was found in none of the images.
    #[error("{}: no {board} found in any of the {images} images", dir.display())]
    NoBoardFound {
        /// The image folder.
        dir: PathBuf,
        /// The board looked for, e.g. "9×6 chessboard".
        board: String,
        /// How many images were searched.
        images: usize,
    },
    /// Too few usable views remain for a calibration.
    #[error("{}: only {usable} usable views, at least {min} are needed ({rejected} rejected)", dir.display())]
    TooFewViews {
        /// The image folder.
        dir: PathBuf,
        /// Views with the board found and a plausible error.
        usable: usize,
        /// The minimum.
        min: usize,
        /// Views rejected.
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
