//! `dsloc capture --calibration DIR`: synchronized frame sets from the robot's cameras, saved
//! in the layouts the calibration commands read: the stereo pair in `DIR/left/`, `DIR/right/`
//! (`calibrate stereo`, `calibrate extrinsics --camera left`) and the laser camera in
//! `DIR/off/` (laser off), `DIR/on/` (laser on) (`calibrate laser`, `calibrate extrinsics
//! --camera laser`), one `NNN.png` (8-bit gray) per view in each.

mod sim;

pub use sim::{board_for_view, board_view_cameras};

use super::laser::LASER_LAYOUT;
use super::stereo::STEREO_LAYOUT;
use dsloc_hal::{CameraError, GrayImage, LaserLineCamera, StereoCamera};
use std::path::{Path, PathBuf};

/// The four folders of a capture directory, in the order they are written: the stereo pair's
/// and the laser camera's.
pub const CAPTURE_FOLDERS: [&str; 4] = {
    let ([left, right], [off, on]) = (STEREO_LAYOUT.folders, LASER_LAYOUT.folders);
    [left, right, off, on]
};

/// Why a capture failed, naming the device, file or directory.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    /// A camera failed to capture (the error names the device).
    #[error("view {view}: {source}")]
    Camera {
        /// The view being captured, from 0.
        view: usize,
        /// The driver's error.
        #[source]
        source: CameraError,
    },
    /// The laser camera gives no laser-off frame, so the board's pattern is not seen unlit.
    #[error(
        "camera {device}: no laser-off frame; set devices.laser_ambient = true (simulator: \
         sim.laser.laser_off_frame = true)"
    )]
    NoLaserOffFrame {
        /// The laser camera.
        device: String,
    },
    /// The output directory already holds images of an earlier capture.
    #[error("{}: already holds images; capture into a new or empty directory", path.display())]
    NotEmpty {
        /// The folder with images.
        path: PathBuf,
    },
    /// A folder could not be created or listed.
    #[error("{}: {source}", path.display())]
    Directory {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An image could not be written.
    #[error("{}: cannot write: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the encoder or the file system said.
        message: String,
    },
    /// Waiting for the user between views failed (standard input closed or unreadable).
    #[error("waiting before view {view}: {reason}")]
    Wait {
        /// The view about to be captured.
        view: usize,
        /// What went wrong.
        reason: String,
    },
}

/// Create the four folders of `dir`, refusing folders that already hold files, so that two
/// sessions never mix.
pub fn prepare_capture_dir(dir: &Path) -> Result<(), CaptureError> {
    for folder in CAPTURE_FOLDERS {
        let path = dir.join(folder);
        let err = |source| CaptureError::Directory { path: path.clone(), source };
        if path.is_dir() && std::fs::read_dir(&path).map_err(err)?.next().is_some() {
            return Err(CaptureError::NotEmpty { path });
        }
        std::fs::create_dir_all(&path).map_err(err)?;
    }
    Ok(())
}

fn save(image: &GrayImage, path: PathBuf) -> Result<PathBuf, CaptureError> {
    image
        .save_png(&path)
        .map_err(|e| CaptureError::Write { path: path.clone(), message: e.to_string() })?;
    Ok(path)
}

/// Capture one view, the stereo pair then the laser camera (the robot stands still, so the
/// frames of one view show one scene), and write `NNN.png` into each folder of `dir`
/// (prepared by [`prepare_capture_dir`]). Returns the files written.
pub fn capture_view(
    stereo: &mut dyn StereoCamera,
    laser: &mut dyn LaserLineCamera,
    dir: &Path,
    view: usize,
) -> Result<Vec<PathBuf>, CaptureError> {
    let pair = stereo.capture().map_err(|source| CaptureError::Camera { view, source })?;
    let frame = laser.capture().map_err(|source| CaptureError::Camera { view, source })?;
    let off = frame
        .laser_off
        .ok_or_else(|| CaptureError::NoLaserOffFrame { device: laser.name().to_string() })?;
    let name = format!("{view:03}.png");
    let images = [&pair.left, &pair.right, &off, &frame.laser_on];
    CAPTURE_FOLDERS
        .iter()
        .zip(images)
        .map(|(folder, image)| save(image, dir.join(folder).join(&name)))
        .collect()
}
