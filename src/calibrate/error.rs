//! Why a stereo calibration could not be made.

use std::path::PathBuf;

/// What went wrong, naming the file, directory or count.
#[derive(Debug, thiserror::Error)]
pub enum StereoCalibError {
    /// The image directory (or its `left/` or `right/` folder) does not exist or is not a
    /// directory.
    #[error("{}: no such directory (expected left/ and right/ folders of PNG images)", path.display())]
    MissingDirectory {
        /// The directory looked for.
        path: PathBuf,
    },
    /// A directory could not be listed.
    #[error("{}: cannot list: {source}", path.display())]
    List {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An image file could not be read or decoded.
    #[error("{}: unreadable image: {message}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// An image of one camera has no image of the same name for the other camera.
    #[error("{}: no matching image {} for the other camera", path.display(), missing.display())]
    Unpaired {
        /// The image that has no partner.
        path: PathBuf,
        /// The partner looked for.
        missing: PathBuf,
    },
    /// The images do not all have the same size.
    #[error(
        "{}: {}×{} pixels, but {} is {}×{}: all images must have one size",
        path.display(), size.0, size.1, first.display(), first_size.0, first_size.1
    )]
    MixedSizes {
        /// The image of a different size.
        path: PathBuf,
        /// Its size, pixels.
        size: (u32, u32),
        /// The first image, whose size the others must have.
        first: PathBuf,
        /// The first image's size, pixels.
        first_size: (u32, u32),
    },
    /// The directory holds no image pair.
    #[error("{}: no image pairs (left/NAME.png with right/NAME.png)", dir.display())]
    NoImages {
        /// The image directory.
        dir: PathBuf,
    },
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

impl From<super::folder::FolderError> for StereoCalibError {
    fn from(e: super::folder::FolderError) -> Self {
        use super::folder::FolderError as F;
        match e {
            F::MissingDirectory { path } => StereoCalibError::MissingDirectory { path },
            F::List { path, source } => StereoCalibError::List { path, source },
            F::Unreadable { path, message } => StereoCalibError::Unreadable { path, message },
            F::Unpaired { path, missing } => StereoCalibError::Unpaired { path, missing },
            F::MixedSizes { path, size, first, first_size } => {
                StereoCalibError::MixedSizes { path, size, first, first_size }
            }
            F::NoImages { dir } => StereoCalibError::NoImages { dir },
        }
    }
}
