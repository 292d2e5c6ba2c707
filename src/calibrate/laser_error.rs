//! Why a laser-plane calibration could not be made.

use std::path::PathBuf;

/// What went wrong, naming the file, directory, count or reason.
#[derive(Debug, thiserror::Error)]
pub enum LaserCalibError {
    /// The image directory (or its `off/` or `on/` folder) does not exist or is not a
    /// directory.
    #[error("{}: no such directory (expected off/ and on/ folders of PNG images)", path.display())]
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
    /// A laser-off image has no laser-on image of the same name, or the other way round.
    #[error("{}: no matching image {} (each view needs a laser-off and a laser-on image)", path.display(), missing.display())]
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
    /// The directory holds no view.
    #[error("{}: no views (off/NAME.png with on/NAME.png)", dir.display())]
    NoImages {
        /// The image directory.
        dir: PathBuf,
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
    /// OpenCV failed in an operation.
    #[error("OpenCV {operation}: {message}")]
    OpenCv {
        /// The OpenCV function.
        operation: &'static str,
        /// OpenCV's message.
        message: String,
    },
}

/// A mapper from an OpenCV error to [`LaserCalibError::OpenCv`] for `operation`.
pub(crate) fn cv(operation: &'static str) -> impl Fn(opencv::Error) -> LaserCalibError {
    move |e| LaserCalibError::OpenCv { operation, message: e.message }
}

impl From<super::folder::FolderError> for LaserCalibError {
    fn from(e: super::folder::FolderError) -> Self {
        use super::folder::FolderError as F;
        match e {
            F::MissingDirectory { path } => LaserCalibError::MissingDirectory { path },
            F::List { path, source } => LaserCalibError::List { path, source },
            F::Unreadable { path, message } => LaserCalibError::Unreadable { path, message },
            F::Unpaired { path, missing } => LaserCalibError::Unpaired { path, missing },
            F::MixedSizes { path, size, first, first_size } => {
                LaserCalibError::MixedSizes { path, size, first, first_size }
            }
            F::NoImages { dir } => LaserCalibError::NoImages { dir },
        }
    }
}
