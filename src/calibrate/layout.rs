//! The image directory: `DIR/left/NAME.png` and `DIR/right/NAME.png`, one pair per name,
//! taken in name order (e.g. `000.png`, `001.png`, ...).

use super::error::StereoCalibError;
use dsloc_hal::GrayImage;
use std::path::{Path, PathBuf};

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

/// The image files of one camera's folder, by name.
fn list_images(dir: &Path) -> Result<Vec<String>, StereoCalibError> {
    if !dir.is_dir() {
        return Err(StereoCalibError::MissingDirectory { path: dir.to_path_buf() });
    }
    let list = |source| StereoCalibError::List { path: dir.to_path_buf(), source };
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(list)? {
        let entry = entry.map_err(list)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let lower = name.to_ascii_lowercase();
        if [".png", ".jpg", ".jpeg", ".pgm", ".bmp"].iter().any(|e| lower.ends_with(e)) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

fn load(path: &Path) -> Result<GrayImage, StereoCalibError> {
    GrayImage::load(path).map_err(|e| StereoCalibError::Unreadable {
        path: path.to_path_buf(),
        message: e.source.to_string(),
    })
}

/// Read every pair of `dir`, checking that each image has its partner and that all images
/// share one size.
pub fn read_pairs(dir: &Path) -> Result<Vec<ImagePair>, StereoCalibError> {
    if !dir.is_dir() {
        return Err(StereoCalibError::MissingDirectory { path: dir.to_path_buf() });
    }
    let (left_dir, right_dir) = (dir.join("left"), dir.join("right"));
    let (left_names, right_names) = (list_images(&left_dir)?, list_images(&right_dir)?);
    for (names, own, other) in
        [(&left_names, &left_dir, &right_dir), (&right_names, &right_dir, &left_dir)]
    {
        if let Some(n) = names.iter().find(|n| !other.join(n).is_file()) {
            return Err(StereoCalibError::Unpaired { path: own.join(n), missing: other.join(n) });
        }
    }
    if left_names.is_empty() {
        return Err(StereoCalibError::NoImages { dir: dir.to_path_buf() });
    }
    let mut pairs: Vec<ImagePair> = Vec::with_capacity(left_names.len());
    for name in left_names {
        let (left_path, right_path) = (left_dir.join(&name), right_dir.join(&name));
        let pair = ImagePair {
            left: load(&left_path)?,
            right: load(&right_path)?,
            name,
            left_path,
            right_path,
        };
        let first = pairs.first().unwrap_or(&pair);
        let first_size = (first.left.width(), first.left.height());
        for (img, path) in [(&pair.left, &pair.left_path), (&pair.right, &pair.right_path)] {
            let size = (img.width(), img.height());
            if size != first_size {
                return Err(StereoCalibError::MixedSizes {
                    path: path.clone(),
                    size,
                    first: first.left_path.clone(),
                    first_size,
                });
            }
        }
        pairs.push(pair);
    }
    Ok(pairs)
}

/// Write pairs in the layout [`read_pairs`] reads: `dir/left/NNN.png`, `dir/right/NNN.png`.
pub fn write_pairs(
    dir: &Path,
    pairs: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
    let mut written = Vec::new();
    for side in ["left", "right"] {
        std::fs::create_dir_all(dir.join(side))?;
    }
    for (i, (left, right)) in pairs.iter().enumerate() {
        for (side, img) in [("left", left), ("right", right)] {
            let path = dir.join(side).join(format!("{i:03}.png"));
            img.save_png(&path).map_err(std::io::Error::other)?;
            written.push(path);
        }
    }
    Ok(written)
}
