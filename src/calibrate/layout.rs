//! The image directory: `DIR/left/NAME.png` and `DIR/right/NAME.png`, one pair per name,
//! taken in name order (e.g. `000.png`, `001.png`, ...).

use super::error::StereoCalibError;
use super::folder;
use dsloc_hal::GrayImage;
use std::path::{Path, PathBuf};

/// The two cameras' folders.
const FOLDERS: [&str; 2] = ["left", "right"];
/// The layout, for messages.
pub(super) const LAYOUT: &str = "left/ and right/ folders of PNG images, a pair per name";

/// One stereo view pair read from the directory.
#[derive(Debug, Clone)]
pub struct ImagePair {
    /// The file name shared by both images (e.g. `003.png`).
    pub name: String,
    /// The left image's path.
    pub left_path: PathBuf,
    /// The right image's path.
    pub right_path: PathBuf,
    /// The left image.
    pub left: GrayImage,
    /// The right image.
    pub right: GrayImage,
}

/// Read every pair of `dir`, checking that each image has its partner and that all images
/// share one size.
pub fn read_pairs(dir: &Path) -> Result<Vec<ImagePair>, StereoCalibError> {
    let pairs = folder::read_pairs(dir, FOLDERS, LAYOUT)?;
    Ok(pairs
        .into_iter()
        .map(|p| {
            let ([left_path, right_path], [left, right]) = (p.paths, p.images);
            ImagePair { name: p.name, left_path, right_path, left, right }
        })
        .collect())
}

/// Write pairs in the layout [`read_pairs`] reads: `dir/left/NNN.png`, `dir/right/NNN.png`.
pub fn write_pairs(
    dir: &Path,
    pairs: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
    folder::write_pairs(dir, FOLDERS, pairs)
}
