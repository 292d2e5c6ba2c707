//! The laser calibration's image directory: `DIR/off/NAME.png` (laser off: the board's
//! pattern) and `DIR/on/NAME.png` (laser on: pattern and stripe), one view per name, taken in
//! name order (e.g. `000.png`, `001.png`, ...).

use super::laser_error::LaserCalibError;
use dsloc_hal::GrayImage;
use std::path::{Path, PathBuf};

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

/// The image files of one folder, by name.
fn list_images(dir: &Path) -> Result<Vec<String>, LaserCalibError> {
    if !dir.is_dir() {
        return Err(LaserCalibError::MissingDirectory { path: dir.to_path_buf() });
    }
    let list = |source| LaserCalibError::List { path: dir.to_path_buf(), source };
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(list)? {
        let name = entry.map_err(list)?.file_name().to_string_lossy().into_owned();
        let lower = name.to_ascii_lowercase();
        if [".png", ".jpg", ".jpeg", ".pgm", ".bmp"].iter().any(|e| lower.ends_with(e)) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

fn load(path: &Path) -> Result<GrayImage, LaserCalibError> {
    GrayImage::load(path).map_err(|e| LaserCalibError::Unreadable {
        path: path.to_path_buf(),
        message: e.source.to_string(),
    })
}

/// Read every view of `dir`, checking that each image has its partner and that all images
/// share one size.
pub fn read_laser_views(dir: &Path) -> Result<Vec<LaserView>, LaserCalibError> {
    if !dir.is_dir() {
        return Err(LaserCalibError::MissingDirectory { path: dir.to_path_buf() });
    }
    let (off_dir, on_dir) = (dir.join("off"), dir.join("on"));
    let (off_names, on_names) = (list_images(&off_dir)?, list_images(&on_dir)?);
    for (names, own, other) in [(&off_names, &off_dir, &on_dir), (&on_names, &on_dir, &off_dir)] {
        if let Some(n) = names.iter().find(|n| !other.join(n).is_file()) {
            return Err(LaserCalibError::Unpaired { path: own.join(n), missing: other.join(n) });
        }
    }
    if off_names.is_empty() {
        return Err(LaserCalibError::NoImages { dir: dir.to_path_buf() });
    }
    let mut views: Vec<LaserView> = Vec::with_capacity(off_names.len());
    for name in off_names {
        let (off_path, on_path) = (off_dir.join(&name), on_dir.join(&name));
        let view =
            LaserView { off: load(&off_path)?, on: load(&on_path)?, name, off_path, on_path };
        let first = views.first().unwrap_or(&view);
        let first_size = (first.off.width(), first.off.height());
        for (img, path) in [(&view.off, &view.off_path), (&view.on, &view.on_path)] {
            let size = (img.width(), img.height());
            if size != first_size {
                return Err(LaserCalibError::MixedSizes {
                    path: path.clone(),
                    size,
                    first: first.off_path.clone(),
                    first_size,
                });
            }
        }
        views.push(view);
    }
    Ok(views)
}

/// Write `(off, on)` views in the layout [`read_laser_views`] reads: `dir/off/NNN.png`,
/// `dir/on/NNN.png`.
pub fn write_laser_views(
    dir: &Path,
    views: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
    let mut written = Vec::new();
    for side in ["off", "on"] {
        std::fs::create_dir_all(dir.join(side))?;
    }
    for (i, (off, on)) in views.iter().enumerate() {
        for (side, img) in [("off", off), ("on", on)] {
            let path = dir.join(side).join(format!("{i:03}.png"));
            img.save_png(&path).map_err(std::io::Error::other)?;
            written.push(path);
        }
    }
    Ok(written)
}
