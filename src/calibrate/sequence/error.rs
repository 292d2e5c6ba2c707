//! Why a camera's mount could not be calibrated from a rotation sequence
//! (`dsloc calibrate extrinsics-sequence`).

use crate::calibrate::core::{DetectionError, FolderError};
use std::path::PathBuf;

/// What went wrong, naming the file, line, image, parameter or count.
#[derive(Debug, thiserror::Error)]
pub enum SequenceError {
    /// The camera's image folder could not be read (missing, unlistable, an unreadable image);
    /// the inner error names the file.
    #[error(transparent)]
    Images(#[from] FolderError),
    /// The poses file is not there.
    #[error(
        "{}: no poses file (one line `name,z_mm,y_mm,theta_deg` per image, the robot's \
         odometry pose when it was taken)",
        path.display()
    )]
    MissingPoses {
        /// The file looked for (`DIR/poses.csv`).
        path: PathBuf,
    },
    /// A file (the poses file, or an image of a simulated sequence) could not be read or
    /// written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A line of the poses file is malformed (bad header, field count, number, duplicate).
    #[error("{}:{line}: {reason}", path.display())]
    PosesLine {
        /// The file.
        path: PathBuf,
        /// The line number, from 1.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// An image has no line in the poses file.
    #[error("{}: no pose for this image in {}", image.display(), poses.display())]
    ImageWithoutPose {
        /// The image.
        image: PathBuf,
        /// The poses file.
        poses: PathBuf,
    },
    /// A line of the poses file names an image that is not in the camera's folder.
    #[error("{}:{line}: pose for {name}, but there is no {}", poses.display(), image.display())]
    PoseWithoutImage {
        /// The poses file.
        poses: PathBuf,
        /// The line, from 1.
        line: usize,
        /// The image name on that line.
        name: String,
        /// The image looked for.
        image: PathBuf,
    },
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
    /// No two usable images differ by a turn large enough to show the rotation axis.
    #[error(
        "{}: no turn: the largest turn between two usable images is {largest_deg:.1}°, at \
         least {min_deg}° is needed; turn the robot in place by 10–20° both ways",
        dir.display()
    )]
    NoTurns {
        /// The camera's image folder.
        dir: PathBuf,
        /// The largest turn between two usable images, degrees.
        largest_deg: f64,
        /// The least turn used.
        min_deg: f64,
    },
    /// Turns alone leave the camera's yaw unobservable (the camera turned about the robot's
    /// axis fits them as well): the sequence needs a straight move.
    #[error(
        "{}: no straight move: the largest move between two usable images is {largest_mm:.0} mm \
         and the moves fix the camera's yaw to only {sensitivity_mm:.1} mm per radian (at least \
         {min_sensitivity_mm:.0}); add a straight forward move of 300 mm or so",
        dir.display()
    )]
    NoStraightMove {
        /// The camera's image folder.
        dir: PathBuf,
        /// The largest translation between two usable images, mm.
        largest_mm: f64,
        /// How strongly the moves fix the yaw: the least change of the residuals per radian.
        sensitivity_mm: f64,
        /// The least sensitivity accepted.
        min_sensitivity_mm: f64,
    },
    /// The board's motion and the odometry disagree beyond what noise explains.
    #[error("{}: the board's motion in the images does not match the odometry: {reason}", dir.display())]
    Inconsistent {
        /// The camera's image folder.
        dir: PathBuf,
        /// What disagrees, with the likely causes.
        reason: String,
    },
    /// A parameter (the board, the height, the minimum count) is unusable.
    #[error("{key}: {reason}")]
    InvalidParams {
        /// The parameter.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// The board's detection or OpenCV's pose of it failed.
    #[error(transparent)]
    Detection(#[from] DetectionError),
}
