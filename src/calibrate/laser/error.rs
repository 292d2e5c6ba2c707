//! Why a laser-plane calibration could not be made.

use crate::calibrate::core::{DetectionError, FolderError};
use std::path::PathBuf;

/// What went wrong, naming the file, directory, count or reason.
#[derive(Debug, thiserror::Error)]
pub enum LaserCalibError {
    /// The image folders could not be read (missing, unreadable, unpaired, mixed sizes).
    #[error(transparent)]
    Images(#[from] FolderError),
    /// The images are not the size the laser camera's intrinsics were calibrated for.
    #[error(
        "{}: {}×{} pixels, but the laser camera's intrinsics are for {}×{}",
        path.display(), size.0, size.1, calibrated.0, calibrated.1
    )]
    WrongSize {
        /// The first image.
        path: PathBuf,
        /// Its size, pixels.
        size: (u32, u32),
        /// The size in `[calibration.laser.intrinsics]`.
        calibrated: (u32, u32),
    },
    /// The board was found in none of the laser-off images.
    #[error("{}: no {cols}×{rows} chessboard found in any of the {images} laser-off images", dir.display())]
    NoBoardFound {
        /// The image directory.
        dir: PathBuf,
        /// Inner corners per board row looked for.
        cols: u32,
        /// Inner corners per board column looked for.
        rows: u32,
        /// How many images were searched.
        images: usize,
    },
    /// No view with a board shows the laser stripe on it.
    #[error("{}: no laser stripe on the board in any of the {views} views with a board", dir.display())]
    NoStripe {
        /// The image directory.
        dir: PathBuf,
        /// Views whose board was found.
        views: usize,
    },
    /// Too few usable views remain.
    #[error("{}: only {usable} usable views, at least {min} are needed ({rejected} rejected)", dir.display())]
    TooFewViews {
        /// The image directory.
        dir: PathBuf,
        /// Views with the board found and a stripe on it.
        usable: usize,
        /// The minimum.
        min: usize,
        /// Views rejected.
        rejected: usize,
    },
    /// The stripe points lie (nearly) on one line: the plane through them is not determined.
    #[error(
        "{}: the stripe points of the {views} usable views lie within {spread_mm:.1} mm of one \
         line (at least {min_mm} mm needed): the laser plane is not determined; the boards are \
         (nearly) coplanar, so tilt them differently or move them nearer and farther",
        dir.display()
    )]
    Undetermined {
        /// The image directory.
        dir: PathBuf,
        /// Usable views.
        views: usize,
        /// RMS distance of the points from their best line, mm.
        spread_mm: f64,
        /// The least spread accepted, mm.
        min_mm: f64,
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
