//! The laser calibration's image directory: `DIR/off/NAME.png` (laser off: the board's
//! pattern) and `DIR/on/NAME.png` (laser on: pattern and stripe), one view per name, taken in
//! name order (e.g. `000.png`, `001.png`, ...).

use super::folder;
use super::laser_error::LaserCalibError;
use dsloc_hal::GrayImage;
use std::path::{Path, PathBuf};

/// The laser-off and laser-on folders.
const FOLDERS: [&str; 2] = ["off", "on"];
/// The layout, for messages.
pub(super) const LAYOUT: &str =
    "off/ and on/ folders of PNG images: a laser-off and a laser-on image per view";

/// One view read from the directory: the board seen with the laser off and on.
#[derive(Debug, Clone)]
pub struct LaserView {
    /// The file name shared by both images (e.g. `003.png`).
    pub name: String,
    /// The laser-off image's path.
    pub off_path: PathBuf,
    /// The laser-on image's path.
    pub on_path: PathBuf,
    /// The laser-off image.
    pub off: GrayImage,
    /// The laser-on image.
    pub on: GrayImage,
}

/// Read every view of `dir`, checking that each image has its partner and that all images
/// share one size.
pub fn read_laser_views(dir: &Path) -> Result<Vec<LaserView>, LaserCalibError> {
    let pairs = folder::read_pairs(dir, FOLDERS, LAYOUT)?;
    Ok(pairs
        .into_iter()
        .map(|p| {
            let ([off_path, on_path], [off, on]) = (p.paths, p.images);
            LaserView { name: p.name, off_path, on_path, off, on }
        })
        .collect())
}

/// Write `(off, on)` views in the layout [`read_laser_views`] reads: `dir/off/NNN.png`,
/// `dir/on/NNN.png`.
pub fn write_laser_views(
    dir: &Path,
    views: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
    folder::write_pairs(dir, FOLDERS, views)
}
