//! Why a camera's extrinsics (its mount on the robot) could not be calibrated.

use crate::calibrate::core::{DetectionError, FolderError};
use std::path::PathBuf;

/// What went wrong, naming the file, directory, parameter or count.
#[derive(Debug, thiserror::Error)]
pub enum ExtrinsicsError {
    /// The camera's image folder could not be read (missing, unreadable).
    #[error(transparent)]
    Images(#[from] FolderError),
    /// An image's size is not the camera's (from its intrinsics).
    #[error("{}: {}×{} pixels, but the camera's intrinsics are for {}×{}", path.display(), size.0, size.1, expected.0, expected.1)]
    WrongSize {
        /// The image.
        path: PathBuf,
        /// Its size, pixels.
        size: (u32, u32),
        /// The intrinsics' size, pixels.
        expected: (u32, u32),
    },
    /// The board was found in none of the images.
    #[error("{}: no {board} found in any of the {images} images", dir.display())]
    NoBoardFound {
        /// The camera's image folder.
        dir: PathBuf,
        /// The board looked for, e.g. "9×6 chessboard".
        board: String,
        /// How many images were searched.
        images: usize,
    },
    /// Too few images gave a pose of the board.
    #[error("{}: only {usable} usable images, at least {min} are needed ({rejected} rejected)", dir.display())]
    TooFewViews {
        /// The camera's image folder.
        dir: PathBuf,
        /// Images with the board found and a plausible reprojection error.
        usable: usize,
        /// The minimum.
        min: usize,
        /// Images rejected.
        rejected: usize,
    },
    /// A parameter (the board, its pose, the minimum count) is unusable.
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
